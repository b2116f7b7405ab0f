//! Certified gain design: a search over diagonal `Kp, Kd, Kc` (and `Ke`) for the fastest
//! catch under a torque limit, among gain sets that satisfy Theorem 2 with a margin.
//!
//! **Search space.** The law (23a), the brakings and the scale-free switch are unchanged when
//! all gains are multiplied by one factor, and so are conditions (i)-(iii) (each side scales
//! with the gains). So `Ke` is held at its starting value and the search runs over the `3N`
//! logarithms of `Kp, Kd, Kc` relative to it; any `Ke` is the same design scaled.
//!
//! **Optimizer.** CMA-ES (the `cmaes` crate, without its plotting feature). The objective is
//! a quantile of simulated catch times: noisy-looking in the gains, discontinuous (a start is
//! caught or not, a braking happens or not) and with no gradient, over 3 to 10 dimensions of
//! very different scales. CMA-ES adapts a full covariance (so it learns the scale and the
//! correlations of the log-gains, e.g. `Kp` against `Ke` through (iii)), ranks candidates
//! (only the order of the objective matters, so the penalties below need no tuning of their
//! own), is seeded by one `u64` (ChaCha12), and evaluates a generation as one parallel batch
//! (rayon; the candidates are pure functions of their gains and come back in order, so the
//! result does not depend on the number of threads). Nelder-Mead is sequential and stalls on
//! discontinuous objectives; particle swarm needs far more evaluations in these dimensions.
//!
//! **Constraints** (hard, each with relative margin `m`, default 5%): (i) by the certified
//! bisection of [`crate::certify`] (`rho <= 1 - m`, so `Kd + Ke (F - Edes) B^-1 >= m Kd` for
//! all `q`); (ii) by the root finding of [`crate::conditions::condition_ii`] (what
//! `check-gains` runs), at `Kp` and at `Kp` times `1 - m` and `1 + m`, every spurious
//! solution having `q1* = 0`; (iii) `V(x0) <= (1 - m3) min V*` at every start state (`m3`
//! defaults to `m`; it is set apart because it is bounded by the start itself).
//! A candidate that fails one is not simulated; it gets [`Task::penalty`] plus the violation,
//! above every feasible value, so the search is drawn back to the feasible set.
//!
//! **Objective.** For each start (the given `x0` and the further starts of [`Task::starts`]),
//! the switch time when the catch succeeded and held (the run went on `hold` seconds after
//! the switch under the linear law and ended with the switching rule holding), else
//! [`uncaught`] (`2 horizon` and more, graded by the final energy error). The objective
//! ([`objective_of`]) counts the starts not caught first and then the `quantile` (default
//! 0.9) of these times, so a gain set that catches fewer starts never ranks better, whatever
//! its quantile. Runs are summary-only (`record = false`) under the torque limit
//! (saturation).
//!
//! **Stopping.** After `budget` evaluations, after `stall` generations without an improvement
//! of the best objective, or when CMA-ES itself terminates (its step size collapsed).

pub mod spong;

use crate::certify::{bound_condition_i, Bound, Lipschitz};
use crate::conditions::{self, condition_ii, ConditionII};
use crate::levelset::{Gains, LevelSet};
use crate::sim::{normal_draw, simulate, Catch, Config, SwingLaw};
use crate::state::{State, Q2_HIGH, Q2_LOW};
use crate::switch::{LinearLaw, SwitchRule};
use crate::Error;
use dynamics_api::{System, Vector};
use nalgebra::DVector;
use std::f64::consts::PI;

/// The range of every gain the search visits (and the command line accepts).
pub const GAIN_RANGE: (f64, f64) = (1e-9, 1e9);

/// The least objective of a candidate that fails a constraint ([`Task::penalty`] raises it
/// for tasks whose feasible values could reach it).
pub const PENALTY: f64 = 1e6;

/// What the tuner is asked to do.
#[derive(Debug, Clone, PartialEq)]
pub struct Task<const N: usize> {
    /// `Edes`.
    pub e_des: f64,
    /// The switching rule and the linear law at the top.
    pub catch: Catch<N>,
    /// The start states (the first is the given `x0`).
    pub starts: Vec<State<N>>,
    /// Symmetric limit on each motor torque.
    pub torque_limit: Option<f64>,
    /// Simulated time per start (s).
    pub horizon: f64,
    /// Time the catch must hold (s).
    pub hold: f64,
    /// Relative margin of conditions (i) and (ii).
    pub margin: f64,
    /// Relative margin of condition (iii) (`V(x0) <= (1 - margin_iii) min V*`); at most what
    /// the start allows: where `E(x0)` is near the bottom, `V(x0)/min V*` is near 1 whatever
    /// the gains. A negative value relaxes (iii) (`V(x0)` may exceed `min V*` by that
    /// fraction; Theorem 2 then gives no guarantee from the starts), for trade-off studies.
    pub margin_iii: f64,
    /// Quantile of the catch times that is minimized.
    pub quantile: f64,
    /// The plant's dissipation acts in the runs ([`Config::dissipation`]).
    pub dissipation: bool,
    /// The swing law on the model's dissipation ([`Config::damped_law`]).
    pub damped_law: Option<crate::damped::DampedLaw>,
}

