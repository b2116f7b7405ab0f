//! The energy-level-set controller of Theorem 2: `V` (15), the law (23a), `Vdot` (28), the
//! braking set `Z1` (23b) and the braking jump (17) along the impulse line (12).

use crate::state::State;
use crate::Error;
use dynamics_api::{Defaults, Matrix, Terms, Vector};

/// Diagonal gains `Kp`, `Kd`, `Kc` and the scalar `Ke`, all checked positive.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gains<const N: usize> {
    /// Diagonal of `Kp`.
    pub kp: Vector<N>,
    /// Diagonal of `Kd`.
    pub kd: Vector<N>,
    /// Diagonal of `Kc`.
    pub kc: Vector<N>,
    /// `Ke`.
    pub ke: f64,
}

pub(crate) fn check_diag<const N: usize>(
    name: &'static str,
    v: &[f64],
) -> Result<Vector<N>, Error> {
    if v.len() != N {
        return Err(Error::GainSize {
            name,
            expected: N,
            got: v.len(),
        });
    }
    for (index, &value) in v.iter().enumerate() {
        if !(value.is_finite() && value > 0.0) {
            return Err(Error::GainSign { name, index, value });
        }
    }
    Ok(Vector::from_column_slice(v))
}

impl<const N: usize> Gains<N> {
    /// Gains from slices (the diagonals); every entry must be finite and positive.
    pub fn new(kp: &[f64], kd: &[f64], kc: &[f64], ke: f64) -> Result<Self, Error> {
        let kp = check_diag("Kp", kp)?;
        let kd = check_diag("Kd", kd)?;
        let kc = check_diag("Kc", kc)?;
        check_diag::<1>("Ke", &[ke])?;
        Ok(Self { kp, kd, kc, ke })
    }

    /// The gains of a system's `[control]` table, if it gives them.
    pub fn from_defaults(d: &Defaults<N>) -> Result<Self, Error> {
        let g = d.gains.ok_or(Error::NoDefaultGains)?;
        Self::new(g.kp.as_slice(), g.kd.as_slice(), g.kc.as_slice(), g.ke)
    }
}

/// `B^-1 = M11 - M12 M12' / M22`, computed without inverting `B`.
pub fn b_inverse<const N: usize>(t: &Terms<N>) -> Matrix<N> {
    t.m11 - t.m12 * t.m12.transpose() / t.m22
}

/// The energy-level-set controller: gains and the target energy `E_des`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LevelSet<const N: usize> {
    /// The gains.
    pub gains: Gains<N>,
    /// Desired energy `E_des`.
    pub e_des: f64,
    /// The upright's active coordinates `q1*`: `V` and the law penalize `q1 - q1*`, so an
    /// upright with `q1* != 0` is as good as one with `q1* = 0` (the paper's convention).
    pub q1_up: Vector<N>,
}

impl<const N: usize> LevelSet<N> {
    /// A controller; `e_des` must be finite.
    pub fn new(gains: Gains<N>, e_des: f64) -> Result<Self, Error> {
        if !e_des.is_finite() {
            return Err(Error::BadParameter {
                name: "E_des",
                value: e_des,
                why: "must be finite",
            });
        }
        Ok(Self {
            gains,
            e_des,
            q1_up: Vector::zeros(),
        })
    }

    /// The same controller about an upright with active coordinates `q1_up`.
    pub fn about(mut self, q1_up: Vector<N>) -> Self {
        self.q1_up = q1_up;
        self
    }

    /// `q1 - q1*`.
    pub fn dq1(&self, x: &State<N>) -> Vector<N> {
        x.q1 - self.q1_up
    }

    /// The Lyapunov-like function `V` (15).
    pub fn v(&self, terms: &Terms<N>, x: &State<N>) -> f64 {
        let g = &self.gains;
        let de = terms.energy - self.e_des;
        let dq = self.dq1(x);
        0.5 * (dq.dot(&g.kp.component_mul(&dq))
            + x.q1dot.dot(&g.kd.component_mul(&x.q1dot))
            + g.ke * de * de)
    }

