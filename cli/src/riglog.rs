//! The rig log: the CSV a rig's loop writes at every sample (what the controller read and what
//! it commanded), which `simulate --rig ... --rig-log FILE` writes and `replay` reads.
//!
//! The format (docs/guide/deploy.md, "The rig log"): UTF-8 text; first, comment lines starting
//! with `#` (the first `# underactuated rig log 1`, then `# key: value` lines that say where
//! the log came from; a reader ignores them); then a header row naming the columns; then one
//! row per sample, comma-separated, no quoting. Columns, in any order (`N` the system's active
//! joints; with one active joint `q1_1` and `u_1` still carry their index):
//! - `t`: the sample's time (s), strictly increasing;
//! - `q1_1`..`q1_N`, `q2`: the angles (rad, or m) the controller read, in the state's order;
//! - `u_1`..`u_N`: the torques (N m, or N) it commanded at that sample (with a rig's delay the
//!   plant receives them `delay` samples later);
//! - `mode` (optional): `swing`, `excite`, `braking`, `caught`, `fault` or the C codes 0-4;
//! - `brake` (optional): `1` when the brake was asked for or held at that sample, else `0`;
//! - `q1dot_1`..`q1dot_N`, `q2dot` (optional, all or none): the velocities the controller read,
//!   for a rig that measures them (`velocity=exact`).
//!
//! Every number is finite; `simulate` writes them in Rust's shortest round-trip form, so a
//! replay reads back the very bits. A log is at most [`MAX_BYTES`] and [`MAX_ROWS`] rows.

use controller::record::RigSample;
use controller::ControlMode;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// The log's first line.
pub const FIRST_LINE: &str = "# underactuated rig log 1";

/// Most rows a log may have (over an hour at 1 kHz).
pub const MAX_ROWS: usize = 4_000_000;

/// Largest log read (bytes).
pub const MAX_BYTES: u64 = 512 << 20;

// An hour at 1 kHz fits, in rows and in bytes at the written form's widest rows of one joint.
const _: () = assert!(MAX_ROWS >= 3_600_000 && MAX_BYTES >= 3_600_000 * 120);

/// The caps a log is read under.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Limits {
    /// Most rows.
    pub rows: usize,
    /// Most bytes.
    pub bytes: u64,
}

impl Default for Limits {
    /// [`MAX_ROWS`] and [`MAX_BYTES`].
    fn default() -> Self {
        Self {
            rows: MAX_ROWS,
            bytes: MAX_BYTES,
        }
    }
}

/// A bad log: where (file, 1-based line and column, the column's name) and why.
#[derive(Debug, thiserror::Error)]
pub enum LogError {
    /// The file could not be read, or was refused (a link, not a regular file, too large).
    #[error("{}: {why}", path.display())]
    File {
        /// The log.
        path: PathBuf,
        /// What happened.
        why: String,
    },
    /// A field, a row or the header is wrong.
    #[error("{}:{line}:{column}: {why}", path.display())]
    At {
        /// The log.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// 1-based column (characters) where the offending field starts.
        column: usize,
        /// What is wrong, and what is allowed.
        why: String,
    },
}

/// The mode's name in a log.
pub fn mode_name(m: ControlMode) -> &'static str {
    match m {
        ControlMode::Swing => "swing",
        ControlMode::Excite => "excite",
        ControlMode::Braking => "braking",
        ControlMode::Caught => "caught",
        ControlMode::Fault => "fault",
    }
}

/// The mode of a log's `mode` field: a name or a C code.
fn parse_mode(s: &str) -> Option<ControlMode> {
    Some(match s {
        "swing" | "0" => ControlMode::Swing,
        "excite" | "1" => ControlMode::Excite,
        "braking" | "2" => ControlMode::Braking,
        "caught" | "3" => ControlMode::Caught,
        "fault" | "4" => ControlMode::Fault,
        _ => return None,
    })
}

/// The column names of a system with `n` active joints: angles, torques, velocities.
pub fn column_names(n: usize) -> (Vec<String>, Vec<String>, Vec<String>) {
    let q = (1..=n)
        .map(|j| format!("q1_{j}"))
        .chain(std::iter::once("q2".to_string()))
        .collect();
    let u = (1..=n).map(|j| format!("u_{j}")).collect();
    let v = (1..=n)
        .map(|j| format!("q1dot_{j}"))
        .chain(std::iter::once("q2dot".to_string()))
        .collect();
    (q, u, v)
}

