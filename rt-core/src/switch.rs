//! The catch on plain data: the linear law `u = u_eq - K (x - x_eq)`, the basin's quadratic
//! cost `e' S e`, and the switching rule's test, as functions that `controller`'s
//! `LinearLaw`, `Basin` and `SwitchRule` (which hold their matrices on the heap) call too, and
//! as the `Copy` types ([`Gain`], [`Quadratic`], [`SwitchTest`]) the core's configuration holds
//! them in (row-major arrays of the largest size, [`crate::MAX_STATE`] columns at most).

use crate::state::{wrap_angle, State};
use crate::{MAX_ACTIVE, MAX_STATE};
use dynamics_api::Vector;

/// The energy criterion of the scale-free rule: `|E - Edes| <= tol`, `tol = eps_E E_swing`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EnergyWindow {
    /// `Edes`.
    pub e_des: f64,
    /// `E_swing = Edes - min F`.
    pub e_swing: f64,
    /// Largest `|E - Edes|` (J).
    pub tol: f64,
}

/// `u_eq - K e`, `e = x - x_eq` in the order of (18) with the passive angle wrapped, `K`
/// given entry by entry (`k(i, j)`, `N x (2N + 2)`); no allocation.
#[inline]
pub fn linear_input<const N: usize>(
    k: impl Fn(usize, usize) -> f64,
    x_eq: &State<N>,
    u_eq: &Vector<N>,
    x: &State<N>,
) -> Vector<N> {
    let mut d = x.add_scaled(-1.0, x_eq);
    d.q2 = wrap_angle(d.q2);
    let mut du = Vector::<N>::zeros();
    for (j, ej) in d.components().enumerate() {
        for i in 0..N {
            du[i] += k(i, j) * ej;
        }
    }
    u_eq - du
}

/// The error `e = x - x_eq` in the order of (18), passive angle wrapped (the first `2N + 2`
/// entries).
pub fn quadratic_error<const N: usize>(x_eq: &State<N>, x: &State<N>) -> [f64; 64] {
    let mut e = [0.0; 64];
    for i in 0..N {
        e[i] = x.q1[i] - x_eq.q1[i];
        e[N + 1 + i] = x.q1dot[i] - x_eq.q1dot[i];
    }
    e[N] = wrap_angle(x.q2 - x_eq.q2);
    e[2 * N + 1] = x.q2dot - x_eq.q2dot;
    e
}

/// `e' S e` at `x`, `S` row-major `(2N + 2) x (2N + 2)` in `s`; no allocation.
pub fn quadratic_cost<const N: usize>(s: &[f64], x_eq: &State<N>, x: &State<N>) -> f64 {
    let n = 2 * N + 2;
    let e = quadratic_error(x_eq, x);
    let mut c = 0.0;
    for i in 0..n {
        let row = &s[i * n..(i + 1) * n];
        let mut r = 0.0;
        for j in 0..n {
            r += row[j] * e[j];
        }
        c += e[i] * r;
    }
    c
}

/// The linear law `u = u_eq - K (x - x_eq)` with `K` in a fixed array.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gain<const N: usize> {
    /// `K`, row-major `N x (2N + 2)` in the first `N (2N + 2)` entries.
    pub k: [f64; MAX_ACTIVE * MAX_STATE],
    /// The equilibrium state.
    pub x_eq: State<N>,
    /// The equilibrium input.
    pub u_eq: Vector<N>,
}

impl<const N: usize> Gain<N> {
    /// The law of gain `k(i, j)` about `(x_eq, u_eq)`; `None` when `N` exceeds
    /// [`MAX_ACTIVE`].
    pub fn new(k: impl Fn(usize, usize) -> f64, x_eq: State<N>, u_eq: Vector<N>) -> Option<Self> {
        if N > MAX_ACTIVE {
            return None;
        }
        let n = 2 * N + 2;
        let mut a = [0.0; MAX_ACTIVE * MAX_STATE];
        for i in 0..N {
            for j in 0..n {
                a[i * n + j] = k(i, j);
            }
        }
        Some(Self { k: a, x_eq, u_eq })
    }

    /// The input at `x`.
    pub fn input(&self, x: &State<N>) -> Vector<N> {
        let n = 2 * N + 2;
        linear_input(
            |i, j| self.k.get(i * n + j).copied().unwrap_or(0.0),
            &self.x_eq,
            &self.u_eq,
            x,
        )
    }
}

