//! The real-time controller's `update` per system, on a 2048-count, 1 kHz rig with one
//! sample of delay from hanging at rest (`benches/rig_loop.rs`): criterion's median per
//! call, and, before the groups, 10^6 calls timed one by one (their median, 99.99th
//! percentile and worst, printed), against the baseline of the same process evaluating the
//! model's terms once per call (`update` evaluates them once, plus the law and the basin).

#[path = "rig_loop.rs"]
mod rig_loop;

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use dynamics_api::{System, Visitor};
use std::time::Instant;

const NAMES: [&str; 4] = ["rotary-pendulum", "tiptoebot", "acrobot", "pendubot"];

struct Percentiles;

impl Visitor for Percentiles {
    type Output = Option<(f64, f64, f64, f64)>;
    fn visit<const N: usize, S: System<N> + Clone + Send + Sync + 'static>(
        self,
        s: &S,
    ) -> Self::Output {
        let cfg = rig_loop::config(s)?;
        let mut times = Vec::with_capacity(1_000_000);
        let mut terms_ns = 0.0;
        rig_loop::run(s, &cfg, 1_000_000, |t, c, r| {
            let t0 = Instant::now();
            let cmd = c.update(t, black_box(r));
            times.push(t0.elapsed().as_nanos() as f64);
            cmd
        });
        let x = rig_loop::hanging(&cfg);
        let t0 = Instant::now();
        for _ in 0..100_000 {
            black_box(black_box(&x).terms(s));
        }
        terms_ns += t0.elapsed().as_nanos() as f64 / 1e5;
        times.sort_by(f64::total_cmp);
        let q = |p: f64| times[((times.len() - 1) as f64 * p) as usize];
        Some((q(0.5), q(0.9999), times[times.len() - 1], terms_ns))
    }
}

struct Bench<'a>(&'a mut Criterion, &'a str);

impl Visitor for Bench<'_> {
    type Output = ();
    fn visit<const N: usize, S: System<N> + Clone + Send + Sync + 'static>(self, s: &S) {
        let Some(cfg) = rig_loop::config(s) else {
            return;
        };
        // Readings of one closed-loop run, replayed: the controller is reset before each pass.
        let mut readings = Vec::new();
        rig_loop::run(s, &cfg, 20_000, |t, c, r| {
            readings.push((t, *r));
            c.update(t, r)
        });
        let mut c =
            controller::Controller::new(controller::realtime::Model::Borrowed(s), &cfg, cfg.rig)
                .expect("a controller");
        let mut g = self.0.benchmark_group(format!("update/{}", self.1));
        let mut i = 0;
        g.bench_function("update", |b| {
            b.iter(|| {
                if i == 0 {
                    c.reset(0.0, &readings[0].1);
                }
                let (t, r) = &readings[i];
                i = (i + 1) % readings.len();
                black_box(c.update(*t, r))
            })
        });
        let x = rig_loop::hanging(&cfg);
        g.bench_function("baseline: the terms once", |b| {
            b.iter(|| black_box(black_box(&x).terms(s)))
        });
        g.finish();
    }
}

fn benches(c: &mut Criterion) {
    println!("update over 10^6 calls from hanging at rest (ns): median, 99.99th percentile, worst; the terms alone");
    for name in NAMES {
        if let Some(sys) = (systems::REGISTRY.get)(name) {
            if let Some((med, p, worst, terms)) = sys.visit(Percentiles) {
                println!("  {name:16} {med:8.0} {p:8.0} {worst:10.0}   {terms:6.1}");
            }
        }
    }
    for name in NAMES {
        if let Some(sys) = (systems::REGISTRY.get)(name) {
            sys.visit(Bench(c, name));
        }
    }
}

criterion_group!(realtime, benches);
criterion_main!(realtime);
