//! Energy-level-set controller, hybrid simulator, LQR and the gain checks of Theorem 2.
//!
//! Everything here is generic over [`dynamics_api::System`]; no concrete system is named.
//! The state ordering is `x = [q1, q2, q1dot, q2dot]`, as in eq. (18) of Kant, Mukherjee &
//! Khalil (2021).

pub mod baseline;
pub mod basin;
pub mod brake;
pub mod certify;
pub mod conditions;
pub mod conventions;
pub mod dopri;
pub mod events;
pub mod levelset;
pub mod linalg;
pub mod lqr;
pub mod outcome;
pub mod record;
pub mod roa;
pub mod sim;
pub mod state;
pub mod switch;
pub mod tune;

pub use baseline::FantoniLozano;
pub use brake::Brake;
pub use conventions::check_upright;
pub use levelset::{Gains, LevelSet};

pub use basin::Basin;
pub use outcome::Outcome;
pub use record::End;
pub use sim::{
    normal_draw, simulate, simulate_plant, Catch, Config, Event, EventKind, Mode, Noise, Run,
    Sample, Stats, Summary, SwingLaw,
};
pub use state::{wrap_angle, State};
pub use switch::{LinearLaw, SwitchRule, Tolerances, Weights};

/// Everything that can go wrong in this crate, with where and why.
#[derive(Debug, Clone, thiserror::Error, PartialEq)]
pub enum Error {
    /// A gain vector has the wrong number of entries.
    #[error("gain {name}: expected {expected} entries (one per active joint), got {got}")]
    GainSize {
        name: &'static str,
        expected: usize,
        got: usize,
    },
    /// A gain is not a positive finite number.
    #[error("gain {name}[{index}] = {value}: must be finite and > 0")]
    GainSign {
        name: &'static str,
        index: usize,
        value: f64,
    },
    /// The description's `[control]` table gives no gains.
    #[error("the description's [control] table gives no gains: pass them (--gains), or find some with `underactuated tune`")]
    NoDefaultGains,
    /// A parameter of the simulation or controller is invalid.
    #[error("invalid {name} = {value}: {why}")]
    BadParameter {
        name: &'static str,
        value: f64,
        why: &'static str,
    },
    /// The initial state has a non-finite component.
    #[error("initial state {state} has a non-finite component (index {index})")]
    NonFiniteState { state: String, index: usize },
    /// The initial state has the wrong length.
    #[error("initial state has {got} components, expected {expected} = 2N + 2")]
    StateSize { expected: usize, got: usize },
    /// The state is outside the domain `D` (condition (22): `-3 pi/2 < q2 < pi/2`).
    #[error(
        "state {state} is outside the domain: q2 = {q2} must satisfy -3pi/2 < q2 < pi/2 (eq. 22)"
    )]
    OutsideDomain { state: String, q2: f64 },
    /// The dynamics terms are not finite (singular mass matrix) at a state.
    #[error("dynamics terms are not finite at t = {t}, state {state}")]
    SingularDynamics { t: f64, state: String },
    /// The matrix of the control law (23a) or (Remark 6) is singular.
    #[error("control law matrix is singular at t = {t}, state {state} (condition (i) violated?)")]
    SingularLaw { t: f64, state: String },
    /// The simulation blew up: the state became non-finite.
    #[error("simulation blew up at t = {t}: non-finite state; last good state at t = {t_good}: {last_good}")]
    BlowUp {
        t: f64,
        t_good: f64,
        last_good: String,
    },
    /// The integrator cannot meet its tolerance.
    #[error("integrator cannot meet its tolerance at t = {t}: step size {h:e} below the minimum (state {state})")]
    Tolerance { t: f64, h: f64, state: String },
    /// The run's work cap: more integrator steps (accepted plus rejected, over the whole
    /// run) than [`dopri::Options::max_steps`].
    #[error(
        "integrator exceeded {max_steps} steps (the run's work cap) at t = {t}, state {state}"
    )]
    TooManySteps {
        t: f64,
        max_steps: usize,
        state: String,
    },
    /// The recorded time series reached [`sim::Config::max_samples`].
    #[error("the recorded time series reached {max_samples} samples at t = {t}, state {state}")]
    TooManySamples {
        t: f64,
        max_samples: usize,
        state: String,
    },
    /// Too many jumps per unit time (Zeno behaviour).
    #[error("Zeno guard: {jumps} jumps within {window} s up to t = {t}, state {state}")]
    Zeno {
        t: f64,
        jumps: usize,
        window: f64,
        state: String,
    },
    /// The upright to catch is not a controllable equilibrium.
    #[error("upright: {0}")]
    Upright(String),
    /// A linear-algebra step failed (Riccati, Lyapunov).
    #[error("linear algebra: {0}")]
    Linear(String),
    /// Condition (iii) cannot have the margin asked from these starts, whatever the gains.
    #[error(
        "condition (iii) cannot have a margin of {asked} from these starts with any gains: the spurious solution q1* = 0, q2* = {q2:.6} of (ii) exists for every gain set, and V(x0) / V* >= {ratio:.6} there (the energy terms alone), so the margin is at most {most:.6}; ask for less (--margin-iii), or start elsewhere"
    )]
    IiiUnreachable {
        asked: f64,
        most: f64,
        ratio: f64,
        q2: f64,
    },
    /// The tuner's starting gains could not be made to satisfy (i) and (ii).
    #[error("no feasible starting gains: {0}")]
    NoFeasibleStart(String),
}

/// `Ok` when `value` is finite and positive, else the error naming the parameter.
pub(crate) fn positive(name: &'static str, value: f64) -> Result<(), Error> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(Error::BadParameter {
            name,
            value,
            why: "must be finite and > 0",
        })
    }
}
