//! Catching at the top: a linear law about the upright equilibrium (LQR from the
//! linearization of (9a)-(9b), or given gains such as the paper's `tau_s`), the rule that
//! decides when to switch to it, the default LQR weights, and what a run's catch came to.
//!
//! **Scale-free switching.** The law (23a) is homogeneous of degree zero in the gains: it
//! is unchanged when `Kp, Kd, Kc, Ke` are all multiplied by one factor, and so are the
//! brakings (the sign of (23b) does not change), while `V` (15) is multiplied by that
//! factor. The paper's rule `V <= 0.05` therefore changes with the gains' scale. The
//! scale-free rule ([`SwitchRule::scale_free`]) looks at the state only:
//! `|E - Edes| <= eps_E E_swing`, `|wrap(q2 - q2_up)| <= angle_tol` and
//! `max_i |q1_i - q1_up,i| <= q1_tol`, where `E_swing = Edes - min_q F(q)` is the energy the
//! swing-up must inject from the bottom (the size of the task, independent of where the
//! potential has its zero). Near the upright the energy window also bounds the
//! velocities: `1/2 qd' M qd = E - F(q) <= eps_E E_swing + (F_up - F(q))`.

use crate::basin::Basin;
use crate::levelset::{b_inverse, LevelSet};
use crate::lqr;
use crate::state::{wrap_angle, State, Q2_HIGH, Q2_LOW};
use crate::Error;
use dynamics_api::{System, Terms, Vector};
use nalgebra::{DMatrix, DVector};
use std::f64::consts::PI;
use underactuated_rt::switch::{linear_input, SwitchTest};

/// The relative tolerances of the scale-free switching rule.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tolerances {
    /// `eps_E`: largest `|E - Edes|` as a fraction of `E_swing = Edes - min F`.
    pub energy: f64,
    /// Largest wrapped passive-angle error (rad).
    pub angle: f64,
    /// Largest `|q1_i - q1_up,i|` (rad, or the unit of the active coordinate).
    pub q1: f64,
}

impl Default for Tolerances {
    /// `eps_E = 0.02`, 0.05 rad and 0.05. The paper's runs switch when the passive angle comes
    /// within 0.05 rad (its own angle tolerance) of the upright: at that instant the tiptoebot
    /// with (38) has `|E - Edes| = 4.4e-3 J = 6e-4 E_swing` and `|q1| ~ 2e-6`, the rotary
    /// pendulum with (48) `|E - Edes| = 1.1e-4 J = 5e-4 E_swing` and `|phi| = 1e-4`, so with
    /// these defaults both still switch by the angle, at the same instant as under `V <= 0.05`.
    fn default() -> Self {
        Self {
            energy: 0.02,
            angle: 0.05,
            q1: 0.05,
        }
    }
}

impl Tolerances {
    /// Checks that every tolerance is finite and positive.
    pub fn validate(&self) -> Result<(), Error> {
        crate::positive("switch energy tolerance", self.energy)?;
        crate::positive("switch angle tolerance", self.angle)?;
        crate::positive("switch q1 tolerance", self.q1)
    }
}

/// The energy criterion of the scale-free rule (defined in the real-time core).
pub use underactuated_rt::switch::EnergyWindow;

/// The basin criterion of a switching rule: switch when `e' S e <= level rho`.
#[derive(Debug, Clone, PartialEq)]
pub struct BasinSwitch<const N: usize> {
    /// The estimated basin of the linear law ([`crate::roa`]).
    pub basin: Basin<N>,
    /// The fraction of `rho` at which to switch (the safety factor); `f64::INFINITY` never
    /// blocks the switch (the basin then only decides when a caught run is lost).
    pub level: f64,
    /// The per-state check beyond the basin, if any.
    pub rollout: Option<Rollout>,
}

/// A per-state check beyond the sampled basin: from a state with `e' S e <= gate rho`, the
/// linear law is simulated on the controller's model (saturated at the torque limit) for
/// `horizon` seconds; the run switches there when that rollout ends at `e' S e <= level rho`
/// (inside the switching level of the basin, which the sampled estimate then covers) without
/// leaving `2 gate rho` or letting the passive angle fall more than `pi/4` from the upright
/// (what a held catch means in every report). It certifies the state at hand by the same means the estimate
/// certifies its samples (simulation of the full nonlinear model), so the switch can come on
/// the swing's first holdable pass although the ellipsoid is thin along it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rollout {
    /// The check is made inside `e' S e <= gate rho` only.
    pub gate: f64,
    /// Simulated seconds of each rollout.
    pub horizon: f64,
    /// Shortest simulated time between two rollouts of a run (s).
    pub period: f64,
}

