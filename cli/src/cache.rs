//! The basin estimates ([`controller::roa`]) cached on disk, keyed by a hash of everything
//! that decides them: the dynamics at fixed states, the parameters, the linear law, `S`, the
//! torque limit, the estimate's options, and the build (a hash of the running executable's
//! contents: a rebuilt binary estimates afresh, since the estimate depends on the simulator's
//! code, and two builds that happen to share a size and a modification time still differ).
//! The directory is `$UNDERACTUATED_CACHE`, else `$CARGO_TARGET_DIR/basin-cache`, else
//! `target/basin-cache` when `./target` is a directory; otherwise nothing is cached. A cache
//! folder that is a symbolic link (or not a folder) is neither read nor written. A cache file
//! is read only when it is a regular file of at most 64 KiB whose numbers are ones the
//! estimate can produce for this problem ([`controller::roa::range`]: `rho` within its 16
//! decades below the angle cap, the horizon the estimate's own, the counts within their
//! caps); it is written to a fresh temporary file renamed into place (never through a link).

use anyhow::Result;
use controller::roa::{self, Estimate, Options};
use controller::{Basin, LevelSet, LinearLaw};
use dynamics_api::{System, Vector};
use nalgebra::DMatrix;
use serde_json::json;
use std::io::Read;
use std::path::PathBuf;

/// 64-bit FNV-1a over the bits of the numbers (a cache key, not a security boundary).
struct Key(u64);

impl Key {
    fn new() -> Self {
        Key(0xcbf2_9ce4_8422_2325)
    }
    fn bytes(&mut self, b: &[u8]) {
        for &x in b {
            self.0 ^= x as u64;
            self.0 = self.0.wrapping_mul(0x0100_0000_01b3);
        }
    }
    fn f(&mut self, v: f64) {
        self.bytes(&v.to_bits().to_le_bytes());
    }
}

fn dir() -> Option<PathBuf> {
    build_id()?;
    let d = if let Some(d) = std::env::var_os("UNDERACTUATED_CACHE") {
        PathBuf::from(d)
    } else if let Some(d) = std::env::var_os("CARGO_TARGET_DIR") {
        PathBuf::from(d).join("basin-cache")
    } else {
        let t = PathBuf::from("target");
        if !std::fs::symlink_metadata(&t).is_ok_and(|m| m.is_dir()) {
            return None;
        }
        t.join("basin-cache")
    };
    // Never read through a linked cache folder (a link's own metadata is not a folder's).
    match std::fs::symlink_metadata(&d) {
        Ok(m) if !m.is_dir() => None,
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => None,
        _ => Some(d),
    }
}

fn key<const N: usize, S: System<N>>(
    s: &S,
    plants: &[S],
    law: &LinearLaw<N>,
    cost: &DMatrix<f64>,
    limit: Option<f64>,
    opts: &Options,
) -> u64 {
    let mut k = Key::new();
    k.bytes(s.info().name.as_bytes());
    k.bytes(&(N as u64).to_le_bytes());
    for p in s.parameters() {
        k.f(p);
    }
    // The dynamics themselves at a few fixed states about the upright.
    for j in 0..4 {
        let d = 0.1 * (j as f64 + 1.0);
        let q1 = law.x_eq.q1.map(|v| v + d);
        let t = s.terms(&q1, law.x_eq.q2 - d, &Vector::repeat(d), 2.0 * d);
        t.m11.iter().chain(t.b.iter()).for_each(|v| k.f(*v));
        t.m12.iter().chain(t.h1.iter()).for_each(|v| k.f(*v));
        [t.m22, t.h2, t.energy].iter().for_each(|v| k.f(*v));
    }
    law.k.iter().chain(cost.iter()).for_each(|v| k.f(*v));
    law.x_eq.to_vec().iter().for_each(|v| k.f(*v));
    law.u_eq.iter().for_each(|v| k.f(*v));
    k.f(limit.unwrap_or(f64::INFINITY));
    k.bytes(&(opts.boundary as u64).to_le_bytes());
    k.bytes(&(opts.interior as u64).to_le_bytes());
    k.bytes(&opts.seed.to_le_bytes());
    k.f(opts.horizon.unwrap_or(-1.0));
    k.bytes(&(opts.bisections as u64).to_le_bytes());
    k.f(opts.lost_ratio);
    k.bytes(&[u8::from(opts.dissipation)]);
    opts.travel.iter().for_each(|(lo, hi)| {
        k.f(*lo);
        k.f(*hi);
    });
    k.bytes(&(plants.len() as u64).to_le_bytes());
    plants
        .iter()
        .flat_map(|p| p.parameters())
        .for_each(|v| k.f(v));
    k.f(opts.budget);
    // The plant's damping and friction (not in the terms above).
    if let Some(d) = s.dissipation() {
        d.damping_q1
            .iter()
            .chain(d.friction_q1.iter())
            .for_each(|v| k.f(*v));
        k.f(d.damping_q2);
        k.f(d.friction_q2);
    }
    // The estimate's own version: bump when roa's checks change.
    k.bytes(b"roa-4");
    // The build that estimates: the estimate depends on the simulator's code, which no input
    // above captures (a basin cached by an older build once gave the rotary pendulum's Figs.
    // 5-6 runs a switch 2.2 s later than a fresh estimate).
    k.bytes(&build_id().unwrap_or(0).to_le_bytes());
    k.0
}

