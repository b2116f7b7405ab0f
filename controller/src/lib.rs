//! Energy-level-set controller, hybrid simulator, LQR and the gain checks of Theorem 2.
//!
//! Everything here is generic over [`dynamics_api::System`]; no concrete system is named.
//! The state ordering is `x = [q1, q2, q1dot, q2dot]`, as in eq. (18) of Kant, Mukherjee &
//! Khalil (2021).
//!
//! The catch's LQR, on the double integrator (`Q = I`, `R = 1`), whose gain is
//! `[1, sqrt(3)]` in closed form:
//!
//! ```
//! use nalgebra::DMatrix;
//! let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 0.0, 0.0]);
//! let b = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]);
//! let (q, r) = (DMatrix::identity(2, 2), DMatrix::identity(1, 1));
//! let (k, _x) = controller::lqr::lqr(&a, &b, &q, &r).unwrap();
//! assert!((k[(0, 0)] - 1.0).abs() < 1e-9 && (k[(0, 1)] - 3f64.sqrt()).abs() < 1e-9);
//! ```

#![warn(missing_docs)]

/// The laws: the paper's level-set law and braking, the baselines, the catch's switch.
pub mod laws {
    pub use underactuated_rt::{baseline, brake, damped, levelset, spong};
    pub mod switch;
}

/// The simulator: the hybrid integrator, its events and records, the outcome of a run.
pub mod simulation {
    pub mod dopri;
    pub mod events;
    pub mod outcome;
    pub mod record;
    pub mod sim;
}

/// What runs before the real-time path: LQR, basin estimate, Theorem 2's checks, tuning.
pub mod design {
    pub mod basin;
    pub mod certify;
    pub mod conditions;
    pub mod lqr;
    pub mod roa;
    pub mod tune;
}

pub mod conventions;
pub mod realtime;
// The real-time core's modules, at their old paths.
pub use underactuated_rt::{linalg, state};

// Every module keeps its path at the crate's root (`controller::lqr`, `controller::sim`, ...).
pub use design::{basin, certify, conditions, lqr, roa, tune};
pub use laws::{baseline, brake, damped, levelset, spong, switch};
pub use simulation::{dopri, events, outcome, record, sim};

pub use baseline::FantoniLozano;
pub use brake::Brake;
pub use conventions::check_upright;
pub use levelset::{Gains, LevelSet};

pub use basin::Basin;
pub use outcome::Outcome;
pub use realtime::{Command, ControlMode, Controller, Fault, FaultKind, Reading, Rig};
pub use record::End;
pub use sim::{
    normal_draw, simulate, simulate_plant, Catch, Config, Event, EventKind, Mode, Noise, Run,
    Sample, Stats, Summary, SwingLaw,
};
pub use spong::Spong;
pub use state::{wrap_angle, State};
pub use switch::{LinearLaw, SwitchRule, Tolerances, Weights};

/// Everything that can go wrong in this crate, with where and why (defined in the real-time
/// core, `underactuated-rt`, whose constructors return it too).
pub use underactuated_rt::Error;

pub(crate) use underactuated_rt::error::positive;
