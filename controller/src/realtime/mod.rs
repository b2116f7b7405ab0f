//! The controller as an object a rig's loop calls, and the simulator drives in sampled mode.
//!
//! In the shape of ros2_control's controllers and Drake's sampled `LeafSystem`s: everything
//! that designs (the LQR, the basin, the gains) runs before [`Controller::new`], which checks
//! and copies it; a loop then calls [`Controller::reset`] once with the first reading and
//! [`Controller::update`] at every sample with the encoder angles (and the velocities, when
//! the rig has them), and applies the returned [`Command`]: the motor torques, the brake, the
//! mode. `update` allocates nothing (unless the rig turns the rollout check on, see
//! [`Rig::rollout`]), never panics, and does a bounded amount of work: one evaluation of the
//! model's terms, one of the law, one of the basin's quadratic form.
//!
//! What it adds to the paper's law for a rig:
//! - **A start from rest** ([`Controller`]'s excitation): at rest at an equilibrium the law
//!   (23a) holds the system there (the resting state is an equilibrium of the closed loop,
//!   and a spurious solution of condition (ii)). When the estimated state is at rest and the
//!   law's accelerations vanish, the controller drives the active joints with a bounded,
//!   collocated pump at the passive joint's own frequency until `V` has fallen to
//!   `(1 - margin) V(rest)`, then hands over to the law. From there `V` cannot climb back to
//!   `V(rest)` under the law (it is non-increasing on flows and at brakings, Lemma 2), so the
//!   run cannot return to that equilibrium: condition (iii)'s `V(x0) < V*` holds for that
//!   spurious solution at the hand-over state.
//! - **A braking dead band**: the brake is not asked for while every active velocity
//!   estimate is within the estimator's resolution (rounding-level or one-count values).
//! - **Travel limits**: near a limit and moving towards it, the active joint's acceleration
//!   is replaced by the one that stops it at the limit's margin (collocated, from the model's
//!   `A` and `B`); past the limit is a fault.
//! - **Faults** ([`FaultKind`]): a late or out-of-order sample, a non-finite reading, a jump
//!   no torque could cause, a joint past its travel limit, the state leaving the basin after
//!   the catch. The controller then latches a safe [`Command`] (zero torque, a real brake
//!   engaged) and says why ([`Controller::fault`]).

pub mod adapt;
pub mod dynamic;
pub mod estimator;
mod excitation;
pub mod law;
/// The rig's plain data and its parser live upstream, in `dynamics_api::rig`, so that a
/// description's `[rig]` table is checked where the description is.
pub use dynamics_api::rig;
pub mod sensor;

pub use excitation::{EXCITE_AMPLITUDE, EXCITE_ARM};

pub use dynamic::{DynController, DynPlant, EmbedError, Plant, Update};
pub use estimator::Estimator;
pub use law::{saturate, Law};
pub use rig::{Rig, RigError, Velocity};

use crate::brake::Brake;
use crate::levelset::brake_jump;
use crate::outcome::HELD_ANGLE;
use crate::record::{End, Mode};
use crate::sim::{simulate, Catch, Config, SwingLaw};
use crate::state::{wrap_angle, State};
use crate::switch::SwitchRule;
use crate::Error;
use dynamics_api::{System, Terms, Vector};
use excitation::{design_excitation, Excitation, Exciting};
use std::f64::consts::PI;
use std::fmt;

/// Work cap of one rollout check (integrator steps).
const ROLLOUT_MAX_STEPS: usize = 200_000;

/// Why the controller went to its safe state.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FaultKind {
    /// A sample came more than [`Rig::late`] periods after the previous one.
    LateSample,
    /// A sample's time is not after the previous one's.
    TimeOrder,
    /// A reading is not finite.
    NonFinite,
    /// A reading moved farther in one sample than the largest speed allows.
    ImpossibleJump,
    /// An active joint is past its travel limit.
    TravelLimit,
    /// After the catch, the state left the basin (`e' S e` above the lost level).
    Lost,
    /// The model's terms are not finite at the estimated state (singular mass matrix).
    SingularModel,
    /// The swing law's matrix is singular at the estimated state (condition (i) violated).
    SingularLaw,
}

