//! The velocity estimate from encoder angles: a filtered difference of successive readings
//! ([`Velocity::Difference`]), or an observer on the controller's model
//! ([`Velocity::Observer`]); the passive angle's difference wrapped so that the
//! simulator's reset (20) or a rig's full turn reads as the small motion it is.

use crate::state::{wrap_angle, State};
use core::f64::consts::PI;
use dynamics_api::math::exp;
use dynamics_api::rig::Velocity;
use dynamics_api::Vector;

/// The estimator's memory: the last angles and the filtered velocities.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Estimator<const N: usize> {
    kind: Velocity,
    last: Option<(f64, Vector<N>, f64)>,
    v1: Vector<N>,
    v2: f64,
    /// The observer's angles (the difference uses the readings themselves).
    p1: Vector<N>,
    p2: f64,
    /// The model's accelerations over the coming period, under the torque that acts in it.
    a1: Vector<N>,
    a2: f64,
}

impl<const N: usize> Estimator<N> {
    /// A fresh estimator (no reading yet).
    pub fn new(kind: Velocity) -> Self {
        Self {
            kind,
            last: None,
            v1: Vector::zeros(),
            v2: 0.0,
            p1: Vector::zeros(),
            p2: 0.0,
            a1: Vector::zeros(),
            a2: 0.0,
        }
    }

    /// The model's accelerations over the period that starts now (the observer's
    /// prediction; ignored by the other estimators).
    pub fn predict(&mut self, a1: Vector<N>, a2: f64) {
        if a1.iter().all(|v| v.is_finite()) && a2.is_finite() {
            self.a1 = a1;
            self.a2 = a2;
        } else {
            self.a1 = Vector::zeros();
            self.a2 = 0.0;
        }
    }

    /// Forgets every reading: the next one is taken at rest.
    pub fn reset(&mut self) {
        self.last = None;
        self.v1 = Vector::zeros();
        self.v2 = 0.0;
        self.a1 = Vector::zeros();
        self.a2 = 0.0;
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
            Velocity::Observer { bandwidth } => {
                match self.last.filter(|l| t > l.0) {
                    Some((t0, _, _)) => {
                        let dt = t - t0;
                        let (alpha, beta) = observer_gains(bandwidth, dt);
                        let h = 0.5 * dt * dt;
                        let m1 = self.p1 + self.v1 * dt + self.a1 * h;
                        let m2 = self.p2 + self.v2 * dt + self.a2 * h;
                        let r1 = q1 - m1;
                        let r2 = wrap_angle(q2 - m2);
                        self.v1 += self.a1 * dt + r1 * (beta / dt);
                        self.v2 += self.a2 * dt + r2 * (beta / dt);
                        self.p1 = m1 + r1 * alpha;
                        // On the reading's branch of the passive angle.
                        self.p2 = q2 + wrap_angle(m2 + alpha * r2 - q2);
                    }
                    None if self.last.is_none() => {
                        self.p1 = *q1;
                        self.p2 = q2;
                    }
                    None => {}
                }
                self.last = Some((t, *q1, q2));
                return State::new(self.p1, self.p2, self.v1, self.v2);
            }
            Velocity::Difference { cutoff } => {
                if let Some((t0, _, _)) = self.last.filter(|l| t > l.0) {
                    let (r1, r2) = self.raw(t, q1, q2);
                    let a = exp(-2.0 * PI * cutoff * (t - t0));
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
                let a = exp(-2.0 * PI * cutoff * dt);
                (1.0 - a) * quantum / dt
            }
            Velocity::Observer { bandwidth } => observer_gains(bandwidth, dt).1 * quantum / dt,
        }
    }
}

/// The gains `(alpha, beta)` of the observer's correction for a double pole of its error
/// dynamics at `exp(-2 pi bandwidth dt)`: `z^2 - (2 - alpha - beta) z + 1 - alpha`.
pub fn observer_gains(bandwidth: f64, dt: f64) -> (f64, f64) {
    let p = exp(-2.0 * PI * bandwidth * dt);
    (1.0 - p * p, (1.0 - p) * (1.0 - p))
}

#[cfg(all(test, feature = "std"))]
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
    fn the_observer_follows_a_parabola_with_its_acceleration_and_quantized_angles() {
        let mut e = Estimator::<1>::new(Velocity::Observer { bandwidth: 10.0 });
        let q = 2.0 * PI / 2048.0;
        let quant = |v: f64| (v / q).round() * q;
        let mut worst: f64 = 0.0;
        for k in 0..3000 {
            let t = k as f64 * 1e-3;
            let x = e.update(
                t,
                &Vector::from_element(quant(0.5 * t * t)),
                quant(-1.0),
                None,
            );
            e.predict(Vector::from_element(1.0), 0.0);
            if k > 500 {
                worst = worst.max((x.q1dot[0] - t).abs());
            }
            assert!(x.q2dot.abs() < 1e-12);
        }
        // One count over the bandwidth's time scale, at most.
        assert!(worst < q * 2.0 * PI * 10.0, "{worst}");
    }

    #[test]
    fn a_wrap_of_the_passive_angle_is_not_a_jump() {
        let mut e = Estimator::<1>::new(Velocity::Difference { cutoff: 1e4 });
        e.update(0.0, &Vector::zeros(), 0.5 * PI - 1e-4, None);
        let x = e.update(1e-3, &Vector::zeros(), -1.5 * PI + 1e-4, None);
        assert!((x.q2dot - 0.2).abs() < 0.01, "{}", x.q2dot);
    }
}