impl Rollout {
    /// The default check for a basin whose estimate ran its samples for `horizon` seconds:
    /// gate `100 rho`, rollouts of that horizon (within [0.5, 10] s), one per 20 ms at most.
    pub fn for_horizon(horizon: f64) -> Self {
        Self {
            gate: 100.0,
            horizon: if horizon.is_finite() {
                horizon.clamp(0.5, 10.0)
            } else {
                2.0
            },
            period: 0.02,
        }
    }
}

/// The default safety factor of the basin rule: switch at `e' S e <= 0.5 rho`, half the level
/// that passed the sampled checks, so that a state between samples, or measured with noise,
/// still lies well inside what was checked.
pub const BASIN_SAFETY: f64 = 0.5;

/// When to switch to the linear law: every criterion that is set must hold. A criterion
/// set to `f64::INFINITY` (or `None`) is not checked.
#[derive(Debug, Clone, PartialEq)]
pub struct SwitchRule<const N: usize> {
    /// The upright active coordinates.
    pub upright_q1: Vector<N>,
    /// The upright passive angle.
    pub upright_q2: f64,
    /// Largest wrapped passive-angle error at the switch.
    pub angle_tol: f64,
    /// Largest `max_i |q1_i - q1_up,i|` at the switch.
    pub q1_tol: f64,
    /// The energy window at the switch.
    pub energy: Option<EnergyWindow>,
    /// Largest `V` at the switch (the paper's rule; depends on the gains' scale).
    pub v_max: Option<f64>,
    /// False when the energy window is kept for reports only (the basin rule).
    pub energy_switch: bool,
    /// The basin criterion, if any; with one the rule may switch from any mode.
    pub basin: Option<BasinSwitch<N>>,
}

impl<const N: usize> SwitchRule<N> {
    /// The rule of Sect. 5.4 about `upright_q2`: `V <= 0.05` and `|q2 - q2_up| <= 0.05`, the
    /// angle error wrapped into `(-pi, pi]` (so `-3 pi/2` and `pi/2` are the same upright).
    pub fn paper(upright_q2: f64) -> Self {
        Self {
            upright_q1: Vector::zeros(),
            upright_q2,
            angle_tol: 0.05,
            q1_tol: f64::INFINITY,
            energy: None,
            v_max: Some(0.05),
            energy_switch: true,
            basin: None,
        }
    }

    /// A rule that always holds (for runs that start caught).
    pub fn always(upright_q1: Vector<N>, upright_q2: f64) -> Self {
        Self {
            upright_q1,
            upright_q2,
            angle_tol: f64::INFINITY,
            q1_tol: f64::INFINITY,
            energy: None,
            v_max: None,
            energy_switch: true,
            basin: None,
        }
    }

    /// The basin rule: switch when `e' S e <= level rho` (from any mode), nothing else. The
    /// energy window of `reports` (if any) is kept for the reports' "near the level set" only.
    pub fn basin(reports: &Self, basin: Basin<N>, level: f64) -> Self {
        Self {
            upright_q1: basin.x_eq.q1,
            upright_q2: basin.x_eq.q2,
            angle_tol: f64::INFINITY,
            q1_tol: f64::INFINITY,
            energy: reports.energy,
            v_max: None,
            energy_switch: false,
            basin: Some(BasinSwitch {
                basin,
                level,
                rollout: None,
            }),
        }
    }

    /// This rule with a basin criterion added.
    pub fn with_basin(mut self, basin: Basin<N>, level: f64) -> Self {
        self.basin = Some(BasinSwitch {
            basin,
            level,
            rollout: None,
        });
        self
    }

    /// This basin rule with the per-state [`Rollout`] check (no effect on other rules).
    pub fn with_rollout(mut self, rollout: Rollout) -> Self {
        if let Some(b) = self.basin.as_mut() {
            b.rollout = Some(rollout);
        }
        self
    }

    /// The basin and its rollout check, when the rule has both.
    pub fn rollout(&self) -> Option<(&Basin<N>, Rollout)> {
        let b = self.basin.as_ref().filter(|b| b.level.is_finite())?;
        Some((&b.basin, b.rollout?))
    }

