//! Everything that can go wrong in the controller's crates, with where and why: the variants
//! that carry text (a state printed, a linear-algebra message) need the `std` feature.

#[cfg(feature = "std")]
use std::string::String;

/// Everything that can go wrong in this crate and in `controller`, with where and why.
#[derive(Debug, Clone, thiserror::Error, PartialEq)]
pub enum Error {
    /// A gain vector has the wrong number of entries.
    #[error("gain {name}: expected {expected} entries (one per active joint), got {got}")]
    GainSize {
        /// Which gain.
        name: &'static str,
        /// Entries expected (the number of active joints).
        expected: usize,
        /// Entries given.
        got: usize,
    },
    /// A gain is not a positive finite number.
    #[error("gain {name}[{index}] = {value}: must be finite and > 0")]
    GainSign {
        /// Which gain.
        name: &'static str,
        /// The entry.
        index: usize,
        /// Its value.
        value: f64,
    },
    /// The description's `[control]` table gives no gains.
    #[error("the description's [control] table gives no gains: pass them (--gains), or find some with `underactuated tune`")]
    NoDefaultGains,
    /// A parameter of the simulation or controller is invalid.
    #[error("invalid {name} = {value}: {why}")]
    BadParameter {
        /// The parameter.
        name: &'static str,
        /// Its value.
        value: f64,
        /// What it must be.
        why: &'static str,
    },
    /// The initial state has a non-finite component.
    #[cfg(feature = "std")]
    #[error("initial state {state} has a non-finite component (index {index})")]
    NonFiniteState {
        /// The state as given.
        state: String,
        /// The first non-finite component.
        index: usize,
    },
    /// The initial state has the wrong length.
    #[error("initial state has {got} components, expected {expected} = 2N + 2")]
    StateSize {
        /// `2N + 2`.
        expected: usize,
        /// Components given.
        got: usize,
    },
    /// The state is outside the domain `D` (condition (22): `-3 pi/2 < q2 < pi/2`).
    #[cfg(feature = "std")]
    #[error(
        "state {state} is outside the domain: q2 = {q2} must satisfy -3pi/2 < q2 < pi/2 (eq. 22)"
    )]
    OutsideDomain {
        /// The state.
        state: String,
        /// Its passive angle.
        q2: f64,
    },
    /// The dynamics terms are not finite (singular mass matrix) at a state.
    #[cfg(feature = "std")]
    #[error("dynamics terms are not finite at t = {t}, state {state}")]
    SingularDynamics {
        /// Time.
        t: f64,
        /// State.
        state: String,
    },
    /// The matrix of the control law (23a) or (Remark 6) is singular.
    #[cfg(feature = "std")]
    #[error("control law matrix is singular at t = {t}, state {state} (condition (i) violated?)")]
    SingularLaw {
        /// Time.
        t: f64,
        /// State.
        state: String,
    },
    /// The simulation blew up: the state became non-finite.
    #[cfg(feature = "std")]
    #[error("simulation blew up at t = {t}: non-finite state; last good state at t = {t_good}: {last_good}")]
    BlowUp {
        /// Time at which the state became non-finite.
        t: f64,
        /// Time of the last finite state.
        t_good: f64,
        /// The last finite state.
        last_good: String,
    },
    /// The integrator cannot meet its tolerance.
    #[cfg(feature = "std")]
    #[error("integrator cannot meet its tolerance at t = {t}: step size {h:e} below the minimum (state {state})")]
    Tolerance {
        /// Time.
        t: f64,
        /// The step size that fell below the minimum.
        h: f64,
        /// State.
        state: String,
    },
    /// The run's work cap: more integrator steps (accepted plus rejected, over the whole
    /// run) than the integrator's `max_steps`.
    #[cfg(feature = "std")]
    #[error(
        "integrator exceeded {max_steps} steps (the run's work cap) at t = {t}, state {state}"
    )]
    TooManySteps {
        /// Time reached.
        t: f64,
        /// The cap.
        max_steps: usize,
        /// State reached.
        state: String,
    },
    /// The recorded time series reached the run's `max_samples`.
    #[cfg(feature = "std")]
    #[error("the recorded time series reached {max_samples} samples at t = {t}, state {state}")]
    TooManySamples {
        /// Time reached.
        t: f64,
        /// The cap.
        max_samples: usize,
        /// State reached.
        state: String,
    },
    /// Too many jumps per unit time (Zeno behaviour).
    #[cfg(feature = "std")]
    #[error("Zeno guard: {jumps} jumps within {window} s up to t = {t}, state {state}")]
    Zeno {
        /// Time of the last jump.
        t: f64,
        /// Jumps counted.
        jumps: usize,
        /// The window they fell in (s).
        window: f64,
        /// State reached.
        state: String,
    },
    /// The upright to catch is not a controllable equilibrium.
    #[cfg(feature = "std")]
    #[error("upright: {0}")]
    Upright(String),
    /// A linear-algebra step failed (Riccati, Lyapunov).
    #[cfg(feature = "std")]
    #[error("linear algebra: {0}")]
    Linear(String),
    /// Condition (iii) cannot have the margin asked from these starts, whatever the gains.
    #[error(
        "condition (iii) cannot have a margin of {asked} from these starts with any gains: the spurious solution q1* = 0, q2* = {q2:.6} of (ii) exists for every gain set, and V(x0) / V* >= {ratio:.6} there (the energy terms alone), so the margin is at most {most:.6}; ask for less (--margin-iii), or start elsewhere"
    )]
    IiiUnreachable {
        /// The margin asked (`--margin-iii`).
        asked: f64,
        /// The largest margin any gains could have.
        most: f64,
        /// `V(x0) / V*` at the spurious solution, from the energy terms alone.
        ratio: f64,
        /// `q2*` of the spurious solution.
        q2: f64,
    },
    /// The tuner's starting gains could not be made to satisfy (i) and (ii).
    #[cfg(feature = "std")]
    #[error("no feasible starting gains: {0}")]
    NoFeasibleStart(String),
}

/// `Ok` when `value` is finite and positive, else the error naming the parameter.
#[doc(hidden)]
pub fn positive(name: &'static str, value: f64) -> Result<(), Error> {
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
