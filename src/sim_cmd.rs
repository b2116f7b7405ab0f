//! `simulate`, `check-gains`, `compare`, `systems` and the default run (the tiptoebot case
//! of Sect. 5): set-up from the paper's defaults, summaries, CSV, JSON and figures.

use crate::plots::{self, Line, Panel, COLORS};
use anyhow::{bail, Context, Result};
use controller::conditions;
use controller::levelset::lemma1_de;
use controller::*;
use dynamics_api::{System, Vector, Visitor};
use indicatif::{ProgressBar, ProgressStyle};
use nalgebra::DMatrix;
use serde_json::{json, Value};
use std::f64::consts::PI;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Brake models on the command line.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum BrakeArg {
    /// Impulsive braking (17).
    Ideal,
    /// High-gain feedback, released at |q1dot| <= mu.
    HighGain,
    /// Friction brake with a holding limit, released at |q1dot| <= mu.
    Friction,
}

/// Swing-up laws on the command line.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum ControllerArg {
    /// The paper's law (23a) with braking (23b).
    LevelSet,
    /// The baseline of Remark 6.
    FantoniLozano,
}

/// Linear laws at the top.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum CatchArg {
    /// The paper's linear law where it has one (the rotary pendulum's tau_s), else LQR.
    Paper,
    /// LQR with Q = I, R = 2I (Sect. 5.4).
    Lqr,
    /// No catching.
    None,
}

/// Options shared by `simulate`, `compare` and `check-gains`.
#[derive(clap::Args, Clone, Debug)]
pub struct SimArgs {
    /// System name (see `underactuated systems`).
    pub system: String,
    /// Initial state q1.., q2, q1dot.., q2dot (comma-separated); default: the paper's.
    #[arg(long, allow_hyphen_values = true, value_delimiter = ',')]
    pub x0: Option<Vec<f64>>,
    /// Gains, e.g. "kp=70,70 kd=2.8,2.8 kc=1.2,1.2 ke=2.2" (any subset; the rest default).
    #[arg(long)]
    pub gains: Option<String>,
    /// End time (s); the run also stops `--hold` seconds after the switch.
    #[arg(long)]
    pub t_end: Option<f64>,
    /// Seconds to simulate after the switch to the linear law.
    #[arg(long, default_value_t = 5.0)]
    pub hold: f64,
    /// Brake model.
    #[arg(long, value_enum, default_value = "ideal")]
    pub brake: BrakeArg,
    /// Holding limit of the friction brake (N m).
    #[arg(long, default_value_t = 3.4)]
    pub brake_limit: f64,
    /// Brake release threshold mu (rad/s).
    #[arg(long, default_value_t = 0.1)]
    pub mu: f64,
    /// Swing-up law.
    #[arg(long, value_enum, default_value = "level-set")]
    pub controller: ControllerArg,
    /// Damping Kdelta of the Fantoni-Lozano law (diagonal); default Kc.
    #[arg(long, value_delimiter = ',')]
    pub kdelta: Option<Vec<f64>>,
    /// Controller rate (Hz) with zero-order hold; default continuous-time.
    #[arg(long)]
    pub rate: Option<f64>,
    /// Limit on each motor torque (N m).
    #[arg(long)]
    pub torque_limit: Option<f64>,
    /// Linear law at the top.
    #[arg(long, value_enum, default_value = "paper")]
    pub catch: CatchArg,
    /// Directory for the time series, event list, summary and figures.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Print the summary as one JSON object.
    #[arg(long)]
    pub json: bool,
}

impl SimArgs {
    /// The arguments of the default run.
    pub fn tiptoebot() -> Self {
        Self {
            system: "tiptoebot".into(),
            x0: None,
            gains: None,
            t_end: None,
            hold: 5.0,
            brake: BrakeArg::Ideal,
            brake_limit: 3.4,
            mu: 0.1,
            controller: ControllerArg::LevelSet,
            kdelta: None,
            rate: None,
            torque_limit: None,
            catch: CatchArg::Paper,
            out: Some(PathBuf::from("out/tiptoebot")),
            json: false,
        }
    }
}

