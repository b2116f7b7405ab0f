//! CasADi as an independent oracle and speed baseline (feature `casadi`).
//!
//! [`Sx`] and [`Function`] are safe owners of CasADi handles, reached through a small C++
//! shim (`shim/casadi_shim.cpp`) that catches every C++ exception. [`CasadiModel`] builds
//! the dynamics terms of a parsed [`Description`](crate::desc::Description) with CasADi's
//! own differentiation, independently of our symbolic core.

mod ffi;
mod model;
mod sx;
#[cfg(test)]
mod tests;

pub use model::{CasadiModel, CasadiTerms, CasadiTimings, Inputs, OUTPUT_NAMES};
pub use sx::{version, Function, Sx, WorkSizes};

/// A failure reported by CasADi (through the shim) or met while building a model.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum CasadiError {
    /// CasADi threw; `message` is its text.
    #[error("CasADi failed in {what}: {message}")]
    Shim {
        /// The operation that failed (`jacobian`, `Function`, `eval`, ...).
        what: String,
        /// CasADi's exception text.
        message: String,
    },
    /// The description or the arguments do not fit the model.
    #[error("{0}")]
    Model(String),
}
