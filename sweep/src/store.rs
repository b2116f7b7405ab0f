//! The files of a sweep directory: `sweep.json` (what was asked, checked on resume and merge),
//! `runs.csv` (one row per run, in index order), `runs.sums` (one line per appended chunk of
//! `runs.csv`: its row count and the CRC-32 of each row, verified by resume and merge),
//! `timing.csv` (wall time per run) and `summary.json` (success rates with Wilson 95%
//! intervals, medians), and how shards merge.
//!
//! Every file is written through [`safe_io`]: whole files by a temporary file renamed into
//! place, appends only to regular files (never through a link), and reads bounded by
//! [`MAX_RUNS_BYTES`] and [`MAX_JSON_BYTES`].

use crate::stats::{median, wilson, Z95};
use crate::Error;
use serde_json::{json, Map, Value};
use std::fs::File;
use std::io::Write;
use std::path::{Path, PathBuf};

/// Largest `runs.csv`, `runs.sums` or `timing.csv` read, in bytes (1 GiB: about 5 million
/// rows of a 3-axis sweep).
pub const MAX_RUNS_BYTES: u64 = 1 << 30;
/// Largest `sweep.json` or `summary.json` read, in bytes.
pub const MAX_JSON_BYTES: u64 = 1 << 20;

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> Error + '_ {
    move |source| Error::Io {
        path: path.display().to_string(),
        source,
    }
}

impl From<safe_io::Error> for Error {
    fn from(e: safe_io::Error) -> Self {
        Error::Files(e.to_string())
    }
}

/// Reads a bounded text file of a sweep directory; `None` when it is missing.
fn read_text(path: &Path, limit: u64) -> Result<Option<String>, Error> {
    match safe_io::read_string(path, limit) {
        Ok(t) => Ok(Some(t)),
        Err(e) if e.is_not_found() => Ok(None),
        Err(e) => Err(e.into()),
    }
}

/// Reads and parses a JSON file of a sweep directory.
pub fn read_json(path: &Path) -> Result<Value, Error> {
    let text = safe_io::read_string(path, MAX_JSON_BYTES)?;
    serde_json::from_str(&text).map_err(|e| Error::Files(format!("{}: {e}", path.display())))
}

/// The complete lines of a file (a torn last line without its newline, after a kill, is left
/// out) and whether there was such a torn line. The file itself is never changed: merge reads
/// its inputs only, and resume writes a new file renamed into place.
fn complete_lines(path: &Path) -> Result<(Vec<String>, bool), Error> {
    let Some(text) = read_text(path, MAX_RUNS_BYTES)? else {
        return Ok((vec![], false));
    };
    let keep = text.rfind('\n').map_or(0, |i| i + 1);
    Ok((
        text[..keep].lines().map(str::to_string).collect(),
        keep < text.len(),
    ))
}

/// Lines joined, each with its newline.
fn joined(lines: &[String]) -> String {
    let mut t = String::with_capacity(lines.iter().map(|l| l.len() + 1).sum());
    for l in lines {
        t.push_str(l);
        t.push('\n');
    }
    t
}

fn index_of(line: &str) -> Option<usize> {
    line.split(',').next()?.parse().ok()
}

/// The CRC-32 of one row of `runs.csv` (without its newline).
fn row_sum(row: &str) -> u32 {
    crc32fast::hash(row.as_bytes())
}

/// The `runs.sums` line of a chunk of rows: `rows crc crc ...` (hexadecimal).
fn sums_line<'a>(rows: impl ExactSizeIterator<Item = &'a str>) -> String {
    let mut l = rows.len().to_string();
    for r in rows {
        l.push_str(&format!(" {:08x}", row_sum(r)));
    }
    l
}

