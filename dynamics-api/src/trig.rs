//! `sin` and `cos` of one angle together, inlined and without a data-dependent branch on the
//! common path, for the generated code (which calls one `sin_cos` per coordinate, and spends
//! most of a small system's time there when it calls the C library).
//!
//! Method: one range reduction shared by both results. `k = round(x 64/pi)` and
//! `r = x - k pi/64` (pi/64 in four parts, so that `k pi/64` is exact to about 2^-90 for
//! `|x| <= REDUCTION_BOUND`), `|r| <= pi/128` (a little more when `x 64/pi` rounds near a
//! half). Then, with `a = (k mod 128) pi/64` read from a table of `sin a` and `cos a` (each a
//! head and a tail, so that the table carries about 107 bits),
//!
//! ```text
//! sin x = sin a + (sin a (cos r - 1) + cos a sin r)
//! cos x = cos a + (cos a (cos r - 1) - sin a sin r)
//! ```
//!
//! with `sin r` and `cos r - 1` by their Taylor polynomials (degree 7 and 6; the first term
//! left out is below 2^-61 relative for `sin r` and 2^-57 of the result for `cos`, on
//! `|r| <= pi/128`). (Until issue 18's second round the table had pi/16 steps and the
//! polynomials degree 9 and 10: 4 KB of table instead of 1 KB, for two fewer dependent steps of
//! `cos r - 1` and one of `sin r`; see `docs/results/speed.md`.)
//!
//! Behaviour, as the tests check (`dynamics-api/tests/trig.rs`):
//! - for `|x| <= REDUCTION_BOUND` (2^18 rad) both results are within 2 ulp of the C library's
//!   `sin` and `cos`;
//! - for finite `|x| > REDUCTION_BOUND` the C library is called (a cold branch that the
//!   dynamics never take);
//! - NaN gives NaN, and an infinity gives NaN (as the C library does), with no branch;
//! - no input panics; `sin(-0.0)` is `+0.0` (the C library gives `-0.0`).
//!
//! [`sin_cos_n`] and [`sin_cos_x4`] compute several angles at once in SIMD lanes, each equal
//! to `sin_cos` of its angle bit for bit.

use core::ops::{Add, Mul, Sub};

mod lanes;
mod table;
pub use lanes::{sin_cos_n, sin_cos_x4};
use table::TABLE;

/// Largest `|x|` reduced here; beyond it `sin_cos` calls the C library.
pub const REDUCTION_BOUND: f64 = 262_144.0;

use parts::{P1, P2, P3, P4, ROUNDER, SIXTY_FOUR_OVER_PI};

/// The arithmetic the method needs, on one value (`f64`) or on SIMD lanes (`wide`'s
/// `f64x2`, `f64x4`), each lane rounded as the scalar operation is: the lanes give the
/// scalar's results bit for bit.
pub(crate) trait Real:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Add<f64, Output = Self>
    + Sub<f64, Output = Self>
    + Mul<f64, Output = Self>
{
}
impl Real for f64 {}
impl Real for wide::f64x2 {}
impl Real for wide::f64x4 {}

/// The pieces of [`sin_cos`] for code generators that inline it (`dynamics-gen`'s compiled
/// tapes): the constants and the table it reads, so that a copy of its arithmetic in another
/// code generator uses the same values (its own tests check the copy bit for bit).
pub mod parts {
    pub use super::REDUCTION_BOUND;

