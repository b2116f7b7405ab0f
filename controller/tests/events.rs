//! Event handling of the hybrid simulator: step boundaries, resets, the re-trigger guard,
//! the Zeno guard.

mod common;
use common::{Fixture, Rotor};
use controller::*;
use dynamics_api::{System, Vector};
use std::f64::consts::PI;

fn rotor_run(x0: State<1>, cfg_edit: impl Fn(&mut Config<1>)) -> Result<Run<1>, Error> {
    let s = Fixture(Rotor { c: 0.0 });
    let ls = common::level_set(&s);
    // Fantoni-Lozano with q1 at rest: u = 0 exactly, so q2 moves at constant speed.
    let fl = FantoniLozano::new(ls, &[1.0]).unwrap();
    let mut cfg = Config::new(SwingLaw::FantoniLozano(fl), 1.5);
    cfg_edit(&mut cfg);
    simulate(&s, &x0, &cfg, None)
}

#[test]
fn reset_exactly_at_a_step_boundary_fires_once() {
    // q2 = 0.5 + w t with w = pi/2 - 0.5 reaches pi/2 at t = 1, a sample instant at 10 Hz,
    // so the crossing falls on the end of a step.
    let w = PI / 2.0 - 0.5;
    let x0 = State::new(Vector::zeros(), 0.5, Vector::zeros(), w);
    let run = rotor_run(x0, |c| c.rate = Some(10.0)).unwrap();
    let resets: Vec<_> = run
        .events
        .iter()
        .filter(|e| e.kind == EventKind::ResetDown)
        .collect();
    assert_eq!(resets.len(), 1, "{:?}", run.events);
    assert!((resets[0].t - 1.0).abs() < 1e-12, "t = {}", resets[0].t);
    assert!((resets[0].after.q2 - (resets[0].before.q2 - 2.0 * PI)).abs() < 1e-15);
    assert!(
        run.samples.iter().any(|s| s.t == 1.0),
        "t = 1 is a step boundary"
    );
    // After the reset the state stays in [-3pi/2, pi/2].
    let last = run.samples.last().unwrap();
    assert!((last.x.q2 - (0.5 + w * 1.5 - 2.0 * PI)).abs() < 1e-9);
}

#[test]
fn resets_in_both_directions_keep_q2_in_the_interval() {
    for (q2dot, kind) in [(3.0, EventKind::ResetDown), (-3.0, EventKind::ResetUp)] {
        let x0 = State::new(Vector::zeros(), -1.0, Vector::zeros(), q2dot);
        let run = rotor_run(x0, |c| c.t_end = 10.0).unwrap();
        let n = run.events.iter().filter(|e| e.kind == kind).count();
        // 30 rad of travel is 4 or 5 full turns.
        assert!((4..=5).contains(&n), "{n} resets");
        assert!(run
            .samples
            .iter()
            .all(|s| s.x.q2 >= -1.5 * PI - 1e-9 && s.x.q2 <= 0.5 * PI + 1e-9));
    }
}

fn thrown_run(samples: usize) -> Run<1> {
    // q2 thrown upwards against a constant pull: q2 = v t - t^2/2 peaks 0.02 rad above pi/2,
    // so q2 - pi/2 is positive only on a 0.4 s window around t = 1.78 s.
    let s = Fixture(common::Thrown);
    let fl = FantoniLozano::new(common::level_set(&s), &[1.0]).unwrap();
    let mut cfg = Config::new(SwingLaw::FantoniLozano(fl), 3.0);
    cfg.solver.h_max = 10.0;
    cfg.samples_per_step = samples;
    let v = (2.0 * (PI / 2.0 + 0.02)).sqrt();
    let x0 = State::new(Vector::zeros(), 0.0, Vector::zeros(), v);
    simulate(&s, &x0, &cfg, None).unwrap()
}

#[test]
fn two_crossings_within_one_step_are_not_missed() {
    // The motion is quadratic, so DOPRI5 is exact and its steps grow to span the window:
    // both ends of the step are below pi/2. Checking the ends only misses the excursion...
    let ends_only = thrown_run(1);
    assert!(ends_only.events.is_empty(), "{:?}", ends_only.events);
    let long_step = ends_only
        .samples
        .windows(2)
        .any(|w| w[0].t < 1.58 && w[1].t > 1.98);
    assert!(long_step, "a single step spans both crossings");
    // ...sampling the interpolant inside the step finds the crossing up at t = v - 0.2 (reset
    // to -3pi/2) and then the one down at t = v + 0.2 (reset back to pi/2).
    let run = thrown_run(8);
    let kinds: Vec<EventKind> = run.events.iter().map(|e| e.kind).collect();
    assert_eq!(kinds, [EventKind::ResetDown, EventKind::ResetUp]);
    let v = (2.0 * (PI / 2.0 + 0.02)).sqrt();
    assert!(
        (run.events[0].t - (v - 0.2)).abs() < 1e-9,
        "t = {}",
        run.events[0].t
    );
    assert!(
        (run.events[1].t - (v + 0.2)).abs() < 1e-9,
        "t = {}",
        run.events[1].t
    );
}

