//! Sweep throughput: tiptoebot runs of 20 s from starts around (37) (the knee and hip angles
//! varied), on 1 and on 2 threads, in one process (criterion throughput: one element = one
//! run). The ratio of the two is the 1 -> 2 thread speed-up.
//!
//! Measured twice: in wall time, and in the process's CPU time (group `... (CPU time)`: runs
//! per CPU-second of all threads; on 1 thread, the single-thread rate without the time spent
//! waiting for a core on a loaded machine).

#[path = "../../benches/cpu_time.rs"]
mod cpu_time;

use controller::*;
use cpu_time::CpuTime;
use criterion::measurement::Measurement;
use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use dynamics_api::System;
use nalgebra::DMatrix;
use sweep::spec::{self, Design};
use sweep::Plan;
use systems::Tiptoebot;

fn plan() -> Plan<2> {
    let s = Tiptoebot::default();
    let d = s.defaults().unwrap();
    let ls = LevelSet::new(Gains::from_defaults(&d).unwrap(), d.energy_target).unwrap();
    let law = LinearLaw::lqr(
        &s,
        d.upright_q1,
        d.upright_q2,
        &DMatrix::identity(6, 6),
        &(DMatrix::identity(2, 2) * 2.0),
    )
    .unwrap();
    let rule = SwitchRule::paper(d.upright_q2);
    let mut cfg = Config::new(SwingLaw::LevelSet(ls), 20.0);
    cfg.catch = Some(Catch {
        law,
        rule: rule.clone(),
    });
    let names: Vec<String> = spec::state_names(s.info());
    let over = format!("{}=2.6:3.1 {}=2.6:3.1", names[0], names[1]);
    let axes = spec::parse_axes(s.info(), &over, true).unwrap();
    Plan {
        starts: spec::points(&axes, Design::LatinHypercube { n: 64 }, 1),
        axes,
        laws: vec![("level-set".into(), SwingLaw::LevelSet(ls))],
        x0: State::from(
            d.initial_state
                .expect("the description gives an initial state"),
        ),
        cfg,
        rule: Some(rule),
        mismatch: vec![],
        noise: None,
        seed: 1,
    }
}

fn bench_in<M: Measurement>(c: &mut Criterion<M>, suffix: &str) {
    let p = plan();
    let s = Tiptoebot::default();
    let mut g = c.benchmark_group(format!("sweep tiptoebot 20 s{suffix}"));
    g.sample_size(10);
    g.throughput(Throughput::Elements(p.total() as u64));
    for threads in [1, 2] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        g.bench_function(format!("{threads} thread(s), elements = runs"), |b| {
            b.iter(|| {
                pool.install(|| {
                    use rayon::prelude::*;
                    (0..p.total())
                        .into_par_iter()
                        .map(|i| sweep::run_one(&p, &s, i).len())
                        .sum::<usize>()
                })
            })
        });
    }
    g.finish();
}

fn bench(c: &mut Criterion) {
    bench_in(c, "");
}

fn bench_cpu(c: &mut Criterion<CpuTime>) {
    bench_in(c, " (CPU time)");
}

criterion_group!(benches, bench);
criterion_group! {
    name = cpu_benches;
    config = Criterion::default().with_measurement(CpuTime);
    targets = bench_cpu
}
criterion_main!(benches, cpu_benches);
