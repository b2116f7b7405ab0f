//! The conditions of Theorem 2, checked numerically, with the margins by which they hold.
//!
//! * (i) `Kd + Ke (E - Edes) B^-1(q)` positive definite: along a trajectory (see
//!   [`crate::sim::Summary::min_cond_i`]), pointwise on a grid of `q` at the worst energy
//!   `E = F(q)` (the matrix grows with `E`, so this is the exact condition on the grid), and
//!   through the sufficient bound of Sect. 4.2,
//!   `lambda_min(Kd) / Ke > (Edes - min F) max_q lambda_max(B^-1(q))`.
//! * (ii) the constant solutions `q*` of `Kp q1 + Ke (F - Edes) dF/dq1 = 0`, `dF/dq2 = 0`
//!   (the paper's equations multiplied by `Ke (F - Edes)`), found by Newton's method from a
//!   grid of seeds; it holds when every solution off the level set has `q1* = 0`.
//! * (iii) `V(0)` below the smallest `V` at the spurious equilibria (`E* != Edes`).
//!
//! The grid assumes revolute active joints: `q1` in `[-pi, pi]^N`, `q2` in `[-3pi/2, pi/2]`.

use crate::levelset::{b_inverse, condition_i_eig, LevelSet};
use crate::linalg::sym_eigenvalues;
use crate::state::{State, Q2_HIGH, Q2_LOW};
use dynamics_api::{System, Vector};
use nalgebra::{DMatrix, DVector};
use std::f64::consts::PI;
use std::fmt;

/// Result of condition (i) on the grid.
#[derive(Debug, Clone, PartialEq)]
pub struct ConditionI {
    /// Points per axis of the grid and the total.
    pub points_per_axis: usize,
    /// Total number of grid points.
    pub points: usize,
    /// `max_q lambda_max(B^-1(q))` and where.
    pub lambda_max_binv: f64,
    /// Where the maximum is.
    pub at_q: Vec<f64>,
    /// `min F` on the grid.
    pub min_f: f64,
    /// `lambda_min(Kd) / Ke` and `(Edes - min F) lambda_max(B^-1)`.
    pub bound_lhs: f64,
    /// `(Edes - min F) lambda_max(B^-1)`, the bound's right-hand side.
    pub bound_rhs: f64,
    /// `min_q lambda_min(Kd + Ke (F(q) - Edes) B^-1(q))` and where.
    pub pointwise_min: f64,
    /// Where the minimum is.
    pub pointwise_at: Vec<f64>,
}

impl ConditionI {
    /// The Sect. 4.2 sufficient bound holds.
    pub fn bound_holds(&self) -> bool {
        self.bound_lhs > self.bound_rhs
    }
    /// What the Sect. 4.2 bound says, in the words every report uses: it is a sufficient
    /// condition for (i), so not meeting it does not fail (i).
    pub fn bound_verdict(&self) -> &'static str {
        if self.bound_holds() {
            BOUND_MET
        } else {
            BOUND_NOT_MET
        }
    }
    /// The condition itself holds at every grid point.
    pub fn pointwise_holds(&self) -> bool {
        self.pointwise_min > 0.0
    }
}

/// One constant solution `q*` of condition (ii).
#[derive(Debug, Clone, PartialEq)]
pub struct Equilibrium {
    /// `q1*`.
    pub q1: Vec<f64>,
    /// `q2*`.
    pub q2: f64,
    /// `E* = F(q*)`.
    pub energy: f64,
    /// `V` at rest at `q*`.
    pub v: f64,
}

/// Result of conditions (ii) and (iii).
#[derive(Debug, Clone, PartialEq)]
pub struct ConditionII {
    /// Search box half-widths for `q1` (from the bound `|q1_i| <= Ke max|F - Edes| max|dF/dq1_i| / Kp_i`).
    pub q1_box: Vec<f64>,
    /// Seeds tried.
    pub seeds: usize,
    /// Solutions with `E* != Edes`.
    pub spurious: Vec<Equilibrium>,
    /// Solutions on the level set (`E* = Edes`).
    pub on_level_set: Vec<Equilibrium>,
    /// The upright's active coordinates, about which `V` is taken.
    pub q1_up: Vec<f64>,
}

impl ConditionII {
    /// Every spurious solution has `q1*` at the upright's (`q1* = 0` in the paper, whose
    /// upright has `q1 = 0`).
    pub fn holds(&self) -> bool {
        self.spurious.iter().all(|e| {
            e.q1.iter()
                .zip(&self.q1_up)
                .all(|(v, u)| (v - u).abs() < 1e-8)
        })
    }
}

