//! CasADi's generated C (compiled with cc) against CasADi's own evaluation, for every system.

use casadi_race::{FlatTerms, RaceError, SYSTEMS};
use dynamics_gen::casadi::CasadiModel;
use rand::{rngs::SmallRng, Rng, SeedableRng};

/// `|a_i - b_i| <= tol * max(max |a|, max |b|)` for every entry of one output block.
fn close(what: &str, a: &[f64], b: &[f64], tol: f64) -> Result<(), String> {
    close_floor(what, a, b, tol, f64::MIN_POSITIVE)
}

/// [`close`] with the block's scale at least `floor`.
fn close_floor(what: &str, a: &[f64], b: &[f64], tol: f64, floor: f64) -> Result<(), String> {
    assert_eq!(a.len(), b.len(), "{what}: lengths differ");
    let scale = a.iter().chain(b).fold(floor, |m, v| m.max(v.abs()));
    for (i, (x, y)) in a.iter().zip(b).enumerate() {
        if !x.is_finite() || !y.is_finite() || (x - y).abs() > tol * scale {
            return Err(format!(
                "{what}[{i}]: {x:e} vs {y:e} (block scale {scale:e})"
            ));
        }
    }
    Ok(())
}

/// [`compare`] for two formulations of the same physics: `h` and `A` are sums that can
/// cancel, so their scale is at least that of the terms they are made of (`|M| (1 + |qd|^2)`
/// plus `|F|` for `h`; `|B|` times that times `1 + |M| / |M22|` for `A`).
fn compare_formulations(c: &FlatTerms, v: &FlatTerms, qd_max: f64, tol: f64) -> Result<(), String> {
    let max_abs = |x: &[f64]| x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let m = max_abs(&c.m11).max(max_abs(&c.m12)).max(c.m22.abs());
    let h = m * (1.0 + qd_max * qd_max) + c.potential.abs();
    let a = max_abs(&c.b) * h * (1.0 + m / c.m22.abs());
    close("M11", &c.m11, &v.m11, tol)?;
    close("M12", &c.m12, &v.m12, tol)?;
    close("M22", &[c.m22], &[v.m22], tol)?;
    close_floor("h1", &c.h1, &v.h1, tol, h)?;
    close_floor("h2", &[c.h2], &[v.h2], tol, h)?;
    close("B", &c.b, &v.b, tol)?;
    close_floor("A", &c.a, &v.a, tol, a)?;
    close("F", &[c.potential], &[v.potential], tol)?;
    close("E", &[c.energy], &[v.energy], tol)
}

fn compare(c: &FlatTerms, v: &FlatTerms, tol: f64) -> Result<(), String> {
    close("M11", &c.m11, &v.m11, tol)?;
    close("M12", &c.m12, &v.m12, tol)?;
    close("M22", &[c.m22], &[v.m22], tol)?;
    close("h1", &c.h1, &v.h1, tol)?;
    close("h2", &[c.h2], &[v.h2], tol)?;
    close("B", &c.b, &v.b, tol)?;
    close("A", &c.a, &v.a, tol)?;
    close("F", &[c.potential], &[v.potential], tol)?;
    close("E", &[c.energy], &[v.energy], tol)
}

fn description(file: &str) -> dynamics_gen::desc::Description {
    let path = format!(
        "{}/../systems/descriptions/{file}.toml",
        env!("CARGO_MANIFEST_DIR")
    );
    let text = std::fs::read_to_string(&path).unwrap();
    dynamics_gen::desc::parse(&path, &text).unwrap()
}

fn model(file: &str, type_name: &str) -> CasadiModel {
    CasadiModel::new(&description(file), &format!("oracle_{type_name}")).unwrap()
}

#[test]
fn every_description_is_in_the_race() {
    let dir = format!("{}/../systems/descriptions", env!("CARGO_MANIFEST_DIR"));
    let n_files = std::fs::read_dir(dir)
        .unwrap()
        .filter(|e| {
            e.as_ref()
                .unwrap()
                .path()
                .extension()
                .is_some_and(|x| x == "toml")
        })
        .count();
    assert_eq!(SYSTEMS.len(), n_files);
    assert!(casadi_race::system("rotary-pendulum").is_ok());
    assert!(casadi_race::system("Tiptoebot").is_ok());
}

