//! The event layer of the hybrid simulator: the event functions, their location on a step's
//! dense output, and the cheap forms that make location cost no dynamics evaluations.
//!
//! Every event function fires when it goes from `< 0` to `>= 0`. The run loop
//! ([`crate::sim`]) decides which functions are active and what a hit does; this module
//! says where in a step a function crosses.
//!
//! **Cheap forms.** Within an accepted step everything a function needs comes from the
//! step's interpolant ([`Dense`]): the state, its time derivative (so `q1dd` is the
//! derivative of the interpolated `q1dot`), and the energy as the cubic Hermite interpolant of
//! its end values and end rates `Edot = (u + brake)' q1dot` (passivity), which the run loop
//! keeps from the integrator's first-same-as-last stage. So
//! - the resets and the brake release are exact functions of the interpolated state;
//! - the braking function of (23b) is `Vdot = -q1dd' Kc q1dot` under the unsaturated law (28);
//!   under a torque limit the run loop samples the exact function instead (a cheap form of
//!   (24) with the torque interpolated over the step missed brakings right after a braking,
//!   where `q1dot` is near zero and the sign decides the re-trigger guard);
//! - the switching margin uses `V` with the interpolated energy.
//!
//! The braking and switching functions are located on their cheap forms and then
//! **polished** ([`polish`]) on the exact function (the dynamics evaluated at the
//! interpolated state), bisected to adjacent floats, as before; only this last part
//! evaluates the dynamics, a few dozen times per event instead of at every sample of every
//! step. **Pruning:** a bound on how far each interpolated component moves within the step
//! ([`Dense::radius`]) shows for most steps that a function keeps its sign, and then it is
//! not sampled at all.

use crate::dopri::Step;
use crate::state::{wrap_angle, State, Q2_HIGH, Q2_LOW};
use crate::switch::SwitchRule;
use dynamics_api::Vector;

/// The event functions of the hybrid system.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EventFn {
    /// Braking condition, `>= 0` in `Z1` (with `|q1dot| > mu` for a non-ideal brake).
    Brake,
    /// Release of a non-ideal brake, `mu - |q1dot|`.
    Release,
    /// Reset at `q2 = -3 pi/2` going down, `-3 pi/2 - q2`.
    ResetUp,
    /// Reset at `q2 = pi/2` going up, `q2 - pi/2`.
    ResetDown,
    /// The switching rule's margin.
    Switch,
}

impl EventFn {
    /// True for the functions whose cheap form is an approximation (polished on the exact one).
    pub fn needs_polish(self) -> bool {
        matches!(self, EventFn::Brake | EventFn::Switch)
    }
}

/// Most functions active at once.
pub const MAX_ACTIVE: usize = 4;

/// A set of active event functions in a fixed order, without allocation.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Active {
    fns: [EventFn; MAX_ACTIVE],
    len: usize,
}

impl Default for Active {
    fn default() -> Self {
        Self {
            fns: [EventFn::ResetUp; MAX_ACTIVE],
            len: 0,
        }
    }
}

impl Active {
    /// Adds a function.
    pub fn push(&mut self, f: EventFn) {
        assert!(
            self.len < MAX_ACTIVE,
            "more than {MAX_ACTIVE} event functions"
        );
        self.fns[self.len] = f;
        self.len += 1;
    }

    /// The functions, in order.
    pub fn as_slice(&self) -> &[EventFn] {
        &self.fns[..self.len]
    }

    /// True when `f` is in the set.
    pub fn contains(&self, f: EventFn) -> bool {
        self.as_slice().contains(&f)
    }
}

/// What the cheap forms need besides the step: the controller's constants.
#[derive(Debug, Clone, PartialEq)]
pub struct Constants<const N: usize> {
    /// Diagonals of `Kp`, `Kd`, `Kc`, and `Ke`, `E_des`.
    pub kp: Vector<N>,
    /// Diagonal of `Kd`.
    pub kd: Vector<N>,
    /// Diagonal of `Kc`.
    pub kc: Vector<N>,
    /// `Ke`.
    pub ke: f64,
    /// `E_des`.
    pub e_des: f64,
    /// The upright's active coordinates (`V` penalizes `q1 - q1*`).
    pub q1_up: Vector<N>,
    /// Release threshold of a non-ideal brake (`None` for the ideal brake).
    pub mu: Option<f64>,
    /// True when the motor torque is the unsaturated law (23a), so that `Vdot = -q1dd' Kc q1dot`
    /// (the braking function's cheap form holds only then).
    pub unsaturated: bool,
    /// The switching rule, if any.
    pub rule: Option<SwitchRule<N>>,
}

