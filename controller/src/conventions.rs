//! The upright a run is asked to catch, checked against the system: an equilibrium (no torque
//! on any coordinate at rest, so neither the passive joint nor the catch fights gravity) whose
//! linearization is controllable (the local form of Assumption 3). The generator checks a
//! description's `[control] upright` the same way; this covers `--upright`.

use crate::Error;
use dynamics_api::{System, Vector};
use nalgebra::DMatrix;

/// Relative size below which a torque or a singular value counts as zero.
const TOL: f64 = 1e-9;

/// `Ok` when `(q1, q2)` at rest is a controllable equilibrium of `s`.
pub fn check_upright<const N: usize, S: System<N>>(
    s: &S,
    q1: &Vector<N>,
    q2: f64,
) -> Result<(), Error> {
    let rest = |q1: &Vector<N>, q2: f64| {
        let t = s.terms(q1, q2, &Vector::zeros(), 0.0);
        t.h1.amax().max(t.h2.abs())
    };
    let here = rest(q1, q2);
    // The gravity torques elsewhere set the scale (zero for a system without gravity).
    let scale = (1..4)
        .map(|k| rest(q1, q2 + k as f64 * std::f64::consts::FRAC_PI_2))
        .fold(0.0f64, f64::max);
    if !here.is_finite() || here > (TOL * scale).max(1e-12) {
        return Err(Error::Upright(format!(
            "not an equilibrium: at rest the generalized gravity torque is {here:.3e} (against {scale:.3e} a quarter turn away); check where the passive angle is measured from"
        )));
    }
    // At rest the velocity Jacobians vanish for a mechanical system (its Coriolis terms are
    // quadratic in the velocities), so controllability of (A, B) is that of the second-order
    // pair (K, G): rank [G, KG, .., K^N G] = N + 1, with K = -d qdd / dq and G = d qdd / du.
    let l = s.linearize(q1, q2, &Vector::zeros(), 0.0, &Vector::zeros());
    let n = N + 1;
    let mut k = DMatrix::zeros(n, n);
    let mut g = DMatrix::zeros(n, N);
    for i in 0..N {
        for j in 0..N {
            k[(i, j)] = -l.dq1dd_dq1[(i, j)];
            g[(i, j)] = l.dq1dd_du[(i, j)];
        }
        k[(i, N)] = -l.dq1dd_dq2[i];
        k[(N, i)] = -l.dq2dd_dq1[i];
        g[(N, i)] = l.dq2dd_du[i];
    }
    k[(N, N)] = -l.dq2dd_dq2;
    // K to unit norm, G to unit size: the rank does not depend on units, and a coupling that
    // is negligible against K stays negligible.
    let k_norm = k.amax();
    if k_norm > 0.0 {
        k /= k_norm;
    }
    g /= g.amax().max(f64::MIN_POSITIVE);
    let mut cols = Vec::with_capacity(n * N);
    let mut block = g;
    for _ in 0..n {
        cols.extend(block.column_iter().map(|c| c.into_owned()));
        block = &k * &block;
    }
    let sv = DMatrix::from_columns(&cols).singular_values();
    let top = sv.max();
    let rank = sv.iter().filter(|v| **v > TOL * top).count();
    if !top.is_finite() || rank < n {
        return Err(Error::Upright(format!(
            "the linearization there is not controllable: the controllability matrix has rank {rank} of {n}"
        )));
    }
    Ok(())
}

/// The passive angle half a turn from the upright's `up_q2`, inside the domain (22)
/// (`[-3 pi/2, pi/2]`): where the passive joint hangs.
pub fn hanging_q2(up_q2: f64) -> f64 {
    use std::f64::consts::PI;
    if up_q2 - PI > -1.5 * PI {
        up_q2 - PI
    } else {
        up_q2 + PI
    }
}