/// The whole report.
#[derive(Debug, Clone, PartialEq)]
pub struct Report {
    /// Condition (i).
    pub i: ConditionI,
    /// Condition (ii).
    pub ii: ConditionII,
    /// `V(0)`.
    pub v0: f64,
    /// Smallest `V` over the spurious equilibria (infinite if none).
    pub v_spurious_min: f64,
    /// Smallest eigenvalue of condition (i) along a trajectory, if one was given.
    pub trajectory: Option<(f64, f64)>,
}

impl Report {
    /// Condition (iii).
    pub fn iii_holds(&self) -> bool {
        self.v0 < self.v_spurious_min
    }
}

fn grid_axis(lo: f64, hi: f64, m: usize) -> impl Iterator<Item = f64> {
    (0..m).map(move |i| lo + (hi - lo) * i as f64 / (m - 1).max(1) as f64)
}

/// Visits every point of a grid with `m` points per axis over `|q1_j| <= half_j`,
/// `q2 in [Q2_LOW, Q2_HIGH]`.
pub(crate) fn for_grid<const N: usize>(
    half: &[f64; N],
    m: usize,
    f: &mut dyn FnMut(&Vector<N>, f64),
) {
    for_grid_about(&Vector::zeros(), half, m, f)
}

/// [`for_grid`] over `|q1_j - centre_j| <= half_j`.
pub(crate) fn for_grid_about<const N: usize>(
    centre: &Vector<N>,
    half: &[f64; N],
    m: usize,
    f: &mut dyn FnMut(&Vector<N>, f64),
) {
    let total = m.pow(N as u32);
    for idx in 0..total {
        let mut q1 = *centre;
        let mut r = idx;
        for (j, h) in half.iter().enumerate() {
            let k = r % m;
            r /= m;
            q1[j] += -h + 2.0 * h * k as f64 / (m - 1).max(1) as f64;
        }
        for q2 in grid_axis(Q2_LOW, Q2_HIGH, m) {
            f(&q1, q2);
        }
    }
}

fn grad<const N: usize, S: System<N>>(s: &S, q1: &Vector<N>, q2: f64) -> (Vector<N>, f64) {
    let t = s.terms(q1, q2, &Vector::zeros(), 0.0);
    (t.h1, t.h2)
}

/// Points per axis so that `m^(N+1)` stays below `budget`.
pub fn points_for<const N: usize>(wanted: usize, budget: usize) -> usize {
    let mut m = wanted.max(2);
    while m > 2 && (m as f64).powi(N as i32 + 1) > budget as f64 {
        m -= 1;
    }
    m
}

/// Condition (i) on a grid with `m` points per axis.
pub fn condition_i<const N: usize, S: System<N>>(s: &S, ls: &LevelSet<N>, m: usize) -> ConditionI {
    let half = [PI; N];
    let mut lmax = f64::NEG_INFINITY;
    let mut at_q = vec![];
    let mut min_f = f64::INFINITY;
    let mut pmin = f64::INFINITY;
    let mut pat = vec![];
    let mut points = 0;
    for_grid(&half, m, &mut |q1, q2| {
        points += 1;
        let t = s.terms(q1, q2, &Vector::zeros(), 0.0);
        let binv = b_inverse(&t);
        let e = sym_eigenvalues(&binv);
        let top = e[N - 1];
        let mut q: Vec<f64> = q1.iter().copied().collect();
        q.push(q2);
        if top > lmax {
            lmax = top;
            at_q = q.clone();
        }
        min_f = min_f.min(t.potential);
        let c = condition_i_eig(&ls.gains, t.potential - ls.e_des, &binv);
        if c < pmin {
            pmin = c;
            pat = q;
        }
    });
    let kd_min = ls.gains.kd.min();
    ConditionI {
        points_per_axis: m,
        points,
        lambda_max_binv: lmax,
        at_q,
        min_f,
        bound_lhs: kd_min / ls.gains.ke,
        bound_rhs: (ls.e_des - min_f) * lmax,
        pointwise_min: pmin,
        pointwise_at: pat,
    }
}

