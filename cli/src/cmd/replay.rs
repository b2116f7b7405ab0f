//! `replay SYSTEM LOG.csv [options]`: a rig's log (crate::riglog) fed to a fresh controller
//! built from the same options as the run, and where its commands differ from the logged ones.
//!
//! The controller is the one `simulate` builds for the same words (`setup`, then
//! `controller::Controller::new` on the system with the run's rig); it is reset at the first
//! row's time and reading, then updated once per row with the row's time and angles (and
//! velocities, when logged). A sample differs when a torque differs by more than
//! `--tolerance` (by default any difference: a replay of a simulated log is exact), or when the
//! logged mode or brake flag is not the replayed one.

use crate::options::SimArgs;
use crate::report::html::escape;
use crate::report::plot::{self, Line, Panel, COLORS};
use crate::riglog::{self, mode_name, Limits, Log};
use crate::setup::setup;
use anyhow::{bail, Context, Result};
use controller::realtime::Model;
use controller::{ControlMode, Controller, Reading};
use dynamics_api::{System, Vector, Visitor};
use serde_json::{json, Value};
use std::path::PathBuf;

/// `replay`: the options of the run (the same words as `simulate`'s), the log, the outputs.
#[derive(clap::Args, Clone, Debug)]
pub struct Args {
    #[command(flatten)]
    pub sim: SimArgs,
    /// The rig's log: CSV with `t`, the angles read `q1_1.. q2`, the torques commanded
    /// `u_1..`, optionally `mode`, `brake` and the velocities (docs/guide/deploy.md).
    pub log: PathBuf,
    /// Write a self-contained HTML page drawing the logged and the replayed commands.
    #[arg(long)]
    pub html: Option<PathBuf>,
    /// Largest torque difference that still counts as the same command (0: bit for bit).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub tolerance: f64,
    /// Exit non-zero (after writing every output) when a command differs from the log.
    #[arg(long)]
    pub require_match: bool,
}

/// Most mode changes listed per side in the report (all are counted).
const MAX_LISTED: usize = 1000;

/// What the replayed controller commanded at every row.
pub struct Replayed {
    /// Torques, `n` per row.
    pub u: Vec<f64>,
    /// Modes.
    pub mode: Vec<ControlMode>,
    /// Brake asked for or held.
    pub brake: Vec<bool>,
    /// The fault it latched, if any.
    pub fault: Option<String>,
}

/// Feeds the rows of `log` to `ctl`: a reset at the first row, then one update per row.
pub fn feed<const N: usize, S: System<N>>(ctl: &mut Controller<'_, N, S>, log: &Log) -> Replayed {
    let rows = log.len();
    let mut out = Replayed {
        u: Vec::with_capacity(rows * N),
        mode: Vec::with_capacity(rows),
        brake: Vec::with_capacity(rows),
        fault: None,
    };
    let reading = |k: usize| {
        let q = log.q(k);
        Reading {
            q1: Vector::<N>::from_fn(|j, _| q[j]),
            q2: q[N],
            qdot: log
                .qdot(k)
                .map(|v| (Vector::<N>::from_fn(|j, _| v[j]), v[N])),
        }
    };
    ctl.reset(log.t[0], &reading(0));
    for k in 0..rows {
        let c = ctl.update(log.t[k], &reading(k));
        out.u.extend(c.u.iter());
        out.mode.push(c.mode);
        out.brake.push(c.brake || c.impulse);
    }
    out.fault = ctl.fault().map(|f| f.to_string());
    out
}

/// A sample's place in the log.
fn place(log: &Log, k: usize) -> serde_json::Map<String, Value> {
    let mut m = serde_json::Map::new();
    m.insert("sample".into(), json!(k));
    m.insert("line".into(), json!(log.line(k)));
    m.insert("t".into(), json!(log.t[k]));
    m
}