    /// The continuous law (23a), by a linear solve of
    /// `[(Kd + Kc) B + Ke (E - Edes) I] u = -[Kp q1 + (Kd + Kc) A]`.
    pub fn law(&self, terms: &Terms<N>, x: &State<N>) -> Option<Vector<N>> {
        let g = &self.gains;
        let kdc = g.kd + g.kc;
        // diag(kdc) B + Ke (E - Edes) I, by scaling rows (no N x N products).
        let shift = g.ke * (terms.energy - self.e_des);
        let mut m = terms.b;
        for i in 0..N {
            for j in 0..N {
                m[(i, j)] *= kdc[i];
            }
            m[(i, i)] += shift;
        }
        let rhs = -(g.kp.component_mul(&self.dq1(x)) + kdc.component_mul(&terms.a));
        crate::linalg::solve(&m, &rhs)
    }

    /// `Vdot` for any input `u`, from (24): `[Kp q1 + Kd q1dd + Ke (E - Edes) u]' q1dot`.
    pub fn vdot(&self, terms: &Terms<N>, x: &State<N>, u: &Vector<N>) -> f64 {
        let g = &self.gains;
        let q1dd = terms.a + terms.b * u;
        (g.kp.component_mul(&self.dq1(x))
            + g.kd.component_mul(&q1dd)
            + u * (g.ke * (terms.energy - self.e_des)))
            .dot(&x.q1dot)
    }

    /// The braking function `[A + B u]' Kc q1dot` of (23b); under (23a) `Vdot` equals its
    /// negative (28), and `x` is in `Z1` when it is `<= 0` with `q1dot != 0`.
    pub fn braking_function(&self, terms: &Terms<N>, x: &State<N>, u: &Vector<N>) -> f64 {
        (terms.a + terms.b * u).dot(&self.gains.kc.component_mul(&x.q1dot))
    }

    /// Lemma 2, in the corrected form of Appendix 8.2: the jump in `V` of a braking at `x`.
    pub fn lemma2_dv(&self, terms: &Terms<N>, x: &State<N>) -> f64 {
        let g = &self.gains;
        let binv = b_inverse(terms);
        let w = x.q1dot.dot(&(binv * x.q1dot));
        let e_plus = terms.energy - 0.5 * w;
        let m = binv * (0.25 * g.ke * w)
            + Matrix::from_diagonal(&g.kd)
            + binv * (g.ke * (e_plus - self.e_des));
        -0.5 * x.q1dot.dot(&(m * x.q1dot))
    }

    /// The smallest eigenvalue of `Kd + Ke (E - Edes) B^-1` (condition (i) of Theorem 2; with
    /// `std`, a design-time check).
    #[cfg(feature = "std")]
    pub fn condition_i(&self, terms: &Terms<N>) -> f64 {
        condition_i_eig(&self.gains, terms.energy - self.e_des, &b_inverse(terms))
    }
}

/// Smallest eigenvalue of `Kd + Ke de Binv` (with `std`).
#[cfg(feature = "std")]
pub fn condition_i_eig<const N: usize>(g: &Gains<N>, de: f64, binv: &Matrix<N>) -> f64 {
    let m = Matrix::<N>::from_diagonal(&g.kd) + binv * (g.ke * de);
    crate::linalg::sym_min_eigenvalue(&m)
}

/// Lemma 1 for braking (14): `dE = -1/2 q1dot' B^-1 q1dot`.
pub fn lemma1_de<const N: usize>(terms: &Terms<N>, x: &State<N>) -> f64 {
    -0.5 * x.q1dot.dot(&(b_inverse(terms) * x.q1dot))
}

/// The braking jump (17): `q1dot+ = 0`, `q2dot+ = q2dot- + (1/M22) M12' q1dot-`.
pub fn brake_jump<const N: usize>(terms: &Terms<N>, x: &State<N>) -> State<N> {
    State::new(
        x.q1,
        x.q2,
        Vector::zeros(),
        x.q2dot + terms.m12.dot(&x.q1dot) / terms.m22,
    )
}