    /// True when the rule is the basin rule (switches on the basin alone, from any mode).
    pub fn is_basin(&self) -> bool {
        self.basin.as_ref().is_some_and(|b| b.level.is_finite())
    }

    /// The scale-free rule (see the module documentation) with `E_swing` given.
    pub fn scale_free(
        upright_q1: Vector<N>,
        upright_q2: f64,
        e_des: f64,
        e_swing: f64,
        tol: &Tolerances,
    ) -> Result<Self, Error> {
        tol.validate()?;
        crate::positive("E_swing = Edes - min F", e_swing)?;
        if !(e_des.is_finite()
            && upright_q2.is_finite()
            && upright_q1.iter().all(|v| v.is_finite()))
        {
            return Err(Error::BadParameter {
                name: "upright or Edes",
                value: e_des,
                why: "must be finite",
            });
        }
        Ok(Self {
            upright_q1,
            upright_q2,
            angle_tol: tol.angle,
            q1_tol: tol.q1,
            energy: Some(EnergyWindow {
                e_des,
                e_swing,
                tol: tol.energy * e_swing,
            }),
            v_max: None,
            energy_switch: true,
            basin: None,
        })
    }

    /// The scale-free rule for a system: `E_swing` from [`energy_swing`] on a grid.
    pub fn for_system<S: System<N>>(
        system: &S,
        upright_q1: Vector<N>,
        upright_q2: f64,
        e_des: f64,
        tol: &Tolerances,
    ) -> Result<Self, Error> {
        let e_swing = energy_swing(system, e_des);
        Self::scale_free(upright_q1, upright_q2, e_des, e_swing, tol)
    }

    /// The largest of the criteria's ratios `measure / tolerance` (the rule holds when it is
    /// at most 1).
    pub fn ratio(&self, energy: f64, v: f64, x: &State<N>) -> f64 {
        let basin = self
            .basin
            .as_ref()
            .filter(|b| b.level.is_finite())
            .map(|b| b.basin.ratio(x) / b.level);
        self.test().ratio(energy, v, x, basin)
    }

    /// The criteria but the basin's, as the real-time core checks them.
    pub fn test(&self) -> SwitchTest<N> {
        SwitchTest {
            upright_q1: self.upright_q1,
            upright_q2: self.upright_q2,
            angle_tol: self.angle_tol,
            q1_tol: self.q1_tol,
            energy: self.energy,
            v_max: self.v_max,
            energy_switch: self.energy_switch,
        }
    }

    /// A function that is `>= 0` exactly when the rule holds (continuous in the state):
    /// `1 - ratio`.
    pub fn margin(&self, energy: f64, v: f64, x: &State<N>) -> f64 {
        1.0 - self.ratio(energy, v, x)
    }

    /// True when the rule holds.
    pub fn holds(&self, energy: f64, v: f64, x: &State<N>) -> bool {
        self.margin(energy, v, x) >= 0.0
    }

    /// True when a caught run counts as held at `x`: the rule holds, or for the basin rule,
    /// the state is inside the basin (`e' S e <= rho`, not only the switching level).
    pub fn holds_caught(&self, energy: f64, v: f64, x: &State<N>) -> bool {
        match self.basin.as_ref().filter(|b| b.level.is_finite()) {
            Some(b) => b.basin.ratio(x) <= 1.0_f64.max(b.level),
            None => self.holds(energy, v, x),
        }
    }

    /// The energy tolerance (J), if the rule has one.
    pub fn energy_tol(&self) -> Option<f64> {
        self.energy.map(|w| w.tol)
    }

    /// The level of `V` that corresponds to the energy tolerance alone,
    /// `1/2 Ke (energy tolerance)^2`: multiplied by the same factor as `V` when the gains are,
    /// so `V <= level` is a scale-free "on the level set" for reports. The paper's `v_max`
    /// when the rule has no energy window.
    pub fn v_level(&self, ls: &LevelSet<N>) -> f64 {
        match (self.energy, self.v_max) {
            (Some(w), _) => 0.5 * ls.gains.ke * w.tol * w.tol,
            (None, Some(v)) => v,
            (None, None) => 0.05,
        }
    }

