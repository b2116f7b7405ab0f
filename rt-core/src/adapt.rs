//! The energy target's outer loop (rig key `adapt`): a departure from the paper for a plant
//! unlike its model.
//!
//! The law (23a) drives the *model's* energy to `E_des`. On a plant whose masses differ from
//! the model's, the model's energy is not conserved along the plant's free swing, so the
//! level set the law settles on is not the plant's homoclinic orbit: the passive joint turns
//! back short of the upright, or goes over it, every swing, and never enters the catch's
//! basin (the "stalls" of docs/guide/rig.md). At the upright at rest the model's energy is
//! `F(upright)` whatever the plant, so the swings themselves tell how far off the target is:
//! after each excursion of the passive joint through its upper half, the target moves by
//! `gain` times the potential the swing lacked at its apex (`F(upright) - max F`), or down by
//! the model's kinetic energy where it crossed the upright (`E - F(upright)` there). Its
//! fixed point is a swing whose apex is the upright, on the plant. A swing is measured only
//! when the law has settled: the model's energy at its apex within [`SETTLED_FRACTION`] of the
//! rise of the previous swing's (while the law still pumps, or answers the last change of
//! target, a swing short of the upright says nothing of the target). On a wrong model the law
//! itself settles short of its target (the rotary pendulum with `gamma4` 10% high: the model's
//! energy 0.018 J below `E_des`, `V` 0.016, the apex 0.55 rad short, for ever); the loop
//! moves the target until the plant's apex is at the upright, wherever the law settles.
//!
//! Between two updates the law is the paper's with a constant target, so Lemma 1 and `Vdot`
//! hold as printed; Theorem 2's conditions are checked at the nominal target only, and the
//! offset is bounded by `cap` (a fifth of `F(upright) - F(hanging)`).

use dynamics_api::Terms;

use crate::state::{wrap_angle, State};

/// Largest offset of the target, as a fraction of `F(upright) - F(hanging)`.
pub const CAP_FRACTION: f64 = 0.2;

/// A swing is measured when the model's energy at its apex differs from the previous swing's
/// by at most this fraction of `F(upright) - F(hanging)`.
pub const SETTLED_FRACTION: f64 = 0.01;

/// An excursion enters the upper half above this fraction of the way from hanging to the
/// upright (in potential), and ends below [`EXIT_FRACTION`].
const ENTER_FRACTION: f64 = 0.5;
const EXIT_FRACTION: f64 = 0.45;

/// The outer loop's state: the offset of the target and the excursion in progress.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Adapt {
    gain: f64,
    e_nominal: f64,
    f_hang: f64,
    f_up: f64,
    q2_up: f64,
    cap: f64,
    offset: f64,
    upper: bool,
    peak: f64,
    /// The model's energy at the apex so far.
    peak_energy: f64,
    /// The model's energy at the previous swing's apex.
    last_energy: Option<f64>,
    excess: Option<f64>,
    side: Option<bool>,
    updates: u32,
}

impl Adapt {
    /// The loop of gain `gain` on the nominal target `e_nominal`, with the model's potential
    /// at hanging and at the upright (passive angle `q2_up`); `None` when the two potentials
    /// do not rise to the upright (no swing to measure) or a value is not finite.
    pub fn new(gain: f64, e_nominal: f64, f_hang: f64, f_up: f64, q2_up: f64) -> Option<Self> {
        let rise = f_up - f_hang;
        let finite = [gain, e_nominal, f_hang, f_up, q2_up]
            .iter()
            .all(|v| v.is_finite());
        if !(finite && gain > 0.0 && rise > 0.0) {
            return None;
        }
        Some(Self {
            gain,
            e_nominal,
            f_hang,
            f_up,
            q2_up,
            cap: CAP_FRACTION * rise,
            offset: 0.0,
            upper: false,
            peak: f64::NEG_INFINITY,
            peak_energy: f64::NAN,
            last_energy: None,
            excess: None,
            side: None,
            updates: 0,
        })
    }

    /// Back to the nominal target, no excursion in progress.
    pub fn reset(&mut self) {
        self.offset = 0.0;
        self.upper = false;
        self.peak = f64::NEG_INFINITY;
        self.peak_energy = f64::NAN;
        self.last_energy = None;
        self.excess = None;
        self.side = None;
        self.updates = 0;
    }

    /// The target now (`E_des` plus the offset).
    pub fn target(&self) -> f64 {
        self.e_nominal + self.offset
    }

    /// Excursions measured so far.
    pub fn updates(&self) -> u32 {
        self.updates
    }