/// The log of a run's controller updates, as text: the comment lines (`meta`, `key: value`
/// each), the header, one row per update; velocities when every reading has them.
pub fn render<const N: usize>(meta: &[(&str, String)], updates: &[RigSample<N>]) -> String {
    let velocities = !updates.is_empty() && updates.iter().all(|u| u.reading.qdot.is_some());
    let (q, u, v) = column_names(N);
    let mut o = String::with_capacity(64 + updates.len() * (24 * (2 * N + 2) + 16));
    o.push_str(FIRST_LINE);
    o.push('\n');
    for (k, val) in meta {
        // A value is one line (the `--rig` text, a system's name).
        let val = val.replace(['\n', '\r'], " ");
        let _ = writeln!(o, "# {k}: {val}");
    }
    o.push('t');
    for name in q.iter().chain(&u) {
        o.push(',');
        o.push_str(name);
    }
    o.push_str(",mode,brake");
    if velocities {
        for name in &v {
            o.push(',');
            o.push_str(name);
        }
    }
    o.push('\n');
    for up in updates {
        let r = &up.reading;
        let c = &up.command;
        let _ = write!(o, "{:?}", up.t);
        for x in r.q1.iter().chain(std::iter::once(&r.q2)).chain(c.u.iter()) {
            let _ = write!(o, ",{x:?}");
        }
        let brake = u8::from(c.brake || c.impulse);
        let _ = write!(o, ",{},{brake}", mode_name(c.mode));
        if velocities {
            if let Some((v1, v2)) = r.qdot {
                for x in v1.iter().chain(std::iter::once(&v2)) {
                    let _ = write!(o, ",{x:?}");
                }
            }
        }
        o.push('\n');
    }
    o
}

/// Writes the log of `updates` to `path` through `safe_io` (a new file renamed into place,
/// never through a link).
pub fn write<const N: usize>(
    path: &Path,
    meta: &[(&str, String)],
    updates: &[RigSample<N>],
) -> Result<(), safe_io::Error> {
    safe_io::write(path, render(meta, updates).as_bytes())
}

/// A parsed log of a system with `n` active joints, row-major.
#[derive(Debug, Clone, PartialEq)]
pub struct Log {
    /// The file.
    pub path: PathBuf,
    /// Active joints.
    pub n: usize,
    /// The comment lines' `key: value` pairs.
    pub meta: Vec<(String, String)>,
    /// Line of the first row (1-based); row `k` is on line `first_line + k`.
    pub first_line: usize,
    /// Times (s).
    pub t: Vec<f64>,
    /// Angles, `n + 1` per row.
    pub q: Vec<f64>,
    /// Torques, `n` per row.
    pub u: Vec<f64>,
    /// Modes, when logged.
    pub mode: Option<Vec<ControlMode>>,
    /// Brake flags, when logged.
    pub brake: Option<Vec<bool>>,
    /// Velocities, `n + 1` per row, when logged.
    pub qdot: Option<Vec<f64>>,
}

impl Log {
    /// Rows.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// The 1-based line of row `k`.
    pub fn line(&self, k: usize) -> usize {
        self.first_line + k
    }

    /// The angles of row `k`.
    pub fn q(&self, k: usize) -> &[f64] {
        &self.q[k * (self.n + 1)..(k + 1) * (self.n + 1)]
    }

    /// The torques of row `k`.
    pub fn u(&self, k: usize) -> &[f64] {
        &self.u[k * self.n..(k + 1) * self.n]
    }

    /// The velocities of row `k`, when logged.
    pub fn qdot(&self, k: usize) -> Option<&[f64]> {
        self.qdot
            .as_ref()
            .map(|v| &v[k * (self.n + 1)..(k + 1) * (self.n + 1)])
    }
}

/// What a column holds.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum Col {
    T,
    Q(usize),
    U(usize),
    V(usize),
    Mode,
    Brake,
}

/// Reads the log at `path` for a system of `n` active joints under `limits`. A link is
/// refused (the log is read as the file it names, not through a link), as is anything but a
/// regular file.
pub fn read(path: &Path, n: usize, limits: Limits) -> Result<Log, LogError> {
    let file = |why: String| LogError::File {
        path: path.to_path_buf(),
        why,
    };
    match std::fs::symlink_metadata(path) {
        Ok(m) if m.file_type().is_symlink() => {
            return Err(file(
                "is a symbolic link; a log is read only as the file itself (give the path it points to)".into(),
            ))
        }
        Ok(_) => {}
        Err(e) => return Err(file(e.to_string())),
    }
    let text = safe_io::read_string(path, limits.bytes).map_err(|e| match e {
        safe_io::Error::TooLarge { size, limit, .. } => file(format!(
            "the log has {size} bytes, more than the {limit} a log may have"
        )),
        e => file(
            e.to_string()
                .trim_start_matches(&format!("{}: ", path.display()))
                .to_string(),
        ),
    })?;
    parse(path, &text, n, limits.rows)
}