/// The paper's own linear law at the top, `u = -K (x - x_eq)`, where it prints one.
fn paper_linear_gain(name: &str) -> Option<Vec<f64>> {
    match name {
        // Sect. 6.3: tau_s = 1.4 phi - 20.23 (theta + 3pi/2) + 1.14 phidot - 1.98 thetadot.
        "rotary-pendulum" => Some(vec![-1.4, 20.23, -1.14, 1.98]),
        _ => None,
    }
}

/// Everything a run needs, from the defaults and the arguments.
pub struct Setup<const N: usize> {
    pub ls: LevelSet<N>,
    pub x0: State<N>,
    pub cfg: Config<N>,
    pub rule: SwitchRule,
    pub catch_name: String,
    pub upright: State<N>,
}

fn parse_gains<const N: usize>(text: &str, base: &mut [Vec<f64>; 3], ke: &mut f64) -> Result<()> {
    for item in text.split([' ', ';']).filter(|s| !s.is_empty()) {
        let (k, v) = item
            .split_once('=')
            .with_context(|| format!("--gains: `{item}` is not name=values"))?;
        let vals: Vec<f64> = v
            .split(',')
            .map(|x| {
                x.trim()
                    .parse::<f64>()
                    .with_context(|| format!("--gains {k}: `{x}` is not a number"))
            })
            .collect::<Result<_>>()?;
        match k.to_ascii_lowercase().as_str() {
            "kp" => base[0] = vals,
            "kd" => base[1] = vals,
            "kc" => base[2] = vals,
            "ke" => {
                if vals.len() != 1 {
                    bail!("--gains ke: expected one value, got {}", vals.len());
                }
                *ke = vals[0];
            }
            other => bail!("--gains: unknown gain `{other}` (use kp, kd, kc, ke)"),
        }
    }
    let _ = N;
    Ok(())
}

/// Builds the controller, initial state and configuration for a system.
pub fn setup<const N: usize, S: System<N>>(s: &S, a: &SimArgs) -> Result<Setup<N>> {
    let name = s.info().name;
    let d = s.defaults();
    let (e_des, up_q1, up_q2) = match &d {
        Some(d) => (d.energy_target, d.upright_q1, d.upright_q2),
        None => (
            s.potential(&Vector::zeros(), PI / 2.0),
            Vector::zeros(),
            PI / 2.0,
        ),
    };
    let mut g: [Vec<f64>; 3] = match &d {
        Some(d) => [
            d.kp.as_slice().to_vec(),
            d.kd.as_slice().to_vec(),
            d.kc.as_slice().to_vec(),
        ],
        None => [vec![], vec![], vec![]],
    };
    let mut ke = d.as_ref().map_or(f64::NAN, |d| d.ke);
    if let Some(t) = &a.gains {
        parse_gains::<N>(t, &mut g, &mut ke)?;
    } else if d.is_none() {
        bail!("{name} has no [control] table with the paper's gains: pass --gains and --x0");
    }
    let gains =
        Gains::<N>::new(&g[0], &g[1], &g[2], ke).with_context(|| format!("gains for {name}"))?;
    let ls = LevelSet::new(gains, e_des)?;
    let x0 = match (&a.x0, &d) {
        (Some(v), _) => State::from_slice(v).with_context(|| {
            format!(
                "--x0 for {name}: expected {} values (q1.., q2, q1dot.., q2dot), got {}",
                2 * N + 2,
                v.len()
            )
        })?,
        (None, Some(d)) => State::new(d.q1, d.q2, d.q1dot, d.q2dot),
        (None, None) => bail!("{name} has no default initial state: pass --x0"),
    };
    let swing = match a.controller {
        ControllerArg::LevelSet => SwingLaw::LevelSet(ls),
        ControllerArg::FantoniLozano => {
            let kdelta = a
                .kdelta
                .clone()
                .unwrap_or_else(|| ls.gains.kc.iter().copied().collect::<Vec<f64>>());
            SwingLaw::FantoniLozano(FantoniLozano::new(ls, &kdelta).context("--kdelta")?)
        }
    };
    let mut cfg = Config::new(swing, a.t_end.unwrap_or(20_000.0));
    cfg.hold = a.hold;
    cfg.brake = match a.brake {
        BrakeArg::Ideal => Brake::Ideal,
        BrakeArg::HighGain => Brake::HighGain {
            time_constant: 0.01,
            mu: a.mu,
        },
        BrakeArg::Friction => Brake::Friction {
            time_constant: 0.001,
            limit: a.brake_limit,
            mu: a.mu,
        },
    };
    cfg.rate = a.rate;
    cfg.torque_limit = a.torque_limit;
    let rule = SwitchRule::paper(up_q2);
    let lqr = || -> Result<LinearLaw<N>> {
        let n = 2 * N + 2;
        LinearLaw::lqr(
            s,
            up_q1,
            up_q2,
            &DMatrix::identity(n, n),
            &(DMatrix::identity(N, N) * 2.0),
        )
        .context("LQR about the upright")
    };
    let (law, catch_name) = match (a.catch, paper_linear_gain(name)) {
        (CatchArg::None, _) => (None, "none".to_string()),
        (CatchArg::Paper, Some(k)) => {
            let k = DMatrix::from_row_slice(N, 2 * N + 2, &k);
            (
                Some(LinearLaw::from_gain(s, up_q1, up_q2, k)?),
                "paper's linear law".to_string(),
            )
        }
        _ => (Some(lqr()?), "LQR, Q = I, R = 2I".to_string()),
    };
    cfg.catch = law.map(|law| Catch { law, rule });
    let upright = State::new(up_q1, up_q2, Vector::zeros(), 0.0);
    Ok(Setup {
        ls,
        x0,
        cfg,
        rule,
        catch_name,
        upright,
    })
}

