//! `tune SYSTEM`: certified gains for the fastest catch under a torque limit
//! (`controller::tune`), printed with their margins, the per-start runs, the LQR weights and a
//! `[control]` snippet; `--json` prints one object.

use crate::options::{BrakeArg, CatchArg, ControllerArg, SimArgs, SwitchArg, SwitchTolerances};
use crate::ranges;
use crate::report::json::opt;
use crate::setup::setup;
use anyhow::{bail, Context, Result};
use controller::tune::{self, Evaluation, Problem, Search, Task};
use controller::Gains;
use dynamics_api::{System, Vector, Visitor};
use indicatif::{ProgressBar, ProgressStyle};
use serde_json::{json, Value};
use std::fmt::Write as _;

mod spong;
mod starts;
mod weights;

use starts::{simulate_tail, start_states, starts_text};
use weights::{widest_basin, Scan};

/// Arguments of `tune`.
#[derive(clap::Args, Clone, Debug)]
pub struct Args {
    /// System name (see `underactuated systems`), or a description file (`.toml`, `[urdf]`
    /// ones too), run through the interpreted symbolic model with no build.
    pub system: String,
    /// Initial state q1.., q2, q1dot.., q2dot (comma-separated); default: the paper's.
    #[arg(long, allow_hyphen_values = true, value_delimiter = ',')]
    pub x0: Option<Vec<f64>>,
    /// The upright equilibrium to catch, q1.., q2; default: the description's.
    #[arg(long, allow_hyphen_values = true, value_delimiter = ',')]
    pub upright: Option<Vec<f64>>,
    /// The level set's energy Edes; default: the description's, else F(upright).
    #[arg(long, allow_hyphen_values = true)]
    pub energy_target: Option<f64>,
    /// Starting gains, as for `simulate --gains`; default the description's, else a heuristic.
    #[arg(long)]
    pub gains: Option<String>,
    /// Start from the heuristic gains (`controller::tune::heuristic_gains`, repaired until
    /// (i) and (ii) hold) even when the description gives gains.
    #[arg(long, conflicts_with = "gains")]
    pub heuristic: bool,
    /// Further start states besides x0: by default seeded Latin-hypercube points over the
    /// passive angle +-0.1 rad and its rate +-0.1 rad/s around x0 (the region of the results
    /// pages' sweeps; `--starts-over` names another), default 32; with `--perturbed` (or
    /// `--spread`) seeded perturbations of x0, default 8.
    #[arg(long, allow_negative_numbers = true)]
    pub starts: Option<usize>,
    /// The starts of earlier versions: x0 and `--starts` (8) seeded perturbations of it of
    /// standard deviation `--spread` (0.05), instead of the region around x0.
    #[arg(long, conflicts_with = "starts_over")]
    pub perturbed: bool,
    /// Standard deviation of the perturbations (rad, rad/s), default 0.05; implies
    /// `--perturbed`.
    #[arg(long, allow_negative_numbers = true, conflicts_with = "starts_over")]
    pub spread: Option<f64>,
    /// Draw the further starts (`--starts` of them, seeded) as a Latin hypercube over these
    /// state components instead of the default region: the syntax of `sweep --over` with
    /// absolute ends, for example `"th1=-0.1:0.1 th1_dot=-0.1:0.1"`; the other components
    /// keep x0's. Tune over the region you will sweep.
    #[arg(long, value_name = "AXES")]
    pub starts_over: Option<String>,
    /// Limit on each motor torque (N m); the runs saturate at it and the LQR respects it.
    /// Default: the description's `[control] torque_limit`, else none.
    #[arg(long, allow_negative_numbers = true)]
    pub torque_limit: Option<f64>,
    /// Most evaluations in all: each scaling the LQR weight scan tries counts as one (it
    /// stops when only one is left), the search has the rest.
    #[arg(long, default_value_t = 400, allow_negative_numbers = true)]
    pub budget: usize,
    /// Generations without improvement before stopping.
    #[arg(long, default_value_t = 12, allow_negative_numbers = true)]
    pub stall: usize,
    /// Seed of the search and of the further starts.
    #[arg(long, default_value_t = 1, allow_negative_numbers = true)]
    pub seed: u64,
    /// Simulated seconds per start; default: from a run of the starting gains from x0 (twice
    /// its time to a held catch plus the hold, else three times its time to the level set,
    /// within [10, 300] s), printed.
    #[arg(long, allow_negative_numbers = true)]
    pub horizon: Option<f64>,
    /// Switching rule of the runs (the basin rule by default, as `simulate`).
    #[arg(long, value_enum, default_value = "basin")]
    pub switch: SwitchArg,
    /// Basin estimate: sample points on its boundary (and half as many inside).
    #[arg(long, default_value_t = 512, allow_negative_numbers = true)]
    pub basin_samples: usize,
    /// The basin switch without its rollout check (as `simulate --no-rollout`).
    #[arg(long)]
    pub no_rollout: bool,
    /// The runs on a rig (as `simulate --rig`).
    #[arg(long)]
    pub rig: Option<String>,
    /// The runs use the swing law on the model's damping (as `simulate --damped-law`).
    #[arg(long, allow_negative_numbers = true, value_name = "SPEED")]
    pub damped_law: Option<f64>,
    /// The runs on the conservative plant (as `simulate --no-dissipation`).
    #[arg(long)]
    pub no_dissipation: bool,
    /// Keep the LQR weights as they are (the description's, else Bryson's) instead of choosing
    /// the scaling of R whose basin is largest.
    #[arg(long)]
    pub keep_weights: bool,
    /// Seconds the catch must hold.
    #[arg(long, default_value_t = 2.0, allow_negative_numbers = true)]
    pub hold: f64,
    /// Relative margin of conditions (i)-(iii).
    #[arg(long, default_value_t = 0.05, allow_negative_numbers = true)]
    pub margin: f64,
    /// Relative margin of condition (iii) alone; default --margin, or half of what the starts
    /// allow when that is less (said in the output). Near the hanging state V(x0)/min V* is
    /// close to 1 whatever the gains, which bounds what (iii) can have.
    /// Negative relaxes (iii): V(x0) <= (1 - m) min V* with 1 - m > 1 (no guarantee from x0).
    #[arg(long, allow_hyphen_values = true)]
    pub margin_iii: Option<f64>,
    /// Quantile of the per-start catch times that is minimized.
    #[arg(long, default_value_t = 0.9, allow_negative_numbers = true)]
    pub quantile: f64,
    #[command(flatten)]
    pub tolerances: SwitchTolerances,
    /// The swing-up law to tune: level-set (the paper's, certified by Theorem 2) or spong
    /// (Spong's, by its runs alone); default the description's `[control] swing_law`, else
    /// level-set.
    #[arg(long, value_enum)]
    pub controller: Option<ControllerArg>,
    /// Starting gains of `--controller spong`, as `simulate --spong-gains`.
    #[arg(long)]
    pub spong_gains: Option<String>,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
    /// Worker threads (0: all cores).
    #[arg(long, default_value_t = 0, allow_negative_numbers = true)]
    pub threads: usize,
}

