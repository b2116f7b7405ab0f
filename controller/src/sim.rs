//! The hybrid simulator of the impulsive dynamical system (18)-(20), with the non-ideal
//! brake, torque saturation, sampled-data control and the switch to a linear law.
//!
//! Flows are integrated by [`Dopri5`]; event functions are located on its dense output
//! ([`events::first_crossing`]). Each event function fires when it goes from `< 0` to
//! `>= 0`. **Re-trigger guard:** after every jump or mode change, an event function whose
//! value is `>= 0` is disarmed until it has been seen `< 0` at a sample point; so the
//! braking function, exactly zero right after a braking (`q1dot = 0`), does not fire again.
//! **Simultaneous events:** all events located within `1e-12 max(1, |t|)` of the earliest
//! are applied at the earliest time, in the order braking (or brake engage / release), then
//! reset, then switch; each later one is re-checked on the state left by the earlier ones
//! (a reset is skipped if the braking jump turned `q2dot` inward). **Zeno guard:** more than
//! `zeno_max_jumps` discrete events within `zeno_window` seconds stops with [`Error::Zeno`].
//! Resets (20) act in the swing and braking modes only; once caught, the linear law uses
//! the wrapped angle error and `q2` is left unwrapped.

use crate::baseline::FantoniLozano;
use crate::brake::Brake;
use crate::dopri::{Dopri5, Options, Step};
use crate::events::first_crossing;
use crate::levelset::{brake_jump, LevelSet};
use crate::state::{State, Q2_HIGH, Q2_LOW};
use crate::switch::{LinearLaw, SwitchRule};
use crate::Error;
use dynamics_api::{System, Terms, Vector};
use std::collections::VecDeque;
use std::f64::consts::PI;

/// The swing-up law.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SwingLaw<const N: usize> {
    /// The paper's law (23a) with braking in `Z1` (23b).
    LevelSet(LevelSet<N>),
    /// The Fantoni-Lozano baseline of Remark 6 (no braking).
    FantoniLozano(FantoniLozano<N>),
}

impl<const N: usize> SwingLaw<N> {
    /// The level-set data (gains, `E_des`) that define `V`.
    pub fn level_set(&self) -> &LevelSet<N> {
        match self {
            SwingLaw::LevelSet(l) => l,
            SwingLaw::FantoniLozano(f) => &f.level_set,
        }
    }

    /// The unsaturated input.
    pub fn input(&self, terms: &Terms<N>, x: &State<N>) -> Option<Vector<N>> {
        match self {
            SwingLaw::LevelSet(l) => l.law(terms, x),
            SwingLaw::FantoniLozano(f) => f.law(terms, x),
        }
    }

    /// True for the law that brakes.
    pub fn brakes(&self) -> bool {
        matches!(self, SwingLaw::LevelSet(_))
    }
}

/// The linear law at the top and when to switch to it.
#[derive(Debug, Clone, PartialEq)]
pub struct Catch<const N: usize> {
    /// The linear law.
    pub law: LinearLaw<N>,
    /// The switching rule.
    pub rule: SwitchRule,
}

/// Everything a run needs besides the system and the initial state.
#[derive(Debug, Clone, PartialEq)]
pub struct Config<const N: usize> {
    /// Swing-up law.
    pub swing: SwingLaw<N>,
    /// Brake model (ignored by the Fantoni-Lozano law).
    pub brake: Brake,
    /// Linear law at the top, if any.
    pub catch: Option<Catch<N>>,
    /// Symmetric limit on each motor torque.
    pub torque_limit: Option<f64>,
    /// Controller rate in Hz (zero-order hold); `None` for continuous-time control.
    pub rate: Option<f64>,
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
}

impl<const N: usize> Config<N> {
    /// Defaults around a swing law: ideal brake, no catch, no limit, continuous control.
    pub fn new(swing: SwingLaw<N>, t_end: f64) -> Self {
        Self {
            swing,
            brake: Brake::Ideal,
            catch: None,
            torque_limit: None,
            rate: None,
            t_end,
            hold: 5.0,
            level: 0.05,
            solver: Options::default(),
            samples_per_step: 8,
            zeno_max_jumps: 200,
            zeno_window: 0.01,
        }
    }