impl FaultKind {
    /// The short name (`late-sample`, ...), as reports and sweeps print it after `fault: `.
    pub fn name(&self) -> &'static str {
        &self.outcome()["fault: ".len()..]
    }

    /// The run's outcome it gives, as reports and sweeps count it (`fault: late-sample`).
    pub fn outcome(&self) -> &'static str {
        match self {
            FaultKind::LateSample => "fault: late-sample",
            FaultKind::TimeOrder => "fault: time-order",
            FaultKind::NonFinite => "fault: non-finite",
            FaultKind::ImpossibleJump => "fault: impossible-jump",
            FaultKind::TravelLimit => "fault: travel-limit",
            FaultKind::Lost => "fault: lost",
            FaultKind::SingularModel => "fault: singular-model",
            FaultKind::SingularLaw => "fault: singular-law",
        }
    }

    /// Every kind, for tables and tests.
    pub const ALL: [FaultKind; 8] = [
        FaultKind::LateSample,
        FaultKind::TimeOrder,
        FaultKind::NonFinite,
        FaultKind::ImpossibleJump,
        FaultKind::TravelLimit,
        FaultKind::Lost,
        FaultKind::SingularModel,
        FaultKind::SingularLaw,
    ];
}

/// A latched fault: what, when, and the number that tripped it (the joint index where one
/// joint did).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fault {
    /// What went wrong.
    pub kind: FaultKind,
    /// The sample's time (s).
    pub t: f64,
    /// The joint (`q1..` then `q2`) that tripped it, if one did.
    pub joint: Option<usize>,
    /// The value that tripped it (a time gap, a reading, a speed, a cost ratio).
    pub value: f64,
    /// The bound it passed.
    pub bound: f64,
}

impl fmt::Display for Fault {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} at t = {:.6} s: ", self.kind.name(), self.t)?;
        let j = self
            .joint
            .map(|j| format!("joint {j}: "))
            .unwrap_or_default();
        match self.kind {
            FaultKind::LateSample => write!(f, "{:.6} s since the previous sample, more than {:.6} s", self.value, self.bound),
            FaultKind::TimeOrder => write!(f, "the time {:.9} s is not after the previous sample's", self.value),
            FaultKind::NonFinite => write!(f, "{j}the reading {} is not finite", self.value),
            FaultKind::ImpossibleJump => write!(f, "{j}the reading implies {:.3} per s, more than the largest speed {:.3}", self.value, self.bound),
            FaultKind::TravelLimit => write!(f, "{j}{:.6} is past the travel limit {:.6}", self.value, self.bound),
            FaultKind::Lost => write!(f, "after the catch e' S e = {:.3} rho, above the lost level {:.3} rho", self.value, self.bound),
            FaultKind::SingularModel => write!(f, "the model's terms are not finite at the estimated state"),
            FaultKind::SingularLaw => write!(f, "the swing law's matrix is singular at the estimated state (condition (i) violated?)"),
        }
    }
}

/// The controller's mode, as a rig logs it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ControlMode {
    /// The swing-up law.
    Swing,
    /// The excitation that leaves a resting equilibrium.
    Excite,
    /// A non-ideal brake engaged, motor torque zero.
    Braking,
    /// The linear law at the top.
    Caught,
    /// A fault latched: the safe command.
    Fault,
}

impl ControlMode {
    /// The code a C caller receives (`0` swing, `1` excite, `2` braking, `3` caught, `4` fault).
    pub fn code(&self) -> i32 {
        match self {
            ControlMode::Swing => 0,
            ControlMode::Excite => 1,
            ControlMode::Braking => 2,
            ControlMode::Caught => 3,
            ControlMode::Fault => 4,
        }
    }
}

/// What the controller reads at a sample: the joint angles (rad, m), and the velocities when
/// the rig measures them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reading<const N: usize> {
    /// Active coordinates.
    pub q1: Vector<N>,
    /// Passive coordinate.
    pub q2: f64,
    /// `(q1dot, q2dot)`, when measured (ignored unless the rig's velocities are exact).
    pub qdot: Option<(Vector<N>, f64)>,
}

impl<const N: usize> Reading<N> {
    /// The exact state as a reading (angles and velocities).
    pub fn exact(x: &State<N>) -> Self {
        Self {
            q1: x.q1,
            q2: x.q2,
            qdot: Some((x.q1dot, x.q2dot)),
        }
    }
}

/// What the controller asks of the actuators until the next sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Command<const N: usize> {
    /// Motor torque (force) per active joint.
    pub u: Vector<N>,
    /// The brake is engaged (a non-ideal brake, held while true).
    pub brake: bool,
    /// The brake is asked for now: the ideal brake's jump (17), or a non-ideal brake's
    /// engagement (each after the brake's delay).
    pub impulse: bool,
    /// The mode after this update.
    pub mode: ControlMode,
    /// `V` (15) at the estimated state.
    pub v: f64,
    /// The model's energy at the estimated state (J).
    pub energy: f64,
    /// `e' S e / rho`, the basin's cost ratio, when the catch has a basin.
    pub cost_ratio: Option<f64>,
    /// The state the controller worked with (the estimate).
    pub estimate: State<N>,
}

