//! The race: for every system, our generated `terms` (crate `systems`) against CasADi's
//! generated C (compiled with `cc -O3`) on the same inputs, in the same run. CasADi runs in
//! three variants: parameters as an input (as ours: they are fields of the system), the
//! default parameters folded in as constants, and the textbook formulation (a function of
//! `q`, `qd` alone, parameters folded, `h` by `gradient`); the interleaved line names the
//! fastest of the three per system and our ratio to it. Ours runs five times, so that each lever is
//! measured in the same process: as generated (`ours`), its `terms_x4` over the same states four
//! at a time (`ours_x4`, ns per state; CasADi's generated C has no batched entry point), with one
//! `trig::sin_cos` per angle instead of the angles together in SIMD lanes (`ours_each`), with
//! the C library's `sin_cos` in place of `dynamics_api::trig` (`ours_std`), and also with the
//! textbook two divisions for `B` and `A` (`ours_before`, the code before the levers); the
//! build script writes the last three with `dynamics_gen::Options`. `race/sin_cos` times the
//! `sin_cos` variants alone.
//! Also prints the instruction counts after CSE and the generation times of both.

use casadi_race::{Evaluator, Generated, State};
use criterion::measurement::{Measurement, ValueFormatter};
use criterion::{
    black_box, criterion_group, criterion_main, BenchmarkGroup, Criterion, Throughput,
};
use dynamics_api::{System, Terms, Vector};
use dynamics_gen::casadi::CasadiModel;
use rand::{rngs::SmallRng, Rng, SeedableRng};
use std::hint;
use std::time::{Duration, Instant};

/// Our generated code without the levers (see the module documentation).
macro_rules! variant_of_ours {
    ($dir:literal) => {
        macro_rules! include_variant {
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
                    include!(concat!(env!("OUT_DIR"), "/", $dir, "/", $file, ".rs"));
                }
            };
        }
        casadi_race::for_each_system!(include_variant);
    };
}
mod ours_each {
    variant_of_ours!("ours_each");
}
mod ours_std {
    variant_of_ours!("ours_std");
}
mod ours_before {
    variant_of_ours!("ours_before");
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

/// Prints the instruction counts and generation times of one system.
fn report(file: &str) {
    let path = format!(
        "{}/../systems/descriptions/{file}.toml",
        env!("CARGO_MANIFEST_DIR")
    );
    let text = std::fs::read_to_string(&path).unwrap();
    let ours = dynamics_gen::generate(&path, &text).unwrap();
    let ours_ops = ours.stats.function("terms").map(|f| f.ops_after);
    // The stages of the run whose total is the median, so that they add up to it.
    let mut runs: Vec<_> = (0..3)
        .map(|_| dynamics_gen::generate(&path, &text).unwrap().timings)
        .collect();
    runs.sort_by_key(|t| t.parse + t.derive + t.emit);
    let stages = runs.swap_remove(1);
    let ours_time = stages.parse + stages.derive + stages.emit;
    let (mut build, mut function, mut codegen) = (Vec::new(), Vec::new(), Vec::new());
    let mut counts = (0, 0, 0);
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
        let textbook = CasadiModel::textbook(&desc, "bench", &m.default_params()).unwrap();
        counts = (
            m.function.n_instructions().unwrap(),
            folded.function.n_instructions().unwrap(),
            textbook.function.n_instructions().unwrap(),
        );
    }
    let med = |mut v: Vec<Duration>| {
        v.sort();
        v[v.len() / 2]
    };
    let (build, function, codegen) = (med(build), med(function), med(codegen));
    println!(
        "race/{file}: instructions after CSE: ours {} (terms, ops_after), CasADi {} (p input) / {} (p folded) / {} (textbook); \
         generation: ours {:.1} ms (parse {:.1} + derive {:.1} + emit {:.1}), CasADi {:.1} ms (parse+build {:.1} + Function {:.1} + codegen {:.1})",
        ours_ops.map_or("?".to_string(), |n| n.to_string()),
        counts.0,
        counts.1,
        counts.2,
        ours_time.as_secs_f64() * 1e3,
        stages.parse.as_secs_f64() * 1e3,
        stages.derive.as_secs_f64() * 1e3,
        stages.emit.as_secs_f64() * 1e3,
        (build + function + codegen).as_secs_f64() * 1e3,
        build.as_secs_f64() * 1e3,
        function.as_secs_f64() * 1e3,
        codegen.as_secs_f64() * 1e3,
    );
}

