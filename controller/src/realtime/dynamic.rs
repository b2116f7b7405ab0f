//! The controller and the plant behind object-safe traits over slices, for callers that learn
//! the number of joints at run time: the command line's embedding layer
//! (`underactuated_cli::embed`), and through it Python and C.
//!
//! Slices follow the state order of (18): a reading `q` is `q1.., q2` (`N + 1` values), its
//! velocities `qdot` likewise, a torque `u` has `N` values, a state `2N + 2`. A slice of
//! the wrong length is an [`EmbedError::Length`] and leaves every output untouched. Neither
//! [`DynController::step`] nor its short forms allocate (unless the rig turns the rollout
//! check on, see [`super::Rig::rollout`]).
//!
//! ```
//! # use controller::realtime::{DynController, EmbedError};
//! fn one_sample(c: &mut dyn DynController, t: f64, q: &[f64]) -> Result<Vec<f64>, EmbedError> {
//!     let mut u = vec![0.0; c.n_active()];
//!     c.update(t, q, &mut u)?;
//!     Ok(u)
//! }
//! ```

use super::{ControlMode, Controller, Fault, Reading, Velocity};
use crate::brake::Brake;
use crate::dopri::{Dopri5, Options};
use crate::levelset::brake_jump;
use crate::sim::Config;
use crate::state::State;
use dynamics_api::{System, Vector};

/// What goes wrong at the slice interface: a slice of the wrong length, a reading without
/// the velocities the controller needs, or the plant's integration.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum EmbedError {
    /// A slice has the wrong number of values.
    #[error("{what}: expected {expected} values ({layout}), got {got}")]
    Length {
        /// Which argument.
        what: &'static str,
        /// Values expected.
        expected: usize,
        /// Values given.
        got: usize,
        /// What the values are, in order.
        layout: &'static str,
    },
    /// The controller reads exact velocities and none were given.
    #[error("this controller reads exact velocities (no rig, or a rig with velocity=exact): pass the velocities too, or give a rig with encoders, whose velocities it estimates (--rig \"rate=1000 encoder=2048\")")]
    NeedsVelocities,
    /// A value passed in is not finite or out of range.
    #[error("{what} = {value}: {why}")]
    Bad {
        /// Which argument.
        what: &'static str,
        /// Its value.
        value: f64,
        /// What is allowed.
        why: &'static str,
    },
    /// The plant's integration failed.
    #[error("plant: {0}")]
    Plant(#[from] crate::Error),
}

fn check_len(
    what: &'static str,
    got: usize,
    expected: usize,
    layout: &'static str,
) -> Result<(), EmbedError> {
    if got == expected {
        Ok(())
    } else {
        Err(EmbedError::Length {
            what,
            expected,
            got,
            layout,
        })
    }
}

const READING: &str = "q1.., q2";
const TORQUE: &str = "one per active joint";
const STATE: &str = "q1.., q2, q1dot.., q2dot";

/// One update's outcome besides the torques (a [`super::Command`] without its vectors).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Update {
    /// The mode after this update.
    pub mode: ControlMode,
    /// A non-ideal brake is engaged (held while true).
    pub brake: bool,
    /// The brake is asked for now: the ideal brake's jump (17), or a non-ideal brake's
    /// engagement.
    pub impulse: bool,
    /// `V` (15) at the estimated state (NaN in the safe command).
    pub v: f64,
    /// The model's energy at the estimated state (J; NaN in the safe command).
    pub energy: f64,
    /// `e' S e / rho`, when the catch has a basin.
    pub cost_ratio: Option<f64>,
}

/// The real-time controller ([`Controller`]) with its number of joints erased.
pub trait DynController: Send {
    /// Active joints `N` (the length of `u`).
    fn n_active(&self) -> usize;

    /// Joints `N + 1` (the length of a reading `q`).
    fn n_joints(&self) -> usize {
        self.n_active() + 1
    }

    /// True when the controller estimates the velocities from the angles (a rig with
    /// encoders); false when every update needs them ([`DynController::update_exact`]).
    fn estimates_velocities(&self) -> bool;

    /// The rig's sample period (s), when the controller has a rig.
    fn period(&self) -> Option<f64>;

