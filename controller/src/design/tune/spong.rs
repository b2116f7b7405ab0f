//! Gains for Spong's law ([`crate::spong`]): no conditions to certify, so the search is on
//! the runs alone. A seeded log-uniform scan of the gain box finds a region that leaves the
//! bottom at all (on a damped robot most of the box stays hanging, so a local search from
//! the defaults sees a flat objective), then CMA-ES refines the best point found. The
//! objective is [`super::objective_of`]: the starts not caught first, then
//! [`super::Task::quantile`] of the times to a held catch, as for the paper's law. The sign of the pump's gains is kept from the starting gains.

use super::{minimize, objective_of, pool, run_start, split_budget, Search, StartRun, Stop, Task};
use crate::levelset::LevelSet;
use crate::sim::SwingLaw;
use crate::spong::Spong;
use crate::state::State;
use crate::Error;
use dynamics_api::{System, Vector};
use rayon::prelude::*;

/// The scan's box, in natural logs of `kp`, `kd`, `|ke| (E_des - E(x0))` and `sat`: wide
/// enough to hold Drake's acrobot gains (50, 5, 5 x 49 J, none) and those that swing the
/// damped double pendulum up (15-45, 0.5-4, 110-160, 500-2000).
const SCAN_BOX: [(f64, f64); 4] = [(0.0, 7.0), (-2.3, 4.6), (1.6, 9.2), (2.3, 9.2)];

/// One candidate's runs.
#[derive(Debug, Clone, PartialEq)]
pub struct SpongEvaluation<const N: usize> {
    /// The gains.
    pub law: Spong<N>,
    /// One run per start.
    pub runs: Vec<StartRun>,
    /// [`super::objective_of`] the runs: the starts not caught, then the quantile of the
    /// catch times.
    pub objective: f64,
}

/// The result of a search.
#[derive(Debug, Clone, PartialEq)]
pub struct SpongTuned<const N: usize> {
    /// The best evaluation.
    pub best: SpongEvaluation<N>,
    /// The starting gains' evaluation.
    pub initial: SpongEvaluation<N>,
    /// Candidates evaluated (scan and CMA-ES).
    pub evaluations: usize,
    /// Of which the scan's.
    pub scanned: usize,
    /// CMA-ES generations.
    pub generations: usize,
    /// Why CMA-ES stopped.
    pub stop: Stop,
}

/// Spong's gains for a task: the starts, horizon, catch and limits of [`Task`] (its margins
/// are not used).
pub struct SpongProblem<'a, const N: usize, S: System<N>> {
    system: &'a S,
    task: Task<N>,
    level_set: LevelSet<N>,
    /// `|E_des - E(x0)|`, at least a thousandth of the swing's energy `E_des - min F`:
    /// scales `ke`.
    bring: f64,
    /// The pump's sign, per active joint.
    sign: Vector<N>,
}

impl<'a, const N: usize, S: System<N> + Sync> SpongProblem<'a, N, S> {
    /// The problem; `initial` gives the pump's signs and `level_set` the `E_des` and `q1*`.
    pub fn new(
        system: &'a S,
        task: Task<N>,
        level_set: LevelSet<N>,
        initial: &Spong<N>,
    ) -> Result<Self, Error> {
        let x0 = task.starts.first().ok_or(Error::BadParameter {
            name: "starts",
            value: 0.0,
            why: "the search needs at least one start",
        })?;
        let e0 = x0.terms(system).energy;
        let swing = crate::switch::energy_swing(system, level_set.e_des);
        let bring = (level_set.e_des - e0).abs().max(1e-3 * swing).max(1e-12);
        Ok(Self {
            system,
            task,
            level_set,
            bring,
            sign: initial.ke.map(f64::signum),
        })
    }

