//! Continuous-time algebraic Riccati equation `A'X + XA - XGX + Q = 0`, `G = B R^-1 B'`,
//! by the matrix sign function of the Hamiltonian, refined by Newton-Kleinman steps.

use crate::Error;
use nalgebra::DMatrix;

fn inverse(m: &DMatrix<f64>, what: &str) -> Result<DMatrix<f64>, Error> {
    m.clone()
        .lu()
        .try_inverse()
        .filter(|i| i.iter().all(|v| v.is_finite()))
        .ok_or_else(|| Error::Linear(format!("{what} is singular")))
}

/// Solves the Lyapunov equation `A'X + XA + C = 0` by its Kronecker form.
pub fn lyapunov(a: &DMatrix<f64>, c: &DMatrix<f64>) -> Result<DMatrix<f64>, Error> {
    let n = a.nrows();
    let id = DMatrix::<f64>::identity(n, n);
    // vec(A'X + XA) = (I kron A' + A' kron I) vec(X)
    let at = a.transpose();
    let l = id.kronecker(&at) + at.kronecker(&id);
    let rhs = -DMatrix::from_column_slice(n * n, 1, c.as_slice());
    let x = l.lu().solve(&rhs).ok_or_else(|| {
        Error::Linear("Lyapunov operator is singular (A has eigenvalues summing to 0)".into())
    })?;
    let x = DMatrix::from_column_slice(n, n, x.as_slice());
    Ok((&x + x.transpose()) * 0.5)
}

/// Checks that `A - GX` is Hurwitz, as the stabilizing solution of the CARE makes it.
fn stabilizing(a: &DMatrix<f64>, g: &DMatrix<f64>, x: &DMatrix<f64>) -> Result<(), Error> {
    let worst = (a - g * x)
        .complex_eigenvalues()
        .iter()
        .map(|c| c.re)
        .fold(f64::NEG_INFINITY, f64::max);
    if worst.is_nan() || worst >= 0.0 {
        return Err(Error::Linear(format!(
            "the Riccati solution found is not stabilizing (a closed-loop eigenvalue has real \
             part {worst:.4e}): the weights are too lopsided for the solver, or (A, B) is \
             close to losing stabilizability"
        )));
    }
    Ok(())
}

/// Residual `A'X + XA - XGX + Q` of a candidate solution.
pub fn care_residual(
    a: &DMatrix<f64>,
    g: &DMatrix<f64>,
    q: &DMatrix<f64>,
    x: &DMatrix<f64>,
) -> DMatrix<f64> {
    a.transpose() * x + x * a - x * g * x + q
}

/// The stabilizing solution `X` of the CARE with `G = B R^-1 B'`.
pub fn care(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
) -> Result<DMatrix<f64>, Error> {
    let n = a.nrows();
    if a.ncols() != n
        || b.nrows() != n
        || q.shape() != (n, n)
        || r.shape() != (b.ncols(), b.ncols())
    {
        return Err(Error::Linear("CARE: inconsistent matrix sizes".into()));
    }
    let rinv = inverse(r, "R")?;
    let g = b * &rinv * b.transpose();
    // Hamiltonian H = [A, -G; -Q, -A'] and its sign by the scaled Newton iteration.
    let mut z = DMatrix::zeros(2 * n, 2 * n);
    z.view_mut((0, 0), (n, n)).copy_from(a);
    z.view_mut((0, n), (n, n)).copy_from(&(-&g));
    z.view_mut((n, 0), (n, n)).copy_from(&(-q));
    z.view_mut((n, n), (n, n)).copy_from(&(-a.transpose()));
    let m = 2 * n;
    for _ in 0..100 {
        let zi = inverse(
            &z,
            "Hamiltonian iterate (A has imaginary-axis modes that are not stabilizable?)",
        )?;
        let det = z.clone().lu().determinant().abs();
        let c = if det.is_finite() && det > 0.0 {
            det.powf(-1.0 / m as f64)
        } else {
            1.0
        };
        let zn = (&z * c + zi / c) * 0.5;
        let diff = (&zn - &z).norm() / zn.norm().max(1.0);
        z = zn;
        if diff < 1e-13 {
            break;
        }
    }
    if z.iter().any(|v| !v.is_finite()) {
        return Err(Error::Linear("sign iteration diverged".into()));
    }
    // X solves [W12; W22 + I] X = -[W11 + I; W21] (least squares via normal equations).
    let id = DMatrix::<f64>::identity(n, n);
    let w11 = z.view((0, 0), (n, n)).into_owned();
    let w12 = z.view((0, n), (n, n)).into_owned();
    let w21 = z.view((n, 0), (n, n)).into_owned();
    let w22 = z.view((n, n), (n, n)).into_owned();
    let mut lhs = DMatrix::zeros(2 * n, n);
    lhs.view_mut((0, 0), (n, n)).copy_from(&w12);
    lhs.view_mut((n, 0), (n, n)).copy_from(&(&w22 + &id));
    let mut rhs = DMatrix::zeros(2 * n, n);
    rhs.view_mut((0, 0), (n, n)).copy_from(&(-(&w11 + &id)));
    rhs.view_mut((n, 0), (n, n)).copy_from(&(-&w21));
    let ltl = lhs.transpose() * &lhs;
    let x = ltl.lu().solve(&(lhs.transpose() * rhs)).ok_or_else(|| {
        Error::Linear("CARE has no stabilizing solution (sign function is degenerate)".into())
    })?;
    let mut x = (&x + x.transpose()) * 0.5;
    // Residual relative to the size of the terms of the equation.
    let residual = |x: &DMatrix<f64>| {
        let scale = 2.0 * a.norm() * x.norm() + g.norm() * x.norm().powi(2) + q.norm();
        care_residual(a, &g, q, x).norm() / scale.max(f64::MIN_POSITIVE)
    };
    // The sign function loses accuracy when the weights are lopsided (R much larger than Q in
    // the box's units): its X can then be a non-stabilizing solution, and Newton-Kleinman
    // from it converges to a non-stabilizing solution with a small residual (chain-8 with
    // rho >= 1e7 in `switch::default_catch` gave a closed-loop pole at +1.29). Newton-Kleinman
    // keeps A - GX stable only when it starts stable, so both ends are checked.
    stabilizing(a, &g, &x)?;
    // Newton-Kleinman refinement, (A - GX)'X+ + X+(A - GX) + XGX + Q = 0, until the residual
    // is at rounding level (each step is a Lyapunov solve of size n^2).
    let mut res = residual(&x);
    for _ in 0..20 {
        if res <= 1e-13 {
            break;
        }
        let ak = a - &g * &x;
        let c = &x * &g * &x + q;
        let xn = lyapunov(&ak, &c)?;
        let rn = residual(&xn);
        if rn.is_nan() || rn >= res {
            break;
        }
        x = xn;
        res = rn;
    }
    if res.is_nan() || res >= 1e-8 {
        return Err(Error::Linear(format!(
            "CARE residual too large ({res:e} relative)"
        )));
    }
    stabilizing(a, &g, &x)?;
    Ok(x)
}