impl Args {
    fn validate(&self) -> Result<()> {
        let pos = |name: &str, v: f64| -> Result<()> {
            if !(v.is_finite() && v > 0.0) {
                bail!("{name} = {v}: must be finite and > 0");
            }
            Ok(())
        };
        if let Some(h) = self.horizon {
            pos("--horizon", h)?;
            if self.hold >= h {
                bail!("--hold = {}: must be below --horizon = {h}", self.hold);
            }
        }
        if let Some(l) = self.torque_limit {
            pos("--torque-limit", l)?;
        }
        if !(self.hold.is_finite() && self.hold >= 0.0) {
            bail!("--hold = {}: must be finite and >= 0", self.hold);
        }
        if !(self.margin >= 0.0 && self.margin < 1.0) {
            bail!("--margin = {}: must be in [0, 1)", self.margin);
        }
        if let Some(m) = self.margin_iii {
            if !(m.is_finite() && m < 1.0) {
                bail!("--margin-iii = {m}: must be finite and < 1");
            }
        }
        if !(self.quantile > 0.0 && self.quantile <= 1.0) {
            bail!("--quantile = {}: must be in (0, 1]", self.quantile);
        }
        if let Some(spread) = self.spread {
            ranges::within("--spread", spread, ranges::SPREAD)?;
        }
        if let Some(h) = self.horizon {
            ranges::within("--horizon", h, ranges::T_END)?;
        }
        if let Some(n) = self.starts {
            ranges::count("--starts", n, (0, ranges::MAX_STARTS))?;
        }
        ranges::count("--threads", self.threads, (0, ranges::MAX_THREADS))?;
        ranges::count("--budget", self.budget, (1, 100_000))?;
        ranges::count("--basin-samples", self.basin_samples, (1, 100_000))?;
        for (option, v) in [
            ("--switch-energy", self.tolerances.switch_energy),
            ("--switch-angle", self.tolerances.switch_angle),
            ("--switch-q1", self.tolerances.switch_q1),
        ] {
            if let Some(v) = v {
                ranges::within(option, v, ranges::TOLERANCE)?;
            }
        }
        Ok(())
    }

