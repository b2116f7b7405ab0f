//! `plot-tradeoff CSV --out DIR`: the figure of `scripts/tradeoff/tiptoebot.sh`'s CSV, the
//! tuned catch from (37) and the number of the 9 starts caught, against the torque limit (the
//! rows at the loosest margin of (iii)) and against the margin of (iii) (the rows at 11 N m).

use crate::report::plot::{figure, Line, Panel};
use anyhow::{bail, Context, Result};
use plotters::style::RGBColor;
use std::path::PathBuf;

/// Arguments of `plot-tradeoff`.
#[derive(clap::Args, Clone, Debug)]
pub struct Args {
    /// The CSV the script writes (limit_n_m, margin_iii, ..., x0_caught_s, ..., caught_of_9).
    pub csv: PathBuf,
    /// Directory for tradeoff.png and tradeoff.svg.
    #[arg(long)]
    pub out: PathBuf,
}

/// The script's `--horizon`: where a run that was not caught is drawn.
const HORIZON: f64 = 10.0;

/// One row: limit, margin of (iii), catch time from (37) (None: not caught), caught of 9.
type Row = (f64, f64, Option<f64>, f64);

/// The rows of the script's CSV, read with the `csv` crate: `jq @csv` quotes every field, and
/// the `gains` field holds commas.
fn parse(text: &str) -> Result<Vec<Row>> {
    let mut reader = csv::ReaderBuilder::new()
        .flexible(true)
        .from_reader(text.as_bytes());
    let head = reader.headers().context("the CSV's header")?.clone();
    let col = |name: &str| {
        head.iter()
            .position(|h| h == name)
            .with_context(|| format!("the CSV has no column `{name}`"))
    };
    let (cl, cm, cx, cn) = (
        col("limit_n_m")?,
        col("margin_iii")?,
        col("x0_caught_s")?,
        col("caught_of_9")?,
    );
    let mut rows = vec![];
    for (k, record) in reader.records().enumerate() {
        let f = record.with_context(|| format!("row {}", k + 2))?;
        if f.iter().all(|v| v.trim().is_empty()) {
            continue;
        }
        let num = |i: usize| -> Result<f64> {
            let s = f
                .get(i)
                .with_context(|| format!("row {}: too few fields", k + 2))?;
            s.parse::<f64>()
                .with_context(|| format!("row {}: `{s}` is not a number", k + 2))
        };
        let x0 = match f.get(cx) {
            Some("NA") | Some("") => None,
            _ => Some(num(cx)?),
        };
        rows.push((num(cl)?, num(cm)?, x0, num(cn)?));
    }
    if rows.is_empty() {
        bail!("the CSV has no rows");
    }
    Ok(rows)
}

fn line(points: Vec<(f64, f64)>, color: RGBColor, label: &str) -> Line {
    Line {
        points,
        color,
        dashed: false,
        label: Some(label.to_string()),
    }
}

/// Largest trade-off CSV read, in bytes.
const MAX_CSV_BYTES: u64 = 16 << 20;

/// `plot-tradeoff`.
pub fn run(a: Args) -> Result<()> {
    let text = safe_io::read_string(&a.csv, MAX_CSV_BYTES)?;
    let rows = parse(&text).with_context(|| format!("{}", a.csv.display()))?;
    let loosest = rows.iter().map(|r| r.1).fold(f64::INFINITY, f64::min);
    let mut by_limit: Vec<Row> = rows.iter().copied().filter(|r| r.1 == loosest).collect();
    by_limit.sort_by(|x, y| x.0.total_cmp(&y.0));
    let mut by_margin: Vec<Row> = rows.iter().copied().filter(|r| r.0 == 11.0).collect();
    by_margin.sort_by(|x, y| x.1.total_cmp(&y.1));
    let blue = RGBColor(31, 119, 180);
    let red = RGBColor(214, 39, 40);
    // A start not caught within the 10 s horizon is drawn at 10 s.
    let caught = |rs: &[Row], x: fn(&Row) -> f64| -> Vec<(f64, f64)> {
        rs.iter().map(|r| (x(r), r.2.unwrap_or(HORIZON))).collect()
    };
    let count = |rs: &[Row], x: fn(&Row) -> f64| -> Vec<(f64, f64)> {
        rs.iter().map(|r| (x(r), r.3)).collect()
    };
    let panel = |title: String, x: &str, y: &str, l: Line| Panel {
        title,
        x: x.to_string(),
        y: y.to_string(),
        lines: vec![l],
        log_y: false,
    };
    let panels = [
        panel(
            format!("catch from (37), margin of (iii) {loosest}"),
            "torque limit (N m)",
            "switch of a held catch (s)",
            line(
                caught(&by_limit, |r| r.0),
                blue,
                "held catch (10 s: not caught)",
            ),
        ),
        panel(
            "starts caught".into(),
            "torque limit (N m)",
            "of 9",
            line(count(&by_limit, |r| r.0), red, "caught within 10 s"),
        ),
        panel(
            "catch from (37), 11 N m".into(),
            "margin of (iii) (V(x0) <= (1 - m) min V*)",
            "switch of a held catch (s)",
            line(
                caught(&by_margin, |r| r.1),
                blue,
                "held catch (10 s: not caught)",
            ),
        ),
        panel(
            "starts caught, 11 N m".into(),
            "margin of (iii)",
            "of 9",
            line(count(&by_margin, |r| r.1), red, "caught within 10 s"),
        ),
    ];
    safe_io::ensure_dir(&a.out)?;
    figure(
        &a.out,
        "tradeoff",
        "tiptoebot: tuned catch against the torque limit and (iii)",
        2,
        &panels,
    )?;
    println!("wrote {}", a.out.join("tradeoff.{png,svg}").display());
    Ok(())
}
