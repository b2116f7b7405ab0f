//! An inner estimate of the region of attraction of the linear law at the top, under the
//! torque limit, as a sublevel set `e' S e <= rho` of its cost-to-go ([`crate::basin`]).
//!
//! **What it certifies (sampled, not a proof).** For a seeded set of `boundary` unit
//! directions `u_k` in the metric of `S` (standard normal draws, normalized), the points on
//! the level set `e = sqrt(rho) L^-T u_k` (`S = L L'`), and `interior` more points at radii
//! drawn uniformly in the ellipsoid's volume, a level `rho` passes when
//! from every point, the hybrid simulator ([`crate::simulate`]) with the linear law from
//! `t = 0` and the torque limit keeps `e' S e` below `lost_ratio rho` and ends its horizon
//! with `e' S e <= rho / 20` (caught and held), and no active joint past a travel limit
//! ([`Options::travel`]); [`estimate_on`] runs the samples on plants unlike the model. The
//! estimate `rho` is the largest level that passes, by decades and then bisection in
//! `log rho`; the passive angle's half-width is kept at most `pi/2` (the cost wraps the
//! angle).
//!
//! Reported beside it, `rho_decrease <= rho`: the largest level at which also
//! `d/dt (e' S e) = 2 e' S f(x, sat(u(x))) < 0` at every sample, for the full nonlinear model
//! with the saturated law (a sampled Lyapunov certificate: the smaller set is not left). The
//! switch uses `rho` (runs that leave the ellipsoid for a while and come back are caught and
//! held all the same); a run that goes past `lost_ratio rho` is lost. It is
//! deterministic for a seed and the number of threads does not change it (each sample is a
//! pure function of its index). Between samples nothing is checked: the default 512 boundary
//! and 256 interior points in `2N + 2` dimensions are dense in the sense of a Monte Carlo
//! estimate, not of a covering.

use crate::basin::Basin;
use crate::levelset::LevelSet;
use crate::sim::{normal_draw, simulate, simulate_plant, Catch, Config, SwingLaw};
use crate::state::State;
use crate::switch::{LinearLaw, SwitchRule};
use crate::Error;
use dynamics_api::{System, Vector};
use nalgebra::DMatrix;
use rayon::prelude::*;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::Instant;

/// The most simulated time one estimate may plan (s): every level whose runs are checked
/// counts its samples times the horizon before it is checked (the failing sample stops a
/// level early, but the count is the plan, so the estimate stays deterministic). Past it the
/// bisection stops at the largest level verified so far (`limited_by = "budget"`: a smaller,
/// still verified `rho`); when not even the first level fits, or no level passed before it
/// ran out, the estimate is an error naming the samples and the horizon. The systems built
/// here plan at most about 40,000 s with the default samples (the default 768 samples and a
/// horizon of 1 to 5 s, up to 27 levels); a horizon at its 30 s cap plans 23,000 s a level.
pub const MAX_SIMULATED: f64 = 100_000.0;

/// How densely and how long the basin is checked.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Options {
    /// Points on the level set.
    pub boundary: usize,
    /// Points inside it.
    pub interior: usize,
    /// Seed of the directions.
    pub seed: u64,
    /// Simulated seconds from each boundary point; `None`: from the slowest closed-loop pole,
    /// `3 ln(20) / (2 sigma)` clamped to `[1, 30]` s.
    pub horizon: Option<f64>,
    /// Bisection steps in `log10 rho` after the decades.
    pub bisections: usize,
    /// A run whose cost exceeds `lost_ratio rho` is lost.
    pub lost_ratio: f64,
    /// The plant's dissipation acts in the sampled runs and the decrease check (as
    /// [`Config::dissipation`]); `false` estimates the basin on the conservative plant.
    pub dissipation: bool,
    /// The active joints' travel limits `(lower, upper)` (a rig's): a sampled run that takes
    /// a joint past one fails.
    pub travel: [(f64, f64); dynamics_api::rig::MAX_JOINTS],
    /// The most simulated time the estimate plans (s); [`MAX_SIMULATED`] by default, which
    /// is what the command line uses.
    pub budget: f64,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            boundary: 512,
            interior: 256,
            seed: 1,
            horizon: None,
            bisections: 10,
            lost_ratio: 2.0,
            dissipation: true,
            travel: [(f64::NEG_INFINITY, f64::INFINITY); dynamics_api::rig::MAX_JOINTS],
            budget: MAX_SIMULATED,
        }
    }
}