    /// True when `x` is within the rule's tolerances of the level set `E = Edes`,
    /// `q1 = q1_up`, `q1dot = 0`: `|E - Edes|` and the active joints' kinetic energy
    /// `1/2 q1dot' B^-1 q1dot` (the energy a braking would take out, Lemma 1) at most the
    /// energy tolerance, and `q1` within `q1_tol`. `None` when the rule has no energy window.
    pub fn near_level_set(&self, terms: &Terms<N>, x: &State<N>) -> Option<bool> {
        let w = self.energy?;
        let kinetic = 0.5 * x.q1dot.dot(&(b_inverse(terms) * x.q1dot));
        Some(
            (terms.energy - w.e_des).abs() <= w.tol
                && kinetic <= w.tol
                && (!self.q1_tol.is_finite() || (x.q1 - self.upright_q1).amax() <= self.q1_tol),
        )
    }
}

/// `E_swing = Edes - min_q F(q)`, `min F` over a grid of 41 points per axis (fewer for many
/// active joints, at most 200 000 points) on `q1 in [-pi, pi]^N`, `q2 in [-3pi/2, pi/2]`.
pub fn energy_swing<const N: usize, S: System<N>>(system: &S, e_des: f64) -> f64 {
    let m = crate::conditions::points_for::<N>(41, 200_000);
    let mut fmin = f64::INFINITY;
    let total = m.pow(N as u32);
    let step = |k: usize, lo: f64, hi: f64| lo + (hi - lo) * k as f64 / (m - 1) as f64;
    for idx in 0..total {
        let mut q1 = Vector::<N>::zeros();
        let mut r = idx;
        for j in 0..N {
            q1[j] = step(r % m, -PI, PI);
            r /= m;
        }
        for k in 0..m {
            fmin = fmin.min(system.potential(&q1, step(k, Q2_LOW, Q2_HIGH)));
        }
    }
    e_des - fmin
}

/// Diagonal LQR weights `Q = diag(q)`, `R = diag(r)`, in the state order of (18).
#[derive(Debug, Clone, PartialEq)]
pub struct Weights {
    /// Diagonal of `Q` (`2N + 2` entries).
    pub q: Vec<f64>,
    /// Diagonal of `R` (`N` entries).
    pub r: Vec<f64>,
}

impl Weights {
    /// The weights from their diagonals; every entry must be finite and positive.
    pub fn new<const N: usize>(q: &[f64], r: &[f64]) -> Result<Self, Error> {
        if q.len() != 2 * N + 2 || r.len() != N {
            return Err(Error::Linear(format!(
                "LQR weights: Q needs {} diagonal entries and R {N}, got {} and {}",
                2 * N + 2,
                q.len(),
                r.len()
            )));
        }
        for &v in q.iter().chain(r) {
            crate::positive("LQR weight", v)?;
        }
        Ok(Self {
            q: q.to_vec(),
            r: r.to_vec(),
        })
    }

    /// The paper's `Q = I`, `R = 2 I` (Sect. 5.4).
    pub fn paper<const N: usize>() -> Self {
        Self {
            q: vec![1.0; 2 * N + 2],
            r: vec![2.0; N],
        }
    }

    /// `Q` as a matrix.
    pub fn q_matrix(&self) -> DMatrix<f64> {
        DMatrix::from_diagonal(&DVector::from_column_slice(&self.q))
    }

    /// `R` as a matrix.
    pub fn r_matrix(&self) -> DMatrix<f64> {
        DMatrix::from_diagonal(&DVector::from_column_slice(&self.r))
    }
}

/// The open-loop rate of the upright: the largest real part of the eigenvalues of the
/// linearization at rest there (how fast the system falls, in 1/s).
pub fn upright_rate<const N: usize, S: System<N>>(
    system: &S,
    upright_q1: Vector<N>,
    upright_q2: f64,
) -> Result<f64, Error> {
    let x = State::new(upright_q1, upright_q2, Vector::zeros(), 0.0);
    let (a, _) = linear_model(system, &x, &holding_input(system, &x));
    if a.iter().any(|v| !v.is_finite()) {
        return Err(Error::SingularDynamics {
            t: 0.0,
            state: x.to_string(),
        });
    }
    let rate = a
        .complex_eigenvalues()
        .iter()
        .map(|c| c.re)
        .fold(f64::NEG_INFINITY, f64::max);
    if rate > 0.0 && rate.is_finite() {
        Ok(rate)
    } else {
        Err(Error::Linear(format!(
            "the upright is not unstable open loop (largest real part of the poles {rate}): no rate to scale the catch by"
        )))
    }
}

