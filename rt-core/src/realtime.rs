//! The controller's state machine at a sample: the fault checks, the estimator, the
//! excitation, the energy target's loop, the law and its braking, the switch to the linear
//! law, the travel limits, the delayed command the estimator predicts with. `controller`'s
//! `Controller` is this machine with a model, a `std` configuration and the optional rollout
//! check; a microcontroller's loop uses it directly.
//!
//! [`Realtime::update`] allocates nothing, has no panic path (docs/guide/deploy.md, the
//! `rt-demo` link check), and does a bounded amount of work: one or two evaluations of the
//! model's terms, a few of the law, one of the basin's quadratic form.

use crate::adapt::Adapt;
use crate::brake::Brake;
use crate::command::{Command, ControlMode, Mode, Reading};
use crate::damped::DampedLaw;
use crate::estimator::Estimator;
use crate::excitation::{Excitation, Exciting, EXCITE_AMPLITUDE};
use crate::fault::{Fault, FaultKind};
use crate::law::{saturate, Law, LawConfig};
use crate::levelset::brake_jump;
use crate::state::{wrap_angle, State};
use crate::swing::SwingLaw;
use crate::switch::{Gain, Switch};
use dynamics_api::rig::{self, Rig};
use dynamics_api::{math, System, Terms, Vector};

/// The catch in the core's configuration: the linear law and when to switch to it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RtCatch<const N: usize> {
    /// The linear law.
    pub law: Gain<N>,
    /// The switching rule.
    pub rule: Switch<N>,
}

/// Everything the core needs besides the model: plain data, `Copy`, made once (by
/// `controller` from its `Config` and `Rig`, or by hand) before the loop starts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RtConfig<const N: usize> {
    /// Swing-up law.
    pub swing: SwingLaw<N>,
    /// Brake model.
    pub brake: Brake,
    /// Seconds from the braking decision to the brake acting.
    pub brake_delay: f64,
    /// Shortest engagement of a non-ideal brake (s).
    pub brake_dwell: f64,
    /// Linear law at the top, if any.
    pub catch: Option<RtCatch<N>>,
    /// Symmetric limit on each motor torque.
    pub torque_limit: Option<f64>,
    /// The model's damping and friction act.
    pub dissipation: bool,
    /// The motor adds `D1 q1dot` to the law's torque.
    pub compensate_damping: bool,
    /// The swing law on the model's dissipation, if any.
    pub damped_law: Option<DampedLaw>,
    /// After the switch, `e' S e > lost_ratio rho` is a fault (with a rig).
    pub lost_ratio: f64,
    /// The rig: estimator, delay, limits and fault checks; `None` reads exact states with no
    /// checks (the simulator's sampled-data controller).
    pub rig: Option<Rig>,
    /// The excitation that leaves a resting equilibrium, if on.
    pub excitation: Option<Excitation>,
    /// The energy target's outer loop, if on (its state at the start).
    pub adapt: Option<Adapt>,
    /// Active velocity estimates at most this do not brake.
    pub deadband: f64,
    /// Largest speed a reading may imply (joint unit per s).
    pub max_speed: f64,
}

impl<const N: usize> LawConfig<N> for RtConfig<N> {
    fn swing(&self) -> &SwingLaw<N> {
        &self.swing
    }
    fn brake(&self) -> Brake {
        self.brake
    }
    fn torque_limit(&self) -> Option<f64> {
        self.torque_limit
    }
    fn dissipation(&self) -> bool {
        self.dissipation
    }
    fn compensate_damping(&self) -> bool {
        self.compensate_damping
    }
    fn damped_law(&self) -> Option<DampedLaw> {
        self.damped_law
    }
    fn catch_input(&self, x: &State<N>) -> Option<Vector<N>> {
        Some(self.catch.as_ref()?.law.input(x))
    }
    fn basin_switch(&self) -> bool {
        self.catch.as_ref().is_some_and(|c| c.rule.is_basin())
    }
}

