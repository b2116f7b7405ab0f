//! The control law as one set of functions of `(mode, terms, state)`, shared by the
//! controller object ([`super::Controller`]) and the simulator's continuous-time path: the
//! real-time core's ([`underactuated_rt::law`]) on a run's [`Config`].

use crate::sim::Config;
use crate::state::State;
use dynamics_api::Vector;
use underactuated_rt::damped::DampedLaw;
pub use underactuated_rt::law::{saturate, LawConfig};
use underactuated_rt::{Brake, SwingLaw};

/// The law of a run's [`Config`] on the controller's model (`cfg`, `model`).
pub type Law<'a, const N: usize, S> = underactuated_rt::Law<'a, N, S, Config<N>>;

impl<const N: usize> LawConfig<N> for Config<N> {
    fn swing(&self) -> &SwingLaw<N> {
        &self.swing
    }
    fn brake(&self) -> Brake {
        self.brake
    }
    fn torque_limit(&self) -> Option<f64> {
        self.torque_limit
    }
    fn dissipation(&self) -> bool {
        self.dissipation
    }
    fn compensate_damping(&self) -> bool {
        self.compensate_damping
    }
    fn damped_law(&self) -> Option<DampedLaw> {
        self.damped_law
    }
    fn catch_input(&self, x: &State<N>) -> Option<Vector<N>> {
        Some(self.catch.as_ref()?.law.input(x))
    }
    fn basin_switch(&self) -> bool {
        self.catch.as_ref().is_some_and(|c| c.rule.is_basin())
    }
}