    fn sim(&self) -> SimArgs {
        SimArgs {
            system: self.system.clone(),
            x0: self.x0.clone(),
            from_rest: false,
            upright: self.upright.clone(),
            energy_target: self.energy_target,
            gains: self.gains.clone(),
            t_end: self.horizon,
            hold: self.hold,
            brake: BrakeArg::Ideal,
            brake_limit: 3.4,
            brake_time: None,
            brake_dwell: 0.04,
            mu: 0.1,
            controller: Some(ControllerArg::LevelSet),
            kdelta: None,
            spong_gains: self.spong_gains.clone(),
            rate: None,
            rig: self.rig.clone(),
            no_dissipation: self.no_dissipation,
            compensate_damping: false,
            damped_law: self.damped_law,
            torque_limit: self.torque_limit,
            catch: CatchArg::Lqr,
            lqr_q: None,
            lqr_r: None,
            switch: self.switch,
            basin_samples: self.basin_samples,
            robust: None,
            no_rollout: self.no_rollout,
            tolerances: self.tolerances.clone(),
            out: None,
            json: self.json,
            max_steps: 1_000_000,
        }
    }
}

/// Rounds to 4 significant digits, so the printed gains are the certified ones.
fn round4(v: f64) -> f64 {
    if v == 0.0 || !v.is_finite() {
        return v;
    }
    let p = 10f64.powi(3 - v.abs().log10().floor() as i32);
    (v * p).round() / p
}

fn rounded<const N: usize>(g: &Gains<N>) -> Gains<N> {
    Gains {
        kp: g.kp.map(round4),
        kd: g.kd.map(round4),
        kc: g.kc.map(round4),
        ke: round4(g.ke),
    }
}

fn list<const N: usize>(v: &Vector<N>) -> String {
    let s: Vec<String> = v.iter().map(|x| format!("{x}")).collect();
    s.join(", ")
}

/// The gains as `simulate --gains` takes them.
pub fn gains_arg<const N: usize>(g: &Gains<N>) -> String {
    let c = |v: &Vector<N>| {
        v.iter()
            .map(|x| format!("{x}"))
            .collect::<Vec<_>>()
            .join(",")
    };
    format!(
        "kp={} kd={} kc={} ke={}",
        c(&g.kp),
        c(&g.kd),
        c(&g.kc),
        g.ke
    )
}

fn gains_json<const N: usize>(g: &Gains<N>) -> Value {
    json!({
        "kp": g.kp.as_slice(),
        "kd": g.kd.as_slice(),
        "kc": g.kc.as_slice(),
        "ke": g.ke,
    })
}

