//! `sin` and `cos` of one angle together, inlined and without a data-dependent branch on the
//! common path, for the generated code (which calls one `sin_cos` per coordinate, and spends
//! most of a small system's time there when it calls the C library).
//!
//! Method: one range reduction shared by both results. `k = round(x 16/pi)` and
//! `r = x - k pi/16` (pi/16 in three parts, so that `k pi/16` is exact to about 2^-90 for
//! `|x| <= REDUCTION_BOUND`), `|r| <= pi/32` (a little more when `x 16/pi` rounds near a
//! half). Then, with `a = (k mod 32) pi/16` read from a table of `sin a` and `cos a` (each a
//! head and a tail, so that the table carries about 107 bits),
//!
//! ```text
//! sin x = sin a + (sin a (cos r - 1) + cos a sin r)
//! cos x = cos a + (cos a (cos r - 1) - sin a sin r)
//! ```
//!
//! with `sin r` and `cos r - 1` by their Taylor polynomials (degree 9 and 10; the first term
//! left out is below 2^-58 relative on `|r| <= pi/32`).
//!
//! Behaviour, as the tests check (`dynamics-api/tests/trig.rs`):
//! - for `|x| <= REDUCTION_BOUND` (2^20 rad) both results are within 2 ulp of the C library's
//!   `sin` and `cos` (measured at most 1 ulp, see the README);
//! - for finite `|x| > REDUCTION_BOUND` the C library is called (a cold branch that the
//!   dynamics never take);
//! - NaN gives NaN, and an infinity gives NaN (as the C library does), with no branch;
//! - no input panics; `sin(-0.0)` is `+0.0` (the C library gives `-0.0`).

/// Largest `|x|` reduced here; beyond it `sin_cos` calls the C library.
pub const REDUCTION_BOUND: f64 = 1_048_576.0;

/// `16 / pi`.
const SIXTEEN_OVER_PI: f64 = 5.092958178940651;
/// `pi / 16 = P1 + P2 + P3 + P4` (to about 2^-146), the first three with 30 significant
/// bits, so that `k P1`, `k P2` and `k P3` are exact for `|k| < 2^23` (which
/// `|x| <= REDUCTION_BOUND` keeps). Three parts are not enough: near a zero of `sin` or `cos`
/// at `|x|` about 10^6 the rounding of `k P3` was 10 ulp of the result.
const P1: f64 = 0.19634954095818102;
const P2: f64 = -1.0881894615000914e-10;
const P3: f64 = -4.3792929961935226e-20;
const P4: f64 = -1.4188898259402752e-29;
/// `1.5 * 2^52`: adding it rounds a number of magnitude below 2^51 to an integer, held in
/// the low bits of the sum's significand (round to nearest even, no call to `round`).
const ROUNDER: f64 = 6_755_399_441_055_744.0;

/// `[sin a head, sin a tail, cos a head, cos a tail]` for `a = j pi/16`, `j = 0..32`; each
/// head is `sin a` (or `cos a`) rounded to f64, the tail the rounded remainder (from a
/// 400-bit evaluation; the tests check the identities the table must satisfy).
#[allow(clippy::approx_constant)]
static TABLE: [[f64; 4]; 32] = [
    [0.0, 0.0, 1.0, 0.0],
    [
        0.19509032201612828,
        -7.991079068461731e-18,
        0.9807852804032304,
        1.8546939997825006e-17,
    ],
    [
        0.3826834323650898,
        -1.0050772696461588e-17,
        0.9238795325112867,
        1.7645047084336677e-17,
    ],
    [
        0.5555702330196022,
        4.709410940561677e-17,
        0.8314696123025452,
        1.4073856984728024e-18,
    ],
    [
        0.7071067811865476,
        -4.833646656726457e-17,
        0.7071067811865476,
        -4.833646656726457e-17,
    ],
    [
        0.8314696123025452,
        1.4073856984728024e-18,
        0.5555702330196022,
        4.709410940561677e-17,
    ],
    [
        0.9238795325112867,
        1.7645047084336677e-17,
        0.3826834323650898,
        -1.0050772696461588e-17,
    ],
    [
        0.9807852804032304,
        1.8546939997825006e-17,
        0.19509032201612828,
        -7.991079068461731e-18,
    ],
    [1.0, 0.0, 0.0, 0.0],
    [
        0.9807852804032304,
        1.8546939997825006e-17,
        -0.19509032201612828,
        7.991079068461731e-18,
    ],
    [
        0.9238795325112867,
        1.7645047084336677e-17,
        -0.3826834323650898,
        1.0050772696461588e-17,
    ],
    [
        0.8314696123025452,
        1.4073856984728024e-18,
        -0.5555702330196022,
        -4.709410940561677e-17,
    ],
    [
        0.7071067811865476,
        -4.833646656726457e-17,
        -0.7071067811865476,
        4.833646656726457e-17,
    ],
    [
        0.5555702330196022,
        4.709410940561677e-17,
        -0.8314696123025452,
        -1.4073856984728024e-18,
    ],
    [
        0.3826834323650898,
        -1.0050772696461588e-17,
        -0.9238795325112867,
        -1.7645047084336677e-17,
    ],
    [
        0.19509032201612828,
        -7.991079068461731e-18,
        -0.9807852804032304,
        -1.8546939997825006e-17,
    ],
    [0.0, 0.0, -1.0, 0.0],
    [
        -0.19509032201612828,
        7.991079068461731e-18,
        -0.9807852804032304,
        -1.8546939997825006e-17,
    ],
    [
        -0.3826834323650898,
        1.0050772696461588e-17,
        -0.9238795325112867,
        -1.7645047084336677e-17,
    ],
    [
        -0.5555702330196022,
        -4.709410940561677e-17,
        -0.8314696123025452,
        -1.4073856984728024e-18,
    ],
    [
        -0.7071067811865476,
        4.833646656726457e-17,
        -0.7071067811865476,
        4.833646656726457e-17,
    ],
    [
        -0.8314696123025452,
        -1.4073856984728024e-18,
        -0.5555702330196022,
        -4.709410940561677e-17,
    ],
    [
        -0.9238795325112867,
        -1.7645047084336677e-17,
        -0.3826834323650898,
        1.0050772696461588e-17,
    ],
    [
        -0.9807852804032304,
        -1.8546939997825006e-17,
        -0.19509032201612828,
        7.991079068461731e-18,
    ],
    [-1.0, 0.0, 0.0, 0.0],
    [
        -0.9807852804032304,
        -1.8546939997825006e-17,
        0.19509032201612828,
        -7.991079068461731e-18,
    ],
    [
        -0.9238795325112867,
        -1.7645047084336677e-17,
        0.3826834323650898,
        -1.0050772696461588e-17,
    ],
    [
        -0.8314696123025452,
        -1.4073856984728024e-18,
        0.5555702330196022,
        4.709410940561677e-17,
    ],
    [
        -0.7071067811865476,
        4.833646656726457e-17,
        0.7071067811865476,
        -4.833646656726457e-17,
    ],
    [
        -0.5555702330196022,
        -4.709410940561677e-17,
        0.8314696123025452,
        1.4073856984728024e-18,
    ],
    [
        -0.3826834323650898,
        1.0050772696461588e-17,
        0.9238795325112867,
        1.7645047084336677e-17,
    ],
    [
        -0.19509032201612828,
        7.991079068461731e-18,
        0.9807852804032304,
        1.8546939997825006e-17,
    ],
];