    /// Starts over at `t0` from the reading `q` (`q1.., q2`), at rest unless `qdot` is given.
    fn reset(&mut self, t0: f64, q: &[f64], qdot: Option<&[f64]>) -> Result<(), EmbedError>;

    /// One sample: the reading `q` at `t` (and `qdot` when measured) in; the torques written
    /// to `u`, the estimated state to `estimate` when given (`2N + 2` values).
    fn step(
        &mut self,
        t: f64,
        q: &[f64],
        qdot: Option<&[f64]>,
        u: &mut [f64],
        estimate: Option<&mut [f64]>,
    ) -> Result<Update, EmbedError>;

    /// One sample from encoder angles alone (the velocities estimated by the rig's estimator).
    fn update(&mut self, t: f64, q: &[f64], u: &mut [f64]) -> Result<Update, EmbedError> {
        self.step(t, q, None, u, None)
    }

    /// One sample with measured velocities.
    fn update_exact(
        &mut self,
        t: f64,
        q: &[f64],
        qdot: &[f64],
        u: &mut [f64],
    ) -> Result<Update, EmbedError> {
        self.step(t, q, Some(qdot), u, None)
    }

    /// The latched fault, if any.
    fn fault(&self) -> Option<Fault>;

    /// When the controller switched to the linear law.
    fn t_switch(&self) -> Option<f64>;
}

impl<const N: usize, S: System<N> + Send + Sync> DynController for Controller<'static, N, S> {
    fn n_active(&self) -> usize {
        N
    }

    fn estimates_velocities(&self) -> bool {
        self.rig().is_some_and(|r| r.velocity != Velocity::Exact)
    }

    fn period(&self) -> Option<f64> {
        self.rig().map(|r| r.period())
    }

    fn reset(&mut self, t0: f64, q: &[f64], qdot: Option<&[f64]>) -> Result<(), EmbedError> {
        let r = reading::<N>(q, qdot)?;
        Controller::reset(self, t0, &r);
        Ok(())
    }

    fn step(
        &mut self,
        t: f64,
        q: &[f64],
        qdot: Option<&[f64]>,
        u: &mut [f64],
        estimate: Option<&mut [f64]>,
    ) -> Result<Update, EmbedError> {
        let r = reading::<N>(q, qdot)?;
        check_len("u", u.len(), N, TORQUE)?;
        if let Some(e) = &estimate {
            check_len("estimate", e.len(), 2 * N + 2, STATE)?;
        }
        if r.qdot.is_none() && !self.estimates_velocities() {
            return Err(EmbedError::NeedsVelocities);
        }
        let c = Controller::update(self, t, &r);
        u.copy_from_slice(c.u.as_slice());
        if let Some(e) = estimate {
            write_state(&c.estimate, e);
        }
        Ok(Update {
            mode: c.mode,
            brake: c.brake,
            impulse: c.impulse,
            v: c.v,
            energy: c.energy,
            cost_ratio: c.cost_ratio,
        })
    }

    fn fault(&self) -> Option<Fault> {
        Controller::fault(self).copied()
    }

    fn t_switch(&self) -> Option<f64> {
        Controller::t_switch(self)
    }
}

/// The reading of the slices `q` (`N + 1`) and `qdot` (`N + 1`, optional).
fn reading<const N: usize>(q: &[f64], qdot: Option<&[f64]>) -> Result<Reading<N>, EmbedError> {
    check_len("q", q.len(), N + 1, READING)?;
    let qdot = match qdot {
        Some(v) => {
            check_len("qdot", v.len(), N + 1, READING)?;
            Some((Vector::<N>::from_column_slice(&v[..N]), v[N]))
        }
        None => None,
    };
    Ok(Reading {
        q1: Vector::<N>::from_column_slice(&q[..N]),
        q2: q[N],
        qdot,
    })
}

/// Writes `x` into `out` (`2N + 2` values, checked by the caller), without allocating.
fn write_state<const N: usize>(x: &State<N>, out: &mut [f64]) {
    out[..N].copy_from_slice(x.q1.as_slice());
    out[N] = x.q2;
    out[N + 1..2 * N + 1].copy_from_slice(x.q1dot.as_slice());
    out[2 * N + 1] = x.q2dot;
}