impl<const N: usize> Task<N> {
    /// The objective of a candidate that fails a constraint (the violation is added to it):
    /// [`PENALTY`], or more when a feasible value of this task can reach it (every start
    /// missed at a long horizon), so that it stays above every feasible value.
    pub fn penalty(&self) -> f64 {
        PENALTY.max(2.0 * (self.starts.len() + 1) as f64 * miss_step(self.horizon))
    }
}

/// How the search runs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Search {
    /// Most candidate evaluations.
    pub budget: usize,
    /// Seed of CMA-ES.
    pub seed: u64,
    /// Generations without improvement before stopping.
    pub stall: usize,
    /// Initial step size in natural-log units.
    pub sigma: f64,
    /// Worker threads (0: all cores).
    pub threads: usize,
}

impl Default for Search {
    fn default() -> Self {
        Self {
            budget: 400,
            seed: 1,
            stall: 12,
            sigma: 1.0,
            threads: 0,
        }
    }
}

/// Shares `budget` evaluations between a scan that asks for `scan` of them and the search
/// after it: `(the scan's, the search's)`, the scan getting at most `budget - 1` and the search
/// the rest, at least one. The CLI's LQR weight scan and Spong's gain-box scan both use it.
pub fn split_budget(budget: usize, scan: usize) -> (usize, usize) {
    let scan = scan.min(budget.saturating_sub(1));
    (scan, budget.saturating_sub(scan).max(1))
}

/// The start states: `x0` and `n` perturbations of it, each component moved by a normal draw
/// of standard deviation `spread` (indexed by `seed`, start and component), kept inside the
/// domain (22) by redrawing.
pub fn starts<const N: usize>(x0: &State<N>, n: usize, spread: f64, seed: u64) -> Vec<State<N>> {
    let mut out = vec![*x0];
    let base = x0.to_vec();
    let mut k = 0u64;
    while out.len() < n + 1 {
        k += 1;
        let v: Vec<f64> = base
            .iter()
            .enumerate()
            .map(|(i, x)| x + spread * normal_draw(seed ^ 0x7475_6e65, k, i as u64))
            .collect();
        let s = State::<N>::from_slice(&v).unwrap_or(*x0);
        if Q2_LOW < s.q2 && s.q2 < Q2_HIGH {
            out.push(s);
        }
    }
    out
}

/// The result of one start.
#[derive(Debug, Clone, PartialEq)]
pub struct StartRun {
    /// First `V <= 1/2 Ke tol_E^2` (on the level set by the rule's energy tolerance) during
    /// the swing: `None` when the switch (or the end) came first. After the switch the
    /// linear law drives `V` down near the upright, which is not the swing's level set.
    pub t_level_set: Option<f64>,
    /// Switch time, when the catch held.
    pub t_caught: Option<f64>,
    /// Brakings.
    pub brakings: usize,
    /// Peak `|u|` over the run and the joints.
    pub peak_torque: f64,
    /// `|E - Edes| / E_swing` at the end of the run.
    pub energy_error: f64,
    /// The simulation's error, if it stopped on one.
    pub error: Option<String>,
}

/// Everything known about one gain set.
#[derive(Debug, Clone, PartialEq)]
pub struct Evaluation<const N: usize> {
    /// The gains.
    pub gains: Gains<N>,
    /// Condition (i), certified bisection (`None` when an earlier check failed first).
    pub i: Option<Bound>,
    /// Condition (ii) at `Kp` times `1 - m`, `1`, `1 + m`; each holds.
    pub ii: Vec<bool>,
    /// `min V*` over the spurious solutions at the nominal `Kp`.
    pub v_spurious_min: f64,
    /// `1 - V(x0_j) / min V*` per start (the relative margin of (iii)).
    pub iii: Vec<f64>,
    /// Every constraint holds with the margin.
    pub feasible: bool,
    /// Per-start runs (empty unless feasible).
    pub runs: Vec<StartRun>,
    /// The objective.
    pub objective: f64,
}

/// A tuning problem: the system, the task and the precomputed data of the checks.
pub struct Problem<'a, const N: usize, S: System<N>> {
    system: &'a S,
    task: Task<N>,
    lip: Lipschitz,
    f_range: (f64, f64),
    grad_max: [f64; N],
    seeds: usize,
    ke: f64,
    iii_ceiling: Option<IiiCeiling>,
}