/// The controller's model of the plant: its own, or one the caller keeps (the simulator's).
#[derive(Debug, Clone)]
pub enum Model<'m, S> {
    /// Owned by the controller.
    Owned(S),
    /// Borrowed from the caller.
    Borrowed(&'m S),
}

impl<S> Model<'_, S> {
    fn get(&self) -> &S {
        match self {
            Model::Owned(s) => s,
            Model::Borrowed(s) => s,
        }
    }
}

/// The real-time controller over a model `S` of the plant.
#[derive(Debug, Clone)]
pub struct Controller<'m, const N: usize, S> {
    model: Model<'m, S>,
    cfg: Config<N>,
    rig: Option<Rig>,
    excitation: Option<Excitation>,
    /// The energy target's outer loop (rig key `adapt`).
    adapt: Option<adapt::Adapt>,
    /// Active velocity estimates at most this do not brake.
    deadband: f64,
    /// Largest speed a reading may imply (joint unit per s).
    max_speed: f64,
    mode: Mode,
    exciting: Option<Exciting>,
    excite_spent: bool,
    pending_brake: Option<f64>,
    release_after: Option<f64>,
    rollouts: Rollouts,
    est: Estimator<N>,
    t0: f64,
    last_t: Option<f64>,
    fault: Option<Fault>,
    t_switch: Option<f64>,
    /// The last `delay + 1` motor commands, newest at `sent % len` (the torque acting in the
    /// coming period is the one computed `delay` samples ago).
    sent_u: [Vector<N>; rig::MAX_DELAY as usize + 1],
    sent: usize,
}

impl<'m, const N: usize, S: System<N>> Controller<'m, N, S> {
    /// The controller of a run's configuration on `model`; `rig` adds the rig's estimator,
    /// excitation, dead band, limits and fault checks (`None` is today's sampled-data
    /// controller: exact readings, no checks).
    pub fn new(model: Model<'m, S>, cfg: &Config<N>, rig: Option<Rig>) -> Result<Self, Error> {
        cfg.validate()?;
        if N + 1 > rig::MAX_JOINTS {
            return Err(Error::BadParameter {
                name: "active joints of a rig",
                value: N as f64,
                why: "a rig describes at most 8 active joints",
            });
        }
        let velocity = rig.map_or(Velocity::Exact, |r| r.velocity);
        let est = Estimator::new(velocity);
        let (excitation, deadband, max_speed) = match &rig {
            None => (None, 0.0, f64::INFINITY),
            Some(r) => {
                let dt = r.period();
                let res = (0..=N)
                    .map(|j| est.resolution(r.quantum(j), dt))
                    .fold(0.0, f64::max);
                let ex = if r.excite {
                    Some(design_excitation(model.get(), cfg, res))
                } else {
                    None
                };
                (ex, 1.5 * res, largest_speed(model.get(), cfg))
            }
        };
        // The paper's law only: on Spong's pump it was measured neutral to harmful
        // (docs/guide/rig.md).
        let adapt = rig
            .filter(|r| r.adapt > 0.0 && matches!(cfg.swing, SwingLaw::LevelSet(_)))
            .and_then(|r| design_adapt(model.get(), cfg, r.adapt));
        Ok(Self {
            model,
            cfg: cfg.clone(),
            rig,
            excitation,
            adapt,
            deadband,
            max_speed,
            mode: Mode::Swing,
            exciting: None,
            excite_spent: false,
            pending_brake: None,
            release_after: None,
            rollouts: Rollouts::new(0.0, cfg.lost_ratio),
            est,
            t0: 0.0,
            last_t: None,
            fault: None,
            t_switch: None,
            sent_u: [Vector::zeros(); rig::MAX_DELAY as usize + 1],
            sent: 0,
        })
    }