#[test]
fn braking_does_not_retrigger_right_after_itself() {
    // Rotary fixture: after every ideal braking q1dot = 0 makes the braking function exactly
    // zero; a second braking at the same instant would be a re-trigger.
    let s = common::rotary();
    let ls = common::level_set(&s);
    let cfg = Config::new(SwingLaw::LevelSet(ls), 20.0);
    let run = simulate(&s, &common::x0(&s), &cfg, None).unwrap();
    let b: Vec<f64> = run
        .events
        .iter()
        .filter(|e| e.kind == EventKind::Braking)
        .map(|e| e.t)
        .collect();
    assert!(b.len() > 3);
    for w in b.windows(2) {
        assert!(w[1] - w[0] > 1e-6, "brakings at {} and {}", w[0], w[1]);
    }
}

#[test]
fn zeno_guard_stops_with_time_and_state() {
    // The rotary swing-up brakes about every half swing; a cap of 3 jumps per 10 s is
    // exceeded, and the error names the time and the state.
    let s = common::rotary();
    let ls = common::level_set(&s);
    let mut cfg = Config::new(SwingLaw::LevelSet(ls), 20.0);
    cfg.zeno_max_jumps = 3;
    cfg.zeno_window = 10.0;
    match simulate(&s, &common::x0(&s), &cfg, None) {
        Err(e @ Error::Zeno { .. }) => {
            let msg = e.to_string();
            assert!(msg.contains("t = ") && msg.contains("state ["), "{msg}");
        }
        other => panic!("expected a Zeno error, got {other:?}"),
    }
}

#[test]
fn sampled_data_and_saturation_are_respected() {
    let s = common::rotary();
    let ls = common::level_set(&s);
    let mut cfg = Config::new(SwingLaw::LevelSet(ls), 10.0);
    cfg.rate = Some(1000.0);
    cfg.torque_limit = Some(0.2);
    let run = simulate(&s, &common::x0(&s), &cfg, None).unwrap();
    assert!(run.samples.iter().all(|s| s.u.amax() <= 0.2 + 1e-15));
    // Zero-order hold: the input recorded at t_k (the left limit) is the law evaluated at
    // the state of t_(k-1), saturated.
    let inst: Vec<&Sample<1>> = run
        .samples
        .iter()
        .filter(|s| s.t > 5.0 && s.t < 6.0 && s.mode == Mode::Swing)
        .collect();
    let mut checked = 0;
    for p in inst.windows(2) {
        let gap = (p[1].t - p[0].t) * 1000.0;
        let at_instant = ((p[0].t * 1000.0) - (p[0].t * 1000.0).round()).abs() < 1e-6;
        if at_instant
            && (gap - 1.0).abs() < 1e-6
            && run.events.iter().all(|e| (e.t - p[0].t).abs() > 1e-9)
        {
            let t = p[0].x.terms(&s);
            let u = ls.law(&t, &p[0].x).unwrap().map(|v| v.clamp(-0.2, 0.2));
            assert!(
                (u - p[1].u).amax() < 1e-12,
                "t = {}: {} vs {}",
                p[1].t,
                u,
                p[1].u
            );
            checked += 1;
        }
    }
    assert!(checked > 100, "{checked}");
    // Brakings happen at sample instants only.
    for e in run.events.iter().filter(|e| e.kind == EventKind::Braking) {
        let k = e.t * 1000.0;
        assert!((k - k.round()).abs() < 1e-6, "braking at {}", e.t);
    }
}

#[test]
fn sampled_input_is_held_across_a_reset() {
    // Reset at t = (pi/2 - 1)/3 = 0.19 s, between the 10 Hz sample instants 0.1 and 0.2.
    let x0 = State::new(Vector::<1>::new(0.5), 1.0, Vector::zeros(), 3.0);
    let run = rotor_run(x0, |c| c.rate = Some(10.0)).unwrap();
    let r = run
        .events
        .iter()
        .find(|e| e.kind == EventKind::ResetDown)
        .unwrap();
    assert!((r.t - (PI / 2.0 - 1.0) / 3.0).abs() < 1e-12);
    let held: Vec<f64> = run
        .samples
        .iter()
        .filter(|s| s.t > 0.1 + 1e-12 && s.t <= 0.2)
        .map(|s| s.u[0])
        .collect();
    assert!(held.len() >= 3 && held[0] != 0.0);
    assert!(held.iter().all(|u| *u == held[0]), "{held:?}");
}