    /// The gains at a point of the search space: `ln kp` (N), `ln kd` (N),
    /// `ln(|ke| bring)` (N), `ln sat`.
    pub fn law_of(&self, x: &[f64]) -> Spong<N> {
        let v = |k: usize| Vector::<N>::from_fn(|i, _| x[k * N + i].clamp(-30.0, 30.0).exp());
        Spong {
            level_set: self.level_set,
            kp: v(0),
            kd: v(1),
            ke: v(2).component_mul(&self.sign) / self.bring,
            pump_limit: x[3 * N].clamp(-30.0, 30.0).exp(),
        }
    }

    /// The point of `law` (an infinite pump limit maps to the scan box's top).
    pub fn point_of(&self, law: &Spong<N>) -> Vec<f64> {
        let sat = if law.pump_limit.is_finite() {
            law.pump_limit.ln()
        } else {
            SCAN_BOX[3].1
        };
        law.kp
            .iter()
            .map(|v| v.ln())
            .chain(law.kd.iter().map(|v| v.ln()))
            .chain(law.ke.iter().map(|v| (v.abs() * self.bring).ln()))
            .chain(std::iter::once(sat))
            .collect()
    }

    /// Every start under `law`.
    pub fn evaluate(&self, law: &Spong<N>) -> SpongEvaluation<N> {
        let t = &self.task;
        let runs: Vec<StartRun> = t.starts.iter().map(|x| self.run(law, x)).collect();
        let objective = objective_of(&runs, t.horizon, t.quantile);
        SpongEvaluation {
            law: *law,
            runs,
            objective,
        }
    }

    /// One start, summary only.
    pub fn run(&self, law: &Spong<N>, x0: &State<N>) -> StartRun {
        run_start(self.system, &self.task, SwingLaw::Spong(*law), x0)
    }

    /// The scan (`scan` points, seeded), then CMA-ES from the best of the scan and `initial`,
    /// with the rest of the budget; on a pool of `search.threads` threads.
    pub fn tune(
        &self,
        initial: &Spong<N>,
        scan: usize,
        search: &Search,
        progress: &mut (dyn FnMut(usize, f64) + Send),
    ) -> Result<SpongTuned<N>, Error> {
        pool(search.threads)?.install(|| self.search(initial, scan, search, progress))
    }

    fn search(
        &self,
        initial: &Spong<N>,
        scan: usize,
        search: &Search,
        progress: &mut (dyn FnMut(usize, f64) + Send),
    ) -> Result<SpongTuned<N>, Error> {
        let init = self.evaluate(initial);
        let f = |x: &[f64]| self.evaluate(&self.law_of(x)).objective;
        let (scan, rest) = split_budget(search.budget, scan);
        let points: Vec<Vec<f64>> = (0..scan as u64)
            .map(|k| {
                (0..3 * N + 1)
                    .map(|i| {
                        let (lo, hi) = SCAN_BOX[(i / N).min(3)];
                        lo + (hi - lo) * crate::sim::uniform_draw(search.seed, k, i as u64)
                    })
                    .collect()
            })
            .collect();
        let values: Vec<f64> = points.par_iter().map(|x| f(x)).collect();
        progress(
            1 + scan,
            init.objective
                .min(values.iter().copied().fold(f64::INFINITY, f64::min)),
        );
        let (mut x0, mut f0) = (self.point_of(initial), init.objective);
        for (x, v) in points.into_iter().zip(values) {
            if v < f0 {
                (x0, f0) = (x, v);
            }
        }
        let rest = Search {
            budget: rest,
            sigma: search.sigma,
            ..*search
        };
        let mut shifted = |e: usize, b: f64| progress(e + scan, b);
        let found = minimize(x0, f0, &f, &rest, &mut shifted)?;
        let best = if found.value < init.objective {
            self.evaluate(&self.law_of(&found.x))
        } else {
            init.clone()
        };
        Ok(SpongTuned {
            best,
            initial: init,
            evaluations: found.evaluations + scan,
            scanned: scan,
            generations: found.generations,
            stop: found.stop,
        })
    }
}
