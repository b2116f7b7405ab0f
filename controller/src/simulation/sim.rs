//! The hybrid simulator of the impulsive dynamical system (18)-(20), with the non-ideal
//! brake, torque saturation, sampled-data control and the switch to a linear law.
//!
//! Flows are integrated by [`Dopri5`]; event functions are located on its dense output by
//! the event layer ([`crate::events`]: cheap forms from the step's interpolant, polished on
//! the exact functions). Each event function fires when it goes from `< 0` to `>= 0`. **Re-trigger guard:** after every jump or mode change, an event function whose
//! value is `>= 0` is disarmed until it has been seen `< 0` at a sample point; so the
//! braking function, exactly zero right after a braking (`q1dot = 0`), does not fire again.
//! **Simultaneous events:** all events located within `1e-12 max(1, |t|)` of the earliest
//! are applied at the earliest time, in the order braking (or brake engage / release), then
//! reset, then switch; each later one is re-checked on the state left by the earlier ones
//! (a reset is skipped if the braking jump turned `q2dot` inward). **Zeno guard:** more than
//! `zeno_max_jumps` discrete events within `zeno_window` seconds stops with [`Error::Zeno`].
//! Resets (20) act in the swing and braking modes only; once caught, the linear law uses
//! the wrapped angle error and `q2` is left unwrapped.

use crate::brake::Brake;
use crate::dopri::{Dopri5, Step};
use crate::events::{polish, scan, Active, Constants, Dense, EventFn, MAX_ACTIVE};
use crate::levelset::{brake_jump, LevelSet};
use crate::realtime::{Command, ControlMode, Controller, FaultKind, Law, Model, Reading, Rollouts};
use crate::record::End;
use crate::state::{wrap_angle, State, Q2_HIGH, Q2_LOW};
use crate::Error;
use dynamics_api::{System, Terms, Vector};
use std::cell::Cell;
use std::collections::VecDeque;
use std::f64::consts::PI;

pub use crate::record::{Event, EventKind, Mode, Run, Sample, Stats, Summary};

pub use config::{energy_bound, normal_draw, uniform_draw, Catch, Config, Noise, SwingLaw};

/// What the right-hand side computed at the last state it saw: the model's terms, the
/// plant's energy and its rate, and the inputs.
#[derive(Debug, Clone, Copy)]
struct Aux<const N: usize> {
    terms: Terms<N>,
    energy: f64,
    edot: f64,
    u: Vector<N>,
    b: Vector<N>,
}

struct Sim<'a, const N: usize, S: System<N>> {
    plant: &'a S,
    model: &'a S,
    mismatch: bool,
    cfg: &'a Config<N>,
    consts: Constants<N>,
    mode: Mode,
    /// Sampled-data control: the controller object, the plant its plant.
    ctl: Option<Controller<'a, N, S>>,
    /// Commands waiting out the rig's computation delay.
    queue: VecDeque<Command<N>>,
    /// The motor command held since the last sample, and the torque the motor applied at
    /// that sample (its first-order lag starts from there).
    held: Option<Vector<N>>,
    lag_from: Option<(f64, Vector<N>)>,
    pending_brake: Option<f64>,
    /// End of the current engagement's dwell (`Config::brake_dwell`), while it lasts.
    release_after: Option<f64>,
    /// The continuous-time rollout checks ([`crate::switch::Rollout`]).
    rollouts: Rollouts,
    instant: u64,
    run: Run<N>,
    jumps: VecDeque<f64>,
    aux: Cell<Option<Aux<N>>>,
    last_pt: Option<(f64, State<N>)>,
}

