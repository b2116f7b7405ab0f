//! Sweeps of the hybrid simulator: many runs over initial states, plant parameters,
//! imperfections and the two laws of Remark 6, summarized as statistics.
//!
//! Generic over [`dynamics_api::System`]; no concrete system is named.
//!
//! - **Deterministic.** Run `i` is a pure function of the plan and `i` (its noise seed is
//!   mixed from the sweep seed and `i`), rows are written in index order, and every number is
//!   printed in Rust's shortest round-trip form; so `runs.csv` and `summary.json` are
//!   byte-identical for any thread count and any sharding.
//! - **Crash-safe.** Rows are appended a chunk at a time and flushed to disk; `resume` drops a
//!   torn last line and continues after the last complete row.
//! - **Sharded.** Shard `K/N` runs the indices `i` with `i mod N = K`; [`merge`] joins shard
//!   directories into exactly the files an unsharded run writes.
//!
//! The starts of a sweep over the rotary pendulum (a dev-dependency here), as
//! `--over "theta=-3.0:0.0:4 theta_dot=-2:2:3"` gives them:
//!
//! ```
//! use dynamics_api::System;
//! let pendulum = systems::RotaryPendulum::default();
//! let axes = sweep::spec::parse_axes(pendulum.info(), "theta=-3.0:0.0:4 theta_dot=-2:2:3", false)
//!     .unwrap();
//! let starts = sweep::spec::points(&axes, sweep::spec::Design::Grid, 1);
//! assert_eq!(starts.len(), 12);
//! assert_eq!(starts[0], [-3.0, -2.0]);
//! assert_eq!(starts[11], [0.0, 2.0]);
//! ```

#![warn(missing_docs)]

pub mod maps;
pub mod spec;
pub mod stats;
pub mod store;

use controller::{simulate_plant, Config, Error as SimError, Noise, State, SwingLaw, SwitchRule};
use dynamics_api::System;
use rayon::prelude::*;
use spec::{Axis, Target};
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

/// Errors of a sweep: a bad specification, files, or a plan that cannot be built.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A bad `--over`, `--mismatch`, `--noise`, `--shard` or similar.
    #[error("{0}")]
    Spec(String),
    /// Reading or writing the sweep's files.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// What went wrong.
        source: std::io::Error,
    },
    /// A sweep directory that does not fit what was asked (resume, merge).
    #[error("{0}")]
    Files(String),
    /// Stopped by the caller ([`run_cancellable`]) after `done` runs, every one of them
    /// written: `--resume` continues it.
    #[error(
        "stopped after {done} of {total} runs (the rows so far are written; resume continues)"
    )]
    Cancelled {
        /// Runs in the directory.
        done: usize,
        /// Runs of this shard.
        total: usize,
    },
}

/// Runs of one sweep (starts times laws), the cap of the command line and of a `sweep.json`
/// read by merge: `runs.csv` stays under its 1 GiB read limit and the starts' table in memory
/// under about 100 MB per axis.
pub const MAX_RUNS: usize = 2_000_000;

/// The names a sweep gives its laws (the `law` column of `runs.csv`); a row naming another is
/// refused, and only these names go into figure file names.
pub const LAW_NAMES: &[&str] = &["level-set", "fantoni-lozano", "spong"];

/// Everything the runs share.
#[derive(Debug, Clone)]
pub struct Plan<const N: usize> {
    /// The axes and one value per axis for each start.
    pub axes: Vec<Axis>,
    /// One value per axis for each start.
    pub starts: Vec<Vec<f64>>,
    /// The laws each start is run with (one, or both laws of Remark 6), with their names.
    pub laws: Vec<(String, SwingLaw<N>)>,
    /// The initial state the axes modify.
    pub x0: State<N>,
    /// The run configuration (the swing law is replaced by each of `laws`).
    pub cfg: Config<N>,
    /// The switching rule (decides "caught" at the end).
    pub rule: Option<SwitchRule<N>>,
    /// Fixed plant parameters (index, value) on top of which the axes act.
    pub mismatch: Vec<(usize, f64)>,
    /// Measurement noise standard deviations per state component (needs a rate).
    pub noise: Option<State<N>>,
    /// The sweep seed.
    pub seed: u64,
}

