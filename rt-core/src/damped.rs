//! The swing law on the damped model (`simulate --damped-law`): the paper's derivation of
//! (23a) redone with the plant's dissipation, for robots whose joints are damped.
//!
//! The paper's model is conservative, so `Edot = u' q1dot` and (26) makes `Vdot` exactly
//! `-q1dd' Kc q1dot`. With damping and friction, `M qdd + h + D qd + f sgn(qd) = [u; 0]`:
//!
//! - `q1dd = A_d + B u`, where `A_d` is `A` of the damped model
//!   ([`dynamics_api::Dissipation::accelerations`] at `u = 0`);
//! - `Edot = u' q1dot - P`, with the dissipated power `P = P1 + P2`, `P1 = f1' q1dot` at the
//!   active joints and `P2 = f2 q2dot` at the passive one (`f` the dissipative forces).
//!
//! `P1` is a product with `q1dot`, so the motor can pay it exactly: `pi1 = f1`. `P2` is not
//! (the passive joint loses energy while the active ones stand still); it is routed through
//! the active joints' power by `pi2 = P2 q1dot / (|q1dot|^2 + w^2)`, so that `pi2' q1dot`
//! equals `P2` up to the factor `|q1dot|^2 / (|q1dot|^2 + w^2)` (`w` is
//! [`DampedLaw::speed`]). With `pi = pi1 + pi2`, (24) reads
//!
//! `Vdot = [Kp q1 + Kd q1dd + Ke (E - Edes) (u - pi)]' q1dot - Ke (E - Edes) R`,
//!
//! `R = P2 w^2 / (|q1dot|^2 + w^2) >= 0`. Solving (26) for `u - pi` instead of `u` is the
//! paper's law (23a) on terms whose drift is `A' = A_d + B pi`, and the motor adds `pi`:
//! `u = pi - [(Kd + Kc) B + Ke (E - Edes) I]^-1 [Kp q1 + (Kd + Kc) A']`. Then
//! `Vdot = -q1dd' Kc q1dot - Ke (E - Edes) R`: the first part is the paper's (28), which the
//! braking set (23b) keeps non-positive (evaluated on the same shifted terms); the second is
//! what the active joints cannot pay, positive below the level set and vanishing as
//! `|q1dot| >> w`. Without dissipation `pi = 0` and `A' = A`: the paper's law.
//!
//! This departs from the paper, whose Theorem 2 assumes the conservative model; no
//! guarantee is claimed for it.

use crate::state::State;
use dynamics_api::{Dissipation, Terms, Vector};

/// The law on the damped model; see the module docs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DampedLaw {
    /// The active speed `w` (rad/s, or m/s) below which the passive joint's loss is only
    /// partly routed through the active joints; it bounds the routing torque by
    /// `P2 / (2 w)`.
    pub speed: f64,
}

impl DampedLaw {
    /// The swing law's view of `terms` at `x` under the model's dissipation `d`: the terms
    /// with the drift `A' = A_d + B pi`, and `pi`, the torque the motor adds to the law's.
    pub fn view<const N: usize>(
        &self,
        terms: &Terms<N>,
        x: &State<N>,
        d: &Dissipation<N>,
    ) -> (Terms<N>, Vector<N>) {
        let (f1, f2) = d.forces(&x.q1dot, x.q2dot);
        let (a_d, _) = d.accelerations(terms, &x.q1dot, x.q2dot, &Vector::zeros());
        let p2 = f2 * x.q2dot;
        let w2 = self.speed * self.speed;
        let pi = f1 + x.q1dot * (p2 / (x.q1dot.norm_squared() + w2));
        let mut shifted = *terms;
        shifted.a = a_d + terms.b * pi;
        (shifted, pi)
    }