fn eval_json<const N: usize>(e: &Evaluation<N>, starts: &[controller::State<N>]) -> Value {
    let i = e.i.as_ref().map(|b| {
        json!({
            "certified": b.certified,
            "rho_upper": if b.rho_upper.is_finite() { json!(b.rho_upper) } else { Value::Null },
            "rho_seen": b.rho_seen,
            "margin": if b.certified { json!(b.margin()) } else { Value::Null },
            "margin_seen": b.margin_seen(),
            "cells": b.cells,
        })
    });
    let runs: Vec<Value> = e
        .runs
        .iter()
        .zip(starts)
        .map(|(r, x)| {
            json!({
                "x0": x.to_vec(),
                "t_level_set": opt(r.t_level_set),
                "t_caught": opt(r.t_caught),
                "brakings": r.brakings,
                "peak_torque": r.peak_torque,
                "error": r.error,
            })
        })
        .collect();
    json!({
        "gains": gains_json(&e.gains),
        "feasible": e.feasible,
        "objective": e.objective,
        "margins": {
            "i": i,
            "ii": {"holds_at_kp_times": {"1-m": e.ii.get(1), "1": e.ii.first(), "1+m": e.ii.get(2)}},
            "iii": e.iii,
            "v_spurious_min": e.v_spurious_min,
        },
        "starts": runs,
    })
}

fn eval_text<const N: usize>(
    o: &mut String,
    title: &str,
    e: &Evaluation<N>,
    starts: &[controller::State<N>],
    horizon: f64,
) {
    let g = &e.gains;
    let _ = writeln!(
        o,
        "{title}: Kp = [{}], Kd = [{}], Kc = [{}], Ke = {}",
        list(&g.kp),
        list(&g.kd),
        list(&g.kc),
        g.ke
    );
    match &e.i {
        Some(b) if b.certified => {
            let _ = writeln!(
                o,
                "  (i) certified over the box: rho <= {:.4} (margin {:.1}%; worst centre {:.4}, {} cells)",
                b.rho_upper,
                100.0 * b.margin(),
                b.rho_seen,
                b.cells
            );
        }
        Some(b) => {
            let _ = writeln!(
                o,
                "  (i) NOT certified: rho >= {:.4} at q = {:?} (target {:.4}, {} cells)",
                b.rho_seen, b.at, b.target, b.cells
            );
        }
        None => {
            let _ = writeln!(o, "  (i) not reached");
        }
    }
    if e.ii.len() == 3 {
        let _ = writeln!(
            o,
            "  (ii) spurious solutions only at q1* = 0 for Kp x (1-m, 1, 1+m): {}, {}, {}",
            e.ii[1], e.ii[0], e.ii[2]
        );
        let worst = e.iii.iter().copied().fold(f64::INFINITY, f64::min);
        let _ = writeln!(
            o,
            "  (iii) min V* = {:.6}; margin 1 - V(x0)/min V* = {:.1}% at x0, {:.1}% worst over {} starts",
            e.v_spurious_min,
            100.0 * e.iii.first().copied().unwrap_or(f64::NAN),
            100.0 * worst,
            e.iii.len()
        );
    }
    if e.feasible {
        let _ = writeln!(o, "  {}", objective_text(&e.runs, e.objective, horizon));
        let _ = writeln!(
            o,
            "  {:>3}  {:>10}  {:>10}  {:>9}  {:>9}",
            "run", "level set", "caught", "brakings", "peak |u|"
        );
        for (k, (r, _)) in e.runs.iter().zip(starts).enumerate() {
            let f = |v: Option<f64>| v.map_or("-".to_string(), |t| format!("{t:.3} s"));
            let _ = writeln!(
                o,
                "  {:>3}  {:>10}  {:>10}  {:>9}  {:>9.3}{}",
                k,
                f(r.t_level_set),
                f(r.t_caught),
                r.brakings,
                r.peak_torque,
                r.error
                    .as_ref()
                    .map_or(String::new(), |e| format!("  ({e})"))
            );
        }
        let _ = writeln!(
            o,
            "  (level set: the swing's first V <= 1/2 Ke tol_E^2, before the switch; -: the switch or the end came first)"
        );
    } else {
        let _ = writeln!(o, "  infeasible (objective {:.4e})", e.objective);
    }
}

/// The objective of a gain set's runs as both laws' reports print it: the starts caught, then
/// the quantile of the catch times that ranks sets catching as many.
fn objective_text(runs: &[tune::StartRun], objective: f64, horizon: f64) -> String {
    let caught = runs.iter().filter(|r| r.t_caught.is_some()).count();
    let (_, q) = tune::split_objective(objective, horizon);
    format!(
        "caught {caught} of {} starts; objective {objective:.3}: the starts not caught first ({:.0} each), then the quantile of the catch times (uncaught >= 2 x horizon), {q:.3} s",
        runs.len(),
        tune::miss_step(horizon)
    )
}