/// The interpolant of one step in the power basis, with the energy's Hermite interpolant.
#[derive(Debug, Clone, Copy)]
pub struct Dense<const N: usize> {
    /// Start of the step.
    pub t0: f64,
    /// End of the step.
    pub t1: f64,
    c: [State<N>; 5],
    e: [f64; 4],
    radius: State<N>,
}

/// The interpolated quantities at one instant.
#[derive(Debug, Clone, Copy)]
pub struct Point<const N: usize> {
    /// State.
    pub x: State<N>,
    /// Active accelerations (derivative of the interpolated `q1dot`).
    pub q1dd: Vector<N>,
    /// Energy and its rate.
    pub e: f64,
    /// Energy rate `u' q1dot`.
    pub edot: f64,
}

fn abs<const N: usize>(s: &State<N>) -> State<N> {
    State::new(s.q1.abs(), s.q2.abs(), s.q1dot.abs(), s.q2dot.abs())
}

impl<const N: usize> Dense<N> {
    /// From a step, and the energy and its rate at both ends.
    pub fn new(step: &Step<N>, e: [f64; 2], edot: [f64; 2]) -> Self {
        let ([e0, e1], [edot0, edot1]) = (e, edot);
        let h = step.t1 - step.t0;
        let (d0, d1) = (h * edot0, h * edot1);
        let c = step.power_basis();
        Self {
            t0: step.t0,
            t1: step.t1,
            radius: abs(&c[1])
                .add_scaled(1.0, &abs(&c[2]))
                .add_scaled(1.0, &abs(&c[3]))
                .add_scaled(1.0, &abs(&c[4])),
            c,
            e: [
                e0,
                d0,
                3.0 * (e1 - e0) - 2.0 * d0 - d1,
                2.0 * (e0 - e1) + d0 + d1,
            ],
        }
    }

    /// The normalized time `s` of `t`.
    pub fn s(&self, t: f64) -> f64 {
        if t >= self.t1 {
            1.0
        } else {
            (t - self.t0) / (self.t1 - self.t0)
        }
    }

    /// Everything at the normalized time `s`.
    pub fn point(&self, s: f64) -> Point<N> {
        let c = &self.c;
        let x = c[0].add_scaled(
            s,
            &c[1].add_scaled(s, &c[2].add_scaled(s, &c[3].add_scaled(s, &c[4]))),
        );
        let h = self.t1 - self.t0;
        let d =
            c[1].q1dot + (c[2].q1dot * 2.0 + (c[3].q1dot * 3.0 + c[4].q1dot * (4.0 * s)) * s) * s;
        let e = &self.e;
        Point {
            x,
            q1dd: d / h,
            e: e[0] + s * (e[1] + s * (e[2] + s * e[3])),
            edot: (e[1] + s * (2.0 * e[2] + 3.0 * s * e[3])) / h,
        }
    }

    /// A bound on `|y(s) - y(0)|` per component over the step.
    pub fn radius(&self) -> State<N> {
        self.radius
    }

    /// A bound on `|q1dd(s) - q1dd(0)|` per component over the step.
    pub fn q1dd_radius(&self) -> Vector<N> {
        let c = &self.c;
        (c[2].q1dot.abs() * 2.0 + c[3].q1dot.abs() * 3.0 + c[4].q1dot.abs() * 4.0)
            / (self.t1 - self.t0)
    }
}

impl<const N: usize> Constants<N> {
    /// `V` (15) from the state and an energy.
    fn v(&self, x: &State<N>, e: f64) -> f64 {
        let de = e - self.e_des;
        let dq = x.q1 - self.q1_up;
        0.5 * (dq.dot(&self.kp.component_mul(&dq))
            + x.q1dot.dot(&self.kd.component_mul(&x.q1dot))
            + self.ke * de * de)
    }

    /// The cheap form of `f` at an interpolated point.
    pub fn cheap(&self, f: EventFn, p: &Point<N>) -> f64 {
        let x = &p.x;
        match f {
            EventFn::ResetUp => Q2_LOW - x.q2,
            EventFn::ResetDown => x.q2 - Q2_HIGH,
            EventFn::Release => self.mu.unwrap_or(0.0) - x.q1dot.norm(),
            EventFn::Brake => {
                // Valid under the unsaturated law only (the run loop samples the exact
                // function under a torque limit).
                let vd = -p.q1dd.dot(&self.kc.component_mul(&x.q1dot));
                match self.mu {
                    None => vd,
                    Some(mu) => vd.min(x.q1dot.norm() - mu),
                }
            }
            EventFn::Switch => self
                .rule
                .as_ref()
                .map_or(-1.0, |r| r.margin(p.e, self.v(x, p.e), x)),
        }
    }