/// The size of the switching region, as the half-widths of a box about the upright at rest
/// in the order of (18): the angle tolerances for the coordinates (the passive angle's for
/// `q1` when the rule does not bound `q1`), and for each velocity the tolerance of its
/// coordinate times the upright's open-loop rate ([`upright_rate`]): the speed at which the
/// system leaves the window when it falls.
pub fn region_size<const N: usize, S: System<N>>(
    system: &S,
    rule: &SwitchRule<N>,
) -> Result<Vec<f64>, Error> {
    let rate = upright_rate(system, rule.upright_q1, rule.upright_q2)?;
    let q1_tol = if rule.q1_tol.is_finite() {
        rule.q1_tol
    } else {
        rule.angle_tol
    };
    let mut x = vec![q1_tol; N];
    x.push(rule.angle_tol);
    for i in 0..=N {
        x.push(rate * x[i]);
    }
    Ok(x)
}

/// The torque scale of a system when no limit is given: `E_swing` per radian (per unit of the
/// active coordinate), the torque whose work over one radian is the energy of the swing-up.
pub fn torque_scale<const N: usize>(rule: &SwitchRule<N>) -> Option<f64> {
    rule.energy.map(|w| w.e_swing)
}

/// The default catch: LQR weights by Bryson's rule, then `R` raised until the linear law's
/// torque over the switching region stays within the torque scale.
///
/// Bryson: `Q_ii = 1 / x_i,max^2` with `x_max` = [`region_size`], `R_jj = 1 / u_max^2`, where
/// `u_max` is the torque limit when there is one, else [`torque_scale`]. The LQR gain of these
/// weights can still ask for far more than `u_max` at the edge of the region (on the tiptoebot,
/// about 200 N m and a pole at -1250 for `u_max` = 7 N m), because the passive joint is
/// reached only through the coupling. So `R` is multiplied by the smallest factor `rho >= 1`
/// (decades, then bisection in `log rho`) for which the law's torque over the ellipsoid
/// inscribed in the region's box ([`ellipsoid_torque`]) is at most `u_max`. When no `rho` up
/// to `1e10` achieves that (the tiptoebot needs about 9.9 N m however large `R` is, against
/// its torque scale of 7.06 N m), the target is 1.5 times that least torque instead: the
/// least-torque laws barely move the unstable poles and do not hold a real catch. The reports
/// print the poles and the catch's peak torque.
pub fn default_catch<const N: usize, S: System<N>>(
    system: &S,
    rule: &SwitchRule<N>,
    torque_limit: Option<f64>,
) -> Result<(Weights, LinearLaw<N>), Error> {
    let x = region_size(system, rule)?;
    let u_max = match torque_limit {
        Some(l) => {
            crate::positive("torque limit", l)?;
            l
        }
        None => torque_scale(rule).ok_or_else(|| {
            Error::Linear(
                "the default LQR weights need a switching rule with an energy window".into(),
            )
        })?,
    };
    let q: Vec<f64> = x.iter().map(|v| 1.0 / (v * v)).collect();
    let r0 = 1.0 / (u_max * u_max);
    // The Riccati equation is solved in the units of the box, z = x / x_max and v = u / u_max,
    // where Q = I and R = rho I are well conditioned whatever the system's units.
    let up = State::new(rule.upright_q1, rule.upright_q2, Vector::zeros(), 0.0);
    let (a, b) = linear_model(system, &up, &holding_input(system, &up));
    let n = 2 * N + 2;
    let az = DMatrix::from_fn(n, n, |i, j| a[(i, j)] * x[j] / x[i]);
    let bz = DMatrix::from_fn(n, N, |i, j| b[(i, j)] * u_max / x[i]);
    let law_for = |rho: f64| -> Result<(Weights, LinearLaw<N>), Error> {
        let w = Weights::new::<N>(&q, &vec![r0 * rho; N])?;
        let (kz, _) = lqr::lqr(
            &az,
            &bz,
            &DMatrix::identity(n, n),
            &(DMatrix::identity(N, N) * rho),
        )?;
        let k = DMatrix::from_fn(N, n, |i, j| kz[(i, j)] * u_max / x[j]);
        let law = LinearLaw::from_gain(system, rule.upright_q1, rule.upright_q2, k)?;
        Ok((w, law))
    };
    let peak = |law: &LinearLaw<N>| ellipsoid_torque(law, &x).into_iter().fold(0.0, f64::max);
    // rho in decades up to 1e10 (beyond, the weights are so lopsided that the Riccati
    // residual test fails), then bisection in log10(rho) in the first decade that fits.
    let mut tried: Vec<(f64, f64)> = Vec::new();
    for d in 0..=10 {
        if let Ok(c) = law_for(10f64.powi(d)) {
            tried.push((d as f64, peak(&c.1)));
        }
    }
    let floor = tried.iter().map(|t| t.1).fold(f64::INFINITY, f64::min);
    if !floor.is_finite() {
        return Err(Error::Linear(
            "LQR about the upright failed for every weight tried".into(),
        ));
    }
    let target = if floor <= u_max { u_max } else { 1.5 * floor };
    let first = tried
        .iter()
        .position(|t| t.1 <= target)
        .expect("the floor is below the target");
    if first == 0 {
        return law_for(10f64.powf(tried[0].0));
    }
    let (mut lo, mut hi) = (tried[first - 1].0, tried[first].0);
    for _ in 0..20 {
        let mid = 0.5 * (lo + hi);
        match law_for(10f64.powf(mid)) {
            Ok(c) if peak(&c.1) <= target => hi = mid,
            _ => lo = mid,
        }
    }
    law_for(10f64.powf(hi))
}

