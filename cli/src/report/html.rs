//! The self-contained HTML report of a run: the mechanism animated from the generated
//! drawing, plots at the same time cursor, the summary and the Theorem 2 report as tables.
//!
//! One file: the CSS and the player (`html/report.css`, `html/report.js`) are inlined, and the
//! run is a JSON object in a `<script type="application/json">` element, its frame columns as
//! base64 little-endian arrays (`t` f64; states, `E - Edes`, `V`, torques f32; modes u8;
//! the turns added to `q2` for its plot i8, see [`passive_plotted`]; drawing points i16 times
//! `scale` metres). Nothing is fetched.
//!
//! Frames: about [`TARGET_FRAMES`] samples of the run, chosen evenly in a mix of distance
//! travelled by the drawing's points (80 %) and time (20 %), plus the samples just before
//! and after every event, so every event is at its exact time with its exact states.

use crate::setup::Setup;
use anyhow::Result;
use base64::Engine as _;
use controller::conditions::{self, Report};
use controller::{EventKind, Mode, Run};
use dynamics_api::{Point, PointKind, System};
use serde_json::{json, Value};
use std::fmt::Write as _;
use std::path::Path;

const CSS: &str = include_str!("html/report.css");
const JS: &str = include_str!("html/report.js");

/// Frames aimed at (the event samples come on top).
pub const TARGET_FRAMES: usize = 10_000;

/// Modes in the order of their codes in the frame data.
pub const MODES: [&str; 3] = ["swing-up", "braking", "caught"];

fn mode_code(m: Mode) -> u8 {
    match m {
        Mode::Swing => 0,
        Mode::Braking => 1,
        Mode::Caught => 2,
    }
}

/// The drawing's points at every sample (empty without a drawing).
pub fn sample_points<const N: usize, S: System<N>>(s: &S, run: &Run<N>) -> Vec<Vec<Point>> {
    let Some(d) = s.drawing() else {
        return Vec::new();
    };
    run.samples
        .iter()
        .map(|smp| {
            let mut p = vec![Point::origin(); d.points.len()];
            s.points_into(&smp.x.q1, smp.x.q2, &mut p);
            p
        })
        .collect()
}

/// Indices of the samples kept as frames (see the module docs), in order.
pub fn select_frames<const N: usize>(run: &Run<N>, points: &[Vec<Point>]) -> Vec<usize> {
    let n = run.samples.len();
    if n <= 2 {
        return (0..n).collect();
    }
    // Samples at an event's time (to the simulator's simultaneity window, 1e-12 max(1, |t|)).
    let mut event_t: Vec<f64> = run.events.iter().map(|e| e.t).collect();
    event_t.sort_by(f64::total_cmp);
    let near_event = |t: f64| {
        let k = event_t.partition_point(|&e| e < t);
        [k.wrapping_sub(1), k]
            .iter()
            .filter_map(|&j| event_t.get(j))
            .any(|&e| (e - t).abs() <= 1e-12 * e.abs().max(1.0))
    };
    let span = (run.samples[n - 1].t - run.samples[0].t).max(f64::MIN_POSITIVE);
    let step: Vec<f64> = (1..n)
        .map(|i| {
            points.get(i).zip(points.get(i - 1)).map_or(0.0, |(a, b)| {
                a.iter()
                    .zip(b)
                    .map(|(p, q)| (p - q).norm())
                    .fold(0.0, f64::max)
            })
        })
        .collect();
    let path: f64 = step.iter().sum();
    let (wd, wt) = if path > 0.0 { (0.8, 0.2) } else { (0.0, 1.0) };
    let mut keep = vec![0];
    let mut acc = 0.0;
    let per_frame = 1.0 / TARGET_FRAMES as f64;
    for i in 1..n {
        let dt = run.samples[i].t - run.samples[i - 1].t;
        acc += wt * dt / span
            + if path > 0.0 {
                wd * step[i - 1] / path
            } else {
                0.0
            };
        let at_event = near_event(run.samples[i].t);
        if at_event || acc >= per_frame || i == n - 1 {
            keep.push(i);
            if !at_event {
                acc = 0.0;
            }
        }
    }
    keep
}

