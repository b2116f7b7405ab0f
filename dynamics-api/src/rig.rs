//! What a rig has between the plant and the controller: a sample rate, encoders on every
//! joint (the controller reads angles, not velocities), a velocity estimator, a computation
//! delay, measurement noise, a lagging motor and the active joints' travel limits; from a
//! description's `[rig]` table or `--rig "rate=1000 encoder=2048 delay=1"`, both parsed here
//! into one [`Rig`].
//!
//! Conventions: angles in rad, positions of prismatic joints in m, the joints ordered as the
//! state of (18) (`q1..`, then `q2`); an encoder of `c` counts per revolution reads
//! `round(q / (2 pi / c)) 2 pi / c`, so its quantum is `2 pi / c` in the joint's unit (for a
//! prismatic joint: `c` counts per `2 pi` m).

use core::f64::consts::PI;

/// Most joints (active plus passive) a rig describes.
pub const MAX_JOINTS: usize = 9;

/// Most samples of computation delay.
pub const MAX_DELAY: u32 = 100;

/// The keys of a rig's text and of a description's `[rig]` table.
pub const KEYS: &[&str] = &[
    "rate",
    "encoder",
    "delay",
    "velocity",
    "cutoff",
    "noise",
    "motor_lag",
    "travel",
    "excite",
    "rollout",
    "late",
    "seed",
    "adapt",
];

/// The velocity estimate the controller works with.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Velocity {
    /// The plant's exact velocities (a tachometer on every joint; the simulator's ideal).
    Exact,
    /// The difference of successive angles over the sample period through a first-order
    /// low-pass of `cutoff` Hz (`v_k = a v_{k-1} + (1 - a) (q_k - q_{k-1}) / T`,
    /// `a = exp(-2 pi cutoff T)`).
    Difference {
        /// Cut-off frequency (Hz).
        cutoff: f64,
    },
    /// An observer on the controller's model: each period it predicts the angles and
    /// velocities from the model's accelerations under the torque that acts (the delayed
    /// command, the brake), then corrects both by the reading's residual `r`
    /// (`q += alpha r`, `qdot += beta r / T`, a double pole of the error at
    /// `exp(-2 pi bandwidth T)`). With the model right the estimate has no lag; the
    /// bandwidth sets how fast a model error or a disturbance is corrected.
    Observer {
        /// Bandwidth of the correction (Hz).
        bandwidth: f64,
    },
}

/// The default gain of the energy target's outer loop ([`Rig::adapt`]): on, since a rig's
/// model is never its plant (docs/guide/rig.md, "the energy target's outer loop").
pub const DEFAULT_ADAPT: f64 = 0.5;

/// The default cut-off of the filtered difference (Hz).
pub const DEFAULT_CUTOFF: f64 = 50.0;

/// The default bandwidth of the observer (Hz).
pub const DEFAULT_BANDWIDTH: f64 = 20.0;

/// A rig: sampling, sensors and actuators, and the limits the controller enforces.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rig {
    /// Controller rate (Hz).
    pub rate: f64,
    /// Encoder counts per revolution per joint (`q1..`, `q2`); `0` reads the exact angle.
    pub encoder: [u32; MAX_JOINTS],
    /// Samples of computation delay: the command computed from the reading at sample `k`
    /// acts from sample `k + delay`.
    pub delay: u32,
    /// The velocity estimator.
    pub velocity: Velocity,
    /// White noise on each angle reading, standard deviation in encoder counts (in units of
    /// `2 pi / 2048` on a joint without encoder).
    pub noise: f64,
    /// Time constant of a first-order lag between the commanded and the applied torque (s);
    /// `0` applies it at once.
    pub motor_lag: f64,
    /// Travel limits of the active joints, `(lower, upper)` per joint, in the joint's unit;
    /// `(-inf, inf)` is unlimited.
    pub travel: [(f64, f64); MAX_JOINTS],
    /// The excitation that leaves a resting equilibrium (see `controller::Controller`) is on.
    pub excite: bool,
    /// The rollout check of the basin switch runs inside `update` (a nested simulation:
    /// it allocates and is not bounded in time, so it is off on a rig by default).
    pub rollout: bool,
    /// A sample later than `late` periods after the previous one is a fault.
    pub late: f64,
    /// Seed of the angle noise's draws (a run is a pure function of it).
    pub seed: u64,
    /// Gain of the energy target's outer loop (`controller::realtime::adapt`, the paper's
    /// law only): after each swing through the upper half, the target moves by this times the model energy the
    /// swing lacked to reach the upright (or had in excess there); `0` keeps the paper's
    /// fixed target.
    pub adapt: f64,
}

