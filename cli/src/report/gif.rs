//! An animated GIF of the mechanism (plotters' GIF backend), for slides and the README: the
//! first [`GIF_SECONDS`] of the run in real time at [`GIF_FPS`] frames per second, each frame
//! the last recorded state at or before its time (never an interpolated one).

use super::plot;
use anyhow::{anyhow, Result};
use controller::{EventKind, Run};
use dynamics_api::{Drawing, Point, PointKind, System};
use plotters::prelude::*;
use std::path::Path;

/// Seconds of the run the GIF shows (fewer if the run is shorter).
pub const GIF_SECONDS: f64 = 10.0;
/// Frames per second (real time).
pub const GIF_FPS: u32 = 20;
const SIZE: u32 = 420;
/// The view of spatial drawings: turned about the upward axis, then tilted (rad), as the
/// HTML report's initial view.
const YAW: f64 = 0.6;
const PITCH: f64 = 0.35;

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn unit(a: [f64; 3]) -> [f64; 3] {
    let n = dot(a, a).sqrt();
    [a[0] / n, a[1] / n, a[2] / n]
}

/// Screen axes `(right, up)` of the orthographic view of a drawing.
pub fn view(d: &Drawing) -> ([f64; 3], [f64; 3]) {
    let up = unit(d.up);
    if d.dim == 2 {
        return ([up[1], -up[0], 0.0], up);
    }
    let a = if up[0].abs() < 0.9 {
        [1.0, 0.0, 0.0]
    } else {
        [0.0, 1.0, 0.0]
    };
    let k = dot(a, up);
    let h1 = unit([a[0] - k * up[0], a[1] - k * up[1], a[2] - k * up[2]]);
    let h2 = [
        up[1] * h1[2] - up[2] * h1[1],
        up[2] * h1[0] - up[0] * h1[2],
        up[0] * h1[1] - up[1] * h1[0],
    ];
    let (c, s) = (YAW.cos(), YAW.sin());
    let r: [f64; 3] = std::array::from_fn(|i| c * h1[i] + s * h2[i]);
    let f: [f64; 3] = std::array::from_fn(|i| -s * h1[i] + c * h2[i]);
    let (cp, sp) = (PITCH.cos(), PITCH.sin());
    (r, std::array::from_fn(|i| sp * f[i] + cp * up[i]))
}

/// Writes the GIF; returns the number of frames. An error if the system has no drawing.
pub fn write_gif<const N: usize, S: System<N>>(path: &Path, s: &S, run: &Run<N>) -> Result<usize> {
    let d = s.drawing().ok_or_else(|| {
        anyhow!(
            "{} has no drawing (its mass matrix is given as blocks and it has no [drawing] table), so there is no GIF",
            s.info().name
        )
    })?;
    let (t0, t1) = match (run.samples.first(), run.samples.last()) {
        (Some(a), Some(b)) => (a.t, b.t.min(a.t + GIF_SECONDS)),
        _ => return Err(anyhow!("the run has no samples")),
    };
    let mut pts = vec![Point::origin(); d.points.len()];
    let (r, u) = view(d);
    // Fixed extent over the shown part of the run.
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for smp in run.samples.iter().take_while(|x| x.t <= t1) {
        s.points_into(&smp.x.q1, smp.x.q2, &mut pts);
        for p in &pts {
            let v = [p.x, p.y, p.z];
            let xy = [dot(v, r), dot(v, u)];
            for k in 0..2 {
                lo[k] = lo[k].min(xy[k]);
                hi[k] = hi[k].max(xy[k]);
            }
        }
    }
    let span = (hi[0] - lo[0]).max(hi[1] - lo[1]).max(1e-9);
    let k = 0.86 * SIZE as f64 / span;
    let c = [(lo[0] + hi[0]) / 2.0, (lo[1] + hi[1]) / 2.0];
    let half = SIZE as f64 / 2.0;
    let to_px = |p: &Point| -> (i32, i32) {
        let v = [p.x, p.y, p.z];
        (
            (half + k * (dot(v, r) - c[0])).round() as i32,
            (half - k * (dot(v, u) - c[1])).round() as i32,
        )
    };
    plot::font();
    safe_io::write_via_path(path, |tmp| draw_frames(tmp, path, s, run, &to_px, (t0, t1)))?
}

/// Draws the frames of `[t0, t1]` into the GIF at `tmp` (`path` is for messages).
fn draw_frames<const N: usize, S: System<N>>(
    tmp: &Path,
    path: &Path,
    s: &S,
    run: &Run<N>,
    to_px: &dyn Fn(&Point) -> (i32, i32),
    (t0, t1): (f64, f64),
) -> Result<usize> {
    let d = s.drawing().ok_or_else(|| anyhow!("no drawing"))?;
    let n = run.samples.len();
    let mut pts = vec![Point::origin(); d.points.len()];
    let root = BitMapBackend::gif(tmp, (SIZE, SIZE), 1000 / GIF_FPS)
        .map_err(|e| anyhow!("{}: {e}", path.display()))?
        .into_drawing_area();
    let frames = ((t1 - t0) * GIF_FPS as f64).floor() as usize + 1;
    let mut i = 0;
    let err = |e: DrawingAreaErrorKind<_>| anyhow!("{}: {e}", path.display());
    for f in 0..frames {
        let t = t0 + f as f64 / GIF_FPS as f64;
        while i + 1 < n && run.samples[i + 1].t <= t {
            i += 1;
        }
        let smp = &run.samples[i];
        s.points_into(&smp.x.q1, smp.x.q2, &mut pts);
        root.fill(&WHITE).map_err(err)?;
        let px: Vec<(i32, i32)> = pts.iter().map(to_px).collect();
        for [a, b] in d.segments {
            root.draw(&PathElement::new(
                vec![px[*a], px[*b]],
                RGBColor(43, 53, 64).stroke_width(5),
            ))
            .map_err(err)?;
        }
        for (p, info) in px.iter().zip(d.points) {
            let (rad, fill) = match info.kind {
                PointKind::Mass => (8, RGBColor(31, 111, 197)),
                PointKind::Joint => (5, WHITE),
                PointKind::Base => (7, RGBColor(92, 103, 115)),
                PointKind::Marker => (3, WHITE),
            };
            root.draw(&Circle::new(*p, rad, fill.filled()))
                .map_err(err)?;
            root.draw(&Circle::new(*p, rad, RGBColor(43, 53, 64).stroke_width(2)))
                .map_err(err)?;
        }
        // Brakings of the last 0.15 s: a ring on each joint they stopped.
        for e in run
            .events
            .iter()
            .filter(|e| e.kind == EventKind::Braking && e.t <= t && t - e.t < 0.15)
        {
            for j in 0..N {
                if e.before.q1dot[j] == e.after.q1dot[j] {
                    continue;
                }
                if let Some(at) = d.joints[j] {
                    root.draw(&Circle::new(
                        px[at],
                        14,
                        RGBColor(224, 102, 27).stroke_width(4),
                    ))
                    .map_err(err)?;
                }
            }
        }
        root.draw(&Text::new(
            format!("{}  t = {:.2} s", s.info().name, smp.t),
            (10, 10),
            ("sans-serif", 16).into_font().color(&BLACK),
        ))
        .map_err(err)?;
        root.present().map_err(err)?;
    }
    Ok(frames)
}