    fn validate(&self) -> Result<(), Error> {
        let pos = crate::positive;
        pos("t_end", self.t_end)?;
        pos("zeno_window", self.zeno_window)?;
        if let Some(l) = self.torque_limit {
            pos("torque limit", l)?;
        }
        if let Some(r) = self.rate {
            pos("controller rate", r)?;
        }
        if self.hold.is_nan() || self.hold < 0.0 {
            return Err(Error::BadParameter {
                name: "hold",
                value: self.hold,
                why: "must be >= 0",
            });
        }
        self.brake.validate()?;
        self.solver.validate()
    }
}

/// Discrete mode of the hybrid system.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    /// Swing-up law active.
    Swing,
    /// Non-ideal brake engaged, motor torque zero.
    Braking,
    /// Linear law at the top.
    Caught,
}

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
    pub e_after: f64,
    /// `V` before and after.
    pub v_before: f64,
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
    /// Energy.
    pub energy: f64,
    /// `V` (15).
    pub v: f64,
    /// `Vdot` under the applied input.
    pub vdot: f64,
    /// Smallest eigenvalue of `Kd + Ke (E - Edes) B^-1` (condition (i)).
    pub cond_i: f64,
    /// Mode.
    pub mode: Mode,
}

/// Result of a run.
#[derive(Debug, Clone, PartialEq)]
pub struct Run<const N: usize> {
    /// Time series: every accepted step and both sides of every event.
    pub samples: Vec<Sample<N>>,
    /// Event list.
    pub events: Vec<Event<N>>,
    /// First time `V <= level`.
    pub t_level_set: Option<f64>,
    /// Time of the switch to the linear law.
    pub t_switch: Option<f64>,
    /// Right-hand-side evaluations.
    pub rhs_evals: usize,
    /// Accepted steps.
    pub steps: usize,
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
    /// Peak `|u_i|` of the motor per active joint.
    pub peak_torque: Vec<f64>,
    /// Peak `|brake torque_i|` per active joint.
    pub peak_brake_torque: Vec<f64>,
    /// Final time and state.
    pub t_final: f64,
    pub final_state: Vec<f64>,
    /// Final `V`.
    pub v_final: f64,
    /// Largest increase of `V` between consecutive samples before the switch.
    pub max_v_increase: f64,
    /// Smallest eigenvalue of condition (i) seen along the run, and when.
    pub min_cond_i: f64,
    pub t_min_cond_i: f64,
    /// Energy jumps of the brakings.
    pub braking_de: Vec<f64>,
}

impl<const N: usize> Run<N> {
    /// Summary numbers; `rule` decides whether the end counts as caught.
    pub fn summary(&self, rule: Option<&SwitchRule>) -> Summary {
        let last = self.samples.last().expect("a run has samples");
        let mut peak = vec![0.0f64; N];
        let mut peak_b = vec![0.0f64; N];
        let mut max_inc = f64::NEG_INFINITY;
        let (mut min_c, mut t_min_c) = (f64::INFINITY, 0.0);
        for (i, s) in self.samples.iter().enumerate() {
            for j in 0..N {
                peak[j] = peak[j].max(s.u[j].abs());
                peak_b[j] = peak_b[j].max(s.brake[j].abs());
            }
            if s.cond_i < min_c {
                min_c = s.cond_i;
                t_min_c = s.t;
            }
            if i > 0 && s.mode != Mode::Caught && self.samples[i - 1].mode != Mode::Caught {
                max_inc = max_inc.max(s.v - self.samples[i - 1].v);
            }
        }
        let brakings: Vec<&Event<N>> = self
            .events
            .iter()
            .filter(|e| matches!(e.kind, EventKind::Braking | EventKind::BrakeEngage))
            .collect();
        let caught = last.mode == Mode::Caught && rule.is_some_and(|r| r.holds(last.v, &last.x));
        Summary {
            brakings: brakings.len(),
            resets: self
                .events
                .iter()
                .filter(|e| matches!(e.kind, EventKind::ResetUp | EventKind::ResetDown))
                .count(),
            t_level_set: self.t_level_set,
            t_switch: self.t_switch,
            caught,
            peak_torque: peak,
            peak_brake_torque: peak_b,
            t_final: last.t,
            final_state: last.x.to_vec(),
            v_final: last.v,
            max_v_increase: max_inc,
            min_cond_i: min_c,
            t_min_cond_i: t_min_c,
            braking_de: brakings
                .iter()
                .filter(|e| e.kind == EventKind::Braking)
                .map(|e| e.e_after - e.e_before)
                .collect(),
        }
    }
}