#[test]
fn cheap_event_location_agrees_with_sampling_the_exact_functions() {
    // A plant that is a copy of the model takes the path that samples the exact event
    // functions at every point (the mismatch path); the same system twice takes the cheap
    // forms on the dense output, polished on the exact functions. Same events, same times.
    let s = common::rotary();
    let copy = s;
    let ls = common::level_set(&s);
    let d = s.defaults().unwrap();
    let k = nalgebra::DMatrix::from_row_slice(1, 4, &[-1.4, 20.23, -1.14, 1.98]);
    let law = LinearLaw::from_gain(&s, d.upright_q1, d.upright_q2, k).unwrap();
    let mut cfg = Config::new(SwingLaw::LevelSet(ls), 30.0);
    cfg.catch = Some(Catch {
        law,
        rule: SwitchRule::paper(d.upright_q2),
    });
    for brake in [Brake::Ideal, Brake::high_gain()] {
        cfg.brake = brake;
        let fast = simulate(&s, &common::x0(&s), &cfg, None).unwrap();
        let exact = simulate_plant(&copy, &s, &common::x0(&s), &cfg, None).unwrap();
        assert_eq!(fast.events.len(), exact.events.len(), "{brake:?}");
        assert!(fast.events.len() > 10);
        for (a, b) in fast.events.iter().zip(&exact.events) {
            assert_eq!(a.kind, b.kind);
            assert!(
                (a.t - b.t).abs() < 1e-9,
                "{:?} at {} vs {}",
                a.kind,
                a.t,
                b.t
            );
        }
        // The ideal brake reaches the paper's switch; the high-gain one stalls in its release
        // band short of it (docs/results/paper.md).
        assert_eq!(fast.t_switch.is_some(), brake == Brake::Ideal);
    }
}

#[test]
fn a_late_brake_acts_its_delay_after_the_decision() {
    // From (47) the braking condition holds at t = 0; with a delay the jump comes later.
    let s = common::rotary();
    let ls = common::level_set(&s);
    let mut cfg = Config::new(SwingLaw::LevelSet(ls), 3.0);
    let first = |cfg: &Config<1>| {
        let run = simulate(&s, &common::x0(&s), cfg, None).unwrap();
        let e = *run.events.first().unwrap();
        (e, run)
    };
    let (e0, _) = first(&cfg);
    assert_eq!((e0.kind, e0.t), (EventKind::Braking, 0.0));
    cfg.brake_delay = 0.02;
    let (e1, run) = first(&cfg);
    assert_eq!(e1.kind, EventKind::Braking);
    assert!((e1.t - 0.02).abs() < 1e-12, "t = {}", e1.t);
    // The motor law stayed on meanwhile: q1dot moved away from its initial value.
    assert!(e1.before.q1dot[0] != common::x0(&s).q1dot[0]);
    assert_eq!(e1.after.q1dot[0], 0.0);
    assert!(
        run.events
            .iter()
            .filter(|e| e.kind == EventKind::Braking)
            .count()
            > 1
    );
    cfg.brake_delay = -1.0;
    assert!(matches!(
        simulate(&s, &common::x0(&s), &cfg, None),
        Err(Error::BadParameter { .. })
    ));
}

#[test]
fn measurement_noise_is_seeded_and_needs_a_rate() {
    let s = common::rotary();
    let ls = common::level_set(&s);
    let mut cfg = Config::new(SwingLaw::LevelSet(ls), 5.0);
    let std = State::<1>::new(Vector::<1>::new(0.01), 0.01, Vector::<1>::new(0.05), 0.05);
    cfg.noise = Some(Noise { std, seed: 7 });
    assert!(matches!(
        simulate(&s, &common::x0(&s), &cfg, None),
        Err(Error::BadParameter { .. })
    ));
    cfg.rate = Some(200.0);
    let a = simulate(&s, &common::x0(&s), &cfg, None).unwrap();
    let b = simulate(&s, &common::x0(&s), &cfg, None).unwrap();
    assert_eq!(a, b, "same seed, same run");
    cfg.noise = Some(Noise { std, seed: 8 });
    let c = simulate(&s, &common::x0(&s), &cfg, None).unwrap();
    assert_ne!(a.stats.last.x, c.stats.last.x);
    // Zero noise is no noise.
    cfg.noise = Some(Noise {
        std: State::zeros(),
        seed: 8,
    });
    let z = simulate(&s, &common::x0(&s), &cfg, None).unwrap();
    cfg.noise = None;
    assert_eq!(z, simulate(&s, &common::x0(&s), &cfg, None).unwrap());
    // The draws are standard normal.
    let n = 20_000;
    let xs: Vec<f64> = (0..n).map(|k| normal_draw(3, k, 1)).collect();
    let mean = xs.iter().sum::<f64>() / n as f64;
    let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n as f64;
    assert!(
        mean.abs() < 0.03 && (var - 1.0).abs() < 0.05,
        "{mean} {var}"
    );
}
