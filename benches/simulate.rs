//! Simulated seconds per wall-clock second of the hybrid simulator (criterion throughput:
//! one element = one simulated millisecond), for the tiptoebot (first 30 s from (37)) and the
//! rotary pendulum (20 s from (47), ideal braking, tau_s at the top). The baseline in the same
//! group evaluates the bare dynamics (terms + accelerations) as many times as the run calls
//! its right-hand side, so the ratio of the two is the cost of the integrator, the law, the
//! event location and the recording on top of the generated dynamics. The run is measured
//! twice: recording every sample and event (what `simulate` writes), and keeping only the
//! summary numbers (`Config::record = false`, what a sweep needs).
//!
//! Every group is measured twice: in wall time, and in the process's CPU time (the groups
//! named `... (CPU time)`), which on a loaded machine leaves out the time spent waiting for
//! a core. Before the groups, each system's three routines are also timed in turn, 15
//! rounds of (recorded, summary only, baseline) in CPU time, and the medians of the
//! per-round ratios are printed: a load that changes during the run then affects the
//! three alike.

#[path = "cpu_time.rs"]
mod cpu_time;

use controller::*;
use cpu_time::CpuTime;
use criterion::measurement::Measurement;
use criterion::{black_box, criterion_group, criterion_main, Criterion, Throughput};
use dynamics_api::{System, Vector};
use nalgebra::DMatrix;

fn setup<const N: usize, S: System<N>>(
    s: &S,
    t_end: f64,
    k: Option<Vec<f64>>,
) -> (State<N>, Config<N>) {
    let d = s.defaults().unwrap();
    let ls = LevelSet::new(Gains::from_defaults(&d).unwrap(), d.energy_target).unwrap();
    let x0 = State::from(
        d.initial_state
            .expect("the description gives an initial state"),
    );
    let law = match k {
        Some(k) => LinearLaw::from_gain(
            s,
            d.upright_q1,
            d.upright_q2,
            DMatrix::from_row_slice(N, 2 * N + 2, &k),
        )
        .unwrap(),
        None => LinearLaw::lqr(
            s,
            d.upright_q1,
            d.upright_q2,
            &DMatrix::identity(2 * N + 2, 2 * N + 2),
            &(DMatrix::identity(N, N) * 2.0),
        )
        .unwrap(),
    };
    let mut cfg = Config::new(SwingLaw::LevelSet(ls), t_end);
    cfg.catch = Some(Catch {
        law,
        rule: SwitchRule::paper(d.upright_q2),
    });
    (x0, cfg)
}

