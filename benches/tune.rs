//! Tuner evaluations per second (criterion throughput: one element = one candidate
//! evaluation: condition (i) certified by bisection, (ii) by root finding three times, (iii)
//! at every start, then the summary-only runs from every start). The baseline in the same
//! group is the runs alone (the same starts, `record = false`), so the ratio is what the
//! certification adds. Candidates: the paper's gains, with (iii) relaxed on the tiptoebot
//! (where it cannot hold from (37)) so that every stage runs.

use controller::switch::default_catch;
use controller::tune::{starts, Problem, Task};
use controller::*;
use criterion::{black_box, criterion_group, criterion_main, Criterion, Throughput};
use dynamics_api::System;

fn bench_system<const N: usize, S: System<N> + Sync>(
    c: &mut Criterion,
    name: &str,
    s: &S,
    limit: f64,
    margin_iii: f64,
) {
    let d = s.defaults().unwrap();
    let gains = Gains::from_defaults(&d).unwrap();
    let x0 = State::from(
        d.initial_state
            .expect("the description gives an initial state"),
    );
    let rule = SwitchRule::for_system(
        s,
        d.upright_q1,
        d.upright_q2,
        d.energy_target,
        &Tolerances::default(),
    )
    .unwrap();
    let (_, law) = default_catch(s, &rule, Some(limit)).unwrap();
    let task = Task {
        e_des: d.energy_target,
        catch: Catch {
            law,
            rule: rule.clone(),
        },
        starts: starts(&x0, 8, 0.01, 1),
        torque_limit: Some(limit),
        horizon: 15.0,
        hold: 2.0,
        margin: 0.05,
        margin_iii,
        quantile: 0.9,
        dissipation: true,
        damped_law: None,
    };
    let p = Problem::new(s, task, gains.ke).unwrap();
    let ev = p.evaluate(&gains);
    assert!(ev.feasible, "{name}: {ev:?}");
    let ls = LevelSet::new(gains, d.energy_target).unwrap();
    let mut g = c.benchmark_group(format!("tune {name}"));
    g.sample_size(10);
    g.throughput(Throughput::Elements(1));
    g.bench_function("candidate evaluation (elements = evaluations)", |b| {
        b.iter(|| p.evaluate(black_box(&gains)).objective)
    });
    g.bench_function("baseline: the runs from every start alone", |b| {
        b.iter(|| {
            p.task()
                .starts
                .iter()
                .map(|x| p.run(&ls, black_box(x)).brakings)
                .sum::<usize>()
        })
    });
    g.finish();
}

fn benches(c: &mut Criterion) {
    bench_system(c, "tiptoebot", &systems::Tiptoebot::default(), 11.0, -20.0);
    bench_system(c, "rotary", &systems::RotaryPendulum::default(), 0.3, 0.001);
}

criterion_group!(tune_benches, benches);
criterion_main!(tune_benches);
