//! The symbolic model evaluated numerically, with no generated code: the path of `eval FILE`
//! and the baseline of the benches.

use super::*;

/// All terms of a model evaluated numerically at one state, by interpreting the DAG (no
/// generated code involved). Matrices are row-major.
#[derive(Debug, Clone, PartialEq)]
pub struct Evaluated {
    /// `M11`, the active block of the mass matrix (n x n).
    pub m11: Vec<Vec<f64>>,
    /// `M12`, the coupling column (n).
    pub m12: Vec<f64>,
    /// `M22`, the passive entry.
    pub m22: f64,
    /// `h1`, the active rows of `C(q, qd) qd + dF/dq` (eq. (8)).
    pub h1: Vec<f64>,
    /// `h2`, its passive row.
    pub h2: f64,
    /// `B = (M11 - M12 M12' / M22)^-1` (eq. (10)).
    pub b: Vec<Vec<f64>>,
    /// `A = B (M12 h2 / M22 - h1)` (eq. (11)).
    pub a: Vec<f64>,
    /// The potential energy `F`.
    pub f: f64,
    /// The total energy `E = 1/2 qd' M qd + F`.
    pub e: f64,
}

impl Model {
    /// Evaluates every term at `(q1, q2, q1dot, q2dot)` with the default parameters.
    /// Returns `None` if the lengths are wrong.
    pub fn evaluate(&self, q1: &[f64], q2: f64, q1dot: &[f64], q2dot: f64) -> Option<Evaluated> {
        let defaults: Vec<f64> = self.params.iter().map(|p| p.value).collect();
        self.evaluate_with(&defaults, q1, q2, q1dot, q2dot)
    }

    /// Like [`Model::evaluate`], with the physical parameters `params` in declaration order.
    pub fn evaluate_with(
        &self,
        params: &[f64],
        q1: &[f64],
        q2: f64,
        q1dot: &[f64],
        q2dot: f64,
    ) -> Option<Evaluated> {
        let na = self.n_active();
        if q1.len() != na || q1dot.len() != na || params.len() != self.params.len() {
            return None;
        }
        let mut v = self.values_for(params);
        let q: Vec<f64> = q1.iter().copied().chain([q2]).collect();
        let qd: Vec<f64> = q1dot.iter().copied().chain([q2dot]).collect();
        self.set_state(&mut v, &q, &qd);
        let g = &self.graph;
        let m = self.eval_m(&v);
        let h = g.eval_many(&self.h, &v);
        let flat: Vec<Id> = self.b.iter().flatten().copied().collect();
        let b = g
            .eval_many(&flat, &v)
            .chunks(na)
            .map(|r| r.to_vec())
            .collect();
        let a = g.eval_many(&self.a, &v);
        Some(Evaluated {
            m11: (0..na)
                .map(|i| (0..na).map(|j| m[(i, j)]).collect())
                .collect(),
            m12: (0..na).map(|i| m[(i, na)]).collect(),
            m22: m[(na, na)],
            h1: h[..na].to_vec(),
            h2: h[na],
            b,
            a,
            f: g.eval(self.f, &v),
            e: g.eval(self.e, &v),
        })
    }
}