/// The most condition (iii) can have from the starts whatever the gains (see
/// [`iii_ceiling`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IiiCeiling {
    /// The largest relative margin `1 - V(x0)/min V*` any gain set can have.
    pub most: f64,
    /// `max_j (E(x_j) - Edes)^2 / (F* - Edes)^2`, the bound's ratio.
    pub ratio: f64,
    /// The passive angle `q2*` of the gain-independent spurious solution (`q1* = 0`).
    pub q2: f64,
}

impl<'a, const N: usize, S: System<N> + Sync> Problem<'a, N, S> {
    /// Precomputes the Lipschitz factors of (i) and the bounds (ii)'s root finding needs;
    /// `ke` is the fixed `Ke`.
    pub fn new(system: &'a S, task: Task<N>, ke: f64) -> Result<Self, Error> {
        crate::positive("Ke", ke)?;
        crate::positive("horizon", task.horizon)?;
        if !(task.margin >= 0.0 && task.margin < 1.0) {
            return Err(Error::BadParameter {
                name: "margin",
                value: task.margin,
                why: "must be in [0, 1)",
            });
        }
        if !(task.margin_iii.is_finite() && task.margin_iii < 1.0) {
            return Err(Error::BadParameter {
                name: "margin of (iii)",
                value: task.margin_iii,
                why: "must be finite and < 1 (negative relaxes (iii))",
            });
        }
        if !(task.quantile > 0.0 && task.quantile <= 1.0) {
            return Err(Error::BadParameter {
                name: "quantile",
                value: task.quantile,
                why: "must be in (0, 1]",
            });
        }
        for x in &task.starts {
            conditions::validate_x0(x)?;
        }
        let lip = Lipschitz::new(system, task.e_des, 24);
        if lip.g.iter().any(|v| !v.is_finite()) {
            return Err(Error::SingularDynamics {
                t: 0.0,
                state: "a point of the box of condition (i)".into(),
            });
        }
        let m = conditions::points_for::<N>(41, 200_000);
        let (mut fmin, mut fmax) = (f64::INFINITY, f64::NEG_INFINITY);
        let mut gmax = [0.0f64; N];
        conditions::for_grid(&[PI; N], m, &mut |q1, q2| {
            let t = system.terms(q1, q2, &Vector::zeros(), 0.0);
            fmin = fmin.min(t.potential);
            fmax = fmax.max(t.potential);
            for (gm, h) in gmax.iter_mut().zip(t.h1.iter()) {
                *gm = gm.max(h.abs());
            }
        });
        let ceiling = iii_ceiling(system, task.e_des, &task.catch.law.x_eq.q1, &task.starts);
        if let Some(c) = ceiling {
            if task.margin_iii > c.most {
                return Err(Error::IiiUnreachable {
                    asked: task.margin_iii,
                    most: c.most,
                    ratio: c.ratio,
                    q2: c.q2,
                });
            }
        }
        Ok(Self {
            system,
            task,
            lip,
            f_range: (fmin, fmax),
            grad_max: gmax,
            seeds: conditions::points_for::<N>(9, 20_000),
            ke,
            iii_ceiling: ceiling,
        })
    }

    /// The gain-independent bound on condition (iii)'s margin ([`iii_ceiling`]).
    pub fn iii_ceiling(&self) -> Option<IiiCeiling> {
        self.iii_ceiling
    }

    /// The task.
    pub fn task(&self) -> &Task<N> {
        &self.task
    }

    /// Condition (ii) for `gains` as `check-gains` finds it.
    pub fn condition_ii(&self, gains: &Gains<N>) -> ConditionII {
        let ls = LevelSet {
            gains: *gains,
            e_des: self.task.e_des,
            q1_up: self.task.catch.law.x_eq.q1,
        };
        condition_ii(self.system, &ls, self.f_range, &self.grad_max, self.seeds)
    }

    /// The gains of a point of the search space (`3N` log-gains; `Ke` fixed), each kept
    /// within [`GAIN_RANGE`] (so that what the tuner prints, `simulate --gains` takes).
    pub fn gains_of(&self, x: &[f64]) -> Gains<N> {
        let (lo, hi) = (GAIN_RANGE.0.ln(), GAIN_RANGE.1.ln());
        let v = |i: usize| x[i].clamp(lo, hi).exp();
        Gains {
            kp: Vector::<N>::from_fn(|i, _| v(i)),
            kd: Vector::<N>::from_fn(|i, _| v(N + i)),
            kc: Vector::<N>::from_fn(|i, _| v(2 * N + i)),
            ke: self.ke,
        }
    }

