//! `tune SYSTEM --controller spong`: gains for Spong's law (`controller::tune::spong`), with
//! the same starts, horizon, LQR weights and report as the paper's law, and its own
//! `[control]` snippet (`swing_law = "spong"`).

use super::{
    objective_text, prepare, progress, round4, scan_text, search_json, verdict, Args, SearchRun,
};
use crate::options::ControllerArg;
use crate::setup::setup;
use anyhow::{bail, Context, Result};
use controller::tune::spong::{SpongEvaluation, SpongProblem};
use controller::tune::Search;
use controller::{Spong, SwingLaw};
use dynamics_api::{System, Vector};
use serde_json::{json, Value};
use std::fmt::Write as _;

fn csv<const N: usize>(v: &Vector<N>) -> String {
    v.iter()
        .map(|x| format!("{x}"))
        .collect::<Vec<_>>()
        .join(",")
}

/// The gains as `simulate --spong-gains` takes them.
fn gains_arg<const N: usize>(l: &Spong<N>) -> String {
    let sat = if l.pump_limit.is_finite() {
        format!(" sat={}", l.pump_limit)
    } else {
        String::new()
    };
    format!("kp={} kd={} ke={}{sat}", csv(&l.kp), csv(&l.kd), csv(&l.ke))
}

fn rounded<const N: usize>(l: &Spong<N>) -> Spong<N> {
    Spong {
        kp: l.kp.map(round4),
        kd: l.kd.map(round4),
        ke: l.ke.map(round4),
        pump_limit: round4(l.pump_limit),
        ..*l
    }
}

fn eval_text<const N: usize>(o: &mut String, title: &str, e: &SpongEvaluation<N>, horizon: f64) {
    let _ = writeln!(o, "{title}: {}", gains_arg(&e.law));
    let _ = writeln!(o, "  {}", objective_text(&e.runs, e.objective, horizon));
    let _ = writeln!(o, "  {:>3}  {:>10}  {:>9}", "run", "caught", "peak |u|");
    for (k, r) in e.runs.iter().enumerate() {
        let t = r.t_caught.map_or("-".to_string(), |t| format!("{t:.3} s"));
        let err = r
            .error
            .as_ref()
            .map_or(String::new(), |e| format!("  ({e})"));
        let _ = writeln!(o, "  {k:>3}  {t:>10}  {:>9.3}{err}", r.peak_torque);
    }
}

fn eval_json<const N: usize>(e: &SpongEvaluation<N>, starts: &[controller::State<N>]) -> Value {
    let runs: Vec<Value> = e
        .runs
        .iter()
        .zip(starts)
        .map(|(r, x)| {
            json!({
                "x0": x.to_vec(),
                "t_caught": crate::report::json::opt(r.t_caught),
                "peak_torque": r.peak_torque,
                "error": r.error,
            })
        })
        .collect();
    json!({
        "spong": {
            "kp": e.law.kp.as_slice(),
            "kd": e.law.kd.as_slice(),
            "ke": e.law.ke.as_slice(),
            "sat": if e.law.pump_limit.is_finite() { json!(e.law.pump_limit) } else { Value::Null },
        },
        "objective": e.objective,
        "starts": runs,
    })
}