/// Our generated variants (see the module documentation).
struct Ours<'a, S, E, T, U> {
    ours: &'a S,
    ours_each: &'a E,
    ours_std: &'a T,
    ours_before: &'a U,
}

fn race<const N: usize, S, E, T, U, I: Generated<N>, F: Generated<N>, X: Generated<N>>(
    c: &mut Criterion<ThreadCpu>,
    file: &str,
    ours: Ours<S, E, T, U>,
    params: &[f64],
) where
    S: System<N>,
    E: System<N>,
    T: System<N>,
    U: System<N>,
{
    report(file);
    let xs = states::<N>();
    interleaved::<N, S, E, T, U, I, F, X>(file, &ours, params, &xs);
    let mut group = c.benchmark_group(format!("race/{file}"));
    ours_side(&mut group, "ours", ours.ours, &xs);
    ours_x4_side(&mut group, ours.ours, &xs);
    ours_side(&mut group, "ours_each", ours.ours_each, &xs);
    ours_side(&mut group, "ours_std", ours.ours_std, &xs);
    ours_side(&mut group, "ours_before", ours.ours_before, &xs);
    casadi_side::<N, I>(&mut group, "casadi_c", params, &xs);
    casadi_side::<N, F>(&mut group, "casadi_c_folded", params, &xs);
    casadi_side::<N, X>(&mut group, "casadi_c_textbook", params, &xs);
    group.finish();
}

/// Rounds of the interleaved measurement: at least this many, and at least
/// [`INTERLEAVED_CPU`] of CPU time per system, so that a slow change of the machine's load
/// (seconds) is spread over the rounds rather than caught by some of them.
const ROUNDS: usize = 301;
const INTERLEAVED_CPU: Duration = Duration::from_secs(3);

/// One pass of `terms` over `xs`, in thread CPU time.
fn ours_pass<const N: usize, S: System<N>>(
    terms: fn(&S, &Vector<N>, f64, &Vector<N>, f64) -> Terms<N>,
    ours: &S,
    xs: &[State<N>],
) -> Duration {
    let start = ThreadCpu::now();
    for x in xs {
        let x = hint::black_box(x);
        hint::black_box(terms(ours, &x.q1, x.q2, &x.q1dot, x.q2dot));
    }
    ThreadCpu::now() - start
}

/// `terms_x4` as called through a function pointer.
type TermsX4<S, const N: usize> =
    fn(&S, &[Vector<N>; 4], &[f64; 4], &[Vector<N>; 4], &[f64; 4]) -> [Terms<N>; 4];

/// The states of `xs` four at a time, as `terms_x4` takes them.
struct Quads<const N: usize> {
    q1: Vec<[Vector<N>; 4]>,
    q2: Vec<[f64; 4]>,
    q1dot: Vec<[Vector<N>; 4]>,
    q2dot: Vec<[f64; 4]>,
}

fn quads<const N: usize>(xs: &[State<N>]) -> Quads<N> {
    let c = xs.chunks_exact(4);
    Quads {
        q1: c
            .clone()
            .map(|c| core::array::from_fn(|l| c[l].q1))
            .collect(),
        q2: c
            .clone()
            .map(|c| core::array::from_fn(|l| c[l].q2))
            .collect(),
        q1dot: c
            .clone()
            .map(|c| core::array::from_fn(|l| c[l].q1dot))
            .collect(),
        q2dot: c.map(|c| core::array::from_fn(|l| c[l].q2dot)).collect(),
    }
}