    /// The part of `Vdot` the active joints cannot pay, `-Ke (E - Edes) R` without `Ke (E -
    /// Edes)`: `R = P2 w^2 / (|q1dot|^2 + w^2)`.
    pub fn residual<const N: usize>(&self, x: &State<N>, d: &Dissipation<N>) -> f64 {
        let (_, f2) = d.forces(&x.q1dot, x.q2dot);
        let w2 = self.speed * self.speed;
        f2 * x.q2dot * w2 / (x.q1dot.norm_squared() + w2)
    }
}

#[cfg(all(test, feature = "std"))]
mod tests {
    use super::*;
    use crate::levelset::{Gains, LevelSet};
    use dynamics_api::{Matrix, Vector};

    /// Terms of a made-up two-joint system at one state (only `M`, `h`, `A`, `B` and the
    /// energy matter to the law).
    fn terms() -> Terms<1> {
        let m11 = Matrix::<1>::new(0.9);
        let m12 = Vector::<1>::new(0.3);
        let m22 = 1.7;
        let h1 = Vector::<1>::new(0.4);
        let h2 = -0.8;
        let b = Matrix::<1>::new(1.0 / (0.9 - 0.3 * 0.3 / 1.7));
        let a = b * (m12 * (h2 / m22) - h1);
        Terms {
            m11,
            m12,
            m22,
            h1,
            h2,
            a,
            b,
            potential: 0.2,
            energy: 0.5,
        }
    }

    fn diss() -> Dissipation<1> {
        Dissipation {
            damping_q1: Vector::<1>::new(0.05),
            damping_q2: 0.07,
            friction_q1: Vector::<1>::new(0.0),
            friction_q2: 0.0,
        }
    }

    /// `Vdot` of the damped plant under the law equals `-q1dd' Kc q1dot - Ke (E - Edes) R`,
    /// computed independently from the damped accelerations and `Edot = u' q1dot - P`.
    #[test]
    fn the_damped_law_gives_the_derived_vdot() {
        let t = terms();
        let d = diss();
        let ls = LevelSet::new(Gains::new(&[0.3], &[0.8], &[0.2], 0.6).unwrap(), 1.4).unwrap();
        let law = DampedLaw { speed: 0.4 };
        for (q1dot, q2dot) in [(0.7, -1.3), (-0.05, 2.0), (1e-4, 0.9), (-2.0, -0.4)] {
            let x = State::new(Vector::<1>::new(0.25), 0.6, Vector::<1>::new(q1dot), q2dot);
            let (view, pi) = law.view(&t, &x, &d);
            let u = ls.law(&view, &x).unwrap() + pi;
            let (q1dd, _) = d.accelerations(&t, &x.q1dot, x.q2dot, &u);
            let edot = u.dot(&x.q1dot) - d.power(&x.q1dot, x.q2dot);
            let g = &ls.gains;
            let de = t.energy - ls.e_des;
            let vdot = (g.kp.component_mul(&ls.dq1(&x)) + g.kd.component_mul(&q1dd)).dot(&x.q1dot)
                + g.ke * de * edot;
            let derived =
                -q1dd.dot(&g.kc.component_mul(&x.q1dot)) - g.ke * de * law.residual(&x, &d);
            assert!(
                (vdot - derived).abs() <= 1e-12 * (1.0 + vdot.abs()),
                "q1dot {q1dot}: Vdot {vdot} vs derived {derived}"
            );
            // The braking function on the shifted terms is the paper's (28) part.
            let bf = ls.braking_function(&view, &x, &(u - pi));
            assert!((bf - q1dd.dot(&g.kc.component_mul(&x.q1dot))).abs() <= 1e-12);
        }
    }

    /// Without dissipation the view is the terms themselves and `pi = 0`.
    #[test]
    fn without_dissipation_it_is_the_papers_law() {
        let t = terms();
        let x = State::new(Vector::<1>::new(0.25), 0.6, Vector::<1>::new(0.3), -1.0);
        let (view, pi) = DampedLaw { speed: 0.4 }.view(&t, &x, &Dissipation::none());
        assert_eq!(pi, Vector::<1>::zeros());
        assert_eq!(view, t);
    }
}
