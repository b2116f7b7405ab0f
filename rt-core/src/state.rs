//! The hybrid state `x = [q1, q2, q1dot, q2dot]` of (18) and angle helpers.

use core::f64::consts::PI;
use core::fmt;
use dynamics_api::{Terms, Vector};
#[cfg(feature = "std")]
use std::vec::Vec;

/// Lower end of the reset interval of the passive coordinate, `-3 pi/2` (20).
pub const Q2_LOW: f64 = -1.5 * PI;
/// Upper end of the reset interval of the passive coordinate, `pi/2` (20).
pub const Q2_HIGH: f64 = 0.5 * PI;

/// State of the system in the ordering of (18): `[q1, q2, q1dot, q2dot]`.
///
/// The same type holds a state derivative (`q1` then holds `q1dot`, and so on).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct State<const N: usize> {
    /// Active coordinates.
    pub q1: Vector<N>,
    /// Passive coordinate.
    pub q2: f64,
    /// Active velocities.
    pub q1dot: Vector<N>,
    /// Passive velocity.
    pub q2dot: f64,
}

impl<const N: usize> From<dynamics_api::Start<N>> for State<N> {
    fn from(s: dynamics_api::Start<N>) -> Self {
        Self::new(s.q1, s.q2, s.q1dot, s.q2dot)
    }
}

impl<const N: usize> State<N> {
    /// The state from its parts.
    pub fn new(q1: Vector<N>, q2: f64, q1dot: Vector<N>, q2dot: f64) -> Self {
        Self {
            q1,
            q2,
            q1dot,
            q2dot,
        }
    }

    /// All zeros.
    pub fn zeros() -> Self {
        Self::new(Vector::zeros(), 0.0, Vector::zeros(), 0.0)
    }

    /// The state from a slice of length `2N + 2` in the order of (18).
    pub fn from_slice(v: &[f64]) -> Option<Self> {
        if v.len() != 2 * N + 2 {
            return None;
        }
        Some(Self::new(
            Vector::from_column_slice(&v[..N]),
            v[N],
            Vector::from_column_slice(&v[N + 1..2 * N + 1]),
            v[2 * N + 1],
        ))
    }

    /// The state as a vector of length `2N + 2` in the order of (18) (with `std`).
    #[cfg(feature = "std")]
    pub fn to_vec(&self) -> Vec<f64> {
        let mut v = Vec::with_capacity(2 * N + 2);
        v.extend(self.q1.iter());
        v.push(self.q2);
        v.extend(self.q1dot.iter());
        v.push(self.q2dot);
        v
    }

    /// True when every component is finite.
    pub fn is_finite(&self) -> bool {
        self.q1.iter().all(|v| v.is_finite())
            && self.q2.is_finite()
            && self.q1dot.iter().all(|v| v.is_finite())
            && self.q2dot.is_finite()
    }

    /// `self + a * other`.
    pub fn add_scaled(&self, a: f64, other: &Self) -> Self {
        Self::new(
            self.q1 + other.q1 * a,
            self.q2 + a * other.q2,
            self.q1dot + other.q1dot * a,
            self.q2dot + a * other.q2dot,
        )
    }

    /// `a * self`.
    pub fn scale(&self, a: f64) -> Self {
        Self::new(self.q1 * a, self.q2 * a, self.q1dot * a, self.q2dot * a)
    }

    /// The components in the order of (18).
    pub fn components(&self) -> impl Iterator<Item = f64> + '_ {
        let once = core::iter::once;
        (self.q1.iter().copied())
            .chain(once(self.q2))
            .chain(self.q1dot.iter().copied())
            .chain(once(self.q2dot))
    }

    /// Largest absolute component.
    pub fn max_abs(&self) -> f64 {
        self.components().fold(0.0, |m, v| m.max(v.abs()))
    }

    /// Terms of the system at this state.
    pub fn terms<S: dynamics_api::System<N>>(&self, system: &S) -> Terms<N> {
        system.terms(&self.q1, self.q2, &self.q1dot, self.q2dot)
    }
}

impl<const N: usize> fmt::Display for State<N> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "[")?;
        for (i, v) in self.components().enumerate() {
            if i > 0 {
                write!(f, ", ")?;
            }
            write!(f, "{v:.6}")?;
        }
        write!(f, "]")
    }
}

/// An angle wrapped into `(-pi, pi]`.
pub fn wrap_angle(a: f64) -> f64 {
    let w = dynamics_api::math::rem_euclid(a + PI, 2.0 * PI) - PI;
    if w <= -PI {
        w + 2.0 * PI
    } else {
        w
    }
}

#[cfg(all(test, feature = "std"))]
mod tests {
    use super::*;
    use std::vec;

    #[test]
    fn wrap_is_in_range_and_periodic() {
        for k in -5..5 {
            let a = 0.3 + 2.0 * PI * k as f64;
            assert!((wrap_angle(a) - 0.3).abs() < 1e-12);
        }
        assert!((wrap_angle(PI) - PI).abs() < 1e-15);
        assert!((wrap_angle(-PI) - PI).abs() < 1e-15);
        // Across the reset boundary: -3pi/2 and pi/2 are the same configuration.
        assert!(wrap_angle(Q2_LOW - Q2_HIGH).abs() < 1e-12);
    }

    #[test]
    fn slice_round_trip() {
        let s = State::<2>::from_slice(&[1.0, 2.0, 3.0, 4.0, 5.0, 6.0]).unwrap();
        assert_eq!(s.q2, 3.0);
        assert_eq!(s.q2dot, 6.0);
        assert_eq!(s.to_vec(), vec![1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
        assert!(State::<2>::from_slice(&[1.0]).is_none());
    }
}
