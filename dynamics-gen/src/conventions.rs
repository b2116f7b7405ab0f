//! The `[control]` table against the model, at the default parameters: the upright is an
//! equilibrium, the linearization there is controllable (the local form of Assumption 3), and
//! `energy_target` is `F(upright)` unless the file says why not.
//!
//! At an equilibrium with zero velocity the Coriolis terms and their first derivatives vanish
//! (they are quadratic in the velocities), so the linearization of `M qdd + h = [u; 0]` is
//! `qdd = -K dq + G u` with `K = M^-1 H` (`H` the Hessian of `F`) and `G = M^-1 [I; 0]`. The
//! state `(dq, dqdot)` is controllable exactly when `[G, K G, .., K^n G]` has rank `n + 1`
//! (the controllability matrix of `[[0, I], [-K, 0]]`, `[0; G]` is that matrix interleaved
//! with zero blocks).

use crate::desc::{DescError, ErrorKind, Span};
use crate::expr::Id;
use crate::model::{Model, Rng};
use nalgebra::DMatrix;

/// Relative size below which a singular value or an energy difference is zero.
const TOL: f64 = 1e-9;

/// The default of `[control] equilibrium_tolerance`: the largest `|dF/dq_i|` at the upright,
/// relative to the largest `|dF/dq_i|` over sampled configurations (the scale of the system's
/// gravity torques), at which the upright counts as an equilibrium.
pub const EQUILIBRIUM_TOLERANCE: f64 = 1e-9;

/// Largest step of the Newton iteration towards the nearest equilibrium, in any coordinate
/// (rad or m): beyond it the upright is not near one.
const NEAR: f64 = 0.5;

/// Differences below this (rad or m) look like noise in the data (a centre of mass a few
/// micrometres off its axis), larger ones like an angle measured from another origin.
const NOISE: f64 = 1e-3;

/// Sampled states for the scales of `F` and its gradient.
const SCALE_SAMPLES: usize = 32;

