//! What a sweep varies: axes over state components and physical parameters, named as in the
//! description, as grids or seeded Latin hypercube samples; a fixed plant mismatch; noise.

use crate::Error;
use dynamics_api::SystemInfo;

/// What an axis sets.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Target {
    /// A component of the initial state, in the order of (18).
    State(usize),
    /// A physical parameter of the plant (index into `SystemInfo::params`); the
    /// controller's model keeps the description's value.
    Param(usize),
}

/// One axis: `name=from:to:points`; a parameter's ends may be relative (`-20%:+20%`).
#[derive(Debug, Clone, PartialEq)]
pub struct Axis {
    /// The name as written.
    pub name: String,
    /// What it sets.
    pub target: Target,
    /// Ends (absolute values).
    pub from: f64,
    /// Upper end.
    pub to: f64,
    /// Grid points (ignored by sampled designs).
    pub points: usize,
}

impl Axis {
    /// The `i`-th grid value.
    pub fn grid_value(&self, i: usize) -> f64 {
        if self.points <= 1 {
            self.from
        } else {
            self.from + (self.to - self.from) * (i as f64 / (self.points - 1) as f64)
        }
    }
}

/// Names of the state components in the order of (18): coordinates, then `<name>_dot`.
pub fn state_names(info: &SystemInfo) -> Vec<String> {
    let mut q: Vec<String> = info.active.iter().map(|s| s.to_string()).collect();
    q.push(info.passive.to_string());
    let dots: Vec<String> = q.iter().map(|n| format!("{n}_dot")).collect();
    q.extend(dots);
    q
}

/// Half-widths of the region the results pages' sweeps cover around a start: the passive
/// angle within 0.1 rad of its start and its rate within 0.1 rad/s of its start.
pub const REGION: (f64, f64) = (0.1, 0.1);

/// The axes of [`REGION`] around `x0` (the state in the order of (18)), ends absolute: the
/// passive angle and the passive rate, as `--over "P=P0-0.1:P0+0.1 P_dot=V0-0.1:V0+0.1"`
/// writes them. `None` when `x0` is not a state of the system.
pub fn region_around(info: &SystemInfo, x0: &[f64]) -> Option<Vec<Axis>> {
    let names = state_names(info);
    let n = names.len();
    if x0.len() != n || n < 2 {
        return None;
    }
    let (angle, rate) = (n / 2 - 1, n - 1);
    Some(
        [(angle, REGION.0), (rate, REGION.1)]
            .into_iter()
            .map(|(k, h)| Axis {
                name: names[k].clone(),
                target: Target::State(k),
                from: x0[k] - h,
                to: x0[k] + h,
                points: 0,
            })
            .collect(),
    )
}

/// Axes as `--over` writes them (`name=from:to`, the points left out, the ends to 12
/// decimals: `-1.32`, not `-1.3199999999999998`), for the reports and the command line.
pub fn axes_text(axes: &[Axis]) -> String {
    let v = |x: f64| (x * 1e12).round() / 1e12;
    axes.iter()
        .map(|a| format!("{}={}:{}", a.name, v(a.from), v(a.to)))
        .collect::<Vec<_>>()
        .join(" ")
}

/// Resolves a name to a state component or a parameter.
pub fn target(info: &SystemInfo, name: &str) -> Result<Target, Error> {
    if let Some(i) = state_names(info).iter().position(|n| n == name) {
        return Ok(Target::State(i));
    }
    if let Some(i) = info.params.iter().position(|p| p.name == name) {
        return Ok(Target::Param(i));
    }
    Err(Error::Spec(format!(
        "unknown name `{name}` for {}: the state components are {} and the parameters {}",
        info.name,
        state_names(info).join(", "),
        info.params
            .iter()
            .map(|p| p.name)
            .collect::<Vec<_>>()
            .join(", ")
    )))
}

/// A number, or for a parameter a relative change `+10%` of `nominal`.
fn value(text: &str, nominal: Option<f64>, what: &str) -> Result<f64, Error> {
    let t = text.trim();
    let v = if let Some(p) = t.strip_suffix('%') {
        let nominal = nominal.ok_or_else(|| {
            Error::Spec(format!("{what}: `{t}`: a relative value needs a parameter"))
        })?;
        let r: f64 = p
            .parse()
            .map_err(|_| Error::Spec(format!("{what}: `{t}` is not a percentage")))?;
        nominal * (1.0 + r / 100.0)
    } else {
        t.parse()
            .map_err(|_| Error::Spec(format!("{what}: `{t}` is not a number")))?
    };
    if !v.is_finite() {
        return Err(Error::Spec(format!("{what}: `{t}` is not finite")));
    }
    Ok(v)
}

fn nominal(info: &SystemInfo, t: Target) -> Option<f64> {
    match t {
        Target::Param(i) => Some(info.params[i].default),
        Target::State(_) => None,
    }
}

