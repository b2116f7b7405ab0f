//! `sweep SYSTEM`: many runs over initial states, plant parameters and imperfections, in
//! parallel, resumable and shardable; writes `runs.csv`, `summary.json`, `timing.csv` and
//! the figures into `--out`.

use crate::options::SimArgs;
use crate::ranges;
use crate::report;
use crate::setup::setup;
use anyhow::{bail, Context, Result};
use controller::{FantoniLozano, State, SwingLaw};
use dynamics_api::{System, Visitor};
use indicatif::{ProgressBar, ProgressStyle};
use serde_json::json;
use std::path::PathBuf;
use sweep::spec::{self, Design};
use sweep::{Plan, RunOptions};

/// Options of `sweep`: every option of `simulate`, plus what varies and how to run.
#[derive(clap::Args, Clone, Debug)]
pub struct Args {
    #[command(flatten)]
    pub sim: SimArgs,
    /// Axes over state components (`theta`, `theta_dot`) and plant parameters (`m3`, as
    /// values or relative `-20%`), e.g. "theta=-3.0:0.0:61 theta_dot=-2:2:41"
    /// (from:to:points; with --samples, from:to).
    #[arg(long, allow_hyphen_values = true)]
    pub over: String,
    /// Latin hypercube samples over the axes' ranges (seeded) instead of the full grid.
    #[arg(long, allow_negative_numbers = true)]
    pub samples: Option<usize>,
    /// Fixed plant parameters that differ from the controller's model, e.g. "m3=+10%".
    #[arg(long, allow_hyphen_values = true)]
    pub mismatch: Option<String>,
    /// Measurement noise (standard deviations) on the state the controller sees at each
    /// sample instant, e.g. "theta=0.01 theta_dot=0.05" (needs --rate).
    #[arg(long)]
    pub noise: Option<String>,
    /// Seconds from the braking decision to the brake acting.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub brake_delay: f64,
    /// Run every start with both laws of Remark 6 (level set with braking, Fantoni-Lozano).
    #[arg(long)]
    pub compare: bool,
    /// Worker threads; default all cores.
    #[arg(long, default_value_t = 0, allow_negative_numbers = true)]
    pub threads: usize,
    /// Seed of every random draw (samples, noise).
    #[arg(long, default_value_t = 1, allow_negative_numbers = true)]
    pub seed: u64,
    /// Run the K-th of N disjoint parts ("K/N", K from 0), e.g. "$SLURM_ARRAY_TASK_ID/4".
    #[arg(long)]
    pub shard: Option<String>,
    /// Continue an interrupted sweep in --out.
    #[arg(long)]
    pub resume: bool,
    /// Runs per chunk appended to runs.csv.
    #[arg(long, default_value_t = 256, allow_negative_numbers = true)]
    pub chunk: usize,
}

struct SweepV(Args);