fn saturate<const N: usize>(u: Vector<N>, limit: Option<f64>) -> Vector<N> {
    match limit {
        Some(l) => u.map(|v| v.clamp(-l, l)),
        None => u,
    }
}

/// Which event functions exist.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Fn {
    Brake,
    Release,
    ResetUp,
    ResetDown,
    Switch,
}

struct Sim<'a, const N: usize, S: System<N>> {
    sys: &'a S,
    cfg: &'a Config<N>,
    mode: Mode,
    held: Option<Vector<N>>,
    run: Run<N>,
    jumps: VecDeque<f64>,
}

impl<const N: usize, S: System<N>> Sim<'_, N, S> {
    fn ls(&self) -> &LevelSet<N> {
        self.cfg.swing.level_set()
    }

    /// Motor torque and brake torque at `x` in the current mode (held input if sampled).
    fn inputs(
        &self,
        t: f64,
        terms: &Terms<N>,
        x: &State<N>,
    ) -> Result<(Vector<N>, Vector<N>), Error> {
        match self.mode {
            Mode::Braking => Ok((Vector::zeros(), self.cfg.brake.torque(terms, x))),
            _ if self.held.is_some() => {
                Ok((self.held.unwrap_or_else(Vector::zeros), Vector::zeros()))
            }
            Mode::Swing => {
                let u = self
                    .cfg
                    .swing
                    .input(terms, x)
                    .ok_or_else(|| Error::SingularLaw {
                        t,
                        state: x.to_string(),
                    })?;
                Ok((saturate(u, self.cfg.torque_limit), Vector::zeros()))
            }
            Mode::Caught => {
                let law = &self
                    .cfg
                    .catch
                    .as_ref()
                    .expect("caught implies a catch law")
                    .law;
                Ok((
                    saturate(law.input(x), self.cfg.torque_limit),
                    Vector::zeros(),
                ))
            }
        }
    }

    /// The controller's input in the current mode, computed afresh (for the hold).
    fn fresh_input(&self, t: f64, terms: &Terms<N>, x: &State<N>) -> Result<Vector<N>, Error> {
        match self.mode {
            Mode::Braking => Ok(Vector::zeros()),
            Mode::Swing => {
                let u = self
                    .cfg
                    .swing
                    .input(terms, x)
                    .ok_or_else(|| Error::SingularLaw {
                        t,
                        state: x.to_string(),
                    })?;
                Ok(saturate(u, self.cfg.torque_limit))
            }
            Mode::Caught => {
                let law = &self
                    .cfg
                    .catch
                    .as_ref()
                    .expect("caught implies a catch law")
                    .law;
                Ok(saturate(law.input(x), self.cfg.torque_limit))
            }
        }
    }

    fn rhs(&self, t: f64, x: &State<N>) -> Result<State<N>, Error> {
        let terms = x.terms(self.sys);
        if !terms.is_finite() {
            return Ok(State::new(
                Vector::repeat(f64::NAN),
                f64::NAN,
                Vector::zeros(),
                0.0,
            ));
        }
        let (u, b) = self.inputs(t, &terms, x)?;
        let (q1dd, q2dd) = terms.accelerations(&(u + b));
        Ok(State::new(x.q1dot, x.q2dot, q1dd, q2dd))
    }

    fn sample(&self, t: f64, x: &State<N>) -> Result<Sample<N>, Error> {
        let terms = x.terms(self.sys);
        if !terms.is_finite() {
            return Err(Error::SingularDynamics {
                t,
                state: x.to_string(),
            });
        }
        let (u, b) = self.inputs(t, &terms, x)?;
        let ls = self.ls();
        Ok(Sample {
            t,
            x: *x,
            u,
            brake: b,
            energy: terms.energy,
            v: ls.v(&terms, x),
            vdot: ls.vdot(&terms, x, &(u + b)),
            cond_i: ls.condition_i(&terms),
            mode: self.mode,
        })
    }

    /// Event functions active in the current mode (state events only).
    fn active(&self) -> Vec<Fn> {
        let sampled = self.cfg.rate.is_some();
        let mut v = Vec::new();
        match self.mode {
            Mode::Swing => {
                if self.cfg.swing.brakes() && !sampled {
                    v.push(Fn::Brake);
                }
                v.push(Fn::ResetUp);
                v.push(Fn::ResetDown);
                if self.cfg.catch.is_some() && !sampled {
                    v.push(Fn::Switch);
                }
            }
            Mode::Braking => {
                if !sampled {
                    v.push(Fn::Release);
                }
                v.push(Fn::ResetUp);
                v.push(Fn::ResetDown);
            }
            Mode::Caught => {}
        }
        v
    }

    /// Braking condition as a function `>= 0` in `Z1` (with `|q1dot| > mu` for a real brake).
    fn brake_value(&self, terms: &Terms<N>, x: &State<N>, u: &Vector<N>) -> f64 {
        let vd = self.ls().vdot(terms, x, u);
        match self.cfg.brake {
            Brake::Ideal => vd,
            b => vd.min(x.q1dot.norm() - b.mu()),
        }
    }

    fn value(&self, f: Fn, t: f64, x: &State<N>) -> Result<f64, Error> {
        Ok(match f {
            Fn::ResetUp => Q2_LOW - x.q2,
            Fn::ResetDown => x.q2 - Q2_HIGH,
            Fn::Release => self.cfg.brake.mu() - x.q1dot.norm(),
            Fn::Brake | Fn::Switch => {
                let terms = x.terms(self.sys);
                if f == Fn::Brake {
                    let (u, _) = self.inputs(t, &terms, x)?;
                    self.brake_value(&terms, x, &u)
                } else {
                    let v = self.ls().v(&terms, x);
                    self.cfg
                        .catch
                        .as_ref()
                        .map_or(-1.0, |c| c.rule.margin(v, x))
                }
            }
        })
    }

    fn log(
        &mut self,
        t: f64,
        kind: EventKind,
        before: State<N>,
        after: State<N>,
    ) -> Result<(), Error> {
        let tb = before.terms(self.sys);
        let ta = after.terms(self.sys);
        let ls = *self.ls();
        self.run.events.push(Event {
            t,
            kind,
            before,
            after,
            e_before: tb.energy,
            e_after: ta.energy,
            v_before: ls.v(&tb, &before),
            v_after: ls.v(&ta, &after),
        });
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

    /// Applies the events in `fired` at `t` in the stated order; returns the new state.
    fn apply(&mut self, t: f64, x: State<N>, fired: &[Fn]) -> Result<State<N>, Error> {
        let mut x = x;
        let has = |f| fired.contains(&f);
        if has(Fn::Brake) && self.mode == Mode::Swing {
            let terms = x.terms(self.sys);
            if self.cfg.brake == Brake::Ideal {
                let after = brake_jump(&terms, &x);
                self.log(t, EventKind::Braking, x, after)?;
                x = after;
            } else {
                self.mode = Mode::Braking;
                self.log(t, EventKind::BrakeEngage, x, x)?;
            }
        }
        if has(Fn::Release) && self.mode == Mode::Braking {
            self.mode = Mode::Swing;
            self.log(t, EventKind::BrakeRelease, x, x)?;
        }
        if self.mode != Mode::Caught {
            if has(Fn::ResetUp) && x.q2dot < 0.0 {
                let mut after = x;
                after.q2 += 2.0 * PI;
                self.log(t, EventKind::ResetUp, x, after)?;
                x = after;
            } else if has(Fn::ResetDown) && x.q2dot > 0.0 {
                let mut after = x;
                after.q2 -= 2.0 * PI;
                self.log(t, EventKind::ResetDown, x, after)?;
                x = after;
            }
        }
        if has(Fn::Switch) && self.mode == Mode::Swing {
            if let Some(c) = &self.cfg.catch {
                let terms = x.terms(self.sys);
                if c.rule.holds(self.ls().v(&terms, &x), &x) {
                    self.mode = Mode::Caught;
                    self.run.t_switch = Some(t);
                    self.log(t, EventKind::Switch, x, x)?;
                }
            }
        }
        Ok(x)
    }

    /// The controller's decisions at a sample instant (sampled-data) or at `t = 0`.
    fn decide(&mut self, t: f64, x: State<N>) -> Result<State<N>, Error> {
        let mut fired = Vec::new();
        let terms = x.terms(self.sys);
        if !terms.is_finite() {
            return Err(Error::SingularDynamics {
                t,
                state: x.to_string(),
            });
        }
        match self.mode {
            Mode::Swing => {
                if let Some(c) = &self.cfg.catch {
                    if c.rule.holds(self.ls().v(&terms, &x), &x) {
                        fired.push(Fn::Switch);
                    }
                }
                if fired.is_empty() && self.cfg.swing.brakes() {
                    let u = self.fresh_input(t, &terms, &x)?;
                    let moving = x.q1dot.iter().any(|v| *v != 0.0);
                    if moving && self.brake_value(&terms, &x, &u) >= 0.0 {
                        fired.push(Fn::Brake);
                    }
                }
            }
            Mode::Braking => {
                if self.cfg.brake.mu() - x.q1dot.norm() >= 0.0 {
                    fired.push(Fn::Release);
                }
            }
            Mode::Caught => {}
        }
        if fired.is_empty() {
            return Ok(x);
        }
        self.apply(t, x, &fired)
    }

    fn hold_input(&mut self, t: f64, x: &State<N>) -> Result<(), Error> {
        if self.cfg.rate.is_some() {
            self.held = None;
            let terms = x.terms(self.sys);
            self.held = Some(self.fresh_input(t, &terms, x)?);
        }
        Ok(())
    }

    fn push_sample(&mut self, t: f64, x: &State<N>) -> Result<(), Error> {
        let s = self.sample(t, x)?;
        if self.run.t_level_set.is_none() && s.v <= self.cfg.level {
            self.run.t_level_set = Some(t);
        }
        self.run.samples.push(s);
        Ok(())
    }
}