/// The largest torque of a linear law, per active joint, over the ellipsoid inscribed in the
/// box of half-widths `x_max` about its equilibrium: `sqrt(sum_k (K_jk x_max,k)^2)`.
pub fn ellipsoid_torque<const N: usize>(law: &LinearLaw<N>, x_max: &[f64]) -> Vec<f64> {
    (0..N)
        .map(|j| {
            (0..x_max.len())
                .map(|k| (law.k[(j, k)] * x_max[k]).powi(2))
                .sum::<f64>()
                .sqrt()
        })
        .collect()
}

/// `u = u_eq - K (x - x_eq)`, the passive-angle error wrapped.
#[derive(Debug, Clone, PartialEq)]
pub struct LinearLaw<const N: usize> {
    /// Gain, `N x (2N + 2)`, columns in the order of (18).
    pub k: DMatrix<f64>,
    /// Equilibrium state.
    pub x_eq: State<N>,
    /// Equilibrium input (gravity torque at the upright).
    pub u_eq: Vector<N>,
}

/// The linearization `xdot = A x + B u` of (19) about a state and input, from the system's
/// Jacobians of (9a)-(9b), in the order of (18). A system with viscous damping
/// ([`System::dissipation`]) has it in `A`: `d qdd / d qd` gains `-M^-1 D` (the plant's
/// `M qdd + h + D qd = [u; 0]`), so that the catch is designed on the plant it runs on (a
/// low-gain LQR designed on the conservative model can be undone by the damping). Coulomb
/// friction is left out: its smoothed sign has no physical slope at rest.
pub fn linear_model<const N: usize, S: System<N>>(
    system: &S,
    x: &State<N>,
    u: &Vector<N>,
) -> (DMatrix<f64>, DMatrix<f64>) {
    let l = system.linearize(&x.q1, x.q2, &x.q1dot, x.q2dot, u);
    let n = 2 * N + 2;
    let mut a = DMatrix::zeros(n, n);
    let mut b = DMatrix::zeros(n, N);
    for i in 0..=N {
        a[(i, N + 1 + i)] = 1.0;
    }
    for i in 0..N {
        let r = N + 1 + i;
        for j in 0..N {
            a[(r, j)] = l.dq1dd_dq1[(i, j)];
            a[(r, N + 1 + j)] = l.dq1dd_dq1dot[(i, j)];
            b[(r, j)] = l.dq1dd_du[(i, j)];
        }
        a[(r, N)] = l.dq1dd_dq2[i];
        a[(r, 2 * N + 1)] = l.dq1dd_dq2dot[i];
    }
    let r = 2 * N + 1;
    for j in 0..N {
        a[(r, j)] = l.dq2dd_dq1[j];
        a[(r, N + 1 + j)] = l.dq2dd_dq1dot[j];
        b[(r, j)] = l.dq2dd_du[j];
    }
    a[(r, N)] = l.dq2dd_dq2;
    a[(r, 2 * N + 1)] = l.dq2dd_dq2dot;
    if let Some(d) = system.dissipation().filter(|d| !d.is_none()) {
        let t = system.terms(&x.q1, x.q2, &x.q1dot, x.q2dot);
        let m = DMatrix::from_fn(N + 1, N + 1, |i, j| match (i < N, j < N) {
            (true, true) => t.m11[(i, j)],
            (true, false) => t.m12[i],
            (false, true) => t.m12[j],
            (false, false) => t.m22,
        });
        let damping = DMatrix::from_fn(N + 1, N + 1, |i, j| match (i == j, i < N) {
            (true, true) => d.damping_q1[i],
            (true, false) => d.damping_q2,
            _ => 0.0,
        });
        if let Some(md) = m.lu().solve(&damping) {
            for i in 0..=N {
                for j in 0..=N {
                    a[(N + 1 + i, N + 1 + j)] -= md[(i, j)];
                }
            }
        }
    }
    (a, b)
}

