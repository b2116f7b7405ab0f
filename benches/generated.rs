//! ns per `terms` call of every generated system, against the symbolic model interpreted in
//! the same process (the baseline), and generation time (parse, derive, emit) per description.

use criterion::{black_box, criterion_group, criterion_main, BenchmarkId, Criterion};
use dynamics_api::{System, Vector, Visitor};
use std::time::Duration;

fn description(name: &str) -> (String, String) {
    let path = format!(
        "{}/systems/descriptions/{name}.toml",
        env!("CARGO_MANIFEST_DIR")
    );
    let text = std::fs::read_to_string(&path).unwrap();
    (path, text)
}

struct Bench<'a>(&'a mut Criterion);

impl Visitor for Bench<'_> {
    type Output = ();

    fn visit<const N: usize, S: System<N> + Clone + Send + Sync + 'static>(self, s: &S) {
        let name = s.info().name;
        let (path, text) = description(name);
        let g = dynamics_gen::generate(&path, &text).unwrap();
        let ops = g.stats.function("terms").map_or(0, |f| f.ops_after);
        eprintln!("{name}: terms ops after CSE = {ops}");
        let q1 = Vector::<N>::from_fn(|i, _| 0.3 + 0.1 * i as f64);
        let q1dot = Vector::<N>::from_fn(|i, _| -0.2 + 0.05 * i as f64);
        let mut group = self.0.benchmark_group(format!("terms/{name}"));
        group.bench_function("generated", |b| {
            b.iter(|| {
                s.terms(
                    black_box(&q1),
                    black_box(0.7),
                    black_box(&q1dot),
                    black_box(-0.4),
                )
            })
        });
        let q1v: Vec<f64> = q1.iter().copied().collect();
        let q1dv: Vec<f64> = q1dot.iter().copied().collect();
        group.bench_function("interpreted", |b| {
            b.iter(|| {
                g.model.evaluate(
                    black_box(&q1v),
                    black_box(0.7),
                    black_box(&q1dv),
                    black_box(-0.4),
                )
            })
        });
        group.finish();
    }
}

fn terms(c: &mut Criterion) {
    for name in systems::NAMES {
        systems::visit(name, Bench(c)).unwrap();
    }
}

fn generation(c: &mut Criterion) {
    let mut group = c.benchmark_group("generate");
    group
        .sample_size(10)
        .measurement_time(Duration::from_secs(3));
    for name in systems::NAMES {
        let (path, text) = description(name);
        group.bench_with_input(BenchmarkId::from_parameter(name), &text, |b, text| {
            b.iter(|| dynamics_gen::generate(&path, black_box(text)).unwrap())
        });
    }
    group.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().warm_up_time(Duration::from_millis(500)).measurement_time(Duration::from_secs(2));
    targets = terms, generation
}
criterion_main!(benches);
