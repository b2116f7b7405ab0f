//! Spong's swing-up by collocated partial feedback linearization (Spong 1995; the energy
//! form of Drake's `AcrobotSpongController`), a swing-up law beside the paper's.
//!
//! The active accelerations are `q1dd = A + B u` (9a), so the input `u = B^-1 (v - A)` makes
//! them any `v` we like (collocated partial feedback linearization; `B^-1` is the Schur
//! complement, invertible wherever the model is). The outer loop is a PD servo of the active
//! joints to the upright plus an energy pump:
//!
//! `v = -Kp (q1 - q1*) - Kd q1dot + sat(ke (E_des - E) q2dot)`,
//!
//! so below the level set the active joints are driven against (or with) the passive joint's
//! velocity, by an amount that vanishes on the level set and is bounded by the pump's limit.
//! `ke` is signed, per active joint. For an acrobot whose elbow angle is relative to the
//! shoulder and turns the same way, `ke < 0` pumps: it is Spong 1996's sign, whose
//! `theta2ddot_d` has `+k3 (E - E_goal) theta1dot` (Drake's `Spong96.m`); our acrobot with
//! Drake's parameters is caught with `ke = -5` and stays hanging with `ke = +5`. Unlike the paper's law, nothing bounds `V` of (15)
//! here: the active joints may swing as far as the pump drives them, which is what lets this
//! law bring energy into a robot whose passive joint is damped (there, (26) keeps the active
//! joints near `q1*` and the passive joint's loss wins; see the results on the double
//! pendulum). No braking; no guarantee (Spong's argument is a heuristic); the catch is the
//! switch to the linear law on its verified basin, as for every swing law here.

use crate::levelset::{check_diag, LevelSet};
use crate::state::State;
use crate::Error;
use dynamics_api::{Terms, Vector};

/// Spong's law: the PD servo's gains, the pump's gain and the target energy.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Spong<const N: usize> {
    /// `E_des` and `q1*` (its gains define the `V` reported beside the run, not this law).
    pub level_set: LevelSet<N>,
    /// Diagonal of the servo's stiffness `Kp` (1/s^2).
    pub kp: Vector<N>,
    /// Diagonal of the servo's damping `Kd` (1/s).
    pub kd: Vector<N>,
    /// The pump's gain per active joint, signed (1/(J s) for an angle).
    pub ke: Vector<N>,
    /// Bound on each joint's pump term (1/s^2 for an angle; infinite for none), as the
    /// `k3limit` of Spong 1996's form in Drake.
    pub pump_limit: f64,
}

impl<const N: usize> Spong<N> {
    /// The law; `kp` and `kd` must be finite and positive, `ke` finite and not zero.
    pub fn new(
        level_set: LevelSet<N>,
        kp: &[f64],
        kd: &[f64],
        ke: &[f64],
        pump_limit: f64,
    ) -> Result<Self, Error> {
        if pump_limit.is_nan() || pump_limit <= 0.0 {
            return Err(Error::BadParameter {
                name: "spong pump limit",
                value: pump_limit,
                why: "must be > 0 (infinite for none)",
            });
        }
        let kp = check_diag("spong kp", kp)?;
        let kd = check_diag("spong kd", kd)?;
        // `check_diag` of `|ke|` (the signs are free), without collecting it.
        if ke.len() != N {
            return Err(Error::GainSize {
                name: "spong ke",
                expected: N,
                got: ke.len(),
            });
        }
        for (index, v) in ke.iter().enumerate() {
            let value = v.abs();
            if !(value.is_finite() && value > 0.0) {
                return Err(Error::GainSign {
                    name: "spong ke",
                    index,
                    value,
                });
            }
        }
        Ok(Self {
            level_set,
            kp,
            kd,
            ke: Vector::from_column_slice(ke),
            pump_limit,
        })
    }

    /// The outer loop's active accelerations `v` at `x`.
    pub fn reference(&self, terms: &Terms<N>, x: &State<N>) -> Vector<N> {
        let pump = (self.ke * ((self.level_set.e_des - terms.energy) * x.q2dot))
            .map(|p| crate::clamp(p, -self.pump_limit, self.pump_limit));
        -self.kp.component_mul(&self.level_set.dq1(x)) - self.kd.component_mul(&x.q1dot) + pump
    }