/// A check that may switch to the linear law beyond the rule (the rollout check of
/// `controller`, a simulation): asked at a sample when the rig allows it.
pub trait HandOver<const N: usize> {
    /// `Some(lost_level)` when the linear law may take over from `y` at `t` (the caught run
    /// is then lost beyond `e' S e > lost_level rho`); `may_switch` is false when the mode
    /// does not allow a switch.
    fn check(&mut self, may_switch: bool, t: f64, y: &State<N>) -> Option<f64>;
}

/// No check beyond the rule.
#[derive(Debug, Clone, Copy, Default)]
pub struct NoHandOver;

impl<const N: usize> HandOver<N> for NoHandOver {
    fn check(&mut self, _: bool, _: f64, _: &State<N>) -> Option<f64> {
        None
    }
}

/// The real-time controller's state over a run.
#[derive(Debug, Clone)]
pub struct Realtime<const N: usize> {
    cfg: RtConfig<N>,
    adapt: Option<Adapt>,
    mode: Mode,
    exciting: Option<Exciting>,
    excite_spent: bool,
    pending_brake: Option<f64>,
    release_after: Option<f64>,
    lost_level: f64,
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

impl<const N: usize> Realtime<N> {
    /// The controller of `cfg`, in the swing mode with a fresh estimator (call
    /// [`Realtime::reset`] with the first reading before the first update).
    pub fn new(cfg: RtConfig<N>) -> Self {
        let velocity = cfg.rig.map_or(rig::Velocity::Exact, |r| r.velocity);
        Self {
            cfg,
            adapt: cfg.adapt,
            mode: Mode::Swing,
            exciting: None,
            excite_spent: false,
            pending_brake: None,
            release_after: None,
            lost_level: cfg.lost_ratio,
            est: Estimator::new(velocity),
            t0: 0.0,
            last_t: None,
            fault: None,
            t_switch: None,
            sent_u: [Vector::zeros(); rig::MAX_DELAY as usize + 1],
            sent: 0,
        }
    }

    /// The configuration now (the level set's `E_des` as the energy target's loop moved it).
    pub fn config(&self) -> &RtConfig<N> {
        &self.cfg
    }