/// LQR gain `K = R^-1 B' X` and the Riccati solution `X`.
pub fn lqr(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
) -> Result<(DMatrix<f64>, DMatrix<f64>), Error> {
    let x = care(a, b, q, r)?;
    let k = inverse(r, "R")? * b.transpose() * &x;
    Ok((k, x))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scalar_riccati_has_the_closed_form() {
        // a x + x a - x^2 b^2 / r + q = 0 => x = r (a + sqrt(a^2 + b^2 q / r)) / b^2
        let (a, b, q, r) = (1.5, 2.0, 3.0, 0.5);
        let x = care(
            &DMatrix::from_element(1, 1, a),
            &DMatrix::from_element(1, 1, b),
            &DMatrix::from_element(1, 1, q),
            &DMatrix::from_element(1, 1, r),
        )
        .unwrap();
        let exact = r * (a + (a * a + b * b * q / r).sqrt()) / (b * b);
        assert!((x[(0, 0)] - exact).abs() < 1e-12 * exact);
    }

    #[test]
    fn double_integrator_has_the_known_solution() {
        // xdd = u, Q = I, R = 1: X = [sqrt3 1; 1 sqrt3], K = [1 sqrt3].
        let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 0.0, 0.0]);
        let b = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]);
        let (k, x) = lqr(&a, &b, &DMatrix::identity(2, 2), &DMatrix::identity(1, 1)).unwrap();
        let s3 = 3f64.sqrt();
        let want = DMatrix::from_row_slice(2, 2, &[s3, 1.0, 1.0, s3]);
        assert!((x - want).norm() < 1e-12);
        assert!((k[(0, 0)] - 1.0).abs() < 1e-12 && (k[(0, 1)] - s3).abs() < 1e-12);
    }

    #[test]
    fn unstable_coupled_system_is_stabilized_and_residual_vanishes() {
        let a = DMatrix::from_row_slice(3, 3, &[0.0, 1.0, 0.0, 2.0, 0.0, 1.0, 0.0, -1.0, 3.0]);
        let b = DMatrix::from_row_slice(3, 2, &[0.0, 0.0, 1.0, 0.0, 0.0, 1.0]);
        let q = DMatrix::identity(3, 3);
        let r = DMatrix::identity(2, 2) * 2.0;
        let (k, x) = lqr(&a, &b, &q, &r).unwrap();
        let g = &b * r.clone().try_inverse().unwrap() * b.transpose();
        assert!(care_residual(&a, &g, &q, &x).norm() < 1e-10);
        assert!(x.clone().symmetric_eigenvalues().min() > 0.0);
        let acl = &a - &b * &k;
        assert!(acl.complex_eigenvalues().iter().all(|c| c.re < 0.0));
    }

    #[test]
    fn lyapunov_matches_a_diagonal_case() {
        let a = DMatrix::from_diagonal(&nalgebra::DVector::from_vec(vec![-1.0, -2.0]));
        let x = lyapunov(&a, &DMatrix::identity(2, 2)).unwrap();
        assert!((x[(0, 0)] - 0.5).abs() < 1e-14 && (x[(1, 1)] - 0.25).abs() < 1e-14);
    }

    #[test]
    fn uncontrollable_unstable_mode_is_an_error() {
        let a = DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, -1.0]);
        let b = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]);
        assert!(lqr(&a, &b, &DMatrix::identity(2, 2), &DMatrix::identity(1, 1)).is_err());
    }
}