    fn law(&self) -> Law<'_, N, S> {
        Law {
            cfg: &self.cfg,
            model: self.model.get(),
        }
    }

    /// The configuration the controller was built from.
    pub fn config(&self) -> &Config<N> {
        &self.cfg
    }

    /// The rig, if any.
    pub fn rig(&self) -> Option<&Rig> {
        self.rig.as_ref()
    }

    /// Starts over at `t0` from the reading `first` (taken as at rest unless it has
    /// velocities): the swing mode, no fault, a fresh estimator.
    pub fn reset(&mut self, t0: f64, first: &Reading<N>) {
        self.mode = Mode::Swing;
        if let Some(a) = &mut self.adapt {
            a.reset();
            self.cfg.swing.level_set_mut().e_des = a.target();
        }
        self.exciting = None;
        self.excite_spent = false;
        self.pending_brake = None;
        self.release_after = None;
        self.rollouts = Rollouts::new(t0, self.cfg.lost_ratio);
        self.est.reset();
        self.t0 = t0;
        self.last_t = None;
        self.fault = None;
        self.t_switch = None;
        self.sent_u = [Vector::zeros(); rig::MAX_DELAY as usize + 1];
        self.sent = 0;
        if first.q2.is_finite() && first.q1.iter().all(|v| v.is_finite()) {
            self.est.update(t0, &first.q1, first.q2, first.qdot);
        }
    }

    /// The latched fault, if any.
    pub fn fault(&self) -> Option<&Fault> {
        self.fault.as_ref()
    }

    /// When the controller switched to the linear law.
    pub fn t_switch(&self) -> Option<f64> {
        self.t_switch
    }

    /// The energy target now (the level set's `E_des`, moved by the outer loop of the rig's
    /// `adapt`) and the swings the loop has measured; `None` without the loop.
    pub fn energy_target(&self) -> Option<(f64, u32)> {
        self.adapt.map(|a| (a.target(), a.updates()))
    }

    /// Rollout checks run so far.
    pub fn rollouts(&self) -> usize {
        self.rollouts.count
    }

    /// A caught run is lost beyond `e' S e > lost_level rho`.
    pub fn lost_level(&self) -> f64 {
        self.rollouts.lost_level
    }

    /// The mode as the simulator records it (an excitation is part of the swing).
    pub fn mode(&self) -> Mode {
        self.mode
    }

    fn control_mode(&self) -> ControlMode {
        match (self.fault, self.mode, self.exciting) {
            (Some(_), _, _) => ControlMode::Fault,
            (None, Mode::Swing, Some(_)) => ControlMode::Excite,
            (None, Mode::Swing, None) => ControlMode::Swing,
            (None, Mode::Braking, _) => ControlMode::Braking,
            (None, Mode::Caught, _) => ControlMode::Caught,
        }
    }

    fn latch(&mut self, fault: Fault, estimate: State<N>) -> Command<N> {
        self.fault.get_or_insert(fault);
        self.safe(estimate)
    }

    /// The safe command: zero torque, a real brake engaged.
    fn safe(&self, estimate: State<N>) -> Command<N> {
        Command {
            u: Vector::zeros(),
            brake: self.cfg.brake != Brake::Ideal,
            impulse: false,
            mode: ControlMode::Fault,
            v: f64::NAN,
            energy: f64::NAN,
            cost_ratio: None,
            estimate,
        }
    }

    /// One sample: the reading at `t` in, the command out.
    pub fn update(&mut self, t: f64, reading: &Reading<N>) -> Command<N> {
        let blank = State::new(reading.q1, reading.q2, Vector::zeros(), 0.0);
        if self.fault.is_some() {
            return self.safe(blank);
        }
        let fault = |kind, joint, value, bound| Fault {
            kind,
            t,
            joint,
            value,
            bound,
        };
        // A reading is never passed on with a NaN in it, checks or not.
        let angles = reading
            .q1
            .iter()
            .copied()
            .chain(std::iter::once(reading.q2));
        if let Some((j, v)) = angles.enumerate().find(|(_, v)| !v.is_finite()) {
            return self.latch(fault(FaultKind::NonFinite, Some(j), v, 0.0), blank);
        }
        if !t.is_finite() {
            return self.latch(fault(FaultKind::TimeOrder, None, t, 0.0), blank);
        }
        if let Some((v1, v2)) = reading.qdot {
            let vels = v1.iter().copied().chain(std::iter::once(v2));
            if let Some((j, v)) = vels.enumerate().find(|(_, v)| !v.is_finite()) {
                return self.latch(fault(FaultKind::NonFinite, Some(j), v, 0.0), blank);
            }
        }
        if let Some(r) = self.rig {
            let prev = self.last_t.unwrap_or(self.t0);
            if t < prev || (self.last_t.is_some() && t <= prev) {
                return self.latch(fault(FaultKind::TimeOrder, None, t, prev), blank);
            }
            let late = r.late * r.period();
            if self.last_t.is_some() && t - prev > late {
                return self.latch(fault(FaultKind::LateSample, None, t - prev, late), blank);
            }
            let (r1, r2) = self.est.raw(t, &reading.q1, reading.q2);
            let speeds = r1.iter().copied().chain(std::iter::once(r2));
            if let Some((j, v)) = speeds.enumerate().find(|(_, v)| v.abs() > self.max_speed) {
                return self.latch(
                    fault(FaultKind::ImpossibleJump, Some(j), v.abs(), self.max_speed),
                    blank,
                );
            }
            for j in 0..N {
                let (lo, hi) = r.travel[j];
                let q = reading.q1[j];
                if q < lo || q > hi {
                    let bound = if q < lo { lo } else { hi };
                    return self.latch(fault(FaultKind::TravelLimit, Some(j), q, bound), blank);
                }
            }
        }
        let mut y = self.est.update(t, &reading.q1, reading.q2, reading.qdot);
        self.last_t = Some(t);
        let mut terms = y.terms(self.model.get());
        if !terms.is_finite() {
            return self.latch(fault(FaultKind::SingularModel, None, 0.0, 0.0), y);
        }
        if let Some(tb) = self.pending_brake.filter(|tb| t >= *tb) {
            self.pending_brake = None;
            if self.cfg.brake != Brake::Ideal && self.mode == Mode::Swing {
                self.mode = Mode::Braking;
                if self.cfg.brake_dwell > 0.0 {
                    self.release_after = Some(tb + self.cfg.brake_dwell);
                }
            }
        }
        if self.rollout_holds(t, &y) {
            self.switch_now(t);
        }
        let mut impulse = false;
        if let Some(a) = self.adapt.as_mut().filter(|_| self.exciting.is_none()) {
            if self.mode != Mode::Caught {
                self.cfg.swing.level_set_mut().e_des = a.observe(&terms, &y);
            }
        }
        let v = self.law().ls().v(&terms, &y);
        match self.mode {
            Mode::Swing => {
                let holds = self
                    .cfg
                    .catch
                    .as_ref()
                    .is_some_and(|c| c.rule.holds(terms.energy, v, &y));
                if holds {
                    self.switch_now(t);
                } else {
                    self.track_excitation(t, &terms, &y, v);
                    if self.cfg.swing.brakes()
                        && self.pending_brake.is_none()
                        && self.exciting.is_none()
                    {
                        let Some(u) = self.law().input(Mode::Swing, &terms, &y) else {
                            return self.latch(fault(FaultKind::SingularLaw, None, 0.0, 0.0), y);
                        };
                        let moving = y.q1dot.iter().any(|v| v.abs() > self.deadband);
                        if moving && self.law().brake_value(&terms, &y, &u) >= 0.0 {
                            impulse = true;
                            if self.cfg.brake_delay > 0.0 {
                                self.pending_brake = Some(t + self.cfg.brake_delay);
                            } else if self.cfg.brake == Brake::Ideal {
                                // The jump (17) acts before the next reading: the input held
                                // from now is the law's at the state the model predicts.
                                y = brake_jump(&terms, &y);
                                self.est.set_velocity(y.q1dot, y.q2dot);
                                terms = y.terms(self.model.get());
                            } else {
                                self.mode = Mode::Braking;
                                if self.cfg.brake_dwell > 0.0 {
                                    self.release_after = Some(t + self.cfg.brake_dwell);
                                }
                            }
                        }
                    }
                }
            }
            Mode::Braking => {
                let may_release = self.release_after.is_none_or(|ta| t >= ta);
                if may_release && self.cfg.brake.mu() - y.q1dot.norm() >= 0.0 {
                    self.mode = Mode::Swing;
                    self.release_after = None;
                }
                let from_braking = self.law().switches_from_braking();
                let holds = self
                    .cfg
                    .catch
                    .as_ref()
                    .is_some_and(|c| c.rule.holds(terms.energy, v, &y));
                if holds && (self.mode == Mode::Swing || from_braking) {
                    self.switch_now(t);
                }
            }
            Mode::Caught => {}
        }
        let basin = self
            .cfg
            .catch
            .as_ref()
            .and_then(|c| c.rule.basin.as_ref())
            .map(|b| &b.basin);
        let cost_ratio = basin.map(|b| b.ratio(&y));
        if self.rig.is_some() && self.mode == Mode::Caught {
            if let Some(r) = cost_ratio.filter(|r| r.is_nan() || *r > self.rollouts.lost_level) {
                return self.latch(fault(FaultKind::Lost, None, r, self.rollouts.lost_level), y);
            }
        }
        let u = match (self.mode, self.exciting) {
            (Mode::Swing, Some(_)) => self.excite_input(t, &terms, &y),
            (mode, _) => match self.law().input(mode, &terms, &y) {
                Some(u) => u + self.law().compensation(mode, &y),
                None => return self.latch(fault(FaultKind::SingularLaw, None, 0.0, 0.0), y),
            },
        };
        let u = if self.mode == Mode::Caught {
            u
        } else {
            self.within_travel(&terms, &y, u)
        };
        self.predict(&terms, &y, u);
        Command {
            u,
            brake: self.mode == Mode::Braking,
            impulse,
            mode: self.control_mode(),
            v: self.law().ls().v(&terms, &y),
            energy: terms.energy,
            cost_ratio,
            estimate: y,
        }
    }

    /// Hands the estimator the model's accelerations over the coming period: under the
    /// motor command that acts in it (the one sent `delay` samples ago) and the brake.
    fn predict(&mut self, terms: &Terms<N>, y: &State<N>, u: Vector<N>) {
        let delay = self.rig.map_or(0, |r| r.delay as usize);
        let len = delay + 1;
        self.sent += 1;
        self.sent_u[self.sent % len] = u;
        let acting = if self.sent > delay {
            self.sent_u[(self.sent - delay) % len]
        } else {
            Vector::zeros()
        };
        let (acting, brake) = match self.mode {
            Mode::Braking => (Vector::zeros(), self.cfg.brake.torque(terms, y)),
            _ => (acting, Vector::zeros()),
        };
        let w = acting + brake;
        let d = self
            .model
            .get()
            .dissipation()
            .filter(|_| self.cfg.dissipation);
        let (a1, a2) = match d {
            Some(d) => d.accelerations(terms, &y.q1dot, y.q2dot, &w),
            None => terms.accelerations(&w),
        };
        self.est.predict(a1, a2);
    }

    fn switch_now(&mut self, t: f64) {
        self.mode = Mode::Caught;
        self.pending_brake = None;
        self.release_after = None;
        self.exciting = None;
        self.t_switch.get_or_insert(t);
    }

    /// Starts, keeps or ends the excitation at the estimated state `y`.
    fn track_excitation(&mut self, t: f64, terms: &Terms<N>, y: &State<N>, v: f64) {
        let Some(ex) = self.excitation else {
            return;
        };
        match self.exciting {
            Some(e) if self.excited(y, v, e) || t - e.t_start > ex.max_time => {
                self.exciting = None;
                self.excite_spent = t - e.t_start > ex.max_time;
            }
            Some(_) => {}
            None if !self.excite_spent => {
                let still = y.q1dot.amax() <= ex.v_tol && y.q2dot.abs() <= ex.v_tol;
                if !still {
                    return;
                }
                let Some(u) = self.law().input(Mode::Swing, terms, y) else {
                    return;
                };
                let (q1dd, q2dd) = terms.accelerations(&u);
                if q1dd.amax() <= ex.a_tol && q2dd.abs() <= ex.a_tol && v > 0.0 {
                    self.exciting = Some(Exciting {
                        v_start: v,
                        t_start: t,
                    });
                }
            }
            None => {}
        }
    }

    /// True when the excitation has done its work: for the paper's law, `V` is
    /// `(1 - margin) V(rest)` or less (the law cannot bring it back to the resting
    /// equilibrium); for the laws without braking (Spong's, Fantoni-Lozano's), whose pumps act
    /// on any motion they see, the passive joint swings twice [`EXCITE_AMPLITUDE`] about
    /// hanging.
    fn excited(&self, y: &State<N>, v: f64, e: Exciting) -> bool {
        let Some(ex) = self.excitation else {
            return true;
        };
        if self.cfg.swing.brakes() {
            return v <= (1.0 - ex.margin) * e.v_start;
        }
        let off = wrap_angle(y.q2 - ex.hang);
        (off * off + (y.q2dot / ex.omega).powi(2)).sqrt() >= 2.0 * EXCITE_AMPLITUDE
    }

    /// The excitation's torque: the active joints' acceleration held to a critically damped
    /// return to the upright's `q1` plus a pump `-a sgn(M12_j) s` that does positive work on
    /// the passive joint (`-M12' q1dd q2dot > 0`). While the passive joint's amplitude about
    /// hanging is below [`EXCITE_AMPLITUDE`] (motion an encoder barely sees), `s` is an
    /// open-loop `cos(omega (t - t_start))` at its own frequency (a kick first), whose
    /// resonant response is in phase with the pump; above it, `s = tanh(q2dot / eps)`, which pumps whatever the
    /// frequency is.
    fn excite_input(&self, t: f64, terms: &Terms<N>, y: &State<N>) -> Vector<N> {
        let (Some(ex), Some(e)) = (self.excitation, self.exciting) else {
            return Vector::zeros();
        };
        let w = ex.omega;
        let off = wrap_angle(y.q2 - ex.hang);
        let amplitude = (off * off + (y.q2dot / w).powi(2)).sqrt();
        let s = if amplitude < EXCITE_AMPLITUDE {
            (w * (t - e.t_start)).cos()
        } else {
            (y.q2dot / (0.1 * w * EXCITE_AMPLITUDE)).tanh()
        };
        let up = self.law().ls().q1_up;
        let mut want = Vector::<N>::zeros();
        for j in 0..N {
            let sign = if terms.m12[j] < 0.0 { -1.0 } else { 1.0 };
            want[j] = -w * w * (y.q1[j] - up[j]) - 2.0 * w * y.q1dot[j] - ex.accel[j] * sign * s;
        }
        // The drift of the model with its dissipation, where it has one: a damped active
        // joint would otherwise eat the pump (the URDF double pendulum's elbow damping takes
        // ten times the torque its pump asks of the undamped model).
        let drift = match self.model.get().dissipation() {
            Some(d) => {
                d.accelerations(terms, &y.q1dot, y.q2dot, &Vector::zeros())
                    .0
            }
            None => terms.a,
        };
        let u = crate::linalg::solve(&terms.b, &(want - drift)).unwrap_or_else(Vector::zeros);
        saturate(u, self.cfg.torque_limit)
    }

    /// `u` with each active joint's acceleration towards a near travel limit replaced by the
    /// one that stops it at the limit's margin (5% of the range); unchanged without limits.
    fn within_travel(&self, terms: &Terms<N>, y: &State<N>, u: Vector<N>) -> Vector<N> {
        let Some(r) = self.rig else {
            return u;
        };
        let acc = terms.a + terms.b * u;
        let mut want = acc;
        let mut changed = false;
        for j in 0..N {
            let (lo, hi) = r.travel[j];
            if !(lo.is_finite() || hi.is_finite()) {
                continue;
            }
            let margin = if lo.is_finite() && hi.is_finite() {
                0.05 * (hi - lo)
            } else {
                0.05
            };
            let a_max = match self.cfg.torque_limit {
                Some(l) => (terms.b[(j, j)] * l).abs(),
                None => f64::INFINITY,
            };
            for (limit, dir) in [(hi, 1.0), (lo, -1.0)] {
                if !limit.is_finite() {
                    continue;
                }
                let room = dir * (limit - y.q1[j]) - margin;
                let v_out = dir * y.q1dot[j];
                let a_out = dir * acc[j];
                let stop = if v_out > 0.0 {
                    v_out * v_out / (2.0 * room.max(1e-3 * margin))
                } else {
                    0.0
                };
                let near = room <= 0.0 || stop >= 0.5 * a_max || room <= v_out * 0.05;
                if near && a_out > -stop {
                    want[j] = -dir * stop;
                    changed = true;
                }
            }
        }
        if !changed {
            return u;
        }
        let u = crate::linalg::solve(&terms.b, &(want - terms.a)).unwrap_or(u);
        saturate(u, self.cfg.torque_limit)
    }

    /// The rollout check of the basin rule at a sample (see [`Rollouts::holds`]); off on a
    /// rig unless [`Rig::rollout`].
    fn rollout_holds(&mut self, t: f64, y: &State<N>) -> bool {
        if self.rig.is_some_and(|r| !r.rollout) {
            return false;
        }
        let may_switch = self.mode == Mode::Swing
            || (self.mode == Mode::Braking && self.law().switches_from_braking());
        self.rollouts
            .holds(&self.cfg, self.model.get(), may_switch, t, y)
    }
}