    /// The point of the search space of `gains`, rescaled to `Ke` = the fixed one.
    pub fn point_of(&self, gains: &Gains<N>) -> Vec<f64> {
        let f = self.ke / gains.ke;
        gains
            .kp
            .iter()
            .chain(gains.kd.iter())
            .chain(gains.kc.iter())
            .map(|v| (v * f).ln())
            .collect()
    }

    /// Checks the constraints and, when they hold, simulates every start.
    pub fn evaluate(&self, gains: &Gains<N>) -> Evaluation<N> {
        let mut ev = self.constraints(gains);
        if !ev.feasible {
            return ev;
        }
        let t = &self.task;
        let ls = LevelSet {
            gains: *gains,
            e_des: t.e_des,
            q1_up: t.catch.law.x_eq.q1,
        };
        ev.runs = t.starts.iter().map(|x| self.run(&ls, x)).collect();
        ev.objective = objective_of(&ev.runs, t.horizon, t.quantile);
        ev
    }

    /// Checks the constraints (i)-(iii) only: `feasible` when all hold with their margins
    /// (the objective is then left at [`Task::penalty`] and no start is simulated).
    pub fn constraints(&self, gains: &Gains<N>) -> Evaluation<N> {
        let t = &self.task;
        let m = t.margin;
        let penalty = t.penalty();
        let mut ev = Evaluation {
            gains: *gains,
            i: None,
            ii: vec![],
            v_spurious_min: f64::NAN,
            iii: vec![],
            feasible: false,
            runs: vec![],
            objective: penalty,
        };
        // (i) first on a coarse grid of centres (cheap, catches most violations).
        let coarse = bound_condition_i(
            self.system,
            &self.lip,
            gains,
            m,
            6,
            6usize.pow(N as u32 + 1),
        );
        if !coarse.certified && coarse.rho_seen > coarse.target {
            ev.objective = penalty * 4.0 + (coarse.rho_seen - coarse.target).min(1e3);
            ev.i = Some(coarse);
            return ev;
        }
        let base = self.condition_ii(gains);
        ev.ii.push(base.holds());
        for f in [1.0 - m, 1.0 + m] {
            let mut g = *gains;
            g.kp *= f;
            ev.ii.push(self.condition_ii(&g).holds());
        }
        let ii_fail = ev.ii.iter().filter(|b| !**b).count() as f64;
        // How far the worst spurious solution is from q1* = 0 (grades a failure of (ii)).
        let ii_off = base
            .spurious
            .iter()
            .flat_map(|e| e.q1.iter().map(|v| v.abs()))
            .fold(0.0, f64::max);
        ev.v_spurious_min = base
            .spurious
            .iter()
            .map(|e| e.v)
            .fold(f64::INFINITY, f64::min);
        let ls = LevelSet {
            gains: *gains,
            e_des: t.e_des,
            q1_up: t.catch.law.x_eq.q1,
        };
        ev.iii = t
            .starts
            .iter()
            .map(|x| 1.0 - ls.v(&x.terms(self.system), x) / ev.v_spurious_min)
            .collect();
        let iii_short = ev
            .iii
            .iter()
            .map(|v| (t.margin_iii - v).max(0.0))
            .fold(0.0, f64::max);
        if ii_fail > 0.0 || iii_short > 0.0 {
            let off = if ii_fail > 0.0 {
                1.0 + ii_off.min(1e2)
            } else {
                0.0
            };
            ev.objective = penalty * (1.0 + ii_fail) + off + iii_short.min(1e3);
            return ev;
        }
        let i = bound_condition_i(self.system, &self.lip, gains, m, 8, 400_000);
        let certified = i.certified;
        ev.i = Some(i);
        if !certified {
            ev.objective = penalty * 4.0;
            return ev;
        }
        ev.feasible = true;
        ev
    }

    /// One start, summary only.
    pub fn run(&self, ls: &LevelSet<N>, x0: &State<N>) -> StartRun {
        run_start(self.system, &self.task, SwingLaw::LevelSet(*ls), x0)
    }
}

