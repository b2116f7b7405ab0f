//! The files of a sweep directory: `sweep.json` (what was asked, checked on resume and merge),
//! `runs.csv` (one row per run, in index order), `timing.csv` (wall time per run) and
//! `summary.json` (success rates with Wilson 95% intervals, medians), and how shards merge.

use crate::stats::{median, wilson, Z95};
use crate::Error;
use serde_json::{json, Map, Value};
use std::fs::{self, File, OpenOptions};
use std::io::{BufRead, BufReader, Write};
use std::path::{Path, PathBuf};

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> Error + '_ {
    move |source| Error::Io {
        path: path.display().to_string(),
        source,
    }
}

/// The complete lines of a file; a torn last line (no newline, after a kill) is cut off the
/// file itself.
fn complete_lines(path: &Path) -> Result<Vec<String>, Error> {
    let text = match fs::read_to_string(path) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(vec![]),
        Err(e) => return Err(io(path)(e)),
    };
    let keep = text.rfind('\n').map_or(0, |i| i + 1);
    if keep < text.len() {
        let f = OpenOptions::new()
            .write(true)
            .open(path)
            .map_err(io(path))?;
        f.set_len(keep as u64).map_err(io(path))?;
    }
    Ok(text[..keep].lines().map(str::to_string).collect())
}

fn index_of(line: &str) -> Option<usize> {
    line.split(',').next()?.parse().ok()
}

/// An open sweep directory.
pub struct Files {
    runs: File,
    timing: File,
    runs_path: PathBuf,
    done: Vec<usize>,
}

impl Files {
    /// Opens `dir` for a new sweep (which must not have rows yet) or to resume one.
    pub fn open(dir: &Path, manifest: &Value, header: &str, resume: bool) -> Result<Self, Error> {
        fs::create_dir_all(dir).map_err(io(dir))?;
        let mpath = dir.join("sweep.json");
        let runs_path = dir.join("runs.csv");
        let tpath = dir.join("timing.csv");
        let mut done = Vec::new();
        if resume {
            let old = fs::read_to_string(&mpath).map_err(io(&mpath))?;
            let old: Value = serde_json::from_str(&old)
                .map_err(|e| Error::Files(format!("{}: {e}", mpath.display())))?;
            if &old != manifest {
                return Err(Error::Files(format!(
                    "{}: this sweep was started with other options:\n  then: {old}\n  now:  {manifest}",
                    dir.display()
                )));
            }
            let lines = complete_lines(&runs_path)?;
            if lines.first().map(String::as_str) != Some(header) && !lines.is_empty() {
                return Err(Error::Files(format!(
                    "{}: the header is not this sweep's",
                    runs_path.display()
                )));
            }
            for l in lines.iter().skip(1) {
                done.push(index_of(l).ok_or_else(|| {
                    Error::Files(format!("{}: bad row `{l}`", runs_path.display()))
                })?);
            }
            complete_lines(&tpath)?;
        } else if runs_path.exists() {
            return Err(Error::Files(format!(
                "{} exists: pass --resume to continue that sweep, or choose another --out",
                runs_path.display()
            )));
        }
        fs::write(&mpath, format!("{manifest:#}\n")).map_err(io(&mpath))?;
        let open = |p: &Path| {
            OpenOptions::new()
                .create(true)
                .append(true)
                .open(p)
                .map_err(io(p))
        };
        let mut runs = open(&runs_path)?;
        let mut timing = open(&tpath)?;
        if fs::metadata(&runs_path).map_err(io(&runs_path))?.len() == 0 {
            writeln!(runs, "{header}").map_err(io(&runs_path))?;
        }
        if fs::metadata(&tpath).map_err(io(&tpath))?.len() == 0 {
            writeln!(timing, "index,wall_s").map_err(io(&tpath))?;
        }
        Ok(Self {
            runs,
            timing,
            runs_path,
            done,
        })
    }

    /// The indices already in `runs.csv`, in order.
    pub fn done(&self) -> &[usize] {
        &self.done
    }