/// The estimate and what it took.
#[derive(Debug, Clone, PartialEq)]
pub struct Estimate<const N: usize> {
    /// The basin at the largest level whose sampled runs were all caught and held.
    pub basin: Basin<N>,
    /// The largest level (at most `basin.rho`) at which the cost also falls at every sample:
    /// a sampled Lyapunov certificate, so the set `e' S e <= rho_decrease` is (at the
    /// samples) never left. 0 when no level passed.
    pub rho_decrease: f64,
    /// Sample points per level checked (boundary + interior).
    pub samples: usize,
    /// Levels checked.
    pub levels: usize,
    /// Simulations run in all. A level's check stops at its first failing sample, and its
    /// samples run in parallel, so this count varies from run to run; `rho` does not.
    pub simulations: usize,
    /// The horizon of each simulation (s).
    pub horizon: f64,
    /// Wall time (s).
    pub seconds: f64,
    /// What stopped `rho` from growing: `"simulation"` (a sampled run was not held),
    /// `"angle"` (the passive angle's half-width reached `pi/2`) or `"budget"` (the bisection
    /// stopped at [`MAX_SIMULATED`]).
    pub limited_by: &'static str,
}

/// What the search for the largest passing level found.
enum Found {
    /// The level and what stopped it from growing (see [`Estimate::limited_by`]).
    Level(f64, &'static str),
    /// No level passed within 16 decades.
    Nothing,
    /// The budget ran out before a level passed.
    OutOfBudget,
}

/// Unit directions in `2N + 2` dimensions and interior radii, seeded.
fn directions<const N: usize>(opts: &Options) -> Vec<(Vec<f64>, f64)> {
    let n = 2 * N + 2;
    let total = opts.boundary + opts.interior;
    (0..total)
        .map(|k| {
            let mut u: Vec<f64> = (0..n)
                .map(|i| normal_draw(opts.seed, k as u64, i as u64))
                .collect();
            let norm = u.iter().map(|v| v * v).sum::<f64>().sqrt().max(1e-300);
            u.iter_mut().for_each(|v| *v /= norm);
            let r = if k < opts.boundary {
                1.0
            } else {
                // Uniform in volume: r = U^(1/n), U from one more draw mapped to (0, 1).
                let z = normal_draw(opts.seed ^ 0x5eed, k as u64, 0);
                let p = 0.5 * (1.0 + erf(z / std::f64::consts::SQRT_2));
                p.clamp(1e-6, 1.0).powf(1.0 / n as f64)
            };
            (u, r)
        })
        .collect()
}

/// The error function (Abramowitz and Stegun 7.1.26, |error| < 1.5e-7: only maps a normal
/// draw to a uniform one).
fn erf(x: f64) -> f64 {
    let t = 1.0 / (1.0 + 0.327_591_1 * x.abs());
    let y = 1.0
        - (((((1.061_405_429 * t - 1.453_152_027) * t) + 1.421_413_741) * t - 0.284_496_736) * t
            + 0.254_829_592)
            * t
            * (-x * x).exp();
    y.copysign(x)
}

/// `check(k)` for the samples `order[0], order[1], ..` on the pool's threads, each thread
/// taking the next sample in the order, until one fails: every sample's value when all pass
/// (indexed by sample), else the samples that failed (the first, and any others running at
/// the time).
fn in_order(
    order: &[usize],
    check: impl Fn(usize) -> Option<f64> + Sync,
) -> Result<Vec<f64>, Vec<usize>> {
    let next = AtomicUsize::new(0);
    let stop = AtomicBool::new(false);
    let values = Mutex::new(vec![f64::NAN; order.len()]);
    let failed = Mutex::new(Vec::new());
    rayon::scope(|s| {
        for _ in 0..rayon::current_num_threads().min(order.len()) {
            s.spawn(|_| {
                while !stop.load(Ordering::Relaxed) {
                    let Some(&k) = order.get(next.fetch_add(1, Ordering::Relaxed)) else {
                        break;
                    };
                    match check(k) {
                        Some(v) => values.lock().expect("not poisoned")[k] = v,
                        None => {
                            stop.store(true, Ordering::Relaxed);
                            failed.lock().expect("not poisoned").push(k);
                        }
                    }
                }
            });
        }
    });
    let failed = failed.into_inner().expect("not poisoned");
    if failed.is_empty() {
        Ok(values.into_inner().expect("not poisoned"))
    } else {
        Err(failed)
    }
}

/// The horizon of the estimate's simulations: the given one, else three time constants of
/// the slowest closed-loop mode (over the model and the plants) to a cost 20 times smaller, within [1, 30] s.
fn horizon_of(opts: &Options, sigma: f64) -> f64 {
    opts.horizon
        .unwrap_or_else(|| (3.0 * 20f64.ln() / (2.0 * sigma)).clamp(1.0, 30.0))
}

/// The slowest decay rate of the closed loop `A - B K` of `law` over the model and `plants`.
fn slowest_decay<const N: usize, S: System<N>>(
    system: &S,
    plants: &[S],
    law: &LinearLaw<N>,
) -> f64 {
    std::iter::once(system)
        .chain(plants)
        .map(|p| {
            let (a, b) = crate::switch::linear_model(p, &law.x_eq, &law.u_eq);
            (a - b * &law.k)
                .complex_eigenvalues()
                .iter()
                .map(|c| -c.re)
                .fold(f64::INFINITY, f64::min)
        })
        .fold(f64::INFINITY, f64::min)
}

/// The angle cap of `rho`: the level whose ellipsoid reaches a quarter turn of the passive
/// angle.
fn rho_angle_of<const N: usize>(unit: &Basin<N>) -> f64 {
    (std::f64::consts::FRAC_PI_2 / unit.half_widths()[N]).powi(2)
}

/// What [`estimate`] can produce for one problem, found without simulating: a stored
/// estimate (the command line's cache) outside it was not made by `estimate` and is not used.
#[derive(Debug, Clone, PartialEq)]
pub struct Range {
    /// The horizon every simulation of the estimate has (s), exactly.
    pub horizon: f64,
    /// The least and largest `rho`: 16 decades below the angle cap, and the cap.
    pub rho: (f64, f64),
    /// The samples (boundary plus interior).
    pub samples: usize,
    /// The most levels tried: the cap, 16 decades and the bisections, for `rho` and again
    /// for `rho_decrease`.
    pub levels: usize,
}

/// The [`Range`] of [`estimate`] for these arguments.
pub fn range<const N: usize, S: System<N>>(
    system: &S,
    plants: &[S],
    law: &LinearLaw<N>,
    s: &DMatrix<f64>,
    opts: &Options,
) -> Result<Range, Error> {
    let unit = Basin::new(law.x_eq, s, 1.0)?;
    let sigma = slowest_decay(system, plants, law);
    let hi = rho_angle_of(&unit);
    Ok(Range {
        horizon: horizon_of(opts, sigma),
        rho: (hi * 1e-16, hi),
        samples: opts.boundary + opts.interior,
        levels: 2 * (1 + 16 + opts.bisections),
    })
}

/// The largest level `rho` of the cost-to-go `S` of `law` that passes the checks of the
/// module documentation, with `torque_limit` on every motor torque. `ls` only fills the
/// simulator's configuration (the runs start caught).
pub fn estimate<const N: usize, S: System<N> + Sync>(
    system: &S,
    ls: &LevelSet<N>,
    law: &LinearLaw<N>,
    s: &DMatrix<f64>,
    torque_limit: Option<f64>,
    opts: &Options,
) -> Result<Estimate<N>, Error> {
    estimate_on(system, &[], ls, law, s, torque_limit, opts)
}

/// [`estimate`] over plants unlike the model: sample `k` is simulated on
/// `plants[k % plants.len()]` (the model's own dynamics when `plants` is empty), under the
/// linear law (which needs no model), so `rho` is the largest level held on every plant that
/// its samples meet. The decrease check stays on the model.
pub fn estimate_on<const N: usize, S: System<N> + Sync>(
    system: &S,
    plants: &[S],
    ls: &LevelSet<N>,
    law: &LinearLaw<N>,
    s: &DMatrix<f64>,
    torque_limit: Option<f64>,
    opts: &Options,
) -> Result<Estimate<N>, Error> {
    let started = Instant::now();
    if opts.boundary == 0 {
        return Err(Error::BadParameter {
            name: "basin boundary samples",
            value: 0.0,
            why: "must be at least 1",
        });
    }
    crate::positive("basin lost ratio", opts.lost_ratio)?;
    crate::positive("basin budget", opts.budget)?;
    let n = 2 * N + 2;
    let unit = Basin::new(law.x_eq, s, 1.0)?;
    let chol = unit
        .s()
        .cholesky()
        .ok_or_else(|| Error::Linear("basin: S is not positive definite".into()))?;
    // e = L^-T u for S = L L' has e' S e = u' u = 1.
    let lt = chol.l().transpose();
    let dirs: Vec<Vec<f64>> = directions::<N>(opts)
        .into_iter()
        .map(|(u, r)| {
            let e = lt
                .clone()
                .solve_upper_triangular(&nalgebra::DVector::from_vec(u))
                .expect("L is invertible");
            e.iter().map(|v| v * r).collect()
        })
        .collect();
    // On plants unlike the model the closed loop may decay more slowly: the horizon is the
    // slowest one's.
    let sigma = slowest_decay(system, plants, law);
    let horizon = horizon_of(opts, sigma);
    crate::positive("basin horizon", horizon)?;
    let rho_angle = rho_angle_of(&unit);

    let mut cfg = Config::new(SwingLaw::LevelSet(*ls), horizon);
    cfg.torque_limit = torque_limit;
    cfg.record = false;
    cfg.hold = horizon;
    cfg.solver.max_steps = 200_000;
    cfg.dissipation = opts.dissipation;
    cfg.catch = Some(Catch {
        law: law.clone(),
        rule: SwitchRule::always(law.x_eq.q1, law.x_eq.q2),
    });
    let sat = |u: Vector<N>| match torque_limit {
        Some(l) => u.map(|v| v.clamp(-l, l)),
        None => u,
    };
    let point = |d: &[f64], rho: f64| -> State<N> {
        let k = rho.sqrt();
        let mut v = law.x_eq.to_vec();
        for i in 0..n {
            v[i] += k * d[i];
        }
        State::from_slice(&v).expect("length 2N + 2")
    };
    let simulations = AtomicUsize::new(0);
    // The order the samples are tried in: a level passes only if every sample does, so the
    // order changes how soon a failing level is found, never whether it passes. The samples
    // that failed the last failing level come first, then the others by how near their run
    // ended to `rho / 20` at the last passing level (nearest first), then by index.
    let order = Mutex::new((0..dirs.len()).collect::<Vec<usize>>());
    // Every sample's run is caught and held (boundary and interior).
    let held = |rho: f64| -> bool {
        let basin = unit.with_rho(rho);
        let mut c = cfg.clone();
        if let Some(catch) = &mut c.catch {
            catch.rule = SwitchRule::always(law.x_eq.q1, law.x_eq.q2)
                .with_basin(basin.clone(), f64::INFINITY);
        }
        c.lost_ratio = opts.lost_ratio;
        // The final cost over `rho / 20` of sample `k`'s run (passed below 1), or `None`
        // when it failed.
        let check = |k: usize| -> Option<f64> {
            simulations.fetch_add(1, Ordering::Relaxed);
            let x = point(&dirs[k], rho);
            let run = match plants.get(k % plants.len().max(1)) {
                Some(plant) => simulate_plant(plant, system, &x, &c, None),
                None => simulate(system, &x, &c, None),
            }
            .ok()?;
            let ratio = basin.cost(&run.stats.last.x) / (rho / 20.0);
            let held = run.end == crate::record::End::Completed
                && ratio <= 1.0
                && run.stats.within_travel(&opts.travel);
            held.then_some(ratio)
        };
        let trial = order.lock().expect("not poisoned").clone();
        let result = in_order(&trial, check);
        let mut order = order.lock().expect("not poisoned");
        match result {
            Ok(ratios) => {
                order.sort_by(|&a, &b| ratios[b].total_cmp(&ratios[a]).then(a.cmp(&b)));
                true
            }
            Err(failed) => {
                order.retain(|k| !failed.contains(k));
                let mut front = failed;
                front.sort_unstable();
                front.append(&mut order);
                *order = front;
                false
            }
        }
    };
    // The cost falls at every sample.
    let decreasing = |rho: f64| -> bool {
        let basin = unit.with_rho(rho);
        dirs.par_iter().all(|d| {
            let x = point(d, rho);
            let t = x.terms(system);
            if !t.is_finite() {
                return false;
            }
            let u = sat(law.input(&x));
            let (q1dd, q2dd) = match system.dissipation().filter(|_| opts.dissipation) {
                Some(d) => d.accelerations(&t, &x.q1dot, x.q2dot, &u),
                None => t.accelerations(&u),
            };
            let xdot = State::new(x.q1dot, x.q2dot, q1dd, q2dd);
            let rate = basin.cost_rate(&x, &xdot);
            rate.is_finite() && rate < 0.0
        })
    };
    let mut levels = 0usize;
    // The simulated time planned so far, and each checked level's (samples x horizon).
    let mut planned = 0.0f64;
    let per_level = dirs.len() as f64 * horizon;
    // The largest level in [.., hi] that passes `ok`: decades down from `hi`, then bisection
    // in log10. A level costs `cost` of the budget before it is checked.
    let mut largest = |hi: f64, ok: &dyn Fn(f64) -> bool, cost: f64| -> Found {
        let mut check = |level: f64| -> Option<bool> {
            if planned + cost > opts.budget {
                return None;
            }
            planned += cost;
            levels += 1;
            Some(ok(level))
        };
        match check(hi) {
            None => return Found::OutOfBudget,
            Some(true) => return Found::Level(hi, "angle"),
            Some(false) => {}
        }
        let mut up = hi.log10();
        let mut lo = None;
        for d in 1..=16 {
            let l = hi.log10() - d as f64;
            match check(10f64.powf(l)) {
                None => return Found::OutOfBudget,
                Some(true) => {
                    lo = Some(l);
                    break;
                }
                Some(false) => up = l,
            }
        }
        let Some(mut lo) = lo else {
            return Found::Nothing;
        };
        for _ in 0..opts.bisections {
            let mid = 0.5 * (lo + up);
            match check(10f64.powf(mid)) {
                None => return Found::Level(10f64.powf(lo), "budget"),
                Some(true) => lo = mid,
                Some(false) => up = mid,
            }
        }
        Found::Level(10f64.powf(lo), "simulation")
    };
    let (rho, limited_by) = match largest(rho_angle, &held, per_level) {
        Found::Level(rho, why) => (rho, why),
        Found::Nothing => {
            return Err(Error::Linear(format!(
                "no basin: the linear law does not hold the runs from the level set e' S e = {:.3e} (16 decades below the angle cap) under the torque limit",
                rho_angle * 1e-16
            )))
        }
        Found::OutOfBudget => {
            return Err(Error::Linear(format!(
                "no basin within the estimate's budget of {} simulated seconds (controller::roa::MAX_SIMULATED): each level checked plans {} samples x {horizon:.3} s = {per_level:.0} s, and no level passed in the {levels} that fit; fewer samples (--basin-samples) or a faster-settling linear law (its slowest closed-loop mode sets the horizon)",
                opts.budget,
                dirs.len()
            )))
        }
    };
    // The decrease check simulates nothing: it is not counted.
    let rho_decrease = match largest(rho, &decreasing, 0.0) {
        Found::Level(r, _) => r,
        _ => 0.0,
    };
    Ok(Estimate {
        basin: unit.with_rho(rho),
        rho_decrease,
        samples: dirs.len(),
        levels,
        simulations: simulations.into_inner(),
        horizon,
        seconds: started.elapsed().as_secs_f64(),
        limited_by,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn in_order_runs_every_sample_once_when_all_pass() {
        let order: Vec<usize> = (0..200).rev().collect();
        let calls: Vec<AtomicUsize> = (0..200).map(|_| AtomicUsize::new(0)).collect();
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(3)
            .build()
            .unwrap();
        let values = pool
            .install(|| {
                in_order(&order, |k| {
                    calls[k].fetch_add(1, Ordering::Relaxed);
                    Some(k as f64 * 0.5)
                })
            })
            .unwrap();
        for (k, v) in values.iter().enumerate() {
            assert_eq!(*v, k as f64 * 0.5);
            assert_eq!(calls[k].load(Ordering::Relaxed), 1, "sample {k}");
        }
    }

    #[test]
    fn in_order_stops_at_a_failure_and_names_only_failing_samples() {
        // Samples 150 and 170 fail; tried in index order, the first failure stops the rest
        // (a thread may finish the sample it had started).
        let order: Vec<usize> = (0..400).collect();
        let calls = AtomicUsize::new(0);
        let failed = in_order(&order, |k| {
            calls.fetch_add(1, Ordering::Relaxed);
            (k != 150 && k != 170).then_some(0.0)
        })
        .unwrap_err();
        assert!(!failed.is_empty());
        assert!(failed.iter().all(|k| *k == 150 || *k == 170), "{failed:?}");
        let n = calls.load(Ordering::Relaxed);
        assert!(
            n <= 171 + rayon::current_num_threads(),
            "{n} checks after a failure at 150"
        );
        // The failing sample first: one check.
        let front: Vec<usize> = std::iter::once(170).chain(0..170).collect();
        calls.store(0, Ordering::Relaxed);
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap();
        let failed = pool
            .install(|| {
                in_order(&front, |k| {
                    calls.fetch_add(1, Ordering::Relaxed);
                    (k != 150 && k != 170).then_some(0.0)
                })
            })
            .unwrap_err();
        assert_eq!((failed, calls.load(Ordering::Relaxed)), (vec![170], 1));
    }
}
