//! [`sin_cos`](super::sin_cos) of several angles at once, in SIMD lanes: the same reduction,
//! table and polynomials, each lane rounded as the scalar is, so that every lane equals the
//! scalar `sin_cos` of its angle bit for bit (the tests check it). Only the table reads are
//! per lane.

use super::{combine, reduce, row, REDUCTION_BOUND};
use wide::{f64x2, f64x4, CmpGt};

/// The table's rows for the lanes `t`, transposed into one value per column.
#[inline(always)]
fn rows<const L: usize>(t: [f64; L]) -> [[f64; L]; 4] {
    let r = t.map(row);
    core::array::from_fn(|col| core::array::from_fn(|lane| r[lane][col]))
}

/// `sin` and `cos` of four angles in the lanes of `x`, each equal to [`super::sin_cos`] of
/// its lane bit for bit (also past [`REDUCTION_BOUND`], where every lane takes the scalar
/// path).
#[inline]
pub fn sin_cos_x4(x: f64x4) -> (f64x4, f64x4) {
    if x.abs().cmp_gt(REDUCTION_BOUND).any() {
        let (s, c) = per_lane(x.to_array());
        return (f64x4::new(s), f64x4::new(c));
    }
    let (t, r) = reduce(x);
    let cols = rows(t.to_array()).map(f64x4::new);
    combine(r, cols)
}

/// Two lanes, as [`sin_cos_x4`].
#[inline(always)]
fn sin_cos_x2(x: f64x2) -> (f64x2, f64x2) {
    if x.abs().cmp_gt(REDUCTION_BOUND).any() {
        let (s, c) = per_lane(x.to_array());
        return (f64x2::new(s), f64x2::new(c));
    }
    let (t, r) = reduce(x);
    let cols = rows(t.to_array()).map(f64x2::new);
    combine(r, cols)
}

/// The scalar path, lane by lane.
#[cold]
#[inline(never)]
fn per_lane<const L: usize>(x: [f64; L]) -> ([f64; L], [f64; L]) {
    let both = x.map(super::sin_cos);
    (both.map(|p| p.0), both.map(|p| p.1))
}

/// `([sin x_i], [cos x_i])` of the `K` angles of one call, computed together in SIMD lanes
/// (four at a time, then two; a third is padded into four, a single one is scalar); each
/// result equals [`super::sin_cos`] of its angle bit for bit.
#[inline]
pub fn sin_cos_n<const K: usize>(x: [f64; K]) -> ([f64; K], [f64; K]) {
    let (mut s, mut c) = ([0.0; K], [0.0; K]);
    let mut i = 0;
    while K - i >= 3 {
        let m = (K - i).min(4);
        let mut lanes = [0.0; 4];
        lanes[..m].copy_from_slice(&x[i..i + m]);
        let (ls, lc) = sin_cos_x4(f64x4::new(lanes));
        s[i..i + m].copy_from_slice(&ls.to_array()[..m]);
        c[i..i + m].copy_from_slice(&lc.to_array()[..m]);
        i += m;
    }
    if K - i == 2 {
        let (ls, lc) = sin_cos_x2(f64x2::new([x[i], x[i + 1]]));
        s[i..].copy_from_slice(&ls.to_array());
        c[i..].copy_from_slice(&lc.to_array());
    } else if K - i == 1 {
        (s[i], c[i]) = super::sin_cos(x[i]);
    }
    (s, c)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every lane against the scalar, bit for bit, on angles of every range the scalar
    /// distinguishes (small, table boundaries, large, past the bound, non-finite).
    #[test]
    fn lanes_equal_the_scalar_bit_for_bit() {
        let mut xs = vec![
            0.0,
            -0.0,
            1e-300,
            f64::MIN_POSITIVE / 4.0,
            core::f64::consts::FRAC_PI_2,
            -core::f64::consts::PI,
            core::f64::consts::PI / 32.0,
            3.0 * core::f64::consts::PI / 32.0,
            REDUCTION_BOUND,
            -REDUCTION_BOUND * 1.5,
            1e300,
            f64::INFINITY,
            f64::NAN,
        ];
        let mut state = 0x9e37_79b9_7f4a_7c15_u64;
        for _ in 0..4000 {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            xs.push((state >> 11) as f64 / (1u64 << 53) as f64 * 40.0 - 20.0);
        }
        let same = |a: f64, b: f64| a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan());
        for w in xs.windows(7) {
            let (s, c) = sin_cos_n([w[0], w[1], w[2], w[3], w[4], w[5], w[6]]);
            let (s3, c3) = sin_cos_n([w[0], w[1], w[2]]);
            let (s2, c2) = sin_cos_n([w[0], w[1]]);
            for (k, &x) in w.iter().enumerate() {
                let (es, ec) = super::super::sin_cos(x);
                assert!(same(s[k], es) && same(c[k], ec), "x = {x:e}");
                if k < 3 {
                    assert!(same(s3[k], es) && same(c3[k], ec), "x = {x:e}");
                }
                if k < 2 {
                    assert!(same(s2[k], es) && same(c2[k], ec), "x = {x:e}");
                }
            }
        }
    }
}