/// Condition (ii): the constant solutions, by Newton from `seeds_per_axis` seeds per axis.
pub fn condition_ii<const N: usize, S: System<N>>(
    s: &S,
    ls: &LevelSet<N>,
    f_range: (f64, f64),
    grad_q1_max: &[f64; N],
    seeds_per_axis: usize,
) -> ConditionII {
    let g = &ls.gains;
    let fdev = (f_range.0 - ls.e_des)
        .abs()
        .max((f_range.1 - ls.e_des).abs());
    let mut half = [0.0; N];
    for j in 0..N {
        half[j] = (1.05 * g.ke * fdev * grad_q1_max[j] / g.kp[j]).max(1e-3);
    }
    let resid = |x: &DVector<f64>| -> DVector<f64> {
        let q1 = Vector::<N>::from_fn(|i, _| x[i]);
        let (g1, g2) = grad(s, &q1, x[N]);
        let f = s.potential(&q1, x[N]);
        let mut r = DVector::zeros(N + 1);
        for i in 0..N {
            r[i] = g.kp[i] * (q1[i] - ls.q1_up[i]) + g.ke * (f - ls.e_des) * g1[i];
        }
        r[N] = g2;
        r
    };
    let mut sols: Vec<DVector<f64>> = Vec::new();
    let mut seeds = 0;
    for_grid_about(&ls.q1_up, &half, seeds_per_axis, &mut |q1, q2| {
        seeds += 1;
        let mut x = DVector::from_fn(N + 1, |i, _| if i < N { q1[i] } else { q2 });
        for _ in 0..60 {
            let r = resid(&x);
            let h = 1e-6;
            let mut jac = DMatrix::zeros(N + 1, N + 1);
            for j in 0..=N {
                let mut xp = x.clone();
                xp[j] += h;
                let mut xm = x.clone();
                xm[j] -= h;
                jac.set_column(j, &((resid(&xp) - resid(&xm)) / (2.0 * h)));
            }
            let Some(dx) = jac.lu().solve(&(-&r)) else {
                break;
            };
            // Damped step: at most 0.5 rad per iteration.
            let n = dx.amax();
            let dx = if n > 0.5 { dx * (0.5 / n) } else { dx };
            x += &dx;
            if dx.amax() < 1e-13 {
                break;
            }
        }
        let r = resid(&x);
        let inside = x[N] >= Q2_LOW - 1e-9 && x[N] <= Q2_HIGH + 1e-9;
        if r.amax() < 1e-10 && inside && !sols.iter().any(|y| (y - &x).amax() < 1e-6) {
            sols.push(x);
        }
    });
    let mut spurious = Vec::new();
    let mut on = Vec::new();
    for x in sols {
        let q1 = Vector::<N>::from_fn(|i, _| x[i]);
        let f = s.potential(&q1, x[N]);
        let dq = q1 - ls.q1_up;
        let v = 0.5 * (dq.dot(&g.kp.component_mul(&dq)) + g.ke * (f - ls.e_des).powi(2));
        let e = Equilibrium {
            q1: q1.iter().copied().collect(),
            q2: x[N],
            energy: f,
            v,
        };
        if (f - ls.e_des).abs() <= 1e-9 * ls.e_des.abs().max(1.0) {
            on.push(e);
        } else {
            spurious.push(e);
        }
    }
    spurious.sort_by(|a, b| a.q2.total_cmp(&b.q2));
    on.sort_by(|a, b| a.q2.total_cmp(&b.q2));
    ConditionII {
        q1_box: half.to_vec(),
        seeds,
        spurious,
        on_level_set: on,
        q1_up: ls.q1_up.iter().copied().collect(),
    }
}

/// Checks that `x0` is a start state condition (iii) can speak of: every component finite and
/// the passive angle inside the domain `D`, `-3 pi/2 < q2 < pi/2` (22), as `simulate` requires.
pub fn validate_x0<const N: usize>(x0: &State<N>) -> Result<(), crate::Error> {
    if let Some(index) = x0.to_vec().iter().position(|v| !v.is_finite()) {
        return Err(crate::Error::NonFiniteState {
            state: x0.to_string(),
            index,
        });
    }
    if !(Q2_LOW < x0.q2 && x0.q2 < Q2_HIGH) {
        return Err(crate::Error::OutsideDomain {
            state: x0.to_string(),
            q2: x0.q2,
        });
    }
    Ok(())
}

