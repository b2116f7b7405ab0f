//! CasADi's generated C for every system in `systems/descriptions/`, compiled with `cc -O3`
//! at build time and wrapped in safe Rust (feature `casadi`; without it the crate is empty).
//!
//! Each system gets a module named after its type (`rotary_pendulum`, `tiptoebot`, ...) with
//! `terms(q1, q2, q1dot, q2dot) -> Terms<N>` at the default parameters, the two generated C
//! functions as types implementing `Generated` (`Input`: parameters as an input; `Folded`:
//! the default parameters folded in), and `SYSTEMS` lists them all for callers that pick a
//! system by name.
//!
//! `Evaluator` calls a generated function the way CasADi's users do: its work arrays and
//! pointer tables are allocated once, never zeroed between calls, and the outputs are written
//! straight into one buffer. The race (`benches/race.rs`) uses it with one argument table per
//! input state, prepared before the clock starts.
#![cfg(feature = "casadi")]

use dynamics_api::{Matrix, Terms, Vector};
use std::marker::PhantomData;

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

/// The instruction set the C in this build was compiled for: `"native"` (`-march=native`,
/// chosen when the crate is built with `-C target-cpu=native` in `RUSTFLAGS`) or `"baseline"`
/// (the compiler's default for the target). Both with `-O3`.
pub const ISA: &str = GENERATED_ISA;

/// The C compiler flags the generated C was compiled with, as passed to `cc`.
pub const CFLAGS: &str = GENERATED_CFLAGS;

/// Work-array sizes of a generated function (`casadi_<name>_work`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Work {
    /// Entries of the argument pointer table.
    pub arg: usize,
    /// Entries of the result pointer table.
    pub res: usize,
    /// Integer work entries.
    pub iw: usize,
    /// Real work entries.
    pub w: usize,
}

/// One function of CasADi's generated C for a system with `N` active coordinates. Its inputs
/// are `q1, q2, q1dot, q2dot, p` (or `q, qd`, see `Generated::SPLIT`) and its outputs
/// `M11 M12 M22 h1 h2 B A F E` (dense, column-major).
pub trait Generated<const N: usize> {
    /// The C symbol.
    const SYMBOL: &'static str;
    /// Its work-array sizes.
    const WORK: Work;
    /// Number of parameters in the input `p` (the folded and textbook variants ignore the
    /// values).
    const PARAMS: usize;
    /// `true`: the inputs are `q1, q2, q1dot, q2dot, p`; `false`: `q = (q1, q2)` and
    /// `qd = (q1dot, q2dot)` (the textbook formulation, read straight out of a [`State`]).
    const SPLIT: bool;
    /// Calls the C function with `mem = 0`.
    ///
    /// # Safety
    /// `arg` and `res` must point at tables of at least `WORK.arg` and `WORK.res` entries whose
    /// first 5 and 9 entries point at buffers of the inputs' and outputs' sizes; `iw` and `w`
    /// at `WORK.iw` and `WORK.w` writable entries.
    unsafe fn call(arg: *const *const f64, res: *const *mut f64, iw: *mut i64, w: *mut f64) -> i32;
}

/// One state, laid out as the generated functions' first four inputs.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct State<const N: usize> {
    /// Active coordinates.
    pub q1: Vector<N>,
    /// Passive coordinate.
    pub q2: f64,
    /// Active velocities.
    pub q1dot: Vector<N>,
    /// Passive velocity.
    pub q2dot: f64,
}

fn zero_terms<const N: usize>() -> Terms<N> {
    Terms {
        m11: Matrix::zeros(),
        m12: Vector::zeros(),
        m22: 0.0,
        h1: Vector::zeros(),
        h2: 0.0,
        b: Matrix::zeros(),
        a: Vector::zeros(),
        potential: 0.0,
        energy: 0.0,
    }
}

/// A generated function with its parameters, work arrays, pointer tables and output buffer,
/// all allocated once.
pub struct Evaluator<F, const N: usize> {
    arg: Vec<*const f64>,
    res: Vec<*mut f64>,
    iw: Vec<i64>,
    w: Vec<f64>,
    params: Box<[f64]>,
    out: Box<Terms<N>>,
    function: PhantomData<F>,
}