/// How far past the rollout's own lost level (`lost_ratio gate rho`, which the predicted run
/// kept below) the run may go after a switch made by a rollout before it is lost. The rollout
/// predicts the model's flow from the estimated state; the plant starts from the true state,
/// which an observer with a 20 Hz bandwidth on 2048-count encoders misses by enough that a
/// hand-over far out (the tiptoebot's at 100 rho, its arm 1 rad from the upright at 7 rad/s)
/// doubles its cost within 13 ms and comes back. Measured (docs/guide/rig.md): at 1 (the lost
/// level of the rollout itself) the tiptoebot on the default rig with `rollout=on` catches
/// 177/200 starts around (37), 22 of them `fault: lost`; at 4, 194/200; the rotary pendulum's
/// and the pendubot's counts do not move (their lost runs let the passive angle fall).
pub const ROLLOUT_LOST_MARGIN: f64 = 4.0;

/// The rollout check's state over a run: the earliest time of the next check, how many ran,
/// and the lost level (times `rho`) after a switch, which a switch made by a rollout widens
/// by its gate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Rollouts {
    pub next: f64,
    pub count: usize,
    pub lost_level: f64,
}

impl Rollouts {
    pub(crate) fn new(t0: f64, lost_ratio: f64) -> Self {
        Self {
            next: t0,
            count: 0,
            lost_level: lost_ratio,
        }
    }

