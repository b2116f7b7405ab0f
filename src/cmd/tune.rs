//! `tune SYSTEM`: certified gains for the fastest catch under a torque limit
//! (`controller::tune`), printed with their margins, the per-start runs, the LQR weights and a
//! `[control]` snippet; `--json` prints one object.

use crate::options::{BrakeArg, CatchArg, ControllerArg, SimArgs, SwitchArg, SwitchTolerances};
use crate::report::json::opt;
use crate::setup::setup;
use anyhow::{bail, Context, Result};
use controller::tune::{self, Evaluation, Problem, Search, Task};
use controller::Gains;
use dynamics_api::{System, Vector, Visitor};
use indicatif::{ProgressBar, ProgressStyle};
use serde_json::{json, Value};
use std::fmt::Write as _;

/// Arguments of `tune`.
#[derive(clap::Args, Clone, Debug)]
pub struct Args {
    /// System name (see `underactuated systems`).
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
    /// Seeded perturbations of x0 used as further start states.
    #[arg(long, default_value_t = 8)]
    pub starts: usize,
    /// Standard deviation of the perturbations (rad, rad/s).
    #[arg(long, default_value_t = 0.05)]
    pub spread: f64,
    /// Limit on each motor torque (N m); the runs saturate at it and the LQR respects it.
    /// Default: the description's `[control] torque_limit`, else none.
    #[arg(long)]
    pub torque_limit: Option<f64>,
    /// Most candidate evaluations.
    #[arg(long, default_value_t = 400)]
    pub budget: usize,
    /// Generations without improvement before stopping.
    #[arg(long, default_value_t = 12)]
    pub stall: usize,
    /// Seed of the search and of the perturbed starts.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Simulated seconds per start.
    #[arg(long, default_value_t = 15.0)]
    pub horizon: f64,
    /// Seconds the catch must hold.
    #[arg(long, default_value_t = 2.0)]
    pub hold: f64,
    /// Relative margin of conditions (i)-(iii).
    #[arg(long, default_value_t = 0.05)]
    pub margin: f64,
    /// Relative margin of condition (iii) alone; default --margin. Near the hanging state
    /// V(x0)/min V* is close to 1 whatever the gains, which bounds what (iii) can have.
    /// Negative relaxes (iii): V(x0) <= (1 - m) min V* with 1 - m > 1 (no guarantee from x0).
    #[arg(long, allow_hyphen_values = true)]
    pub margin_iii: Option<f64>,
    /// Quantile of the per-start catch times that is minimized.
    #[arg(long, default_value_t = 0.9)]
    pub quantile: f64,
    #[command(flatten)]
    pub tolerances: SwitchTolerances,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
    /// Worker threads (0: all cores).
    #[arg(long, default_value_t = 0)]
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
        pos("--horizon", self.horizon)?;
        if let Some(l) = self.torque_limit {
            pos("--torque-limit", l)?;
        }
        if !(self.hold.is_finite() && self.hold >= 0.0 && self.hold < self.horizon) {
            bail!(
                "--hold = {}: must be >= 0 and below --horizon = {}",
                self.hold,
                self.horizon
            );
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
        if !(self.spread.is_finite() && self.spread >= 0.0) {
            bail!("--spread = {}: must be finite and >= 0", self.spread);
        }
        if self.budget == 0 {
            bail!("--budget = 0: at least 1 evaluation");
        }
        if self.starts > 10_000 {
            bail!("--starts = {}: at most 10000", self.starts);
        }
        if self.threads > 1024 {
            bail!("--threads = {}: at most 1024", self.threads);
        }
        Ok(())
    }