impl<const N: usize, S: System<N>> Sim<'_, N, S> {
    fn ls(&self) -> &LevelSet<N> {
        self.cfg.swing.level_set()
    }

    fn law(&self) -> Law<'_, N, S> {
        Law {
            cfg: self.cfg,
            model: self.model,
        }
    }

    /// The motor torque the plant receives at `t` from the held command `u`: `u` itself, or
    /// through the rig's first-order motor lag from the torque applied at the last sample.
    fn applied(&self, t: f64, u: Vector<N>) -> Vector<N> {
        match (self.cfg.rig.map(|r| r.motor_lag), self.lag_from) {
            (Some(tm), Some((t0, u0))) if tm > 0.0 => {
                let w = (-(t - t0) / tm).exp();
                u + (u0 - u) * w
            }
            _ => u,
        }
    }

    /// Motor torque and brake torque at `x` in the current mode: the held command under
    /// sampled-data control, else the law afresh.
    fn inputs(
        &self,
        t: f64,
        terms: &Terms<N>,
        x: &State<N>,
    ) -> Result<(Vector<N>, Vector<N>), Error> {
        match (self.mode, self.held) {
            (Mode::Braking, _) => Ok((Vector::zeros(), self.cfg.brake.torque(terms, x))),
            (_, Some(u)) => Ok((self.applied(t, u), Vector::zeros())),
            _ => Ok((self.fresh_input(t, terms, x)?, Vector::zeros())),
        }
    }

    /// The law's input in the current mode at `x` (continuous-time control).
    fn fresh_input(&self, t: f64, terms: &Terms<N>, x: &State<N>) -> Result<Vector<N>, Error> {
        self.law()
            .input(self.mode, terms, x)
            .ok_or_else(|| Error::SingularLaw {
                t,
                state: x.to_string(),
            })
    }

    /// The plant's damping and friction, when it has some and they are on.
    fn plant_dissipation(&self) -> Option<dynamics_api::Dissipation<N>> {
        self.plant.dissipation().filter(|_| self.cfg.dissipation)
    }

    /// The damping compensation the motor adds under continuous-time control (a sampled
    /// controller's command has it already).
    fn compensation(&self, x: &State<N>) -> Vector<N> {
        if self.ctl.is_some() {
            Vector::zeros()
        } else {
            self.law().compensation(self.mode, x)
        }
    }

    fn law_vdot(&self, terms: &Terms<N>, x: &State<N>, u: &Vector<N>) -> f64 {
        self.law().vdot(terms, x, u)
    }

    /// The model's terms and the plant's energy at `x` (`None` if either is not finite).
    fn terms_at(&self, x: &State<N>) -> Option<(Terms<N>, f64)> {
        let tm = x.terms(self.model);
        let e = if self.mismatch {
            x.terms(self.plant).energy
        } else {
            tm.energy
        };
        (tm.is_finite() && e.is_finite()).then_some((tm, e))
    }

    #[inline(always)]
    fn rhs(&self, t: f64, x: &State<N>) -> Result<State<N>, Error> {
        let tm = x.terms(self.model);
        let tp_own;
        let tp = if self.mismatch {
            tp_own = x.terms(self.plant);
            &tp_own
        } else {
            &tm
        };
        // A singular mass matrix or Schur complement shows as a non-finite term, which
        // reaches the accelerations or the energy; the integrator then rejects the step.
        let (u, b) = if tm.b.iter().chain(tm.a.iter()).all(|v| v.is_finite()) {
            self.inputs(t, &tm, x)?
        } else {
            (Vector::repeat(f64::NAN), Vector::zeros())
        };
        // The plant's dissipation: M qdd + h + D qd + f sgn(qd) = [u; 0].
        let u = u + self.compensation(x);
        let (q1dd, q2dd) = match self.plant_dissipation() {
            None => tp.accelerations(&(u + b)),
            Some(d) => d.accelerations(tp, &x.q1dot, x.q2dot, &(u + b)),
        };
        let loss = self
            .plant_dissipation()
            .map_or(0.0, |d| d.power(&x.q1dot, x.q2dot));
        let ok = q2dd.is_finite()
            && q1dd.iter().all(|v| v.is_finite())
            && tp.energy.is_finite()
            && tm.energy.is_finite();
        if !ok {
            self.aux.set(None);
            return Ok(State::new(
                Vector::repeat(f64::NAN),
                f64::NAN,
                Vector::zeros(),
                0.0,
            ));
        }
        self.aux.set(Some(Aux {
            terms: tm,
            energy: tp.energy,
            edot: (u + b).dot(&x.q1dot) - loss,
            u,
            b,
        }));
        Ok(State::new(x.q1dot, x.q2dot, q1dd, q2dd))
    }

    /// Records the sample at `(t, x)` from what the right-hand side computed there.
    fn push(&mut self, t: f64, x: &State<N>, a: &Aux<N>) -> Result<(), Error> {
        let ls = *self.ls();
        let w = a.u + a.b;
        let s = Sample {
            t,
            x: *x,
            u: a.u,
            brake: a.b,
            energy: a.energy,
            v: ls.v(&a.terms, x),
            // Only the recorded time series shows Vdot; a summary run does not compute it.
            vdot: if self.cfg.record {
                self.law_vdot(&a.terms, x, &w)
            } else {
                f64::NAN
            },
            cond_i: ls.condition_i(&a.terms),
            mode: self.mode,
        };
        if self.run.t_level_set.is_none() && s.v <= self.cfg.level {
            self.run.t_level_set = Some(t);
        }
        let st = &mut self.run.stats;
        for j in 0..N {
            st.peak_torque[j] = st.peak_torque[j].max(s.u[j].abs());
            st.peak_brake_torque[j] = st.peak_brake_torque[j].max(s.brake[j].abs());
            st.q1_range.0[j] = st.q1_range.0[j].min(x.q1[j]);
            st.q1_range.1[j] = st.q1_range.1[j].max(x.q1[j]);
        }
        if s.cond_i < st.min_cond_i {
            st.min_cond_i = s.cond_i;
            st.t_min_cond_i = t;
        }
        if s.mode == Mode::Caught {
            if let Some(c) = &self.cfg.catch {
                let off = wrap_angle(x.q2 - c.rule.upright_q2).abs();
                st.max_angle_caught = st.max_angle_caught.max(off);
            }
        }
        if self.last_pt.is_some() && s.mode != Mode::Caught && st.last.mode != Mode::Caught {
            st.max_v_increase = st.max_v_increase.max(s.v - st.last.v);
        }
        st.last = s;
        self.last_pt = Some((t, *x));
        if self.cfg.record {
            if self.run.samples.len() >= self.cfg.max_samples {
                return Err(Error::TooManySamples {
                    t,
                    max_samples: self.cfg.max_samples,
                    state: x.to_string(),
                });
            }
            self.run.samples.push(s);
        }
        Ok(())
    }

    /// Records the sample at `(t, x)`, evaluating the dynamics there.
    fn push_fresh(&mut self, t: f64, x: &State<N>) -> Result<(), Error> {
        let (terms, energy) = self.terms_at(x).ok_or_else(|| Error::SingularDynamics {
            t,
            state: x.to_string(),
        })?;
        let (u, b) = self.inputs(t, &terms, x)?;
        let u = u + self.compensation(x);
        let loss = self
            .plant_dissipation()
            .map_or(0.0, |d| d.power(&x.q1dot, x.q2dot));
        let a = Aux {
            terms,
            energy,
            edot: (u + b).dot(&x.q1dot) - loss,
            u,
            b,
        };
        self.push(t, x, &a)
    }

    /// Event functions active in the current mode (state events only).
    fn active(&self) -> Active {
        let sampled = self.cfg.rate.is_some();
        let mut v = Active::default();
        match self.mode {
            Mode::Swing => {
                if self.cfg.swing.brakes() && !sampled && self.pending_brake.is_none() {
                    v.push(EventFn::Brake);
                }
                v.push(EventFn::ResetUp);
                v.push(EventFn::ResetDown);
                if self.cfg.catch.is_some() && !sampled {
                    v.push(EventFn::Switch);
                }
            }
            Mode::Braking => {
                if !sampled && self.release_after.is_none() {
                    v.push(EventFn::Release);
                }
                v.push(EventFn::ResetUp);
                v.push(EventFn::ResetDown);
                if self.switches_from_braking() && !sampled {
                    v.push(EventFn::Switch);
                }
            }
            Mode::Caught => {}
        }
        v
    }

    /// True when the catch's rule may switch while the brake is engaged (the basin rule
    /// switches from any mode; the box rules from the swing only, as the paper's).
    fn switches_from_braking(&self) -> bool {
        self.law().switches_from_braking()
    }

    /// A caught run is lost beyond `e' S e > lost_level rho` (the controller's, when it is
    /// an object).
    fn lost_level(&self) -> f64 {
        self.ctl
            .as_ref()
            .map_or(self.rollouts.lost_level, |c| c.lost_level())
    }

    /// How the run must end at `(x, energy)` after an accepted step, if it must.
    fn end_at(&self, x: &State<N>, energy: f64) -> Option<End> {
        if let Some(b) = self.cfg.energy_bound {
            let off = (energy - self.ls().e_des).abs();
            if off.is_nan() || off > b {
                return Some(End::Diverged);
            }
        }
        if self.mode != Mode::Caught {
            return None;
        }
        let rule = &self.cfg.catch.as_ref()?.rule;
        let off = wrap_angle(x.q2 - rule.upright_q2).abs();
        let lost = off > self.cfg.lost_angle
            || match &rule.basin {
                Some(b) => b.basin.ratio(x) > self.lost_level(),
                None => off > 0.5 * PI,
            };
        lost.then_some(End::Lost)
    }

    fn brake_value(&self, terms: &Terms<N>, x: &State<N>, u: &Vector<N>) -> f64 {
        self.law().brake_value(terms, x, u)
    }

    /// True while a non-ideal brake may release (its dwell, if any, is over).
    fn may_release(&self, t: f64) -> bool {
        self.release_after.is_none_or(|ta| t >= ta)
    }

    /// The exact value of an event function at `(t, x)`.
    fn value(&self, f: EventFn, t: f64, x: &State<N>) -> Result<f64, Error> {
        Ok(match f {
            EventFn::ResetUp => Q2_LOW - x.q2,
            EventFn::ResetDown => x.q2 - Q2_HIGH,
            EventFn::Release => self.cfg.brake.mu() - x.q1dot.norm(),
            EventFn::Brake | EventFn::Switch => {
                let terms = x.terms(self.model);
                if f == EventFn::Brake {
                    let (u, _) = self.inputs(t, &terms, x)?;
                    self.brake_value(&terms, x, &u)
                } else {
                    let v = self.ls().v(&terms, x);
                    self.cfg
                        .catch
                        .as_ref()
                        .map_or(-1.0, |c| c.rule.margin(terms.energy, v, x))
                }
            }
        })
    }

    /// The exact value at the interpolated state (errors kept in `err`, the value then `-1`).
    fn value_on(&self, f: EventFn, step: &Step<N>, t: f64, err: &mut Option<Error>) -> f64 {
        match self.value(f, t, &step.eval(t)) {
            Ok(v) => v,
            Err(e) => {
                err.get_or_insert(e);
                -1.0
            }
        }
    }

    /// Where `f` crosses in the step, if it does.
    fn locate(
        &self,
        f: EventFn,
        step: &Step<N>,
        dense: &Dense<N>,
        armed: &mut bool,
    ) -> Result<Option<f64>, Error> {
        let n = self.cfg.samples_per_step;
        let mut err = None;
        // Under mismatch the controller's functions use its model, not the plant the
        // interpolant follows; under a torque limit the braking function's cheap form is not
        // reliable near q1dot = 0 (where it decides arming). Both sample the exact function.
        let exact = self.mismatch || (f == EventFn::Brake && !self.consts.unsaturated);
        let hit = if exact {
            let mut g = |tt: f64| self.value_on(f, step, tt, &mut err);
            scan(&mut g, step.t0, step.t1, n, armed).map(|h| h.1)
        } else {
            match self.consts.sign_over(f, dense) {
                Some(true) => {
                    *armed = true;
                    None
                }
                Some(false) => None,
                None => {
                    let c = &self.consts;
                    let mut g = |tt: f64| c.cheap(f, &dense.point(dense.s(tt)));
                    match scan(&mut g, step.t0, step.t1, n, armed) {
                        Some((lo, t_hat)) if f.needs_polish() => {
                            let mut g = |tt: f64| self.value_on(f, step, tt, &mut err);
                            polish(&mut g, t_hat, lo, step.t1)
                        }
                        h => h.map(|h| h.1),
                    }
                }
            }
        };
        match err {
            Some(e) => Err(e),
            None => Ok(hit),
        }
    }

    fn log(
        &mut self,
        t: f64,
        kind: EventKind,
        before: State<N>,
        after: State<N>,
    ) -> Result<(), Error> {
        match kind {
            EventKind::Braking | EventKind::BrakeEngage => self.run.stats.brakings += 1,
            EventKind::ResetUp | EventKind::ResetDown => self.run.stats.resets += 1,
            _ => {}
        }
        if self.cfg.record {
            let ls = *self.ls();
            let energies = |x: &State<N>| {
                let tm = x.terms(self.model);
                let e = if self.mismatch {
                    x.terms(self.plant).energy
                } else {
                    tm.energy
                };
                (tm, e)
            };
            let (tb, eb) = energies(&before);
            let (ta, ea) = energies(&after);
            self.run.events.push(Event {
                t,
                kind,
                before,
                after,
                e_before: eb,
                e_after: ea,
                v_before: ls.v(&tb, &before),
                v_after: ls.v(&ta, &after),
            });
        }
        self.jumps.push_back(t);
        while let Some(&t0) = self.jumps.front() {
            if t0 < t - self.cfg.zeno_window {
                self.jumps.pop_front();
            } else {
                break;
            }
        }
        if self.jumps.len() > self.cfg.zeno_max_jumps {
            return Err(Error::Zeno {
                t,
                jumps: self.jumps.len(),
                window: self.cfg.zeno_window,
                state: after.to_string(),
            });
        }
        Ok(())
    }

    /// The brake acts at `t`: the jump (17) for the ideal brake, else it engages.
    fn brake_now(&mut self, t: f64, x: State<N>) -> Result<State<N>, Error> {
        if self.mode != Mode::Swing {
            return Ok(x);
        }
        if self.cfg.brake == Brake::Ideal {
            let terms = x.terms(self.plant);
            let after = brake_jump(&terms, &x);
            self.log(t, EventKind::Braking, x, after)?;
            Ok(after)
        } else {
            self.mode = Mode::Braking;
            if self.cfg.brake_dwell > 0.0 {
                self.release_after = Some(t + self.cfg.brake_dwell);
            }
            self.log(t, EventKind::BrakeEngage, x, x)?;
            Ok(x)
        }
    }

    /// Hands the run to the linear law at `t`.
    fn switch_now(&mut self, t: f64, x: State<N>) -> Result<(), Error> {
        self.mode = Mode::Caught;
        self.pending_brake = None;
        self.release_after = None;
        self.run.t_switch = Some(t);
        self.log(t, EventKind::Switch, x, x)
    }

    /// The rollout check of the basin rule at an accepted step's end: true when the linear
    /// law, simulated on the model from the (measured) state, ends inside the switching
    /// level without leaving `lost_ratio gate rho` or letting the passive angle fall more than
    /// `pi/4` from the upright ([`crate::switch::Rollout`]).
    fn rollout_holds(&mut self, t: f64, x: &State<N>) -> bool {
        if self.ctl.is_some() {
            // The sampled controller checks at its samples, in `update`.
            return false;
        }
        let may_switch = self.mode == Mode::Swing
            || (self.mode == Mode::Braking && self.switches_from_braking());
        let held = self.rollouts.holds(self.cfg, self.model, may_switch, t, x);
        self.run.rollouts = self.rollouts.count;
        held
    }

    /// Releases an engaged non-ideal brake at `t`.
    fn release(&mut self, t: f64, x: State<N>) -> Result<(), Error> {
        self.mode = Mode::Swing;
        self.release_after = None;
        self.log(t, EventKind::BrakeRelease, x, x)
    }

    /// Applies the events in `fired` at `t` in the stated order; returns the new state.
    /// `seen` is the state the controller measured, for the switching rule.
    fn apply(
        &mut self,
        t: f64,
        x: State<N>,
        fired: &[EventFn],
        seen: Option<&State<N>>,
    ) -> Result<State<N>, Error> {
        let mut x = x;
        let has = |f| fired.contains(&f);
        if has(EventFn::Brake) && self.mode == Mode::Swing {
            if self.cfg.brake_delay > 0.0 {
                self.pending_brake.get_or_insert(t + self.cfg.brake_delay);
            } else {
                x = self.brake_now(t, x)?;
            }
        }
        if has(EventFn::Release) && self.mode == Mode::Braking && self.may_release(t) {
            self.release(t, x)?;
        }
        if self.mode != Mode::Caught {
            if has(EventFn::ResetUp) && x.q2dot < 0.0 {
                let mut after = x;
                after.q2 += 2.0 * PI;
                self.log(t, EventKind::ResetUp, x, after)?;
                x = after;
            } else if has(EventFn::ResetDown) && x.q2dot > 0.0 {
                let mut after = x;
                after.q2 -= 2.0 * PI;
                self.log(t, EventKind::ResetDown, x, after)?;
                x = after;
            }
        }
        let may_switch = self.mode == Mode::Swing
            || (self.mode == Mode::Braking && self.switches_from_braking());
        if has(EventFn::Switch) && may_switch {
            if let Some(c) = &self.cfg.catch {
                let y = seen.copied().unwrap_or(x);
                let terms = y.terms(self.model);
                if c.rule.holds(terms.energy, self.ls().v(&terms, &y), &y) {
                    self.switch_now(t, x)?;
                }
            }
        }
        Ok(x)
    }

    /// What the rig's sensors read of the plant at the current sample instant: the state
    /// with the measurement noise added, or through the rig's encoders (each angle
    /// quantized to its counts, with white noise in counts) and no velocities when they are
    /// estimated.
    fn read(&self, x: &State<N>) -> Reading<N> {
        let (noise, rig) = (self.cfg.noise.as_ref(), self.cfg.rig.as_ref());
        crate::realtime::sensor::read(x, noise, rig, self.instant).0
    }

    /// A sample instant: the sensors read the plant, the controller updates, and the plant
    /// takes its command (after the rig's delay); returns the state after any jump.
    fn sample(&mut self, t: f64, x: State<N>) -> Result<State<N>, Error> {
        let reading = self.read(&x);
        let Some(ctl) = self.ctl.as_mut() else {
            return Ok(x);
        };
        let cmd = ctl.update(t, &reading);
        if self.cfg.record {
            self.run.updates.push(crate::record::RigSample {
                t,
                reading,
                command: cmd,
            });
        }
        if let Some(f) = ctl.fault().copied() {
            if self.cfg.rig.is_none() {
                // Today's sampled controller: the model's failures are the run's errors.
                let state = cmd.estimate.to_string();
                return Err(match f.kind {
                    FaultKind::SingularLaw => Error::SingularLaw { t, state },
                    _ => Error::SingularDynamics { t, state },
                });
            }
            self.run.end = End::Fault(f.kind);
            self.run.fault = Some(f);
            self.held = Some(Vector::zeros());
            return Ok(x);
        }
        let delay = self.cfg.rig.map_or(0, |r| r.delay) as usize;
        let cmd = if delay == 0 {
            cmd
        } else {
            self.queue.push_back(cmd);
            if self.queue.len() > delay {
                match self.queue.pop_front() {
                    Some(c) => c,
                    None => cmd,
                }
            } else {
                Command {
                    u: Vector::zeros(),
                    brake: false,
                    impulse: false,
                    mode: ControlMode::Swing,
                    ..cmd
                }
            }
        };
        self.take(t, x, &cmd)
    }

    /// The plant takes a command at `t`: the brake asked for (at once, or after the brake's
    /// delay), released, the switch, then the motor command held until the next sample.
    fn take(&mut self, t: f64, x: State<N>, cmd: &Command<N>) -> Result<State<N>, Error> {
        let mut x = x;
        if cmd.impulse && self.mode == Mode::Swing {
            if self.cfg.brake_delay > 0.0 {
                self.pending_brake.get_or_insert(t + self.cfg.brake_delay);
            } else {
                x = self.brake_now(t, x)?;
            }
        }
        if self.mode == Mode::Braking && !cmd.brake && cmd.mode != ControlMode::Caught {
            self.mode = Mode::Swing;
            self.log(t, EventKind::BrakeRelease, x, x)?;
        }
        if cmd.mode == ControlMode::Caught && self.mode != Mode::Caught {
            self.switch_now(t, x)?;
        }
        let now = self.held.map(|u| self.applied(t, u));
        self.lag_from = now.map(|u| (t, u)).or(Some((t, Vector::zeros())));
        self.held = Some(cmd.u);
        Ok(x)
    }

    /// The controller's decisions at `t = 0` under continuous-time control (events cannot
    /// fire at the start, so a start already inside a braking or switching set is decided
    /// here).
    fn decide(&mut self, t: f64, x: State<N>) -> Result<State<N>, Error> {
        let mut fired = Active::default();
        let y = x;
        let terms = y.terms(self.model);
        if !terms.is_finite() {
            return Err(Error::SingularDynamics {
                t,
                state: y.to_string(),
            });
        }
        match self.mode {
            Mode::Swing => {
                if let Some(c) = &self.cfg.catch {
                    if c.rule.holds(terms.energy, self.ls().v(&terms, &y), &y) {
                        fired.push(EventFn::Switch);
                    }
                }
                if fired.as_slice().is_empty()
                    && self.cfg.swing.brakes()
                    && self.pending_brake.is_none()
                {
                    let u = self.fresh_input(t, &terms, &y)?;
                    let moving = y.q1dot.iter().any(|v| *v != 0.0);
                    if moving && self.brake_value(&terms, &y, &u) >= 0.0 {
                        fired.push(EventFn::Brake);
                    }
                }
            }
            Mode::Braking | Mode::Caught => {}
        }
        if fired.as_slice().is_empty() {
            return Ok(x);
        }
        self.apply(t, x, fired.as_slice(), Some(&y))
    }
}