impl Default for Rig {
    /// 1 kHz, exact angles and velocities, no delay, noise or lag, no limits; the excitation
    /// and the energy target's loop on.
    fn default() -> Self {
        Self {
            rate: 1000.0,
            encoder: [0; MAX_JOINTS],
            delay: 0,
            velocity: Velocity::Exact,
            noise: 0.0,
            motor_lag: 0.0,
            travel: [(f64::NEG_INFINITY, f64::INFINITY); MAX_JOINTS],
            excite: true,
            rollout: false,
            late: 1.5,
            seed: 0,
            adapt: DEFAULT_ADAPT,
        }
    }
}

/// The values of a per-joint list for `count` joints: one value for every joint, or one
/// each; `None` for any other length.
#[cfg(feature = "std")]
fn each(v: &str, count: usize) -> Option<Vec<&str>> {
    let vals: Vec<&str> = v.split(',').collect();
    match vals.len() {
        1 => Some(vec![vals[0]; count]),
        n if n == count => Some(vals),
        _ => None,
    }
}

/// A rig key with a bad value, or an unknown key: where and why.
#[cfg(feature = "std")]
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{origin}, column {column}: `{item}`: {why}")]
pub struct RigError {
    /// Where the text came from (`--rig`, or the description's `[rig]` table).
    pub origin: String,
    /// 1-based column of the item in the text.
    pub column: usize,
    /// The offending item.
    pub item: String,
    /// What is wrong, and what is allowed.
    pub why: String,
}

impl Rig {
    /// The quantum of joint `j`'s encoder (rad, or m), `0` when it reads exactly.
    pub fn quantum(&self, j: usize) -> f64 {
        match self.encoder.get(j) {
            Some(&c) if c > 0 => 2.0 * PI / c as f64,
            _ => 0.0,
        }
    }

    /// The sample period (s).
    pub fn period(&self) -> f64 {
        1.0 / self.rate
    }

    /// True when the controller reads the exact state (no encoder, exact velocities, no
    /// noise): what `--rate` alone gives.
    pub fn is_exact(&self) -> bool {
        self.encoder.iter().all(|&c| c == 0)
            && self.velocity == Velocity::Exact
            && self.noise == 0.0
    }
}