/// Runs with a progress bar on stderr (hidden when stderr is not a terminal).
pub fn run_with_progress<const N: usize, S: System<N>>(
    s: &S,
    st: &Setup<N>,
    label: &str,
) -> Result<Run<N>> {
    let bar = ProgressBar::new(1000);
    bar.set_style(
        ProgressStyle::with_template("{spinner} {prefix} [{elapsed_precise}] {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_spinner()),
    );
    bar.set_prefix(label.to_string());
    let mut last = -1.0;
    let mut cb = |t: f64| {
        if t - last >= 0.5 {
            last = t;
            bar.set_message(format!("t = {t:.1} s simulated"));
            bar.tick();
        }
    };
    let r = simulate(s, &st.x0, &st.cfg, Some(&mut cb));
    bar.finish_and_clear();
    Ok(r?)
}

fn opt(v: Option<f64>) -> Value {
    v.map_or(Value::Null, |x| json!(x))
}

/// The JSON summary of a run.
pub fn summary_json<const N: usize>(
    name: &str,
    st: &Setup<N>,
    run: &Run<N>,
    sum: &Summary,
) -> Value {
    let ctrl = match st.cfg.swing {
        SwingLaw::LevelSet(_) => "level-set",
        SwingLaw::FantoniLozano(_) => "fantoni-lozano",
    };
    json!({
        "system": name,
        "controller": ctrl,
        "brake": format!("{:?}", st.cfg.brake),
        "catch": st.catch_name,
        "brakings": sum.brakings,
        "resets": sum.resets,
        "t_level_set": opt(sum.t_level_set),
        "t_switch": opt(sum.t_switch),
        "caught": sum.caught,
        "peak_torque": sum.peak_torque,
        "peak_brake_torque": sum.peak_brake_torque,
        "final_state": sum.final_state,
        "t_final": sum.t_final,
        "v_final": sum.v_final,
        "max_v_increase": sum.max_v_increase,
        "min_condition_i": sum.min_cond_i,
        "braking_dE": sum.braking_de,
        "rhs_evals": run.rhs_evals,
        "steps": run.steps,
    })
}

/// The text summary of a run.
pub fn summary_text<const N: usize, S: System<N>>(
    s: &S,
    st: &Setup<N>,
    run: &Run<N>,
    sum: &Summary,
) -> String {
    let mut o = String::new();
    let info = s.info();
    let _ = writeln!(o, "{} ({}), x0 = {}", info.name, info.doc, st.x0);
    let _ = writeln!(o, "  brakings: {}   resets: {}", sum.brakings, sum.resets);
    let fmt_t = |t: Option<f64>| t.map_or("never".to_string(), |t| format!("{t:.4} s"));
    let _ = writeln!(
        o,
        "  first V <= {}: {}",
        st.cfg.level,
        fmt_t(sum.t_level_set)
    );
    let _ = writeln!(o, "  switch to {}: {}", st.catch_name, fmt_t(sum.t_switch));
    let _ = writeln!(o, "  caught and held at the end: {}", sum.caught);
    let names = info.active;
    let peaks: Vec<String> = sum
        .peak_torque
        .iter()
        .enumerate()
        .map(|(i, p)| format!("{} {p:.4}", names.get(i).unwrap_or(&"?")))
        .collect();
    let _ = writeln!(o, "  peak |u| (N m): {}", peaks.join(", "));
    if sum.peak_brake_torque.iter().any(|p| *p > 0.0) {
        let _ = writeln!(
            o,
            "  peak |brake torque| (N m): {:?}",
            sum.peak_brake_torque
        );
    }
    let mut err = sum.final_state.clone();
    let up = st.upright.to_vec();
    for (e, u) in err.iter_mut().zip(&up) {
        *e -= u;
    }
    err[N] = wrap_angle(err[N]);
    let _ = writeln!(
        o,
        "  final t = {:.3} s, V = {:.3e}, error from upright (q2 wrapped) = {:?}",
        sum.t_final,
        sum.v_final,
        err.iter().map(|v| format!("{v:.2e}")).collect::<Vec<_>>()
    );
    let _ = writeln!(
        o,
        "  largest rise of V between samples before the switch: {:.2e}",
        sum.max_v_increase
    );
    let brakings: Vec<&Event<N>> = run
        .events
        .iter()
        .filter(|e| e.kind == EventKind::Braking)
        .collect();
    if !brakings.is_empty() {
        let _ = writeln!(
            o,
            "  brakings (t, dE, Lemma 1 dE, dV), first 10 of {}:",
            brakings.len()
        );
        for e in brakings.iter().take(10) {
            let l1 = lemma1_de(&e.before.terms(s), &e.before);
            let _ = writeln!(
                o,
                "    t = {:9.4} s  dE = {:+.6e}  Lemma 1 {:+.6e}  dV = {:+.6e}",
                e.t,
                e.e_after - e.e_before,
                l1,
                e.v_after - e.v_before
            );
        }
        let big = brakings
            .iter()
            .filter(|e| e.e_after - e.e_before < -0.01 * st.ls.e_des.abs().max(1e-3))
            .count();
        let _ = writeln!(o, "  brakings with |dE| > 1% of |Edes|: {big}");
    }
    let _ = writeln!(
        o,
        "  {} steps, {} right-hand-side evaluations",
        run.steps, run.rhs_evals
    );
    o
}

fn csv_state_header(names: &[&str], passive: &str, suffix: &str) -> String {
    let mut h: Vec<String> = names.iter().map(|n| format!("{n}{suffix}")).collect();
    h.push(format!("{passive}{suffix}"));
    h.extend(names.iter().map(|n| format!("{n}dot{suffix}")));
    h.push(format!("{passive}dot{suffix}"));
    h.join(",")
}

fn join(v: &[f64]) -> String {
    v.iter()
        .map(|x| format!("{x:.12e}"))
        .collect::<Vec<_>>()
        .join(",")
}

/// Writes `timeseries.csv`, `events.csv`, `summary.json`.
pub fn write_csv<const N: usize, S: System<N>>(
    dir: &Path,
    s: &S,
    run: &Run<N>,
    summary: &Value,
) -> Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let info = s.info();
    let mut ts = String::new();
    let us: Vec<String> = info.active.iter().map(|n| format!("u_{n}")).collect();
    let bs: Vec<String> = info.active.iter().map(|n| format!("brake_{n}")).collect();
    let _ = writeln!(
        ts,
        "t,{},{},{},E,V,Vdot,cond_i_min_eig,mode",
        csv_state_header(info.active, info.passive, ""),
        us.join(","),
        bs.join(",")
    );
    // Every sample in the first 10 s and at every event; after that one row per 0.1 s.
    let event_times: std::collections::HashSet<u64> =
        run.events.iter().map(|e| e.t.to_bits()).collect();
    let mut last_t = f64::NEG_INFINITY;
    for smp in &run.samples {
        if smp.t > 10.0 && smp.t - last_t < 0.1 && !event_times.contains(&smp.t.to_bits()) {
            continue;
        }
        last_t = smp.t;
        let _ = writeln!(
            ts,
            "{:.12e},{},{},{},{:.12e},{:.12e},{:.12e},{:.6e},{:?}",
            smp.t,
            join(&smp.x.to_vec()),
            join(smp.u.as_slice()),
            join(smp.brake.as_slice()),
            smp.energy,
            smp.v,
            smp.vdot,
            smp.cond_i,
            smp.mode
        );
    }
    std::fs::write(dir.join("timeseries.csv"), ts)?;
    let mut ev = String::new();
    let _ = writeln!(
        ev,
        "t,kind,{},{},E_before,E_after,dE,dE_lemma1,V_before,V_after,dV",
        csv_state_header(info.active, info.passive, "_before"),
        csv_state_header(info.active, info.passive, "_after")
    );
    for e in &run.events {
        let l1 = if e.kind == EventKind::Braking {
            format!("{:.12e}", lemma1_de(&e.before.terms(s), &e.before))
        } else {
            String::new()
        };
        let _ = writeln!(
            ev,
            "{:.15e},{},{},{},{:.15e},{:.15e},{:.6e},{},{:.15e},{:.15e},{:.6e}",
            e.t,
            e.kind.name(),
            join(&e.before.to_vec()),
            join(&e.after.to_vec()),
            e.e_before,
            e.e_after,
            e.e_after - e.e_before,
            l1,
            e.v_before,
            e.v_after,
            e.v_after - e.v_before
        );
    }
    std::fs::write(dir.join("events.csv"), ev)?;
    std::fs::write(
        dir.join("summary.json"),
        serde_json::to_string_pretty(summary)? + "\n",
    )?;
    Ok(())
}

