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

pub use underactuated_rt::{adapt, estimator};
pub mod dynamic;
pub mod law;
/// The rig's plain data and its parser live upstream, in `dynamics_api::rig`, so that a
/// description's `[rig]` table is checked where the description is.
pub use dynamics_api::rig;
pub mod sensor;

pub use underactuated_rt::excitation::{EXCITE_AMPLITUDE, EXCITE_ARM};

pub use dynamic::{DynController, DynPlant, EmbedError, Plant, Update};
pub use estimator::Estimator;
pub use law::{saturate, Law};
pub use rig::{Rig, RigError, Velocity};
/// The controller's modes, reading, command and faults (defined in the real-time core).
pub use underactuated_rt::{Command, ControlMode, Fault, FaultKind, Reading};
pub use underactuated_rt::{HandOver, Realtime, RtConfig};

use crate::outcome::HELD_ANGLE;
use crate::record::{End, Mode};
use crate::sim::{simulate, Catch, Config, SwingLaw};
use crate::state::{wrap_angle, State};
use crate::switch::SwitchRule;
use crate::Error;
use dynamics_api::{System, Vector};
use std::f64::consts::PI;
use underactuated_rt::excitation::design_excitation;
use underactuated_rt::switch::{BasinTest, Gain, Quadratic, Switch};
use underactuated_rt::RtCatch;

/// Work cap of one rollout check (integrator steps).
const ROLLOUT_MAX_STEPS: usize = 200_000;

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

/// The real-time controller over a model `S` of the plant: the core's state machine
/// ([`Realtime`], `no_std`) with the model, the run's [`Config`] and the rollout check.
#[derive(Debug, Clone)]
pub struct Controller<'m, const N: usize, S> {
    model: Model<'m, S>,
    cfg: Config<N>,
    rig: Option<Rig>,
    core: Realtime<N>,
    rollouts: Rollouts,
}

/// The rollout check as the core's [`HandOver`]: a simulation on the model, std-side.
struct RolloutCheck<'a, const N: usize, S> {
    rollouts: &'a mut Rollouts,
    cfg: &'a Config<N>,
    model: &'a S,
}

impl<const N: usize, S: System<N>> HandOver<N> for RolloutCheck<'_, N, S> {
    fn check(&mut self, may_switch: bool, t: f64, y: &State<N>) -> Option<f64> {
        self.rollouts
            .holds(self.cfg, self.model, may_switch, t, y)
            .then_some(self.rollouts.lost_level)
    }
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
        let rt = cfg.realtime(model.get(), rig)?;
        Ok(Self {
            model,
            cfg: cfg.clone(),
            rig,
            core: Realtime::new(rt),
            rollouts: Rollouts::new(0.0, cfg.lost_ratio),
        })
    }

    /// The configuration the controller was built from (the level set's `E_des` as the
    /// energy target's loop moved it).
    pub fn config(&self) -> &Config<N> {
        &self.cfg
    }

    /// The rig, if any.
    pub fn rig(&self) -> Option<&Rig> {
        self.rig.as_ref()
    }

    /// The real-time core this controller runs (its [`RtConfig`] is what a microcontroller's
    /// loop takes: `controller.core().config()` before the first update).
    pub fn core(&self) -> &Realtime<N> {
        &self.core
    }

    /// Starts over at `t0` from the reading `first` (taken as at rest unless it has
    /// velocities): the swing mode, no fault, a fresh estimator.
    pub fn reset(&mut self, t0: f64, first: &Reading<N>) {
        self.core.reset(t0, first);
        self.rollouts = Rollouts::new(t0, self.cfg.lost_ratio);
        self.sync_target();
    }

    /// The energy target's loop moves the core's `E_des`: the configuration follows.
    fn sync_target(&mut self) {
        let e_des = self.core.config().swing.level_set().e_des;
        self.cfg.swing.level_set_mut().e_des = e_des;
    }

    /// The latched fault, if any.
    pub fn fault(&self) -> Option<&Fault> {
        self.core.fault()
    }

    /// When the controller switched to the linear law.
    pub fn t_switch(&self) -> Option<f64> {
        self.core.t_switch()
    }

    /// The energy target now (the level set's `E_des`, moved by the outer loop of the rig's
    /// `adapt`) and the swings the loop has measured; `None` without the loop.
    pub fn energy_target(&self) -> Option<(f64, u32)> {
        self.core.energy_target()
    }

    /// Rollout checks run so far.
    pub fn rollouts(&self) -> usize {
        self.rollouts.count
    }

    /// A caught run is lost beyond `e' S e > lost_level rho`.
    pub fn lost_level(&self) -> f64 {
        self.core.lost_level()
    }

    /// The mode as the simulator records it (an excitation is part of the swing).
    pub fn mode(&self) -> Mode {
        self.core.mode()
    }

    /// One sample: the reading at `t` in, the command out (the core's
    /// [`Realtime::update`], with the rollout check when the rig asks for it).
    pub fn update(&mut self, t: f64, reading: &Reading<N>) -> Command<N> {
        let mut check = RolloutCheck {
            rollouts: &mut self.rollouts,
            cfg: &self.cfg,
            model: self.model.get(),
        };
        let command = self.core.update(self.model.get(), t, reading, &mut check);
        self.sync_target();
        command
    }
}