/// Parses the text of a log (see the module docs) of a system with `n` active joints, at most
/// `max_rows` rows; `path` names it in errors.
pub fn parse(path: &Path, text: &str, n: usize, max_rows: usize) -> Result<Log, LogError> {
    let at = |line: usize, column: usize, why: String| LogError::At {
        path: path.to_path_buf(),
        line,
        column,
        why,
    };
    let mut lines = text
        .split('\n')
        .enumerate()
        .map(|(i, l)| (i + 1, l.strip_suffix('\r').unwrap_or(l)));
    let mut meta = Vec::new();
    let (q_names, u_names, v_names) = column_names(n);
    let header = loop {
        let Some((no, l)) = lines.next() else {
            return Err(at(
                1,
                1,
                "no header row (the log is empty or only comments)".into(),
            ));
        };
        if l.is_empty() {
            return Err(at(
                no,
                1,
                "no header row (an empty line where the header is expected)".into(),
            ));
        }
        if let Some(c) = l.strip_prefix('#') {
            if let Some((k, v)) = c.split_once(':') {
                meta.push((k.trim().to_string(), v.trim().to_string()));
            }
            continue;
        }
        break (no, l);
    };
    let (hline, htext) = header;
    let mut cols: Vec<Col> = Vec::new();
    let mut column = 1;
    for name in htext.split(',') {
        let c = match name.trim() {
            "t" => Col::T,
            "mode" => Col::Mode,
            "brake" => Col::Brake,
            s => {
                if let Some(j) = q_names.iter().position(|x| x == s) {
                    Col::Q(j)
                } else if let Some(j) = u_names.iter().position(|x| x == s) {
                    Col::U(j)
                } else if let Some(j) = v_names.iter().position(|x| x == s) {
                    Col::V(j)
                } else {
                    return Err(at(
                        hline,
                        column,
                        format!(
                            "unknown column `{s}`; for a system of {n} active joint{} the columns are t, {}, {}, and optionally mode, brake, {}",
                            if n == 1 { "" } else { "s" },
                            q_names.join(", "),
                            u_names.join(", "),
                            v_names.join(", ")
                        ),
                    ));
                }
            }
        };
        if cols.contains(&c) {
            return Err(at(
                hline,
                column,
                format!("column `{}` is given twice", name.trim()),
            ));
        }
        cols.push(c);
        column += name.chars().count() + 1;
    }
    let missing: Vec<String> = std::iter::once("t".to_string())
        .filter(|_| !cols.contains(&Col::T))
        .chain(
            (0..=n)
                .filter(|j| !cols.contains(&Col::Q(*j)))
                .map(|j| q_names[j].clone()),
        )
        .chain(
            (0..n)
                .filter(|j| !cols.contains(&Col::U(*j)))
                .map(|j| u_names[j].clone()),
        )
        .collect();
    if !missing.is_empty() {
        return Err(at(
            hline,
            1,
            format!(
                "missing column{} {} (the header must name t, {}, {})",
                if missing.len() == 1 { "" } else { "s" },
                missing.join(", "),
                q_names.join(", "),
                u_names.join(", ")
            ),
        ));
    }
    let vcount = (0..=n).filter(|j| cols.contains(&Col::V(*j))).count();
    if vcount != 0 && vcount != n + 1 {
        let lacking: Vec<&str> = (0..=n)
            .filter(|j| !cols.contains(&Col::V(*j)))
            .map(|j| v_names[j].as_str())
            .collect();
        return Err(at(
            hline,
            1,
            format!(
                "the velocities are all logged or none: missing {}",
                lacking.join(", ")
            ),
        ));
    }
    let has_mode = cols.contains(&Col::Mode);
    let has_brake = cols.contains(&Col::Brake);
    let first_line = hline + 1;
    let mut log = Log {
        path: path.to_path_buf(),
        n,
        meta,
        first_line,
        t: Vec::new(),
        q: Vec::new(),
        u: Vec::new(),
        mode: has_mode.then(Vec::new),
        brake: has_brake.then(Vec::new),
        qdot: (vcount > 0).then(Vec::new),
    };
    let mut q = vec![0.0; n + 1];
    let mut u = vec![0.0; n];
    let mut v = vec![0.0; n + 1];
    let mut prev_t: Option<f64> = None;
    let mut rows = 0usize;
    let mut lines = lines.peekable();
    while let Some((no, l)) = lines.next() {
        if l.is_empty() && lines.peek().is_none() {
            break;
        }
        if l.is_empty() {
            return Err(at(no, 1, "an empty line among the rows".into()));
        }
        if rows == max_rows {
            return Err(at(
                no,
                1,
                format!("more than {max_rows} rows, the most a log may have"),
            ));
        }
        let mut fields = l.split(',');
        let mut column = 1;
        let (mut t, mut mode, mut brake) = (f64::NAN, ControlMode::Swing, false);
        for (i, c) in cols.iter().enumerate() {
            let Some(f) = fields.next() else {
                return Err(at(
                    no,
                    l.chars().count() + 1,
                    format!("{} fields, the header has {}", i, cols.len()),
                ));
            };
            let name = match c {
                Col::T => "t",
                Col::Q(j) => &q_names[*j],
                Col::U(j) => &u_names[*j],
                Col::V(j) => &v_names[*j],
                Col::Mode => "mode",
                Col::Brake => "brake",
            };
            let num = || -> Result<f64, LogError> {
                let x: f64 = f.trim().parse().map_err(|_| {
                    at(
                        no,
                        column,
                        format!("column `{name}`: `{f}` is not a number"),
                    )
                })?;
                if !x.is_finite() {
                    return Err(at(
                        no,
                        column,
                        format!("column `{name}`: `{f}` is not a finite number"),
                    ));
                }
                Ok(x)
            };
            match c {
                Col::T => t = num()?,
                Col::Q(j) => q[*j] = num()?,
                Col::U(j) => u[*j] = num()?,
                Col::V(j) => v[*j] = num()?,
                Col::Mode => {
                    mode = parse_mode(f.trim()).ok_or_else(|| {
                        at(no, column, format!("column `mode`: `{f}` is not a mode (swing, excite, braking, caught, fault, or 0-4)"))
                    })?
                }
                Col::Brake => {
                    brake = match f.trim() {
                        "0" => false,
                        "1" => true,
                        _ => return Err(at(no, column, format!("column `brake`: `{f}` is not 0 or 1"))),
                    }
                }
            }
            column += f.chars().count() + 1;
        }
        if fields.next().is_some() {
            return Err(at(
                no,
                column,
                format!("more fields than the header's {}", cols.len()),
            ));
        }
        if let Some(p) = prev_t {
            if t <= p {
                let tc = 1 + cols.iter().position(|c| *c == Col::T).map_or(0, |i| {
                    l.split(',').take(i).map(|f| f.chars().count() + 1).sum()
                });
                return Err(at(no, tc, format!("column `t`: the time {t:?} s is not after the previous row's {p:?} s (times must increase)")));
            }
        }
        prev_t = Some(t);
        log.t.push(t);
        log.q.extend_from_slice(&q);
        log.u.extend_from_slice(&u);
        if let Some(m) = log.mode.as_mut() {
            m.push(mode);
        }
        if let Some(b) = log.brake.as_mut() {
            b.push(brake);
        }
        if let Some(qd) = log.qdot.as_mut() {
            qd.extend_from_slice(&v);
        }
        rows += 1;
    }
    if rows == 0 {
        return Err(at(first_line, 1, "no rows after the header".into()));
    }
    Ok(log)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p() -> &'static Path {
        Path::new("log.csv")
    }

    const GOOD: &str = "# underactuated rig log 1\n# system: x\nt,q1_1,q2,u_1,mode\n0,0.1,-1.5,0.25,swing\n0.001,0.1,-1.5,-0.5,3\n";

    #[test]
    fn a_log_is_read_with_its_columns_in_any_order() {
        let log = parse(p(), GOOD, 1, 10).unwrap();
        assert_eq!(log.len(), 2);
        assert_eq!(log.first_line, 4);
        assert_eq!(log.q(1), &[0.1, -1.5]);
        assert_eq!(log.u(1), &[-0.5]);
        assert_eq!(log.mode.as_ref().unwrap()[1], ControlMode::Caught);
        assert!(log.brake.is_none() && log.qdot.is_none());
        assert_eq!(log.meta, vec![("system".into(), "x".into())]);
        let swapped = parse(p(), "u_1,q2,t,q1_1\n1,2,0,3\n", 1, 10).unwrap();
        assert_eq!(
            (swapped.t[0], swapped.q(0), swapped.u(0)),
            (0.0, &[3.0, 2.0][..], &[1.0][..])
        );
    }

    fn err(text: &str, rows: usize) -> String {
        parse(p(), text, 1, rows).unwrap_err().to_string()
    }

    #[test]
    fn a_missing_column_is_named() {
        let e = err("t,q1_1,u_1\n0,1,2\n", 10);
        assert!(e.starts_with("log.csv:1:1: missing column q2"), "{e}");
        let e = err("t,q1_1,q2,u_1,q2dot\n0,1,2,3,4\n", 10);
        assert!(e.contains("missing q1dot_1"), "{e}");
        let e = err("t,q1_1,q2,u_1,q2x\n", 10);
        assert!(e.starts_with("log.csv:1:15: unknown column `q2x`"), "{e}");
        let e = err("t,q1_1,q2,u_1,t\n", 10);
        assert!(e.contains("given twice"), "{e}");
    }

    #[test]
    fn a_time_that_does_not_increase_is_located() {
        let e = err("q1_1,q2,u_1,t\n0,0,0,0.5\n0,0,0,0.5\n", 10);
        assert!(
            e.starts_with("log.csv:3:7: column `t`: the time 0.5 s is not after"),
            "{e}"
        );
        let e = err("t,q1_1,q2,u_1\n1,0,0,0\n0.5,0,0,0\n", 10);
        assert!(e.starts_with("log.csv:3:1: column `t`"), "{e}");
    }

    #[test]
    fn nan_and_bad_fields_are_located() {
        let e = err("t,q1_1,q2,u_1\n0,0,NaN,0\n", 10);
        assert_eq!(e, "log.csv:2:5: column `q2`: `NaN` is not a finite number");
        let e = err("t,q1_1,q2,u_1\n0,0,inf,0\n", 10);
        assert!(e.starts_with("log.csv:2:5: column `q2`"), "{e}");
        let e = err("t,q1_1,q2,u_1\n0,0,x,0\n", 10);
        assert!(e.contains("`x` is not a number"), "{e}");
        let e = err("t,q1_1,q2,u_1\n0,0,1\n", 10);
        assert!(
            e.starts_with("log.csv:2:6: 3 fields, the header has 4"),
            "{e}"
        );
        let e = err("t,q1_1,q2,u_1\n0,0,1,2,3\n", 10);
        assert!(e.starts_with("log.csv:2:9: more fields"), "{e}");
        let e = err("t,q1_1,q2,u_1,mode\n0,0,1,2,flying\n", 10);
        assert!(e.starts_with("log.csv:2:9: column `mode`"), "{e}");
        let e = err("t,q1_1,q2,u_1\n0,0,1,2\n\n1,0,1,2\n", 10);
        assert!(e.starts_with("log.csv:3:1: an empty line"), "{e}");
        let e = err("# only\n", 10);
        assert!(e.contains("no header row"), "{e}");
        let e = err("t,q1_1,q2,u_1\n", 10);
        assert!(e.contains("no rows"), "{e}");
    }

    #[test]
    fn more_rows_than_the_cap_are_refused_at_the_first_one_over() {
        let mut text = String::from("t,q1_1,q2,u_1\n");
        for k in 0..4 {
            text += &format!("{k},0,0,0\n");
        }
        assert_eq!(parse(p(), &text, 1, 4).unwrap().len(), 4);
        let e = err(&text, 3);
        assert_eq!(e, "log.csv:5:1: more than 3 rows, the most a log may have");
    }

    #[test]
    fn the_default_caps_are_the_documented_ones() {
        let l = Limits::default();
        assert_eq!((l.rows, l.bytes), (MAX_ROWS, MAX_BYTES));
    }

    #[cfg(unix)]
    #[test]
    fn a_log_behind_a_link_or_too_large_is_refused() {
        let d = std::env::temp_dir().join(format!("ua-riglog-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        let real = d.join("real.csv");
        std::fs::write(&real, GOOD).unwrap();
        let link = d.join("link.csv");
        std::os::unix::fs::symlink(&real, &link).unwrap();
        let e = read(&link, 1, Limits::default()).unwrap_err().to_string();
        assert!(e.contains("link.csv: is a symbolic link"), "{e}");
        assert_eq!(read(&real, 1, Limits::default()).unwrap().len(), 2);
        let small = Limits {
            rows: 10,
            bytes: 20,
        };
        let e = read(&real, 1, small).unwrap_err().to_string();
        assert!(e.contains("more than the 20 a log may have"), "{e}");
        let _ = std::fs::remove_dir_all(&d);
    }
}