/// Tunes Spong's gains for `s` and prints them.
pub(super) fn tune<const N: usize, S: System<N> + Sync>(s: &S, a: Args) -> Result<()> {
    let name = s.info().name;
    let mut sim = a.sim();
    sim.controller = Some(ControllerArg::Spong);
    if a.heuristic || a.gains.is_some() {
        bail!("--heuristic and --gains start the paper's law; Spong's starts from --spong-gains (or pass --controller level-set to tune the paper's law)");
    }
    if a.damped_law.is_some() {
        bail!("--damped-law is for the paper's law: Spong's law already linearizes the model with its damping and friction");
    }
    let mut st = setup(s, &sim)?;
    let SwingLaw::Spong(initial) = st.cfg.swing else {
        bail!("internal: the set-up did not build Spong's law");
    };
    let (starts, horizon, notes, task, scanned) = prepare(s, &a, &mut st)?;
    let problem = SpongProblem::new(s, task, st.ls, &initial).context("setting up the tuner")?;
    // The weight scan's scalings were evaluations of --budget; the search has the rest.
    let budget = controller::tune::split_budget(a.budget, scanned).1;
    let search = Search {
        budget,
        seed: a.seed,
        stall: a.stall,
        sigma: 0.5,
        threads: a.threads,
    };
    let scan = budget / 4;
    let (bar, mut cb) = progress(
        format!("tune {name} (Spong)"),
        budget,
        "",
        f64::INFINITY,
        horizon,
    );
    let t0 = std::time::Instant::now();
    let res = problem.tune(&initial, scan, &search, &mut cb)?;
    bar.finish_and_clear();
    let wall = t0.elapsed().as_secs_f64();
    // The printed gains are rounded to 4 digits when that catches x0 and as many starts.
    let re = problem.evaluate(&rounded(&res.best.law));
    let caught = |e: &SpongEvaluation<N>| e.runs.iter().filter(|r| r.t_caught.is_some()).count();
    let best = if caught(&re) >= caught(&res.best) && re.runs[0].t_caught.is_some() {
        re
    } else {
        res.best.clone()
    };
    let w = st.weights.clone().context("LQR weights")?;
    let l = &best.law;
    let floats = |v: &[f64]| {
        v.iter()
            .map(|x| format!("{}", round4(*x)))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let list = |v: &Vector<N>| {
        v.iter()
            .map(|x| format!("{x}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let sat = if l.pump_limit.is_finite() {
        format!(", sat = {}", l.pump_limit)
    } else {
        String::new()
    };
    let limit = st
        .cfg
        .torque_limit
        .map_or(String::new(), |t| format!("torque_limit = {t}\n"));
    let snippet = format!(
        "[control]\nswing_law = \"spong\"\nspong = {{ kp = [{}], kd = [{}], ke = [{}]{sat} }}\nlqr_q = [{}]\nlqr_r = [{}]\n{limit}",
        list(&l.kp),
        list(&l.kd),
        list(&l.ke),
        floats(&w.q),
        floats(&w.r)
    );
    if a.json {
        let mut js = eval_json(&best, &starts);
        let m = js.as_object_mut().expect("object");
        m.insert("swing_law".into(), json!("spong"));
        m.insert("initial".into(), eval_json(&res.initial, &starts));
        m.insert("scanned".into(), json!(res.scanned));
        m.insert("spong_gains_arg".into(), json!(gains_arg(l)));
        let run = SearchRun {
            evaluations: res.evaluations,
            generations: res.generations,
            stop: res.stop,
            wall,
            horizon,
            scanned,
            starts: super::starts::starts_json(s, &a, &st.x0),
        };
        search_json(m, name, &st, &w, &run, &snippet, &notes);
        crate::embed::emit_json(Value::Object(m.clone()));
    } else {
        let mut o = String::new();
        let _ = writeln!(
            o,
            "{name}, Spong's law: {} starts ({}), torque limit {}, horizon {} s, hold {} s",
            starts.len(),
            super::starts_text(s, &a, &st.x0),
            st.cfg
                .torque_limit
                .map_or("none".into(), |l| format!("{l} N m")),
            horizon,
            a.hold
        );
        for n in &notes {
            let _ = writeln!(o, "note: {n}");
        }
        let _ = writeln!(
            o,
            "search: {} seeded points of the gain box (seed {}), then CMA-ES from the best: {} evaluations in all, {} generations, stopped: {:?}, {:.1} s{}",
            res.scanned,
            a.seed,
            res.evaluations,
            res.generations,
            res.stop,
            wall,
            scan_text(a.budget, scanned)
        );
        eval_text(&mut o, "starting gains", &res.initial, horizon);
        eval_text(&mut o, "tuned gains", &best, horizon);
        let _ = writeln!(o, "LQR weights: Q = {:?}, R = {:?}", w.q, w.r);
        let _ = writeln!(
            o,
            "simulate --controller spong --spong-gains \"{}\"{}",
            gains_arg(l),
            super::simulate_tail(&w, st.cfg.torque_limit)
        );
        let _ = write!(o, "{snippet}");
        print!("{o}");
    }
    verdict(&best.runs, horizon)
}