fn b64(bytes: &[u8]) -> String {
    base64::engine::general_purpose::STANDARD.encode(bytes)
}

fn f32s(v: impl Iterator<Item = f64>) -> String {
    b64(&v
        .flat_map(|x| (x as f32).to_le_bytes())
        .collect::<Vec<u8>>())
}

/// `x` rounded to 4 significant digits, so that the JSON stays short.
fn short(x: f64) -> f64 {
    if x.is_finite() {
        format!("{x:.3e}").parse().unwrap_or(x)
    } else {
        0.0
    }
}

/// `s` as HTML text.
pub fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
        .replace('\'', "&#39;")
}

fn kind_name(k: PointKind) -> &'static str {
    match k {
        PointKind::Base => "base",
        PointKind::Joint => "joint",
        PointKind::Mass => "mass",
        PointKind::Marker => "marker",
    }
}

/// The passive angle as the plot shows it, from the samples' `q2` (which the resets (20)
/// keep in `[-3pi/2, pi/2]` whatever the upright): while swinging in `[up - 2pi, up)`, cut at
/// the upright `up` so that the hanging position is in the middle and a swing never jumps;
/// once caught within pi of the upright, on the side the swing came from, so that the switch
/// does not jump either. `caught[k]` says whether sample `k` is in the caught mode.
pub fn passive_plotted(q2: &[f64], caught: &[bool], up: f64) -> Vec<f64> {
    let tau = std::f64::consts::TAU;
    let mut out: Vec<f64> = Vec::with_capacity(q2.len());
    let mut offset = 0.0;
    for (k, (&q, &c)) in q2.iter().zip(caught).enumerate() {
        let y = if c {
            if k == 0 || !caught[k - 1] {
                offset = match out.last() {
                    Some(&p) if p < up - std::f64::consts::PI => -tau,
                    _ => 0.0,
                };
            }
            up + controller::wrap_angle(q - up) + offset
        } else {
            up - tau + (q - up).rem_euclid(tau)
        };
        out.push(y);
    }
    out
}