    fn law<'a, S: System<N>>(&'a self, model: &'a S) -> Law<'a, N, S, RtConfig<N>> {
        Law {
            cfg: &self.cfg,
            model,
        }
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
        self.lost_level = self.cfg.lost_ratio;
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

    /// The energy target now and the swings the outer loop has measured; `None` without it.
    pub fn energy_target(&self) -> Option<(f64, u32)> {
        self.adapt.map(|a| (a.target(), a.updates()))
    }

    /// A caught run is lost beyond `e' S e > lost_level rho`.
    pub fn lost_level(&self) -> f64 {
        self.lost_level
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

    /// One sample on `model`: the reading at `t` in, the command out; `hand_over` is asked
    /// whether the linear law may take over beyond the rule (where the rig allows it).
    pub fn update<S: System<N>>(
        &mut self,
        model: &S,
        t: f64,
        reading: &Reading<N>,
        hand_over: &mut impl HandOver<N>,
    ) -> Command<N> {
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
            .chain(core::iter::once(reading.q2));
        if let Some((j, v)) = angles.enumerate().find(|(_, v)| !v.is_finite()) {
            return self.latch(fault(FaultKind::NonFinite, Some(j), v, 0.0), blank);
        }
        if !t.is_finite() {
            return self.latch(fault(FaultKind::TimeOrder, None, t, 0.0), blank);
        }
        if let Some((v1, v2)) = reading.qdot {
            let vels = v1.iter().copied().chain(core::iter::once(v2));
            if let Some((j, v)) = vels.enumerate().find(|(_, v)| !v.is_finite()) {
                return self.latch(fault(FaultKind::NonFinite, Some(j), v, 0.0), blank);
            }
        }
        if let Some(r) = self.cfg.rig {
            let prev = self.last_t.unwrap_or(self.t0);
            if t < prev || (self.last_t.is_some() && t <= prev) {
                return self.latch(fault(FaultKind::TimeOrder, None, t, prev), blank);
            }
            let late = r.late * r.period();
            if self.last_t.is_some() && t - prev > late {
                return self.latch(fault(FaultKind::LateSample, None, t - prev, late), blank);
            }
            let (r1, r2) = self.est.raw(t, &reading.q1, reading.q2);
            let speeds = r1.iter().copied().chain(core::iter::once(r2));
            let max_speed = self.cfg.max_speed;
            if let Some((j, v)) = speeds.enumerate().find(|(_, v)| v.abs() > max_speed) {
                return self.latch(
                    fault(FaultKind::ImpossibleJump, Some(j), v.abs(), max_speed),
                    blank,
                );
            }
            for j in 0..N {
                let (lo, hi) = r
                    .travel
                    .get(j)
                    .copied()
                    .unwrap_or((f64::NEG_INFINITY, f64::INFINITY));
                let q = reading.q1[j];
                if q < lo || q > hi {
                    let bound = if q < lo { lo } else { hi };
                    return self.latch(fault(FaultKind::TravelLimit, Some(j), q, bound), blank);
                }
            }
        }
        let mut y = self.est.update(t, &reading.q1, reading.q2, reading.qdot);
        self.last_t = Some(t);
        let mut terms = y.terms(model);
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
        if self.cfg.rig.is_none_or(|r| r.rollout) {
            let may_switch = self.mode == Mode::Swing
                || (self.mode == Mode::Braking && self.law(model).switches_from_braking());
            if let Some(level) = hand_over.check(may_switch, t, &y) {
                self.lost_level = level;
                self.switch_now(t);
            }
        }
        let mut impulse = false;
        if let Some(a) = self.adapt.as_mut().filter(|_| self.exciting.is_none()) {
            if self.mode != Mode::Caught {
                self.cfg.swing.level_set_mut().e_des = a.observe(&terms, &y);
            }
        }
        let v = self.law(model).ls().v(&terms, &y);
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
                    self.track_excitation(model, t, &terms, &y, v);
                    if self.cfg.swing.brakes()
                        && self.pending_brake.is_none()
                        && self.exciting.is_none()
                    {
                        let Some(u) = self.law(model).input(Mode::Swing, &terms, &y) else {
                            return self.latch(fault(FaultKind::SingularLaw, None, 0.0, 0.0), y);
                        };
                        let deadband = self.cfg.deadband;
                        let moving = y.q1dot.iter().any(|v| v.abs() > deadband);
                        if moving && self.law(model).brake_value(&terms, &y, &u) >= 0.0 {
                            impulse = true;
                            if self.cfg.brake_delay > 0.0 {
                                self.pending_brake = Some(t + self.cfg.brake_delay);
                            } else if self.cfg.brake == Brake::Ideal {
                                // The jump (17) acts before the next reading: the input held
                                // from now is the law's at the state the model predicts.
                                y = brake_jump(&terms, &y);
                                self.est.set_velocity(y.q1dot, y.q2dot);
                                terms = y.terms(model);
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
                let from_braking = self.law(model).switches_from_braking();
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
        if self.cfg.rig.is_some() && self.mode == Mode::Caught {
            let lost = self.lost_level;
            if let Some(r) = cost_ratio.filter(|r| r.is_nan() || *r > lost) {
                return self.latch(fault(FaultKind::Lost, None, r, lost), y);
            }
        }
        let u = match (self.mode, self.exciting) {
            (Mode::Swing, Some(_)) => self.excite_input(model, t, &terms, &y),
            (mode, _) => match self.law(model).input(mode, &terms, &y) {
                Some(u) => u + self.law(model).compensation(mode, &y),
                None => return self.latch(fault(FaultKind::SingularLaw, None, 0.0, 0.0), y),
            },
        };
        let u = if self.mode == Mode::Caught {
            u
        } else {
            self.within_travel(&terms, &y, u)
        };
        self.predict(model, &terms, &y, u);
        Command {
            u,
            brake: self.mode == Mode::Braking,
            impulse,
            mode: self.control_mode(),
            v: self.law(model).ls().v(&terms, &y),
            energy: terms.energy,
            cost_ratio,
            estimate: y,
        }
    }

    /// Hands the estimator the model's accelerations over the coming period: under the
    /// motor command that acts in it (the one sent `delay` samples ago) and the brake.
    fn predict<S: System<N>>(&mut self, model: &S, terms: &Terms<N>, y: &State<N>, u: Vector<N>) {
        let delay = self
            .cfg
            .rig
            .map_or(0, |r| (r.delay as usize).min(rig::MAX_DELAY as usize));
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
        let d = model.dissipation().filter(|_| self.cfg.dissipation);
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
    fn track_excitation<S: System<N>>(
        &mut self,
        model: &S,
        t: f64,
        terms: &Terms<N>,
        y: &State<N>,
        v: f64,
    ) {
        let Some(ex) = self.cfg.excitation else {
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
                let Some(u) = self.law(model).input(Mode::Swing, terms, y) else {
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
        let Some(ex) = self.cfg.excitation else {
            return true;
        };
        if self.cfg.swing.brakes() {
            return v <= (1.0 - ex.margin) * e.v_start;
        }
        let off = wrap_angle(y.q2 - ex.hang);
        let r = y.q2dot / ex.omega;
        math::sqrt(off * off + r * r) >= 2.0 * EXCITE_AMPLITUDE
    }

    /// The excitation's torque: the active joints' acceleration held to a critically damped
    /// return to the upright's `q1` plus a pump `-a sgn(M12_j) s` that does positive work on
    /// the passive joint (`-M12' q1dd q2dot > 0`). While the passive joint's amplitude about
    /// hanging is below [`EXCITE_AMPLITUDE`] (motion an encoder barely sees), `s` is an
    /// open-loop `cos(omega (t - t_start))` at its own frequency (a kick first), whose
    /// resonant response is in phase with the pump; above it, `s = tanh(q2dot / eps)`, which
    /// pumps whatever the frequency is.
    fn excite_input<S: System<N>>(
        &self,
        model: &S,
        t: f64,
        terms: &Terms<N>,
        y: &State<N>,
    ) -> Vector<N> {
        let (Some(ex), Some(e)) = (self.cfg.excitation, self.exciting) else {
            return Vector::zeros();
        };
        let w = ex.omega;
        let off = wrap_angle(y.q2 - ex.hang);
        let r = y.q2dot / w;
        let amplitude = math::sqrt(off * off + r * r);
        let s = if amplitude < EXCITE_AMPLITUDE {
            math::cos(w * (t - e.t_start))
        } else {
            math::tanh(y.q2dot / (0.1 * w * EXCITE_AMPLITUDE))
        };
        let up = self.law(model).ls().q1_up;
        let mut want = Vector::<N>::zeros();
        for j in 0..N {
            let sign = if terms.m12[j] < 0.0 { -1.0 } else { 1.0 };
            let a = ex.accel.get(j).copied().unwrap_or(0.0);
            want[j] = -w * w * (y.q1[j] - up[j]) - 2.0 * w * y.q1dot[j] - a * sign * s;
        }
        // The drift of the model with its dissipation, where it has one: a damped active
        // joint would otherwise eat the pump (the URDF double pendulum's elbow damping takes
        // ten times the torque its pump asks of the undamped model).
        let drift = match model.dissipation() {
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
        let Some(r) = self.cfg.rig else {
            return u;
        };
        let acc = terms.a + terms.b * u;
        let mut want = acc;
        let mut changed = false;
        for j in 0..N {
            let (lo, hi) = r
                .travel
                .get(j)
                .copied()
                .unwrap_or((f64::NEG_INFINITY, f64::INFINITY));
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
}
