//! The ranges the simulation options must lie in, checked before any work, and the output
//! directory, checked before a run rather than after it.
//!
//! The bounds keep a run's work finite and its arithmetic in normal floating point: a rate
//! of `r` Hz is `r * t_end` sample instants, each at least one integrator step, and a gain
//! of 1e-320 (subnormal) makes every step about ten times slower without changing the law.

use crate::options::SimArgs;
use anyhow::{bail, Context, Result};
use std::path::Path;

/// Controller rate (Hz): from 1 Hz (one decision per second) to 100 kHz (10 us).
pub const RATE: (f64, f64) = (1.0, 1e5);
/// End time (s).
pub const T_END: (f64, f64) = (1e-6, 1e6);
/// Seconds simulated after the switch.
pub const HOLD: (f64, f64) = (0.0, 1e6);
/// Every entry of `--gains` (kp, kd, kc, ke) and of `--kdelta`.
pub const GAIN: (f64, f64) = controller::tune::GAIN_RANGE;
/// Torque limit, brake holding limit (N m) and brake release threshold (rad/s).
pub const TORQUE: (f64, f64) = (1e-9, 1e9);
/// The work cap, in integrator steps over the whole run.
pub const MAX_STEPS: (usize, usize) = (1, 100_000_000);
/// The scale-free switching rule's tolerances (`--switch-energy`, `--switch-angle`,
/// `--switch-q1`).
pub const TOLERANCE: (f64, f64) = (1e-12, 1e6);
/// `sweep --brake-delay` and `--brake-dwell` (s): from the braking decision to the brake
/// acting, and the brake's shortest engagement.
pub const BRAKE_DELAY: (f64, f64) = (0.0, 1e3);
/// `--damped-law` (rad/s or m/s): the active speed above which the passive joint's loss is
/// routed through the active joints.
pub const DAMPED_SPEED: (f64, f64) = (1e-9, 1e6);
/// `--brake-time` (s): the brake's time constant.
pub const BRAKE_TIME: (f64, f64) = (1e-9, 1e3);
/// Runs of one sweep (starts times laws): `runs.csv` stays under its 1 GiB read limit and the
/// starts' table in memory under about 100 MB per axis.
pub const MAX_RUNS: usize = sweep::MAX_RUNS;
/// `--basin-samples`: the basin estimate's boundary samples (plus half as many inside), each
/// simulated at every level tried (up to 54), so its cost grows linearly with them: the
/// default 512 takes about 0.8 s for the rotary pendulum, the cap about 15 s (issue 31,
/// item 8: 100,000 was accepted).
pub const BASIN_SAMPLES: (usize, usize) = (1, 10_000);
/// Worker threads of `sweep` and `tune`.
pub const MAX_THREADS: usize = 1024;
/// Rows per appended chunk of `sweep`.
pub const CHUNK: (usize, usize) = (1, 100_000);
/// `tune --spread` (rad, rad/s): the perturbations' standard deviation.
pub const SPREAD: (f64, f64) = (0.0, 10.0);
/// `tune --starts`: perturbed starts, each simulated for every candidate.
pub const MAX_STARTS: usize = 1_000;

/// `Ok` when `v` is in `[lo, hi]`, else an error naming the option and the range.
pub fn within(option: &str, v: f64, (lo, hi): (f64, f64)) -> Result<()> {
    if v.is_finite() && lo <= v && v <= hi {
        Ok(())
    } else {
        bail!("{option} {v:?}: out of range, must be in [{lo:?}, {hi:?}]")
    }
}