/// The parser (with the `std` feature).
#[cfg(feature = "std")]
impl Rig {
    /// Parses `key=value` items separated by spaces (values lists by commas) on top of
    /// `self`, for a system of `n_active` active joints; `origin` names the text in errors.
    pub fn parse_onto(
        mut self,
        text: &str,
        n_active: usize,
        origin: &str,
    ) -> Result<Self, RigError> {
        let joints = n_active + 1;
        let mut seen: Vec<&str> = Vec::new();
        let mut at = 0usize;
        for item in text.split(' ') {
            let column = at + 1;
            at += item.len() + 1;
            if item.is_empty() {
                continue;
            }
            let err = |why: String| RigError {
                origin: origin.to_string(),
                column,
                item: item.to_string(),
                why,
            };
            let Some((key, value)) = item.split_once('=') else {
                return Err(err(format!("not key=value (keys: {})", KEYS.join(", "))));
            };
            if seen.contains(&key) {
                return Err(err(format!("`{key}` is given twice")));
            }
            seen.push(key);
            let num = |v: &str, lo: f64, hi: f64, what: &str| -> Result<f64, RigError> {
                let x: f64 = v
                    .trim()
                    .parse()
                    .map_err(|_| err(format!("`{v}` is not a number ({what})")))?;
                if !x.is_finite() {
                    return Err(err(format!("`{v}` is not a finite number ({what})")));
                }
                if !(x >= lo && x <= hi) {
                    return Err(err(format!(
                        "{x} is out of range: {what} must be in [{lo}, {hi}]"
                    )));
                }
                Ok(x)
            };
            let flag = |v: &str| -> Result<bool, RigError> {
                match v {
                    "on" | "true" | "1" => Ok(true),
                    "off" | "false" | "0" => Ok(false),
                    _ => Err(err(format!("`{v}` is not on or off"))),
                }
            };
            match key {
                "rate" => self.rate = num(value, 1.0, 1e6, "the rate in Hz")?,
                "encoder" => {
                    let vals = each(value, joints).ok_or_else(|| {
                        err(format!(
                            "expected 1 or {joints} counts (one per joint: the active ones, then the passive one), got {}",
                            value.split(',').count()
                        ))
                    })?;
                    for (j, v) in vals.into_iter().enumerate() {
                        let c = num(v, 0.0, 1e9, "counts per revolution (0 reads exactly)")?;
                        if c.fract() != 0.0 {
                            return Err(err(format!("{c} counts is not a whole number")));
                        }
                        self.encoder[j] = c as u32;
                    }
                }
                "delay" => {
                    let d = num(value, 0.0, MAX_DELAY as f64, "samples of delay")?;
                    if d.fract() != 0.0 {
                        return Err(err(format!("{d} samples is not a whole number")));
                    }
                    self.delay = d as u32;
                }
                "velocity" => {
                    self.velocity = match value {
                        "exact" => Velocity::Exact,
                        "diff" | "difference" => Velocity::Difference {
                            cutoff: match self.velocity {
                                Velocity::Difference { cutoff } => cutoff,
                                _ => DEFAULT_CUTOFF,
                            },
                        },
                        "observer" => Velocity::Observer {
                            bandwidth: match self.velocity {
                                Velocity::Observer { bandwidth } => bandwidth,
                                _ => DEFAULT_BANDWIDTH,
                            },
                        },
                        _ => {
                            return Err(err(format!(
                                "`{value}` is not a velocity estimator (exact, diff, observer)"
                            )))
                        }
                    }
                }
                "cutoff" => {
                    let c = num(
                        value,
                        0.01,
                        1e5,
                        "the estimator's cut-off or bandwidth in Hz",
                    )?;
                    self.velocity = match self.velocity {
                        Velocity::Difference { .. } => Velocity::Difference { cutoff: c },
                        _ => Velocity::Observer { bandwidth: c },
                    };
                }
                "noise" => self.noise = num(value, 0.0, 1e3, "the angle noise in counts")?,
                "motor_lag" => {
                    self.motor_lag = num(value, 0.0, 10.0, "the motor's time constant in s")?
                }
                "late" => self.late = num(value, 1.0, 1e3, "periods before a sample is late")?,
                "excite" => self.excite = flag(value)?,
                "adapt" => {
                    self.adapt = num(value, 0.0, 1.0, "the energy target's adaptation gain")?
                }
                "seed" => {
                    self.seed = value
                        .parse()
                        .map_err(|_| err(format!("`{value}` is not a seed (a whole number)")))?
                }
                "rollout" => self.rollout = flag(value)?,
                "travel" => {
                    let vals = each(value, n_active).ok_or_else(|| {
                        err(format!(
                            "expected 1 or {n_active} limits lower:upper or free (one per active joint), got {}",
                            value.split(',').count()
                        ))
                    })?;
                    for (j, v) in vals.into_iter().enumerate() {
                        if v == "free" {
                            self.travel[j] = (f64::NEG_INFINITY, f64::INFINITY);
                            continue;
                        }
                        let Some((lo, hi)) = v.split_once(':') else {
                            return Err(err(format!("`{v}` is not lower:upper (or free)")));
                        };
                        let lo = num(lo, -1e6, 1e6, "a travel limit")?;
                        let hi = num(hi, -1e6, 1e6, "a travel limit")?;
                        if lo >= hi {
                            return Err(err(format!("lower {lo} is not below upper {hi}")));
                        }
                        self.travel[j] = (lo, hi);
                    }
                }
                _ => {
                    return Err(err(format!(
                        "unknown key `{key}` (keys: {})",
                        KEYS.join(", ")
                    )))
                }
            }
        }
        if seen.contains(&"encoder") && !seen.contains(&"velocity") && !seen.contains(&"cutoff") {
            // Encoders read angles only: the velocities are estimated unless asked otherwise.
            if self.velocity == Velocity::Exact {
                self.velocity = Velocity::Observer {
                    bandwidth: DEFAULT_BANDWIDTH,
                };
            }
        }
        Ok(self)
    }

    /// The `travel` item of `limits` (one per active joint, `None` for a free joint), in
    /// words [`Rig::parse_onto`] reads back exactly; `None` when no joint is limited.
    pub fn travel_item(limits: &[Option<(f64, f64)>]) -> Option<String> {
        if limits.iter().all(Option::is_none) {
            return None;
        }
        let each: Vec<String> = limits
            .iter()
            .map(|l| match l {
                Some((lo, hi)) => format!("{lo:?}:{hi:?}"),
                None => "free".to_string(),
            })
            .collect();
        Some(format!("travel={}", each.join(",")))
    }

    /// Parses `--rig` text onto the defaults.
    pub fn parse(text: &str, n_active: usize) -> Result<Self, RigError> {
        Self::default().parse_onto(text, n_active, "--rig")
    }
}
