//! The record of a run: its modes, events and samples, the statistics gathered on the way,
//! and the summary that reports and sweeps read.

use crate::state::State;
use crate::switch::SwitchRule;
use dynamics_api::Vector;

/// Discrete mode of the hybrid system (defined in the real-time core).
pub use underactuated_rt::Mode;

/// A discrete event.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EventKind {
    /// Ideal impulsive braking (17), `x` in `Z1`.
    Braking,
    /// Non-ideal brake engaged (`x` in `Z1`).
    BrakeEngage,
    /// Non-ideal brake released (`|q1dot| <= mu`).
    BrakeRelease,
    /// Reset `q2 -> q2 + 2 pi` at `q2 = -3 pi/2` (`Z2`).
    ResetUp,
    /// Reset `q2 -> q2 - 2 pi` at `q2 = pi/2` (`Z3`).
    ResetDown,
    /// Switch to the linear law.
    Switch,
}

impl EventKind {
    /// Name for logs and CSV files.
    pub fn name(&self) -> &'static str {
        match self {
            EventKind::Braking => "braking",
            EventKind::BrakeEngage => "brake-engage",
            EventKind::BrakeRelease => "brake-release",
            EventKind::ResetUp => "reset+2pi",
            EventKind::ResetDown => "reset-2pi",
            EventKind::Switch => "switch",
        }
    }
}

/// How a run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum End {
    /// At its end time, or `hold` seconds after the switch.
    Completed,
    /// After the switch, the state left the catch's basin by more than
    /// [`crate::Config::lost_ratio`] (or, without a basin, the passive angle fell more than
    /// `pi/2` from the upright): the linear law lost it, and the run stopped there.
    Lost,
    /// The state passed the physical bounds of [`crate::Config::energy_bound`] (a runaway),
    /// and the run stopped there.
    Diverged,
    /// The controller on a rig ([`crate::realtime::Controller`]) latched a fault and went
    /// to its safe state, and the run stopped there.
    Fault(crate::realtime::FaultKind),
}

impl End {
    /// Name for reports and CSV files.
    pub fn name(&self) -> &'static str {
        match self {
            End::Completed => "completed",
            End::Lost => "lost",
            End::Diverged => "diverged",
            End::Fault(k) => k.outcome(),
        }
    }
}

/// One entry of the event list.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Event<const N: usize> {
    /// Time.
    pub t: f64,
    /// Kind.
    pub kind: EventKind,
    /// State before.
    pub before: State<N>,
    /// State after.
    pub after: State<N>,
    /// Energy before and after.
    pub e_before: f64,
    /// Energy after.
    pub e_after: f64,
    /// `V` before and after.
    pub v_before: f64,
    /// `V` after.
    pub v_after: f64,
}

/// One point of the time series.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample<const N: usize> {
    /// Time.
    pub t: f64,
    /// State.
    pub x: State<N>,
    /// Motor torque.
    pub u: Vector<N>,
    /// Brake torque (non-ideal brake engaged).
    pub brake: Vector<N>,
    /// Energy (of the plant).
    pub energy: f64,
    /// `V` (15), as the controller computes it (its model's energy at the true state).
    pub v: f64,
    /// `Vdot` under the applied input.
    pub vdot: f64,
    /// Smallest eigenvalue of `Kd + Ke (E - Edes) B^-1` (condition (i)).
    pub cond_i: f64,
    /// Mode.
    pub mode: Mode,
}

/// Running numbers of a run, kept whether or not samples are recorded.
#[derive(Debug, Clone, PartialEq)]
pub struct Stats<const N: usize> {
    /// The last sample (its `vdot` is NaN unless samples are recorded).
    pub last: Sample<N>,
    /// Brakings (ideal jumps or brake engagements) and resets.
    pub brakings: usize,
    /// Resets (20).
    pub resets: usize,
    /// Peak `|u_i|` of the motor and of the brake per active joint.
    pub peak_torque: Vector<N>,
    /// Peak `|brake torque_i|` per active joint.
    pub peak_brake_torque: Vector<N>,
    /// Largest increase of `V` between consecutive samples before the switch.
    pub max_v_increase: f64,
    /// Smallest eigenvalue of condition (i) over the samples, and when.
    pub min_cond_i: f64,
    /// When that smallest eigenvalue was seen.
    pub t_min_cond_i: f64,
    /// Largest wrapped passive-angle error from the catch's upright after the switch (rad;
    /// 0 before it).
    pub max_angle_caught: f64,
    /// Least and largest value of each active coordinate over the samples.
    pub q1_range: (Vector<N>, Vector<N>),
}

impl<const N: usize> Stats<N> {
    /// True when every active coordinate stayed within its `(lower, upper)` of `travel`
    /// (missing entries are unlimited).
    pub fn within_travel(&self, travel: &[(f64, f64)]) -> bool {
        let (lo, hi) = &self.q1_range;
        (0..N).all(|j| {
            let (a, b) = travel
                .get(j)
                .copied()
                .unwrap_or((f64::NEG_INFINITY, f64::INFINITY));
            lo[j] >= a && hi[j] <= b
        })
    }
}

/// One controller update of a sampled-data run: the sample's time, what the controller read
/// and what it commanded (before the rig's delay), as a rig logs it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RigSample<const N: usize> {
    /// The sample's time (s).
    pub t: f64,
    /// The reading the controller was given.
    pub reading: crate::realtime::Reading<N>,
    /// The command it returned.
    pub command: crate::realtime::Command<N>,
}