    /// True when the linear law, simulated on the model from `x`, ends inside the switching
    /// level without leaving `lost_ratio gate rho`, letting the passive angle fall more
    /// than `pi/4` from the upright ([`crate::switch::Rollout`]) or an active joint pass the
    /// rig's travel limits; checked only when the mode
    /// `may_switch`, at most once per the rollout's period, inside its gate.
    pub(crate) fn holds<const N: usize, S: System<N>>(
        &mut self,
        cfg: &Config<N>,
        model: &S,
        may_switch: bool,
        t: f64,
        x: &State<N>,
    ) -> bool {
        if !may_switch || t < self.next {
            return false;
        }
        let Some(c) = cfg.catch.as_ref() else {
            return false;
        };
        let Some((basin, r)) = c.rule.rollout() else {
            return false;
        };
        let ratio = basin.ratio(x);
        if ratio.is_nan() || ratio > r.gate {
            return false;
        }
        self.next = t + r.period;
        if wrap_angle(x.q2 - c.rule.upright_q2).abs() > HELD_ANGLE {
            // The rollout would start where a held catch may not be; the slot is spent as if
            // it had been run, so the switch times do not depend on this shortcut.
            return false;
        }
        self.count += 1;
        let level = c.rule.basin.as_ref().map_or(1.0, |b| b.level);
        let rollout = cfg.for_rollout(&c.rule, basin, r);
        let held = match simulate(model, x, &rollout, None) {
            Ok(run) => {
                run.end == End::Completed
                    && run.t_switch == Some(0.0)
                    && run.stats.max_angle_caught <= HELD_ANGLE
                    && basin.ratio(&run.stats.last.x) <= level
                    && cfg.rig.is_none_or(|r| run.stats.within_travel(&r.travel))
            }
            Err(_) => false,
        };
        if held {
            self.lost_level = cfg.lost_ratio * r.gate.max(1.0) * ROLLOUT_LOST_MARGIN;
        }
        held
    }
}