fn bench_system<M: Measurement, const N: usize, S: System<N>>(
    c: &mut Criterion<M>,
    name: &str,
    s: &S,
    t_end: f64,
    k: Option<Vec<f64>>,
    ratios: bool,
) {
    let (x0, cfg) = setup(s, t_end, k);
    let run = simulate(s, &x0, &cfg, None).unwrap();
    let simulated = run.samples.last().unwrap().t;
    eprintln!(
        "{name}: {simulated:.1} s simulated, {} steps, {} rhs evaluations = {:.0} per simulated second, {} events",
        run.steps,
        run.rhs_evals,
        run.rhs_evals as f64 / simulated,
        run.events.len()
    );
    let evals = run.rhs_evals;
    let mut quiet = cfg.clone();
    quiet.record = false;
    let baseline = || {
        let mut acc = 0.0;
        let mut q2 = x0.q2;
        for i in 0..evals {
            q2 += 1e-9 * i as f64;
            let t = s.terms(&x0.q1, q2, &x0.q1dot, x0.q2dot);
            let (q1dd, q2dd) = t.accelerations(&Vector::<N>::zeros());
            acc += q1dd[0] + q2dd;
        }
        black_box(acc)
    };
    // The same evaluations in a dependent chain: each state depends on the last result,
    // as the stages of an integrator do (the baseline above lets calls overlap).
    let chain = || {
        let mut q2 = x0.q2;
        for _ in 0..evals {
            let t = s.terms(&x0.q1, q2, &x0.q1dot, x0.q2dot);
            let (q1dd, q2dd) = t.accelerations(&Vector::<N>::zeros());
            q2 += 1e-12 * (q1dd[0] + q2dd);
        }
        black_box(q2)
    };
    // Dormand-Prince on the bare dynamics, open loop (u = 0) or under the swing law (23a),
    // as many steps of equal length as the run took (the step bound binds at a loose
    // tolerance): the integrator's own cost, then the law's, with no events or recording.
    let opts = dopri::Options {
        rtol: 1e-2,
        atol: 1e-2,
        h_max: simulated / run.steps as f64,
        ..dopri::Options::default()
    };
    let ls = *cfg.swing.level_set();
    let integrate = |with_law: bool| {
        let mut f = |_t: f64, y: &State<N>| {
            let t = y.terms(s);
            let u = if with_law {
                ls.law(&t, y).unwrap_or_else(Vector::<N>::zeros)
            } else {
                Vector::<N>::zeros()
            };
            let (q1dd, q2dd) = t.accelerations(&u);
            Ok(State::new(y.q1dot, y.q2dot, q1dd, q2dd))
        };
        let mut st = dopri::Dopri5::new(0.0, x0, opts, &mut f).unwrap();
        for _ in 0..run.steps {
            black_box(st.step(f64::INFINITY, &mut f).unwrap());
        }
        black_box(st.evals)
    };
    if ratios {
        let cpu = |f: &mut dyn FnMut()| {
            let t0 = cpu_time::CpuTime.start();
            for _ in 0..20 {
                f();
            }
            cpu_time::CpuTime.end(t0) as f64
        };
        // Per round, in this order: recorded, summary only, the baseline, chained,
        // integrator, integrator + law; each over the baseline of the same round.
        let mut ratios = vec![Vec::new(); 5];
        for _ in 0..15 {
            let a = cpu(&mut || {
                black_box(simulate(s, black_box(&x0), &cfg, None).unwrap().steps);
            });
            let b = cpu(&mut || {
                black_box(simulate(s, black_box(&x0), &quiet, None).unwrap().steps);
            });
            let base = cpu(&mut || {
                baseline();
            });
            let c = cpu(&mut || {
                chain();
            });
            let d = cpu(&mut || {
                integrate(false);
            });
            let e = cpu(&mut || {
                integrate(true);
            });
            for (r, t) in ratios.iter_mut().zip([a, b, c, d, e]) {
                r.push(t / base);
            }
        }
        let m: Vec<f64> = ratios
            .iter_mut()
            .map(|v| {
                v.sort_by(f64::total_cmp);
                v[v.len() / 2]
            })
            .collect();
        eprintln!(
            "{name}: overhead over the bare dynamics, median of 15 interleaved rounds (CPU time): {:.2}x recorded, {:.2}x summary only",
            m[0], m[1]
        );
        eprintln!(
            "{name}: over the same baseline: the evaluations chained {:.2}x, Dormand-Prince on the bare dynamics {:.2}x, and with the swing law {:.2}x",
            m[2], m[3], m[4]
        );
    }
    let mut g = c.benchmark_group(name);
    g.sample_size(10);
    g.throughput(Throughput::Elements((simulated * 1000.0) as u64));
    g.bench_function("hybrid simulation (elements = simulated ms)", |b| {
        b.iter(|| simulate(s, black_box(&x0), &cfg, None).unwrap().steps)
    });
    g.bench_function("hybrid simulation, summary only (record = false)", |b| {
        b.iter(|| simulate(s, black_box(&x0), &quiet, None).unwrap().steps)
    });
    g.bench_function("baseline: bare dynamics, same number of evaluations", |b| {
        b.iter(baseline)
    });
    g.finish();
}

fn benches_in<M: Measurement>(c: &mut Criterion<M>, suffix: &str) {
    let ratios = suffix.is_empty();
    bench_system(
        c,
        &format!("tiptoebot{suffix}"),
        &systems::Tiptoebot::default(),
        30.0,
        None,
        ratios,
    );
    bench_system(
        c,
        &format!("rotary{suffix}"),
        &systems::RotaryPendulum::default(),
        20.0,
        Some(vec![-1.4, 20.23, -1.14, 1.98]),
        ratios,
    );
}

fn benches(c: &mut Criterion) {
    benches_in(c, "");
}

fn benches_cpu(c: &mut Criterion<CpuTime>) {
    benches_in(c, " (CPU time)");
}

criterion_group!(simulate_benches, benches);
criterion_group! {
    name = cpu_benches;
    config = Criterion::default().with_measurement(CpuTime);
    targets = benches_cpu
}
criterion_main!(simulate_benches, cpu_benches);