/// The rows of `runs.csv` (header excluded) checked against `runs.sums`: every chunk the sums
/// list must be there and match, row by row; rows after the last listed chunk are a torn
/// chunk (a kill between the two appends) and are left out. Returns the number of rows
/// verified; an error names the first row that does not match.
fn verify(runs: &Path, rows: &[String], sums: &Path) -> Result<(usize, Vec<String>), Error> {
    let Some(text) = read_text(sums, MAX_RUNS_BYTES)? else {
        if rows.is_empty() {
            return Ok((0, vec![]));
        }
        return Err(Error::Files(format!(
            "{}: missing, so the {} rows of {} cannot be verified (start the sweep again in a new --out)",
            sums.display(),
            rows.len(),
            runs.display()
        )));
    };
    // A torn last line of the sums is a torn chunk.
    let keep = text.rfind('\n').map_or(0, |i| i + 1);
    let mut at: usize = 0;
    let mut lines = Vec::new();
    for (ln, line) in text[..keep].lines().enumerate() {
        let bad = || {
            Error::Files(format!(
                "{}:{}: not a chunk checksum line",
                sums.display(),
                ln + 1
            ))
        };
        let mut f = line.split(' ');
        let n: usize = f.next().and_then(|n| n.parse().ok()).ok_or_else(bad)?;
        let crcs: Vec<u32> = f
            .map(|c| u32::from_str_radix(c, 16).map_err(|_| bad()))
            .collect::<Result<_, _>>()?;
        if crcs.len() != n {
            return Err(bad());
        }
        if at.saturating_add(n) > rows.len() {
            return Err(Error::Files(format!(
                "{}: has {} rows, but {} lists a chunk up to row {} (rows were removed)",
                runs.display(),
                rows.len(),
                sums.display(),
                at + n
            )));
        }
        for (k, c) in crcs.iter().enumerate() {
            let r = &rows[at + k];
            if row_sum(r) != *c {
                return Err(Error::Files(format!(
                    "{}:{}: row {} does not match its checksum in {} (the file was edited or damaged; run that sweep again)",
                    runs.display(),
                    at + k + 2,
                    index_of(r).map_or_else(|| "?".to_string(), |i| i.to_string()),
                    sums.display()
                )));
            }
        }
        at += n;
        lines.push(line.to_string());
    }
    Ok((at, lines))
}

/// An open sweep directory.
pub struct Files {
    runs: File,
    sums: File,
    timing: File,
    runs_path: PathBuf,
    done: Vec<usize>,
    done_laws: Vec<String>,
}

impl Files {
    /// Opens `dir` for a new sweep (which must not have rows yet) or to resume one.
    ///
    /// Neither way changes a file in place: a new sweep writes `runs.csv`, `runs.sums` and
    /// `timing.csv` fresh (a leftover `runs.sums` or `timing.csv` is replaced, never appended
    /// to), and resume writes the verified part of each into a new file renamed over the old
    /// one before appending, so a hard-linked snapshot of the folder (`cp -al`) stays as it
    /// was.
    pub fn open(dir: &Path, manifest: &Value, header: &str, resume: bool) -> Result<Self, Error> {
        safe_io::ensure_dir(dir)?;
        let mpath = dir.join("sweep.json");
        let runs_path = dir.join("runs.csv");
        let spath = dir.join("runs.sums");
        let tpath = dir.join("timing.csv");
        let mut done = Vec::new();
        let mut done_laws = Vec::new();
        let (runs_text, sums_text, timing_text);
        if resume {
            let old = read_json(&mpath)?;
            if &old != manifest {
                return Err(Error::Files(format!(
                    "{}: this sweep was started with other options:\n  then: {old}\n  now:  {manifest}",
                    dir.display()
                )));
            }
            let (lines, _) = complete_lines(&runs_path)?;
            if lines.first().map(String::as_str) != Some(header) && !lines.is_empty() {
                return Err(Error::Files(format!(
                    "{}: the header is not this sweep's",
                    runs_path.display()
                )));
            }
            let body = lines.get(1..).unwrap_or(&[]);
            // Rows after the last summed chunk are a torn chunk, left out.
            let (good, sums) = verify(&runs_path, body, &spath)?;
            for l in &body[..good] {
                let bad = || Error::Files(format!("{}: bad row `{l}`", runs_path.display()));
                done.push(index_of(l).ok_or_else(bad)?);
                done_laws.push(l.split(',').nth(1).ok_or_else(bad)?.to_string());
            }
            let (timing, _) = complete_lines(&tpath)?;
            let t_keep = timing.len().min(good + 1);
            runs_text = format!("{header}\n{}", joined(&body[..good]));
            sums_text = joined(&sums);
            timing_text = if timing.is_empty() {
                "index,wall_s\n".to_string()
            } else {
                joined(&timing[..t_keep])
            };
        } else {
            if runs_path.exists() {
                return Err(Error::Files(format!(
                    "{} exists: pass --resume to continue that sweep, or choose another --out",
                    runs_path.display()
                )));
            }
            runs_text = format!("{header}\n");
            sums_text = String::new();
            timing_text = "index,wall_s\n".to_string();
        }
        safe_io::write(&mpath, format!("{manifest:#}\n").as_bytes())?;
        safe_io::write(&runs_path, runs_text.as_bytes())?;
        safe_io::write(&spath, sums_text.as_bytes())?;
        safe_io::write(&tpath, timing_text.as_bytes())?;
        let runs = safe_io::open_append(&runs_path)?;
        let sums = safe_io::open_append(&spath)?;
        let timing = safe_io::open_append(&tpath)?;
        Ok(Self {
            runs,
            sums,
            timing,
            runs_path,
            done,
            done_laws,
        })
    }