    /// The input `u = B^-1 (v - A)`, by a linear solve (`None` if `B` is singular).
    pub fn law(&self, terms: &Terms<N>, x: &State<N>) -> Option<Vector<N>> {
        crate::linalg::solve(&terms.b, &(self.reference(terms, x) - terms.a))
    }
}

#[cfg(all(test, feature = "std"))]
mod tests {
    use super::*;
    use crate::levelset::Gains;
    use dynamics_api::Matrix;

    fn terms() -> Terms<2> {
        let m11 = Matrix::<2>::new(1.3, 0.2, 0.2, 0.7);
        let m12 = Vector::<2>::new(0.4, -0.1);
        let m22 = 0.9;
        let s = m11 - m12 * m12.transpose() / m22;
        let b = s.try_inverse().unwrap();
        Terms {
            m11,
            m12,
            m22,
            h1: Vector::<2>::new(0.3, -0.2),
            h2: 0.5,
            b,
            a: Vector::<2>::new(-0.7, 0.25),
            potential: 1.0,
            energy: 2.0,
        }
    }

    fn law() -> Spong<2> {
        let g = Gains::<2>::new(&[1.0; 2], &[1.0; 2], &[1.0; 2], 1.0).unwrap();
        let ls = LevelSet::new(g, 5.0)
            .unwrap()
            .about(Vector::<2>::new(0.1, -0.2));
        Spong::new(ls, &[50.0, 40.0], &[5.0, 4.0], &[3.0, -2.0], f64::INFINITY).unwrap()
    }

    /// The input makes the active accelerations of (9a) equal the outer loop's reference.
    #[test]
    fn linearizes_the_active_joints() {
        let (t, l) = (terms(), law());
        let x = State::new(
            Vector::<2>::new(0.4, 0.9),
            -1.1,
            Vector::<2>::new(-0.3, 0.8),
            1.7,
        );
        let u = l.law(&t, &x).unwrap();
        let (q1dd, _) = t.accelerations(&u);
        let v = l.reference(&t, &x);
        let mut bounded = l;
        bounded.pump_limit = 1.0;
        let vb = bounded.reference(&t, &x);
        assert!((vb - v).abs().max() > 1.0, "the pump's bound acts");
        assert!(
            (vb[0] - (-50.0 * 0.3 - 5.0 * -0.3 + 1.0)).abs() < 1e-12,
            "{vb}"
        );
        assert!(
            (q1dd - v).norm() < 1e-12 * v.norm().max(1.0),
            "{q1dd} vs {v}"
        );
        // v by hand: -Kp (q1 - q1*) - Kd q1dot + ke (Edes - E) q2dot.
        let by_hand = Vector::<2>::new(
            -50.0 * 0.3 - 5.0 * -0.3 + 3.0 * 3.0 * 1.7,
            -40.0 * 1.1 - 4.0 * 0.8 - 2.0 * 3.0 * 1.7,
        );
        assert!((v - by_hand).norm() < 1e-12, "{v} vs {by_hand}");
    }

    /// On the level set the pump is off: the law is the servo alone.
    #[test]
    fn pump_vanishes_on_the_level_set() {
        let (mut t, l) = (terms(), law());
        t.energy = l.level_set.e_des;
        let x = State::new(Vector::<2>::new(0.1, -0.2), 0.3, Vector::zeros(), 2.5);
        assert!(l.reference(&t, &x).norm() == 0.0);
    }

    #[test]
    fn refuses_bad_gains() {
        let ls = law().level_set;
        let inf = f64::INFINITY;
        assert!(Spong::<2>::new(ls, &[1.0, -1.0], &[1.0; 2], &[1.0; 2], inf).is_err());
        assert!(Spong::<2>::new(ls, &[1.0; 2], &[1.0; 2], &[0.0, 1.0], inf).is_err());
        assert!(Spong::<2>::new(ls, &[1.0; 2], &[1.0], &[1.0; 2], inf).is_err());
        assert!(Spong::<2>::new(ls, &[1.0; 2], &[1.0; 2], &[f64::NAN, 1.0], inf).is_err());
        assert!(Spong::<2>::new(ls, &[1.0; 2], &[1.0; 2], &[1.0; 2], 0.0).is_err());
        assert!(Spong::<2>::new(ls, &[1.0; 2], &[1.0; 2], &[1.0; 2], f64::NAN).is_err());
        assert!(Spong::<2>::new(ls, &[1.0; 2], &[1.0; 2], &[1.0; 2], 2.0).is_ok());
    }
}