    /// One sample of the swing (model terms and estimate at it); returns the target.
    pub fn observe<const N: usize>(&mut self, terms: &Terms<N>, y: &State<N>) -> f64 {
        let f = terms.potential;
        if !(f.is_finite() && terms.energy.is_finite() && y.q2.is_finite()) {
            return self.target();
        }
        let rise = self.f_up - self.f_hang;
        let level = (f - self.f_hang) / rise;
        if !self.upper {
            if level > ENTER_FRACTION {
                self.upper = true;
                self.peak = f;
                self.peak_energy = terms.energy;
                self.excess = None;
                self.side = Some(wrap_angle(y.q2 - self.q2_up) >= 0.0);
            }
            return self.target();
        }
        if f > self.peak {
            self.peak = f;
            self.peak_energy = terms.energy;
        }
        let side = wrap_angle(y.q2 - self.q2_up) >= 0.0;
        if self.side.is_some_and(|s| s != side) {
            let over = (terms.energy - self.f_up).max(0.0);
            self.excess = Some(self.excess.map_or(over, |e: f64| e.max(over)));
        }
        self.side = Some(side);
        if level < EXIT_FRACTION {
            let settled = self
                .last_energy
                .is_some_and(|e| (self.peak_energy - e).abs() <= SETTLED_FRACTION * rise);
            if settled {
                let error = match self.excess {
                    Some(e) => -e,
                    None => self.f_up - self.peak,
                };
                self.offset = crate::clamp(self.offset + self.gain * error, -self.cap, self.cap);
                self.updates = self.updates.saturating_add(1);
            }
            self.last_energy = Some(self.peak_energy);
            self.upper = false;
        }
        self.target()
    }
}

#[cfg(all(test, feature = "std"))]
mod tests {
    use super::*;
    use dynamics_api::{Matrix, Vector};

    fn terms(potential: f64, energy: f64) -> Terms<1> {
        Terms {
            m11: Matrix::identity(),
            m12: Vector::zeros(),
            m22: 1.0,
            h1: Vector::zeros(),
            h2: 0.0,
            b: Matrix::identity(),
            a: Vector::zeros(),
            potential,
            energy,
        }
    }

    fn at(q2: f64) -> State<1> {
        State::new(Vector::zeros(), q2, Vector::zeros(), 0.0)
    }

    /// A pendulum `F = sin(q2)` (upright at pi/2, hanging at -pi/2) whose swings turn back at
    /// `apex`: one excursion through the upper half.
    fn swing(a: &mut Adapt, apex: f64) -> f64 {
        let mut e = a.target();
        let path = (0..=100)
            .map(|k| -1.0 + (apex + 1.0) * k as f64 / 100.0)
            .chain((0..=100).map(|k| apex - (apex + 1.0) * k as f64 / 100.0));
        for q2 in path {
            e = a.observe(&terms(q2.sin(), 1.0), &at(q2));
        }
        e
    }

    #[test]
    fn a_swing_short_of_the_upright_raises_the_target_by_the_gain_times_the_deficit() {
        let mut a = Adapt::new(0.5, 1.0, -1.0, 1.0, core::f64::consts::FRAC_PI_2).unwrap();
        let apex = 1.2_f64;
        // The first swing has no previous one to say the law has settled.
        assert_eq!(swing(&mut a, apex), 1.0);
        let e = swing(&mut a, apex);
        let deficit = 1.0 - apex.sin();
        assert!((e - (1.0 + 0.5 * deficit)).abs() < 1e-3, "{e}");
        assert_eq!(a.updates(), 1);
        // A swing that turns back at the upright itself leaves the target where it is.
        let before = a.target();
        let e = swing(&mut a, core::f64::consts::FRAC_PI_2);
        assert!((e - before).abs() < 1e-6);
    }

    #[test]
    fn crossing_the_upright_lowers_the_target_by_the_excess_and_the_offset_is_capped() {
        let mut a = Adapt::new(1.0, 1.0, -1.0, 1.0, core::f64::consts::FRAC_PI_2).unwrap();
        // Over the top with the model's energy 0.08 above F(upright), then down the far side,
        // twice (the first excursion only sets the reference).
        for _ in 0..2 {
            for k in 0..=200 {
                let q2 = -0.5 + 4.0 * k as f64 / 200.0;
                a.observe(&terms(q2.sin(), 1.08), &at(q2));
            }
        }
        assert!((a.target() - 0.92).abs() < 1e-9, "{}", a.target());
        for _ in 0..20 {
            swing(&mut a, 0.6);
        }
        assert!((a.target() - (1.0 + CAP_FRACTION * 2.0)).abs() < 1e-12);
        a.reset();
        assert_eq!(a.target(), 1.0);
    }

    #[test]
    fn a_swing_while_the_law_still_pumps_is_not_measured() {
        let mut a = Adapt::new(0.5, 1.0, -1.0, 1.0, core::f64::consts::FRAC_PI_2).unwrap();
        // Each swing 0.05 higher in the model's energy than the last (1.25% of the rise).
        for k in 0..5 {
            let energy = 0.5 + 0.05 * k as f64;
            for j in 0..=200 {
                let s = j as f64 / 100.0;
                let q2 = -1.0 + 2.2 * if s <= 1.0 { s } else { 2.0 - s };
                a.observe(&terms(q2.sin(), energy), &at(q2));
            }
        }
        assert_eq!((a.target(), a.updates()), (1.0, 0));
    }

    #[test]
    fn no_loop_without_a_rise_to_the_upright_or_with_a_gain_of_zero() {
        assert!(Adapt::new(0.5, 1.0, 1.0, 1.0, 0.0).is_none());
        assert!(Adapt::new(0.0, 1.0, -1.0, 1.0, 0.0).is_none());
        assert!(Adapt::new(0.5, f64::NAN, -1.0, 1.0, 0.0).is_none());
    }
}