/// Figures 2, 3 and the torques over `[0, t1]`, with a stem suffix.
pub fn write_figures<const N: usize, S: System<N>>(
    dir: &Path,
    s: &S,
    st: &Setup<N>,
    run: &Run<N>,
    t1: f64,
    suffix: &str,
    what: &str,
) -> Result<()> {
    let info = s.info();
    let e_des = st.ls.e_des;
    let line = |points, c: usize| Line {
        points,
        color: COLORS[c % COLORS.len()],
        dashed: false,
        label: None,
    };
    let p = info.passive;
    let mut panels = vec![
        Panel {
            title: format!("{p} (passive)"),
            x: "t (s)".into(),
            y: format!("{p} (rad)"),
            lines: vec![line(plots::series(run, 0.0, t1, |s| s.x.q2), 0)],
            log_y: false,
        },
        Panel {
            title: "E - Edes".into(),
            x: "t (s)".into(),
            y: "E - Edes (J)".into(),
            lines: vec![line(plots::series(run, 0.0, t1, |s| s.energy - e_des), 1)],
            log_y: false,
        },
    ];
    for (i, n) in info.active.iter().enumerate() {
        panels.push(Panel {
            title: n.to_string(),
            x: "t (s)".into(),
            y: format!("{n} (rad)"),
            lines: vec![line(plots::series(run, 0.0, t1, |s| s.x.q1[i]), 0)],
            log_y: false,
        });
        panels.push(Panel {
            title: format!("{n}dot (active velocity)"),
            x: "t (s)".into(),
            y: format!("{n}dot (rad/s)"),
            lines: vec![line(plots::series(run, 0.0, t1, |s| s.x.q1dot[i]), 2)],
            log_y: false,
        });
    }
    plots::figure(
        dir,
        &format!("fig2{suffix}"),
        &format!(
            "{}: joint angles, E - Edes and active velocities ({what})",
            info.name
        ),
        2,
        &panels,
    )?;
    // Fig. 3: phase portrait with the level set dashed, and V.
    let swing_end = run.t_switch.unwrap_or(f64::INFINITY).min(t1);
    let m22 = s.terms(&st.upright.q1, 0.0, &Vector::zeros(), 0.0).m22;
    let mut upper = Vec::new();
    let mut lower = Vec::new();
    for k in 0..=720 {
        let q2 = -1.5 * PI + 2.0 * PI * k as f64 / 720.0;
        let m22 = s.terms(&st.upright.q1, q2, &Vector::zeros(), 0.0).m22;
        let f = s.potential(&st.upright.q1, q2);
        let w = (2.0 * (e_des - f) / m22).max(0.0).sqrt();
        upper.push((q2, w));
        lower.push((q2, -w));
    }
    let _ = m22;
    let green = plotters::style::RGBColor(0, 150, 0);
    let panels3 = vec![
        Panel {
            title: format!("phase portrait of {p} (until the switch)"),
            x: format!("{p} (rad)"),
            y: format!("{p}dot (rad/s)"),
            lines: vec![
                Line {
                    points: plots::phase(run, 0.0, swing_end, true),
                    color: COLORS[0],
                    dashed: false,
                    label: Some("trajectory".into()),
                },
                Line {
                    points: upper,
                    color: green,
                    dashed: true,
                    label: Some("level set E = Edes, q1 = 0, q1dot = 0".into()),
                },
                Line {
                    points: lower,
                    color: green,
                    dashed: true,
                    label: None,
                },
            ],
            log_y: false,
        },
        Panel {
            title: "Lyapunov-like function V (log scale)".into(),
            x: "t (s)".into(),
            y: "V".into(),
            lines: vec![line(plots::series(run, 0.0, t1, |s| s.v), 3)],
            log_y: true,
        },
    ];
    plots::figure(
        dir,
        &format!("fig3{suffix}"),
        &format!("{}: phase portrait and V ({what})", info.name),
        2,
        &panels3,
    )?;
    let mut tp = Vec::new();
    for (i, n) in info.active.iter().enumerate() {
        tp.push(Panel {
            title: format!("torque at {n}"),
            x: "t (s)".into(),
            y: "torque (N m)".into(),
            lines: vec![
                Line {
                    points: plots::series(run, 0.0, t1, |s| s.u[i]),
                    color: COLORS[0],
                    dashed: false,
                    label: Some("motor".into()),
                },
                Line {
                    points: plots::series(run, 0.0, t1, |s| s.brake[i]),
                    color: COLORS[1],
                    dashed: false,
                    label: Some("brake".into()),
                },
            ],
            log_y: false,
        });
    }
    tp.push(Panel {
        title: "Vdot".into(),
        x: "t (s)".into(),
        y: "Vdot (1/s)".into(),
        lines: vec![line(plots::series(run, 0.0, t1, |s| s.vdot), 3)],
        log_y: false,
    });
    plots::figure(
        dir,
        &format!("torque{suffix}"),
        &format!("{}: torques and Vdot ({what})", info.name),
        2,
        &tp,
    )?;
    Ok(())
}