/// Input that holds the system at rest at `x` (the gravity torque `h1(q, 0)`).
pub fn holding_input<const N: usize, S: System<N>>(system: &S, x: &State<N>) -> Vector<N> {
    system.terms(&x.q1, x.q2, &Vector::zeros(), 0.0).h1
}

impl<const N: usize> LinearLaw<N> {
    /// LQR about the upright `(q1, q2)` at rest with weights `Q`, `R`.
    pub fn lqr<S: System<N>>(
        system: &S,
        upright_q1: Vector<N>,
        upright_q2: f64,
        q: &DMatrix<f64>,
        r: &DMatrix<f64>,
    ) -> Result<Self, Error> {
        let x_eq = State::new(upright_q1, upright_q2, Vector::zeros(), 0.0);
        let u_eq = holding_input(system, &x_eq);
        let (a, b) = linear_model(system, &x_eq, &u_eq);
        let (k, _) = lqr::lqr(&a, &b, q, r)?;
        Ok(Self { k, x_eq, u_eq })
    }

    /// A given gain row-major `N x (2N + 2)` about the upright at rest.
    pub fn from_gain<S: System<N>>(
        system: &S,
        upright_q1: Vector<N>,
        upright_q2: f64,
        k: DMatrix<f64>,
    ) -> Result<Self, Error> {
        if k.nrows() != N || k.ncols() != 2 * N + 2 || k.iter().any(|v| !v.is_finite()) {
            return Err(Error::Linear(format!(
                "linear gain must be finite and {N} x {}, got {} x {}",
                2 * N + 2,
                k.nrows(),
                k.ncols()
            )));
        }
        let x_eq = State::new(upright_q1, upright_q2, Vector::zeros(), 0.0);
        let u_eq = holding_input(system, &x_eq);
        Ok(Self { k, x_eq, u_eq })
    }

    /// The state error, passive angle wrapped.
    pub fn error(&self, x: &State<N>) -> DVector<f64> {
        let mut d = x.add_scaled(-1.0, &self.x_eq);
        d.q2 = wrap_angle(d.q2);
        DVector::from_vec(d.to_vec())
    }

    /// The input at `x` (without allocating: it runs at every step once caught; the real-time
    /// core's [`underactuated_rt::switch::linear_input`]).
    pub fn input(&self, x: &State<N>) -> Vector<N> {
        linear_input(|i, j| self.k[(i, j)], &self.x_eq, &self.u_eq, x)
    }

    /// Closed-loop poles `eig(A - B K)` of the linearization about the equilibrium.
    pub fn closed_loop_poles<S: System<N>>(&self, system: &S) -> Vec<(f64, f64)> {
        let (a, b) = linear_model(system, &self.x_eq, &self.u_eq);
        let acl = a - b * &self.k;
        let mut p: Vec<(f64, f64)> = acl
            .complex_eigenvalues()
            .iter()
            .map(|c| (c.re, c.im))
            .collect();
        p.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.total_cmp(&y.1)));
        p
    }
}

/// `V` at a state.
pub fn v_at<const N: usize, S: System<N>>(
    system: &S,
    ls: &LevelSet<N>,
    x: &State<N>,
) -> (Terms<N>, f64) {
    let t = x.terms(system);
    let v = ls.v(&t, x);
    (t, v)
}