impl<const N: usize> Config<N> {
    /// The real-time core's plain configuration of this run on `model` with `rig`: the law,
    /// the brake, the catch in fixed arrays, and what the rig's controller adds, designed here
    /// once (the excitation, the energy target's loop, the dead band, the largest speed).
    pub fn realtime<S: System<N>>(
        &self,
        model: &S,
        rig: Option<Rig>,
    ) -> Result<RtConfig<N>, Error> {
        let too_many = || Error::BadParameter {
            name: "active joints of the real-time core",
            value: N as f64,
            why: "the core holds at most 8 active joints",
        };
        let catch = match &self.catch {
            None => None,
            Some(c) => {
                let law = Gain::new(|i, j| c.law.k[(i, j)], c.law.x_eq, c.law.u_eq)
                    .ok_or_else(too_many)?;
                let basin = match &c.rule.basin {
                    None => None,
                    Some(b) => Some(BasinTest {
                        basin: Quadratic::new(b.basin.x_eq, b.basin.s_row_major(), b.basin.rho)
                            .ok_or_else(too_many)?,
                        level: b.level,
                    }),
                };
                Some(RtCatch {
                    law,
                    rule: Switch {
                        test: c.rule.test(),
                        basin,
                    },
                })
            }
        };
        let velocity = rig.map_or(Velocity::Exact, |r| r.velocity);
        let est = Estimator::<N>::new(velocity);
        let (excitation, deadband, max_speed) = match &rig {
            None => (None, 0.0, f64::INFINITY),
            Some(r) => {
                let dt = r.period();
                let res = (0..=N)
                    .map(|j| est.resolution(r.quantum(j), dt))
                    .fold(0.0, f64::max);
                let ex = if r.excite {
                    let up_q2 = self.catch.as_ref().map_or(0.5 * PI, |c| c.rule.upright_q2);
                    let hang = crate::conventions::hanging_q2(up_q2);
                    let q1_up = self.swing.level_set().q1_up;
                    Some(design_excitation(model, &q1_up, hang, res))
                } else {
                    None
                };
                (ex, 1.5 * res, largest_speed(model, self))
            }
        };
        // The paper's law only: on Spong's pump it was measured neutral to harmful
        // (docs/guide/rig.md).
        let adapt = rig
            .filter(|r| r.adapt > 0.0 && matches!(self.swing, SwingLaw::LevelSet(_)))
            .and_then(|r| design_adapt(model, self, r.adapt));
        Ok(RtConfig {
            swing: self.swing,
            brake: self.brake,
            brake_delay: self.brake_delay,
            brake_dwell: self.brake_dwell,
            catch,
            torque_limit: self.torque_limit,
            dissipation: self.dissipation,
            compensate_damping: self.compensate_damping,
            damped_law: self.damped_law,
            lost_ratio: self.lost_ratio,
            rig,
            excitation,
            adapt,
            deadband,
            max_speed,
        })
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