    /// `64 / pi` (four times the f64 nearest `16 / pi`, exactly).
    pub const SIXTY_FOUR_OVER_PI: f64 = 4.0 * 5.092958178940651;
    /// `pi / 64 = P1 + P2 + P3 + P4` (to about 2^-148): the four parts of `pi / 16` (written
    /// below) divided by 4, which is exact; the first three have 30 significant bits, so that
    /// `k P1`, `k P2` and `k P3` are exact for `|k| < 2^23` (which `|x| <= REDUCTION_BOUND`
    /// keeps). Three parts are not enough: near a zero of `sin` or `cos` at `|x|` about 10^6 the
    /// rounding of `k P3` was 10 ulp of the result (with pi/16 steps).
    pub const P1: f64 = 0.19634954095818102 / 4.0;
    /// See [`P1`].
    pub const P2: f64 = -1.0881894615000914e-10 / 4.0;
    /// See [`P1`].
    pub const P3: f64 = -4.3792929961935226e-20 / 4.0;
    /// See [`P1`].
    pub const P4: f64 = -1.4188898259402752e-29 / 4.0;
    /// `1.5 * 2^52`: adding it rounds a number of magnitude below 2^51 to an integer, held in
    /// the low bits of the sum's significand (round to nearest even, no call to `round`).
    pub const ROUNDER: f64 = 6_755_399_441_055_744.0;
    /// `sin r = r + r r^2 (((r^2 S7) + S5) r^2 + S3)`.
    pub const S3: f64 = -1.0 / 6.0;
    /// See [`S3`].
    pub const S5: f64 = 1.0 / 120.0;
    /// See [`S3`].
    pub const S7: f64 = -1.0 / 5040.0;
    /// `cos r - 1 = r^2 (((r^2 C6) + C4) r^2 + C2)`.
    pub const C2: f64 = -0.5;
    /// See [`C2`].
    pub const C4: f64 = 1.0 / 24.0;
    /// See [`C2`].
    pub const C6: f64 = -1.0 / 720.0;

    /// The table: row `j` is `[sin a, tail, cos a, tail]` at `a = j pi/64`; `sin_cos` reads
    /// row `t.to_bits() & 127` for `t = x SIXTY_FOUR_OVER_PI + ROUNDER`.
    pub fn table() -> &'static [[f64; 4]; 128] {
        &super::TABLE
    }
}

/// `sin r` and `cos r - 1` for `|r|` up to a little over pi/128 (Taylor, Horner in `r^2`).
#[inline(always)]
fn kernel<T: Real>(r: T) -> (T, T) {
    use parts::{C2, C4, C6, S3, S5, S7};
    let r2 = r * r;
    let s = r + r * r2 * (((r2 * S7) + S5) * r2 + S3);
    let cm1 = r2 * (((r2 * C6) + C4) * r2 + C2);
    (s, cm1)
}

/// `k = round(x 64/pi)` as the sum `t = x 64/pi + ROUNDER` (whose low bits hold `k`) and
/// `r = x - k pi/64`.
#[inline(always)]
pub(crate) fn reduce<T: Real>(x: T) -> (T, T) {
    let t = x * SIXTY_FOUR_OVER_PI + ROUNDER;
    let k = t - ROUNDER;
    let r = (((x - k * P1) - k * P2) - k * P3) - k * P4;
    (t, r)
}

/// The table's row for the rounded sum `t` of [`reduce`]: its low bits are `k` in two's
/// complement (also for `k < 0`); a NaN or an infinity gives some row (and a NaN `r`).
#[inline(always)]
pub(crate) fn row(t: f64) -> [f64; 4] {
    TABLE[(t.to_bits() & 127) as usize]
}

/// `(sin x, cos x)` from `r` of [`reduce`] and the row `[sin a, tail, cos a, tail]`.
#[inline(always)]
pub(crate) fn combine<T: Real>(r: T, [sh, sl, ch, cl]: [T; 4]) -> (T, T) {
    let (s, cm1) = kernel(r);
    let sin = sh + (sl + (sh * cm1 + ch * s));
    let cos = ch + (cl + (ch * cm1 - sh * s));
    (sin, cos)
}

/// The C library's `sin` and `cos`, for arguments past [`REDUCTION_BOUND`].
#[cold]
#[inline(never)]
fn libm_sin_cos(x: f64) -> (f64, f64) {
    crate::math::sin_cos(x)
}

/// `(sin x, cos x)`, within 2 ulp of the C library for `|x| <= REDUCTION_BOUND` (see the
/// module documentation for the rest of the range).
#[inline]
pub fn sin_cos(x: f64) -> (f64, f64) {
    if x.abs() > REDUCTION_BOUND {
        return libm_sin_cos(x);
    }
    let (t, r) = reduce(x);
    combine(r, row(t))
}