/// The mode changes of a sequence: `(sample, from, to)`.
fn changes(modes: &[ControlMode]) -> Vec<(usize, ControlMode, ControlMode)> {
    modes
        .windows(2)
        .enumerate()
        .filter(|(_, w)| w[0] != w[1])
        .map(|(k, w)| (k + 1, w[0], w[1]))
        .collect()
}

/// The comparison of a replay with its log, as the report's JSON object.
pub fn compare(log: &Log, r: &Replayed, tolerance: f64) -> Value {
    let n = log.n;
    let (_, u_names, _) = riglog::column_names(n);
    let same = |a: f64, b: f64| (a - b).abs() <= tolerance;
    let mut first: Option<Value> = None;
    let mut largest: Option<(usize, usize, f64)> = None;
    let mut differing = 0usize;
    for k in 0..log.len() {
        let (lu, ru) = (log.u(k), &r.u[k * n..(k + 1) * n]);
        let mut what: Option<(String, Value, Value)> = None;
        for j in 0..n {
            let d = (ru[j] - lu[j]).abs();
            if !same(ru[j], lu[j]) {
                what.get_or_insert((u_names[j].clone(), json!(lu[j]), json!(ru[j])));
            }
            // NaN is the largest difference of all.
            if d != 0.0 && largest.is_none_or(|(_, _, m)| !m.is_nan() && (d.is_nan() || d > m)) {
                largest = Some((k, j, d));
            }
        }
        if let Some(m) = log.mode.as_ref().filter(|m| m[k] != r.mode[k]) {
            what.get_or_insert((
                "mode".into(),
                json!(mode_name(m[k])),
                json!(mode_name(r.mode[k])),
            ));
        }
        if let Some(b) = log.brake.as_ref().filter(|b| b[k] != r.brake[k]) {
            what.get_or_insert((
                "brake".into(),
                json!(u8::from(b[k])),
                json!(u8::from(r.brake[k])),
            ));
        }
        if let Some((col, logged, replayed)) = what {
            differing += 1;
            if first.is_none() {
                let mut m = place(log, k);
                m.insert("column".into(), json!(col));
                m.insert("logged".into(), logged);
                m.insert("replayed".into(), replayed);
                first = Some(Value::Object(m));
            }
        }
    }
    let largest = largest.map(|(k, j, d)| {
        let mut m = place(log, k);
        m.insert("column".into(), json!(u_names[j]));
        m.insert("logged".into(), json!(log.u(k)[j]));
        m.insert("replayed".into(), json!(r.u[k * n + j]));
        m.insert(
            "difference".into(),
            if d.is_finite() {
                json!(d)
            } else {
                json!("not finite")
            },
        );
        Value::Object(m)
    });
    let listed = |c: Vec<(usize, ControlMode, ControlMode)>| {
        json!({
            "count": c.len(),
            "changes": c.iter().take(MAX_LISTED).map(|&(k, a, b)| {
                let mut m = place(log, k);
                m.insert("from".into(), json!(mode_name(a)));
                m.insert("to".into(), json!(mode_name(b)));
                Value::Object(m)
            }).collect::<Vec<_>>(),
        })
    };
    json!({
        "log": log.path.display().to_string(),
        "rows": log.len(),
        "t_first": log.t[0],
        "t_last": log.t[log.len() - 1],
        "tolerance": tolerance,
        "matches": differing == 0,
        "differing_samples": differing,
        "first_difference": first,
        "largest_difference": largest,
        "mode_changes": {
            "logged": log.mode.as_ref().map(|m| listed(changes(m))),
            "replayed": listed(changes(&r.mode)),
        },
        "fault": r.fault,
    })
}