    /// `Some(true)` when `f` is `< 0` over the whole step, `Some(false)` when it is `>= 0`
    /// over the whole step, `None` when the bound cannot tell (then it is sampled).
    pub fn sign_over(&self, f: EventFn, d: &Dense<N>) -> Option<bool> {
        let r = d.radius();
        let x0 = d.c[0];
        let tell = |g0: f64, rad: f64| {
            if g0 + rad < 0.0 {
                Some(true)
            } else if g0 - rad >= 0.0 {
                Some(false)
            } else {
                None
            }
        };
        match f {
            EventFn::ResetUp => tell(Q2_LOW - x0.q2, r.q2),
            EventFn::ResetDown => tell(x0.q2 - Q2_HIGH, r.q2),
            EventFn::Release => tell(self.mu.unwrap_or(0.0) - x0.q1dot.norm(), r.q1dot.norm()),
            EventFn::Switch => {
                let rule = self.rule.as_ref()?;
                // The margin is negative when the angle criterion fails, which the bound can show.
                let ang = rule.angle_tol - wrap_angle(x0.q2 - rule.upright_q2).abs();
                (ang + r.q2 < 0.0).then_some(true)
            }
            EventFn::Brake => {
                if !self.unsaturated {
                    return None;
                }
                let rd = d.q1dd_radius();
                let a = x0.q1dot;
                let b = d.c[1].q1dot / (d.t1 - d.t0);
                let mut rad = 0.0;
                for i in 0..N {
                    rad += self.kc[i]
                        * (a[i].abs() * rd[i] + b[i].abs() * r.q1dot[i] + r.q1dot[i] * rd[i]);
                }
                let g0 = -b.dot(&self.kc.component_mul(&a));
                match (tell(g0, rad), self.mu) {
                    (s, None) => s,
                    // min(vd, |q1dot| - mu) is negative wherever either part is.
                    (Some(true), Some(_)) => Some(true),
                    (_, Some(mu)) => tell(x0.q1dot.norm() - mu, r.q1dot.norm()).filter(|n| *n),
                }
            }
        }
    }
}

/// Scans `g` over `[t0, t1]` at `samples + 1` evenly spaced points. An unarmed function is
/// armed at the first point where it is `< 0`; an armed one crosses where it goes from `< 0`
/// at one point to `>= 0` at the next. Returns the last point before the crossing where `g` was
/// negative and the crossing bisected on `g` to adjacent floats.
pub fn scan(
    g: &mut dyn FnMut(f64) -> f64,
    t0: f64,
    t1: f64,
    samples: usize,
    armed: &mut bool,
) -> Option<(f64, f64)> {
    let n = samples.max(1);
    let at = |j: usize| {
        if j == n {
            t1
        } else {
            t0 + (t1 - t0) * (j as f64 / n as f64)
        }
    };
    let mut prev = g(t0);
    let mut t_prev = t0;
    if !*armed && prev < 0.0 {
        *armed = true;
    }
    for j in 1..=n {
        let tj = at(j);
        let gj = g(tj);
        if *armed && prev < 0.0 && gj >= 0.0 {
            return Some((t_prev, bisect(g, t_prev, tj)));
        }
        if !*armed && gj < 0.0 {
            *armed = true;
        }
        prev = gj;
        t_prev = tj;
    }
    None
}

/// Refines a crossing `t_hat` of a cheap form on the exact function `g`: steps away from
/// `t_hat` by growing amounts, within `[lo, hi]`, until `g` changes sign, then bisects to
/// adjacent floats. `None` when `g` shows no crossing in `[lo, hi]` (the cheap form's sign
/// was within its error of zero): then nothing fires in this step.
pub fn polish(g: &mut dyn FnMut(f64) -> f64, t_hat: f64, lo: f64, hi: f64) -> Option<f64> {
    let mut d = (hi - lo) * 1e-9 + f64::EPSILON * t_hat.abs().max(1.0);
    if g(t_hat) >= 0.0 {
        let mut b = t_hat;
        loop {
            let a = (t_hat - d).max(lo);
            if g(a) < 0.0 {
                return Some(bisect(g, a, b));
            }
            if a <= lo {
                return None;
            }
            b = a;
            d *= 64.0;
        }
    } else {
        let mut a = t_hat;
        loop {
            let b = (t_hat + d).min(hi);
            if g(b) >= 0.0 {
                return Some(bisect(g, a, b));
            }
            if b >= hi {
                return None;
            }
            a = b;
            d *= 64.0;
        }
    }
}

