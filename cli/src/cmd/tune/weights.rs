//! The LQR weight scan of `tune`: the scalings of the weights tried, each one evaluation of
//! `--budget`, and the basin of the one whose switch catches the most of the starting gains'
//! runs, soonest.

use super::round4;
use anyhow::{Context, Result};
use dynamics_api::System;
use rayon::prelude::*;

/// A scaling of the LQR weights tried by [`widest_basin`].
struct Candidate<const N: usize> {
    /// `log(rho^(n/2) / sqrt(det S))`, the tie-break.
    log_volume: f64,
    /// The active coordinates' `Q` and `R` scaled by `10^a` and `10^d`, `(a, d)`.
    scaling: (i32, i32),
    weights: controller::Weights,
    law: controller::LinearLaw<N>,
    /// The starts whose catch did not hold within the horizon: fewer ranks first.
    missed: usize,
    /// The quantile of the held-catch times (infinite when not caught), among as many missed.
    score: f64,
}

/// What [`widest_basin`] scans with.
pub(super) struct Scan {
    /// `--basin-samples`: the chosen scaling's estimate has them all, each candidate's a
    /// quarter.
    pub(super) samples: usize,
    /// The runs' horizon and hold (s).
    pub(super) horizon: f64,
    pub(super) hold: f64,
    /// The quantile of the held-catch times compared.
    pub(super) quantile: f64,
    /// The most scalings tried (each one evaluation of `--budget`): when it is fewer than
    /// the scan's, the set-up's own weights first, then the scan's order.
    pub(super) limit: usize,
}