    /// Appends one chunk of rows (and their wall times) and flushes both files to disk.
    pub fn append(&mut self, idx: &[usize], rows: &[(String, f64)]) -> Result<(), Error> {
        let mut r = String::new();
        let mut t = String::new();
        for (i, (row, w)) in idx.iter().zip(rows) {
            r.push_str(row);
            r.push('\n');
            t.push_str(&format!("{i},{w:.6}\n"));
        }
        let p = self.runs_path.clone();
        self.runs.write_all(r.as_bytes()).map_err(io(&p))?;
        self.runs.sync_data().map_err(io(&p))?;
        self.timing.write_all(t.as_bytes()).map_err(io(&p))?;
        self.timing.flush().map_err(io(&p))?;
        Ok(())
    }
}

/// Parsed columns of `runs.csv`.
pub struct Table {
    /// Column names.
    pub header: Vec<String>,
    /// Rows, as fields.
    pub rows: Vec<Vec<String>>,
}

impl Table {
    /// Reads a `runs.csv`.
    pub fn read(path: &Path) -> Result<Self, Error> {
        let f = File::open(path).map_err(io(path))?;
        let mut lines = BufReader::new(f).lines();
        let header: Vec<String> = match lines.next() {
            Some(h) => h
                .map_err(io(path))?
                .split(',')
                .map(str::to_string)
                .collect(),
            None => return Err(Error::Files(format!("{}: empty", path.display()))),
        };
        let mut rows = Vec::new();
        for l in lines {
            rows.push(
                l.map_err(io(path))?
                    .split(',')
                    .map(str::to_string)
                    .collect(),
            );
        }
        Ok(Self { header, rows })
    }

    /// Index of a column.
    pub fn col(&self, name: &str) -> Option<usize> {
        self.header.iter().position(|h| h == name)
    }

    /// A column as numbers (`None` for empty fields).
    pub fn numbers(&self, name: &str) -> Vec<Option<f64>> {
        match self.col(name) {
            Some(c) => self.rows.iter().map(|r| r[c].parse().ok()).collect(),
            None => vec![None; self.rows.len()],
        }
    }
}

/// The summary of a set of rows: per law, runs, outcomes, success rate with its Wilson 95%
/// interval, and the medians of the time to the level set and of the time to catch (the
/// switch) over the caught runs.
pub fn summary(t: &Table) -> Value {
    let law = t.col("law").unwrap_or(1);
    let out = t.col("outcome").unwrap_or(2);
    let tl = t.numbers("t_level_set");
    let ts = t.numbers("t_switch");
    let mut laws: Vec<String> = Vec::new();
    for r in &t.rows {
        if !laws.contains(&r[law]) {
            laws.push(r[law].clone());
        }
    }
    let mut by = Map::new();
    for l in &laws {
        let rows: Vec<usize> = (0..t.rows.len())
            .filter(|&i| &t.rows[i][law] == l)
            .collect();
        let mut outcomes = Map::new();
        for &i in &rows {
            let e = outcomes.entry(t.rows[i][out].clone()).or_insert(json!(0));
            *e = json!(e.as_u64().unwrap_or(0) + 1);
        }
        let caught: Vec<usize> = rows
            .iter()
            .copied()
            .filter(|&i| t.rows[i][out] == "caught")
            .collect();
        let (lo, hi) = wilson(caught.len(), rows.len(), Z95);
        let mut catch: Vec<f64> = caught.iter().filter_map(|&i| ts[i]).collect();
        let mut level: Vec<f64> = rows.iter().filter_map(|&i| tl[i]).collect();
        by.insert(
            l.clone(),
            json!({
                "runs": rows.len(),
                "caught": caught.len(),
                "success_rate": if rows.is_empty() { 0.0 } else { caught.len() as f64 / rows.len() as f64 },
                "wilson95": [lo, hi],
                "median_time_to_catch": median(&mut catch),
                "median_time_to_level_set": median(&mut level),
                "reached_level_set": level.len(),
                "outcomes": outcomes,
            }),
        );
    }
    json!({ "runs": t.rows.len(), "laws": by })
}