/// The first `t` in `(t0, t1]` where `g` goes from `< 0` to `>= 0`, if any.
///
/// `g` is sampled at `samples + 1` evenly spaced points so that several crossings in one
/// interval are told apart; the first bracket is then bisected until its ends are adjacent
/// floats. `g0` is the value at `t0`; an exact zero there is not a crossing (the caller's
/// re-trigger guard decides whether an event function is armed at all).
pub fn first_crossing(
    g: &mut dyn FnMut(f64) -> f64,
    t0: f64,
    g0: f64,
    t1: f64,
    samples: usize,
) -> Option<f64> {
    let samples = samples.max(1);
    let mut ta = t0;
    let mut ga = g0;
    for i in 1..=samples {
        let tb = if i == samples {
            t1
        } else {
            t0 + (t1 - t0) * (i as f64 / samples as f64)
        };
        let gb = g(tb);
        if ga < 0.0 && gb >= 0.0 {
            return Some(bisect(g, ta, tb));
        }
        ta = tb;
        ga = gb;
    }
    None
}

/// Bisection on `[a, b]` with `g(a) < 0 <= g(b)`: returns the smallest float found with
/// `g >= 0`, within one float spacing of the crossing.
pub fn bisect(g: &mut dyn FnMut(f64) -> f64, mut a: f64, mut b: f64) -> f64 {
    for _ in 0..200 {
        let m = 0.5 * (a + b);
        if m <= a || m >= b {
            break;
        }
        if g(m) >= 0.0 {
            b = m;
        } else {
            a = m;
        }
    }
    b
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_crossings_in_one_interval_finds_the_first() {
        // g < 0 except on (0.3, 0.35) and (0.7, 0.9); a check of the ends alone misses both.
        let mut g = |t: f64| -(t - 0.3) * (t - 0.35) * (t - 0.7) * (t - 0.9);
        let g0 = g(0.0);
        assert!(g0 < 0.0 && g(1.0) < 0.0);
        let t = first_crossing(&mut g, 0.0, g0, 1.0, 16).unwrap();
        assert!((t - 0.3).abs() <= 2.0 * f64::EPSILON, "t = {t}");
        let mut armed = true;
        let (lo, t) = scan(&mut g, 0.0, 1.0, 16, &mut armed).unwrap();
        assert!((t - 0.3).abs() <= 2.0 * f64::EPSILON && lo < t, "t = {t}");
    }

    #[test]
    fn scan_arms_only_after_a_negative_value() {
        // g = 0 at the start (right after a jump), then negative, then crossing at 0.75.
        let mut g = |t: f64| if t == 0.0 { 0.0 } else { t - 0.75 };
        let mut armed = false;
        let (_, t) = scan(&mut g, 0.0, 1.0, 8, &mut armed).unwrap();
        assert!(armed && (t - 0.75).abs() < 1e-15);
        // Never negative: never armed, no crossing.
        let mut armed = false;
        assert!(scan(&mut |t: f64| t, 0.0, 1.0, 8, &mut armed).is_none());
        assert!(!armed);
    }

    #[test]
    fn polish_moves_a_cheap_root_onto_the_exact_one() {
        let root = 0.4 + 3e-7;
        let mut g = |t: f64| t - root;
        for t_hat in [0.4, 0.4 + 1e-6] {
            let t = polish(&mut g, t_hat, 0.0, 1.0).unwrap();
            assert!((t - root).abs() <= f64::EPSILON, "{t}");
        }
        // No exact crossing in [lo, hi]: nothing fires.
        assert_eq!(polish(&mut |_| -1.0, 0.5, 0.0, 1.0), None);
        assert_eq!(polish(&mut |_| 1.0, 0.5, 0.0, 1.0), None);
    }

    #[test]
    fn event_exactly_at_the_right_end() {
        let mut g = |t: f64| t - 0.5;
        let t = first_crossing(&mut g, 0.25, -0.25, 0.5, 4).unwrap();
        assert_eq!(t, 0.5);
    }

    #[test]
    fn zero_at_the_left_end_is_not_a_crossing() {
        let mut g = |t: f64| t;
        assert!(first_crossing(&mut g, 0.0, 0.0, 1.0, 4).is_none());
    }

    #[test]
    fn bracketing_reaches_float_precision() {
        let root = std::f64::consts::FRAC_PI_4;
        let mut g = |t: f64| t.sin() - t.cos();
        let t = first_crossing(&mut g, 0.0, -1.0, 1.0, 4).unwrap();
        assert!((t - root).abs() <= 2.0 * f64::EPSILON * root);
    }
}