/// Result of a run.
#[derive(Debug, Clone, PartialEq)]
pub struct Run<const N: usize> {
    /// Time series: every accepted step and both sides of every event (empty unless
    /// [`crate::Config::record`]).
    pub samples: Vec<Sample<N>>,
    /// Event list (empty unless [`crate::Config::record`]).
    pub events: Vec<Event<N>>,
    /// First time `V <= level` at a sample.
    pub t_level_set: Option<f64>,
    /// Time of the switch to the linear law.
    pub t_switch: Option<f64>,
    /// Right-hand-side evaluations.
    pub rhs_evals: usize,
    /// Accepted steps.
    pub steps: usize,
    /// Rollouts of the linear law made to decide the switch ([`crate::switch::Rollout`]).
    pub rollouts: usize,
    /// Running numbers.
    pub stats: Stats<N>,
    /// How the run ended.
    pub end: End,
    /// The fault the rig's controller latched, when the run ended on one.
    pub fault: Option<crate::realtime::Fault>,
    /// The energy target the rig's outer loop ended on and the swings it measured (rig key
    /// `adapt`; `None` without the loop: no rig, `adapt=0`, or a law other than the paper's).
    pub energy_target: Option<(f64, u32)>,
    /// Every controller update of a sampled-data run, in order (empty unless
    /// [`crate::Config::record`]; at most one per recorded sample instant).
    pub updates: Vec<RigSample<N>>,
}

/// Numbers that summarize a run.
#[derive(Debug, Clone, PartialEq)]
pub struct Summary {
    /// Number of brakings (ideal jumps or brake engagements).
    pub brakings: usize,
    /// Number of resets.
    pub resets: usize,
    /// First time `V <= level`.
    pub t_level_set: Option<f64>,
    /// Switch time.
    pub t_switch: Option<f64>,
    /// True when the run ends caught, with the switching rule still holding.
    pub caught: bool,
    /// How the run ended.
    pub end: End,
    /// The fault the rig's controller latched, if the run ended on one.
    pub fault: Option<crate::realtime::Fault>,
    /// Peak `|u_i|` of the motor per active joint.
    pub peak_torque: Vec<f64>,
    /// Peak `|brake torque_i|` per active joint.
    pub peak_brake_torque: Vec<f64>,
    /// Final time and state.
    pub t_final: f64,
    /// Final state.
    pub final_state: Vec<f64>,
    /// Final `V`.
    pub v_final: f64,
    /// Largest increase of `V` between consecutive samples before the switch.
    pub max_v_increase: f64,
    /// Smallest eigenvalue of condition (i) seen along the run, and when.
    pub min_cond_i: f64,
    /// When that smallest eigenvalue was seen.
    pub t_min_cond_i: f64,
    /// Energy jumps of the brakings (empty unless events are recorded).
    pub braking_de: Vec<f64>,
}

impl<const N: usize> Run<N> {
    /// A run before its first step at `x0`: nothing recorded, no counts, and a `last` sample
    /// whose energy, `V`, `Vdot` and condition (i) are NaN until the first sample is taken.
    pub(crate) fn start(x0: State<N>) -> Self {
        let last = Sample {
            t: 0.0,
            x: x0,
            u: Vector::zeros(),
            brake: Vector::zeros(),
            energy: f64::NAN,
            v: f64::NAN,
            vdot: f64::NAN,
            cond_i: f64::NAN,
            mode: Mode::Swing,
        };
        Run {
            samples: Vec::new(),
            events: Vec::new(),
            t_level_set: None,
            t_switch: None,
            rhs_evals: 0,
            steps: 0,
            rollouts: 0,
            energy_target: None,
            stats: Stats {
                last,
                brakings: 0,
                resets: 0,
                peak_torque: Vector::zeros(),
                peak_brake_torque: Vector::zeros(),
                max_v_increase: f64::NEG_INFINITY,
                min_cond_i: f64::INFINITY,
                t_min_cond_i: 0.0,
                max_angle_caught: 0.0,
                q1_range: (
                    Vector::repeat(f64::INFINITY),
                    Vector::repeat(f64::NEG_INFINITY),
                ),
            },
            end: End::Completed,
            fault: None,
            updates: Vec::new(),
        }
    }

    /// True when the run ends caught with `rule` holding at the last sample (for the basin
    /// rule: inside the basin), and was neither lost nor diverged.
    pub fn caught(&self, rule: Option<&SwitchRule<N>>) -> bool {
        let last = &self.stats.last;
        self.end == End::Completed
            && last.mode == Mode::Caught
            && rule.is_some_and(|r| r.holds_caught(last.energy, last.v, &last.x))
    }

    /// Summary numbers; `rule` decides whether the end counts as caught.
    pub fn summary(&self, rule: Option<&SwitchRule<N>>) -> Summary {
        let st = &self.stats;
        Summary {
            brakings: st.brakings,
            resets: st.resets,
            t_level_set: self.t_level_set,
            t_switch: self.t_switch,
            caught: self.caught(rule),
            end: self.end,
            fault: self.fault,
            peak_torque: st.peak_torque.iter().copied().collect(),
            peak_brake_torque: st.peak_brake_torque.iter().copied().collect(),
            t_final: st.last.t,
            final_state: st.last.x.to_vec(),
            v_final: st.last.v,
            max_v_increase: st.max_v_increase,
            min_cond_i: st.min_cond_i,
            t_min_cond_i: st.t_min_cond_i,
            braking_de: self
                .events
                .iter()
                .filter(|e| e.kind == EventKind::Braking)
                .map(|e| e.e_after - e.e_before)
                .collect(),
        }
    }
}