/// The embedded data: meta, frames and events.
pub fn data<const N: usize, S: System<N>>(s: &S, st: &Setup<N>, run: &Run<N>) -> Value {
    let info = s.info();
    let points = sample_points(s, run);
    let frames = select_frames(run, &points);
    let smp = |i: &usize| &run.samples[*i];
    let t: Vec<u8> = frames.iter().flat_map(|i| smp(i).t.to_le_bytes()).collect();
    let x: Vec<String> = (0..2 * (N + 1))
        .map(|k| f32s(frames.iter().map(|i| smp(i).x.to_vec()[k])))
        .collect();
    let u: Vec<String> = (0..N)
        .map(|k| f32s(frames.iter().map(|i| smp(i).u[k])))
        .collect();
    let e_des = st.ls.e_des;
    let up = st.upright.q2;
    let q2: Vec<f64> = frames.iter().map(|i| smp(i).x.q2).collect();
    let caught: Vec<bool> = frames.iter().map(|i| smp(i).mode == Mode::Caught).collect();
    // The plotted passive angle as whole turns added to the state's (one byte a frame).
    let q2_turns: Vec<u8> = passive_plotted(&q2, &caught, up)
        .iter()
        .zip(&q2)
        .map(|(y, q)| (((y - q) / std::f64::consts::TAU).round() as i8).to_le_bytes()[0])
        .collect();
    let mut meta = json!({
        "system": info.name,
        "coords": info.active.iter().chain([&info.passive]).collect::<Vec<_>>(),
        "passive": info.passive,
        "upright": st.upright.q1.iter().copied().chain([up]).collect::<Vec<f64>>(),
        "e_des": e_des,
        "level": st.cfg.level,
        "modes": MODES,
        "frames": {
            "count": frames.len(),
            "t": b64(&t),
            "x": x,
            "q2_turns": b64(&q2_turns),
            "dE": f32s(frames.iter().map(|i| smp(i).energy - e_des)),
            "V": f32s(frames.iter().map(|i| smp(i).v)),
            "u": u,
            "mode": b64(&frames.iter().map(|i| mode_code(smp(i).mode)).collect::<Vec<u8>>()),
        },
        "drawing": Value::Null,
    });
    if let Some(d) = s.drawing() {
        let kept: Vec<&Vec<Point>> = frames.iter().map(|&i| &points[i]).collect();
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        let mut amax: f64 = 0.0;
        for p in kept.iter().flat_map(|v| v.iter()) {
            for k in 0..3 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
                amax = amax.max(p[k].abs());
            }
        }
        let scale = if amax > 0.0 { amax / 32767.0 } else { 1.0 };
        let pts: Vec<u8> = kept
            .iter()
            .flat_map(|v| v.iter())
            .flat_map(|p| (0..d.dim).map(move |k| p[k]))
            .flat_map(|x| ((x / scale).round().clamp(-32767.0, 32767.0) as i16).to_le_bytes())
            .collect();
        meta["frames"]["points"] = json!(b64(&pts));
        meta["drawing"] = json!({
            "dim": d.dim,
            "points": d.points.iter().map(|p| json!({"name": p.name, "kind": kind_name(p.kind)})).collect::<Vec<_>>(),
            "segments": d.segments,
            "joints": d.joints,
            "up": d.up,
            "origin": d.origin,
            "scale": scale,
            "min": lo,
            "max": hi,
        });
    }
    let ev = &run.events;
    let joints: Vec<Vec<usize>> = ev
        .iter()
        .map(|e| match e.kind {
            EventKind::Braking => (0..N)
                .filter(|&i| e.before.q1dot[i] != e.after.q1dot[i])
                .collect(),
            EventKind::BrakeEngage => (0..N).filter(|&i| e.before.q1dot[i] != 0.0).collect(),
            _ => Vec::new(),
        })
        .collect();
    meta["events"] = json!({
        "t": ev.iter().map(|e| e.t).collect::<Vec<_>>(),
        "kind": ev.iter().map(|e| e.kind.name()).collect::<Vec<_>>(),
        "brake": ev.iter().map(|e| u8::from(matches!(e.kind, EventKind::Braking | EventKind::BrakeEngage))).collect::<Vec<_>>(),
        "joints": joints,
        "dE": ev.iter().map(|e| short(e.e_after - e.e_before)).collect::<Vec<_>>(),
        "dV": ev.iter().map(|e| short(e.v_after - e.v_before)).collect::<Vec<_>>(),
    });
    meta
}

fn value_text(v: &Value) -> String {
    match v {
        Value::Null => "none".into(),
        Value::Number(n) => match n.as_f64() {
            Some(x) if n.is_f64() => short_sig(x),
            _ => n.to_string(),
        },
        Value::String(s) => s.clone(),
        Value::Bool(b) => if *b { "yes" } else { "no" }.into(),
        // A list of lists (the closed-loop poles' [re, im]) keeps its inner grouping.
        Value::Array(a) => a
            .iter()
            .map(|x| match x {
                Value::Array(_) => format!("({})", value_text(x)),
                _ => value_text(x),
            })
            .collect::<Vec<_>>()
            .join(", "),
        // Key: value pairs (the summary table shows objects as tables of their own).
        Value::Object(m) => m
            .iter()
            .map(|(k, x)| format!("{k}: {}", value_text(x)))
            .collect::<Vec<_>>()
            .join("; "),
    }
}

/// Six significant digits.
fn short_sig(x: f64) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    let e = x.abs().log10().floor();
    if (-3.0..6.0).contains(&e) {
        let decimals = (5.0 - e).max(0.0) as usize;
        let s = format!("{x:.decimals$}");
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        }
    } else {
        format!("{x:.5e}")
    }
}

fn yes(b: bool) -> &'static str {
    if b {
        "<span class=\"yes\">holds</span>"
    } else {
        "<span class=\"no\">fails</span>"
    }
}

fn fmt_q(q: &[f64]) -> String {
    let v: Vec<String> = q.iter().map(|x| format!("{x:.4}")).collect();
    format!("({})", v.join(", "))
}