struct TuneV(Args);

impl Visitor for TuneV {
    type Output = Result<()>;
    fn visit<const N: usize, S: System<N> + Clone + Send + Sync + 'static>(
        self,
        s: &S,
    ) -> Result<()> {
        let a = self.0;
        let name = s.info().name;
        let law = a
            .controller
            .unwrap_or(match s.defaults().and_then(|d| d.swing_law) {
                Some(dynamics_api::SwingLawKind::Spong) => ControllerArg::Spong,
                _ => ControllerArg::LevelSet,
            });
        match law {
            ControllerArg::Spong => return spong::tune(s, a),
            ControllerArg::FantoniLozano => {
                bail!("tune tunes the paper's law (level-set) or Spong's (spong), not the Fantoni-Lozano baseline")
            }
            ControllerArg::LevelSet => {}
        }
        let mut sim = a.sim();
        let defaults = s.defaults();
        let heuristic =
            a.heuristic || (a.gains.is_none() && defaults.and_then(|d| d.gains).is_none());
        let initial = if heuristic {
            let (q1, q2) = crate::setup::upright(s, &sim)?;
            let e_des = crate::setup::energy_target(s, &sim, &q1, q2)?;
            let g = tune::heuristic_gains(s, e_des);
            sim.gains = Some(gains_arg(&g));
            g
        } else {
            setup(s, &sim)?.ls.gains
        };
        let mut st = setup(s, &sim)?;
        let (starts, horizon, mut notes, mut task, scanned) = prepare(s, &a, &mut st)?;
        // (iii) relaxed for the probe: the starting gains are repaired for (i) and (ii).
        task.margin_iii = -1e6;
        let probe = Problem::new(s, task.clone(), initial.ke).context("setting up the tuner")?;
        let (initial, doublings) = probe
            .feasible_start(&initial)
            .context("the starting gains (pass --gains to start elsewhere)")?;
        if doublings > 0 {
            notes.push(format!(
                "the starting gains were repaired for (i) and (ii) with the margin by {doublings} doubling(s) of Kd or Kp"
            ));
        }
        let start_iii = probe
            .constraints(&initial)
            .iii
            .iter()
            .copied()
            .fold(f64::INFINITY, f64::min);
        let relax = |m: f64| if m > 0.0 { 0.5 * m } else { 1.5 * m };
        let ceiling = tune::iii_ceiling(s, st.ls.e_des, &st.upright.q1, &starts);
        let margin_iii = match (a.margin_iii, ceiling) {
            (Some(m), _) => m,
            (None, Some(c)) if c.most < a.margin && c.most <= start_iii => {
                let m = relax(c.most);
                notes.push(format!(
                    "condition (iii) can have at most {:.3}% from these starts whatever the gains (the spurious solution at q2* = {:.4}), so its margin is set to {:.3}%{} (--margin-iii to set it)",
                    100.0 * c.most,
                    c.q2,
                    100.0 * m,
                    if m < 0.0 { ": (iii) is relaxed and Theorem 2 gives no guarantee from x0" } else { "" }
                ));
                m
            }
            (None, _) if start_iii < a.margin => {
                let m = relax(start_iii);
                notes.push(format!(
                    "condition (iii) has {:.3}% at the worst start with the starting gains, below the {:.1}% asked, so its margin is set to {:.3}%{} (--margin-iii to set it)",
                    100.0 * start_iii,
                    100.0 * a.margin,
                    100.0 * m,
                    if m < 0.0 { ": (iii) is relaxed and Theorem 2 gives no guarantee from x0" } else { "" }
                ));
                m
            }
            (None, _) => a.margin,
        };
        task.margin_iii = margin_iii;
        let problem = Problem::new(s, task, initial.ke).context("setting up the tuner")?;
        let search = Search {
            budget: tune::split_budget(a.budget, scanned).1,
            seed: a.seed,
            stall: a.stall,
            sigma: 1.0,
            threads: a.threads,
        };
        let (bar, mut cb) = progress(
            format!("tune {name}"),
            search.budget,
            "no feasible gains yet",
            problem.task().penalty(),
            horizon,
        );
        let t0 = std::time::Instant::now();
        let res = problem.tune(&initial, &search, &mut cb)?;
        bar.finish_and_clear();
        let wall = t0.elapsed().as_secs_f64();
        // The printed gains are rounded; keep them only if they are still certified and catch
        // as many starts.
        let r = rounded(&res.best.gains);
        let re = problem.evaluate(&r);
        let caught = |e: &Evaluation<N>| e.runs.iter().filter(|r| r.t_caught.is_some()).count();
        let best = if (re.feasible && caught(&re) >= caught(&res.best)) || !res.best.feasible {
            re
        } else {
            res.best.clone()
        };
        let law = &st.cfg.catch.as_ref().expect("catch").law;
        let poles: Vec<[f64; 2]> = law
            .closed_loop_poles(s)
            .iter()
            .map(|p| [p.0, p.1])
            .collect();
        let w = st.weights.clone().context("LQR weights")?;
        let g = &best.gains;
        let floats = |v: &[f64]| {
            v.iter()
                .map(|x| format!("{}", round4(*x)))
                .collect::<Vec<_>>()
                .join(", ")
        };
        let snippet = format!(
            "[control]\nkp = [{}]\nkd = [{}]\nkc = [{}]\nke = {}\nlqr_q = [{}]\nlqr_r = [{}]\n",
            list(&g.kp),
            list(&g.kd),
            list(&g.kc),
            g.ke,
            floats(&w.q),
            floats(&w.r)
        );
        if a.json {
            let mut js = eval_json(&best, &starts);
            let m = js.as_object_mut().expect("object");
            m.insert("initial".into(), eval_json(&res.initial, &starts));
            m.insert("closed_loop_poles".into(), json!(poles));
            m.insert("gains_arg".into(), json!(gains_arg(g)));
            m.insert("margin_iii".into(), json!(margin_iii));
            let run = SearchRun {
                evaluations: res.evaluations,
                generations: res.generations,
                stop: res.stop,
                wall,
                horizon,
                scanned,
                starts: starts::starts_json(s, &a, &st.x0),
            };
            search_json(m, name, &st, &w, &run, &snippet, &notes);
            crate::embed::emit_json(Value::Object(m.clone()));
        } else {
            let mut o = String::new();
            let _ = writeln!(
                o,
                "{name}: {} starts ({}), torque limit {}, margin {}% ((iii): {}%), horizon {} s, hold {} s",
                starts.len(),
                starts_text(s, &a, &st.x0),
                st.cfg.torque_limit.map_or("none".into(), |l| format!("{l} N m")),
                100.0 * a.margin,
                100.0 * margin_iii,
                horizon,
                a.hold
            );
            for n in &notes {
                let _ = writeln!(o, "note: {n}");
            }
            let _ = writeln!(
                o,
                "search: CMA-ES, seed {}, {} evaluations in {} generations, stopped: {:?}, {:.1} s{}",
                a.seed,
                res.evaluations,
                res.generations,
                res.stop,
                wall,
                scan_text(a.budget, scanned)
            );
            eval_text(&mut o, "starting gains", &res.initial, &starts, horizon);
            eval_text(&mut o, "tuned gains", &best, &starts, horizon);
            let ps: Vec<String> = poles
                .iter()
                .map(|p| format!("{:.3}{:+.3}i", p[0], p[1]))
                .collect();
            let _ = writeln!(
                o,
                "LQR weights: Q = {:?}, R = {:?}; poles {}",
                w.q,
                w.r,
                ps.join(", ")
            );
            let law = a
                .damped_law
                .map_or(String::new(), |w| format!(" --damped-law {w}"))
                + if a.no_dissipation {
                    " --no-dissipation"
                } else {
                    ""
                };
            let _ = writeln!(
                o,
                "simulate --gains \"{}\"{law}{}",
                gains_arg(g),
                simulate_tail(&w, st.cfg.torque_limit)
            );
            let _ = write!(o, "{snippet}");
            print!("{o}");
        }
        if !best.feasible {
            bail!("no gain set satisfies conditions (i)-(iii) with the margins asked: the gains printed are NOT certified (relax --margin / --margin-iii, raise --torque-limit or --budget)");
        }
        verdict(&best.runs, horizon)
    }
}

