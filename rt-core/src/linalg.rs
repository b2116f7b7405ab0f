//! Small dense helpers for fixed-size matrices (nalgebra's decompositions need typenum
//! bounds that a const generic `N` does not carry).

use dynamics_api::{Matrix, Vector};
#[cfg(feature = "std")]
use nalgebra::DMatrix;
#[cfg(feature = "std")]
use std::vec::Vec;

/// Solves `m x = b`; `None` when `m` is singular to working precision or the result is not
/// finite. For `N = 1` by one division (what the elimination computes, without its
/// loops), for `N = 2` by Cramer's rule with one division ([`solve2`]), otherwise by
/// Gaussian elimination with partial pivoting ([`solve_elimination`]).
#[inline]
pub fn solve<const N: usize>(m: &Matrix<N>, b: &Vector<N>) -> Option<Vector<N>> {
    if N == 1 {
        let a = m[(0, 0)];
        if !(a.is_finite() && a != 0.0) {
            return None;
        }
        let x = b[0] / a;
        return x.is_finite().then(|| Vector::<N>::repeat(x));
    }
    if N == 2 {
        let x = solve2(
            [[m[(0, 0)], m[(0, 1)]], [m[(1, 0)], m[(1, 1)]]],
            [b[0], b[1]],
        )?;
        return Some(Vector::<N>::from_column_slice(&x));
    }
    solve_elimination(m, b)
}

/// `m x = b` for a 2x2 `m` in closed form: `x = adj(m) b / det(m)`, one division instead of
/// the elimination's three dependent ones. Singular exactly when the elimination would call
/// it singular: its pivots are `p1 = max(|m00|, |m10|)` and `|det| / p1`, each compared with
/// `1e-14` times the largest entry. Agrees with [`solve_elimination`] to rounding (about
/// `1e-16` times the condition number; tested).
#[inline]
pub fn solve2(m: [[f64; 2]; 2], b: [f64; 2]) -> Option<[f64; 2]> {
    let [[a, c], [d, e]] = m;
    let scale = a.abs().max(c.abs()).max(d.abs()).max(e.abs());
    if !(scale.is_finite() && scale > 0.0) {
        return None;
    }
    let p1 = a.abs().max(d.abs());
    let det = a * e - c * d;
    if p1 <= scale * 1e-14 || det.abs() <= p1 * (scale * 1e-14) {
        return None;
    }
    let inv = 1.0 / det;
    let x = [(e * b[0] - c * b[1]) * inv, (a * b[1] - d * b[0]) * inv];
    x.iter().all(|v| v.is_finite()).then_some(x)
}

/// Solves `m x = b` by Gaussian elimination with partial pivoting; `None` when `m` is
/// singular to working precision or the result is not finite.
///
/// On plain arrays with the loops bounded by the constant `N`, so that the compiler can
/// unroll them and drop the bounds checks (no iterator adaptors in the right-hand side's hot
/// path); the arithmetic is that of the textbook algorithm, in the same order.
pub fn solve_elimination<const N: usize>(m: &Matrix<N>, b: &Vector<N>) -> Option<Vector<N>> {
    let mut a = [[0.0f64; N]; N];
    let mut x = [0.0f64; N];
    let mut scale = 0.0f64;
    for i in 0..N {
        for j in 0..N {
            a[i][j] = m[(i, j)];
            scale = scale.max(a[i][j].abs());
        }
        x[i] = b[i];
    }
    if !(scale.is_finite() && scale > 0.0) {
        return None;
    }
    for k in 0..N {
        let (mut p, mut piv) = (k, -1.0);
        for (i, row) in a.iter().enumerate().skip(k) {
            if row[k].abs() > piv {
                (p, piv) = (i, row[k].abs());
            }
        }
        if piv <= scale * 1e-14 {
            return None;
        }
        if p != k {
            a.swap(k, p);
            x.swap(k, p);
        }
        let pivot_row = a[k];
        for i in k + 1..N {
            let f = a[i][k] / pivot_row[k];
            for j in k..N {
                a[i][j] -= f * pivot_row[j];
            }
            x[i] -= f * x[k];
        }
    }
    for k in (0..N).rev() {
        let mut s = x[k];
        for j in k + 1..N {
            s -= a[k][j] * x[j];
        }
        x[k] = s / a[k][k];
    }
    x.iter()
        .all(|v| v.is_finite())
        .then(|| Vector::<N>::from_column_slice(&x))
}

/// The smallest eigenvalue of the symmetric part of `m`; closed form (no allocation) for
/// `N <= 2` (with `std`: a design-time check, not on the real-time path).
#[cfg(feature = "std")]
pub fn sym_min_eigenvalue<const N: usize>(m: &Matrix<N>) -> f64 {
    match N {
        1 => m[(0, 0)],
        2 => {
            let (a, d) = (m[(0, 0)], m[(1, 1)]);
            let b = 0.5 * (m[(0, 1)] + m[(1, 0)]);
            0.5 * (a + d) - (0.5 * (a - d)).hypot(b)
        }
        _ => sym_eigenvalues(m)[0],
    }
}

