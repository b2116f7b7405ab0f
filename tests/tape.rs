//! The tapes of every description in `systems/descriptions/` (the generated code's statements
//! lowered, see `dynamics_gen::emit::tapes`) against the generated code of the same
//! description at random states: interpreted and, with the `jit` feature, compiled, every
//! output bit for bit (and so within 1e-14 relative), the terms, the potential, the
//! linearization, the drawing's points, the dissipation and the energy target.

use dynamics_api::{System, Vector, Visitor};
use dynamics_gen::interpreted::{Interpreted, Mode};
use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};

fn descriptions() -> Vec<(String, std::path::PathBuf)> {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("systems/descriptions");
    let mut v: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .map(|p| (p.file_stem().unwrap().to_string_lossy().into_owned(), p))
        .collect();
    v.sort();
    v
}

/// Asserts `a` and `b` are the same bits (NaN equal to NaN), and says the relative gap.
fn same(what: &str, a: f64, b: f64) {
    let rel = (a - b).abs() / a.abs().max(b.abs()).max(f64::MIN_POSITIVE);
    assert!(
        a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan()),
        "{what}: tape {a:e} vs generated {b:e} (relative {rel:e})"
    );
}

fn all(what: &str, a: impl IntoIterator<Item = f64>, b: impl IntoIterator<Item = f64>) {
    for (i, (x, y)) in a.into_iter().zip(b).enumerate() {
        same(&format!("{what}[{i}]"), x, y);
    }
}

struct Compare<'a> {
    model: &'a dynamics_gen::Model,
    mode: Mode,
}

impl Visitor for Compare<'_> {
    type Output = ();
    fn visit<const N: usize, S: System<N> + Clone + Send + Sync + 'static>(self, g: &S) {
        let name = g.info().name;
        let t = Interpreted::<N>::with_mode(self.model, self.mode).unwrap();
        if self.mode == Mode::Interpret {
            assert!(!t.is_compiled());
        } else {
            assert_eq!(
                t.is_compiled(),
                cfg!(feature = "jit"),
                "{name}: {:?}",
                t.evaluation()
            );
        }
        let how = format!("{name} ({:?})", self.mode);
        assert_eq!(t.dissipation(), g.dissipation(), "{how}: dissipation");
        let mut rng = SmallRng::seed_from_u64(30);
        let p = g.parameters();
        // The defaults, and a second parameter set (every parameter scaled) for the constants.
        let scaled: Vec<f64> = p.iter().map(|x| x * rng.gen_range(0.8..1.25)).collect();
        for (k, params) in [p.clone(), scaled].iter().enumerate() {
            let (t, g) = (
                t.with_parameters(params).unwrap(),
                g.with_parameters(params).unwrap(),
            );
            for i in 0..40 {
                let at = format!("{how}, parameters {k}, state {i}");
                let q1 = Vector::<N>::from_fn(|_, _| rng.gen_range(-3.5..3.5));
                let q1dot = Vector::<N>::from_fn(|_, _| rng.gen_range(-3.0..3.0));
                let (q2, q2dot) = (rng.gen_range(-4.0..4.0), rng.gen_range(-3.0..3.0));
                let u = Vector::<N>::from_fn(|_, _| rng.gen_range(-2.0..2.0));
                let (a, b) = (
                    t.terms(&q1, q2, &q1dot, q2dot),
                    g.terms(&q1, q2, &q1dot, q2dot),
                );
                all(
                    &format!("{at}: m11"),
                    a.m11.iter().copied(),
                    b.m11.iter().copied(),
                );
                all(
                    &format!("{at}: m12"),
                    a.m12.iter().copied(),
                    b.m12.iter().copied(),
                );
                all(
                    &format!("{at}: h1"),
                    a.h1.iter().copied(),
                    b.h1.iter().copied(),
                );
                all(
                    &format!("{at}: b"),
                    a.b.iter().copied(),
                    b.b.iter().copied(),
                );
                all(
                    &format!("{at}: a"),
                    a.a.iter().copied(),
                    b.a.iter().copied(),
                );
                same(&format!("{at}: m22"), a.m22, b.m22);
                same(&format!("{at}: h2"), a.h2, b.h2);
                same(&format!("{at}: potential"), a.potential, b.potential);
                same(&format!("{at}: energy"), a.energy, b.energy);
                same(
                    &format!("{at}: potential()"),
                    t.potential(&q1, q2),
                    g.potential(&q1, q2),
                );
                let (la, lb) = (
                    t.linearize(&q1, q2, &q1dot, q2dot, &u),
                    g.linearize(&q1, q2, &q1dot, q2dot, &u),
                );
                let flat = |l: &dynamics_api::Linearization<N>| -> Vec<f64> {
                    let mut v: Vec<f64> = l.q1dd.iter().copied().collect();
                    v.push(l.q2dd);
                    v.extend(l.dq1dd_dq1.iter());
                    v.extend(l.dq1dd_dq2.iter());
                    v.extend(l.dq1dd_dq1dot.iter());
                    v.extend(l.dq1dd_dq2dot.iter());
                    v.extend(l.dq1dd_du.iter());
                    v.extend(l.dq2dd_dq1.iter());
                    v.push(l.dq2dd_dq2);
                    v.extend(l.dq2dd_dq1dot.iter());
                    v.push(l.dq2dd_dq2dot);
                    v.extend(l.dq2dd_du.iter());
                    v
                };
                all(&format!("{at}: linearize"), flat(&la), flat(&lb));
                let mut pa = [dynamics_api::Point::origin(); 64];
                let mut pb = pa;
                let na = t.points_into(&q1, q2, &mut pa);
                assert_eq!(na, g.points_into(&q1, q2, &mut pb), "{at}: points");
                for (x, y) in pa[..na].iter().zip(&pb[..na]) {
                    all(
                        &format!("{at}: points"),
                        x.iter().copied(),
                        y.iter().copied(),
                    );
                }
            }
            let (d, e) = (t.defaults(), g.defaults());
            assert_eq!(d.is_some(), e.is_some(), "{how}: defaults");
            if let (Some(d), Some(e)) = (d, e) {
                same(
                    &format!("{how}: energy target"),
                    d.energy_target,
                    e.energy_target,
                );
            }
        }
    }
}

fn compare(mode: Mode) {
    let list = descriptions();
    assert!(list.len() >= 15, "{} descriptions", list.len());
    for (name, path) in list {
        let model = dynamics_gen::load_file(&path).unwrap_or_else(|e| panic!("{e}"));
        systems::visit(
            &name,
            Compare {
                model: &model,
                mode,
            },
        )
        .unwrap_or_else(|| panic!("{name}: not a generated system"));
    }
}

#[test]
fn interpreted_tapes_equal_the_generated_code_bit_for_bit() {
    compare(Mode::Interpret);
}

#[test]
fn compiled_tapes_equal_the_generated_code_bit_for_bit() {
    compare(Mode::Compile);
}
