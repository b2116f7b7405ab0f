//! A sweep's figures and text summary, from its directory (`sweep.json`, `runs.csv`,
//! `summary.json`): region-of-attraction heat maps (2-D grids), success rate against one
//! axis, and the fraction of runs caught by time t per law (Remark 6).

use crate::report::plot::{self, Line, Panel, COLORS};
use anyhow::{anyhow, bail, Context, Result};
use plotters::prelude::*;
use serde_json::Value;
use std::fmt::Write as _;
use std::path::Path;
use sweep::maps::{self, Cell, HeatMap};
use sweep::store::Table;

fn read_json(p: &Path) -> Result<Value> {
    Ok(sweep::store::read_json(p)?)
}

/// The colour of a failure kind.
fn failure_color(kind: &str) -> RGBColor {
    match kind {
        "not-caught" => RGBColor(200, 200, 200),
        "zeno" => RGBColor(220, 30, 30),
        "blow-up" | "tolerance" | "too-many-steps" => RGBColor(40, 40, 40),
        _ => RGBColor(200, 0, 200),
    }
}

/// Time to catch from fast (dark blue) to slow (yellow).
fn time_color(t: f64, lo: f64, hi: f64) -> RGBColor {
    let u = if hi > lo {
        ((t - lo) / (hi - lo)).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let mix = |a: f64, b: f64| (a + (b - a) * u) as u8;
    RGBColor(mix(30.0, 250.0), mix(40.0, 220.0), mix(140.0, 30.0))
}

fn draw_map<DB: DrawingBackend>(
    area: DrawingArea<DB, plotters::coord::Shift>,
    m: &HeatMap,
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| anyhow!("{e}");
    area.fill(&WHITE).map_err(e)?;
    let (plot_area, legend) = area.split_horizontally(area.dim_in_pixel().0 as i32 - 170);
    let half = |v: &[f64]| {
        if v.len() > 1 {
            0.5 * (v[1] - v[0]).abs()
        } else {
            0.5
        }
    };
    let (hx, hy) = (half(&m.xs), half(&m.ys));
    let (x0, x1) = (m.xs[0] - hx, m.xs[m.xs.len() - 1] + hx);
    let (y0, y1) = (m.ys[0] - hy, m.ys[m.ys.len() - 1] + hy);
    let times: Vec<f64> = m
        .cells
        .iter()
        .flatten()
        .filter_map(|c| match c {
            Cell::Caught(t) => Some(*t),
            _ => None,
        })
        .collect();
    let lo = times.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = times.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let mut chart = ChartBuilder::on(&plot_area)
        .caption(
            format!("region of attraction: {}", m.law),
            ("sans-serif", 20),
        )
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(55)
        .build_cartesian_2d(x0.min(x1)..x0.max(x1), y0.min(y1)..y0.max(y1))
        .map_err(e)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc(&m.x_label)
        .y_desc(&m.y_label)
        .draw()
        .map_err(e)?;
    let mut rects = Vec::new();
    for (iy, row) in m.cells.iter().enumerate() {
        for (ix, c) in row.iter().enumerate() {
            let color = match c {
                Cell::Caught(t) => time_color(*t, lo, hi),
                Cell::Failed(k) => failure_color(k),
            };
            let (x, y) = (m.xs[ix], m.ys[iy]);
            rects.push(Rectangle::new(
                [(x - hx, y - hy), (x + hx, y + hy)],
                color.filled(),
            ));
        }
    }
    chart.draw_series(rects).map_err(e)?;
    // Legend: the time scale and the failure kinds present.
    let font = ("sans-serif", 14).into_font();
    let mut y = 40;
    let mut entry = |color: RGBColor, text: String| -> Result<()> {
        legend
            .draw(&Rectangle::new([(8, y), (26, y + 14)], color.filled()))
            .map_err(e)?;
        legend
            .draw(&Text::new(text, (32, y), font.clone()))
            .map_err(e)?;
        y += 22;
        Ok(())
    };
    if !times.is_empty() {
        for k in 0..5 {
            let t = lo + (hi - lo) * k as f64 / 4.0;
            entry(time_color(t, lo, hi), format!("caught, {t:.1} s"))?;
        }
    }
    let mut kinds: Vec<&str> = m
        .cells
        .iter()
        .flatten()
        .filter_map(|c| match c {
            Cell::Failed(k) => Some(k.as_str()),
            _ => None,
        })
        .collect();
    kinds.sort_unstable();
    kinds.dedup();
    for k in kinds {
        entry(failure_color(k), k.to_string())?;
    }
    area.present().map_err(e)?;
    Ok(())
}

/// Writes `roa_<law>` heat maps (a 2-D grid), `success_rate` (a 1-D grid) and
/// `time_to_catch` (every sweep), each as PNG and SVG.
pub fn write_figures(dir: &Path) -> Result<()> {
    plot::font();
    let m = read_json(&dir.join("sweep.json"))?;
    let t = Table::read(&dir.join("runs.csv"))?;
    let axes: Vec<(String, usize)> = m["axes"]
        .as_array()
        .map(|a| {
            a.iter()
                .map(|x| {
                    (
                        x[0].as_str().unwrap_or("").to_string(),
                        x[1].as_u64().unwrap_or(0) as usize,
                    )
                })
                .collect()
        })
        .unwrap_or_default();
    let grid = m["design"] == "grid";
    if grid {
        for hm in maps::heat_maps(&t, &axes) {
            // A law name from the file names a figure only when it is one a sweep writes:
            // `runs.csv` is input, and `../x` would name a file outside the folder.
            let Some(law) = sweep::LAW_NAMES.iter().find(|l| **l == hm.law) else {
                bail!(
                    "{}: the law `{}` is not one of {}; no figure is named after it",
                    dir.join("runs.csv").display(),
                    hm.law.escape_debug(),
                    sweep::LAW_NAMES.join(", ")
                );
            };
            let stem = format!("roa_{law}");
            let size = (760, 560);
            let png = dir.join(format!("{stem}.png"));
            safe_io::write_via_path(&png, |tmp| {
                draw_map(BitMapBackend::new(tmp, size).into_drawing_area(), &hm)
            })?
            .with_context(|| format!("{}: cannot write the figure", png.display()))?;
            let svg = dir.join(format!("{stem}.svg"));
            safe_io::write_via_path(&svg, |tmp| {
                draw_map(SVGBackend::new(tmp, size).into_drawing_area(), &hm)
            })?
            .with_context(|| format!("{}: cannot write the figure", svg.display()))?;
        }
    }
    if grid && axes.len() == 1 {
        let curves = maps::rate_curves(&t, &axes[0].0);
        let mut lines = Vec::new();
        for (i, (law, pts)) in curves.iter().enumerate() {
            let c = COLORS[i % COLORS.len()];
            lines.push(Line {
                points: pts.iter().map(|p| (p.0, p.1)).collect(),
                color: c,
                dashed: false,
                label: Some(law.clone()),
            });
            for (k, sel) in [(2usize, "Wilson 95%"), (3, "")] {
                lines.push(Line {
                    points: pts
                        .iter()
                        .map(|p| (p.0, if k == 2 { p.2 } else { p.3 }))
                        .collect(),
                    color: c,
                    dashed: true,
                    label: (!sel.is_empty()).then(|| format!("{law}, {sel}")),
                });
            }
        }
        plot::figure(
            dir,
            "success_rate",
            "success rate",
            1,
            &[Panel {
                title: format!("caught against {}", axes[0].0),
                x: axes[0].0.clone(),
                y: "fraction caught".into(),
                lines,
                log_y: false,
            }],
        )?;
    }
    let mut lines = Vec::new();
    for (i, (law, times, n)) in maps::catch_times(&t).iter().enumerate() {
        let mut pts = vec![(0.0, 0.0)];
        for (k, tc) in times.iter().enumerate() {
            pts.push((*tc, k as f64 / *n as f64));
            pts.push((*tc, (k + 1) as f64 / *n as f64));
        }
        lines.push(Line {
            points: pts,
            color: COLORS[i % COLORS.len()],
            dashed: false,
            label: Some(format!("{law} ({} of {n} caught)", times.len())),
        });
    }
    if !lines.is_empty() {
        plot::figure(
            dir,
            "time_to_catch",
            "time to catch",
            1,
            &[Panel {
                title: "fraction of runs caught by time t".into(),
                x: "t (s)".into(),
                y: "fraction caught".into(),
                lines,
                log_y: false,
            }],
        )?;
    }
    Ok(())
}

/// Success rates and medians per law, one line each.
pub fn summary_text(dir: &Path) -> Result<String> {
    let s = read_json(&dir.join("summary.json"))?;
    let mut out = String::new();
    if let Some(laws) = s["laws"].as_object() {
        for (law, v) in laws {
            let f = |k: &str| v[k].as_f64().map_or("-".to_string(), |x| format!("{x:.2}"));
            let w = &v["wilson95"];
            let _ = writeln!(
                out,
                "  {law}: caught {} of {} ({:.1}%, Wilson 95% {:.1}-{:.1}%), median time to catch {} s, outcomes {}",
                v["caught"],
                v["runs"],
                100.0 * v["success_rate"].as_f64().unwrap_or(0.0),
                100.0 * w[0].as_f64().unwrap_or(0.0),
                100.0 * w[1].as_f64().unwrap_or(0.0),
                f("median_time_to_catch"),
                v["outcomes"]
            );
        }
    }
    Ok(out)
}
