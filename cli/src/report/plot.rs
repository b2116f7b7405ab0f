//! Figures of a run, as PNG and SVG, in the layout of the paper's Figs. 2, 3 and 6.

use anyhow::{anyhow, Context, Result};
use controller::{Mode, Run};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;
use std::sync::Once;

static FONT: Once = Once::new();

/// Registers the bundled DejaVu Sans as the font for every figure.
pub fn font() {
    FONT.call_once(|| {
        let bytes: &'static [u8] = include_bytes!("../../../assets/DejaVuSans.ttf");
        // A broken font file is a build defect; the figures then lack text but still draw.
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, bytes);
    });
}

/// One line of a panel.
pub struct Line {
    pub points: Vec<(f64, f64)>,
    pub color: RGBColor,
    pub dashed: bool,
    pub label: Option<String>,
}

/// One panel: title, axis labels with units, lines, log scale.
pub struct Panel {
    pub title: String,
    pub x: String,
    pub y: String,
    pub lines: Vec<Line>,
    pub log_y: bool,
}

/// Keeps the first and last point and, in each of `buckets` time buckets, the smallest
/// and largest value, so that jumps and peaks survive thinning.
pub fn thin(points: &[(f64, f64)], buckets: usize) -> Vec<(f64, f64)> {
    if points.len() <= 2 * buckets {
        return points.to_vec();
    }
    let (t0, t1) = (points[0].0, points[points.len() - 1].0);
    let width = (t1 - t0).max(f64::MIN_POSITIVE) / buckets as f64;
    let mut out = Vec::with_capacity(2 * buckets + 2);
    let mut i = 0;
    while i < points.len() {
        let b = ((points[i].0 - t0) / width).floor();
        let mut lo = i;
        let mut hi = i;
        let mut j = i;
        while j < points.len() && ((points[j].0 - t0) / width).floor() == b {
            if points[j].1 < points[lo].1 {
                lo = j;
            }
            if points[j].1 > points[hi].1 {
                hi = j;
            }
            j += 1;
        }
        let (a, c) = if lo <= hi { (lo, hi) } else { (hi, lo) };
        out.push(points[a]);
        if c != a {
            out.push(points[c]);
        }
        i = j;
    }
    out
}

fn draw_panel<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, p: &Panel) -> Result<()> {
    let pts = p.lines.iter().flat_map(|l| l.points.iter());
    let (mut x0, mut x1, mut y0, mut y1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for &(x, y) in pts {
        if !(x.is_finite() && y.is_finite()) || (p.log_y && y <= 0.0) {
            continue;
        }
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    if !x0.is_finite() {
        (x0, x1, y0, y1) = (0.0, 1.0, if p.log_y { 1e-3 } else { 0.0 }, 1.0);
    }
    if x1 <= x0 {
        x1 = x0 + 1.0;
    }
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| anyhow!("drawing {}: {e}", p.title);
    let mut b = ChartBuilder::on(area);
    b.caption(&p.title, ("sans-serif", 18))
        .margin(8)
        .x_label_area_size(36)
        .y_label_area_size(64);
    if p.log_y {
        let (lo, hi) = (y0.max(1e-12), y1.max(y0 * 10.0).max(1e-11));
        let mut c = b
            .build_cartesian_2d(x0..x1, (lo..hi * 1.5).log_scale())
            .map_err(err)?;
        c.configure_mesh()
            .x_desc(&p.x)
            .y_desc(&p.y)
            .y_label_formatter(&|v| format!("{v:.0e}"))
            .label_style(("sans-serif", 13))
            .draw()
            .map_err(err)?;
        for l in &p.lines {
            let pts: Vec<(f64, f64)> = l.points.iter().copied().filter(|q| q.1 > 0.0).collect();
            draw_line(&mut c, l, pts).map_err(err)?;
        }
        finish_legend(&mut c, p).map_err(err)?;
    } else {
        let pad = ((y1 - y0) * 0.05).max(1e-9);
        let mut c = b
            .build_cartesian_2d(x0..x1, (y0 - pad)..(y1 + pad))
            .map_err(err)?;
        c.configure_mesh()
            .x_desc(&p.x)
            .y_desc(&p.y)
            .label_style(("sans-serif", 13))
            .draw()
            .map_err(err)?;
        for l in &p.lines {
            draw_line(&mut c, l, l.points.clone()).map_err(err)?;
        }
        finish_legend(&mut c, p).map_err(err)?;
    }
    Ok(())
}

type Chart<'a, DB, Y> =
    ChartContext<'a, DB, Cartesian2d<plotters::coord::types::RangedCoordf64, Y>>;

fn draw_line<'a, DB: DrawingBackend + 'a, Y: Ranged<ValueType = f64>>(
    c: &mut Chart<'a, DB, Y>,
    l: &Line,
    pts: Vec<(f64, f64)>,
) -> std::result::Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let style = l.color.stroke_width(2);
    let color = l.color;
    if l.dashed {
        let s = c.draw_series(DashedLineSeries::new(pts, 8, 6, style))?;
        if let Some(lab) = &l.label {
            s.label(lab)
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], color));
        }
    } else {
        let s = c.draw_series(LineSeries::new(pts, style))?;
        if let Some(lab) = &l.label {
            s.label(lab)
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], color));
        }
    }
    Ok(())
}

