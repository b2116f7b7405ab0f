//! The catch's basin: a sublevel set `{x : e' S e <= rho}` of a quadratic cost-to-go of the
//! linear law at the top, `e = x - x_eq` with the passive angle wrapped into `(-pi, pi]`.
//!
//! `S` solves the closed-loop Lyapunov equation `(A - B K)' S + S (A - B K) = -(Q + K' R K)`
//! of the linearization about the upright; for an LQR gain with weights `Q`, `R` that is the
//! Riccati solution itself, so `e' S e` is the LQR's cost-to-go, and for any other stabilizing
//! gain (the paper's `tau_s`) it is the cost-to-go of that gain. How large `rho` may be is
//! estimated by [`crate::roa`].

use crate::state::State;
use crate::switch::{linear_model, LinearLaw};
use crate::Error;
use dynamics_api::System;
use nalgebra::DMatrix;
use std::sync::Arc;

/// A sublevel set of the quadratic cost `e' S e` about an equilibrium.
#[derive(Debug, Clone, PartialEq)]
pub struct Basin<const N: usize> {
    /// The equilibrium (the upright at rest).
    pub x_eq: State<N>,
    /// `S`, `(2N + 2) x (2N + 2)`, row-major, symmetric positive definite.
    s: Arc<[f64]>,
    /// The level `rho`.
    pub rho: f64,
}

impl<const N: usize> Basin<N> {
    /// The set `e' S e <= rho`; `S` must be symmetric positive definite and `rho` finite and
    /// positive.
    pub fn new(x_eq: State<N>, s: &DMatrix<f64>, rho: f64) -> Result<Self, Error> {
        let n = 2 * N + 2;
        if s.shape() != (n, n) || s.iter().any(|v| !v.is_finite()) {
            return Err(Error::Linear(format!(
                "basin: S must be finite and {n} x {n}, got {} x {}",
                s.nrows(),
                s.ncols()
            )));
        }
        let sym = (s + s.transpose()) * 0.5;
        if sym.clone().cholesky().is_none() {
            return Err(Error::Linear(
                "basin: S is not positive definite (the linear law does not stabilize the upright?)"
                    .into(),
            ));
        }
        crate::positive("basin level rho", rho)?;
        let flat: Vec<f64> = (0..n * n).map(|k| sym[(k / n, k % n)]).collect();
        Ok(Self {
            x_eq,
            s: flat.into(),
            rho,
        })
    }

    /// The same set at another level.
    pub fn with_rho(&self, rho: f64) -> Self {
        Self {
            rho,
            ..self.clone()
        }
    }

    /// `S` as a matrix.
    pub fn s(&self) -> DMatrix<f64> {
        let n = 2 * N + 2;
        DMatrix::from_row_slice(n, n, &self.s)
    }

    /// `S` row-major, `(2N + 2)^2` entries.
    pub fn s_row_major(&self) -> &[f64] {
        &self.s
    }

    /// The error `e = x - x_eq` in the order of (18), passive angle wrapped.
    pub fn error(&self, x: &State<N>) -> [f64; 64] {
        underactuated_rt::switch::quadratic_error(&self.x_eq, x)
    }

    /// The cost `e' S e` at `x` (no allocation; the real-time core's
    /// [`underactuated_rt::switch::quadratic_cost`]).
    pub fn cost(&self, x: &State<N>) -> f64 {
        underactuated_rt::switch::quadratic_cost(&self.s, &self.x_eq, x)
    }

    /// The cost's rate `2 e' S xdot` at `x` moving with `xdot`.
    pub fn cost_rate(&self, x: &State<N>, xdot: &State<N>) -> f64 {
        let n = 2 * N + 2;
        let e = self.error(x);
        let d = xdot.to_vec();
        let c: f64 = self
            .s
            .chunks_exact(n)
            .zip(&e[..n])
            .map(|(row, ei)| ei * row.iter().zip(&d).map(|(a, b)| a * b).sum::<f64>())
            .sum();
        2.0 * c
    }

    /// `cost / rho`: at most 1 inside the set.
    pub fn ratio(&self, x: &State<N>) -> f64 {
        self.cost(x) / self.rho
    }

    /// The half-width of the set along each state component, `sqrt(rho (S^-1)_ii)`.
    pub fn half_widths(&self) -> Vec<f64> {
        let n = 2 * N + 2;
        match self.s().try_inverse() {
            Some(inv) => (0..n).map(|i| (self.rho * inv[(i, i)]).sqrt()).collect(),
            None => vec![f64::NAN; n],
        }
    }
}

/// `S` of a linear law: the solution of `(A - B K)' S + S (A - B K) = -(Q + K' R K)` about its
/// equilibrium, with the given diagonal weights (identity when `None`).
pub fn cost_matrix<const N: usize, S: System<N>>(
    system: &S,
    law: &LinearLaw<N>,
    weights: Option<(&[f64], &[f64])>,
) -> Result<DMatrix<f64>, Error> {
    const { assert!(2 * N + 2 <= 64, "at most 31 active joints") };
    let n = 2 * N + 2;
    let (a, b) = linear_model(system, &law.x_eq, &law.u_eq);
    let acl = &a - &b * &law.k;
    let worst = acl
        .complex_eigenvalues()
        .iter()
        .map(|c| c.re)
        .fold(f64::NEG_INFINITY, f64::max);
    if worst.is_nan() || worst >= 0.0 {
        return Err(Error::Linear(format!(
            "the linear law does not stabilize the upright (a closed-loop pole has real part {worst:.3e}), so it has no basin"
        )));
    }
    let (q, r) = match weights {
        Some((q, r)) if q.len() == n && r.len() == N => (
            DMatrix::from_diagonal(&nalgebra::DVector::from_column_slice(q)),
            DMatrix::from_diagonal(&nalgebra::DVector::from_column_slice(r)),
        ),
        _ => (DMatrix::identity(n, n), DMatrix::identity(N, N)),
    };
    let c = q + law.k.transpose() * r * &law.k;
    crate::lqr::lyapunov(&acl, &c)
}