/// Checks the `[control]` table of `model`, if it has one.
pub fn check(model: &mut Model) -> Result<(), DescError> {
    let Some(c) = model.control.clone() else {
        return Ok(());
    };
    let n = model.m.len();
    let q = model.coords();
    let grad: Vec<Id> = q.iter().map(|&s| model.graph.diff(model.f, s)).collect();
    let hess: Vec<Vec<Id>> = grad
        .iter()
        .map(|&g| q.iter().map(|&s| model.graph.diff(g, s)).collect())
        .collect();
    let located = |span: Span, msg: String, hint: &str| {
        DescError::new(
            ErrorKind::Convention,
            &model.path,
            &model.text,
            span,
            msg,
            hint,
        )
    };
    let names: Vec<String> = q.iter().map(|&s| model.graph.name(s).to_string()).collect();
    let at = |v: &[f64]| -> String {
        names
            .iter()
            .zip(v)
            .map(|(n, x)| format!("{n} = {x}"))
            .collect::<Vec<_>>()
            .join(", ")
    };

    // Scales: |F| and |grad F| over sampled states.
    let mut v = model.default_values();
    let mut rng = Rng::new(0xC0_4E7);
    let (mut f_scale, mut g_scale) = (0.0f64, f64::MIN_POSITIVE);
    for _ in 0..SCALE_SAMPLES {
        let qs: Vec<f64> = (0..n)
            .map(|_| rng.uniform(-std::f64::consts::PI, std::f64::consts::PI))
            .collect();
        model.set_state(&mut v, &qs, &vec![0.0; n]);
        f_scale = f_scale.max(model.graph.eval(model.f, &v).abs());
        for &g in &grad {
            g_scale = g_scale.max(model.graph.eval(g, &v).abs());
        }
    }
    model.set_state(&mut v, &c.upright, &vec![0.0; n]);

    // 1. An equilibrium.
    let g_up = model.graph.eval_many(&grad, &v);
    let rel_tol = c.equilibrium_tolerance.unwrap_or(EQUILIBRIUM_TOLERANCE);
    let floor = rel_tol * g_scale;
    if let Some((i, gi)) = g_up
        .iter()
        .enumerate()
        .find(|(_, g)| !g.is_finite() || g.abs() > floor)
    {
        let near = nearest_equilibrium(model, &grad, &hess, &c.upright, g_scale);
        let (detail, hint) = match near {
            Some(q) => {
                let diffs: Vec<String> = names
                    .iter()
                    .zip(q.iter().zip(&c.upright))
                    .map(|(n, (a, b))| format!("{n} {:+.3e}", a - b))
                    .collect();
                let largest = q
                    .iter()
                    .zip(&c.upright)
                    .map(|(a, b)| (a - b).abs())
                    .fold(0.0, f64::max);
                let paste = q.iter().map(|x| format!("{x:?}")).collect::<Vec<_>>();
                let cause = if largest < NOISE {
                    let noise = small_parameters(model);
                    format!(
                        "the difference is tiny, as from noise in the data{}: override such values under [parameters], or paste the equilibrium, or allow the offset with `equilibrium_tolerance = {:.1e}` in [control] (relative |dF/dq|; default {EQUILIBRIUM_TOLERANCE:e})",
                        if noise.is_empty() {
                            String::new()
                        } else {
                            format!(" (parameters much smaller than their peers: {})", noise.join(", "))
                        },
                        (gi.abs() / g_scale * 2.0).max(rel_tol)
                    )
                } else {
                    "the difference is large: an angle is probably measured from another origin than the upright assumes (docs/guide/conventions.md), else paste the equilibrium".to_string()
                };
                (
                    format!(
                        "; the nearest equilibrium is `upright = [{}]` ({})",
                        paste.join(", "),
                        diffs.join(", ")
                    ),
                    cause,
                )
            }
            None => (
                String::new(),
                "no equilibrium is near it; the upright is where gravity exerts no torque on any coordinate: check where each angle is measured from (docs/guide/conventions.md)".to_string(),
            ),
        };
        return Err(located(
            c.spans.upright,
            format!(
                "the upright ({}) is not an equilibrium: dF/d{} = {gi:.6e} there, against {g_scale:.3e} elsewhere (relative {:.2e} > equilibrium_tolerance {rel_tol:e}){detail}",
                at(&c.upright),
                names[i],
                gi.abs() / g_scale,
            ),
            &hint,
        ));
    }

    // 1b. Not the stable (hanging) equilibrium: there F has a minimum (its Hessian is
    // positive semidefinite and not zero), and there is nothing to swing up to.
    let hess_at = |model: &Model, v: &[f64]| {
        let flat: Vec<Id> = hess.iter().flatten().copied().collect();
        let h = DMatrix::from_row_slice(n, n, &model.graph.eval_many(&flat, v));
        let h = (&h + h.transpose()) * 0.5;
        h.symmetric_eigenvalues()
    };
    let unstable = |eig: &nalgebra::DVector<f64>| {
        let scale = eig.amax();
        eig.iter().all(|e| e.is_finite()) && eig.iter().any(|e| *e < -TOL * scale)
    };
    let eig = hess_at(model, &v);
    let scale = eig.amax();
    if scale.is_finite() && scale > 0.0 && eig.iter().all(|e| *e >= -TOL * scale) {
        // Where the upright is: the passive coordinate (or every coordinate) half a turn on,
        // to the nearest equilibrium that is not a minimum of F.
        let pi = std::f64::consts::PI;
        let mut starts = Vec::new();
        for d in [pi, -pi] {
            let mut q = c.upright.clone();
            q[n - 1] += d;
            starts.push(q);
            starts.push(c.upright.iter().map(|x| x + d).collect::<Vec<_>>());
        }
        let found = starts.iter().find_map(|q0| {
            let q = nearest_equilibrium(model, &grad, &hess, q0, g_scale)?;
            let mut w = model.default_values();
            model.set_state(&mut w, &q, &vec![0.0; n]);
            unstable(&hess_at(model, &w)).then_some(q)
        });
        let hint = match found {
            Some(q) => format!(
                "the upright is the unstable equilibrium the controller swings up to; this model has one at `upright = [{}]` ({}): put that in [control], or measure the angles as docs/guide/conventions.md says",
                q.iter().map(|x| format!("{x:?}")).collect::<Vec<_>>().join(", "),
                at(&q)
            ),
            None => "the upright is the unstable equilibrium the controller swings up to (the passive link above its pivot), where F is largest along the passive coordinate: give that in [control]".to_string(),
        };
        return Err(located(
            c.spans.upright,
            format!(
                "the upright ({}) is the stable (hanging) equilibrium: F has a minimum there (the eigenvalues of its Hessian, {}, are none negative), so there is nothing to swing up to",
                at(&c.upright),
                eig.iter().map(|e| format!("{e:.3e}")).collect::<Vec<_>>().join(", ")
            ),
            &hint,
        ));
    }

    // 2. Controllable.
    let m = model.eval_m(&v);
    let h = DMatrix::from_row_slice(
        n,
        n,
        &model
            .graph
            .eval_many(&hess.iter().flatten().copied().collect::<Vec<_>>(), &v),
    );
    let Some(chol) = m.clone().cholesky() else {
        return Err(located(
            c.spans.upright,
            format!(
                "M is not positive definite at the upright ({})",
                at(&c.upright)
            ),
            "check the upright's coordinates",
        ));
    };
    let na = n - 1;
    let k = chol.solve(&h);
    let mut e = DMatrix::zeros(n, na);
    for i in 0..na {
        e[(i, i)] = 1.0;
    }
    let g = chol.solve(&e);
    // K scaled to unit norm and G's columns to unit size, so that the rank does not depend on
    // units, while a coupling that is negligible against K stays negligible.
    let k_norm = k.amax();
    let k = if k_norm > 0.0 { k / k_norm } else { k };
    let g = g.clone() / g.amax().max(f64::MIN_POSITIVE);
    let mut cols = Vec::with_capacity(n * na);
    let mut block = g;
    for _ in 0..n {
        cols.extend(block.column_iter().map(|c| c.into_owned()));
        block = &k * &block;
    }
    let ctrb = DMatrix::from_columns(&cols);
    let sv = ctrb.singular_values();
    let smax = sv.max();
    let rank = sv.iter().filter(|s| **s > TOL * smax).count();
    if !(smax.is_finite() && rank == n) {
        return Err(located(
            c.spans.upright,
            format!(
                "the linearization at the upright ({}) is not controllable: [G, KG, ..] has rank {rank} of {n} (singular values {})",
                at(&c.upright),
                sv.iter().map(|s| format!("{s:.2e}")).collect::<Vec<_>>().join(", ")
            ),
            "the torque must reach the passive coordinate at the upright (M12 != 0 or coupling through gravity); an angle measured from another origin in M than in F does this (docs/guide/conventions.md), as does a passive coordinate that no torque reaches: check that `passive` and `active` are not swapped",
        ));
    }

    // 3. The energy target.
    if let (Some(et), Some(span)) = (c.energy_target, c.spans.energy_target) {
        let target = model.graph.eval(et, &v);
        let f_up = model.graph.eval(model.f, &v);
        let tol = TOL * f_scale.max(f_up.abs()).max(1e-300);
        let agrees = (target - f_up).abs() <= tol;
        if !c.energy_target_differs && !agrees {
            return Err(located(
                span,
                format!("energy_target = {target} but F(upright) = {f_up}"),
                "the level set of the upright is E = F(upright): remove `energy_target` (that is its default), or say why it differs with `energy_target_differs = \"...\"`",
            ));
        }
    }
    Ok(())
}