/// The simulator's plant alone, stepped by the caller: the open-loop dynamics (9) under a
/// torque held over each step, with the run's brake model and the system's damping and
/// friction (when the run has them on), integrated by the simulator's Dormand-Prince
/// stepper at the run's tolerances. The passive angle is left unwrapped, as a rig's encoder
/// counts it.
///
/// Read as the run's rig reads it ([`super::sensor::read`]: the encoders' counts, the noise),
/// and clocked as the simulator's samples are: after `k` steps of one `dt` from time 0 its
/// time is `k dt` (not `dt` added `k` times), so that a loop of steps of the rig's period
/// integrates the very segments `simulate --rig` integrates between its samples.
#[derive(Debug, Clone)]
pub struct Plant<const N: usize, S> {
    system: S,
    brake: Brake,
    dissipation: bool,
    solver: Options,
    t: f64,
    x: State<N>,
    braking: bool,
    rig: Option<super::Rig>,
    noise: Option<crate::sim::Noise<N>>,
    /// `(dt, k)`: `k` steps of `dt` taken from time 0, while every step has had that `dt`.
    grid: Option<(f64, u64)>,
    /// Steps taken (the sample instant of the next reading).
    steps: u64,
}

impl<const N: usize, S: System<N>> Plant<N, S> {
    /// The plant `system` at `x0` (time 0), with `cfg`'s brake, dissipation switch and
    /// integrator tolerances.
    pub fn new(system: S, cfg: &Config<N>, x0: State<N>) -> Result<Self, EmbedError> {
        cfg.solver.validate()?;
        if let Some(index) = x0.to_vec().iter().position(|v| !v.is_finite()) {
            return Err(crate::Error::NonFiniteState {
                state: x0.to_string(),
                index,
            }
            .into());
        }
        Ok(Self {
            system,
            brake: cfg.brake,
            dissipation: cfg.dissipation,
            solver: cfg.solver,
            t: 0.0,
            x: x0,
            braking: false,
            rig: cfg.rig,
            noise: cfg.noise,
            grid: None,
            steps: 0,
        })
    }

    /// What the rig's sensors read now (the reading, and the state with the measurement
    /// noise).
    pub fn read(&self) -> (Reading<N>, State<N>) {
        super::sensor::read(&self.x, self.noise.as_ref(), self.rig.as_ref(), self.steps)
    }

    /// The current state.
    pub fn state(&self) -> State<N> {
        self.x
    }

    fn rhs(&self, x: &State<N>, u: &Vector<N>) -> State<N> {
        let terms = x.terms(&self.system);
        let w = if self.braking {
            self.brake.torque(&terms, x)
        } else {
            *u
        };
        let d = self.system.dissipation().filter(|_| self.dissipation);
        let (q1dd, q2dd) = match d {
            Some(d) => d.accelerations(&terms, &x.q1dot, x.q2dot, &w),
            None => terms.accelerations(&w),
        };
        State::new(x.q1dot, x.q2dot, q1dd, q2dd)
    }

    /// Integrates `dt` seconds under the motor torque `u` (ignored while a non-ideal brake
    /// is engaged, whose torque acts instead).
    pub fn advance(&mut self, dt: f64, u: &Vector<N>) -> Result<(), EmbedError> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(EmbedError::Bad {
                what: "dt",
                value: dt,
                why: "the step must be finite and > 0",
            });
        }
        if let Some(v) = u.iter().find(|v| !v.is_finite()) {
            return Err(EmbedError::Bad {
                what: "u",
                value: *v,
                why: "every torque must be finite",
            });
        }
        let grid = match self.grid {
            None if self.t == 0.0 && self.steps == 0 => Some((dt, 1)),
            Some((h, k)) if h == dt => Some((h, k + 1)),
            _ => None,
        };
        let t_end = grid.map_or(self.t + dt, |(h, k)| k as f64 * h);
        let mut f = |_t: f64, x: &State<N>| Ok(self.rhs(x, u));
        let mut stepper = Dopri5::new(self.t, self.x, self.solver, &mut f)?;
        while stepper.t < t_end {
            stepper.step(t_end, &mut f)?;
        }
        self.t = t_end;
        self.x = stepper.y;
        self.grid = grid;
        self.steps += 1;
        Ok(())
    }
}

