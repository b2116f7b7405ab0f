//! Our generated `terms` (crate `systems`) against CasADi's independent derivation (its
//! generated C, which `oracle.rs` checks against CasADi's own evaluation), for every system.

use dynamics_api::{System, Terms, Vector};
use rand::{rngs::SmallRng, Rng, SeedableRng};

/// `|a_i - b_i| <= tol * scale` for every entry of one output block.
fn close(what: &str, a: &[f64], b: &[f64], scale: f64, tol: f64) -> Result<(), String> {
    for (i, (x, y)) in a.iter().zip(b).enumerate() {
        if !x.is_finite() || !y.is_finite() || (x - y).abs() > tol * scale {
            return Err(format!(
                "{what}[{i}]: ours {x:e} vs CasADi {y:e}, |diff|/scale = {:e} (scale {scale:e})",
                (x - y).abs() / scale
            ));
        }
    }
    Ok(())
}

fn max_abs<'a>(xs: impl IntoIterator<Item = &'a f64>) -> f64 {
    xs.into_iter()
        .fold(f64::MIN_POSITIVE, |m, v| m.max(v.abs()))
}

/// Relative comparison where each term is scaled by the size of what it is computed from,
/// so that cancellation (an `M12` of 1e-6 made of terms of size 1) is not counted as error:
/// the blocks of `M` by `max |M|`, `h1, h2` by `max |h|`, `F, E` by `max(|F|, |E|, |T|)`,
/// `B` by `max |B|`, and `A_i` by `sum_j |B_ij| |r_j| / M22` with `r = M12 h2 - h1 M22`.
fn compare<const N: usize>(ours: &Terms<N>, theirs: &Terms<N>, tol: f64) -> Result<(), String> {
    let t = theirs;
    let m = max_abs(t.m11.iter().chain(t.m12.iter()).chain([&t.m22]));
    let h = max_abs(t.h1.iter().chain([&t.h2]));
    let e = max_abs([&t.potential, &t.energy, &(t.energy - t.potential)]);
    let b = max_abs(t.b.iter());
    let r = t.m12 * t.h2 - t.h1 * t.m22;
    let a = max_abs((t.b.abs() * r.abs() / t.m22.abs()).iter());
    close("M11", ours.m11.as_slice(), t.m11.as_slice(), m, tol)?;
    close("M12", ours.m12.as_slice(), t.m12.as_slice(), m, tol)?;
    close("M22", &[ours.m22], &[t.m22], m, tol)?;
    close("h1", ours.h1.as_slice(), t.h1.as_slice(), h, tol)?;
    close("h2", &[ours.h2], &[t.h2], h, tol)?;
    close("B", ours.b.as_slice(), t.b.as_slice(), b, tol)?;
    close("A", ours.a.as_slice(), t.a.as_slice(), a, tol)?;
    close("F", &[ours.potential], &[t.potential], e, tol)?;
    close("E", &[ours.energy], &[t.energy], e, tol)
}

fn check<const N: usize, S: System<N>>(
    file: &str,
    ours: &S,
    casadi: fn(&Vector<N>, f64, &Vector<N>, f64) -> Terms<N>,
) -> usize {
    let mut rng = SmallRng::seed_from_u64(12);
    let mut failures = 0;
    for _ in 0..100 {
        let q1 = Vector::<N>::from_fn(|_, _| rng.gen_range(-3.2..3.2));
        let q1dot = Vector::<N>::from_fn(|_, _| rng.gen_range(-3.0..3.0));
        let (q2, q2dot) = (rng.gen_range(-3.2..3.2), rng.gen_range(-3.0..3.0));
        let a = ours.terms(&q1, q2, &q1dot, q2dot);
        let b = casadi(&q1, q2, &q1dot, q2dot);
        if let Err(e) = compare(&a, &b, 1e-12) {
            if failures == 0 {
                eprintln!("{file} at q1={q1:?} q2={q2} q1dot={q1dot:?} q2dot={q2dot}: {e}");
            }
            failures += 1;
        }
    }
    failures
}

#[test]
fn our_terms_equal_casadi_at_100_random_states_for_every_system() {
    let mut bad = Vec::new();
    let mut seen = 0;
    macro_rules! one {
        ($module:ident, $ty:ident, $n:literal, $file:literal) => {
            seen += 1;
            let f = check::<$n, _>($file, &systems::$ty::default(), casadi_race::$module::terms);
            if f > 0 {
                bad.push(format!("{}: {f} of 100 states", $file));
            }
        };
    }
    casadi_race::for_each_system!(one);
    assert_eq!(seen, casadi_race::SYSTEMS.len());
    assert!(
        bad.is_empty(),
        "ours and CasADi differ beyond 1e-12: {bad:?}"
    );
}

#[test]
fn the_comparison_catches_a_wrong_term() {
    let sys = systems::Tiptoebot::default();
    let (q1, q1dot) = (Vector::<2>::new(0.3, -1.1), Vector::<2>::new(0.7, 0.2));
    let good = casadi_race::tiptoebot::terms(&q1, 0.4, &q1dot, -0.5);
    assert!(compare(&sys.terms(&q1, 0.4, &q1dot, -0.5), &good, 1e-12).is_ok());
    let mut bad = good;
    bad.h2 *= 1.0 + 1e-9;
    assert!(compare(&sys.terms(&q1, 0.4, &q1dot, -0.5), &bad, 1e-12).is_err());
    let mut bad = good;
    bad.b[(1, 0)] += 1e-9 * bad.b.abs().max();
    assert!(compare(&sys.terms(&q1, 0.4, &q1dot, -0.5), &bad, 1e-12).is_err());
}
