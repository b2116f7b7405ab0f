//! Four `f64` in SIMD lanes ([`X4`]), for the generated `terms_x4`: the same straight-line
//! code as `terms`, over four states at once. Every operation rounds each lane as the scalar
//! operation does (IEEE addition, subtraction, multiplication, division; negation flips the
//! sign bit as `-x` does; functions other than `sin` and `cos` are the scalar ones lane by
//! lane), so each lane of the result equals the scalar code's result bit for bit.

use core::ops::{Add, Div, Mul, Neg, Sub};
use wide::f64x4;

/// Four `f64`, one per lane.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct X4(f64x4);

impl X4 {
    /// The lanes `v`.
    #[inline(always)]
    pub fn new(v: [f64; 4]) -> X4 {
        X4(f64x4::new(v))
    }

    /// `v` in every lane.
    #[inline(always)]
    pub fn splat(v: f64) -> X4 {
        X4(f64x4::splat(v))
    }

    /// The lanes as an array.
    #[inline(always)]
    pub fn to_array(self) -> [f64; 4] {
        self.0.to_array()
    }

    /// `(sin, cos)` of each lane, as [`crate::trig::sin_cos`] gives them.
    #[inline(always)]
    pub fn sin_cos(self) -> (X4, X4) {
        let (s, c) = crate::trig::sin_cos_x4(self.0);
        (X4(s), X4(c))
    }

    /// `sin` of each lane, as [`crate::trig::sin`] gives it.
    #[inline(always)]
    pub fn sin(self) -> X4 {
        self.sin_cos().0
    }

    /// `cos` of each lane, as [`crate::trig::cos`] gives it.
    #[inline(always)]
    pub fn cos(self) -> X4 {
        self.sin_cos().1
    }

    /// `f` of each lane (the scalar function, lane by lane).
    #[inline(always)]
    pub fn map(self, f: impl Fn(f64) -> f64) -> X4 {
        X4::new(self.to_array().map(f))
    }
}

impl From<f64> for X4 {
    #[inline(always)]
    fn from(v: f64) -> X4 {
        X4::splat(v)
    }
}

/// `v` as lanes: an [`X4`] as it is, an `f64` in every lane (for a generated expression
/// whose type depends on whether it involves the state).
#[inline(always)]
pub fn x4(v: impl Into<X4>) -> X4 {
    v.into()
}

impl Neg for X4 {
    type Output = X4;
    #[inline(always)]
    fn neg(self) -> X4 {
        X4(self.0 ^ f64x4::splat(-0.0))
    }
}

macro_rules! binary {
    ($($tr:ident $m:ident),*) => {$(
        impl $tr for X4 {
            type Output = X4;
            #[inline(always)]
            fn $m(self, rhs: X4) -> X4 {
                X4(self.0.$m(rhs.0))
            }
        }
        impl $tr<f64> for X4 {
            type Output = X4;
            #[inline(always)]
            fn $m(self, rhs: f64) -> X4 {
                X4(self.0.$m(f64x4::splat(rhs)))
            }
        }
        impl $tr<X4> for f64 {
            type Output = X4;
            #[inline(always)]
            fn $m(self, rhs: X4) -> X4 {
                X4(f64x4::splat(self).$m(rhs.0))
            }
        }
    )*};
}
binary!(Add add, Sub sub, Mul mul, Div div);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lanes_round_as_the_scalar_does() {
        let xs = [0.1, -0.0, 3.0e-310, 7.25];
        let ys = [0.3, 2.0, -1.0e300, 0.0];
        let (a, b) = (X4::new(xs), X4::new(ys));
        let same = |l: X4, f: &dyn Fn(f64, f64) -> f64| {
            for (k, v) in l.to_array().into_iter().enumerate() {
                let e = f(xs[k], ys[k]);
                assert!(v.to_bits() == e.to_bits() || (v.is_nan() && e.is_nan()));
            }
        };
        same(a + b, &|x, y| x + y);
        same(a - b, &|x, y| x - y);
        same(a * b, &|x, y| x * y);
        same(a / b, &|x, y| x / y);
        same(-a, &|x, _| -x);
        same(-b, &|_, y| -y);
        same(2.5 * a - b * 0.5, &|x, y| 2.5 * x - y * 0.5);
        same(1.0 / a + b / 3.0, &|x, y| 1.0 / x + y / 3.0);
        same(a.map(f64::exp), &|x, _| x.exp());
        same(x4(2.0) * a, &|x, _| 2.0 * x);
    }
}