/// All three conditions for `x0`; `grid` points per axis (capped so the grid has at most
/// 200 000 points), `trajectory` the smallest eigenvalue seen along a run and its time.
pub fn check<const N: usize, S: System<N>>(
    s: &S,
    ls: &LevelSet<N>,
    x0: &State<N>,
    grid: usize,
    trajectory: Option<(f64, f64)>,
) -> Report {
    let m = points_for::<N>(grid, 200_000);
    let i = condition_i(s, ls, m);
    let (mut fmin, mut fmax) = (f64::INFINITY, f64::NEG_INFINITY);
    let mut gmax = [0.0f64; N];
    for_grid(&[PI; N], m, &mut |q1, q2| {
        let f = s.potential(q1, q2);
        fmin = fmin.min(f);
        fmax = fmax.max(f);
        let (g1, _) = grad(s, q1, q2);
        for j in 0..N {
            gmax[j] = gmax[j].max(g1[j].abs());
        }
    });
    let seeds = points_for::<N>(9, 20_000);
    let ii = condition_ii(s, ls, (fmin, fmax), &gmax, seeds);
    let t0 = x0.terms(s);
    let v0 = ls.v(&t0, x0);
    let v_spurious_min = ii
        .spurious
        .iter()
        .map(|e| e.v)
        .fold(f64::INFINITY, f64::min);
    Report {
        i,
        ii,
        v0,
        v_spurious_min,
        trajectory,
    }
}

/// The Sect. 4.2 bound's name in the reports: a sufficient condition for (i), not (i).
pub const BOUND_NAME: &str = "(i) Sect. 4.2 bound (sufficient only)";
/// [`ConditionI::bound_verdict`] when the bound is met.
pub const BOUND_MET: &str = "met";
/// [`ConditionI::bound_verdict`] when it is not: (i) may hold all the same.
pub const BOUND_NOT_MET: &str = "not met (this alone does not fail (i))";

fn yes(b: bool) -> &'static str {
    if b {
        "holds"
    } else {
        "FAILS"
    }
}

fn fmt_q(q: &[f64]) -> String {
    let v: Vec<String> = q.iter().map(|x| format!("{x:.4}")).collect();
    format!("[{}]", v.join(", "))
}

impl fmt::Display for Report {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let i = &self.i;
        writeln!(f, "Theorem 2 conditions")?;
        writeln!(
            f,
            "  grid: {} points per axis, {} points, q1 in [-pi, pi]^N, q2 in [-3pi/2, pi/2]",
            i.points_per_axis, i.points
        )?;
        writeln!(
            f,
            "  (i) pointwise on the grid at E = F(q): min eig = {:.6} at q = {}: {}",
            i.pointwise_min,
            fmt_q(&i.pointwise_at),
            yes(i.pointwise_holds())
        )?;
        writeln!(
            f,
            "  {BOUND_NAME}: lambda_min(Kd)/Ke = {:.6} vs (Edes - min F) max lambda_max(B^-1) = ({:.6}) x {:.6} (at q = {}) = {:.6}; margin {:+.6}: {}",
            i.bound_lhs,
            self.i.bound_rhs / i.lambda_max_binv,
            i.lambda_max_binv,
            fmt_q(&i.at_q),
            i.bound_rhs,
            i.bound_lhs - i.bound_rhs,
            i.bound_verdict()
        )?;
        if let Some((m, t)) = self.trajectory {
            writeln!(
                f,
                "  (i) along the trajectory: min eig = {m:.6} at t = {t:.4} s: {}",
                yes(m > 0.0)
            )?;
        }
        let ii = &self.ii;
        writeln!(
            f,
            "  (ii) {} seeds, q1 box half-widths {}: {} spurious solution(s), {} on the level set: {}",
            ii.seeds,
            fmt_q(&ii.q1_box),
            ii.spurious.len(),
            ii.on_level_set.len(),
            yes(ii.holds())
        )?;
        for e in &ii.spurious {
            writeln!(
                f,
                "       q1* = {}, q2* = {:.6}, E* = {:.6}, V* = {:.6}",
                fmt_q(&e.q1),
                e.q2,
                e.energy,
                e.v
            )?;
        }
        for e in &ii.on_level_set {
            writeln!(
                f,
                "       (level set) q1* = {}, q2* = {:.6}",
                fmt_q(&e.q1),
                e.q2
            )?;
        }
        write!(
            f,
            "  (iii) V(0) = {:.6} vs min V* = {:.6}; margin {:+.6}: {}",
            self.v0,
            self.v_spurious_min,
            self.v_spurious_min - self.v0,
            yes(self.iii_holds())
        )
    }
}
