//! What a run's swing-up and catch came to, by the scale-free measures of a switching rule.

use crate::record::{End, Mode, Run};
use crate::state::wrap_angle;
use crate::switch::SwitchRule;
use dynamics_api::System;

/// How far the passive angle may fall from the upright after the switch for the catch to count
/// as held (rad): a catch from the edge of the window can overshoot by 0.5 rad, as the paper's
/// LQR does on the tiptoebot.
pub const HELD_ANGLE: f64 = std::f64::consts::FRAC_PI_4;

impl<const N: usize> Run<N> {
    /// The switch time of a held catch, as every report counts it: the run went on `hold`
    /// seconds after the switch, ends caught with `rule` ([`Run::caught`]), and the passive
    /// angle stayed within [`HELD_ANGLE`] of the upright throughout.
    pub fn t_held(&self, rule: &SwitchRule<N>, hold: f64) -> Option<f64> {
        self.t_switch.filter(|&ts| {
            self.stats.last.t >= ts + hold * (1.0 - 1e-12)
                && self.caught(Some(rule))
                && self.stats.max_angle_caught <= HELD_ANGLE
        })
    }
}

/// What a run's swing-up and catch came to, by the scale-free measures of a [`SwitchRule`].
#[derive(Debug, Clone, PartialEq)]
pub struct Outcome {
    /// First time the state is near the level set ([`SwitchRule::near_level_set`]); for a
    /// rule without an energy window, the run's first `V <= level`.
    pub t_level_set: Option<f64>,
    /// Time of the switch to the linear law.
    pub t_switch: Option<f64>,
    /// The switch time, when the catch succeeded and held: the run went on for `hold` seconds
    /// after the switch, the passive angle stayed within `pi/4` of the upright (it did not fall;
    /// a catch from the edge of the window can overshoot by 0.5 rad, as the paper's LQR does on
    /// the tiptoebot), and the last sample satisfies the rule.
    pub t_caught: Option<f64>,
    /// The largest wrapped passive-angle error after the switch (rad).
    pub max_angle_caught: f64,
    /// Brakings (ideal jumps or brake engagements).
    pub brakings: usize,
    /// Peak `|u_i|` before the switch, per active joint.
    pub peak_swing: Vec<f64>,
    /// Peak `|u_i|` after the switch (the catch), per active joint.
    pub peak_catch: Vec<f64>,
    /// Last time of the run.
    pub t_final: f64,
    /// How the run ended.
    pub end: End,
}

impl Outcome {
    /// The outcome of `run` under `rule`; `hold` is the time the run was meant to go on after
    /// the switch. Needs a recorded run ([`crate::Config::record`]) for the times and peaks.
    pub fn of<const N: usize, S: System<N>>(
        system: &S,
        run: &Run<N>,
        rule: &SwitchRule<N>,
        hold: f64,
    ) -> Self {
        let mut peak_swing = vec![0.0f64; N];
        let mut peak_catch = vec![0.0f64; N];
        let mut t_level_set = if rule.energy.is_none() {
            run.t_level_set
        } else {
            None
        };
        let mut max_angle = 0.0f64;
        let mut last_held = false;
        for s in &run.samples {
            let caught = s.mode == Mode::Caught;
            let peak = if caught {
                &mut peak_catch
            } else {
                &mut peak_swing
            };
            for (p, u) in peak.iter_mut().zip(s.u.iter()) {
                *p = p.max(u.abs());
            }
            if t_level_set.is_none() {
                let t = s.x.terms(system);
                if rule.near_level_set(&t, &s.x) == Some(true) {
                    t_level_set = Some(s.t);
                }
            }
            if caught {
                last_held = rule.holds_caught(s.energy, s.v, &s.x);
                max_angle = max_angle.max(wrap_angle(s.x.q2 - rule.upright_q2).abs());
            }
        }
        let t_final = run.stats.last.t;
        let t_caught = run.t_switch.filter(|&ts| {
            run.end == End::Completed
                && t_final >= ts + hold * (1.0 - 1e-12)
                && max_angle <= HELD_ANGLE
                && last_held
        });
        Self {
            t_level_set,
            t_switch: run.t_switch,
            t_caught,
            max_angle_caught: max_angle,
            brakings: run.stats.brakings,
            peak_swing,
            peak_catch,
            t_final,
            end: run.end,
        }
    }

    /// The largest of the peak torques, swing and catch.
    pub fn peak(&self) -> f64 {
        self.peak_swing
            .iter()
            .chain(&self.peak_catch)
            .fold(0.0, |m, v| m.max(*v))
    }
}