/// The Theorem 2 report as table rows.
fn theorem_table(r: &Report) -> String {
    let i = &r.i;
    let mut rows = vec![(
        "grid".to_string(),
        format!(
            "{} points per axis ({} points), q1 in [-pi, pi]^N, q2 in [-3pi/2, pi/2]",
            i.points_per_axis, i.points
        ),
        String::new(),
    )];
    rows.push((
        "(i) pointwise, at E = F(q)".into(),
        format!(
            "min eigenvalue of Kd + Ke (F(q) - Edes) B^-1 = {:.6} at q = {}",
            i.pointwise_min,
            fmt_q(&i.pointwise_at)
        ),
        yes(i.pointwise_holds()).into(),
    ));
    // A sufficient condition: not meeting it is not a failure of (i), so no red here.
    rows.push((
        conditions::BOUND_NAME.into(),
        format!(
            "lambda_min(Kd)/Ke = {:.6} vs (Edes - min F) max lambda_max(B^-1) = {:.6}",
            i.bound_lhs, i.bound_rhs
        ),
        format!(
            "<span class=\"{}\">{}</span>",
            if i.bound_holds() { "yes" } else { "muted" },
            escape(i.bound_verdict())
        ),
    ));
    if let Some((m, t)) = r.trajectory {
        rows.push((
            "(i) along the run".into(),
            format!("min eigenvalue {m:.6} at t = {t:.4} s"),
            yes(m > 0.0).into(),
        ));
    }
    let ii = &r.ii;
    let mut sols: Vec<String> = ii
        .spurious
        .iter()
        .map(|e| {
            format!(
                "q1* = {}, q2* = {:.6}, E* = {:.6}, V* = {:.6}",
                fmt_q(&e.q1),
                e.q2,
                e.energy,
                e.v
            )
        })
        .collect();
    if sols.is_empty() {
        sols.push("none".into());
    }
    rows.push((
        "(ii) spurious solutions".into(),
        format!(
            "{} seeds: {}; {} on the level set",
            ii.seeds,
            sols.join("; "),
            ii.on_level_set.len()
        ),
        yes(ii.holds()).into(),
    ));
    rows.push((
        "(iii) V(0) < min V*".into(),
        format!("V(0) = {:.6} vs min V* = {:.6}", r.v0, r.v_spurious_min),
        yes(r.iii_holds()).into(),
    ));
    let mut o = String::from("<table><tr><th>condition</th><th>value</th><th></th></tr>");
    for (a, b, c) in rows {
        let _ = write!(
            o,
            "<tr><td>{}</td><td>{}</td><td>{c}</td></tr>",
            escape(&a),
            escape(&b)
        );
    }
    o.push_str("</table>");
    o
}

/// Lists of numbers longer than this are summarized, the whole list behind a toggle (the
/// longest state vector, of `chain-8`, has 16 entries and is shown whole).
pub const LONG_LIST: usize = 20;

/// A long list of numbers as its count, first and last, smallest and largest values, and
/// the whole list in a `<details>` element; `None` for anything else.
fn long_list(v: &Value) -> Option<String> {
    let a = v.as_array().filter(|a| a.len() > LONG_LIST)?;
    let x: Vec<f64> = a.iter().map(Value::as_f64).collect::<Option<_>>()?;
    let (lo, hi) = x
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &v| {
            (l.min(v), h.max(v))
        });
    Some(format!(
        "<span class=\"list-summary\">{} values: first {}, last {}; min {}, max {}</span>\
         <details><summary>all {}</summary><div class=\"list\">{}</div></details>",
        x.len(),
        short_sig(x[0]),
        short_sig(x[x.len() - 1]),
        short_sig(lo),
        short_sig(hi),
        x.len(),
        escape(&value_text(v))
    ))
}

/// One value of the summary as HTML: an object as a table of its own (the basin, the LQR
/// weights, the switching rule), a long list summarized, anything else as text.
fn summary_cell(v: &Value) -> String {
    match v {
        Value::Object(_) => summary_table(v, "nested"),
        _ => long_list(v).unwrap_or_else(|| escape(&value_text(v))),
    }
}