/// One start of `task` under the swing law `swing`, summary only.
pub(crate) fn run_start<const N: usize, S: System<N>>(
    system: &S,
    t: &Task<N>,
    swing: SwingLaw<N>,
    x0: &State<N>,
) -> StartRun {
    let ls = *swing.level_set();
    let mut cfg = Config::new(swing, t.horizon);
    cfg.catch = Some(t.catch.clone());
    cfg.torque_limit = t.torque_limit;
    cfg.hold = t.hold;
    cfg.record = false;
    cfg.level = t.catch.rule.v_level(&ls);
    cfg.dissipation = t.dissipation;
    cfg.damped_law = t.damped_law;
    let e_swing = t.catch.rule.energy.map_or(1.0, |w| w.e_swing);
    match simulate(system, x0, &cfg, None) {
        Ok(run) => StartRun {
            t_level_set: run
                .t_level_set
                .filter(|&t| run.t_switch.is_none_or(|ts| t <= ts)),
            t_caught: run.t_held(&t.catch.rule, t.hold),
            brakings: run.stats.brakings,
            peak_torque: run.stats.peak_torque.amax(),
            energy_error: (run.stats.last.energy - t.e_des).abs() / e_swing,
            error: None,
        },
        Err(e) => StartRun {
            t_level_set: None,
            t_caught: None,
            brakings: 0,
            peak_torque: f64::NAN,
            energy_error: f64::INFINITY,
            error: Some(e.to_string()),
        },
    }
}

/// The objective of a candidate's runs: `missed x miss_step(horizon) + quantile`, with
/// `missed` the starts not caught and `quantile` the `quantile` of the catch times (a run not
/// caught counting as [`uncaught`]). [`miss_step`] is above every quantile, so the starts
/// caught decide first and the quantile only among sets that catch as many.
pub fn objective_of(runs: &[StartRun], horizon: f64, quantile: f64) -> f64 {
    let missed = runs.iter().filter(|r| r.t_caught.is_none()).count();
    missed as f64 * miss_step(horizon) + quantile_of(runs, horizon, quantile)
}

/// What one start not caught adds to [`objective_of`]: one more than the largest value
/// [`uncaught`] gives, so above every quantile of the catch times.
pub fn miss_step(horizon: f64) -> f64 {
    uncaught(horizon, f64::INFINITY) + 1.0
}

/// An objective of [`objective_of`] split back into the starts missed and the quantile (s).
pub fn split_objective(objective: f64, horizon: f64) -> (usize, f64) {
    let step = miss_step(horizon);
    let missed = (objective / step).floor().max(0.0);
    (missed as usize, objective - missed * step)
}

/// The `quantile` of the runs' catch times, a run not caught counting as [`uncaught`].
pub(crate) fn quantile_of(runs: &[StartRun], horizon: f64, quantile: f64) -> f64 {
    let mut times: Vec<f64> = runs
        .iter()
        .map(|r| {
            r.t_caught
                .unwrap_or_else(|| uncaught(horizon, r.energy_error))
        })
        .collect();
    if times.is_empty() {
        return PENALTY;
    }
    times.sort_by(f64::total_cmp);
    let k = ((quantile * times.len() as f64).ceil() as usize).clamp(1, times.len()) - 1;
    times[k]
}

/// The value of a start that was not caught: `2 horizon` plus a term that grows with the
/// final energy error (`log10` of it, from `1e-12`), so the search is graded there too.
pub fn uncaught(horizon: f64, energy_error: f64) -> f64 {
    let e = if energy_error.is_finite() {
        energy_error.max(1e-12)
    } else {
        1e6
    };
    2.0 * horizon + 12.0 + e.log10().min(6.0)
}

/// Why the search stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stop {
    /// The evaluation budget was spent.
    Budget,
    /// No improvement for `stall` generations.
    Stalled,
    /// CMA-ES terminated on its own criteria.
    Converged,
}

/// The result of a search.
#[derive(Debug, Clone, PartialEq)]
pub struct Tuned<const N: usize> {
    /// The best evaluation (feasible when any candidate was).
    pub best: Evaluation<N>,
    /// The starting gains' evaluation.
    pub initial: Evaluation<N>,
    /// Candidates evaluated and generations.
    pub evaluations: usize,
    /// CMA-ES generations.
    pub generations: usize,
    /// Why it stopped.
    pub stop: Stop,
}

/// A search's objective as CMA-ES takes it.
struct Objective<'f>(&'f (dyn Fn(&[f64]) -> f64 + Sync));

impl cmaes::ParallelObjectiveFunction for Objective<'_> {
    fn evaluate_parallel(&self, x: &DVector<f64>) -> f64 {
        (self.0)(x.as_slice())
    }
}

/// What [`minimize`] found: the best point and value (the start's when nothing beat it).
pub(crate) struct Found {
    pub(crate) x: Vec<f64>,
    pub(crate) value: f64,
    pub(crate) evaluations: usize,
    pub(crate) generations: usize,
    pub(crate) stop: Stop,
}