/// Eigenvalues of the symmetric part of `m`, ascending (with `std`).
#[cfg(feature = "std")]
pub fn sym_eigenvalues<const N: usize>(m: &Matrix<N>) -> Vec<f64> {
    let d = DMatrix::from_fn(N, N, |i, j| 0.5 * (m[(i, j)] + m[(j, i)]));
    let mut e: Vec<f64> = d.symmetric_eigenvalues().iter().copied().collect();
    e.sort_by(f64::total_cmp);
    e
}

#[cfg(all(test, feature = "std"))]
mod tests {
    use super::*;

    #[test]
    fn solve_matches_product() {
        let m = Matrix::<3>::new(0.0, 2.0, 1.0, 1.0, -1.0, 4.0, 3.0, 0.5, 0.0);
        let x = Vector::<3>::new(1.0, -2.0, 0.5);
        let b = m * x;
        assert!((solve(&m, &b).unwrap() - x).norm() < 1e-14);
        assert!(solve(
            &Matrix::<2>::new(1.0, 2.0, 2.0, 4.0),
            &Vector::<2>::new(1.0, 1.0)
        )
        .is_none());
    }

    /// `N = 1` is the elimination's own arithmetic: the same bits and the same verdicts.
    #[test]
    fn one_by_one_is_the_elimination_bit_for_bit() {
        let cases = [
            (2.5, 1.0),
            (-3.0e-300, 7.0),
            (1e-320, 1.0),
            (0.0, 1.0),
            (-0.0, 1.0),
            (f64::NAN, 1.0),
            (f64::INFINITY, 1.0),
            (1.0, f64::NAN),
            (1e-300, 1e300),
            (0.3, -0.7),
        ];
        for (a, b) in cases {
            let m = Matrix::<1>::new(a);
            let v = Vector::<1>::new(b);
            let (x, y) = (solve(&m, &v), solve_elimination(&m, &v));
            assert_eq!(
                x.map(|x| x[0].to_bits()),
                y.map(|y| y[0].to_bits()),
                "{a} {b}"
            );
        }
    }

    /// The closed form against the elimination: random 2x2 systems (relative to the
    /// condition number), the residual, and the same singular verdicts near the threshold.
    #[test]
    fn closed_form_2x2_agrees_with_elimination() {
        let mut state = 0x2545_f491_4f6c_dd1du64;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        for _ in 0..10_000 {
            let m = Matrix::<2>::new(next(), next(), next(), next());
            let b = Vector::<2>::new(next(), next());
            let (Some(x), Some(y)) = (solve(&m, &b), solve_elimination(&m, &b)) else {
                panic!("a random matrix is singular: {m}");
            };
            let cond = m.norm() * m.try_inverse().unwrap().norm();
            assert!(
                (x - y).norm() <= 1e-15 * cond * y.norm().max(1.0),
                "{m} {b}"
            );
            assert!((m * x - b).norm() <= 1e-14 * cond * b.norm().max(1.0));
        }
        for eps in [0.0, 1e-17, 1e-15, 1e-13, 1e-10] {
            // Rows (1, 2) and (2, 4 + eps): det = eps, second pivot eps / 2.
            let m = Matrix::<2>::new(1.0, 2.0, 2.0, 4.0 + eps);
            let b = Vector::<2>::new(1.0, 1.0);
            assert_eq!(
                solve(&m, &b).is_some(),
                solve_elimination(&m, &b).is_some(),
                "eps = {eps:e}"
            );
        }
        let zero_column = Matrix::<2>::new(0.0, 1.0, 0.0, 2.0);
        assert!(solve(&zero_column, &Vector::<2>::new(1.0, 1.0)).is_none());
        assert!(solve(
            &Matrix::<2>::new(f64::NAN, 1.0, 0.0, 1.0),
            &Vector::<2>::zeros()
        )
        .is_none());
    }

    #[test]
    fn eigenvalues_of_a_known_matrix() {
        let e = sym_eigenvalues(&Matrix::<2>::new(2.0, 1.0, 1.0, 2.0));
        assert!((e[0] - 1.0).abs() < 1e-14 && (e[1] - 3.0).abs() < 1e-14);
        let m = Matrix::<2>::new(0.3, -1.2, -0.4, 2.0);
        assert!((sym_min_eigenvalue(&m) - sym_eigenvalues(&m)[0]).abs() < 1e-14);
        let m = Matrix::<3>::new(2.0, 1.0, 0.0, 1.0, 2.0, 0.5, 0.0, 0.5, 1.0);
        assert_eq!(sym_min_eigenvalue(&m), sym_eigenvalues(&m)[0]);
    }
}