/// The summary's keys and values, a row each; `class` names the table's style.
fn summary_table(summary: &Value, class: &str) -> String {
    let mut o = format!("<table class=\"{class}\">");
    if let Value::Object(m) = summary {
        for (k, v) in m {
            let _ = write!(
                o,
                "<tr><th>{}</th><td>{}</td></tr>",
                escape(k),
                summary_cell(v)
            );
        }
    }
    o.push_str("</table>");
    o
}

/// The rig between the plant and the controller, and what it did to the run: a table, or a
/// note when the run read the exact state.
fn rig_section<const N: usize>(st: &Setup<N>, run: &Run<N>, summary: &Value) -> String {
    let Some(r) = st.cfg.rig.as_ref() else {
        return "<p class=\"muted\">No rig: the controller read the exact state (<code>--rig</code> puts one between the plant and the controller).</p>".into();
    };
    let mut rows: Vec<(String, String)> = Vec::new();
    rows.push((
        "rate".into(),
        format!(
            "{} Hz (a period of {} ms)",
            short_sig(r.rate),
            short_sig(1e3 / r.rate)
        ),
    ));
    let enc: Vec<String> = r.encoder[..N + 1]
        .iter()
        .map(|&c| match c {
            0 => "exact".to_string(),
            c => format!(
                "{c} counts ({} rad)",
                short_sig(2.0 * std::f64::consts::PI / f64::from(c))
            ),
        })
        .collect();
    rows.push(("encoders (q1.., q2)".into(), enc.join(", ")));
    rows.push((
        "delay".into(),
        format!(
            "{} sample(s), {} ms",
            r.delay,
            short_sig(1e3 * f64::from(r.delay) / r.rate)
        ),
    ));
    let velocity = match r.velocity {
        dynamics_api::rig::Velocity::Exact => "exact (a tachometer)".to_string(),
        dynamics_api::rig::Velocity::Difference { cutoff } => {
            format!("filtered difference, cut-off {} Hz", short_sig(cutoff))
        }
        dynamics_api::rig::Velocity::Observer { bandwidth } => {
            format!(
                "observer on the model, bandwidth {} Hz",
                short_sig(bandwidth)
            )
        }
    };
    rows.push(("velocity estimate".into(), velocity));
    rows.push((
        "angle noise".into(),
        format!("{} counts (seed {})", short_sig(r.noise), r.seed),
    ));
    rows.push(("motor lag".into(), format!("{} s", short_sig(r.motor_lag))));
    for j in 0..N {
        let (lo, hi) = r.travel[j];
        let (min, max) = run
            .samples
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), s| {
                (a.min(s.x.q1[j]), b.max(s.x.q1[j]))
            });
        let limit = if lo.is_finite() || hi.is_finite() {
            format!("[{}, {}]", short_sig(lo), short_sig(hi))
        } else {
            "none".into()
        };
        let seen = if min.is_finite() {
            format!("; the run's range [{}, {}]", short_sig(min), short_sig(max))
        } else {
            String::new()
        };
        rows.push((
            format!("travel of active joint {}", j + 1),
            format!("{limit}{seen}"),
        ));
    }
    let on = |b: bool| if b { "on" } else { "off" };
    rows.push(("excitation from rest".into(), on(r.excite).into()));
    rows.push(("rollout check in update".into(), on(r.rollout).into()));
    rows.push((
        "late sample".into(),
        format!("a fault past {} periods", short_sig(r.late)),
    ));
    let target = match summary.get("energy_target") {
        Some(e) => format!(
            "gain {}: Edes {} J at the start, {} J at the end, after {} measured swings",
            short_sig(r.adapt),
            value_text(&e["nominal"]),
            value_text(&e["final"]),
            value_text(&e["swings"])
        ),
        None => format!(
            "gain {} (no loop ran: the paper's fixed Edes)",
            short_sig(r.adapt)
        ),
    };
    rows.push(("energy target's loop".into(), target));
    let fault = match summary.get("fault") {
        Some(Value::String(f)) => f.clone(),
        _ => "none".into(),
    };
    rows.push(("fault".into(), fault));
    let mut o = String::from("<table class=\"summary\">");
    for (k, v) in rows {
        let _ = write!(o, "<tr><th>{}</th><td>{}</td></tr>", escape(&k), escape(&v));
    }
    o.push_str("</table>");
    if let Some(p) = summary.get("plant_parameters") {
        let _ = write!(
            o,
            "<p>The plant is not the model (<code>--mismatch</code>):</p>{}",
            summary_table(p, "nested")
        );
    }
    o
}