    fn sim(&self) -> SimArgs {
        SimArgs {
            system: self.system.clone(),
            x0: self.x0.clone(),
            upright: self.upright.clone(),
            energy_target: self.energy_target,
            gains: self.gains.clone(),
            t_end: Some(self.horizon),
            hold: self.hold,
            brake: BrakeArg::Ideal,
            brake_limit: 3.4,
            mu: 0.1,
            controller: ControllerArg::LevelSet,
            kdelta: None,
            rate: None,
            no_dissipation: false,
            compensate_damping: false,
            torque_limit: self.torque_limit,
            catch: CatchArg::Lqr,
            lqr_q: None,
            lqr_r: None,
            switch: SwitchArg::ScaleFree,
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
        let _ = writeln!(
            o,
            "  objective (quantile of the catch times, uncaught >= 2 x horizon): {:.3} s",
            e.objective
        );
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
    } else {
        let _ = writeln!(o, "  infeasible (objective {:.4e})", e.objective);
    }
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
        let st = setup(s, &sim)?;
        controller::conditions::validate_x0(&st.x0).context("--x0 for tune")?;
        let catch = st.cfg.catch.clone().context("tune needs the LQR catch")?;
        let starts = tune::starts(&st.x0, a.starts, a.spread, a.seed);
        let task = Task {
            e_des: st.ls.e_des,
            catch,
            starts: starts.clone(),
            torque_limit: st.cfg.torque_limit,
            horizon: a.horizon,
            hold: a.hold,
            margin: a.margin,
            margin_iii: a.margin_iii.unwrap_or(a.margin),
            quantile: a.quantile,
        };
        let problem = Problem::new(s, task, initial.ke).context("setting up the tuner")?;
        // The heuristic's scales are estimates: double Kd or Kp until (i) and (ii) hold.
        let initial = if heuristic {
            problem
                .feasible_start(&initial)
                .context("the heuristic starting gains (pass --gains to start elsewhere)")?
                .0
        } else {
            initial
        };
        let search = Search {
            budget: a.budget,
            seed: a.seed,
            stall: a.stall,
            sigma: 1.0,
            threads: a.threads,
        };
        let bar = ProgressBar::new(a.budget as u64);
        bar.set_style(
            ProgressStyle::with_template(
                "{prefix} [{elapsed_precise}] {bar:30} {pos}/{len} evaluations, {msg}",
            )
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
        bar.set_prefix(format!("tune {name}"));
        let b2 = bar.clone();
        let mut cb = move |evals: usize, best: f64| {
            b2.set_position(evals as u64);
            b2.set_message(if best < tune::PENALTY {
                format!("best {best:.3} s")
            } else {
                "no feasible gains yet".to_string()
            });
        };
        let t0 = std::time::Instant::now();
        let res = problem.tune(&initial, &search, &mut cb)?;
        bar.finish_and_clear();
        let wall = t0.elapsed().as_secs_f64();
        // The printed gains are rounded; keep them only if they are still certified.
        let r = rounded(&res.best.gains);
        let re = problem.evaluate(&r);
        let best = if re.feasible || !res.best.feasible {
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
        let snippet = format!(
            "[control]\nkp = [{}]\nkd = [{}]\nkc = [{}]\nke = {}\n",
            list(&g.kp),
            list(&g.kd),
            list(&g.kc),
            g.ke
        );
        if a.json {
            let mut js = eval_json(&best, &starts);
            let m = js.as_object_mut().expect("object");
            m.insert("system".into(), json!(name));
            m.insert("initial".into(), eval_json(&res.initial, &starts));
            m.insert("lqr_weights".into(), json!({"q": w.q, "r": w.r}));
            m.insert("closed_loop_poles".into(), json!(poles));
            m.insert("evaluations".into(), json!(res.evaluations));
            m.insert("generations".into(), json!(res.generations));
            m.insert("stop".into(), json!(format!("{:?}", res.stop)));
            m.insert("wall_seconds".into(), json!(wall));
            m.insert("control_snippet".into(), json!(snippet));
            m.insert("gains_arg".into(), json!(gains_arg(g)));
            println!("{}", Value::Object(m.clone()));
        } else {
            let mut o = String::new();
            let _ = writeln!(
                o,
                "{name}: {} starts (x0 and {} perturbations of {}), torque limit {}, margin {}% ((iii): {}%), horizon {} s, hold {} s",
                starts.len(),
                a.starts,
                a.spread,
                st.cfg.torque_limit.map_or("none".into(), |l| format!("{l} N m")),
                100.0 * a.margin,
                100.0 * a.margin_iii.unwrap_or(a.margin),
                a.horizon,
                a.hold
            );
            let _ = writeln!(
                o,
                "search: CMA-ES, seed {}, {} evaluations in {} generations, stopped: {:?}, {:.1} s",
                a.seed, res.evaluations, res.generations, res.stop, wall
            );
            eval_text(&mut o, "starting gains", &res.initial, &starts);
            eval_text(&mut o, "tuned gains", &best, &starts);
            let ps: Vec<String> = poles
                .iter()
                .map(|p| format!("{:.3}{:+.3}i", p[0], p[1]))
                .collect();
            let _ = writeln!(
                o,
                "LQR (Bryson's weights): Q = {:?}, R = {:?}; poles {}",
                w.q,
                w.r,
                ps.join(", ")
            );
            let _ = writeln!(o, "simulate --gains \"{}\"", gains_arg(g));
            let _ = write!(o, "{snippet}");
            print!("{o}");
        }
        Ok(())
    }
}

/// `tune SYSTEM ...`.
pub fn run(a: Args) -> Result<()> {
    a.validate()?;
    let name = a.system.clone();
    super::visit(&name, TuneV(a))?
}