/// How a search ran, for its report.
struct SearchRun {
    evaluations: usize,
    generations: usize,
    stop: tune::Stop,
    wall: f64,
    horizon: f64,
    /// Evaluations of `--budget` the weight scan spent before the search.
    scanned: usize,
    /// How the starts were drawn ([`starts::starts_json`]).
    starts: Value,
}

/// How `--budget` was shared between the weight scan and the search, for the search's line.
fn scan_text(budget: usize, scanned: usize) -> String {
    if scanned == 0 {
        String::new()
    } else {
        format!(" (--budget {budget}: {scanned} to the weight scan, the rest to the search)")
    }
}

/// The members both laws' `--json` objects share.
fn search_json<const N: usize>(
    m: &mut serde_json::Map<String, Value>,
    name: &str,
    st: &crate::setup::Setup<N>,
    w: &controller::Weights,
    run: &SearchRun,
    snippet: &str,
    notes: &[String],
) {
    m.insert("system".into(), json!(name));
    m.insert("lqr_weights".into(), json!({"q": w.q, "r": w.r}));
    m.insert("evaluations".into(), json!(run.evaluations));
    m.insert("weight_scan_evaluations".into(), json!(run.scanned));
    m.insert("generations".into(), json!(run.generations));
    m.insert("stop".into(), json!(format!("{:?}", run.stop)));
    m.insert("wall_seconds".into(), json!(run.wall));
    m.insert("control_snippet".into(), json!(snippet));
    m.insert("horizon".into(), json!(run.horizon));
    m.insert("starts_design".into(), run.starts.clone());
    m.insert("notes".into(), json!(notes));
    m.insert("basin".into(), crate::report::json::basin_json(st));
}

