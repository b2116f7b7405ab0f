//! Condition (i) of Theorem 2 bounded over every `q` of the box, not only at grid points,
//! by bisection with a Lipschitz bound (what [`crate::tune`] requires of its candidates).
//!
//! **The quantity.** For diagonal `Kd > 0` write `D = Kd^{-1/2}`, `S(q) = B^{-1}(q)` and
//! `P(q) = Ke (Edes - F(q)) D S(q) D`. Condition (i) asks that `Kd + Ke (E - Edes) S(q)` be
//! positive definite for every reachable `(q, qdot)`. Since `S > 0` and `E >= F(q)` (the
//! kinetic energy is `>= 0`), the matrix is smallest at `E = F(q)`, and
//! `Kd + Ke (F - Edes) S = D^{-1} (I - P) D^{-1}`; so (i) holds exactly when
//! `rho = sup_q lambda_max(P(q)) < 1`. With a relative margin `m`, we require `rho <= 1 - m`,
//! which gives `Kd + Ke (F - Edes) S >= m Kd`, i.e. the smallest eigenvalue of (i) is at
//! least `m lambda_min(Kd)` everywhere (what `check-gains` re-checks on its own grid).
//! The Sect. 4.2 bound is the special case that bounds `Edes - F` and `lambda_max(S)`
//! separately over the box and `D` by `lambda_min(Kd)`; `rho` never exceeds it.
//!
//! **The bound on a cell.** For `q` in a cell with centre `c` and half-widths `r_k`, Weyl's
//! inequality (`lambda_max` is 1-Lipschitz in the spectral norm) and the mean-value theorem
//! give `lambda_max(P(q)) <= lambda_max(P(c)) + sum_k L_k r_k` with
//! `L_k >= sup_q ||dP/dq_k||_2`. From the product rule and `||D X D|| <= ||X|| / min Kd`,
//! `||dP/dq_k|| <= (Ke / min Kd) (|dF/dq_k| ||S|| + |Edes - F| ||dS/dq_k||)`, so
//! `L_k = (Ke / min Kd) G_k` with `G_k` independent of the gains, computed once per system
//! ([`Lipschitz::new`]). Bisection splits every cell whose upper bound exceeds `1 - m`
//! along the axis with the largest `L_k r_k`; it stops with a certificate when every leaf's
//! upper bound is at most `1 - m`, with a violation when a centre has
//! `lambda_max(P(c)) > 1 - m` (a point where the condition with margin fails), and
//! undecided past a cell budget (counted as not certified). A bisection that certifies
//! cannot miss a violation anywhere in the box, provided `G_k` bounds the gradient.
//!
//! **What is not proven.** `G_k` is the largest value of the gradient bound over a grid
//! (`dF/dq` exactly from `h(q, 0)`, `dS/dq` by central differences), times a safety factor
//! of 2; the generated code is plain `f64` and has no interval extension, so this supremum
//! is measured, not proven. The factor covers the gradient bound's variation between grid
//! points when that variation is below 100% of its maximum over a grid cell, which holds
//! for the systems here (trigonometric polynomials of low degree sampled at 24 points per
//! period) but is an assumption in general. The box is that of [`crate::conditions`]:
//! `q1` in `[-pi, pi]^N` (revolute active joints), `q2` in `[-3 pi/2, pi/2]`.

use crate::levelset::{b_inverse, Gains};
use crate::linalg::sym_eigenvalues;
use crate::state::{Q2_HIGH, Q2_LOW};
use dynamics_api::{Matrix, System, Vector};
use std::f64::consts::PI;

/// Safety factor on the measured supremum of the gradient bound.
pub const SAFETY: f64 = 2.0;

/// The gain-independent Lipschitz factors `G_k` of `P` and the box they hold on.
#[derive(Debug, Clone, PartialEq)]
pub struct Lipschitz {
    /// `G_k`, one per coordinate (`q1..`, `q2`).
    pub g: Vec<f64>,
    /// Lower and upper ends of the box per coordinate.
    pub lo: Vec<f64>,
    /// Upper ends of the box.
    pub hi: Vec<f64>,
    /// `Edes`.
    pub e_des: f64,
}

fn s_and_f<const N: usize, S: System<N>>(s: &S, q: &[f64]) -> (Matrix<N>, f64) {
    let q1 = Vector::<N>::from_fn(|i, _| q[i]);
    let t = s.terms(&q1, q[N], &Vector::zeros(), 0.0);
    (b_inverse(&t), t.potential)
}

fn spectral<const N: usize>(m: &Matrix<N>) -> f64 {
    sym_eigenvalues(&m.symmetrize())
        .iter()
        .fold(0.0f64, |a, v| a.max(v.abs()))
}

trait Symmetrize {
    fn symmetrize(&self) -> Self;
}

impl<const N: usize> Symmetrize for Matrix<N> {
    fn symmetrize(&self) -> Self {
        (self + self.transpose()) * 0.5
    }
}