/// The basin `e' S e <= rho` with `S` in a fixed array.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Quadratic<const N: usize> {
    /// The equilibrium.
    pub x_eq: State<N>,
    /// `S`, row-major `(2N + 2) x (2N + 2)` in the first `(2N + 2)^2` entries.
    pub s: [f64; MAX_STATE * MAX_STATE],
    /// The level `rho`.
    pub rho: f64,
}

impl<const N: usize> Quadratic<N> {
    /// The set of `S` (row-major, `(2N + 2)^2` entries) at `rho`; `None` when `s` has another
    /// length or `N` exceeds [`MAX_ACTIVE`].
    pub fn new(x_eq: State<N>, s: &[f64], rho: f64) -> Option<Self> {
        let n = 2 * N + 2;
        if N > MAX_ACTIVE || s.len() != n * n {
            return None;
        }
        let mut a = [0.0; MAX_STATE * MAX_STATE];
        a[..n * n].copy_from_slice(s);
        Some(Self { x_eq, s: a, rho })
    }

    /// `e' S e / rho`: at most 1 inside the set.
    pub fn ratio(&self, x: &State<N>) -> f64 {
        let n = 2 * N + 2;
        quadratic_cost(&self.s[..n * n], &self.x_eq, x) / self.rho
    }
}

/// The switching rule's criteria but the basin's (which the caller evaluates and passes in).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SwitchTest<const N: usize> {
    /// The upright active coordinates.
    pub upright_q1: Vector<N>,
    /// The upright passive angle.
    pub upright_q2: f64,
    /// Largest wrapped passive-angle error at the switch (`f64::INFINITY`: not checked).
    pub angle_tol: f64,
    /// Largest `max_i |q1_i - q1_up,i|` at the switch (`f64::INFINITY`: not checked).
    pub q1_tol: f64,
    /// The energy window at the switch.
    pub energy: Option<EnergyWindow>,
    /// Largest `V` at the switch (the paper's rule).
    pub v_max: Option<f64>,
    /// False when the energy window is kept for reports only (the basin rule).
    pub energy_switch: bool,
}

impl<const N: usize> SwitchTest<N> {
    /// The largest of the criteria's ratios `measure / tolerance` (the rule holds when it is at
    /// most 1); `basin` is the basin criterion's `e' S e / (level rho)` when the rule has one.
    pub fn ratio(&self, energy: f64, v: f64, x: &State<N>, basin: Option<f64>) -> f64 {
        let mut r = if self.angle_tol.is_finite() {
            wrap_angle(x.q2 - self.upright_q2).abs() / self.angle_tol
        } else {
            0.0
        };
        if self.q1_tol.is_finite() {
            r = r.max((x.q1 - self.upright_q1).amax() / self.q1_tol);
        }
        if let Some(w) = self.energy.filter(|_| self.energy_switch) {
            r = r.max((energy - w.e_des).abs() / w.tol);
        }
        if let Some(b) = basin {
            r = r.max(b);
        }
        if let Some(v_max) = self.v_max {
            r = r.max(v / v_max);
        }
        r
    }
}

/// The basin criterion in the core's configuration: switch at `e' S e <= level rho`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BasinTest<const N: usize> {
    /// The basin.
    pub basin: Quadratic<N>,
    /// The fraction of `rho` at which to switch (`f64::INFINITY`: the basin only decides when
    /// a caught run is lost).
    pub level: f64,
}

/// The switching rule in the core's configuration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Switch<const N: usize> {
    /// The criteria but the basin.
    pub test: SwitchTest<N>,
    /// The basin criterion, if any.
    pub basin: Option<BasinTest<N>>,
}

impl<const N: usize> Switch<N> {
    /// True when the rule is the basin rule (switches on the basin alone, from any mode).
    pub fn is_basin(&self) -> bool {
        self.basin.as_ref().is_some_and(|b| b.level.is_finite())
    }

    /// True when the rule holds.
    pub fn holds(&self, energy: f64, v: f64, x: &State<N>) -> bool {
        let basin = self
            .basin
            .as_ref()
            .filter(|b| b.level.is_finite())
            .map(|b| b.basin.ratio(x) / b.level);
        1.0 - self.test.ratio(energy, v, x, basin) >= 0.0
    }
}