/// CMA-ES on `f` from `x0` (whose value is `f0`, counted as one evaluation) within the
/// search's budget, stall and step size, on the current rayon pool;
/// `progress(evaluations, best)` after each generation.
pub(crate) fn minimize(
    x0: Vec<f64>,
    f0: f64,
    f: &(dyn Fn(&[f64]) -> f64 + Sync),
    search: &Search,
    progress: &mut (dyn FnMut(usize, f64) + Send),
) -> Result<Found, Error> {
    crate::positive("sigma", search.sigma)?;
    if search.budget == 0 {
        return Err(Error::BadParameter {
            name: "budget",
            value: 0.0,
            why: "must be at least 1 evaluation",
        });
    }
    let mut best_x = x0.clone();
    let mut best = f0;
    let mut cm = cmaes::CMAESOptions::new(x0, search.sigma)
        .seed(search.seed)
        .max_function_evals(search.budget.max(2))
        .build(Objective(f))
        .map_err(|e| Error::Linear(format!("CMA-ES options: {e:?}")))?;
    let mut evals = 1;
    let mut generations = 0;
    let mut since = 0;
    let stop = loop {
        if evals >= search.budget {
            break Stop::Budget;
        }
        let done = cm.next_parallel();
        generations += 1;
        evals += cm.parameters().lambda();
        if let Some(ind) = cm.current_best_individual() {
            if ind.value < best {
                best = ind.value;
                best_x = ind.point.as_slice().to_vec();
                since = 0;
            } else {
                since += 1;
            }
        }
        progress(evals, best);
        if let Some(d) = done {
            let budget = d.reasons.iter().any(|r| {
                matches!(
                    r,
                    cmaes::TerminationReason::MaxFunctionEvals
                        | cmaes::TerminationReason::MaxGenerations
                )
            });
            break if budget {
                Stop::Budget
            } else {
                Stop::Converged
            };
        }
        if since >= search.stall {
            break Stop::Stalled;
        }
    };
    Ok(Found {
        x: best_x,
        value: best,
        evaluations: evals,
        generations,
        stop,
    })
}

/// A rayon pool of `threads` threads (0: all cores).
pub(crate) fn pool(threads: usize) -> Result<rayon::ThreadPool, Error> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| Error::Linear(format!("thread pool: {e}")))
}

impl<const N: usize, S: System<N> + Sync> Problem<'_, N, S> {
    /// Runs CMA-ES from `initial` on a pool of `search.threads` threads;
    /// `progress(evaluations, best objective)` after each generation.
    pub fn tune(
        &self,
        initial: &Gains<N>,
        search: &Search,
        progress: &mut (dyn FnMut(usize, f64) + Send),
    ) -> Result<Tuned<N>, Error> {
        pool(search.threads)?.install(|| self.search(initial, search, progress))
    }

    fn search(
        &self,
        initial: &Gains<N>,
        search: &Search,
        progress: &mut (dyn FnMut(usize, f64) + Send),
    ) -> Result<Tuned<N>, Error> {
        let x0 = self.point_of(initial);
        if x0.iter().any(|v| !v.is_finite()) {
            return Err(Error::GainSign {
                name: "initial gains",
                index: 0,
                value: f64::NAN,
            });
        }
        let init = self.evaluate(&self.gains_of(&x0));
        let f = |x: &[f64]| self.evaluate(&self.gains_of(x)).objective;
        let found = minimize(x0, init.objective, &f, search, progress)?;
        let best_eval = if found.value < init.objective {
            self.evaluate(&self.gains_of(&found.x))
        } else {
            init.clone()
        };
        Ok(Tuned {
            best: best_eval,
            initial: init,
            evaluations: found.evaluations,
            generations: found.generations,
            stop: found.stop,
        })
    }
}

/// The starting gains for a system without any, from its scales: `E_swing = Edes - min F`
/// (the energy of the whole swing), `lambda = max_q lambda_max(B^-1(q))` (the largest
/// effective inertia of the active joints) and `G_j = max_q sum_k |d2F / dq1_j dq1_k|` (how
/// hard gravity pulls the active joints), each on a grid of the box of (i):
///
/// - `Ke = 1 / E_swing^2`, so that the energy term of `V` is about 1/2 from the bottom;
/// - `Kd_j = 2 Ke E_swing lambda`: the Sect. 4.2 bound of (i) with a factor 2
///   (`rho <= 1/2`); it sets `Kd` against `Ke` times the inertia scale, so a light joint
///   (the reaction wheel's `B^-1` is 3.2e-5 kg m^2) gets a small `Kd`, not a fixed one;
/// - `Kp_j = Ke E_swing max(E_swing, 2 G_j)`: (ii) linearized at a spurious solution with
///   `|F - Edes| <= E_swing` needs `diag(Kp) > Ke E_swing H` (`H` the Schur complement of
///   the Hessian of `F`, below its `q1` block where `F` is at a minimum in `q2`), which the
///   factor 2 on the row sums gives by Gershgorin; `E_swing` (per rad^2, or m^2) is the floor
///   where `F` does not depend on `q1` (wheel, cart), the scale at which the `q1` term of `V`
///   at 1 rad matches the energy term;
/// - `Kc_j = Kd_j`.
///
/// [`Problem::feasible_start`] then repairs what the grid estimates miss.
pub fn heuristic_gains<const N: usize, S: System<N>>(s: &S, e_des: f64) -> Gains<N> {
    let e_swing = crate::switch::energy_swing(s, e_des).max(1e-12);
    let ke = 1.0 / (e_swing * e_swing);
    let ls = LevelSet {
        gains: Gains {
            kp: Vector::repeat(1.0),
            kd: Vector::repeat(1.0),
            kc: Vector::repeat(1.0),
            ke,
        },
        e_des,
        q1_up: Vector::zeros(),
    };
    let m = conditions::points_for::<N>(21, 50_000);
    let ci = conditions::condition_i(s, &ls, m);
    let lambda = if ci.lambda_max_binv.is_finite() && ci.lambda_max_binv > 0.0 {
        ci.lambda_max_binv
    } else {
        1.0
    };
    let kd = 2.0 * ke * e_swing * lambda;
    let g = gravity_row_sums(s, m);
    Gains {
        kp: Vector::from_fn(|j, _| ke * e_swing * e_swing.max(2.0 * g[j])),
        kd: Vector::repeat(kd),
        kc: Vector::repeat(kd),
        ke,
    }
}