/// The plant ([`Plant`]) with its number of joints erased.
pub trait DynPlant: Send {
    /// Active joints `N`.
    fn n_active(&self) -> usize;

    /// The plant's time (s).
    fn time(&self) -> f64;

    /// Writes the state (`2N + 2` values, the order of (18)).
    fn state(&self, x: &mut [f64]) -> Result<(), EmbedError>;

    /// Writes the reading now: the angles as the run's rig reads them (its encoders' counts,
    /// its noise) to `q`, the velocities (with the run's measurement noise) to `qdot`
    /// (`N + 1` each).
    fn read(&self, q: &mut [f64], qdot: &mut [f64]) -> Result<(), EmbedError>;

    /// Sets the state (`2N + 2` finite values) and the time.
    fn set_state(&mut self, t: f64, x: &[f64]) -> Result<(), EmbedError>;

    /// Integrates `dt` seconds under the motor torques `u` (`N`), then writes the reading:
    /// the angles as the run's rig reads them to `q`, the velocities to `qdot` (`N + 1`
    /// each).
    fn step(
        &mut self,
        dt: f64,
        u: &[f64],
        q: &mut [f64],
        qdot: &mut [f64],
    ) -> Result<(), EmbedError>;

    /// Engages (`true`) or releases a non-ideal brake, for the steps that follow; with the
    /// ideal brake, `true` applies its jump (17) at once and nothing stays engaged.
    fn set_brake(&mut self, on: bool);

    /// The plant's mechanical energy at its state (J).
    fn energy(&self) -> f64;
}

impl<const N: usize, S: System<N> + Send> DynPlant for Plant<N, S> {
    fn n_active(&self) -> usize {
        N
    }

    fn time(&self) -> f64 {
        self.t
    }

    fn state(&self, x: &mut [f64]) -> Result<(), EmbedError> {
        check_len("x", x.len(), 2 * N + 2, STATE)?;
        write_state(&self.x, x);
        Ok(())
    }

    fn set_state(&mut self, t: f64, x: &[f64]) -> Result<(), EmbedError> {
        check_len("x", x.len(), 2 * N + 2, STATE)?;
        if let Some(v) = x.iter().chain(std::iter::once(&t)).find(|v| !v.is_finite()) {
            return Err(EmbedError::Bad {
                what: "state",
                value: *v,
                why: "every value (and the time) must be finite",
            });
        }
        self.x = State::from_slice(x).expect("length checked");
        self.t = t;
        self.grid = None;
        Ok(())
    }

    fn read(&self, q: &mut [f64], qdot: &mut [f64]) -> Result<(), EmbedError> {
        check_len("q", q.len(), N + 1, READING)?;
        check_len("qdot", qdot.len(), N + 1, READING)?;
        let (r, y) = Plant::read(self);
        q[..N].copy_from_slice(r.q1.as_slice());
        q[N] = r.q2;
        qdot[..N].copy_from_slice(y.q1dot.as_slice());
        qdot[N] = y.q2dot;
        Ok(())
    }

    fn step(
        &mut self,
        dt: f64,
        u: &[f64],
        q: &mut [f64],
        qdot: &mut [f64],
    ) -> Result<(), EmbedError> {
        check_len("u", u.len(), N, TORQUE)?;
        check_len("q", q.len(), N + 1, READING)?;
        check_len("qdot", qdot.len(), N + 1, READING)?;
        self.advance(dt, &Vector::<N>::from_column_slice(u))?;
        DynPlant::read(self, q, qdot)
    }

    fn set_brake(&mut self, on: bool) {
        match (self.brake, on) {
            (Brake::Ideal, true) => {
                let terms = self.x.terms(&self.system);
                self.x = brake_jump(&terms, &self.x);
                self.braking = false;
            }
            (Brake::Ideal, false) => self.braking = false,
            (_, on) => self.braking = on,
        }
    }

    fn energy(&self) -> f64 {
        self.x.terms(&self.system).energy
    }
}
