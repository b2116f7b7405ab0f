//! The race: for every system, our generated `terms` (crate `systems`) against CasADi's
//! generated C (compiled with `cc -O3`) on the same inputs, in the same run. CasADi runs in
//! two variants: parameters as an input (as ours: they are fields of the system) and the
//! default parameters folded in as constants. Ours runs twice: as generated (`ours`, with
//! `dynamics_api::trig`) and generated with the C library's `sin_cos` (`ours_std`, the code
//! of `dynamics_gen::Trig::Std`, written by the build script), so that the lever is measured
//! in the same process. Also prints the instruction counts after CSE and the generation
//! times of both.

use casadi_race::{Evaluator, Generated, State};
use criterion::measurement::{Measurement, ValueFormatter};
use criterion::{
    black_box, criterion_group, criterion_main, BenchmarkGroup, Criterion, Throughput,
};
use dynamics_api::{System, Vector};
use dynamics_gen::casadi::CasadiModel;
use rand::{rngs::SmallRng, Rng, SeedableRng};
use std::time::{Duration, Instant};

/// Our generated code with the C library's `sin_cos` (see the module documentation).
mod ours_std {
    macro_rules! include_std {
        ($module:ident, $ty:ident, $n:literal, $file:literal) => {
            #[allow(
                dead_code,
                clippy::approx_constant,
                clippy::excessive_precision,
                clippy::too_many_lines,
                clippy::neg_multiply,
                clippy::unnecessary_cast
            )]
            pub mod $module {
                include!(concat!(env!("OUT_DIR"), "/ours_std/", $file, ".rs"));
            }
        };
    }
    casadi_race::for_each_system!(include_std);
}

/// Inputs are cycled from this many random states, the same for both sides.
const STATES: usize = 1024;

fn states<const N: usize>() -> Vec<State<N>> {
    let mut rng = SmallRng::seed_from_u64(7);
    (0..STATES)
        .map(|_| State {
            q1: Vector::<N>::from_fn(|_, _| rng.gen_range(-3.2..3.2)),
            q2: rng.gen_range(-3.2..3.2),
            q1dot: Vector::<N>::from_fn(|_, _| rng.gen_range(-3.0..3.0)),
            q2dot: rng.gen_range(-3.0..3.0),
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

fn race<const N: usize, S: System<N>, T: System<N>, I: Generated<N>, F: Generated<N>>(
    c: &mut Criterion<ThreadCpu>,
    file: &str,
    ours: &S,
    ours_std: &T,
    params: &[f64],
) {
    report(file);
    let xs = states::<N>();
    let mut group = c.benchmark_group(format!("race/{file}"));
    ours_side(&mut group, "ours", ours, &xs);
    ours_side(&mut group, "ours_std", ours_std, &xs);
    casadi_side::<N, I>(&mut group, "casadi_c", params, &xs);
    casadi_side::<N, F>(&mut group, "casadi_c_folded", params, &xs);
    group.finish();
}

/// Our generated `terms`, cycling through `xs`.
fn ours_side<const N: usize, S: System<N>>(
    group: &mut BenchmarkGroup<ThreadCpu>,
    name: &str,
    ours: &S,
    xs: &[State<N>],
) {
    group.bench_function(name, |b| {
        b.iter_custom(|iters| {
            let start = ThreadCpu::now();
            for j in 0..iters as usize {
                let x = black_box(&xs[j % STATES]);
                black_box(&ours.terms(&x.q1, x.q2, &x.q1dot, x.q2dot));
            }
            ThreadCpu::now() - start
        })
    });
}

/// CasADi's generated C as its users call it: one evaluator (work arrays, pointer tables and
/// output buffers allocated once) and one argument table per state, prepared before timing.
fn casadi_side<const N: usize, G: Generated<N>>(
    group: &mut BenchmarkGroup<ThreadCpu>,
    name: &str,
    params: &[f64],
    xs: &[State<N>],
) {
    let mut ev = Evaluator::<G, N>::new(params).unwrap();
    let tables = ev.arg_tables(xs);
    let stride = ev.stride();
    group.bench_function(name, |b| {
        b.iter_custom(|iters| {
            let start = ThreadCpu::now();
            for j in 0..iters as usize {
                let arg = black_box(&tables[(j % STATES) * stride]);
                // SAFETY: `arg` starts a table of `ev` built from `xs`, which outlives the loop.
                unsafe { ev.call(arg) };
                black_box(ev.output());
            }
            ThreadCpu::now() - start
        })
    });
}

fn all(c: &mut Criterion<ThreadCpu>) {
    println!(
        "race: instruction set {} (CasADi's C: cc {}); times are thread CPU time",
        casadi_race::ISA,
        casadi_race::CFLAGS
    );
    macro_rules! one {
        ($module:ident, $ty:ident, $n:literal, $file:literal) => {
            race::<$n, _, _, casadi_race::$module::Input, casadi_race::$module::Folded>(
                c,
                $file,
                &systems::$ty::default(),
                &ours_std::$module::$ty::default(),
                &casadi_race::$module::DEFAULT_PARAMS,
            );
        };
    }
    casadi_race::for_each_system!(one);
}

/// Criterion measurement by this thread's CPU time (`CLOCK_THREAD_CPUTIME_ID`), so that time
/// the scheduler gives to other processes on a loaded machine is not counted.
struct ThreadCpu;

impl ThreadCpu {
    fn now() -> Duration {
        let mut ts = libc::timespec {
            tv_sec: 0,
            tv_nsec: 0,
        };
        // SAFETY: `ts` is a valid out-pointer; the clock id is a constant Linux supports.
        let rc = unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut ts) };
        assert_eq!(rc, 0, "clock_gettime(CLOCK_THREAD_CPUTIME_ID) failed");
        Duration::new(ts.tv_sec as u64, ts.tv_nsec as u32)
    }
}

impl Measurement for ThreadCpu {
    type Intermediate = Duration;
    type Value = Duration;
    fn start(&self) -> Duration {
        ThreadCpu::now()
    }
    fn end(&self, start: Duration) -> Duration {
        ThreadCpu::now() - start
    }
    fn add(&self, a: &Duration, b: &Duration) -> Duration {
        *a + *b
    }
    fn zero(&self) -> Duration {
        Duration::ZERO
    }
    fn to_f64(&self, v: &Duration) -> f64 {
        v.as_nanos() as f64
    }
    fn formatter(&self) -> &dyn ValueFormatter {
        &Nanoseconds
    }
}

/// Formats CPU times in ns, as criterion's wall-time formatter does.
struct Nanoseconds;

impl ValueFormatter for Nanoseconds {
    fn scale_values(&self, _typical: f64, _values: &mut [f64]) -> &'static str {
        "ns"
    }
    fn scale_throughputs(
        &self,
        _typical: f64,
        _throughput: &Throughput,
        _values: &mut [f64],
    ) -> &'static str {
        "ns"
    }
    fn scale_for_machines(&self, _values: &mut [f64]) -> &'static str {
        "ns"
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default()
        .with_measurement(ThreadCpu)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(2));
    targets = all
}
criterion_main!(benches);