/// `sin r` and `cos r - 1` for `|r|` up to a little over pi/32 (Taylor, Horner in `r^2`).
#[inline(always)]
fn kernel(r: f64) -> (f64, f64) {
    let r2 = r * r;
    let s = r + r
        * r2
        * (-1.0 / 6.0 + r2 * (1.0 / 120.0 + r2 * (-1.0 / 5040.0 + r2 * (1.0 / 362_880.0))));
    let cm1 = r2
        * (-0.5
            + r2 * (1.0 / 24.0
                + r2 * (-1.0 / 720.0 + r2 * (1.0 / 40_320.0 + r2 * (-1.0 / 3_628_800.0)))));
    (s, cm1)
}

/// The C library's `sin` and `cos`, for arguments past [`REDUCTION_BOUND`].
#[cold]
#[inline(never)]
fn libm_sin_cos(x: f64) -> (f64, f64) {
    x.sin_cos()
}

/// `(sin x, cos x)`, within 2 ulp of the C library for `|x| <= REDUCTION_BOUND` (see the
/// module documentation for the rest of the range).
#[inline]
pub fn sin_cos(x: f64) -> (f64, f64) {
    if x.abs() > REDUCTION_BOUND {
        return libm_sin_cos(x);
    }
    let t = x * SIXTEEN_OVER_PI + ROUNDER;
    let k = t - ROUNDER;
    // The low bits of `t`'s significand are `k` in two's complement (also for `k < 0`); a
    // NaN or an infinity gives some index and a NaN `r`.
    let j = (t.to_bits() & 31) as usize;
    let r = (((x - k * P1) - k * P2) - k * P3) - k * P4;
    let (s, cm1) = kernel(r);
    let [sh, sl, ch, cl] = TABLE[j];
    let sin = sh + (sl + (sh * cm1 + ch * s));
    let cos = ch + (cl + (ch * cm1 - sh * s));
    (sin, cos)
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
    fn reduction_constants_are_pi_over_16_in_parts() {
        // P1, P2 and P3 have at most 30 significant bits (23 trailing zero bits), so their
        // products with |k| < 2^23 are exact; the sum is pi/16 to f64 precision, and each
        // part is about 2^-30 of the one before.
        for p in [P1, P2, P3] {
            assert!(p.to_bits().trailing_zeros() >= 23, "{p:e}");
        }
        assert_eq!(P1 + (P2 + (P3 + P4)), core::f64::consts::PI / 16.0);
        for (a, b) in [(P1, P2), (P2, P3), (P3, P4)] {
            let ratio = (b / a).abs();
            assert!(
                ratio < 2f64.powi(-28) && ratio > 2f64.powi(-33),
                "{a:e} {b:e}"
            );
        }
        assert_eq!(SIXTEEN_OVER_PI, 16.0 / core::f64::consts::PI);
        assert!(REDUCTION_BOUND * SIXTEEN_OVER_PI < 2f64.powi(23));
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
            // Heads against the C library at the f64 nearest j pi/16 (that rounding is up to
            // 4.4e-16 rad at j = 31).
            let a = j as f64 * core::f64::consts::PI / 16.0;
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
            // Symmetries: a + pi/2 and a + pi.
            let [s8, sl8, c8, cl8] = TABLE[(j + 8) % 32];
            assert_eq!([s8, sl8, c8, cl8], [ch, cl, -sh, -sl], "j = {j}");
            // Double angle, sin 2a = 2 sin a cos a, to about 2^-100 (j < 16).
            if j < 16 {
                let (p, pe) = mul2(sh, sl, ch, cl);
                let [s2a, s2al, _, _] = TABLE[2 * j];
                let (d, d_e) = two_sum(2.0 * p, -s2a);
                let d = d + (d_e + (2.0 * pe - s2al));
                assert!(d.abs() < 1e-30, "j = {j}: {d:e}");
            }
        }
    }
}