/// `max_q sum_k |d2F / dq1_j dq1_k|` per `j` on an `m`-point grid (central differences of
/// the gravity torques `h1` at rest); non-finite values are skipped.
fn gravity_row_sums<const N: usize, S: System<N>>(s: &S, m: usize) -> [f64; N] {
    let mut out = [0.0f64; N];
    let h = 1e-5;
    conditions::for_grid(&[PI; N], m, &mut |q1, q2| {
        let mut sums = [0.0f64; N];
        for k in 0..N {
            let (mut qp, mut qm) = (*q1, *q1);
            qp[k] += h;
            qm[k] -= h;
            let hp = s.terms(&qp, q2, &Vector::zeros(), 0.0).h1;
            let hm = s.terms(&qm, q2, &Vector::zeros(), 0.0).h1;
            for (j, sj) in sums.iter_mut().enumerate() {
                *sj += ((hp[j] - hm[j]) / (2.0 * h)).abs();
            }
        }
        for (o, v) in out.iter_mut().zip(sums) {
            if v.is_finite() {
                *o = o.max(v);
            }
        }
    });
    out
}

/// The most condition (iii) can have from `starts`, whatever the gains, for an upright with
/// active coordinates `q1_up` (written `0` below, as in the paper). With `q1* = 0`, the
/// equations of (ii), `Kp q1 + Ke (F - Edes) dF/dq1 = 0` and `dF/dq2 = 0`, do not involve
/// the gains: every `q2*` with `dF/dq1 = dF/dq2 = 0` at `(0, q2*)` and `F != Edes` is a
/// spurious solution for every gain set, with `V* = 1/2 Ke (F* - Edes)^2`. And
/// `V(x0) >= 1/2 Ke (E(x0) - Edes)^2`. So `1 - V(x0)/min V* <= 1 - (E(x0) - Edes)^2 /
/// (F* - Edes)^2` for the `q2*` of smallest `|F* - Edes|`, at the worst start. From the
/// hanging start 0.1 rad off, the bound is about `1 - ((1 + cos 0.1) / 2)^2 = 0.5%` for a
/// pendulum-like `F`. `None` when no such `q2*` is found (a scan of 2001 points of the domain
/// and bisection on `dF/dq2`).
pub fn iii_ceiling<const N: usize, S: System<N>>(
    s: &S,
    e_des: f64,
    q1_up: &Vector<N>,
    starts: &[State<N>],
) -> Option<IiiCeiling> {
    let q1 = *q1_up;
    let grad = |q2: f64| s.terms(&q1, q2, &Vector::zeros(), 0.0);
    let n = 2001;
    let at = |k: usize| Q2_LOW + (Q2_HIGH - Q2_LOW) * k as f64 / (n - 1) as f64;
    let scale = s
        .terms(&q1, at(0), &Vector::zeros(), 0.0)
        .potential
        .abs()
        .max(e_des.abs())
        .max(1e-12);
    let mut best: Option<(f64, f64)> = None;
    for k in 0..n - 1 {
        let (mut a, mut b) = (at(k), at(k + 1));
        let (mut fa, fb) = (grad(a).h2, grad(b).h2);
        if !(fa.is_finite() && fb.is_finite()) || fa * fb > 0.0 || (fa == 0.0 && k > 0) {
            continue;
        }
        for _ in 0..80 {
            let c = 0.5 * (a + b);
            let fc = grad(c).h2;
            if fc * fa <= 0.0 {
                b = c;
            } else {
                a = c;
                fa = fc;
            }
        }
        let q2 = 0.5 * (a + b);
        let t = grad(q2);
        let de = (t.potential - e_des).abs();
        if t.h1.amax() > 1e-9 * scale || de <= 1e-9 * scale {
            continue;
        }
        if best.is_none_or(|(d, _)| de < d) {
            best = Some((de, q2));
        }
    }
    let (de_star, q2) = best?;
    let ratio = starts
        .iter()
        .map(|x| ((x.terms(s).energy - e_des) / de_star).powi(2))
        .fold(0.0, f64::max);
    Some(IiiCeiling {
        most: 1.0 - ratio,
        ratio,
        q2,
    })
}

