//! The real-time core of the energy-level-set controller: everything `Controller::update`
//! runs at a sample, in a crate that needs no operating system.
//!
//! `#![no_std]`, no allocation, no panic reachable from [`Realtime::update`] (checked by
//! linking `rt-demo` with a panic handler that does not link, docs/guide/deploy.md). What
//! it holds: the hybrid state ([`state`]), the paper's law and braking set ([`levelset`],
//! [`brake`]), the other swing laws ([`baseline`], [`spong`], [`damped`], [`SwingLaw`]), the
//! law as one set of functions of `(mode, terms, state)` ([`law`]), the linear catch law and
//! the switching rule's test on plain arrays ([`switch`]), the velocity estimator
//! ([`estimator`]), the excitation ([`excitation`]), the energy target's outer loop
//! ([`adapt`]), the fault checks and the controller's state machine ([`realtime`]). What it
//! does not: the LQR design, the basin estimate, the tuning, the rollout check (a simulation,
//! which the caller may plug in as a [`HandOver`]), I/O: `controller` does those with `std`
//! and hands the core a plain `Copy` [`RtConfig`].
//!
//! With the `std` feature (on by default, and what `controller` uses) the elementary
//! functions are std's and a few helpers that allocate exist (`State::to_vec`, the
//! symmetric eigenvalues for `N > 2`, the errors that carry text); without it they are
//! `libm`'s ([`dynamics_api::math`]).
//!
//! Conventions: the state is `x = [q1, q2, q1dot, q2dot]` of eq. (18) of Kant, Mukherjee &
//! Khalil (2021); angles in rad, times in s, SI units throughout.

#![no_std]
#![warn(missing_docs)]

#[cfg(feature = "std")]
extern crate std;

pub mod adapt;
pub mod baseline;
pub mod brake;
pub mod command;
pub mod damped;
pub mod error;
pub mod estimator;
pub mod excitation;
pub mod fault;
pub mod law;
pub mod levelset;
pub mod linalg;
pub mod realtime;
pub mod spong;
pub mod state;
pub mod swing;
pub mod switch;

pub use brake::Brake;
pub use command::{Command, ControlMode, Mode, Reading};
pub(crate) use error::positive;
pub use error::Error;
pub use fault::{Fault, FaultKind};
pub use law::{saturate, Law, LawConfig};
pub use realtime::{HandOver, NoHandOver, Realtime, RtCatch, RtConfig};
pub use state::{wrap_angle, State};
pub use swing::SwingLaw;

/// `v` held to `[lo, hi]`, as `f64::clamp` without its panic when `lo > hi` or a bound is
/// NaN (then the bound that compares false is not applied); a NaN `v` stays NaN.
#[inline]
pub fn clamp(v: f64, lo: f64, hi: f64) -> f64 {
    if v < lo {
        lo
    } else if v > hi {
        hi
    } else {
        v
    }
}

/// Most active joints the core's plain configuration holds (a rig describes at most
/// [`dynamics_api::rig::MAX_JOINTS`] joints, the passive one included).
pub const MAX_ACTIVE: usize = dynamics_api::rig::MAX_JOINTS - 1;

/// The longest state, `2 MAX_ACTIVE + 2`.
pub const MAX_STATE: usize = 2 * MAX_ACTIVE + 2;
