//! Small dense helpers for fixed-size matrices (nalgebra's decompositions need typenum
//! bounds that a const generic `N` does not carry).

use dynamics_api::{Matrix, Vector};
use nalgebra::DMatrix;

/// Solves `m x = b` by Gaussian elimination with partial pivoting; `None` when `m` is
/// singular to working precision or the result is not finite.
///
/// On plain arrays with the loops bounded by the constant `N`, so that the compiler can
/// unroll them and drop the bounds checks (no iterator adaptors in the right-hand side's hot
/// path); the arithmetic is that of the textbook algorithm, in the same order.
pub fn solve<const N: usize>(m: &Matrix<N>, b: &Vector<N>) -> Option<Vector<N>> {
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
/// `N <= 2`.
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

/// Eigenvalues of the symmetric part of `m`, ascending.
pub fn sym_eigenvalues<const N: usize>(m: &Matrix<N>) -> Vec<f64> {
    let d = DMatrix::from_fn(N, N, |i, j| 0.5 * (m[(i, j)] + m[(j, i)]));
    let mut e: Vec<f64> = d.symmetric_eigenvalues().iter().copied().collect();
    e.sort_by(f64::total_cmp);
    e
}

#[cfg(test)]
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
