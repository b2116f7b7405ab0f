//! What a run is given besides the system and the initial state: the swing-up law, the
//! catch, measurement noise, and the [`Config`] that holds them with the brake, the limits,
//! the guards and the integrator's options.

use crate::brake::Brake;
use crate::dopri::Options;
use crate::state::State;
use crate::switch::{LinearLaw, SwitchRule};
use crate::Error;
use std::f64::consts::PI;

/// The swing-up law (defined in the real-time core).
pub use underactuated_rt::SwingLaw;

/// The linear law at the top and when to switch to it.
#[derive(Debug, Clone, PartialEq)]
pub struct Catch<const N: usize> {
    /// The linear law.
    pub law: LinearLaw<N>,
    /// The switching rule.
    pub rule: SwitchRule<N>,
}

/// Measurement noise on the state the controller sees (sampled-data control only): at the
/// `k`-th sample instant the controller sees `x + std .* n_k`, `n_k` standard normal, a pure
/// function of `(seed, k, component)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Noise<const N: usize> {
    /// Standard deviation per state component, in the order of (18).
    pub std: State<N>,
    /// Seed of the draws.
    pub seed: u64,
}

/// SplitMix64: a counter-based hash, so a draw depends on its seed and indices only (not on
/// which runs came before it on a thread).
fn splitmix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// A standard normal draw indexed by `(seed, k, i)` (Box-Muller on two hashed uniforms).
pub fn normal_draw(seed: u64, k: u64, i: u64) -> f64 {
    let base = splitmix(seed ^ splitmix(k.wrapping_mul(0x1000_0000_01b3) ^ (i << 1)));
    let u1 = ((splitmix(base) >> 11) as f64 + 0.5) / (1u64 << 53) as f64;
    let u2 = (splitmix(base ^ 0x5bd1_e995) >> 11) as f64 / (1u64 << 53) as f64;
    (-2.0 * u1.ln()).sqrt() * (2.0 * PI * u2).cos()
}

/// A uniform draw in `[0, 1)` indexed by `(seed, k, i)`, a pure function of them.
pub fn uniform_draw(seed: u64, k: u64, i: u64) -> f64 {
    let base = splitmix(seed ^ splitmix(k.wrapping_mul(0x1000_0000_01b3) ^ (i << 1) ^ 1));
    (splitmix(base) >> 11) as f64 / (1u64 << 53) as f64
}

impl<const N: usize> Noise<N> {
    /// The noise added at sample instant `k`.
    pub fn at(&self, k: u64) -> State<N> {
        let mut i = 0u64;
        let mut draw = |sd: f64| {
            i += 1;
            if sd == 0.0 {
                0.0
            } else {
                sd * normal_draw(self.seed, k, i)
            }
        };
        State::new(
            self.std.q1.map(&mut draw),
            draw(self.std.q2),
            self.std.q1dot.map(&mut draw),
            draw(self.std.q2dot),
        )
    }
}

/// Everything a run needs besides the system and the initial state.
#[derive(Debug, Clone, PartialEq)]
pub struct Config<const N: usize> {
    /// Swing-up law.
    pub swing: SwingLaw<N>,
    /// Brake model (ignored by the Fantoni-Lozano law).
    pub brake: Brake,
    /// Seconds from the braking decision to the brake acting (the jump, or engaging); the
    /// motor law stays on meanwhile.
    pub brake_delay: f64,
    /// Shortest engagement of a non-ideal brake (s): once engaged it holds at least this
    /// long, then releases at `|q1dot| <= mu`. `0` is the paper's literal rule (release as
    /// soon as `|q1dot| <= mu`), under which the arm leaves each braking still moving at `mu`
    /// and `V` stalls short of the level set (Figs. 5 and 6 are not reproduced, see
    /// `docs/results/paper.md`); the default, 0.04 s, is the rig's average braking (Sect. 6.3).
    pub brake_dwell: f64,
    /// Linear law at the top, if any.
    pub catch: Option<Catch<N>>,
    /// Symmetric limit on each motor torque.
    pub torque_limit: Option<f64>,
    /// Controller rate in Hz (zero-order hold); `None` for continuous-time control.
    pub rate: Option<f64>,
    /// Measurement noise on the whole state (needs `rate`; with a rig whose velocities are
    /// estimated, on the angles only).
    pub noise: Option<Noise<N>>,
    /// The rig between the plant and the controller: encoders, velocity estimate, delay,
    /// motor lag, travel limits and faults ([`crate::realtime::Rig`]); needs `rate` equal to
    /// its rate. `None` reads the exact (or noisy) state.
    pub rig: Option<crate::realtime::Rig>,
    /// End time.
    pub t_end: f64,
    /// Time to keep simulating after the switch (the run ends at `min(t_end, t_switch + hold)`).
    pub hold: f64,
    /// Level of `V` whose first crossing is reported as `t_level_set`.
    pub level: f64,
    /// Integrator options.
    pub solver: Options,
    /// Points at which each step's interpolant is sampled for events.
    pub samples_per_step: usize,
    /// Zeno guard: most discrete events allowed within `zeno_window`.
    pub zeno_max_jumps: usize,
    /// Zeno guard window (s).
    pub zeno_window: f64,
    /// Keep every sample and event in the [`crate::Run`]; `false` keeps only the numbers of its
    /// [`crate::record::Stats`] (what a sweep needs), so a run allocates nothing per step.
    pub record: bool,
    /// Most samples recorded (with [`Config::record`]); one more stops the run with
    /// [`Error::TooManySamples`].
    pub max_samples: usize,
    /// After the switch, a state whose basin cost exceeds `lost_ratio rho` (the catch rule's
    /// basin) ends the run as [`crate::End::Lost`]; without a basin, a passive angle more than
    /// `pi/2` from the upright does.
    pub lost_ratio: f64,
    /// After the switch, a passive angle farther than this from the upright (rad) ends the run
    /// as [`crate::End::Lost`] as well; `f64::INFINITY` does not check (the default).
    pub lost_angle: f64,
    /// Largest `|E - Edes|` (J) of the plant before the run ends as [`crate::End::Diverged`];
    /// `None` does not check ([`energy_bound`] gives the default from the system's scale).
    pub energy_bound: Option<f64>,
    /// The plant's damping and friction ([`dynamics_api::System::dissipation`]) act; `false` runs the
    /// conservative plant.
    pub dissipation: bool,
    /// The motor adds `D1 q1dot` (the model's active damping) to the law's torque.
    pub compensate_damping: bool,
    /// The swing law on the model's dissipation ([`crate::damped`]); `None` keeps the paper's
    /// conservative law. It includes the active damping, so it supersedes
    /// [`Config::compensate_damping`].
    pub damped_law: Option<crate::damped::DampedLaw>,
}