struct SimulateV(SimArgs, bool);

impl Visitor for SimulateV {
    type Output = Result<()>;
    fn visit<const N: usize, S: System<N> + Clone + Send + Sync + 'static>(
        self,
        s: &S,
    ) -> Result<()> {
        let (a, default_run) = (self.0, self.1);
        let st = setup(s, &a)?;
        let run = run_with_progress(s, &st, s.info().name)?;
        let sum = run.summary(Some(&st.rule));
        let js = summary_json(s.info().name, &st, &run, &sum);
        if a.json {
            println!("{js}");
        } else {
            print!("{}", summary_text(s, &st, &run, &sum));
        }
        if default_run {
            let tr = (sum.min_cond_i, sum.t_min_cond_i);
            let rep = conditions::check(s, &st.ls, &st.x0, 41, Some(tr));
            println!("{rep}");
        }
        if let Some(dir) = &a.out {
            write_csv(dir, s, &run, &js)?;
            let t_first = 10.0f64.min(sum.t_final);
            write_figures(dir, s, &st, &run, t_first, "", "first seconds")?;
            write_figures(dir, s, &st, &run, sum.t_final, "_full", "whole run")?;
            if !a.json {
                println!("wrote {}/{{timeseries.csv, events.csv, summary.json, fig2, fig3, torque (.png, .svg), *_full}}", dir.display());
            }
        }
        Ok(())
    }
}

