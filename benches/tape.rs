//! A description file's model at run time against the generated code of the same
//! description: ns per `terms` call compiled (Cranelift), with the tape interpreted, and
//! generated, in one run; and the time from the file to the first evaluation (read, derive,
//! lower the tapes, compile, one call).

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use dynamics_api::{System, Vector, Visitor};
use dynamics_gen::interpreted::{Interpreted, Mode};
use std::path::PathBuf;
use std::time::Duration;

fn path(name: &str) -> PathBuf {
    PathBuf::from(format!(
        "{}/systems/descriptions/{name}.toml",
        env!("CARGO_MANIFEST_DIR")
    ))
}

struct Evaluate<'a>(&'a mut Criterion);

impl Visitor for Evaluate<'_> {
    type Output = ();

    fn visit<const N: usize, S: System<N> + Clone + Send + Sync + 'static>(self, s: &S) {
        let name = s.info().name;
        let model = dynamics_gen::load_file(&path(name)).unwrap();
        let compiled = Interpreted::<N>::with_mode(&model, Mode::Compile).unwrap();
        assert!(
            compiled.is_compiled(),
            "{name}: {:?}",
            compiled.evaluation()
        );
        let tape = Interpreted::<N>::with_mode(&model, Mode::Interpret).unwrap();
        eprintln!(
            "{name}: {} tape operations per terms call",
            tape.tapes().terms.arithmetic()
        );
        let q1 = Vector::<N>::from_fn(|i, _| 0.3 + 0.1 * i as f64);
        let q1dot = Vector::<N>::from_fn(|i, _| -0.2 + 0.05 * i as f64);
        let mut group = self.0.benchmark_group(format!("evaluate/{name}"));
        let mut one = |label: &str, sys: &dyn Fn() -> dynamics_api::Terms<N>| {
            group.bench_function(label, |b| b.iter(sys));
        };
        one("generated", &|| {
            s.terms(
                black_box(&q1),
                black_box(0.7),
                black_box(&q1dot),
                black_box(-0.4),
            )
        });
        one("compiled", &|| {
            compiled.terms(
                black_box(&q1),
                black_box(0.7),
                black_box(&q1dot),
                black_box(-0.4),
            )
        });
        one("tape", &|| {
            tape.terms(
                black_box(&q1),
                black_box(0.7),
                black_box(&q1dot),
                black_box(-0.4),
            )
        });
        group.finish();
    }
}

fn evaluate(c: &mut Criterion) {
    for name in ["rotary-pendulum", "tiptoebot", "acrobot", "chain-5"] {
        systems::visit(name, Evaluate(c)).unwrap();
    }
}

struct Load;

impl Visitor for Load {
    type Output = f64;

    fn visit<const N: usize, S: System<N> + Clone + Send + Sync + 'static>(self, s: &S) -> f64 {
        let model = dynamics_gen::load_file(&path(s.info().name)).unwrap();
        let c = Interpreted::<N>::with_mode(&model, Mode::Compile).unwrap();
        assert!(c.is_compiled());
        let x = Vector::<N>::from_element(0.1);
        c.terms(&x, 0.2, &x, 0.3).energy
    }
}

fn load(c: &mut Criterion) {
    let mut group = c.benchmark_group("load-and-compile");
    group
        .sample_size(10)
        .measurement_time(Duration::from_secs(4));
    for name in ["tiptoebot", "chain-8"] {
        group.bench_function(name, |b| {
            b.iter(|| systems::visit(black_box(name), Load).unwrap())
        });
    }
    group.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().warm_up_time(Duration::from_millis(500)).measurement_time(Duration::from_secs(2));
    targets = evaluate, load
}
criterion_main!(benches);