/// What [`prepare`] gives: the starts, the horizon, the notes, the task and the evaluations
/// the weight scan spent.
type Prepared<const N: usize> = (Vec<controller::State<N>>, f64, Vec<String>, Task<N>, usize);

/// What both laws' searches start from: the starts, the horizon (with a note when it was
/// chosen here), the LQR weights of the widest basin (unless `--keep-weights`), the task, and
/// the evaluations of `--budget` that the weight scan spent (one per scaling it tried; the
/// search has the rest, at least one).
fn prepare<const N: usize, S: System<N> + Sync>(
    s: &S,
    a: &Args,
    st: &mut crate::setup::Setup<N>,
) -> Result<Prepared<N>> {
    controller::conditions::validate_x0(&st.x0).context("--x0 for tune")?;
    let mut notes: Vec<String> = Vec::new();
    let starts = start_states(s, a, &st.x0)?;
    let horizon = match a.horizon {
        Some(h) => h,
        None => {
            let h = default_horizon(s, st, a.hold);
            notes.push(h.1);
            h.0
        }
    };
    let mut scanned = 0;
    if st.basin.is_some() && !a.keep_weights {
        // The scan's scalings count in --budget, leaving the search one evaluation at least.
        let limit = tune::split_budget(a.budget, usize::MAX).0;
        if limit == 0 {
            notes.push(format!(
                "LQR weights kept as they are: --budget {} leaves no evaluation for the weight scan, which counts each scaling it tries as one",
                a.budget
            ));
        } else {
            let scan = Scan {
                samples: a.basin_samples,
                horizon,
                hold: a.hold,
                quantile: a.quantile,
                limit,
            };
            let (note, used) = widest_basin(s, st, &scan, &starts)?;
            notes.push(note);
            scanned = used;
        }
    }
    let catch = st.cfg.catch.clone().context("tune needs the LQR catch")?;
    let task = Task {
        e_des: st.ls.e_des,
        catch,
        starts: starts.clone(),
        torque_limit: st.cfg.torque_limit,
        horizon,
        hold: a.hold,
        margin: a.margin,
        margin_iii: a.margin_iii.unwrap_or(a.margin),
        quantile: a.quantile,
        dissipation: st.cfg.dissipation,
        damped_law: st.cfg.damped_law,
    };
    Ok((starts, horizon, notes, task, scanned))
}