/// Simulates from `x0` until `t_end` (or `hold` seconds after the switch). `progress` is
/// called with the current time after every accepted step.
pub fn simulate<const N: usize, S: System<N>>(
    system: &S,
    x0: &State<N>,
    cfg: &Config<N>,
    progress: Option<&mut dyn FnMut(f64)>,
) -> Result<Run<N>, Error> {
    simulate_plant(system, system, x0, cfg, progress)
}

/// [`simulate`] with a plant that differs from the controller's model: the flow follows
/// `plant`; the law, the brake torque, the braking and switching decisions and `V` use
/// `model` (at the true state, or at the measured one under [`Config::noise`]).
pub fn simulate_plant<const N: usize, S: System<N>>(
    plant: &S,
    model: &S,
    x0: &State<N>,
    cfg: &Config<N>,
    mut progress: Option<&mut dyn FnMut(f64)>,
) -> Result<Run<N>, Error> {
    cfg.validate()?;
    if let Some(index) = x0.to_vec().iter().position(|v| !v.is_finite()) {
        return Err(Error::NonFiniteState {
            state: x0.to_string(),
            index,
        });
    }
    let ls = *cfg.swing.level_set();
    let g = ls.gains;
    let mut sim = Sim {
        plant,
        model,
        mismatch: !std::ptr::eq(plant, model),
        cfg,
        consts: Constants {
            kp: g.kp,
            kd: g.kd,
            kc: g.kc,
            ke: g.ke,
            e_des: ls.e_des,
            q1_up: ls.q1_up,
            mu: (cfg.brake != Brake::Ideal).then(|| cfg.brake.mu()),
            unsaturated: cfg.torque_limit.is_none(),
            rule: cfg.catch.as_ref().map(|c| c.rule.clone()),
        },
        mode: Mode::Swing,
        ctl: match cfg.rate {
            Some(_) => Some(Controller::new(Model::Borrowed(model), cfg, cfg.rig)?),
            None => None,
        },
        queue: VecDeque::with_capacity(cfg.rig.map_or(0, |r| r.delay as usize) + 1),
        held: None,
        lag_from: None,
        pending_brake: None,
        release_after: None,
        rollouts: Rollouts::new(0.0, cfg.lost_ratio),
        instant: 0,
        run: Run::start(*x0),
        jumps: VecDeque::with_capacity(cfg.zeno_max_jumps.min(4096) + 2),
        aux: Cell::new(None),
        last_pt: None,
    };
    let (terms0, _) = sim.terms_at(x0).ok_or_else(|| Error::SingularDynamics {
        t: 0.0,
        state: x0.to_string(),
    })?;
    let starts_caught = cfg
        .catch
        .as_ref()
        .is_some_and(|c| c.rule.holds(terms0.energy, sim.ls().v(&terms0, x0), x0));
    let inside = Q2_LOW < x0.q2 && x0.q2 < Q2_HIGH;
    if !(starts_caught || inside) {
        return Err(Error::OutsideDomain {
            state: x0.to_string(),
            q2: x0.q2,
        });
    }
    let mut t = 0.0;
    let mut x = *x0;
    sim.push_fresh(t, &x)?;
    if sim.ctl.is_some() {
        let first = sim.read(&x);
        if let Some(c) = sim.ctl.as_mut() {
            c.reset(t, &first);
        }
        x = sim.sample(t, x)?;
    } else {
        x = sim.decide(t, x)?;
        if sim.rollout_holds(t, &x) {
            sim.switch_now(t, x)?;
        }
    }
    let period = cfg.rate.map(|r| 1.0 / r);
    let mut k_sample: u64 = 0;
    let mut t_end = cfg.t_end;
    if let Some(ts) = sim.run.t_switch {
        t_end = t_end.min(ts + cfg.hold);
    }
    let simultaneous = |t: f64| 1e-12 * t.abs().max(1.0);
    let mut steps_used = 0usize;
    if sim.run.end != End::Completed {
        t_end = t;
    }
    while t < t_end {
        if sim.last_pt != Some((t, x)) {
            sim.push_fresh(t, &x)?;
        }
        let active = sim.active();
        let mut armed = [false; MAX_ACTIVE];
        for (i, &f) in active.as_slice().iter().enumerate() {
            armed[i] = sim.value(f, t, &x)? < 0.0;
        }
        // What is left of the run's work cap goes to this segment's stepper.
        let mut opts = cfg.solver;
        opts.max_steps = cfg.solver.max_steps.saturating_sub(steps_used);
        let cap = |e: Error| match e {
            Error::TooManySteps { t, state, .. } => Error::TooManySteps {
                t,
                max_steps: cfg.solver.max_steps,
                state,
            },
            e => e,
        };
        let mut stepper = {
            let s = &sim;
            let mut f = |tt: f64, y: &State<N>| s.rhs(tt, y);
            Dopri5::new(t, x, opts, &mut f)?
        };
        let mut aux0 = sim.aux.get();
        // Integrate this segment until an event, a sample instant, the brake, or the end.
        loop {
            let mut t_limit = match period {
                Some(p) => t_end.min((k_sample + 1) as f64 * p),
                None => t_end,
            };
            if let Some(tb) = sim.pending_brake {
                t_limit = t_limit.min(tb);
            }
            if let Some(ta) = sim.release_after.filter(|_| period.is_none()) {
                t_limit = t_limit.min(ta);
            }
            let step: Step<N> = {
                let s = &sim;
                let mut f = |tt: f64, y: &State<N>| s.rhs(tt, y);
                stepper.step(t_limit, &mut f).map_err(cap)?
            };
            let aux1 = sim
                .aux
                .get()
                .expect("an accepted step ends at a finite state");
            sim.run.steps += 1;
            let a0 = aux0.unwrap_or(aux1);
            let dense = Dense::new(&step, [a0.energy, aux1.energy], [a0.edot, aux1.edot]);
            // Locate the earliest event in (t0, t1].
            let mut hits = [(f64::INFINITY, EventFn::ResetUp); MAX_ACTIVE];
            for (i, &f) in active.as_slice().iter().enumerate() {
                if let Some(te) = sim.locate(f, &step, &dense, &mut armed[i])? {
                    hits[i] = (te, f);
                }
            }
            let t_first = hits.iter().map(|h| h.0).fold(f64::INFINITY, f64::min);
            if let Some(p) = &mut progress {
                p(t_first.min(step.t1));
            }
            if t_first.is_finite() {
                let mut fired = Active::default();
                for h in hits
                    .iter()
                    .filter(|h| h.0 <= t_first + simultaneous(t_first))
                {
                    fired.push(h.1);
                }
                let xe = step.eval(t_first);
                if !xe.is_finite() {
                    return Err(Error::BlowUp {
                        t: t_first,
                        t_good: step.t0,
                        last_good: step.eval(step.t0).to_string(),
                    });
                }
                sim.push_fresh(t_first, &xe)?;
                t = t_first;
                x = sim.apply(t, xe, fired.as_slice(), None)?;
                if let Some(ts) = sim.run.t_switch {
                    t_end = t_end.min(ts + cfg.hold);
                }
                // Under sampled-data control only resets are state events, and the held
                // input stays as it is until the next sample instant.
                break;
            }
            t = step.t1;
            x = step.y1;
            sim.push(t, &x, &aux1)?;
            aux0 = Some(aux1);
            if let Some(end) = sim.end_at(&x, aux1.energy) {
                sim.run.end = end;
                t_end = t;
                break;
            }
            if sim.rollout_holds(t, &x) {
                sim.switch_now(t, x)?;
                t_end = t_end.min(t + cfg.hold);
                break;
            }
            let mut jumped = false;
            if sim.pending_brake.is_some_and(|tb| t >= tb) {
                sim.pending_brake = None;
                x = sim.brake_now(t, x)?;
                jumped = true;
            }
            if sim.release_after.is_some_and(|ta| t >= ta) && period.is_none() {
                // The dwell is over: release now if the band is reached, else arm the
                // release event for the next segment.
                sim.release_after = None;
                if sim.value(EventFn::Release, t, &x)? >= 0.0 && sim.mode == Mode::Braking {
                    sim.release(t, x)?;
                }
                jumped = true;
            }
            if period.is_some_and(|p| t >= (k_sample + 1) as f64 * p) && t < t_end {
                // Sample instant: the controller's update, its command held from here.
                k_sample += 1;
                sim.instant = k_sample;
                x = sim.sample(t, x)?;
                if let Some(ts) = sim.run.t_switch {
                    t_end = t_end.min(ts + cfg.hold);
                }
                if sim.run.end != End::Completed {
                    t_end = t;
                }
                break;
            }
            if jumped || t >= t_end {
                break;
            }
        }
        sim.run.rhs_evals += stepper.evals;
        steps_used += stepper.accepted + stepper.rejected;
    }
    if sim.last_pt != Some((t, x)) {
        sim.push_fresh(t, &x)?;
    }
    if let Some(c) = &sim.ctl {
        sim.run.rollouts = c.rollouts();
        sim.run.energy_target = c.energy_target();
    }
    Ok(sim.run)
}

mod config;
#[cfg(test)]
mod tests;