/// The equilibrium nearest to `q0` by Newton's method on `grad F = 0`, when it converges
/// within [`NEAR`] of `q0` in every coordinate.
fn nearest_equilibrium(
    model: &Model,
    grad: &[Id],
    hess: &[Vec<Id>],
    q0: &[f64],
    g_scale: f64,
) -> Option<Vec<f64>> {
    let n = q0.len();
    let mut v = model.default_values();
    let flat: Vec<Id> = hess.iter().flatten().copied().collect();
    let mut q = q0.to_vec();
    for _ in 0..50 {
        model.set_state(&mut v, &q, &vec![0.0; n]);
        let g = nalgebra::DVector::from_vec(model.graph.eval_many(grad, &v));
        if g.amax() <= 1e-15 * g_scale {
            break;
        }
        let h = DMatrix::from_row_slice(n, n, &model.graph.eval_many(&flat, &v));
        let step = h.lu().solve(&g)?;
        if !step.iter().all(|x| x.is_finite()) {
            return None;
        }
        for (qi, s) in q.iter_mut().zip(step.iter()) {
            *qi -= s;
        }
        if q.iter().zip(q0).any(|(a, b)| (a - b).abs() > NEAR) {
            return None;
        }
    }
    model.set_state(&mut v, &q, &vec![0.0; n]);
    let g = model.graph.eval_many(grad, &v);
    g.iter().all(|x| x.abs() <= 1e-12 * g_scale).then_some(q)
}

/// Nonzero parameters a thousand times smaller than the largest of the same unit (the centre
/// of mass a few micrometres off an axis that CAD exports give), as `name = value`.
fn small_parameters(model: &Model) -> Vec<String> {
    model
        .params
        .iter()
        .filter(|p| {
            let peers = model
                .params
                .iter()
                .filter(|o| o.unit == p.unit)
                .map(|o| o.value.abs())
                .fold(0.0, f64::max);
            p.value != 0.0 && p.value.abs() < 1e-3 * peers
        })
        .map(|p| format!("{} = {:e}", p.name, p.value))
        .collect()
}
