//! The swing-up law of a run: the paper's, or one of the baselines.

use crate::baseline::FantoniLozano;
use crate::levelset::LevelSet;
use crate::spong::Spong;
use crate::state::State;
use dynamics_api::{Terms, Vector};

/// The swing-up law.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SwingLaw<const N: usize> {
    /// The paper's law (23a) with braking in `Z1` (23b).
    LevelSet(LevelSet<N>),
    /// The Fantoni-Lozano baseline of Remark 6 (no braking).
    FantoniLozano(FantoniLozano<N>),
    /// Spong's collocated partial feedback linearization with an energy pump (no braking).
    Spong(Spong<N>),
}

impl<const N: usize> SwingLaw<N> {
    /// The level-set data (gains, `E_des`) that define `V`.
    pub fn level_set(&self) -> &LevelSet<N> {
        match self {
            SwingLaw::LevelSet(l) => l,
            SwingLaw::FantoniLozano(f) => &f.level_set,
            SwingLaw::Spong(s) => &s.level_set,
        }
    }

    /// The level-set data, to change (the controller's outer loop on `E_des`).
    pub fn level_set_mut(&mut self) -> &mut LevelSet<N> {
        match self {
            SwingLaw::LevelSet(l) => l,
            SwingLaw::FantoniLozano(f) => &mut f.level_set,
            SwingLaw::Spong(s) => &mut s.level_set,
        }
    }

    /// The unsaturated input.
    pub fn input(&self, terms: &Terms<N>, x: &State<N>) -> Option<Vector<N>> {
        match self {
            SwingLaw::LevelSet(l) => l.law(terms, x),
            SwingLaw::FantoniLozano(f) => f.law(terms, x),
            SwingLaw::Spong(s) => s.law(terms, x),
        }
    }

    /// True for the law that brakes.
    pub fn brakes(&self) -> bool {
        matches!(self, SwingLaw::LevelSet(_))
    }
}