impl<F: Generated<N>, const N: usize> Evaluator<F, N> {
    /// An evaluator with the parameters `p` (in input order).
    pub fn new(p: &[f64]) -> Result<Self, RaceError> {
        if p.len() != F::PARAMS {
            return Err(RaceError::Size {
                what: "p",
                expected: F::PARAMS,
                got: p.len(),
            });
        }
        let work = F::WORK;
        let params: Box<[f64]> = p.into();
        let mut out = Box::new(zero_terms::<N>());
        let mut arg = vec![std::ptr::null::<f64>(); work.arg.max(5)];
        if F::SPLIT {
            arg[4] = params.as_ptr();
        }
        let mut res = vec![std::ptr::null_mut::<f64>(); work.res.max(9)];
        let t = &mut *out;
        res[..9].copy_from_slice(&[
            t.m11.as_mut_ptr(),
            t.m12.as_mut_ptr(),
            &mut t.m22,
            t.h1.as_mut_ptr(),
            &mut t.h2,
            t.b.as_mut_ptr(),
            t.a.as_mut_ptr(),
            &mut t.potential,
            &mut t.energy,
        ]);
        Ok(Evaluator {
            arg,
            res,
            iw: vec![0; work.iw],
            w: vec![0.0; work.w],
            params,
            out,
            function: PhantomData,
        })
    }

    /// Every term at `x`; the result stays in the evaluator's output buffer.
    pub fn eval(&mut self, x: &State<N>) -> &Terms<N> {
        Self::point_at(&mut self.arg, x);
        // SAFETY: the tables have the sizes CasADi reported, their first entries point at the
        // inputs (alive for this call) and at the boxed outputs, of exactly the right sizes.
        let rc = unsafe { self.call(self.arg.as_ptr()) };
        debug_assert_eq!(rc, 0);
        &self.out
    }

    /// Every term at one state (a copy of the output buffer).
    pub fn terms(&mut self, q1: &Vector<N>, q2: f64, q1dot: &Vector<N>, q2dot: f64) -> Terms<N> {
        *self.eval(&State {
            q1: *q1,
            q2,
            q1dot: *q1dot,
            q2dot,
        })
    }

    /// One argument table per state of `xs`, each `stride()` entries, for [`Self::call`].
    pub fn arg_tables(&self, xs: &[State<N>]) -> Vec<*const f64> {
        let mut tables = Vec::with_capacity(xs.len() * self.arg.len());
        for x in xs {
            let start = tables.len();
            tables.extend_from_slice(&self.arg);
            Self::point_at(&mut tables[start..], x);
        }
        tables
    }

    /// Points the first entries of the argument table `arg` at the inputs in `x`.
    fn point_at(arg: &mut [*const f64], x: &State<N>) {
        if F::SPLIT {
            arg[..4].copy_from_slice(&[x.q1.as_ptr(), &x.q2, x.q1dot.as_ptr(), &x.q2dot]);
        } else {
            // `State` is `repr(C)` of `Vector<N>` (N contiguous f64) and `f64` fields, so `q1`
            // and `q2` are the N + 1 entries of `q`, and likewise for `qd`.
            const { assert!(std::mem::size_of::<State<N>>() == (2 * N + 2) * 8) };
            let base = (x as *const State<N>).cast::<f64>();
            // SAFETY: both offsets lie inside `x` (N + 1 <= 2N + 2 entries).
            arg[..2].copy_from_slice(&[base, unsafe { base.add(N + 1) }]);
        }
    }

    /// Entries per argument table.
    pub fn stride(&self) -> usize {
        self.arg.len()
    }

    /// Calls the function with the argument table `arg`, writing into the output buffer.
    ///
    /// # Safety
    /// `arg` must be a table from [`Self::arg_tables`] of this evaluator whose states are alive.
    #[inline(always)]
    pub unsafe fn call(&mut self, arg: *const *const f64) -> i32 {
        F::call(
            arg,
            self.res.as_ptr(),
            self.iw.as_mut_ptr(),
            self.w.as_mut_ptr(),
        )
    }

    /// The output buffer: the terms of the last call.
    pub fn output(&self) -> &Terms<N> {
        &self.out
    }

    /// The parameters this evaluator passes.
    pub fn params(&self) -> &[f64] {
        &self.params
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
    /// CasADi's instruction count of the textbook formulation.
    pub casadi_textbook_instructions: usize,
    terms: DynTerms,
    terms_folded: FoldedTerms,
    terms_textbook: FoldedTerms,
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

    /// Every term at one state, from the C of the textbook formulation (`q`, `qd` alone).
    pub fn terms_textbook(
        &self,
        q1: &[f64],
        q2: f64,
        q1dot: &[f64],
        q2dot: f64,
    ) -> Result<FlatTerms, RaceError> {
        (self.terms_textbook)(q1, q2, q1dot, q2dot)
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