impl<const N: usize> Config<N> {
    /// The configuration of a rollout check from this run's: every field of the run's (the
    /// law, the limit, the brake, the damping options, the integrator), then what makes it a
    /// rollout: the linear law from the start under the basin rule with no switching level,
    /// `horizon` seconds, no recording, the lost level widened by the gate, the held-catch
    /// angle. Sampling and measurement noise are left out: the rollout predicts the model's
    /// flow under the linear law from the estimated state, and the model has no sensor.
    pub fn for_rollout(
        &self,
        rule: &SwitchRule<N>,
        basin: &crate::basin::Basin<N>,
        r: crate::switch::Rollout,
    ) -> Self {
        let mut cfg = self.clone();
        let law = self
            .catch
            .as_ref()
            .map(|c| c.law.clone())
            .expect("a rollout has a catch");
        cfg.catch = Some(Catch {
            law,
            rule: SwitchRule::basin(rule, basin.clone(), f64::INFINITY),
        });
        cfg.t_end = r.horizon;
        cfg.hold = r.horizon;
        cfg.record = false;
        cfg.lost_ratio = self.lost_ratio * r.gate;
        cfg.lost_angle = HELD_ANGLE;
        cfg.rate = None;
        cfg.noise = None;
        cfg.rig = None;
        cfg.energy_bound = None;
        cfg.brake_delay = 0.0;
        cfg.solver.max_steps = cfg.solver.max_steps.min(ROLLOUT_MAX_STEPS);
        cfg
    }
}