/// Checks the range of every numeric simulation option (not the gains' text, see
/// [`within`] and `setup`).
pub fn check(a: &SimArgs) -> Result<()> {
    if let Some(r) = a.rate {
        within("--rate", r, RATE)?;
    }
    if let Some(t) = a.t_end {
        within("--t-end", t, T_END)?;
    }
    within("--hold", a.hold, HOLD)?;
    count("--basin-samples", a.basin_samples, BASIN_SAMPLES)?;
    if let Some(l) = a.torque_limit {
        within("--torque-limit", l, TORQUE)?;
    }
    within("--brake-limit", a.brake_limit, TORQUE)?;
    within("--mu", a.mu, TORQUE)?;
    for k in a.kdelta.iter().flatten() {
        within("--kdelta", *k, GAIN)?;
    }
    for (option, v) in [
        ("--switch-energy", a.tolerances.switch_energy),
        ("--switch-angle", a.tolerances.switch_angle),
        ("--switch-q1", a.tolerances.switch_q1),
    ] {
        if let Some(v) = v {
            within(option, v, TOLERANCE)?;
        }
    }
    if !(MAX_STEPS.0..=MAX_STEPS.1).contains(&a.max_steps) {
        bail!(
            "--max-steps {}: out of range, must be in [{}, {}]",
            a.max_steps,
            MAX_STEPS.0,
            MAX_STEPS.1
        );
    }
    Ok(())
}

/// `Ok` when the count `v` is in `[lo, hi]`, else an error naming the option and the range.
pub fn count(option: &str, v: usize, (lo, hi): (usize, usize)) -> Result<()> {
    if (lo..=hi).contains(&v) {
        Ok(())
    } else {
        bail!("{option} {v}: out of range, must be in [{lo}, {hi}]")
    }
}

/// Makes `dir` (with its parents) and checks that a file can be written in it, so that a bad
/// `--out` fails before the run; a linked folder is refused (see `safe_io::ensure_dir`).
pub fn out_dir(dir: &Path) -> Result<()> {
    safe_io::ensure_dir(dir).with_context(|| format!("--out {}", dir.display()))?;
    let probe = tempfile_probe(dir)
        .with_context(|| format!("--out {}: cannot write in the directory", dir.display()))?;
    let _ = std::fs::remove_file(&probe);
    Ok(())
}

/// Creates an empty file of a fresh name in `dir` (never an existing one or a link).
fn tempfile_probe(dir: &Path) -> std::io::Result<std::path::PathBuf> {
    let probe = dir.join(format!(".underactuated-write-test-{}", std::process::id()));
    std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(&probe)?;
    Ok(probe)
}

/// Checks that a file can be created at `path` (its directory exists or can be made and is not
/// a link, and the path is not a link, folder or other non-regular file), before the run.
pub fn out_file(option: &str, path: &Path) -> Result<()> {
    if let Ok(m) = std::fs::symlink_metadata(path) {
        if m.file_type().is_symlink() {
            bail!(
                "{option} {}: is a symbolic link; refusing to write through it",
                path.display()
            );
        }
        if m.is_dir() {
            bail!("{option} {}: is a directory", path.display());
        }
        if !m.is_file() {
            bail!("{option} {}: is not a regular file", path.display());
        }
    }
    if let Some(parent) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
        safe_io::ensure_dir(parent)
            .with_context(|| format!("{option} {}: cannot create its folder", path.display()))?;
    }
    Ok(())
}

/// True when `a` and `b` name one existing file (the same device and inode on Unix, else the
/// same canonical path): an output that would replace an input.
pub fn same_file(a: &Path, b: &Path) -> bool {
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        if let (Ok(x), Ok(y)) = (std::fs::metadata(a), std::fs::metadata(b)) {
            return x.dev() == y.dev() && x.ino() == y.ino();
        }
        false
    }
    #[cfg(not(unix))]
    {
        matches!((a.canonicalize(), b.canonicalize()), (Ok(x), Ok(y)) if x == y)
    }
}

#[cfg(test)]
mod tests {
    /// A description holds no gain `--gains` refuses: the two ranges are one.
    #[test]
    fn the_description_and_command_line_gain_ranges_agree() {
        assert_eq!(super::GAIN, dynamics_gen::desc::GAIN_RANGE);
    }
}