/// The whole page.
pub fn render<const N: usize, S: System<N>>(
    s: &S,
    st: &Setup<N>,
    run: &Run<N>,
    summary: &Value,
    theorem: Option<&Report>,
) -> String {
    let info = s.info();
    let data = data(s, st, run);
    // `</` cannot end the script element early once escaped; `\/` is the same JSON string.
    let json = data.to_string().replace("</", "<\\/");
    let frames = data["frames"]["count"].as_u64().unwrap_or(0);
    let (draw_note, no_drawing) = match s.drawing() {
        Some(d) => (
            format!(
                "Drawn from the generated <code>points</code> ({}, {} points); segments and joints from {}.",
                if d.dim == 2 { "planar" } else { "spatial, orthographic; drag to turn the view" },
                d.points.len(),
                escape(d.origin)
            ),
            String::new(),
        ),
        None => (
            "No drawing.".to_string(),
            format!(
                "<div id=\"nodrawing\">No drawing: the description of {} gives its mass matrix as blocks, which do not say where the masses are, and it has no [drawing] table. The plots and the state are shown.</div>",
                escape(info.name)
            ),
        ),
    };
    let brakings = run
        .events
        .iter()
        .filter(|e| e.kind == EventKind::Braking)
        .count();
    let t_end = run.samples.last().map_or(0.0, |s| s.t);
    let theorem_html = match theorem {
        Some(r) => theorem_table(r),
        None => "<p class=\"muted\">Not computed for this run.</p>".into(),
    };
    let mut o = String::with_capacity(json.len() + 40_000);
    let _ = write!(
        o,
        r#"<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<title>{name}: simulation report</title>
<style>
{CSS}</style>
</head>
<body>
<header>
<h1>{name}: {doc}</h1>
<p>{source}. Run of {t_end:.3} s, {nev} events ({brakings} brakings), {frames} frames; energy level Edes = {e_des:.6} J.</p>
</header>
<main>
<section>
<h2>Mechanism</h2>
<div id="stage"><canvas id="mechanism" width="536" height="536"></canvas>{no_drawing}</div>
<div id="controls">
<button id="play" type="button">Play</button>
<button id="prev" type="button" title="previous frame">&#9664;</button>
<button id="next" type="button" title="next frame">&#9654;</button>
<button id="next-brake" type="button">next braking</button>
<label>speed <select id="speed">
<option value="0.1">0.1x</option><option value="0.25">0.25x</option><option value="0.5">0.5x</option>
<option value="1" selected>1x (real time)</option><option value="2">2x</option><option value="5">5x</option>
<option value="10">10x</option><option value="30">30x</option><option value="100">100x</option>
<option value="300">300x</option><option value="1000">1000x</option>
</select></label>
<label>plots <select id="window">
<option value="all">whole run</option><option value="200">200 s</option><option value="20">20 s</option>
</select></label>
</div>
<input id="slider" type="range" min="0" max="10000" step="1" value="0" aria-label="time">
<div id="clock"></div>
<p class="muted">{draw_note} Brakings flash on the joints they stop.</p>
<div id="state"><table id="state-table"></table><p id="state-extra" class="muted"></p></div>
</section>
<section class="plots">
<h2>Plots (cursor at the animation's time)</h2>
<canvas id="plot-q2"></canvas>
<canvas id="plot-de"></canvas>
<canvas id="plot-v"></canvas>
<canvas id="plot-u"></canvas>
<canvas id="plot-mode"></canvas>
</section>
<section class="wide">
<h2>Summary</h2>
{summary}
</section>
<section class="wide">
<h2>Rig</h2>
{rig}
</section>
<section class="wide">
<h2>Theorem 2</h2>
{theorem_html}
</section>
</main>
<script type="application/json" id="data">{json}</script>
<script>
{JS}</script>
</body>
</html>
"#,
        name = escape(info.name),
        doc = escape(info.doc),
        source = escape(info.source),
        nev = run.events.len(),
        e_des = st.ls.e_des,
        summary = summary_table(summary, "summary"),
        rig = rig_section(st, run, summary),
    );
    o
}

/// Writes the report to `path` and returns its size in bytes.
pub fn write_html<const N: usize, S: System<N>>(
    path: &Path,
    s: &S,
    st: &Setup<N>,
    run: &Run<N>,
    summary: &Value,
    theorem: Option<&Report>,
) -> Result<usize> {
    let page = render(s, st, run, summary, theorem);
    safe_io::write(path, page.as_bytes())?;
    Ok(page.len())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn a_swing_about_the_hanging_position_is_plotted_without_a_jump() {
        // Upright at 0 (the double pendulum's): the resets keep q2 in [-3pi/2, pi/2], so a
        // swing to 100 degrees each side of hanging (-pi) wraps from -3pi/2 to pi/2 there.
        let up = 0.0;
        let q2: Vec<f64> = (0..200)
            .map(|k| {
                let a = -PI + 100f64.to_radians() * (k as f64 * 0.1).sin();
                if a < -1.5 * PI {
                    a + 2.0 * PI
                } else {
                    a
                }
            })
            .collect();
        assert!(
            q2.windows(2).any(|w| (w[1] - w[0]).abs() > PI),
            "the raw angle jumps"
        );
        let y = passive_plotted(&q2, &vec![false; q2.len()], up);
        assert!(y.windows(2).all(|w| (w[1] - w[0]).abs() < 0.2), "{y:?}");
        for (a, b) in y.iter().zip(&q2) {
            assert!((-2.0 * PI..0.0).contains(a));
            assert!(wrap_angle_diff(*a, *b) < 1e-12);
        }
    }

    fn wrap_angle_diff(a: f64, b: f64) -> f64 {
        controller::wrap_angle(a - b).abs()
    }

    #[test]
    fn the_catch_continues_the_swing_on_its_side_of_the_upright() {
        // Reaching the upright pi/2 from below 3pi/2 around (q2 near -3pi/2), then caught and
        // oscillating across it: no jump at the switch or after.
        let up = PI / 2.0;
        let mut q2 = vec![-1.5 * PI + 0.2, -1.5 * PI + 0.1];
        let mut caught = vec![false, false];
        for k in 0..50 {
            q2.push(up + 0.08 * (k as f64 * 0.3).cos());
            caught.push(true);
        }
        let y = passive_plotted(&q2, &caught, up);
        assert!(y.windows(2).all(|w| (w[1] - w[0]).abs() < 0.2), "{y:?}");
        assert!((y[0] - (-1.5 * PI + 0.2)).abs() < 1e-12);
        // Reached from the other side, the catch is shown about the upright itself.
        let y = passive_plotted(&[up - 0.2, up - 0.1, up + 0.05], &[false, false, true], up);
        assert!((y[2] - (up + 0.05)).abs() < 1e-12, "{y:?}");
    }

    #[test]
    fn long_lists_are_summarized_and_kept_behind_a_toggle() {
        let v = serde_json::json!((0..100).map(|k| k as f64 - 50.5).collect::<Vec<_>>());
        let cell = long_list(&v).expect("a long list");
        assert!(cell.contains("100 values: first -50.5, last 48.5; min -50.5, max 48.5"));
        assert!(cell.contains("<details><summary>all 100</summary>"));
        assert_eq!(cell.matches(", ").count(), 99 + 2);
        assert!(long_list(&serde_json::json!(vec![1.0; LONG_LIST])).is_none());
        assert!(long_list(&serde_json::json!(vec!["a"; 30])).is_none());
    }
}
