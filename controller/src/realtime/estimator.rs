//! The velocity estimate from encoder angles: a filtered difference of successive readings
//! ([`super::rig::Velocity::Difference`]), the passive angle's difference wrapped so that
//! the simulator's reset (20) or a rig's full turn reads as the small motion it is.

use super::rig::Velocity;
use crate::state::{wrap_angle, State};
use dynamics_api::Vector;
use std::f64::consts::PI;

/// The estimator's memory: the last angles and the filtered velocities.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Estimator<const N: usize> {
    kind: Velocity,
    last: Option<(f64, Vector<N>, f64)>,
    v1: Vector<N>,
    v2: f64,
}

impl<const N: usize> Estimator<N> {
    /// A fresh estimator (no reading yet).
    pub fn new(kind: Velocity) -> Self {
        Self {
            kind,
            last: None,
            v1: Vector::zeros(),
            v2: 0.0,
        }
    }

    /// Forgets every reading: the next one is taken at rest.
    pub fn reset(&mut self) {
        self.last = None;
        self.v1 = Vector::zeros();
        self.v2 = 0.0;
    }

    /// The raw (unfiltered) velocities the reading `(q1, q2)` at `t` implies, without taking
    /// it in; zero for the first reading.
    pub fn raw(&self, t: f64, q1: &Vector<N>, q2: f64) -> (Vector<N>, f64) {
        match self.last {
            Some((t0, p1, p2)) if t > t0 => {
                let dt = t - t0;
                ((q1 - p1) / dt, wrap_angle(q2 - p2) / dt)
            }
            _ => (Vector::zeros(), 0.0),
        }
    }

    /// Takes in the reading `(q1, q2)` at `t` (or its exact velocities, with
    /// [`Velocity::Exact`]) and returns the estimated state.
    pub fn update(
        &mut self,
        t: f64,
        q1: &Vector<N>,
        q2: f64,
        qdot: Option<(Vector<N>, f64)>,
    ) -> State<N> {
        match self.kind {
            Velocity::Exact => {
                let (v1, v2) = qdot.unwrap_or((Vector::zeros(), 0.0));
                self.v1 = v1;
                self.v2 = v2;
            }
            Velocity::Difference { cutoff } => {
                if let Some((t0, _, _)) = self.last.filter(|l| t > l.0) {
                    let (r1, r2) = self.raw(t, q1, q2);
                    let a = (-2.0 * PI * cutoff * (t - t0)).exp();
                    self.v1 = self.v1 * a + r1 * (1.0 - a);
                    self.v2 = self.v2 * a + r2 * (1.0 - a);
                }
            }
        }
        self.last = Some((t, *q1, q2));
        State::new(*q1, q2, self.v1, self.v2)
    }

    /// Replaces the velocity estimate (after a commanded braking jump, whose result the
    /// controller predicts on its model).
    pub fn set_velocity(&mut self, v1: Vector<N>, v2: f64) {
        self.v1 = v1;
        self.v2 = v2;
    }

    /// The smallest nonzero velocity estimate one count of `quantum` produces in one period
    /// `dt` (the estimate's resolution), `0` for exact velocities.
    pub fn resolution(&self, quantum: f64, dt: f64) -> f64 {
        match self.kind {
            Velocity::Exact => 0.0,
            Velocity::Difference { cutoff } => {
                let a = (-2.0 * PI * cutoff * dt).exp();
                (1.0 - a) * quantum / dt
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_ramp_is_estimated_at_its_slope() {
        let mut e = Estimator::<1>::new(Velocity::Difference { cutoff: 50.0 });
        let mut x = State::zeros();
        for k in 0..2000 {
            let t = k as f64 * 1e-3;
            x = e.update(t, &Vector::from_element(0.3 * t), -1.0 + 2.0 * t, None);
        }
        assert!((x.q1dot[0] - 0.3).abs() < 1e-9, "{}", x.q1dot[0]);
        assert!((x.q2dot - 2.0).abs() < 1e-9, "{}", x.q2dot);
    }

    #[test]
    fn a_wrap_of_the_passive_angle_is_not_a_jump() {
        let mut e = Estimator::<1>::new(Velocity::Difference { cutoff: 1e4 });
        e.update(0.0, &Vector::zeros(), 0.5 * PI - 1e-4, None);
        let x = e.update(1e-3, &Vector::zeros(), -1.5 * PI + 1e-4, None);
        assert!((x.q2dot - 0.2).abs() < 0.01, "{}", x.q2dot);
    }
}