#[test]
fn generated_c_equals_casadi_evaluation_at_100_random_states() {
    let mut rng = SmallRng::seed_from_u64(4);
    for sys in SYSTEMS {
        let m = model(sys.file, sys.type_name);
        assert_eq!(m.n, sys.n);
        assert_eq!(m.default_params(), sys.default_params);
        let textbook = CasadiModel::textbook(
            &description(sys.file),
            &format!("oracle_textbook_{}", sys.type_name),
            sys.default_params,
        )
        .unwrap();
        for _ in 0..100 {
            let q1: Vec<f64> = (0..sys.n).map(|_| rng.gen_range(-3.2..3.2)).collect();
            let q1dot: Vec<f64> = (0..sys.n).map(|_| rng.gen_range(-3.0..3.0)).collect();
            let (q2, q2dot) = (rng.gen_range(-3.2..3.2), rng.gen_range(-3.0..3.0));
            let c = sys.terms(&q1, q2, &q1dot, q2dot).unwrap();
            let v = m.terms(&q1, q2, &q1dot, q2dot).unwrap();
            if let Err(e) = compare(&c, &v, 1e-12) {
                panic!(
                    "{} at q1={q1:?} q2={q2} q1dot={q1dot:?} q2dot={q2dot}: {e}",
                    sys.file
                );
            }
            // The textbook C against CasADi's evaluation of the same function, and against
            // the split formulation (the same physics by another route: `gradient`, folded
            // parameters, one input for `q` and one for `qd`).
            let t = sys.terms_textbook(&q1, q2, &q1dot, q2dot).unwrap();
            let tv = textbook.terms(&q1, q2, &q1dot, q2dot).unwrap();
            let qd_max = q1dot.iter().fold(q2dot.abs(), |m, v| m.max(v.abs()));
            for (what, result) in [
                ("textbook C vs CasADi", compare(&t, &tv, 1e-12)),
                (
                    "textbook vs split",
                    compare_formulations(&t, &v, qd_max, 1e-12),
                ),
            ] {
                if let Err(e) = result {
                    panic!(
                        "{} ({what}) at q1={q1:?} q2={q2} q1dot={q1dot:?} q2dot={q2dot}: {e}",
                        sys.file
                    );
                }
            }
        }
    }
}

#[test]
fn wrong_sizes_are_errors() {
    let rp = casadi_race::system("rotary-pendulum").unwrap();
    assert_eq!(
        rp.terms(&[0.0, 1.0], 0.0, &[0.0], 0.0),
        Err(RaceError::Size {
            what: "q1",
            expected: 1,
            got: 2
        })
    );
    assert!(rp.terms_with(&[1.0], &[0.0], 0.0, &[0.0], 0.0).is_err());
    assert!(matches!(
        casadi_race::terms("no-such-system", &[], 0.0, &[], 0.0),
        Err(RaceError::UnknownSystem(_))
    ));
}

/// An evaluator called over and over (work arrays never zeroed, outputs overwritten in place,
/// pointer tables prepared once) gives, bit for bit, what a fresh evaluator gives per state.
#[test]
fn a_reused_evaluator_equals_a_fresh_one() {
    use casadi_race::{Evaluator, Generated, State};
    use dynamics_api::Vector;
    fn check<const N: usize, G: Generated<N>>(file: &str, p: &[f64]) -> usize {
        let mut rng = SmallRng::seed_from_u64(3);
        let xs: Vec<State<N>> = (0..20)
            .map(|_| State {
                q1: Vector::<N>::from_fn(|_, _| rng.gen_range(-3.0..3.0)),
                q2: rng.gen_range(-3.0..3.0),
                q1dot: Vector::<N>::from_fn(|_, _| rng.gen_range(-3.0..3.0)),
                q2dot: rng.gen_range(-3.0..3.0),
            })
            .collect();
        let mut reused = Evaluator::<G, N>::new(p).unwrap();
        let tables = reused.arg_tables(&xs);
        for (i, x) in xs.iter().enumerate() {
            let fresh = *Evaluator::<G, N>::new(p).unwrap().eval(x);
            assert_eq!(*reused.eval(x), fresh, "{file}: eval at state {i}");
            // SAFETY: the table belongs to `reused` and `xs` is alive.
            let rc = unsafe { reused.call(&tables[i * reused.stride()]) };
            assert_eq!(rc, 0);
            assert_eq!(*reused.output(), fresh, "{file}: prepared table {i}");
        }
        assert!(matches!(
            Evaluator::<G, N>::new(&p[1..]),
            Err(RaceError::Size { what: "p", .. })
        ));
        1
    }
    let mut seen = 0;
    macro_rules! one {
        ($module:ident, $ty:ident, $n:literal, $file:literal) => {
            let p = &casadi_race::$module::DEFAULT_PARAMS;
            seen += check::<$n, casadi_race::$module::Input>($file, p);
            seen += check::<$n, casadi_race::$module::Folded>($file, p);
            seen += check::<$n, casadi_race::$module::Textbook>($file, p);
        };
    }
    casadi_race::for_each_system!(one);
    assert_eq!(seen, 3 * SYSTEMS.len());
}