/// The report as text.
fn text(js: &Value) -> String {
    let mut o = format!(
        "replayed {} samples of {} (t = {} .. {} s)\n",
        js["rows"],
        js["log"].as_str().unwrap_or(""),
        js["t_first"],
        js["t_last"]
    );
    let at = |v: &Value| {
        format!(
            "sample {} (line {}, t = {} s)",
            v["sample"], v["line"], v["t"]
        )
    };
    match &js["first_difference"] {
        Value::Null => {
            o += &format!(
                "every command matches the log ({})\n",
                if js["tolerance"].as_f64() == Some(0.0) {
                    "bit for bit".to_string()
                } else {
                    format!("within {}", js["tolerance"])
                }
            )
        }
        f => {
            o += &format!(
                "{} samples differ; the first at {}: {} logged {}, replayed {}\n",
                js["differing_samples"],
                at(f),
                f["column"].as_str().unwrap_or(""),
                f["logged"],
                f["replayed"]
            );
        }
    }
    if let l @ Value::Object(_) = &js["largest_difference"] {
        o += &format!(
            "largest torque difference {} at {}: {} logged {}, replayed {}\n",
            l["difference"],
            at(l),
            l["column"].as_str().unwrap_or(""),
            l["logged"],
            l["replayed"]
        );
    }
    for side in ["logged", "replayed"] {
        let m = &js["mode_changes"][side];
        if m.is_null() {
            o += "logged mode changes: the log has no mode column\n";
            continue;
        }
        o += &format!("{side} mode changes: {}", m["count"]);
        let list: Vec<String> = m["changes"]
            .as_array()
            .map(|a| {
                a.iter()
                    .take(12)
                    .map(|c| {
                        format!(
                            "{} -> {} at {} s",
                            c["from"].as_str().unwrap_or(""),
                            c["to"].as_str().unwrap_or(""),
                            c["t"]
                        )
                    })
                    .collect()
            })
            .unwrap_or_default();
        if !list.is_empty() {
            o += &format!(
                " ({}{})",
                list.join(", "),
                if m["count"].as_u64().unwrap_or(0) > 12 {
                    ", ..."
                } else {
                    ""
                }
            );
        }
        o.push('\n');
    }
    if let Some(f) = js["fault"].as_str() {
        o += &format!("the replayed controller faulted: {f}\n");
    }
    o
}