impl<const N: usize> Plan<N> {
    /// Number of runs.
    pub fn total(&self) -> usize {
        self.starts.len() * self.laws.len()
    }

    /// The CSV header.
    pub fn header(&self) -> String {
        let mut h = vec!["index".to_string(), "law".into()];
        h.extend(self.axes.iter().map(|a| a.name.clone()));
        for c in [
            "outcome",
            "t_level_set",
            "t_switch",
            "brakings",
            "peak_torque",
            "v_final",
        ] {
            h.push(c.into());
        }
        h.join(",")
    }
}

/// The outcome kind of a failed run (the error's kind).
fn error_kind(e: &SimError) -> &'static str {
    match e {
        SimError::Zeno { .. } => "zeno",
        SimError::BlowUp { .. } => "blow-up",
        SimError::SingularDynamics { .. } => "singular-dynamics",
        SimError::SingularLaw { .. } => "singular-law",
        SimError::OutsideDomain { .. } => "outside-domain",
        SimError::Tolerance { .. } => "tolerance",
        SimError::TooManySteps { .. } => "too-many-steps",
        SimError::NonFiniteState { .. } => "non-finite-state",
        _ => "error",
    }
}

fn num(v: Option<f64>) -> String {
    v.map_or(String::new(), |x| format!("{x}"))
}

/// Runs index `i` and returns its CSV row (without the newline).
pub fn run_one<const N: usize, S: System<N>>(plan: &Plan<N>, model: &S, i: usize) -> String {
    let nl = plan.laws.len();
    let (start, law) = (i / nl, i % nl);
    let vals = &plan.starts[start];
    let mut x = plan.x0.to_vec();
    let mut p = model.parameters();
    let nominal = p.clone();
    for &(k, v) in &plan.mismatch {
        p[k] = v;
    }
    for (a, &v) in plan.axes.iter().zip(vals) {
        match a.target {
            Target::State(k) => x[k] = v,
            Target::Param(k) => p[k] = v,
        }
    }
    let mut cfg = plan.cfg.clone();
    cfg.record = false;
    cfg.swing = plan.laws[law].1;
    cfg.noise = plan.noise.map(|std| Noise {
        std,
        seed: spec::mix(plan.seed ^ spec::mix(i as u64)),
    });
    let x0 = State::from_slice(&x).expect("state length");
    let owned;
    let plant = if p == nominal {
        model
    } else {
        owned = model.with_parameters(&p);
        match &owned {
            Some(s) => s,
            None => return row(plan, i, law, vals, "cannot-rebuild-plant", None),
        }
    };
    let r = simulate_plant(plant, model, &x0, &cfg, None);
    match r {
        Ok(run) => {
            let sum = run.summary(plan.rule.as_ref());
            let kind = match sum.end {
                controller::End::Lost => "lost",
                controller::End::Diverged => "diverged",
                e @ controller::End::Fault(_) => e.name(),
                controller::End::Completed if sum.caught => "caught",
                controller::End::Completed => "not-caught",
            };
            let peak = sum.peak_torque.iter().copied().fold(0.0, f64::max);
            row(
                plan,
                i,
                law,
                vals,
                kind,
                Some((
                    sum.t_level_set,
                    sum.t_switch,
                    sum.brakings,
                    peak,
                    sum.v_final,
                )),
            )
        }
        Err(e) => row(plan, i, law, vals, error_kind(&e), None),
    }
}

type Numbers = (Option<f64>, Option<f64>, usize, f64, f64);

fn row<const N: usize>(
    plan: &Plan<N>,
    i: usize,
    law: usize,
    vals: &[f64],
    kind: &str,
    n: Option<Numbers>,
) -> String {
    let mut f = vec![i.to_string(), plan.laws[law].0.clone()];
    f.extend(vals.iter().map(|v| format!("{v}")));
    f.push(kind.to_string());
    match n {
        Some((tl, ts, b, pk, v)) => {
            f.extend([
                num(tl),
                num(ts),
                b.to_string(),
                format!("{pk}"),
                format!("{v}"),
            ]);
        }
        None => f.extend(std::iter::repeat_n(String::new(), 5)),
    }
    f.join(",")
}