impl Lipschitz {
    /// `G_k` from a grid of `points` per axis (fewer for many coordinates, at most about
    /// 100 000 points), times [`SAFETY`].
    pub fn new<const N: usize, S: System<N>>(s: &S, e_des: f64, points: usize) -> Self {
        let mut lo = vec![-PI; N];
        lo.push(Q2_LOW);
        let mut hi = vec![PI; N];
        hi.push(Q2_HIGH);
        let m = crate::conditions::points_for::<N>(points, 100_000);
        let dims = N + 1;
        let mut g = vec![0.0f64; dims];
        let total = m.pow(dims as u32);
        let mut q = vec![0.0; dims];
        for idx in 0..total {
            let mut r = idx;
            for k in 0..dims {
                q[k] = lo[k] + (hi[k] - lo[k]) * (r % m) as f64 / (m - 1) as f64;
                r /= m;
            }
            let q1 = Vector::<N>::from_fn(|i, _| q[i]);
            let t = s.terms(&q1, q[N], &Vector::zeros(), 0.0);
            let sm = b_inverse(&t);
            let s_norm = spectral(&sm);
            let de = (e_des - t.potential).abs();
            for k in 0..dims {
                let df = if k < N { t.h1[k] } else { t.h2 };
                let h = 1e-5 * (1.0 + q[k].abs());
                let mut qp = q.clone();
                qp[k] += h;
                let mut qm = q.clone();
                qm[k] -= h;
                let ds = (s_and_f::<N, S>(s, &qp).0 - s_and_f::<N, S>(s, &qm).0) / (2.0 * h);
                let bound = df.abs() * s_norm + de * spectral(&ds);
                if bound.is_finite() {
                    g[k] = g[k].max(bound);
                } else {
                    g[k] = f64::INFINITY;
                }
            }
        }
        for v in &mut g {
            *v *= SAFETY;
        }
        Self { g, lo, hi, e_des }
    }
}

/// The outcome of the bisection for one gain set.
#[derive(Debug, Clone, PartialEq)]
pub struct Bound {
    /// `1 - m`: the level `rho` had to stay under.
    pub target: f64,
    /// The largest `lambda_max(P)` seen at a cell centre (a lower bound on `rho`).
    pub rho_seen: f64,
    /// Where.
    pub at: Vec<f64>,
    /// The largest upper bound over the leaves (an upper bound on `rho` when certified).
    pub rho_upper: f64,
    /// Cells evaluated.
    pub cells: usize,
    /// Every leaf's bound is at most the target.
    pub certified: bool,
}

impl Bound {
    /// The certified relative margin `1 - rho_upper` (meaningful when certified).
    pub fn margin(&self) -> f64 {
        1.0 - self.rho_upper
    }
    /// The margin at the worst centre seen, `1 - rho_seen`.
    pub fn margin_seen(&self) -> f64 {
        1.0 - self.rho_seen
    }
}

/// `lambda_max(P(q))` for the gains.
pub fn rho_at<const N: usize, S: System<N>>(s: &S, g: &Gains<N>, e_des: f64, q: &[f64]) -> f64 {
    let (sm, f) = s_and_f::<N, S>(s, q);
    let d = g.kd.map(|v| 1.0 / v.sqrt());
    let p = Matrix::<N>::from_fn(|i, j| g.ke * (e_des - f) * d[i] * sm[(i, j)] * d[j]);
    sym_eigenvalues(&p.symmetrize())[N - 1]
}

/// Bisection of the box (see the module documentation) with `start` cells per axis at first
/// and at most `max_cells` cells; `margin` is the relative margin `m`.
pub fn bound_condition_i<const N: usize, S: System<N>>(
    s: &S,
    lip: &Lipschitz,
    g: &Gains<N>,
    margin: f64,
    start: usize,
    max_cells: usize,
) -> Bound {
    let dims = N + 1;
    let target = 1.0 - margin;
    let scale = g.ke / g.kd.min();
    let l: Vec<f64> = lip.g.iter().map(|v| v * scale).collect();
    let start = start.max(1);
    let mut stack: Vec<(Vec<f64>, Vec<f64>)> = Vec::new();
    let total = start.pow(dims as u32);
    for idx in 0..total {
        let mut r = idx;
        let mut c = vec![0.0; dims];
        let mut h = vec![0.0; dims];
        for k in 0..dims {
            let w = (lip.hi[k] - lip.lo[k]) / start as f64;
            c[k] = lip.lo[k] + w * ((r % start) as f64 + 0.5);
            h[k] = 0.5 * w;
            r /= start;
        }
        stack.push((c, h));
    }
    let mut out = Bound {
        target,
        rho_seen: f64::NEG_INFINITY,
        at: vec![],
        rho_upper: f64::NEG_INFINITY,
        cells: 0,
        certified: true,
    };
    while let Some((c, h)) = stack.pop() {
        out.cells += 1;
        let val = rho_at(s, g, lip.e_des, &c);
        if !val.is_finite() || val > target {
            out.rho_seen = if val.is_finite() { val } else { f64::INFINITY };
            out.at = c;
            out.rho_upper = f64::INFINITY;
            out.certified = false;
            return out;
        }
        if val > out.rho_seen {
            out.rho_seen = val;
            out.at = c.clone();
        }
        let spread: Vec<f64> = l.iter().zip(&h).map(|(a, b)| a * b).collect();
        let ub = val + spread.iter().sum::<f64>();
        if ub <= target {
            out.rho_upper = out.rho_upper.max(ub);
            continue;
        }
        if out.cells + stack.len() >= max_cells {
            out.rho_upper = f64::INFINITY;
            out.certified = false;
            return out;
        }
        let k = (0..dims)
            .max_by(|&a, &b| spread[a].total_cmp(&spread[b]))
            .unwrap_or(0);
        let mut h2 = h.clone();
        h2[k] *= 0.5;
        let mut lo = c.clone();
        lo[k] -= h2[k];
        let mut hi = c;
        hi[k] += h2[k];
        stack.push((lo, h2.clone()));
        stack.push((hi, h2));
    }
    out
}
