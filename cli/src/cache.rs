//! The basin estimates ([`controller::roa`]) cached on disk, keyed by a hash of everything
//! that decides them: the dynamics at fixed states, the parameters, the linear law, `S`, the
//! torque limit, the estimate's options, and the build (the executable's size and modification
//! time: a rebuilt binary estimates afresh, since the estimate depends on the simulator's
//! code). The directory is `$UNDERACTUATED_CACHE`, else
//! `$CARGO_TARGET_DIR/basin-cache`, else `target/basin-cache` when `./target` is a directory;
//! otherwise nothing is cached. A cache file is read only when it is a regular file of at most
//! 64 KiB, and written to a fresh temporary file renamed into place (never through a link).

use anyhow::Result;
use controller::roa::{self, Estimate, Options};
use controller::{Basin, LevelSet, LinearLaw};
use dynamics_api::{System, Vector};
use nalgebra::DMatrix;
use serde_json::json;
use std::io::{Read, Write};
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
    if let Some(d) = std::env::var_os("UNDERACTUATED_CACHE") {
        return Some(PathBuf::from(d));
    }
    if let Some(d) = std::env::var_os("CARGO_TARGET_DIR") {
        return Some(PathBuf::from(d).join("basin-cache"));
    }
    let t = PathBuf::from("target");
    std::fs::symlink_metadata(&t)
        .is_ok_and(|m| m.is_dir())
        .then(|| t.join("basin-cache"))
}

fn key<const N: usize, S: System<N>>(
    s: &S,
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
    k.bytes(b"roa-3");
    // The build that estimates: the estimate depends on the simulator's code, which no input
    // above captures (a basin cached by an older build once gave the rotary pendulum's Figs.
    // 5-6 runs a switch 2.2 s later than a fresh estimate).
    k.bytes(&build_id().unwrap_or(0).to_le_bytes());
    k.0
}

/// The running executable's size and modification time (nanoseconds), hashed; a rebuilt
/// binary has a new one. `None` when the platform cannot tell (then nothing is cached).
fn build_id() -> Option<u64> {
    static ID: std::sync::OnceLock<Option<u64>> = std::sync::OnceLock::new();
    *ID.get_or_init(|| {
        let exe = std::env::current_exe().ok()?;
        let m = std::fs::metadata(exe).ok()?;
        let t = m
            .modified()
            .ok()?
            .duration_since(std::time::UNIX_EPOCH)
            .ok()?;
        let mut k = Key::new();
        k.bytes(&m.len().to_le_bytes());
        k.bytes(&t.as_nanos().to_le_bytes());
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

fn write(dir: &std::path::Path, name: &str, v: &serde_json::Value) -> std::io::Result<()> {
    std::fs::create_dir_all(dir)?;
    if !std::fs::symlink_metadata(dir)?.is_dir() {
        return Err(std::io::Error::other("cache directory is not a directory"));
    }
    let tmp = dir.join(format!(".{name}.{}.tmp", std::process::id()));
    let mut f = std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(&tmp)?;
    f.write_all(v.to_string().as_bytes())?;
    f.sync_all()?;
    std::fs::rename(&tmp, dir.join(name))
}

/// The basin of `law` (cost matrix `cost`) under `limit`: from the cache when it holds this
/// exact problem, else estimated (and cached). The flag is true on a cache hit.
pub fn basin<const N: usize, S: System<N> + Sync>(
    s: &S,
    ls: &LevelSet<N>,
    law: &LinearLaw<N>,
    cost: &DMatrix<f64>,
    limit: Option<f64>,
    opts: &Options,
) -> Result<(Estimate<N>, bool)> {
    let k = key(s, law, cost, limit, opts);
    let name = format!("basin-{k:016x}.json");
    let dir = dir();
    if let Some(v) = dir.as_ref().and_then(|d| read(&d.join(&name))) {
        let num = |f: &str| v.get(f).and_then(|x| x.as_f64());
        let rho = num("rho").filter(|r| r.is_finite() && *r > 0.0);
        if let (Some(rho), Some(samples), Some(levels), Some(sims), Some(h), Some(secs)) = (
            rho,
            num("samples"),
            num("levels"),
            num("simulations"),
            num("horizon"),
            num("seconds"),
        ) {
            let limited_by = match v.get("limited_by").and_then(|x| x.as_str()) {
                Some("simulation") => "simulation",
                _ => "angle",
            };
            let rho_decrease = num("rho_decrease").filter(|r| r.is_finite() && *r >= 0.0);
            return Ok((
                Estimate {
                    basin: Basin::new(law.x_eq, cost, rho)?,
                    rho_decrease: rho_decrease.unwrap_or(0.0),
                    samples: samples as usize,
                    levels: levels as usize,
                    simulations: sims as usize,
                    horizon: h,
                    seconds: secs,
                    limited_by,
                },
                true,
            ));
        }
    }
    let est = roa::estimate(s, ls, law, cost, limit, opts)?;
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