/// The HTML page: the summary, then the torques, their difference, the modes and the angles,
/// logged against replayed (the report's figures, inlined as SVG).
fn page(name: &str, log: &Log, r: &Replayed, js: &Value) -> Result<String> {
    let n = log.n;
    let (q_names, u_names, _) = riglog::column_names(n);
    let line = |pts: Vec<(f64, f64)>, c: usize, dashed: bool, label: &str| Line {
        points: plot::thin(&pts, 3000),
        color: COLORS[c % COLORS.len()],
        dashed,
        label: Some(label.to_string()),
    };
    let rows = 0..log.len();
    let mut panels = Vec::new();
    for (j, name) in u_names.iter().enumerate() {
        panels.push(Panel {
            title: format!("torque {name}"),
            x: "t (s)".into(),
            y: "u (N m or N)".into(),
            lines: vec![
                line(
                    rows.clone().map(|k| (log.t[k], log.u(k)[j])).collect(),
                    0,
                    false,
                    "logged",
                ),
                line(
                    rows.clone().map(|k| (log.t[k], r.u[k * n + j])).collect(),
                    1,
                    true,
                    "replayed",
                ),
            ],
            log_y: false,
        });
    }
    let diff: Vec<(f64, f64)> = rows
        .clone()
        .map(|k| {
            let d = (0..n)
                .map(|j| (r.u[k * n + j] - log.u(k)[j]).abs())
                .fold(0.0, f64::max);
            (log.t[k], d)
        })
        .collect();
    panels.push(Panel {
        title: "largest |replayed - logged| torque".into(),
        x: "t (s)".into(),
        y: "|du| (log scale; none drawn: no difference)".into(),
        lines: vec![line(diff, 1, false, "|du|")],
        log_y: true,
    });
    let code = |m: ControlMode| m.code() as f64;
    let mut modes = vec![line(
        rows.clone().map(|k| (log.t[k], code(r.mode[k]))).collect(),
        1,
        true,
        "replayed",
    )];
    if let Some(m) = &log.mode {
        modes.insert(
            0,
            line(
                rows.clone().map(|k| (log.t[k], code(m[k]))).collect(),
                0,
                false,
                "logged",
            ),
        );
    }
    panels.push(Panel {
        title: "mode (0 swing, 1 excite, 2 braking, 3 caught, 4 fault)".into(),
        x: "t (s)".into(),
        y: "mode".into(),
        lines: modes,
        log_y: false,
    });
    panels.push(Panel {
        title: "angles read".into(),
        x: "t (s)".into(),
        y: "q (rad or m)".into(),
        lines: (0..=n)
            .map(|j| {
                line(
                    rows.clone().map(|k| (log.t[k], log.q(k)[j])).collect(),
                    j,
                    false,
                    &q_names[j],
                )
            })
            .collect(),
        log_y: false,
    });
    let svg = plot::svg(
        &format!("{name}: replay of {}", log.path.display()),
        2,
        &panels,
    )?;
    let summary = text(js);
    Ok(format!(
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>{title}</title>\n<style>body{{font-family:sans-serif;margin:2em}}pre{{background:#f4f4f4;padding:1em}}svg{{max-width:100%;height:auto}}</style>\n</head>\n<body>\n<h1>{title}</h1>\n<pre>{summary}</pre>\n{svg}\n</body>\n</html>\n",
        title = escape(&format!("{name}: replay of {}", log.path.display())),
        summary = escape(&summary),
    ))
}

struct ReplayV(Args);

impl Visitor for ReplayV {
    type Output = Result<bool>;
    fn visit<const N: usize, S: System<N> + Clone + Send + Sync + 'static>(
        self,
        s: &S,
    ) -> Result<bool> {
        let a = self.0;
        if a.sim.out.is_some() {
            bail!("--out: replay writes no run folder (--html writes its page, --json prints its report)");
        }
        if !(a.tolerance >= 0.0 && a.tolerance.is_finite()) {
            bail!("--tolerance {}: must be a finite number >= 0", a.tolerance);
        }
        if let Some(p) = &a.html {
            crate::ranges::out_file("--html", p)?;
            if crate::ranges::same_file(p, &a.log) {
                bail!(
                    "--html {}: is the log itself; refusing to write over an input",
                    p.display()
                );
            }
        }
        let st = setup(s, &a.sim)?;
        if st.cfg.rate.is_none() {
            bail!("replay needs the run's sampled controller: pass the --rig (or --rate) the log was written with");
        }
        let log = riglog::read(&a.log, N, Limits::default())?;
        let mut ctl = Controller::new(Model::Borrowed(s), &st.cfg, st.cfg.rig)
            .context("the controller of these options")?;
        let replayed = feed(&mut ctl, &log);
        let mut js = compare(&log, &replayed, a.tolerance);
        js["system"] = json!(s.info().name);
        if a.sim.json {
            println!("{js}");
        } else {
            print!("{}", text(&js));
        }
        if let Some(p) = &a.html {
            let html = page(s.info().name, &log, &replayed, &js)?;
            safe_io::write(p, html.as_bytes())?;
            if !a.sim.json {
                println!("wrote {} ({:.2} MB)", p.display(), html.len() as f64 / 1e6);
            }
        }
        Ok(js["matches"].as_bool().unwrap_or(false))
    }
}

/// `replay SYSTEM LOG.csv ...`.
pub fn run(a: Args) -> Result<()> {
    let name = a.sim.system.clone();
    let require = a.require_match;
    let matches = super::visit(&name, ReplayV(a))??;
    if require && !matches {
        bail!("the replayed commands differ from the log (--require-match)");
    }
    Ok(())
}
