//! CasADi's generated C for every system in `systems/descriptions/`, compiled with `cc -O3`
//! at build time and wrapped in safe Rust (feature `casadi`; without it the crate is empty).
//!
//! Each system gets a module named after its type (`rotary_pendulum`, `tiptoebot`, ...) with
//! `terms(q1, q2, q1dot, q2dot) -> Terms<N>` at the default parameters, and [`SYSTEMS`]
//! lists them all for callers that pick a system by name.
#![cfg(feature = "casadi")]

use dynamics_api::Terms;

/// Wrong input sizes for a system picked at run time.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum RaceError {
    #[error("no system named {0:?}")]
    UnknownSystem(String),
    #[error("{what} has {got} entries, the system needs {expected}")]
    Size {
        what: &'static str,
        expected: usize,
        got: usize,
    },
}

/// Every term at one state, flattened (matrices column-major), for any `N`: the type that
/// CasADi's own evaluation returns, so the two compare field by field.
pub use dynamics_gen::casadi::CasadiTerms as FlatTerms;

/// Flattens `t`.
pub fn flatten<const N: usize>(t: &Terms<N>) -> FlatTerms {
    FlatTerms {
        m11: t.m11.as_slice().to_vec(),
        m12: t.m12.as_slice().to_vec(),
        m22: t.m22,
        h1: t.h1.as_slice().to_vec(),
        h2: t.h2,
        b: t.b.as_slice().to_vec(),
        a: t.a.as_slice().to_vec(),
        potential: t.potential,
        energy: t.energy,
    }
}

type DynTerms = fn(&[f64], &[f64], f64, &[f64], f64) -> Result<FlatTerms, RaceError>;
type FoldedTerms = fn(&[f64], f64, &[f64], f64) -> Result<FlatTerms, RaceError>;

/// One system's generated C, callable with slices.
pub struct RaceSystem {
    /// Description file stem, for example `rotary-pendulum`.
    pub file: &'static str,
    /// Rust type name, for example `RotaryPendulum`.
    pub type_name: &'static str,
    /// Number of active coordinates.
    pub n: usize,
    /// Default parameter values, in input order.
    pub default_params: &'static [f64],
    /// CasADi's instruction count (function built with `cse`).
    pub casadi_instructions: usize,
    /// CasADi's instruction count with the default parameters folded in.
    pub casadi_folded_instructions: usize,
    terms: DynTerms,
    terms_folded: FoldedTerms,
}

impl RaceSystem {
    /// Every term at one state with the parameters `p` (in input order).
    pub fn terms_with(
        &self,
        p: &[f64],
        q1: &[f64],
        q2: f64,
        q1dot: &[f64],
        q2dot: f64,
    ) -> Result<FlatTerms, RaceError> {
        (self.terms)(p, q1, q2, q1dot, q2dot)
    }

    /// Every term at one state with the default parameters.
    pub fn terms(
        &self,
        q1: &[f64],
        q2: f64,
        q1dot: &[f64],
        q2dot: f64,
    ) -> Result<FlatTerms, RaceError> {
        self.terms_with(self.default_params, q1, q2, q1dot, q2dot)
    }
}

impl RaceSystem {
    /// Every term at one state, from the C in which CasADi folded the default parameters.
    pub fn terms_folded(
        &self,
        q1: &[f64],
        q2: f64,
        q1dot: &[f64],
        q2dot: f64,
    ) -> Result<FlatTerms, RaceError> {
        (self.terms_folded)(q1, q2, q1dot, q2dot)
    }
}

/// The system whose file stem or type name is `name`.
pub fn system(name: &str) -> Result<&'static RaceSystem, RaceError> {
    SYSTEMS
        .iter()
        .find(|s| s.file == name || s.type_name == name)
        .ok_or_else(|| RaceError::UnknownSystem(name.to_string()))
}

/// Every term of the system `name` at one state, default parameters, by CasADi's generated C.
pub fn terms(
    name: &str,
    q1: &[f64],
    q2: f64,
    q1dot: &[f64],
    q2dot: f64,
) -> Result<FlatTerms, RaceError> {
    system(name)?.terms(q1, q2, q1dot, q2dot)
}

include!(concat!(env!("OUT_DIR"), "/systems.rs"));