fn finish_legend<'a, DB: DrawingBackend + 'a, Y: Ranged<ValueType = f64>>(
    c: &mut Chart<'a, DB, Y>,
    p: &Panel,
) -> std::result::Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    if p.lines.iter().any(|l| l.label.is_some()) {
        c.configure_series_labels()
            .position(SeriesLabelPosition::LowerRight)
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .label_font(("sans-serif", 13))
            .draw()?;
    }
    Ok(())
}

fn draw_grid<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    title: &str,
    cols: usize,
    panels: &[Panel],
) -> Result<()> {
    root.fill(&WHITE).map_err(|e| anyhow!("{e}"))?;
    let root = root
        .titled(title, ("sans-serif", 22))
        .map_err(|e| anyhow!("{e}"))?;
    let rows = panels.len().div_ceil(cols);
    let areas = root.split_evenly((rows, cols));
    for (a, p) in areas.iter().zip(panels) {
        draw_panel(a, p)?;
    }
    root.present().map_err(|e| anyhow!("{e}"))?;
    Ok(())
}

/// Writes `stem.png` and `stem.svg` with the panels on a grid of `cols` columns.
pub fn figure(dir: &Path, stem: &str, title: &str, cols: usize, panels: &[Panel]) -> Result<()> {
    font();
    let rows = panels.len().div_ceil(cols) as u32;
    let size = (520 * cols as u32, 40 + 330 * rows);
    let png = dir.join(format!("{stem}.png"));
    let svg = dir.join(format!("{stem}.svg"));
    // The file is named in the error (a full disk is otherwise a bare backend error).
    safe_io::write_via_path(&png, |tmp| {
        draw_grid(
            BitMapBackend::new(tmp, size).into_drawing_area(),
            title,
            cols,
            panels,
        )
    })?
    .with_context(|| format!("{}: cannot write the figure", png.display()))?;
    safe_io::write_via_path(&svg, |tmp| {
        draw_grid(
            SVGBackend::new(tmp, size).into_drawing_area(),
            title,
            cols,
            panels,
        )
    })?
    .with_context(|| format!("{}: cannot write the figure", svg.display()))?;
    Ok(())
}

/// The panels of [`figure`] as one SVG document, for a page that inlines its figures.
pub fn svg(title: &str, cols: usize, panels: &[Panel]) -> Result<String> {
    font();
    let rows = panels.len().div_ceil(cols) as u32;
    let size = (520 * cols as u32, 40 + 330 * rows);
    let mut out = String::new();
    draw_grid(
        SVGBackend::with_string(&mut out, size).into_drawing_area(),
        title,
        cols,
        panels,
    )?;
    Ok(out)
}

/// Series of a run over `[t0, t1]`, thinned.
pub fn series<const N: usize>(
    run: &Run<N>,
    t0: f64,
    t1: f64,
    f: impl Fn(&controller::Sample<N>) -> f64,
) -> Vec<(f64, f64)> {
    let pts: Vec<(f64, f64)> = run
        .samples
        .iter()
        .filter(|s| s.t >= t0 && s.t <= t1)
        .map(|s| (s.t, f(s)))
        .collect();
    thin(&pts, 3000)
}

/// Phase portrait `(q2, q2dot)` over `[t0, t1]`, without thinning the order of points.
pub fn phase<const N: usize>(run: &Run<N>, t0: f64, t1: f64, swing_only: bool) -> Vec<(f64, f64)> {
    let pts: Vec<(f64, f64)> = run
        .samples
        .iter()
        .filter(|s| s.t >= t0 && s.t <= t1 && (!swing_only || s.mode != Mode::Caught))
        .map(|s| (s.x.q2, s.x.q2dot))
        .collect();
    let stride = pts.len().div_ceil(40_000).max(1);
    pts.into_iter().step_by(stride).collect()
}

/// Colours used for the lines.
pub const COLORS: [RGBColor; 4] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
];
