//! The race: for every system, our generated `terms` (crate `systems`) against CasADi's
//! generated C (compiled with `cc -O3`) on the same inputs, in the same run. CasADi runs in
//! two variants: parameters as an input (as ours: they are fields of the system) and the
//! default parameters folded in as constants. Also prints the instruction counts after CSE
//! and the generation times of both.

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use dynamics_api::{System, Terms, Vector};
use dynamics_gen::casadi::CasadiModel;
use rand::{rngs::SmallRng, Rng, SeedableRng};
use std::time::{Duration, Instant};

const STATES: usize = 64;

fn states<const N: usize>() -> Vec<(Vector<N>, f64, Vector<N>, f64)> {
    let mut rng = SmallRng::seed_from_u64(7);
    (0..STATES)
        .map(|_| {
            (
                Vector::<N>::from_fn(|_, _| rng.gen_range(-3.2..3.2)),
                rng.gen_range(-3.2..3.2),
                Vector::<N>::from_fn(|_, _| rng.gen_range(-3.0..3.0)),
                rng.gen_range(-3.0..3.0),
            )
        })
        .collect()
}

/// Median of `runs` measurements of `f`.
fn median(runs: usize, mut f: impl FnMut() -> Duration) -> Duration {
    let mut v: Vec<Duration> = (0..runs).map(|_| f()).collect();
    v.sort();
    v[runs / 2]
}

/// Prints the instruction counts and generation times of one system.
fn report(file: &str) {
    let path = format!(
        "{}/../systems/descriptions/{file}.toml",
        env!("CARGO_MANIFEST_DIR")
    );
    let text = std::fs::read_to_string(&path).unwrap();
    let ours = dynamics_gen::generate(&path, &text).unwrap();
    let ours_ops = ours.stats.function("terms").map(|f| f.ops_after);
    let ours_time = median(3, || {
        let t = dynamics_gen::generate(&path, &text).unwrap().timings;
        t.parse + t.derive + t.emit
    });
    let (mut build, mut function, mut codegen) = (Vec::new(), Vec::new(), Vec::new());
    let mut counts = (0, 0);
    for _ in 0..3 {
        let t0 = Instant::now();
        let desc = dynamics_gen::desc::parse(&path, &text).unwrap();
        let parse = t0.elapsed();
        let m = CasadiModel::new(&desc, "bench").unwrap();
        let t1 = Instant::now();
        let code = m.function.codegen("bench.c").unwrap();
        codegen.push(t1.elapsed());
        black_box(code);
        build.push(parse + m.timings.build);
        function.push(m.timings.function);
        let folded = CasadiModel::with_fixed_params(&desc, "bench", &m.default_params()).unwrap();
        counts = (
            m.function.n_instructions().unwrap(),
            folded.function.n_instructions().unwrap(),
        );
    }
    let med = |mut v: Vec<Duration>| {
        v.sort();
        v[v.len() / 2]
    };
    let (build, function, codegen) = (med(build), med(function), med(codegen));
    println!(
        "race/{file}: instructions after CSE: ours {} (terms, ops_after), CasADi {} (p input) / {} (p folded); \
         generation: ours {:.1} ms (parse {:.1} + derive {:.1} + emit {:.1}), CasADi {:.1} ms (parse+build {:.1} + Function {:.1} + codegen {:.1})",
        ours_ops.map_or("?".to_string(), |n| n.to_string()),
        counts.0,
        counts.1,
        ours_time.as_secs_f64() * 1e3,
        ours.timings.parse.as_secs_f64() * 1e3,
        ours.timings.derive.as_secs_f64() * 1e3,
        ours.timings.emit.as_secs_f64() * 1e3,
        (build + function + codegen).as_secs_f64() * 1e3,
        build.as_secs_f64() * 1e3,
        function.as_secs_f64() * 1e3,
        codegen.as_secs_f64() * 1e3,
    );
}

fn race<const N: usize, S: System<N>>(
    c: &mut Criterion,
    file: &str,
    ours: &S,
    casadi: fn(&Vector<N>, f64, &Vector<N>, f64) -> Terms<N>,
    casadi_folded: fn(&Vector<N>, f64, &Vector<N>, f64) -> Terms<N>,
) {
    report(file);
    let xs = states::<N>();
    let mut group = c.benchmark_group(format!("race/{file}"));
    let mut i = 0;
    group.bench_function("ours", |b| {
        b.iter(|| {
            let (q1, q2, q1dot, q2dot) = &xs[i % STATES];
            i += 1;
            ours.terms(
                black_box(q1),
                black_box(*q2),
                black_box(q1dot),
                black_box(*q2dot),
            )
        })
    });
    for (name, f) in [("casadi_c", casadi), ("casadi_c_folded", casadi_folded)] {
        group.bench_function(name, |b| {
            b.iter(|| {
                let (q1, q2, q1dot, q2dot) = &xs[i % STATES];
                i += 1;
                f(
                    black_box(q1),
                    black_box(*q2),
                    black_box(q1dot),
                    black_box(*q2dot),
                )
            })
        });
    }
    group.finish();
}

fn all(c: &mut Criterion) {
    macro_rules! one {
        ($module:ident, $ty:ident, $n:literal, $file:literal) => {
            race::<$n, _>(
                c,
                $file,
                &systems::$ty::default(),
                casadi_race::$module::terms,
                casadi_race::$module::terms_folded,
            );
        };
    }
    casadi_race::for_each_system!(one);
}

criterion_group! {
    name = benches;
    config = Criterion::default()
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(2));
    targets = all
}
criterion_main!(benches);