/// Parses `--over "theta=-3.0:0.0:61 theta_dot=-2:2:41"`. With `sampled`, the points may be
/// left out (`theta=-3:0`).
pub fn parse_axes(info: &SystemInfo, text: &str, sampled: bool) -> Result<Vec<Axis>, Error> {
    let mut axes: Vec<Axis> = Vec::new();
    for item in text.split_whitespace() {
        let (name, range) = item
            .split_once('=')
            .ok_or_else(|| Error::Spec(format!("--over: `{item}` is not name=from:to:points")))?;
        let t = target(info, name)?;
        if axes.iter().any(|a| a.target == t) {
            return Err(Error::Spec(format!("--over: `{name}` appears twice")));
        }
        let parts: Vec<&str> = range.split(':').collect();
        let what = format!("--over {name}");
        let (from, to, points) = match parts.as_slice() {
            [a, b, n] => {
                let n: usize = n
                    .trim()
                    .parse()
                    .map_err(|_| Error::Spec(format!("{what}: `{n}` is not a number of points")))?;
                (a, b, n)
            }
            [a, b] if sampled => (a, b, 0),
            _ => {
                return Err(Error::Spec(format!(
                    "{what}: `{range}` is not from:to:points{}",
                    if sampled { " or from:to" } else { "" }
                )))
            }
        };
        if !sampled && !(1..=100_000).contains(&points) {
            return Err(Error::Spec(format!(
                "{what}: {points} points (1 to 100000)"
            )));
        }
        let nom = nominal(info, t);
        axes.push(Axis {
            name: name.to_string(),
            target: t,
            from: value(from, nom, &what)?,
            to: value(to, nom, &what)?,
            points,
        });
    }
    if axes.is_empty() {
        return Err(Error::Spec("--over: no axis given".into()));
    }
    Ok(axes)
}

/// Parses `--mismatch "m3=+10% m1=0.21"`: the plant's parameters (index, absolute value).
pub fn parse_mismatch(info: &SystemInfo, text: &str) -> Result<Vec<(usize, f64)>, Error> {
    let mut out = Vec::new();
    for item in text.split_whitespace() {
        let (name, v) = item
            .split_once('=')
            .ok_or_else(|| Error::Spec(format!("--mismatch: `{item}` is not name=value")))?;
        match target(info, name)? {
            Target::Param(i) => {
                let v = value(v, Some(info.params[i].default), "--mismatch")?;
                out.push((i, v));
            }
            Target::State(_) => {
                return Err(Error::Spec(format!(
                    "--mismatch: `{name}` is a state component, not a parameter"
                )))
            }
        }
    }
    Ok(out)
}

/// Parses `--noise "theta=0.01 theta_dot=0.05"`: standard deviations per state component.
pub fn parse_noise(info: &SystemInfo, text: &str) -> Result<Vec<f64>, Error> {
    let n = state_names(info).len();
    let mut std = vec![0.0; n];
    for item in text.split_whitespace() {
        let (name, v) = item
            .split_once('=')
            .ok_or_else(|| Error::Spec(format!("--noise: `{item}` is not name=std")))?;
        match target(info, name)? {
            Target::State(i) => {
                let v = value(v, None, "--noise")?;
                if v < 0.0 {
                    return Err(Error::Spec(format!("--noise {name}: {v} is negative")));
                }
                std[i] = v;
            }
            Target::Param(_) => {
                return Err(Error::Spec(format!(
                    "--noise: `{name}` is a parameter, not a state component"
                )))
            }
        }
    }
    Ok(std)
}

/// How the points are chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Design {
    /// The full grid, the last axis varying fastest.
    Grid,
    /// `n` points of a Latin hypercube over the axes' ranges, seeded.
    LatinHypercube {
        /// Number of points.
        n: usize,
    },
}

/// A 64-bit mix (SplitMix64 finalizer): every draw of a sweep is a pure function of the
/// sweep seed and indices, whatever the thread or shard that makes it.
pub fn mix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// A uniform draw in `[0, 1)` indexed by `(seed, a, b)`.
pub fn uniform(seed: u64, a: u64, b: u64) -> f64 {
    (mix(seed ^ mix(a ^ mix(b.wrapping_add(0x51)))) >> 11) as f64 / (1u64 << 53) as f64
}

/// The points of a design: one value per axis for each point.
pub fn points(axes: &[Axis], design: Design, seed: u64) -> Vec<Vec<f64>> {
    match design {
        Design::Grid => {
            let total: usize = axes.iter().map(|a| a.points).product();
            (0..total)
                .map(|mut k| {
                    let mut v = vec![0.0; axes.len()];
                    for (j, a) in axes.iter().enumerate().rev() {
                        v[j] = a.grid_value(k % a.points);
                        k /= a.points;
                    }
                    v
                })
                .collect()
        }
        Design::LatinHypercube { n } => {
            // Per axis, a seeded permutation of the n strata (sorting by hashed keys), and a
            // seeded position inside each stratum.
            let mut cols: Vec<Vec<f64>> = Vec::new();
            for (j, a) in axes.iter().enumerate() {
                let mut perm: Vec<usize> = (0..n).collect();
                perm.sort_by_key(|&i| mix(seed ^ mix((j as u64) << 32 ^ i as u64)));
                cols.push(
                    (0..n)
                        .map(|i| {
                            let u = (perm[i] as f64 + uniform(seed, j as u64, i as u64)) / n as f64;
                            a.from + (a.to - a.from) * u
                        })
                        .collect(),
                );
            }
            (0..n)
                .map(|i| cols.iter().map(|c| c[i]).collect())
                .collect()
        }
    }
}
