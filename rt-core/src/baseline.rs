//! The energy-based law of Fantoni and Lozano (the baseline of Remark 6): the same `V`
//! without braking, `u = -[Kd B + Ke (E - Edes) I]^-1 [Kp q1 + Kd A + Kdelta q1dot]`, which
//! gives `Vdot = -q1dot' Kdelta q1dot`.

use crate::levelset::{check_diag, LevelSet};
use crate::state::State;
use crate::Error;
use dynamics_api::{Matrix, Terms, Vector};

/// The Fantoni-Lozano law: the level-set gains (`Kc` unused) and the damping `Kdelta`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FantoniLozano<const N: usize> {
    /// `Kp`, `Kd`, `Ke` and `E_des` (its `Kc` is not used).
    pub level_set: LevelSet<N>,
    /// Diagonal of `Kdelta`.
    pub kdelta: Vector<N>,
}

impl<const N: usize> FantoniLozano<N> {
    /// The law; every entry of `kdelta` must be finite and positive.
    pub fn new(level_set: LevelSet<N>, kdelta: &[f64]) -> Result<Self, Error> {
        Ok(Self {
            level_set,
            kdelta: check_diag("Kdelta", kdelta)?,
        })
    }

    /// The input, by a linear solve.
    pub fn law(&self, terms: &Terms<N>, x: &State<N>) -> Option<Vector<N>> {
        let g = &self.level_set.gains;
        let kd = Matrix::<N>::from_diagonal(&g.kd);
        let m =
            kd * terms.b + Matrix::<N>::identity() * (g.ke * (terms.energy - self.level_set.e_des));
        let rhs = -(g.kp.component_mul(&self.level_set.dq1(x))
            + kd * terms.a
            + self.kdelta.component_mul(&x.q1dot));
        crate::linalg::solve(&m, &rhs)
    }
}