impl<const N: usize, S: System<N> + Sync> Problem<'_, N, S> {
    /// Makes `initial` satisfy (i) and (ii) with the margin, doubling `Kd` (and `Kc` with
    /// it) while (i) fails and `Kp` while (ii) fails, at most 30 times; (iii) is checked as it
    /// is. Returns the gains and the number of doublings, or why it failed.
    pub fn feasible_start(&self, initial: &Gains<N>) -> Result<(Gains<N>, usize), Error> {
        let mut g = *initial;
        for k in 0..=30 {
            let ev = self.constraints(&g);
            if ev.feasible {
                return Ok((g, k));
            }
            let i_fails = ev.i.as_ref().is_some_and(|b| !b.certified);
            let ii_fails = ev.ii.iter().any(|b| !b);
            if i_fails {
                g.kd *= 2.0;
                g.kc *= 2.0;
            } else if ii_fails {
                g.kp *= 2.0;
            } else {
                let worst = ev.iii.iter().copied().fold(f64::INFINITY, f64::min);
                return Err(Error::NoFeasibleStart(format!(
                    "(i) and (ii) hold at Kp = {:?}, Kd = {:?}, Ke = {}, but (iii) has a margin of {worst:.6} at the worst start, below the {} asked (--margin-iii)",
                    g.kp.as_slice(),
                    g.kd.as_slice(),
                    g.ke,
                    self.task.margin_iii
                )));
            }
        }
        Err(Error::NoFeasibleStart(format!(
            "(i) or (ii) still fails after 30 doublings of Kd or Kp from {:?}",
            initial
        )))
    }
}

/// The linear law of a task, unchanged by the gains (so it is computed once).
pub fn catch_of<const N: usize>(law: LinearLaw<N>, rule: SwitchRule<N>) -> Catch<N> {
    Catch {
        law,
        rule: rule.clone(),
    }
}

#[cfg(test)]
mod tests {
    use super::{miss_step, objective_of, split_budget, split_objective, StartRun};

    fn run(t_caught: Option<f64>, energy_error: f64) -> StartRun {
        StartRun {
            t_level_set: None,
            t_caught,
            brakings: 0,
            peak_torque: 0.0,
            energy_error,
            error: None,
        }
    }

    #[test]
    fn a_set_that_catches_fewer_starts_never_ranks_better() {
        let h = 300.0;
        // Nine of ten caught within 2 s: the 0.9 quantile (the 9th time) does not see the
        // tenth start, the objective does.
        let mut fast: Vec<StartRun> = (0..9).map(|_| run(Some(2.0), 0.0)).collect();
        fast.push(run(None, 1e-12));
        let slow: Vec<StartRun> = (0..10).map(|_| run(Some(250.0), 0.0)).collect();
        let (f, s) = (objective_of(&fast, h, 0.9), objective_of(&slow, h, 0.9));
        assert!(s < f, "{s} vs {f}");
        assert_eq!(split_objective(f, h), (1, 2.0));
        assert_eq!(split_objective(s, h), (0, 250.0));
        // Among sets missing as many, the quantile decides, even at the largest energy error.
        let mut worse = slow.clone();
        worse[9] = run(None, f64::INFINITY);
        worse[8] = run(None, f64::INFINITY);
        let mut better = slow;
        better[9] = run(None, 1e-12);
        better[8] = run(None, 1e-12);
        assert!(objective_of(&better, h, 1.0) < objective_of(&worse, h, 1.0));
        assert!(objective_of(&worse, h, 1.0) < 3.0 * miss_step(h));
    }

    #[test]
    fn the_scan_leaves_the_search_one_evaluation_at_least() {
        assert_eq!(split_budget(400, 12), (12, 388));
        assert_eq!(split_budget(3, usize::MAX), (2, 1));
        assert_eq!(split_budget(1, 5), (0, 1));
        assert_eq!(split_budget(0, 5), (0, 1));
        assert_eq!(split_budget(10, 0), (0, 10));
    }
}