/// Simulates from `x0` until `t_end` (or `hold` seconds after the switch). `progress` is
/// called with the current time after every accepted step.
pub fn simulate<const N: usize, S: System<N>>(
    system: &S,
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
    let mut sim = Sim {
        sys: system,
        cfg,
        mode: Mode::Swing,
        held: None,
        run: Run {
            samples: Vec::new(),
            events: Vec::new(),
            t_level_set: None,
            t_switch: None,
            rhs_evals: 0,
            steps: 0,
        },
        jumps: VecDeque::new(),
    };
    let terms0 = x0.terms(system);
    if !terms0.is_finite() {
        return Err(Error::SingularDynamics {
            t: 0.0,
            state: x0.to_string(),
        });
    }
    let starts_caught = cfg
        .catch
        .as_ref()
        .is_some_and(|c| c.rule.holds(sim.ls().v(&terms0, x0), x0));
    let inside = Q2_LOW < x0.q2 && x0.q2 < Q2_HIGH;
    if !(starts_caught || inside) {
        return Err(Error::OutsideDomain {
            state: x0.to_string(),
            q2: x0.q2,
        });
    }
    let mut t = 0.0;
    let mut x = *x0;
    sim.hold_input(t, &x)?;
    sim.push_sample(t, &x)?;
    x = sim.decide(t, x)?;
    sim.hold_input(t, &x)?;
    let period = cfg.rate.map(|r| 1.0 / r);
    let mut k_sample: u64 = 0;
    let mut t_end = cfg.t_end;
    if let Some(ts) = sim.run.t_switch {
        t_end = t_end.min(ts + cfg.hold);
    }
    let simultaneous = |t: f64| 1e-12 * t.abs().max(1.0);
    while t < t_end {
        if sim.run.samples.last().map(|s| s.t) != Some(t)
            || sim.run.samples.last().map(|s| s.x) != Some(x)
        {
            sim.push_sample(t, &x)?;
        }
        let active = sim.active();
        let mut armed: Vec<bool> = Vec::with_capacity(active.len());
        for &f in &active {
            armed.push(sim.value(f, t, &x)? < 0.0);
        }
        let mut stepper = {
            let s = &sim;
            let mut f = |tt: f64, y: &State<N>| s.rhs(tt, y);
            Dopri5::new(t, x, cfg.solver, &mut f)?
        };
        // Integrate this segment until an event, a sample instant, or the end.
        loop {
            let t_limit = match period {
                Some(p) => t_end.min((k_sample + 1) as f64 * p),
                None => t_end,
            };
            let step: Step<N> = {
                let s = &sim;
                let mut f = |tt: f64, y: &State<N>| s.rhs(tt, y);
                stepper.step(t_limit, &mut f)?
            };
            sim.run.steps += 1;
            // Locate the earliest event in (t0, t1].
            let mut hits: Vec<(f64, Fn)> = Vec::new();
            for (i, &f) in active.iter().enumerate() {
                let mut err = None;
                let mut g = |tt: f64| match sim.value(f, tt, &step.eval(tt)) {
                    Ok(v) => v,
                    Err(e) => {
                        err = Some(e);
                        -1.0
                    }
                };
                let mut ta = step.t0;
                let mut ga = g(ta);
                if !armed[i] {
                    // Arm at the first sample point where the function is negative.
                    let n = cfg.samples_per_step.max(1);
                    let mut found = false;
                    for j in 1..=n {
                        let tj = step.t0 + (step.t1 - step.t0) * j as f64 / n as f64;
                        let gj = g(tj);
                        if gj < 0.0 {
                            ta = tj;
                            ga = gj;
                            found = true;
                            break;
                        }
                    }
                    if !found {
                        continue;
                    }
                    armed[i] = true;
                }
                if ta < step.t1 {
                    if let Some(te) = first_crossing(&mut g, ta, ga, step.t1, cfg.samples_per_step)
                    {
                        hits.push((te, f));
                    }
                }
                if let Some(e) = err {
                    return Err(e);
                }
            }
            let t_first = hits.iter().map(|h| h.0).fold(f64::INFINITY, f64::min);
            if let Some(p) = &mut progress {
                p(t_first.min(step.t1));
            }
            if t_first.is_finite() {
                let fired: Vec<Fn> = hits
                    .iter()
                    .filter(|h| h.0 <= t_first + simultaneous(t_first))
                    .map(|h| h.1)
                    .collect();
                let xe = step.eval(t_first);
                if !xe.is_finite() {
                    return Err(Error::BlowUp {
                        t: t_first,
                        t_good: step.t0,
                        last_good: step.eval(step.t0).to_string(),
                    });
                }
                sim.push_sample(t_first, &xe)?;
                t = t_first;
                x = sim.apply(t, xe, &fired)?;
                if let Some(ts) = sim.run.t_switch {
                    t_end = t_end.min(ts + cfg.hold);
                }
                // Under sampled-data control only resets are state events, and the held
                // input stays as it is until the next sample instant.
                break;
            }
            t = step.t1;
            x = step.y1;
            sim.push_sample(t, &x)?;
            if period.is_some() && t >= t_limit && t < t_end {
                // Sample instant: decide, then hold the new input.
                k_sample += 1;
                x = sim.decide(t, x)?;
                if let Some(ts) = sim.run.t_switch {
                    t_end = t_end.min(ts + cfg.hold);
                }
                sim.hold_input(t, &x)?;
                break;
            }
            if t >= t_end {
                break;
            }
        }
        sim.run.rhs_evals += stepper.evals;
    }
    if sim.run.samples.last().map(|s| (s.t, s.x)) != Some((t, x)) {
        sim.push_sample(t, &x)?;
    }
    Ok(sim.run)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::levelset::Gains;
    use dynamics_api::{Defaults, Linearization, Matrix, SystemInfo};

    /// Constant `M = [[1, c], [c, 1]]`, no forces.
    struct Coupled(f64);

    static INFO: SystemInfo = SystemInfo {
        name: "coupled",
        type_name: "Coupled",
        doc: "",
        source: "",
        active: &["a"],
        passive: "p",
        params: &[],
    };

    impl System<1> for Coupled {
        fn info(&self) -> &'static SystemInfo {
            &INFO
        }
        fn terms(&self, _q1: &Vector<1>, _q2: f64, q1dot: &Vector<1>, q2dot: f64) -> Terms<1> {
            let c = self.0;
            let schur = 1.0 - c * c;
            let e = 0.5 * (q1dot[0] * q1dot[0] + 2.0 * c * q1dot[0] * q2dot + q2dot * q2dot);
            Terms {
                m11: Matrix::<1>::new(1.0),
                m12: Vector::<1>::new(c),
                m22: 1.0,
                h1: Vector::<1>::zeros(),
                h2: 0.0,
                b: Matrix::<1>::new(1.0 / schur),
                a: Vector::<1>::zeros(),
                potential: 0.0,
                energy: e,
            }
        }
        fn potential(&self, _q1: &Vector<1>, _q2: f64) -> f64 {
            0.0
        }
        fn defaults(&self) -> Option<Defaults<1>> {
            None
        }
        fn linearize(
            &self,
            _: &Vector<1>,
            _: f64,
            _: &Vector<1>,
            _: f64,
            _: &Vector<1>,
        ) -> Linearization<1> {
            Linearization::nan()
        }
    }

    fn sim(sys: &Coupled, cfg: &Config<1>) -> Vec<Event<1>> {
        let mut s = Sim {
            sys,
            cfg,
            mode: Mode::Swing,
            held: None,
            run: Run {
                samples: vec![],
                events: vec![],
                t_level_set: None,
                t_switch: None,
                rhs_evals: 0,
                steps: 0,
            },
            jumps: VecDeque::new(),
        };
        let x = State::new(Vector::<1>::new(0.0), Q2_HIGH, Vector::<1>::new(1.0), 0.3);
        let after = s.apply(2.0, x, &[Fn::ResetDown, Fn::Brake]).unwrap();
        let mut ev = s.run.events.clone();
        ev.push(Event {
            t: f64::NAN,
            kind: EventKind::Switch,
            before: after,
            after,
            e_before: 0.0,
            e_after: 0.0,
            v_before: 0.0,
            v_after: 0.0,
        });
        ev
    }

    #[test]
    fn braking_and_reset_at_the_same_instant() {
        let ls = LevelSet::new(Gains::new(&[1.0], &[1.0], &[1.0], 1.0).unwrap(), 1.0).unwrap();
        let cfg = Config::new(SwingLaw::LevelSet(ls), 1.0);
        // c = 0.5: after braking q2dot = 0.3 + 0.5 = 0.8 > 0, so the reset follows.
        let ev = sim(&Coupled(0.5), &cfg);
        let kinds: Vec<EventKind> = ev.iter().map(|e| e.kind).collect();
        assert_eq!(
            kinds,
            [EventKind::Braking, EventKind::ResetDown, EventKind::Switch]
        );
        let end = ev[2].after;
        assert_eq!(end.q1dot[0], 0.0);
        assert!((end.q2dot - 0.8).abs() < 1e-15);
        assert!((end.q2 - (Q2_HIGH - 2.0 * PI)).abs() < 1e-15);
        assert!(ev[0].e_after < ev[0].e_before);
        // c = -0.5: braking turns q2dot to 0.3 - 0.5 < 0 (inward), so no reset.
        let ev = sim(&Coupled(-0.5), &cfg);
        let kinds: Vec<EventKind> = ev.iter().map(|e| e.kind).collect();
        assert_eq!(kinds, [EventKind::Braking, EventKind::Switch]);
        assert!((ev[1].after.q2 - Q2_HIGH).abs() < 1e-15 && ev[1].after.q2dot < 0.0);
    }
}