fn unknown(name: &str) -> anyhow::Error {
    anyhow::anyhow!(
        "unknown system `{name}`; known: {}",
        systems::NAMES.join(", ")
    )
}

/// `simulate SYSTEM ...`.
pub fn simulate_cmd(a: SimArgs) -> Result<()> {
    let name = a.system.clone();
    systems::visit(&name, SimulateV(a, false)).ok_or_else(|| unknown(&name))?
}

/// The default run: the tiptoebot of Sect. 5, figures in `out/tiptoebot/`.
pub fn default_run() -> Result<()> {
    systems::visit("tiptoebot", SimulateV(SimArgs::tiptoebot(), true))
        .ok_or_else(|| unknown("tiptoebot"))?
}

struct CheckV(SimArgs, usize);

impl Visitor for CheckV {
    type Output = Result<()>;
    fn visit<const N: usize, S: System<N> + Clone + Send + Sync + 'static>(
        self,
        s: &S,
    ) -> Result<()> {
        let st = setup(s, &self.0)?;
        let (traj, failure) = match run_with_progress(s, &st, "trajectory") {
            Ok(run) => {
                let sum = run.summary(Some(&st.rule));
                (Some((sum.min_cond_i, sum.t_min_cond_i)), None)
            }
            Err(e) => (None, Some(e)),
        };
        let rep = conditions::check(s, &st.ls, &st.x0, self.1, traj);
        println!(
            "{} with Kp = {:?}, Kd = {:?}, Kc = {:?}, Ke = {}, Edes = {}",
            s.info().name,
            st.ls.gains.kp.as_slice(),
            st.ls.gains.kd.as_slice(),
            st.ls.gains.kc.as_slice(),
            st.ls.gains.ke,
            st.ls.e_des
        );
        println!("{rep}");
        if let Some(e) = failure {
            println!("  (i) along the trajectory: not checked, the simulation failed: {e:#}");
        }
        if let Some(c) = &st.cfg.catch {
            let p = c.law.closed_loop_poles(s);
            let ps: Vec<String> = p.iter().map(|(r, i)| format!("{r:.3}{i:+.3}i")).collect();
            println!(
                "  linear law at the top ({}): closed-loop poles {}",
                st.catch_name,
                ps.join(", ")
            );
        }
        Ok(())
    }
}

