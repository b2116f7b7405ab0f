//! Models of the brake: ideal impulsive braking (17), or a non-ideal brake engaged when the
//! braking condition fires and released when `|q1dot| <= mu`, with the motor torque zero
//! while it is engaged.

use crate::levelset::b_inverse;
use crate::state::State;
use crate::Error;
use dynamics_api::{Terms, Vector};

/// How braking is applied.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Brake {
    /// The impulsive jump (17): `q1dot` to zero instantly.
    Ideal,
    /// High-gain feedback `u = -B^-1 q1dot / time_constant` (it decelerates the active
    /// joints with that time constant), released when `|q1dot| <= mu`.
    HighGain {
        /// Time constant of the deceleration (s).
        time_constant: f64,
        /// Release threshold on `|q1dot|` (rad/s).
        mu: f64,
    },
    /// A friction brake: the same stiff feedback, each joint's torque clamped to
    /// `+-limit` (the holding limit), released when `|q1dot| <= mu`.
    Friction {
        /// Time constant of the deceleration (s).
        time_constant: f64,
        /// Holding limit of each joint (N m).
        limit: f64,
        /// Release threshold on `|q1dot|` (rad/s).
        mu: f64,
    },
}

impl Brake {
    /// The default high-gain brake: time constant 1 ms, `mu = 0.1 rad/s` (Sect. 6.3). The paper
    /// does not give its gain; at 10 ms the feedback cannot hold the rotary pendulum's arm
    /// below `mu` against the pendulum (the arm's steady speed under the brake is the time
    /// constant times the coupling's acceleration), brakings last 0.2 s and `V` rises in them.
    pub fn high_gain() -> Self {
        Brake::HighGain {
            time_constant: 0.001,
            mu: 0.1,
        }
    }

    /// The default friction brake: holding limit 3.4 N m (the rig's brake, footnote 7),
    /// time constant 1 ms, `mu = 0.1 rad/s`.
    pub fn friction() -> Self {
        Brake::Friction {
            time_constant: 0.001,
            limit: 3.4,
            mu: 0.1,
        }
    }

    /// Checks the parameters.
    pub fn validate(&self) -> Result<(), Error> {
        let pos = crate::positive;
        match *self {
            Brake::Ideal => Ok(()),
            Brake::HighGain { time_constant, mu } => {
                pos("brake time constant", time_constant)?;
                pos("mu", mu)
            }
            Brake::Friction {
                time_constant,
                limit,
                mu,
            } => {
                pos("brake time constant", time_constant)?;
                pos("brake holding limit", limit)?;
                pos("mu", mu)
            }
        }
    }

    /// Release threshold `mu` (zero for the ideal brake).
    pub fn mu(&self) -> f64 {
        match *self {
            Brake::Ideal => 0.0,
            Brake::HighGain { mu, .. } | Brake::Friction { mu, .. } => mu,
        }
    }

    /// Torque of an engaged non-ideal brake (zero for the ideal brake).
    pub fn torque<const N: usize>(&self, terms: &Terms<N>, x: &State<N>) -> Vector<N> {
        match *self {
            Brake::Ideal => Vector::zeros(),
            Brake::HighGain { time_constant, .. } => -(b_inverse(terms) * x.q1dot) / time_constant,
            Brake::Friction {
                time_constant,
                limit,
                ..
            } => (-(b_inverse(terms) * x.q1dot) / time_constant)
                .map(|v| crate::clamp(v, -limit, limit)),
        }
    }
}