    /// The law names of the rows already in `runs.csv`, in order (checked by [`crate::run`]
    /// against the plan's).
    pub fn done_laws(&self) -> &[String] {
        &self.done_laws
    }

    /// The indices already in `runs.csv`, in order.
    pub fn done(&self) -> &[usize] {
        &self.done
    }

    /// Appends one chunk of rows (and their wall times) and flushes both files to disk; the
    /// chunk's checksums follow its rows, so a kill between the two leaves a torn chunk that
    /// resume drops.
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
        let sums = sums_line(rows.iter().map(|(r, _)| r.as_str())) + "\n";
        self.sums.write_all(sums.as_bytes()).map_err(io(&p))?;
        self.sums.sync_data().map_err(io(&p))?;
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
        let text = safe_io::read_string(path, MAX_RUNS_BYTES)?;
        let mut lines = text.lines();
        let header: Vec<String> = match lines.next() {
            Some(h) => h.split(',').map(str::to_string).collect(),
            None => return Err(Error::Files(format!("{}: empty", path.display()))),
        };
        let mut rows = Vec::new();
        for (k, l) in lines.enumerate() {
            let row: Vec<String> = l.split(',').map(str::to_string).collect();
            if row.len() != header.len() {
                return Err(Error::Files(format!(
                    "{}:{}: {} fields, the header has {}",
                    path.display(),
                    k + 2,
                    row.len(),
                    header.len()
                )));
            }
            rows.push(row);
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
    Ok(safe_io::write(
        &p,
        format!("{:#}\n", summary(&t)).as_bytes(),
    )?)
}

/// A path made absolute and free of links as far as it exists (the rest appended), to compare
/// folders that may not exist yet.
fn resolved(p: &Path) -> Result<PathBuf, Error> {
    let mut rest = Vec::new();
    let mut at = if p.is_absolute() {
        p.to_path_buf()
    } else {
        std::env::current_dir().map_err(io(p))?.join(p)
    };
    loop {
        match at.canonicalize() {
            Ok(c) => {
                let mut c = c;
                for r in rest.iter().rev() {
                    c.push(r);
                }
                return Ok(c);
            }
            Err(_) => match (at.file_name().map(|f| f.to_os_string()), at.parent()) {
                (Some(f), Some(parent)) => {
                    rest.push(f);
                    at = parent.to_path_buf();
                }
                _ => return Ok(at),
            },
        }
    }
}

/// The shard `(k, n)` and the run count of a `sweep.json`, checked against the command line's
/// caps before they size any work: `n` in `1..=MAX_RUNS`, `k < n`, `runs <= MAX_RUNS`, and the
/// grid's axes (when listed) of at least one point each, their product at most `MAX_RUNS`.
fn manifest_numbers(path: &Path, m: &Value) -> Result<(usize, usize, usize), Error> {
    let bad = |what: String| Error::Files(format!("{}: {what}", path.display()));
    let cap = crate::MAX_RUNS as u64;
    let shard = m["shard"].as_array();
    let (k, n) = match shard.map(Vec::as_slice) {
        Some([k, n]) => (k.as_u64(), n.as_u64()),
        _ => (None, None),
    };
    let (Some(k), Some(n)) = (k, n) else {
        return Err(bad(format!(
            "\"shard\" is {}, not [K, N] with whole numbers",
            m["shard"]
        )));
    };
    if n == 0 || n > cap || k >= n {
        return Err(bad(format!(
            "\"shard\" [{k}, {n}]: needs 0 <= K < N <= {cap}"
        )));
    }
    let total = m["runs"].as_u64().filter(|&r| r <= cap).ok_or_else(|| {
        bad(format!(
            "\"runs\" is {}, not a whole number up to {cap}",
            m["runs"]
        ))
    })?;
    if let Some(axes) = m.get("axes") {
        let grid = m["design"] == "grid";
        let list = axes
            .as_array()
            .ok_or_else(|| bad("\"axes\" is not a list".into()))?;
        let mut product: u64 = 1;
        for a in list {
            let p = a.get(1).and_then(Value::as_u64);
            let name_ok = a.get(0).is_some_and(Value::is_string);
            let Some(p) = p.filter(|_| name_ok) else {
                return Err(bad(format!("axis {a} is not [name, points]")));
            };
            if grid {
                product = product
                    .checked_mul(p)
                    .filter(|&x| (1..=cap).contains(&x))
                    .ok_or_else(|| {
                        bad(format!(
                            "the grid's axes have points {a} making a product outside 1..={cap}"
                        ))
                    })?;
            }
        }
    }
    Ok((k as usize, n as usize, total as usize))
}

/// Refuses a row whose `law` (second field) is not one of [`crate::LAW_NAMES`]: it names
/// figure files.
fn check_law(path: &Path, line: usize, row: &str) -> Result<(), Error> {
    let law = row.split(',').nth(1).unwrap_or("");
    if crate::LAW_NAMES.contains(&law) {
        return Ok(());
    }
    Err(Error::Files(format!(
        "{}:{line}: the law `{}` is not one of {} (the file was edited)",
        path.display(),
        law.escape_debug(),
        crate::LAW_NAMES.join(", ")
    )))
}

/// Rows per checksum line of a merged `runs.sums`.
const MERGED_CHUNK: usize = 256;

/// Joins complete shards into `out` (which may not be one of them or lie inside one).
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
    let out_at = resolved(out)?;
    for d in shards {
        let at = resolved(d)?;
        if out_at.starts_with(&at) {
            return Err(Error::Files(format!(
                "merge --out {}: is the shard {} or inside it; give a new folder",
                out.display(),
                d.display()
            )));
        }
    }
    for d in shards {
        let mp = d.join("sweep.json");
        let m = read_json(&mp)?;
        let (k, n, total) = manifest_numbers(&mp, &m)?;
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
        // The runs i < total with i mod n = k: k, k + n, ...
        let expect = if k < total {
            (total - k - 1) / n + 1
        } else {
            0
        };
        let rp = d.join("runs.csv");
        let (lines, torn) = complete_lines(&rp)?;
        let Some((h, body)) = lines.split_first() else {
            return Err(Error::Files(format!("{}: no runs.csv", d.display())));
        };
        header = h.clone();
        let unfinished = |what: String| {
            Error::Files(format!(
                "{}: shard {k}/{n} {what} (finish it with `sweep --resume`)",
                d.display()
            ))
        };
        if torn {
            return Err(unfinished(format!(
                "ends in a torn row (no final newline) after {} complete rows of its {expect} runs",
                body.len()
            )));
        }
        let (good, _) = verify(&rp, body, &d.join("runs.sums"))?;
        if good < body.len() {
            return Err(unfinished(format!(
                "has {} rows not covered by runs.sums (a torn chunk), {good} verified of its {expect} runs",
                body.len() - good
            )));
        }
        if body.len() > expect {
            return Err(Error::Files(format!(
                "{}: shard {k}/{n} has {} rows, more than its {expect} runs",
                rp.display(),
                body.len()
            )));
        }
        if body.len() < expect {
            return Err(unfinished(format!(
                "has {} of its {expect} runs",
                body.len()
            )));
        }
        for (j, l) in body.iter().enumerate() {
            let want = k + j * n;
            let i = index_of(l);
            if i != Some(want) {
                return Err(Error::Files(format!(
                    "{}:{}: row index {}, where shard {k}/{n} has run {want} (rows of another shard, or edited)",
                    rp.display(),
                    j + 2,
                    i.map_or_else(|| "?".to_string(), |i| i.to_string())
                )));
            }
            check_law(&rp, j + 2, l)?;
            rows.push((want, l.clone()));
        }
        let tp = d.join("timing.csv");
        let (tl, _) = complete_lines(&tp)?;
        let mut last = None;
        for (j, l) in tl.iter().enumerate().skip(1) {
            let i = index_of(l).filter(|&i| i < total && i % n == k && last.is_none_or(|p| i > p));
            let Some(i) = i else {
                return Err(Error::Files(format!(
                    "{}:{}: `{l}` is not a later run of shard {k}/{n} (rows of another shard, or edited)",
                    tp.display(),
                    j + 1
                )));
            };
            last = Some(i);
            timing.push((i, l.clone()));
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
    safe_io::ensure_dir(out)?;
    let base = base.expect("at least one shard");
    let w = |name: &str, text: String| -> Result<(), Error> {
        Ok(safe_io::write(&out.join(name), text.as_bytes())?)
    };
    w("sweep.json", format!("{base:#}\n"))?;
    let mut text = format!("{header}\n");
    for r in &rows {
        text.push_str(&r.1);
        text.push('\n');
    }
    w("runs.csv", text)?;
    let mut sums = String::new();
    for chunk in rows.chunks(MERGED_CHUNK) {
        sums.push_str(&sums_line(chunk.iter().map(|r| r.1.as_str())));
        sums.push('\n');
    }
    w("runs.sums", sums)?;
    let mut text = "index,wall_s\n".to_string();
    for r in &timing {
        text.push_str(&r.1);
        text.push('\n');
    }
    w("timing.csv", text)?;
    write_summary(out, &header)
}
