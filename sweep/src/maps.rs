//! The data of a sweep's figures, from `runs.csv` and the axes: region-of-attraction heat
//! maps over a 2-D grid, success rate against one axis, and the times to catch per law.

use crate::stats::{wilson, Z95};
use crate::store::Table;

/// One cell of a heat map.
#[derive(Debug, Clone, PartialEq)]
pub enum Cell {
    /// Caught; the time of the switch (time to catch).
    Caught(f64),
    /// Not caught: the outcome kind (`not-caught`, `zeno`, ...).
    Failed(String),
}

/// A region-of-attraction heat map over a 2-D grid, for one law.
#[derive(Debug, Clone, PartialEq)]
pub struct HeatMap {
    /// The law.
    pub law: String,
    /// Axis names (x is the first `--over` axis, y the second).
    pub x_label: String,
    /// The y axis's name.
    pub y_label: String,
    /// Grid values.
    pub xs: Vec<f64>,
    /// Grid values along y.
    pub ys: Vec<f64>,
    /// `cells[iy][ix]`.
    pub cells: Vec<Vec<Cell>>,
}

/// The laws in the order of their first row.
pub fn laws(t: &Table) -> Vec<String> {
    let c = t.col("law").unwrap_or(1);
    let mut v: Vec<String> = Vec::new();
    for r in &t.rows {
        if !v.contains(&r[c]) {
            v.push(r[c].clone());
        }
    }
    v
}

/// Heat maps of a full grid over exactly two axes `(name, points)`, one per law; empty
/// otherwise (also when the points do not multiply to the rows, without overflow). Rows are in index order: start-major, the second axis fastest, then the law.
pub fn heat_maps(t: &Table, axes: &[(String, usize)]) -> Vec<HeatMap> {
    let [(xn, nx), (yn, ny)] = axes else {
        return vec![];
    };
    let laws = laws(t);
    let (Some(cx), Some(cy), Some(co)) = (t.col(xn), t.col(yn), t.col("outcome")) else {
        return vec![];
    };
    // Checked: the sizes come from a file (`sweep.json`), and a product that wraps would
    // index past the rows.
    let cells = nx.checked_mul(*ny).and_then(|c| c.checked_mul(laws.len()));
    if *nx == 0 || *ny == 0 || cells != Some(t.rows.len()) {
        return vec![];
    }
    let ts = t.numbers("t_switch");
    let num = |r: &[String], c: usize| r[c].parse::<f64>().unwrap_or(f64::NAN);
    laws.iter()
        .enumerate()
        .map(|(l, law)| {
            let at = |ix: usize, iy: usize| (ix * ny + iy) * laws.len() + l;
            let xs = (0..*nx).map(|ix| num(&t.rows[at(ix, 0)], cx)).collect();
            let ys = (0..*ny).map(|iy| num(&t.rows[at(0, iy)], cy)).collect();
            let cells = (0..*ny)
                .map(|iy| {
                    (0..*nx)
                        .map(|ix| {
                            let i = at(ix, iy);
                            let kind = &t.rows[i][co];
                            match (kind.as_str(), ts[i]) {
                                ("caught", Some(tc)) => Cell::Caught(tc),
                                _ => Cell::Failed(kind.clone()),
                            }
                        })
                        .collect()
                })
                .collect();
            HeatMap {
                law: law.clone(),
                x_label: xn.clone(),
                y_label: yn.clone(),
                xs,
                ys,
                cells,
            }
        })
        .collect()
}

/// Points `(value, rate, lo, hi)` of a success-rate curve, with the Wilson 95% interval.
pub type RatePoints = Vec<(f64, f64, f64, f64)>;

/// Success rate against the values of one grid axis, per law.
pub fn rate_curves(t: &Table, axis: &str) -> Vec<(String, RatePoints)> {
    let (Some(ca), Some(cl), Some(co)) = (t.col(axis), t.col("law"), t.col("outcome")) else {
        return vec![];
    };
    laws(t)
        .into_iter()
        .map(|law| {
            let mut vals: Vec<(f64, usize, usize)> = Vec::new();
            for r in t.rows.iter().filter(|r| r[cl] == law) {
                let v: f64 = r[ca].parse().unwrap_or(f64::NAN);
                let ok = (r[co] == "caught") as usize;
                match vals.iter_mut().find(|e| e.0 == v) {
                    Some(e) => {
                        e.1 += ok;
                        e.2 += 1;
                    }
                    None => vals.push((v, ok, 1)),
                }
            }
            vals.sort_by(|a, b| a.0.total_cmp(&b.0));
            let pts = vals
                .iter()
                .map(|&(v, k, n)| {
                    let (lo, hi) = wilson(k, n, Z95);
                    (v, k as f64 / n as f64, lo, hi)
                })
                .collect();
            (law, pts)
        })
        .collect()
}

/// Per law: the sorted times to catch of the caught runs, and the number of runs.
pub fn catch_times(t: &Table) -> Vec<(String, Vec<f64>, usize)> {
    let (Some(cl), Some(co)) = (t.col("law"), t.col("outcome")) else {
        return vec![];
    };
    let ts = t.numbers("t_switch");
    laws(t)
        .into_iter()
        .map(|law| {
            let idx: Vec<usize> = (0..t.rows.len())
                .filter(|&i| t.rows[i][cl] == law)
                .collect();
            let mut v: Vec<f64> = idx
                .iter()
                .filter(|&&i| t.rows[i][co] == "caught")
                .filter_map(|&i| ts[i])
                .collect();
            v.sort_by(f64::total_cmp);
            (law, v, idx.len())
        })
        .collect()
}