/// A hash of the running executable's contents (64-bit FNV-1a over its 8-byte words, then its
/// length); a rebuilt binary has a new one. `None` when it cannot be read (then nothing is
/// cached). Computed once per process, only when a basin is looked up (about 0.1 s for a
/// 100 MB binary).
fn build_id() -> Option<u64> {
    static ID: std::sync::OnceLock<Option<u64>> = std::sync::OnceLock::new();
    *ID.get_or_init(|| {
        let exe = std::env::current_exe().ok()?;
        let mut f = std::fs::File::open(exe).ok()?;
        if !f.metadata().ok()?.is_file() {
            return None;
        }
        let mut h: u64 = 0xcbf2_9ce4_8422_2325;
        let mut len: u64 = 0;
        let mut buf = vec![0u8; 1 << 20];
        let mut tail = Vec::with_capacity(8);
        loop {
            let n = f.read(&mut buf).ok()?;
            if n == 0 {
                break;
            }
            len += n as u64;
            tail.extend_from_slice(&buf[..n]);
            let whole = tail.len() / 8 * 8;
            for w in tail[..whole].chunks_exact(8) {
                h ^= u64::from_le_bytes(w.try_into().expect("8 bytes"));
                h = h.wrapping_mul(0x0100_0000_01b3);
            }
            tail.drain(..whole);
        }
        let mut k = Key(h);
        k.bytes(&tail);
        k.bytes(&len.to_le_bytes());
        Some(k.0)
    })
}

fn read(path: &std::path::Path) -> Option<serde_json::Value> {
    let m = std::fs::symlink_metadata(path).ok()?;
    if !m.is_file() || m.len() > 64 * 1024 {
        return None;
    }
    let mut text = String::new();
    std::fs::File::open(path)
        .ok()?
        .take(64 * 1024)
        .read_to_string(&mut text)
        .ok()?;
    serde_json::from_str(&text).ok()
}

fn write(dir: &std::path::Path, name: &str, v: &serde_json::Value) -> Result<()> {
    // A link at the name is removed (the link, never its target) and the estimate written in
    // its place; a linked folder or a non-file at the name is refused by `safe_io`.
    let path = dir.join(name);
    if std::fs::symlink_metadata(&path).is_ok_and(|m| m.file_type().is_symlink()) {
        std::fs::remove_file(&path)?;
    }
    safe_io::write(&path, v.to_string().as_bytes())?;
    Ok(())
}

/// The cached estimate `v` when its numbers are ones [`roa::estimate`] can produce for this
/// problem (`range`), else `None` (estimated afresh).
fn validated<const N: usize>(
    v: &serde_json::Value,
    range: &roa::Range,
    law: &LinearLaw<N>,
    cost: &DMatrix<f64>,
) -> Option<Estimate<N>> {
    let num = |f: &str| {
        v.get(f)
            .and_then(|x| x.as_f64())
            .filter(|x| x.is_finite() && *x >= 0.0)
    };
    let count = |f: &str, cap: usize| {
        v.get(f)
            .and_then(|x| x.as_u64())
            .filter(|&x| x <= cap as u64)
            .map(|x| x as usize)
    };
    let (lo, hi) = range.rho;
    let rho = num("rho").filter(|r| *r > 0.0 && *r >= lo * (1.0 - 1e-9) && *r <= hi)?;
    let rho_decrease = num("rho_decrease").filter(|r| *r <= rho)?;
    // The horizon is the estimate's own, to the last digits JSON keeps.
    let horizon = num("horizon").filter(|h| (h - range.horizon).abs() <= 1e-12 * range.horizon)?;
    let samples = count("samples", range.samples).filter(|&s| s == range.samples)?;
    let levels = count("levels", range.levels).filter(|&l| l >= 1)?;
    let simulations = count("simulations", range.samples.saturating_mul(range.levels))?;
    let seconds = num("seconds")?;
    let limited_by = match v.get("limited_by").and_then(|x| x.as_str())? {
        "simulation" => "simulation",
        "angle" => "angle",
        "budget" => "budget",
        _ => return None,
    };
    Some(Estimate {
        basin: Basin::new(law.x_eq, cost, rho).ok()?,
        rho_decrease,
        samples,
        levels,
        simulations,
        horizon,
        seconds,
        limited_by,
    })
}

/// The basin of `law` (cost matrix `cost`) under `limit`, its samples on `plants` (the model
/// when empty): from the cache when it holds this exact problem, else estimated (and cached). The flag is true on a cache hit.
pub fn basin<const N: usize, S: System<N> + Sync>(
    s: &S,
    plants: &[S],
    ls: &LevelSet<N>,
    law: &LinearLaw<N>,
    cost: &DMatrix<f64>,
    limit: Option<f64>,
    opts: &Options,
) -> Result<(Estimate<N>, bool)> {
    let k = key(s, plants, law, cost, limit, opts);
    let name = format!("basin-{k:016x}.json");
    let dir = dir();
    if let Some(v) = dir.as_ref().and_then(|d| read(&d.join(&name))) {
        let range = roa::range(s, plants, law, cost, opts)?;
        if let Some(est) = validated(&v, &range, law, cost) {
            return Ok((est, true));
        }
    }
    let est = roa::estimate_on(s, plants, ls, law, cost, limit, opts)?;
    if let Some(d) = &dir {
        let v = json!({
            "rho": est.basin.rho,
            "rho_decrease": est.rho_decrease,
            "samples": est.samples,
            "levels": est.levels,
            "simulations": est.simulations,
            "horizon": est.horizon,
            "seconds": est.seconds,
            "limited_by": est.limited_by,
        });
        // A cache that cannot be written costs time, not correctness.
        let _ = write(d, &name, &v);
    }
    Ok((est, false))
}