/// Writes `summary.json` from `runs.csv` in `dir`.
pub fn write_summary(dir: &Path, header: &str) -> Result<(), Error> {
    let t = Table::read(&dir.join("runs.csv"))?;
    if t.header.join(",") != header {
        return Err(Error::Files(format!(
            "{}: unexpected header",
            dir.display()
        )));
    }
    let p = dir.join("summary.json");
    fs::write(&p, format!("{:#}\n", summary(&t))).map_err(io(&p))
}

/// Joins complete shards into `out`.
pub fn merge(out: &Path, shards: &[&Path]) -> Result<(), Error> {
    if shards.is_empty() {
        return Err(Error::Spec("merge: no shard directories".into()));
    }
    let mut base: Option<Value> = None;
    let mut seen = Vec::new();
    let mut header = String::new();
    let mut rows: Vec<(usize, String)> = Vec::new();
    let mut timing: Vec<(usize, String)> = Vec::new();
    let mut n_shards = 0;
    for d in shards {
        let mp = d.join("sweep.json");
        let m: Value = serde_json::from_str(&fs::read_to_string(&mp).map_err(io(&mp))?)
            .map_err(|e| Error::Files(format!("{}: {e}", mp.display())))?;
        let shard = m["shard"].as_array().cloned().unwrap_or_default();
        let (k, n) = (
            shard.first().and_then(Value::as_u64).unwrap_or(0) as usize,
            shard.get(1).and_then(Value::as_u64).unwrap_or(1) as usize,
        );
        let mut common = m.clone();
        common["shard"] = json!([0, 1]);
        match &base {
            None => {
                base = Some(common);
                n_shards = n;
            }
            Some(b) if *b != common || n != n_shards => {
                return Err(Error::Files(format!(
                    "{}: not a shard of the same sweep as {}",
                    d.display(),
                    shards[0].display()
                )))
            }
            _ => {}
        }
        if seen.contains(&k) {
            return Err(Error::Files(format!(
                "{}: shard {k}/{n} given twice",
                d.display()
            )));
        }
        seen.push(k);
        let total = m["runs"].as_u64().unwrap_or(0) as usize;
        let expect = (0..total).filter(|i| i % n == k).count();
        let lines = complete_lines(&d.join("runs.csv"))?;
        let Some((h, body)) = lines.split_first() else {
            return Err(Error::Files(format!("{}: no runs.csv", d.display())));
        };
        header = h.clone();
        if body.len() != expect {
            return Err(Error::Files(format!(
                "{}: shard {k}/{n} has {} of its {expect} runs (finish it with --resume)",
                d.display(),
                body.len()
            )));
        }
        for l in body {
            rows.push((index_of(l).unwrap_or(usize::MAX), l.clone()));
        }
        for l in complete_lines(&d.join("timing.csv"))?.iter().skip(1) {
            timing.push((index_of(l).unwrap_or(usize::MAX), l.clone()));
        }
    }
    if seen.len() != n_shards {
        return Err(Error::Files(format!(
            "merge: {} of {n_shards} shards given",
            seen.len()
        )));
    }
    rows.sort_by_key(|r| r.0);
    timing.sort_by_key(|r| r.0);
    fs::create_dir_all(out).map_err(io(out))?;
    let base = base.expect("at least one shard");
    let w = |name: &str, text: String| {
        let p = out.join(name);
        fs::write(&p, text).map_err(io(&p))
    };
    w("sweep.json", format!("{base:#}\n"))?;
    let mut text = format!("{header}\n");
    for r in &rows {
        text.push_str(&r.1);
        text.push('\n');
    }
    w("runs.csv", text)?;
    let mut text = "index,wall_s\n".to_string();
    for r in &timing {
        text.push_str(&r.1);
        text.push('\n');
    }
    w("timing.csv", text)?;
    write_summary(out, &header)
}