/// A progress bar of `budget` evaluations and the search's callback that moves it; `penalty`
/// is where infeasible objectives start, `horizon` splits the others.
fn progress(
    title: String,
    budget: usize,
    idle: &'static str,
    penalty: f64,
    horizon: f64,
) -> (ProgressBar, impl FnMut(usize, f64) + Send) {
    let bar = ProgressBar::new(budget as u64);
    bar.set_style(
        ProgressStyle::with_template(
            "{prefix} [{elapsed_precise}] {bar:30} {pos}/{len} evaluations, {msg}",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    bar.set_prefix(title);
    let b2 = bar.clone();
    let cb = move |evals: usize, best: f64| {
        b2.set_position(evals as u64);
        b2.set_message(if best < penalty {
            match tune::split_objective(best, horizon) {
                (0, q) => format!("best {q:.3} s"),
                (missed, q) => format!("best {missed} not caught, {q:.3} s"),
            }
        } else {
            idle.to_string()
        });
    };
    (bar, cb)
}

/// `Err` (a non-zero exit) when the tuned gains are not usable: not caught from x0 within the
/// horizon; a warning on stderr when fewer than half the starts are caught.
fn verdict(runs: &[tune::StartRun], horizon: f64) -> Result<()> {
    let caught = runs.iter().filter(|r| r.t_caught.is_some()).count();
    let levels: Vec<f64> = runs.iter().filter_map(|r| r.t_level_set).collect();
    let propose = levels.iter().copied().fold(f64::NAN, f64::max).max(0.0);
    if caught * 2 < runs.len() {
        eprintln!(
            "warning: only {caught} of {} starts were caught within the horizon of {horizon} s{}",
            runs.len(),
            if propose > 0.0 {
                format!(
                    "; the level set came by {propose:.1} s at the latest: try --horizon {:.0}",
                    (3.0 * propose).max(horizon * 2.0)
                )
            } else {
                format!(
                    "; no start reached the level set: try --horizon {:.0}",
                    horizon * 4.0
                )
            }
        );
    }
    if runs.first().is_none_or(|r| r.t_caught.is_none()) {
        bail!("the tuned gains do not catch x0 within the horizon of {horizon} s: not a usable controller (a longer --horizon, a larger --torque-limit)");
    }
    Ok(())
}

/// The horizon from one run of the starting gains from x0 (up to 300 s), and what it saw.
fn default_horizon<const N: usize, S: System<N>>(
    s: &S,
    st: &crate::setup::Setup<N>,
    hold: f64,
) -> (f64, String) {
    let mut cfg = st.cfg.clone();
    cfg.t_end = 300.0;
    cfg.hold = hold;
    cfg.record = false;
    match controller::simulate(s, &st.x0, &cfg, None) {
        Ok(r) if r.t_switch.is_some() && r.caught(Some(&st.rule)) => {
            let ts = r.t_switch.unwrap_or(0.0);
            let h = (2.0 * ts + hold).clamp(10.0, 300.0);
            (h, format!("horizon {h:.1} s: the starting gains catch x0 at {ts:.2} s (twice that plus the hold, within [10, 300] s; --horizon to set it)"))
        }
        Ok(r) if r.t_level_set.is_some() => {
            let tl = r.t_level_set.unwrap_or(0.0);
            let h = (3.0 * tl + hold).clamp(10.0, 300.0);
            (h, format!("horizon {h:.1} s: the starting gains reach the level set from x0 at {tl:.2} s but are not caught in 300 s (three times that plus the hold; --horizon to set it)"))
        }
        _ => (60.0, "horizon 60 s: the starting gains do not reach the level set from x0 within 300 s (--horizon to set it)".to_string()),
    }
}

/// `tune SYSTEM ...`.
pub fn run(a: Args) -> Result<()> {
    a.validate()?;
    let name = a.system.clone();
    super::visit(&name, TuneV(a))?
}

/// `tune` on a system already resolved (the embedding layer's).
pub fn run_on(system: &dynamics_api::AnySystem, a: Args) -> Result<()> {
    a.validate()?;
    system.visit(TuneV(a))
}