/// One pass of `terms_x4` over the states, four per call, in thread CPU time.
fn ours_x4_pass<const N: usize, S: System<N>>(
    terms: TermsX4<S, N>,
    ours: &S,
    x: &Quads<N>,
) -> Duration {
    let start = ThreadCpu::now();
    for j in 0..x.q2.len() {
        let (q1, q2) = hint::black_box((&x.q1[j], &x.q2[j]));
        let (q1dot, q2dot) = hint::black_box((&x.q1dot[j], &x.q2dot[j]));
        hint::black_box(terms(ours, q1, q2, q1dot, q2dot));
    }
    ThreadCpu::now() - start
}

/// One pass of CasADi's C over its argument tables, in thread CPU time.
fn casadi_pass<const N: usize, G: Generated<N>>(
    ev: &mut Evaluator<G, N>,
    tables: &[*const f64],
) -> Duration {
    let stride = ev.stride();
    let start = ThreadCpu::now();
    for j in 0..STATES {
        let arg = hint::black_box(&tables[j * stride]);
        // SAFETY: `arg` starts a table of `ev` built from the states, which outlive the loop.
        unsafe { ev.call(arg) };
        hint::black_box(ev.output());
    }
    ThreadCpu::now() - start
}

/// The eight sides in turns: each round times one pass over the 1,024 states per side (the
/// side that goes first rotates), so that a change in the machine's load between rounds
/// falls on all sides alike. Prints the median ns per call (per state for `ours_x4`) of each
/// side over the rounds and the median over rounds of each round's ratio (a paired
/// estimate), and which CasADi variant was fastest (lowest median) with our ratio to it.
fn interleaved<const N: usize, S, E, T, U, I, F, X>(
    file: &str,
    ours: &Ours<S, E, T, U>,
    params: &[f64],
    xs: &[State<N>],
) where
    S: System<N>,
    E: System<N>,
    T: System<N>,
    U: System<N>,
    I: Generated<N>,
    F: Generated<N>,
    X: Generated<N>,
{
    let t0: fn(&S, &Vector<N>, f64, &Vector<N>, f64) -> Terms<N> = S::terms;
    let t1: fn(&T, &Vector<N>, f64, &Vector<N>, f64) -> Terms<N> = T::terms;
    let t2: fn(&U, &Vector<N>, f64, &Vector<N>, f64) -> Terms<N> = U::terms;
    let te: fn(&E, &Vector<N>, f64, &Vector<N>, f64) -> Terms<N> = E::terms;
    let t4: TermsX4<S, N> = S::terms_x4;
    let (t0, t1, t2, te, t4) = (
        hint::black_box(t0),
        hint::black_box(t1),
        hint::black_box(t2),
        hint::black_box(te),
        hint::black_box(t4),
    );
    let qs = quads(xs);
    let mut ev_i = Evaluator::<I, N>::new(params).unwrap();
    let tables_i = ev_i.arg_tables(xs);
    let mut ev_f = Evaluator::<F, N>::new(params).unwrap();
    let tables_f = ev_f.arg_tables(xs);
    let mut ev_x = Evaluator::<X, N>::new(params).unwrap();
    let tables_x = ev_x.arg_tables(xs);
    const NAMES: [&str; SIDES] = [
        "ours",
        "ours_std",
        "ours_before",
        "casadi_c",
        "casadi_c_folded",
        "casadi_c_textbook",
        "ours_each",
        "ours_x4",
    ];
    const SIDES: usize = 8;
    let mut ns = (0..SIDES)
        .map(|_| Vec::with_capacity(ROUNDS))
        .collect::<Vec<_>>();
    let start = ThreadCpu::now();
    let mut round = 0;
    while round <= ROUNDS || ThreadCpu::now() - start < INTERLEAVED_CPU {
        for k in 0..SIDES {
            let side = (k + round) % SIDES;
            let t = match side {
                0 => ours_pass(t0, ours.ours, xs),
                1 => ours_pass(t1, ours.ours_std, xs),
                2 => ours_pass(t2, ours.ours_before, xs),
                3 => casadi_pass(&mut ev_i, &tables_i),
                4 => casadi_pass(&mut ev_f, &tables_f),
                5 => casadi_pass(&mut ev_x, &tables_x),
                6 => ours_pass(te, ours.ours_each, xs),
                _ => ours_x4_pass(t4, ours.ours, &qs),
            };
            // The first round warms up.
            if round > 0 {
                ns[side].push(t.as_secs_f64() * 1e9 / STATES as f64);
            }
        }
        round += 1;
    }
    let med = |v: &[f64]| {
        let mut v = v.to_vec();
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    let ratio = |a: usize, b: usize| {
        let r: Vec<f64> = ns[a].iter().zip(&ns[b]).map(|(x, y)| x / y).collect();
        med(&r)
    };
    let times: Vec<String> = (0..SIDES)
        .map(|k| format!("{} {:.1}", NAMES[k], med(&ns[k])))
        .collect();
    let fastest = (3..6)
        .min_by(|&a, &b| med(&ns[a]).total_cmp(&med(&ns[b])))
        .unwrap();
    println!(
        "interleaved/{file}: ns per call: {}; fastest CasADi: {} ({:.1} ns), ours/fastest {:.3}, \
         ours_before/fastest {:.3}, ours_each/fastest {:.3}, ours_x4/fastest {:.3}; ratios: ours/ours_each {:.3}, \
         ours_x4/ours {:.3}, ours/casadi_c {:.3}, ours/casadi_c_folded {:.3}, ours/casadi_c_textbook {:.3}, \
         ours_before/casadi_c {:.3}, ours_before/casadi_c_folded {:.3}, ours/ours_std {:.3}, ours_std/ours_before {:.3} \
         ({} rounds of {STATES} states)",
        times.join(", "),
        NAMES[fastest],
        med(&ns[fastest]),
        ratio(0, fastest),
        ratio(2, fastest),
        ratio(6, fastest),
        ratio(7, fastest),
        ratio(0, 6),
        ratio(7, 0),
        ratio(0, 3),
        ratio(0, 4),
        ratio(0, 5),
        ratio(2, 3),
        ratio(2, 4),
        ratio(0, 1),
        ratio(1, 2),
        ns[0].len(),
    );
}

/// Our generated `terms`, cycling through `xs`.
fn ours_side<const N: usize, S: System<N>>(
    group: &mut BenchmarkGroup<ThreadCpu>,
    name: &str,
    ours: &S,
    xs: &[State<N>],
) {
    // Called through an opaque function pointer: a real call for every variant, as
    // CasADi's is (the bench's own copies would otherwise be inlined into the loop, and
    // criterion's `black_box` of a reference would let their work be dropped).
    let terms: fn(&S, &Vector<N>, f64, &Vector<N>, f64) -> Terms<N> = S::terms;
    let terms = hint::black_box(terms);
    group.bench_function(name, |b| {
        b.iter_custom(|iters| {
            let start = ThreadCpu::now();
            for j in 0..iters as usize {
                let x = hint::black_box(&xs[j % STATES]);
                hint::black_box(terms(ours, &x.q1, x.q2, &x.q1dot, x.q2dot));
            }
            ThreadCpu::now() - start
        })
    });
}

/// Our `terms_x4`, four states per iteration, cycling through `xs`.
fn ours_x4_side<const N: usize, S: System<N>>(
    group: &mut BenchmarkGroup<ThreadCpu>,
    ours: &S,
    xs: &[State<N>],
) {
    let terms: TermsX4<S, N> = S::terms_x4;
    let terms = hint::black_box(terms);
    let x = quads(xs);
    let n = x.q2.len();
    group.bench_function("ours_x4 (4 states per iteration)", |b| {
        b.iter_custom(|iters| {
            let start = ThreadCpu::now();
            for j in 0..iters as usize {
                let j = hint::black_box(j % n);
                hint::black_box(terms(ours, &x.q1[j], &x.q2[j], &x.q1dot[j], &x.q2dot[j]));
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
            race::<
                $n,
                _,
                _,
                _,
                _,
                casadi_race::$module::Input,
                casadi_race::$module::Folded,
                casadi_race::$module::Textbook,
            >(
                c,
                $file,
                Ours {
                    ours: &systems::$ty::default(),
                    ours_each: &ours_each::$module::$ty::default(),
                    ours_std: &ours_std::$module::$ty::default(),
                    ours_before: &ours_before::$module::$ty::default(),
                },
                &casadi_race::$module::DEFAULT_PARAMS,
            );
        };
    }
    casadi_race::for_each_system!(one);
    sin_cos(c);
}

/// The two `sin_cos` alone, on the angles the race's states hold.
fn sin_cos(c: &mut Criterion<ThreadCpu>) {
    let mut rng = SmallRng::seed_from_u64(7);
    let xs: Vec<f64> = (0..STATES).map(|_| rng.gen_range(-3.2..3.2)).collect();
    let pass = |f: fn(f64) -> (f64, f64)| {
        let f = hint::black_box(f);
        let start = ThreadCpu::now();
        for &x in &xs {
            hint::black_box(f(hint::black_box(x)));
        }
        (ThreadCpu::now() - start).as_secs_f64() * 1e9 / STATES as f64
    };
    /// `sin_cos_n` as called through a function pointer.
    type SinCosN<const K: usize> = fn([f64; K]) -> ([f64; K], [f64; K]);
    /// The angles `K` at a time through `sin_cos_n`, in ns per angle.
    fn lanes_pass<const K: usize>(xs: &[f64]) -> f64 {
        let f: SinCosN<K> = dynamics_api::trig::sin_cos_n::<K>;
        let f = hint::black_box(f);
        let start = ThreadCpu::now();
        for c in xs.chunks_exact(K) {
            hint::black_box(f(hint::black_box(c.try_into().unwrap())));
        }
        (ThreadCpu::now() - start).as_secs_f64() * 1e9 / xs.len() as f64
    }
    // Through a function pointer each, as `terms` is called; interleaved as in `interleaved`.
    let mut t: [Vec<f64>; 4] = Default::default();
    let start = ThreadCpu::now();
    while t[0].len() < ROUNDS || ThreadCpu::now() - start < INTERLEAVED_CPU {
        t[0].push(pass(dynamics_api::trig::sin_cos));
        t[1].push(pass(f64::sin_cos));
        t[2].push(lanes_pass::<2>(&xs));
        t[3].push(lanes_pass::<4>(&xs));
    }
    let [ours, libm, two, four] = t.map(|mut v| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    });
    println!(
        "interleaved/sin_cos: ns per angle (through a function pointer): dynamics_api::trig {ours:.1}, \
         f64::sin_cos {libm:.1}, trig::sin_cos_n of 2 angles {two:.1}, of 4 angles {four:.1}"
    );
    let mut group = c.benchmark_group("race/sin_cos");
    sin_cos_side(
        &mut group,
        "dynamics_api_trig",
        &xs,
        dynamics_api::trig::sin_cos,
    );
    sin_cos_side(&mut group, "f64_sin_cos", &xs, f64::sin_cos);
    group.finish();
}

fn sin_cos_side(
    group: &mut BenchmarkGroup<ThreadCpu>,
    name: &str,
    xs: &[f64],
    f: impl Fn(f64) -> (f64, f64),
) {
    group.bench_function(name, |b| {
        b.iter_custom(|iters| {
            let start = ThreadCpu::now();
            for j in 0..iters as usize {
                hint::black_box(f(hint::black_box(xs[j % STATES])));
            }
            ThreadCpu::now() - start
        })
    });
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