/// How to run: threads, shard, resume, chunk size and a progress callback.
pub struct RunOptions<'a> {
    /// Worker threads (0: all cores).
    pub threads: usize,
    /// Shard `(K, N)`.
    pub shard: (usize, usize),
    /// Continue a sweep that was interrupted.
    pub resume: bool,
    /// Runs per appended chunk.
    pub chunk: usize,
    /// Called with (runs done, runs in this shard) after every chunk.
    pub progress: &'a (dyn Fn(usize, usize) + Sync),
}

/// Parses `K/N` (N at most [`MAX_RUNS`]).
pub fn parse_shard(text: &str) -> Result<(usize, usize), Error> {
    let bad = || Error::Spec(format!("--shard: `{text}` is not K/N with 0 <= K < N"));
    let (k, n) = text.split_once('/').ok_or_else(bad)?;
    let (k, n): (usize, usize) = (
        k.trim().parse().map_err(|_| bad())?,
        n.trim().parse().map_err(|_| bad())?,
    );
    if n == 0 || k >= n || n > MAX_RUNS {
        return Err(bad());
    }
    Ok((k, n))
}

/// Runs the plan's runs of one shard into `dir` (`runs.csv`, `timing.csv`, `summary.json`;
/// `manifest` goes to `sweep.json` and must match on resume). Returns the runs done now.
pub fn run<const N: usize, S: System<N> + Sync>(
    plan: &Plan<N>,
    model: &S,
    manifest: &serde_json::Value,
    dir: &Path,
    opts: &RunOptions,
) -> Result<usize, Error> {
    run_cancellable(plan, model, manifest, dir, opts, &AtomicBool::new(false))
}

/// [`run`], stopped cleanly when `cancel` is set: the chunk under way finishes and is
/// written, and the call returns [`Error::Cancelled`] (the files are as after an
/// interrupted sweep, which `resume` continues).
pub fn run_cancellable<const N: usize, S: System<N> + Sync>(
    plan: &Plan<N>,
    model: &S,
    manifest: &serde_json::Value,
    dir: &Path,
    opts: &RunOptions,
    cancel: &AtomicBool,
) -> Result<usize, Error> {
    let (k, n) = opts.shard;
    let mine: Vec<usize> = (0..plan.total()).filter(|i| i % n == k).collect();
    let mut files = store::Files::open(dir, manifest, &plan.header(), opts.resume)?;
    let done = files.done();
    if done.len() > mine.len() || done.iter().zip(&mine).any(|(a, b)| a != b) {
        return Err(Error::Files(format!(
            "{}: its rows are not the first runs of this sweep and shard",
            dir.display()
        )));
    }
    let nl = plan.laws.len().max(1);
    if let Some((i, l)) = done
        .iter()
        .zip(files.done_laws())
        .find(|(i, l)| plan.laws.get(*i % nl).map(|x| &x.0) != Some(*l))
    {
        return Err(Error::Files(format!(
            "{}: row {i} names the law `{l}`, not this sweep's `{}` (the file was edited; run that sweep again)",
            dir.join("runs.csv").display(),
            plan.laws.get(i % nl).map_or("?", |x| x.0.as_str())
        )));
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(opts.threads)
        .build()
        .map_err(|e| Error::Spec(format!("--threads: {e}")))?;
    let todo = &mine[done.len()..];
    let mut count = done.len();
    (opts.progress)(count, mine.len());
    for chunk in todo.chunks(opts.chunk.max(1)) {
        if cancel.load(Ordering::Relaxed) {
            return Err(Error::Cancelled {
                done: count,
                total: mine.len(),
            });
        }
        let rows: Vec<(String, f64)> = pool.install(|| {
            chunk
                .par_iter()
                .map(|&i| {
                    let t0 = Instant::now();
                    let r = run_one(plan, model, i);
                    (r, t0.elapsed().as_secs_f64())
                })
                .collect()
        });
        files.append(chunk, &rows)?;
        count += chunk.len();
        (opts.progress)(count, mine.len());
    }
    store::write_summary(dir, &plan.header())?;
    Ok(todo.len())
}

/// Joins shard directories into `out`: the same `runs.csv`, `summary.json` and `timing.csv`
/// as one unsharded run. Every shard must be complete and from the same sweep.
pub fn merge(out: &Path, shards: &[&Path]) -> Result<(), Error> {
    store::merge(out, shards)
}