/// `check-gains SYSTEM ...`.
pub fn check_cmd(a: SimArgs, grid: usize) -> Result<()> {
    let name = a.system.clone();
    systems::visit(&name, CheckV(a, grid)).ok_or_else(|| unknown(&name))?
}

struct CompareV(SimArgs);

impl Visitor for CompareV {
    type Output = Result<()>;
    fn visit<const N: usize, S: System<N> + Clone + Send + Sync + 'static>(
        self,
        s: &S,
    ) -> Result<()> {
        let mut a = self.0;
        let mut rows = Vec::new();
        let mut runs = Vec::new();
        for c in [ControllerArg::LevelSet, ControllerArg::FantoniLozano] {
            a.controller = c;
            let st = setup(s, &a)?;
            let run = run_with_progress(s, &st, &format!("{c:?}"))?;
            let sum = run.summary(Some(&st.rule));
            rows.push(summary_json(s.info().name, &st, &run, &sum));
            runs.push((c, st, run, sum));
        }
        if a.json {
            println!(
                "{}",
                json!({ "system": s.info().name, "torque_limit": opt(a.torque_limit), "runs": rows })
            );
        } else {
            println!(
                "{}: Remark 6 comparison from x0 = {}, torque limit {:?}",
                s.info().name,
                runs[0].1.x0,
                a.torque_limit
            );
            println!(
                "{:<16} {:>9} {:>14} {:>12} {:>7} {:>22} {:>10}",
                "controller",
                "brakings",
                "t(V<=0.05) s",
                "switch s",
                "caught",
                "peak |u| (N m)",
                "final V"
            );
            for (c, _, _, sum) in &runs {
                let f = |t: Option<f64>| t.map_or("never".into(), |t| format!("{t:.3}"));
                println!(
                    "{:<16} {:>9} {:>14} {:>12} {:>7} {:>22} {:>10.3e}",
                    format!("{c:?}"),
                    sum.brakings,
                    f(sum.t_level_set),
                    f(sum.t_switch),
                    sum.caught,
                    format!("{:.4?}", sum.peak_torque),
                    sum.v_final
                );
            }
        }
        if let Some(dir) = &a.out {
            std::fs::create_dir_all(dir)?;
            let t1 = runs.iter().map(|r| r.3.t_final).fold(0.0, f64::max);
            let mut vl = Vec::new();
            let mut ul = Vec::new();
            for (i, (c, _, run, _)) in runs.iter().enumerate() {
                vl.push(Line {
                    points: plots::series(run, 0.0, t1, |s| s.v),
                    color: COLORS[i],
                    dashed: false,
                    label: Some(format!("{c:?}")),
                });
                ul.push(Line {
                    points: plots::series(run, 0.0, t1, |s| s.u[0]),
                    color: COLORS[i],
                    dashed: false,
                    label: Some(format!("{c:?}")),
                });
            }
            let panels = vec![
                Panel {
                    title: "V (log scale)".into(),
                    x: "t (s)".into(),
                    y: "V".into(),
                    lines: vl,
                    log_y: true,
                },
                Panel {
                    title: format!("motor torque at {}", s.info().active[0]),
                    x: "t (s)".into(),
                    y: "torque (N m)".into(),
                    lines: ul,
                    log_y: false,
                },
            ];
            plots::figure(
                dir,
                "compare",
                &format!(
                    "{}: level-set law with braking vs Fantoni-Lozano (Remark 6)",
                    s.info().name
                ),
                2,
                &panels,
            )?;
            if !a.json {
                println!("wrote {}/compare.png and compare.svg", dir.display());
            }
        }
        Ok(())
    }
}

