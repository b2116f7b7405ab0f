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
//!
//! **Where a run can go.** The paper asks (i) for all `q` and `qdot`; its proof needs it only
//! on the states a run reaches, which stay in `{V <= V(x0)}` ([`Sublevel`],
//! [`bound_condition_i_on`]): a smaller set, on which gains with a larger `Ke` (what a wrong
//! model asks for on a rig) can hold where the literal condition fails.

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
    rho_capped(s, g, e_des, q, f64::INFINITY)
}

/// `lambda_max(P(q))` with `Edes - F(q)` taken at most `cap`: the deepest energy deficit a
/// state at `q` can have in a [`Sublevel`].
fn rho_capped<const N: usize, S: System<N>>(
    s: &S,
    g: &Gains<N>,
    e_des: f64,
    q: &[f64],
    cap: f64,
) -> f64 {
    let (sm, f) = s_and_f::<N, S>(s, q);
    let deficit = (e_des - f).min(cap);
    let d = g.kd.map(|v| 1.0 / v.sqrt());
    let p = Matrix::<N>::from_fn(|i, j| g.ke * deficit * d[i] * sm[(i, j)] * d[j]);
    sym_eigenvalues(&p.symmetrize())[N - 1]
}

/// The part of the box a run of the law from `x0` can reach: the sublevel set `{V <= V(x0)}`
/// of the Lyapunov-like function (15), `V = 1/2 (dq1' Kp dq1 + q1dot' Kd q1dot + Ke (E -
/// Edes)^2)` with `dq1 = q1 - q1*` (not wrapped).
///
/// Theorem 2's proof has `V` non-increasing along a run (`Vdot <= 0` off the braking set,
/// negative jumps on it, resets leave it unchanged), so a run from `x0` stays where
/// `V <= V(x0)`: at a configuration with `dq1' Kp dq1 <= 2 V(x0)` the energy deficit is
/// `Edes - E <= sqrt((2 V(x0) - dq1' Kp dq1) / Ke)`, and no state of the set has a larger
/// `dq1`. Condition (i) is needed only there; the paper states it for all `q` and `qdot`,
/// which is the case `V(x0) = inf`. What this does not cover: a start whose `V` is raised
/// before the law runs (the rig's excitation hands over only once `V` is below its value at
/// rest, so `V(rest)` covers it), an energy target moved by the rig's outer loop (`V` is taken
/// at the nominal target), and a plant unlike the model.
#[derive(Debug, Clone, PartialEq)]
pub struct Sublevel {
    /// `V(x0)`.
    pub v0: f64,
    /// `q1*`, the set's centre in the active coordinates.
    pub centre: Vec<f64>,
    /// `Kp`.
    pub kp: Vec<f64>,
    /// `Ke`.
    pub ke: f64,
    /// `sqrt(2 V(x0) / Kp_j)`: the largest `|q1_j - q1*_j|` in the set.
    pub half: Vec<f64>,
    /// `sqrt(2 V(x0) / Ke)`: the largest `Edes - E` in the set.
    pub deficit: f64,
}

impl Sublevel {
    /// The set `{V <= v0}` for the gains and the upright's active coordinates `q1_up`;
    /// `None` when `v0` is negative or not finite or a gain is not positive and finite.
    pub fn new<const N: usize>(g: &Gains<N>, q1_up: &Vector<N>, v0: f64) -> Option<Self> {
        let positive = |v: f64| v.is_finite() && v > 0.0;
        let usable = v0.is_finite() && v0 >= 0.0 && positive(g.ke);
        if !usable || !g.kp.iter().all(|k| positive(*k)) {
            return None;
        }
        Some(Self {
            v0,
            centre: q1_up.iter().copied().collect(),
            kp: g.kp.iter().copied().collect(),
            ke: g.ke,
            half: g.kp.iter().map(|k| (2.0 * v0 / k).sqrt()).collect(),
            deficit: (2.0 * v0 / g.ke).sqrt(),
        })
    }

    /// The largest energy deficit at active coordinates `q1` (the first `N` of `q`), or
    /// `None` outside the set.
    pub fn deficit_at(&self, q1: &[f64]) -> Option<f64> {
        let used: f64 = (0..self.kp.len())
            .map(|j| self.kp[j] * (q1[j] - self.centre[j]).powi(2))
            .sum();
        let rest = 2.0 * self.v0 - used;
        (rest >= 0.0).then(|| (rest / self.ke).sqrt())
    }

    /// The largest energy deficit over a cell (centre `c`, half-widths `h`): the deficit at
    /// the cell's point nearest `q1*`, or `None` when the cell misses the set.
    fn deficit_on_cell(&self, c: &[f64], h: &[f64]) -> Option<f64> {
        let near: Vec<f64> = (0..self.kp.len())
            .map(|j| self.centre[j].clamp(c[j] - h[j], c[j] + h[j]))
            .collect();
        self.deficit_at(&near)
    }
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
    bound_condition_i_on(s, lip, g, margin, start, max_cells, None)
}

/// [`bound_condition_i`] on the states of a [`Sublevel`] (the whole box with `None`).
///
/// The cells cover `|q1_j - q1*_j| <= sqrt(2 V(x0) / Kp_j)` (more than a period where that
/// is wider than `pi`: the revolute joints' terms are periodic, so the factors `G_k` hold
/// there too); a cell that misses the set is dropped. On a cell, `lambda_max(P)` is bounded
/// with `Edes - F` capped at the cell's largest deficit ([`Sublevel`]): `lambda_max` grows
/// with the deficit, and capping at a constant keeps `|Edes - F|` no larger and the cap's
/// composition 1-Lipschitz, so the cell's bound still holds with the same `G_k`. A violation
/// is reported only at a cell centre inside the set, with that centre's own deficit: a
/// state of the set where (i) fails.
pub fn bound_condition_i_on<const N: usize, S: System<N>>(
    s: &S,
    lip: &Lipschitz,
    g: &Gains<N>,
    margin: f64,
    start: usize,
    max_cells: usize,
    region: Option<&Sublevel>,
) -> Bound {
    let dims = N + 1;
    let (mut lo, mut hi) = (lip.lo.clone(), lip.hi.clone());
    if let Some(r) = region {
        for k in 0..N {
            lo[k] = r.centre[k] - r.half[k];
            hi[k] = r.centre[k] + r.half[k];
        }
    }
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
            let w = (hi[k] - lo[k]) / start as f64;
            c[k] = lo[k] + w * ((r % start) as f64 + 0.5);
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
        // In a sublevel set: the cell's largest deficit bounds it (the eigenvalue grows with
        // the deficit where it is positive), and only its centre's own deficit, a state of
        // the set, can show a violation.
        let (cap_cell, cap_centre) = match region {
            None => (f64::INFINITY, Some(f64::INFINITY)),
            Some(r) => match r.deficit_on_cell(&c, &h) {
                None => continue,
                Some(d) => (d, r.deficit_at(&c)),
            },
        };
        out.cells += 1;
        let val = match cap_centre {
            Some(cap) => rho_capped(s, g, lip.e_des, &c, cap),
            None => f64::NEG_INFINITY,
        };
        if val.is_nan() || val > target {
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
        let at_cap = if cap_centre == Some(cap_cell) {
            val
        } else {
            rho_capped(s, g, lip.e_des, &c, cap_cell)
        };
        if at_cap.is_nan() {
            out.rho_upper = f64::INFINITY;
            out.certified = false;
            return out;
        }
        let ub = at_cap + spread.iter().sum::<f64>();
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
