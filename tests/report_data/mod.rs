//! Reading back an HTML report and the CSV files of the same run, for the report's tests.

#![allow(dead_code)]

use base64::Engine as _;
use serde_json::Value;
use std::path::Path;
use std::process::Command;

pub fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_underactuated"))
}

/// Runs the command line and panics with its stderr if it fails.
pub fn run_ok(args: &[&str]) -> String {
    let out = bin().args(args).output().unwrap();
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

/// A fresh scratch directory under the target directory.
pub fn scratch(name: &str) -> std::path::PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The JSON object embedded in the page.
pub fn embedded(page: &str) -> Value {
    let open = "<script type=\"application/json\" id=\"data\">";
    let start = page.find(open).expect("the data element") + open.len();
    let end = start + page[start..].find("</script>").expect("its end");
    serde_json::from_str(&page[start..end]).expect("valid JSON")
}

fn bytes(v: &Value) -> Vec<u8> {
    base64::engine::general_purpose::STANDARD
        .decode(v.as_str().expect("a base64 string"))
        .expect("valid base64")
}

pub fn f64s(v: &Value) -> Vec<f64> {
    bytes(v)
        .chunks_exact(8)
        .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
        .collect()
}

pub fn f32s(v: &Value) -> Vec<f64> {
    bytes(v)
        .chunks_exact(4)
        .map(|c| f32::from_le_bytes(c.try_into().unwrap()) as f64)
        .collect()
}

/// The frames: times and states (one row per frame: q1.., q2, q1dot.., q2dot).
pub fn frames(data: &Value) -> (Vec<f64>, Vec<Vec<f64>>) {
    let f = &data["frames"];
    let t = f64s(&f["t"]);
    let cols: Vec<Vec<f64>> = f["x"].as_array().unwrap().iter().map(f32s).collect();
    let rows = (0..t.len())
        .map(|i| cols.iter().map(|c| c[i]).collect())
        .collect();
    (t, rows)
}

/// `timeseries.csv` or `events.csv`: the header and the rows as text fields.
pub fn csv(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header = lines
        .next()
        .unwrap()
        .split(',')
        .map(str::to_string)
        .collect();
    let rows = lines
        .map(|l| l.split(',').map(str::to_string).collect())
        .collect();
    (header, rows)
}

/// Time and state of every row of `timeseries.csv` (`n` state columns after `t`).
pub fn csv_states(path: &Path, n: usize) -> Vec<(f64, Vec<f64>)> {
    csv(path)
        .1
        .iter()
        .map(|r| {
            let v: Vec<f64> = r[..=n].iter().map(|x| x.parse().unwrap()).collect();
            (v[0], v[1..].to_vec())
        })
        .collect()
}

/// Equal to f32 rounding (the page stores states as f32).
pub fn same_f32(page: f64, csv: f64) -> bool {
    (page - csv).abs() <= 1.2e-7 * csv.abs() + 1e-38
}

/// Whether `state` equals `want` entry by entry to f32 rounding.
pub fn same_state(state: &[f64], want: &[f64]) -> bool {
    state.len() == want.len() && state.iter().zip(want).all(|(a, b)| same_f32(*a, *b))
}

/// Equal times, the CSV's printed with 13 significant digits.
pub fn same_t(page: f64, csv: f64) -> bool {
    (page - csv).abs() <= 1e-12 * page.abs()
}