/// `compare SYSTEM ...`.
pub fn compare_cmd(a: SimArgs) -> Result<()> {
    let name = a.system.clone();
    systems::visit(&name, CompareV(a)).ok_or_else(|| unknown(&name))?
}

struct ListV;

impl Visitor for ListV {
    type Output = String;
    fn visit<const N: usize, S: System<N> + Clone + Send + Sync + 'static>(self, s: &S) -> String {
        let i = s.info();
        let mut o = format!(
            "{} ({}): {}\n  source: {}\n  active: {:?}, passive: {}\n  parameters:",
            i.name, i.type_name, i.doc, i.source, i.active, i.passive
        );
        for p in i.params {
            let _ = write!(o, " {} = {} {};", p.name, p.default, p.unit);
        }
        o.push('\n');
        match s.defaults() {
            Some(d) => {
                let _ = writeln!(
                    o,
                    "  paper's choices: Edes = {:.6}, upright q1 = {:?}, q2 = {:.6}\n    x0 = {}\n    Kp = {:?}, Kd = {:?}, Kc = {:?}, Ke = {}",
                    d.energy_target,
                    d.upright_q1.as_slice(),
                    d.upright_q2,
                    State::new(d.q1, d.q2, d.q1dot, d.q2dot),
                    d.kp.as_slice(),
                    d.kd.as_slice(),
                    d.kc.as_slice(),
                    d.ke
                );
                if let Some(k) = paper_linear_gain(i.name) {
                    let _ = writeln!(o, "    linear law at the top: u = -K (x - x_eq), K = {k:?}");
                }
            }
            None => o.push_str("  no paper gains: pass --gains and --x0\n"),
        }
        o
    }
}

/// `systems`.
pub fn systems_cmd() -> Result<()> {
    for n in systems::NAMES {
        if let Some(t) = systems::visit(n, ListV) {
            println!("{t}");
        }
    }
    Ok(())
}