impl Visitor for SweepV {
    type Output = Result<()>;
    fn visit<const N: usize, S: System<N> + Clone + Send + Sync + 'static>(
        self,
        s: &S,
    ) -> Result<()> {
        let a = self.0;
        let info = s.info();
        let out = a.sim.out.clone().context("sweep needs --out DIR")?;
        ranges::within("--brake-delay", a.brake_delay, ranges::BRAKE_DELAY)?;
        ranges::count("--threads", a.threads, (0, ranges::MAX_THREADS))?;
        ranges::count("--chunk", a.chunk, ranges::CHUNK)?;
        let mut sim = a.sim.clone();
        let given = sim.t_end.is_some();
        let mut st = setup(s, &sim)?;
        if !given {
            // The horizon from the system: three times the time to a held catch from x0 plus
            // the hold (within [20, 600] s), else 600 s.
            let mut cfg = st.cfg.clone();
            cfg.t_end = 600.0;
            cfg.record = false;
            let t = match controller::simulate(s, &st.x0, &cfg, None) {
                Ok(r) if r.caught(Some(&st.rule)) => r
                    .t_switch
                    .map(|ts| (3.0 * ts + cfg.hold).clamp(20.0, 600.0)),
                _ => None,
            };
            let h = t.unwrap_or(600.0);
            eprintln!(
                "sweep: horizon {h:.1} s ({}; --t-end to set it)",
                match t {
                    Some(_) => "three times the time to a held catch from x0, plus the hold",
                    None => "x0 is not caught within 600 s, so the longest default",
                }
            );
            sim.t_end = Some(h);
            st.cfg.t_end = h;
        }
        let axes = spec::parse_axes(info, &a.over, a.samples.is_some())?;
        let laws_n = if a.compare { 2 } else { 1 };
        let max_starts = ranges::MAX_RUNS / laws_n;
        let design = match a.samples {
            Some(n) => {
                ranges::count("--samples", n, (1, max_starts))?;
                Design::LatinHypercube { n }
            }
            None => {
                let n = axes
                    .iter()
                    .try_fold(1usize, |n, x| n.checked_mul(x.points))
                    .filter(|&n| n <= max_starts);
                if n.is_none() {
                    bail!(
                        "--over: the grid has {} points, past the {max_starts} starts of one sweep ({} runs{}); use fewer points per axis, --samples, or several sweeps",
                        axes.iter()
                            .map(|x| x.points.to_string())
                            .collect::<Vec<_>>()
                            .join(" x "),
                        ranges::MAX_RUNS,
                        if a.compare { ", two laws each" } else { "" }
                    );
                }
                Design::Grid
            }
        };
        let starts = spec::points(&axes, design, a.seed);
        let ls = st.ls;
        let kdelta = a
            .sim
            .kdelta
            .clone()
            .unwrap_or_else(|| ls.gains.kc.iter().copied().collect());
        let fl = SwingLaw::FantoniLozano(FantoniLozano::new(ls, &kdelta).context("--kdelta")?);
        let laws = if a.compare {
            vec![
                ("level-set".to_string(), SwingLaw::LevelSet(ls)),
                ("fantoni-lozano".to_string(), fl),
            ]
        } else {
            let name = match st.cfg.swing {
                SwingLaw::LevelSet(_) => "level-set",
                SwingLaw::FantoniLozano(_) => "fantoni-lozano",
                SwingLaw::Spong(_) => "spong",
            };
            vec![(name.to_string(), st.cfg.swing)]
        };
        let mut cfg = st.cfg.clone();
        cfg.brake_delay = a.brake_delay;
        let noise = match &a.noise {
            Some(t) => {
                let std = spec::parse_noise(info, t)?;
                if a.sim.rate.is_none() {
                    bail!(
                        "--noise needs --rate: the controller sees a noisy sample at each instant"
                    );
                }
                Some(State::from_slice(&std).context("noise size")?)
            }
            None => None,
        };
        let mismatch = match &a.mismatch {
            Some(t) => spec::parse_mismatch(info, t)?,
            None => vec![],
        };
        let plan = Plan {
            axes: axes.clone(),
            starts,
            laws,
            x0: st.x0,
            cfg,
            rule: Some(st.rule),
            mismatch,
            noise,
            seed: a.seed,
        };
        let shard = match &a.shard {
            Some(t) => sweep::parse_shard(t)?,
            None => (0, 1),
        };
        let mut key = a.clone();
        key.sim.out = None;
        key.sim.json = false;
        key.threads = 0;
        key.shard = None;
        key.resume = false;
        key.chunk = 0;
        let manifest = json!({
            "system": info.name,
            "runs": plan.total(),
            "shard": [shard.0, shard.1],
            "axes": axes.iter().map(|x| json!([x.name, x.points])).collect::<Vec<_>>(),
            "design": if a.samples.is_some() { "latin-hypercube" } else { "grid" },
            "options": format!("{key:?}"),
        });
        let mine = (0..plan.total()).filter(|i| i % shard.1 == shard.0).count();
        let bar = ProgressBar::new(mine as u64);
        bar.set_style(
            ProgressStyle::with_template(
                "{bar:40} {pos}/{len} runs [{elapsed_precise}, ETA {eta}]",
            )
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
        let (cancel, hook) = crate::embed::hooks();
        let progress = |done: usize, all: usize| {
            bar.set_position(done as u64);
            if let Some(h) = &hook {
                h(done, all);
            }
        };
        let opts = RunOptions {
            threads: a.threads,
            shard,
            resume: a.resume,
            chunk: a.chunk,
            progress: &progress,
        };
        let t0 = std::time::Instant::now();
        let never = std::sync::atomic::AtomicBool::new(false);
        let cancel = cancel.as_deref().unwrap_or(&never);
        let n = sweep::run_cancellable(&plan, s, &manifest, &out, &opts, cancel)?;
        bar.finish_and_clear();
        let wall = t0.elapsed().as_secs_f64();
        if shard.1 == 1 {
            report::sweep::write_figures(&out)?;
        }
        crate::embed::say(&format!(
            "{}: {n} runs in {wall:.1} s ({:.0} runs/s); {} in {}\n",
            info.name,
            n as f64 / wall.max(1e-9),
            if shard.1 == 1 {
                "runs.csv, summary.json, figures"
            } else {
                "runs.csv (merge the shards)"
            },
            out.display()
        ));
        if shard.1 == 1 {
            crate::embed::say(&report::sweep::summary_text(&out)?);
        }
        Ok(())
    }
}

/// Runs the sweep.
pub fn run(a: Args) -> Result<()> {
    let name = a.sim.system.clone();
    super::visit(&name, SweepV(a))?
}

/// `sweep` on a system already resolved (the embedding layer's: its cancel flag and
/// progress callback, no output but the files).
pub fn run_on(system: &dynamics_api::AnySystem, a: Args) -> Result<()> {
    system.visit(SweepV(a))
}

/// Options of `merge`.
#[derive(clap::Args, Clone, Debug)]
pub struct MergeArgs {
    /// Output directory.
    #[arg(long)]
    pub out: PathBuf,
    /// The shard directories (all N of them).
    #[arg(required = true)]
    pub shards: Vec<PathBuf>,
}