/// Chooses the scalings of the LQR's weights (the active coordinates' `Q` by decades from 1
/// to 1e-3 and `R` from 0.1 to 10; or, when Bryson's `R` asks for less than 3% of the torque
/// limit, `R` by decades down to `0.1 / limit^2` first) whose basin
/// catches the starting gains' runs most and soonest: the most of `starts` with a held catch
/// within `horizon` under the basin rule, then the `quantile` of the times to it (ties, and
/// runs never caught, by the basin's volume `rho^(n/2) / sqrt(det S)`), and puts its law and
/// basin rule into the set-up. The
/// weights are rounded to 4 digits first, so that what the `[control]` snippet prints is what
/// was estimated. At most `scan.limit` scalings are tried; returns the note and how many were.
pub(super) fn widest_basin<const N: usize, S: System<N> + Sync>(
    s: &S,
    st: &mut crate::setup::Setup<N>,
    scan: &Scan,
    starts: &[controller::State<N>],
) -> Result<(String, usize)> {
    let Scan {
        samples,
        horizon,
        hold,
        quantile,
        limit,
    } = *scan;
    let w0 = st
        .weights
        .clone()
        .context("the basin search needs LQR weights")?;
    let up = st.upright;
    let reports = st.rule.clone();
    // Keep the set-up's choice of the rollout check (`--no-rollout`).
    let with_rollout = |rule: controller::SwitchRule<N>, horizon: f64| {
        if reports.rollout().is_some() {
            rule.with_rollout(controller::switch::Rollout::for_horizon(horizon))
        } else {
            rule
        }
    };
    // The candidates are compared on a quarter of the samples; the chosen one is estimated
    // again with all of them.
    let full = controller::roa::Options {
        boundary: samples,
        interior: samples / 2,
        dissipation: st.cfg.dissipation,
        ..Default::default()
    };
    let opts = controller::roa::Options {
        boundary: (samples / 4).max(32),
        interior: (samples / 8).max(16),
        bisections: 8,
        ..full
    };
    let mut tried = Vec::new();
    // The scalings tried (each once), and whether the limit left some of the scan out.
    let mut done: Vec<(i32, i32)> = Vec::new();
    let mut cut = false;
    // One candidate: the active coordinates' weights (q1 and q1dot) scaled by `qa` (a basin
    // wide in the directions the swing-up moves most) and R by `c`, `10^a` and `10^d`.
    let mut candidate = |a: i32, d: i32| -> Option<Candidate<N>> {
        if done.contains(&(a, d)) {
            return None;
        }
        if done.len() >= limit {
            cut = true;
            return None;
        }
        done.push((a, d));
        let (qa, c) = (10f64.powi(a), 10f64.powi(d));
        let r: Vec<f64> = w0.r.iter().map(|v| round4(v * c)).collect();
        let q: Vec<f64> =
            w0.q.iter()
                .enumerate()
                .map(|(i, v)| {
                    round4(if i < N || (N + 1..2 * N + 1).contains(&i) {
                        v * qa
                    } else {
                        *v
                    })
                })
                .collect();
        let Ok(w) = controller::Weights::new::<N>(&q, &r) else {
            return None;
        };
        let Ok(law) = controller::LinearLaw::lqr(s, up.q1, up.q2, &w.q_matrix(), &w.r_matrix())
        else {
            return None;
        };
        let Ok(cost) = controller::basin::cost_matrix(s, &law, Some((&w.q, &w.r))) else {
            return None;
        };
        let Ok((est, _)) =
            crate::cache::basin(s, &[], &st.ls, &law, &cost, st.cfg.torque_limit, &opts)
        else {
            tried.push(format!("Q1 x 1e{a}, R x 1e{d}: no basin"));
            return None;
        };
        let n = (2 * N + 2) as f64;
        let logdet: f64 = match cost.clone().cholesky() {
            Some(ch) => 2.0 * ch.l().diagonal().iter().map(|v| v.ln()).sum::<f64>(),
            None => return None,
        };
        let logvol = 0.5 * n * est.basin.rho.ln() - 0.5 * logdet;
        let rule = with_rollout(
            controller::SwitchRule::basin(
                &reports,
                est.basin.clone(),
                controller::switch::BASIN_SAFETY,
            ),
            est.horizon,
        );
        let mut cfg = st.cfg.clone();
        cfg.t_end = horizon;
        cfg.hold = hold;
        cfg.record = false;
        cfg.catch = Some(controller::Catch {
            law: law.clone(),
            rule: rule.clone(),
        });
        let mut times: Vec<f64> = starts
            .par_iter()
            .map(|x| {
                controller::simulate(s, x, &cfg, None)
                    .ok()
                    .and_then(|r| r.t_held(&rule, hold))
                    .unwrap_or(f64::INFINITY)
            })
            .collect();
        times.sort_by(f64::total_cmp);
        let missed = times.iter().filter(|t| t.is_infinite()).count();
        let k = ((quantile * times.len() as f64).ceil() as usize).clamp(1, times.len()) - 1;
        let score = times[k];
        tried.push(format!(
            "Q1 x 1e{a}, R x 1e{d}: {} of {} caught, {}, log-volume {logvol:.2}",
            times.len() - missed,
            times.len(),
            if score.is_finite() {
                format!("{score:.2} s")
            } else {
                "not caught".into()
            }
        ));
        Some(Candidate {
            log_volume: logvol,
            scaling: (a, d),
            weights: w,
            law,
            missed,
            score,
        })
    };
    let better = |a: &Candidate<N>, b: &Option<Candidate<N>>| {
        b.as_ref().is_none_or(|b| {
            (a.missed, a.score) < (b.missed, b.score)
                || (a.missed == b.missed && a.score == b.score && a.log_volume > b.log_volume)
        })
    };
    let mut best: Option<Candidate<N>> = None;
    let keep = |cand: Option<Candidate<N>>, best: &mut Option<Candidate<N>>| {
        if let Some(cand) = cand {
            if better(&cand, best) {
                *best = Some(cand);
            }
        }
    };
    // When Bryson's rule from the switching region asks for less than 3% of the torque limit
    // (`R > 1e3 / limit^2`; the reaction wheel's asks for 3e-4 of it), R by decades from
    // 0.1 / limit^2 (three times the limit) up to 10 times the set-up's, the active weights as
    // they are, then the active weights by decades at the best R and its neighbours; else the
    // active weights by 1 to 1e-3 and R by 0.1 to 10 around the set-up's. (Scanning that low
    // always made the rotary pendulum's plain tune take minutes instead of seconds: a lower R
    // gave it a smaller basin, so many more rollout checks per run.)
    let r_low = w0.r.iter().copied().fold(f64::INFINITY, f64::min);
    let low_decades = match st.cfg.torque_limit {
        Some(l) if r_low.is_finite() && r_low * l * l > 1e3 => {
            Some(((0.1 / (l * l) / r_low).log10().ceil() as i32).clamp(-6, 0))
        }
        _ => None,
    };
    // The scan's most scalings; under a smaller limit the set-up's own weights go first.
    let planned = match low_decades {
        Some(d_low) => (2 - d_low) as usize + 9,
        None => 12,
    };
    if limit < planned {
        keep(candidate(0, 0), &mut best);
    }
    match low_decades {
        Some(d_low) => {
            for d in d_low..=1 {
                keep(candidate(0, d), &mut best);
            }
            let d_best = best.as_ref().map_or(0, |b| b.scaling.1);
            for a in -3..=-1 {
                for d in (d_best - 1).max(d_low)..=d_best + 1 {
                    keep(candidate(a, d), &mut best);
                }
            }
        }
        None => {
            for a in (-3..=0).rev() {
                for d in -1..=1 {
                    keep(candidate(a, d), &mut best);
                }
            }
        }
    }
    let used = done.len();
    let Candidate {
        scaling: c,
        weights: w,
        law,
        ..
    } = best.context("no scaling of the LQR weights has a basin under the torque limit")?;
    let cost = controller::basin::cost_matrix(s, &law, Some((&w.q, &w.r)))?;
    let (est, hit) = crate::cache::basin(s, &[], &st.ls, &law, &cost, st.cfg.torque_limit, &full)?;
    st.rule = with_rollout(
        controller::SwitchRule::basin(
            &reports,
            est.basin.clone(),
            controller::switch::BASIN_SAFETY,
        ),
        est.horizon,
    );
    st.cfg.catch = Some(controller::Catch {
        law,
        rule: st.rule.clone(),
    });
    st.weights = Some(w);
    st.basin = Some((est, hit));
    Ok((
        format!(
            "LQR weights: the active coordinates' Q scaled by 1e{}, R by 1e{}: the most and soonest catches of the starting gains of {} scalings ({}){}",
            c.0,
            c.1,
            tried.len(),
            tried.join("; "),
            if cut {
                format!("; the scan stopped at {used} scalings, one evaluation of --budget each")
            } else {
                String::new()
            }
        ),
        used,
    ))
}