/// `sin x`, as the first half of [`sin_cos`] (the compiler drops the rest once inlined).
#[inline]
pub fn sin(x: f64) -> f64 {
    sin_cos(x).0
}

/// `cos x`, as the second half of [`sin_cos`].
#[inline]
pub fn cos(x: f64) -> f64 {
    sin_cos(x).1
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reduction_constants_are_pi_over_64_in_parts() {
        // P1, P2 and P3 have at most 30 significant bits (23 trailing zero bits), so their
        // products with |k| < 2^23 are exact; the sum is pi/64 to f64 precision, and each
        // part is about 2^-30 of the one before.
        for p in [P1, P2, P3] {
            assert!(p.to_bits().trailing_zeros() >= 23, "{p:e}");
        }
        assert_eq!(P1 + (P2 + (P3 + P4)), core::f64::consts::PI / 64.0);
        for (a, b) in [(P1, P2), (P2, P3), (P3, P4)] {
            let ratio = (b / a).abs();
            assert!(
                ratio < 2f64.powi(-28) && ratio > 2f64.powi(-33),
                "{a:e} {b:e}"
            );
        }
        assert_eq!(SIXTY_FOUR_OVER_PI, 64.0 / core::f64::consts::PI);
        assert!(REDUCTION_BOUND * SIXTY_FOUR_OVER_PI < 2f64.powi(23));
    }

    /// `(a + b)(c + d)` as a head and a tail (error-free products by `mul_add`).
    fn mul2(a: f64, b: f64, c: f64, d: f64) -> (f64, f64) {
        let p = a * c;
        let e = a.mul_add(c, -p);
        (p, e + (a * d + b * c))
    }

    /// `a + b` as a head and an exact tail (Knuth).
    fn two_sum(a: f64, b: f64) -> (f64, f64) {
        let s = a + b;
        let bb = s - a;
        (s, (a - (s - bb)) + (b - bb))
    }

    #[test]
    fn table_satisfies_the_identities_to_double_double_precision() {
        for (j, &[sh, sl, ch, cl]) in TABLE.iter().enumerate() {
            // Heads against the C library at the f64 nearest j pi/64 (that rounding is up to
            // 4.4e-16 rad at j = 127).
            let a = j as f64 * core::f64::consts::PI / 64.0;
            assert!((sh - a.sin()).abs() <= 1e-15, "sin, j = {j}");
            assert!((ch - a.cos()).abs() <= 1e-15, "cos, j = {j}");
            // Tails are below half an ulp of their heads.
            assert!(sl.abs() <= 0.5 * f64::EPSILON * sh.abs(), "j = {j}");
            assert!(cl.abs() <= 0.5 * f64::EPSILON * ch.abs(), "j = {j}");
            // sin^2 + cos^2 = 1 to about 2^-100: a wrong tail shows as about tail * 2.
            let (s2, s2e) = mul2(sh, sl, sh, sl);
            let (c2, c2e) = mul2(ch, cl, ch, cl);
            let (sum, sum_e) = two_sum(s2, c2);
            let one = (sum - 1.0) + (sum_e + (s2e + c2e));
            assert!(one.abs() < 1e-30, "j = {j}: {one:e}");
            // Symmetry: a + pi/2.
            let [s8, sl8, c8, cl8] = TABLE[(j + 32) % 128];
            assert_eq!([s8, sl8, c8, cl8], [ch, cl, -sh, -sl], "j = {j}");
            // Double angle, sin 2a = 2 sin a cos a, to about 2^-100 (j < 64).
            if j < 64 {
                let (p, pe) = mul2(sh, sl, ch, cl);
                let [s2a, s2al, _, _] = TABLE[2 * j];
                let (d, d_e) = two_sum(2.0 * p, -s2a);
                let d = d + (d_e + (2.0 * pe - s2al));
                assert!(d.abs() < 1e-30, "j = {j}: {d:e}");
            }
        }
    }
}