/// The energy target's outer loop of gain `gain` on the run's level set: the model's
/// potential at hanging and at the upright (the active joints at the upright's).
fn design_adapt<const N: usize, S: System<N>>(
    model: &S,
    cfg: &Config<N>,
    gain: f64,
) -> Option<adapt::Adapt> {
    let ls = cfg.swing.level_set();
    let up_q2 = cfg.catch.as_ref().map_or(0.5 * PI, |c| c.rule.upright_q2);
    let hang = crate::conventions::hanging_q2(up_q2);
    let f_hang = model.potential(&ls.q1_up, hang);
    let f_up = model.potential(&ls.q1_up, up_q2);
    adapt::Adapt::new(gain, ls.e_des, f_hang, f_up, up_q2)
}

/// The largest speed a reading may imply: that of the run's energy bound spent as kinetic
/// energy on the lightest direction of the mass matrix at hanging (the bound is 100 times the
/// swing's energy, so this is ten times the swing's speeds: only a reading no torque could
/// cause trips it); unbounded without an energy bound.
fn largest_speed<const N: usize, S: System<N>>(model: &S, cfg: &Config<N>) -> f64 {
    let Some(bound) = cfg.energy_bound else {
        return f64::INFINITY;
    };
    let ls = cfg.swing.level_set();
    let up_q2 = cfg.catch.as_ref().map_or(0.5 * PI, |c| c.rule.upright_q2);
    let hang = crate::conventions::hanging_q2(up_q2);
    let t = model.terms(&ls.q1_up, hang, &Vector::zeros(), 0.0);
    let m = dynamics_api::Matrix::<N>::from_fn(|i, j| t.m11[(i, j)]);
    let lam = crate::linalg::sym_min_eigenvalue(&m).min(t.m22).max(1e-12);
    let e = bound + (t.energy - ls.e_des).abs();
    let v = (2.0 * e / lam).sqrt();
    if v.is_finite() {
        v
    } else {
        f64::INFINITY
    }
}
