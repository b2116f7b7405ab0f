//! The control law as one set of functions of `(mode, terms, state)`, shared by the core's
//! state machine ([`crate::Realtime`]), `controller`'s `Controller` (which is that machine)
//! and the simulator's continuous-time path: the swing law's view of the model (the paper's
//! conservative terms, the damped law's, or Spong's on the damped drift), its saturated
//! input, `Vdot`, the braking function and the damping compensation. Nothing here knows
//! about time, sampling or the plant. The law reads its configuration through
//! [`LawConfig`], which the core's [`crate::RtConfig`] and `controller::sim::Config`
//! implement.

use crate::brake::Brake;
use crate::command::Mode;
use crate::damped::DampedLaw;
use crate::levelset::LevelSet;
use crate::state::State;
use crate::swing::SwingLaw;
use dynamics_api::{System, Terms, Vector};

/// Each motor torque clamped to `[-limit, limit]`.
pub fn saturate<const N: usize>(u: Vector<N>, limit: Option<f64>) -> Vector<N> {
    match limit {
        Some(l) => u.map(|v| crate::clamp(v, -l, l)),
        None => u,
    }
}

/// What the law reads of a run's configuration.
pub trait LawConfig<const N: usize> {
    /// The swing-up law.
    fn swing(&self) -> &SwingLaw<N>;
    /// The brake model.
    fn brake(&self) -> Brake;
    /// Symmetric limit on each motor torque.
    fn torque_limit(&self) -> Option<f64>;
    /// The plant's damping and friction act (the model's, for the law's view).
    fn dissipation(&self) -> bool;
    /// The motor adds `D1 q1dot` to the law's torque.
    fn compensate_damping(&self) -> bool;
    /// The swing law on the model's dissipation, if any.
    fn damped_law(&self) -> Option<DampedLaw>;
    /// The linear law's (unsaturated) input at `x`; `None` without a catch.
    fn catch_input(&self, x: &State<N>) -> Option<Vector<N>>;
    /// True when the catch's rule is the basin rule (which may switch while braking).
    fn basin_switch(&self) -> bool;
}

/// The law of a run's configuration `C` on the controller's model `S`.
pub struct Law<'a, const N: usize, S, C> {
    /// The run's configuration (swing law, catch, limit, brake, damping options).
    pub cfg: &'a C,
    /// The controller's model of the plant.
    pub model: &'a S,
}

impl<const N: usize, S: System<N>, C: LawConfig<N>> Law<'_, N, S, C> {
    /// The level-set data that define `V`.
    pub fn ls(&self) -> &LevelSet<N> {
        self.cfg.swing().level_set()
    }

    /// The controller's motor torque in `mode` at `x` (`None` where the swing law's matrix
    /// is singular): the saturated swing law, zero while braking, the saturated linear law
    /// once caught. The damping compensation ([`Law::compensation`]) is not included.
    pub fn input(&self, mode: Mode, terms: &Terms<N>, x: &State<N>) -> Option<Vector<N>> {
        match mode {
            Mode::Braking => Some(Vector::zeros()),
            Mode::Swing => {
                let view = self.swing_view(terms, x);
                let (law_terms, pi) = match &view {
                    Some((v, pi)) => (v, *pi),
                    None => (terms, Vector::zeros()),
                };
                let u = self.cfg.swing().input(law_terms, x)?;
                Some(saturate(u + pi, self.cfg.torque_limit()))
            }
            Mode::Caught => Some(saturate(self.cfg.catch_input(x)?, self.cfg.torque_limit())),
        }
    }

    /// The torque `D1 q1dot` that compensates the model's active damping, when asked (the
    /// damped law pays it itself, and so does Spong's while it swings).
    pub fn compensation(&self, mode: Mode, x: &State<N>) -> Vector<N> {
        let spong = matches!(self.cfg.swing(), SwingLaw::Spong(_)) && mode == Mode::Swing;
        let own = self.cfg.damped_law().is_some() || spong;
        match self.model.dissipation() {
            Some(m) if self.cfg.compensate_damping() && !own => {
                m.damping_q1.component_mul(&x.q1dot)
            }
            _ => Vector::zeros(),
        }
    }

    /// The swing law's view of the model's terms and the torque `pi` the motor adds to its
    /// output, under a damped law and a model with dissipation; `None` otherwise (the
    /// paper's law on the terms themselves). Spong's law linearizes the model as it is: with
    /// its damping and friction (while the plant's are on), its drift is the damped model's
    /// `A_d`, so its active accelerations are the ones it asks for.
    pub fn swing_view(&self, terms: &Terms<N>, x: &State<N>) -> Option<(Terms<N>, Vector<N>)> {
        let d = self.model.dissipation()?;
        if let SwingLaw::Spong(_) = self.cfg.swing() {
            if !self.cfg.dissipation() {
                return None;
            }
            let (a_d, _) = d.accelerations(terms, &x.q1dot, x.q2dot, &Vector::zeros());
            let mut damped = *terms;
            damped.a = a_d;
            return Some((damped, Vector::zeros()));
        }
        let law = self.cfg.damped_law()?;
        Some(law.view(terms, x, &d))
    }

    /// `Vdot` of (24) for the input `u` (motor plus brake) on the swing law's view: the
    /// paper's on the model's terms, or its damped form ([`crate::damped`]).
    pub fn vdot(&self, terms: &Terms<N>, x: &State<N>, u: &Vector<N>) -> f64 {
        match self.swing_view(terms, x) {
            Some((view, pi)) => self.ls().vdot(&view, x, &(u - pi)),
            None => self.ls().vdot(terms, x, u),
        }
    }

    /// The braking condition as a function `>= 0` in `Z1` (23b) (with `|q1dot| > mu` for a
    /// real brake).
    pub fn brake_value(&self, terms: &Terms<N>, x: &State<N>, u: &Vector<N>) -> f64 {
        let vd = self.vdot(terms, x, u);
        match self.cfg.brake() {
            Brake::Ideal => vd,
            b => vd.min(x.q1dot.norm() - b.mu()),
        }
    }

    /// True when the catch's rule may switch while the brake is engaged (the basin rule
    /// switches from any mode; the box rules from the swing only, as the paper's).
    pub fn switches_from_braking(&self) -> bool {
        self.cfg.basin_switch()
    }
}