/// The default physical bound of a run: `|E - Edes| <= 100 max(E_swing, |E(x0) - Edes|)`,
/// where `E_swing = Edes - min F` is the energy of the swing-up. Kinetic energy, and so every
/// speed, is bounded with it; a run past it is a runaway, not a swing-up.
pub fn energy_bound(e_swing: f64, e0_error: f64) -> f64 {
    100.0 * e_swing.abs().max(e0_error.abs())
}

impl<const N: usize> Config<N> {
    /// Defaults around a swing law: ideal brake, no catch, no limit, continuous control.
    pub fn new(swing: SwingLaw<N>, t_end: f64) -> Self {
        Self {
            swing,
            brake: Brake::Ideal,
            brake_delay: 0.0,
            brake_dwell: 0.04,
            catch: None,
            torque_limit: None,
            rate: None,
            noise: None,
            rig: None,
            t_end,
            hold: 5.0,
            level: 0.05,
            solver: Options::default(),
            samples_per_step: 8,
            zeno_max_jumps: 200,
            zeno_window: 0.01,
            record: true,
            max_samples: 2_000_000,
            lost_ratio: 2.0,
            lost_angle: f64::INFINITY,
            energy_bound: None,
            dissipation: true,
            compensate_damping: false,
            damped_law: None,
        }
    }

    pub(crate) fn validate(&self) -> Result<(), Error> {
        let pos = crate::positive;
        pos("t_end", self.t_end)?;
        pos("zeno_window", self.zeno_window)?;
        pos("lost ratio", self.lost_ratio)?;
        if self.lost_angle.is_nan() || self.lost_angle <= 0.0 {
            return Err(Error::BadParameter {
                name: "lost angle",
                value: self.lost_angle,
                why: "must be > 0 (infinity does not check)",
            });
        }
        if let Some(b) = self.energy_bound {
            pos("energy bound", b)?;
        }
        if let Some(l) = self.torque_limit {
            pos("torque limit", l)?;
        }
        if let Some(r) = self.rate {
            pos("controller rate", r)?;
        }
        if let Some(l) = self.damped_law {
            pos("damped law's speed", l.speed)?;
        }
        for (name, v) in [
            ("hold", self.hold),
            ("brake delay", self.brake_delay),
            ("brake dwell", self.brake_dwell),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(Error::BadParameter {
                    name,
                    value: v,
                    why: "must be finite and >= 0",
                });
            }
        }
        if let Some(n) = &self.noise {
            if let Some(v) = n
                .std
                .to_vec()
                .into_iter()
                .find(|v| !(v.is_finite() && *v >= 0.0))
            {
                return Err(Error::BadParameter {
                    name: "noise standard deviation",
                    value: v,
                    why: "must be finite and >= 0",
                });
            }
            if self.rate.is_none() {
                return Err(Error::BadParameter {
                    name: "noise standard deviation",
                    value: n.std.max_abs(),
                    why: "measurement noise needs sampled-data control (a controller rate)",
                });
            }
        }
        if let Some(r) = &self.rig {
            if self.rate != Some(r.rate) {
                return Err(Error::BadParameter {
                    name: "controller rate",
                    value: self.rate.unwrap_or(f64::NAN),
                    why: "a rig needs the run's rate equal to its own",
                });
            }
        }
        self.brake.validate()?;
        self.solver.validate()
    }
}
