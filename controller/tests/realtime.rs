//! The controller object on the hand-written rotary pendulum: each fault injected through
//! `update`, the rig's keys parsed with located errors, the start from rest, and the
//! simulator's sampled mode driving the same object.

mod common;
use controller::realtime::{Model, Velocity};
use controller::*;
use dynamics_api::{System, Vector};
use std::f64::consts::PI;

fn config<S: System<1>>(s: &S) -> Config<1> {
    let mut cfg = Config::new(SwingLaw::LevelSet(common::level_set(s)), 20.0);
    cfg.rate = Some(1000.0);
    cfg.energy_bound = Some(100.0);
    cfg
}

fn rig(text: &str) -> Rig {
    Rig::parse(text, 1).unwrap()
}

fn hanging() -> State<1> {
    State::new(Vector::zeros(), -0.5 * PI, Vector::zeros(), 0.0)
}

fn reading(x: &State<1>) -> Reading<1> {
    Reading {
        q1: x.q1,
        q2: x.q2,
        qdot: None,
    }
}

fn controller<'m, S: System<1>>(s: &'m S, text: &str) -> Controller<'m, 1, S> {
    let mut cfg = config(s);
    let r = rig(text);
    cfg.rate = Some(r.rate);
    cfg.rig = Some(r);
    let mut c = Controller::new(Model::Borrowed(s), &cfg, Some(r)).unwrap();
    c.reset(0.0, &reading(&hanging()));
    c
}

fn tripped<S: System<1>>(c: &Controller<'_, 1, S>) -> FaultKind {
    c.fault().map(|f| f.kind).expect("a fault")
}

#[test]
fn a_sample_later_than_the_rig_allows_is_a_fault_and_latches() {
    let s = common::rotary();
    let mut c = controller(&s, "rate=1000 encoder=2048");
    let x = hanging();
    assert_eq!(c.update(0.001, &reading(&x)).mode, ControlMode::Excite);
    let cmd = c.update(0.0035, &reading(&x));
    assert_eq!(tripped(&c), FaultKind::LateSample);
    assert_eq!(cmd.mode, ControlMode::Fault);
    assert_eq!(cmd.u, Vector::<1>::zeros());
    // Latched: a good sample afterwards still gets the safe command.
    let again = c.update(0.0045, &reading(&x));
    assert_eq!(again.mode, ControlMode::Fault);
    let text = c.fault().unwrap().to_string();
    assert!(text.starts_with("late-sample at t = 0.0035"), "{text}");
    // reset clears it.
    c.reset(1.0, &reading(&x));
    assert!(c.fault().is_none());
}

#[test]
fn time_going_back_is_a_fault() {
    let s = common::rotary();
    let mut c = controller(&s, "rate=1000");
    c.update(0.001, &reading(&hanging()));
    c.update(0.001, &reading(&hanging()));
    assert_eq!(tripped(&c), FaultKind::TimeOrder);
}

#[test]
fn a_non_finite_reading_is_a_fault_with_or_without_a_rig() {
    let s = common::rotary();
    let mut c = controller(&s, "rate=1000");
    let mut x = hanging();
    x.q2 = f64::NAN;
    let cmd = c.update(0.001, &reading(&x));
    assert_eq!(tripped(&c), FaultKind::NonFinite);
    assert!(cmd.u.iter().all(|v| *v == 0.0));
    assert_eq!(c.fault().unwrap().joint, Some(1));
    // The simulator's own controller (no rig) refuses it too.
    let cfg = config(&s);
    let mut plain = Controller::new(Model::Borrowed(&s), &cfg, None).unwrap();
    plain.reset(0.0, &Reading::exact(&hanging()));
    plain.update(0.001, &Reading::exact(&x));
    assert_eq!(tripped(&plain), FaultKind::NonFinite);
}

#[test]
fn a_jump_no_torque_could_cause_is_a_fault() {
    let s = common::rotary();
    let mut c = controller(&s, "rate=1000 encoder=2048");
    let mut x = hanging();
    c.update(0.001, &reading(&x));
    x.q1[0] += PI; // an encoder glitch of half a turn in one millisecond
    c.update(0.002, &reading(&x));
    assert_eq!(tripped(&c), FaultKind::ImpossibleJump);
    assert_eq!(c.fault().unwrap().joint, Some(0));
}

#[test]
fn a_joint_past_its_travel_limit_is_a_fault() {
    let s = common::rotary();
    let mut c = controller(&s, "rate=1000 travel=-2:2");
    let mut x = hanging();
    x.q1[0] = 1.9995;
    c.reset(0.0, &reading(&x));
    c.update(0.001, &reading(&x));
    assert!(c.fault().is_none());
    x.q1[0] = 2.0005;
    c.update(0.002, &reading(&x));
    let f = *c.fault().unwrap();
    assert_eq!(
        (f.kind, f.joint, f.bound),
        (FaultKind::TravelLimit, Some(0), 2.0)
    );
}

#[test]
fn leaving_the_basin_after_the_catch_is_a_fault() {
    let s = common::rotary();
    let mut cfg = config(&s);
    let up = State::new(Vector::zeros(), 0.5 * PI, Vector::zeros(), 0.0);
    let law = switch::LinearLaw::lqr(
        &s,
        up.q1,
        up.q2,
        &nalgebra::DMatrix::identity(4, 4),
        &nalgebra::DMatrix::identity(1, 1),
    )
    .unwrap();
    let cost = basin::cost_matrix(&s, &law, None).unwrap();
    let b = Basin::new(up, &cost, 0.01).unwrap();
    let rule = SwitchRule::basin(&SwitchRule::paper(up.q2), b, 0.5);
    cfg.catch = Some(Catch { law, rule });
    let r = rig("rate=1000 velocity=exact");
    cfg.rig = Some(r);
    let mut c = Controller::new(Model::Borrowed(&s), &cfg, Some(r)).unwrap();
    c.reset(0.0, &Reading::exact(&up));
    assert_eq!(
        c.update(0.001, &Reading::exact(&up)).mode,
        ControlMode::Caught
    );
    // The passive angle falls away at 1 rad/s.
    let mut off = up;
    let mut k = 1;
    while c.fault().is_none() && k < 200 {
        k += 1;
        off.q2 = up.q2 + 0.001 * k as f64;
        c.update(k as f64 * 1e-3, &Reading::exact(&off));
    }
    assert_eq!(tripped(&c), FaultKind::Lost);
    assert!(k > 2, "lost at once: {k}");
}

#[test]
fn at_rest_the_law_alone_neither_brakes_nor_moves_and_the_excitation_leaves() {
    let s = common::rotary();
    // Excitation off: exactly hanging at rest read through the encoders is a fixed point.
    let mut c = controller(&s, "rate=1000 encoder=2048 excite=off");
    for k in 1..=2000 {
        let cmd = c.update(k as f64 * 1e-3, &reading(&hanging()));
        assert!(!cmd.impulse && cmd.mode == ControlMode::Swing);
        assert!(cmd.u[0].abs() < 1e-12, "{}", cmd.u[0]);
    }
    // On: the first update excites.
    let mut c = controller(&s, "rate=1000 encoder=2048");
    let cmd = c.update(0.001, &reading(&hanging()));
    assert_eq!(cmd.mode, ControlMode::Excite);
    assert!(cmd.u[0].abs() > 1e-3);
}

fn run_from_rest(text: &str) -> Run<1> {
    let s = common::rotary();
    let mut cfg = config(&s);
    let r = rig(text);
    cfg.rig = Some(r);
    cfg.rate = Some(r.rate);
    cfg.t_end = 40.0;
    simulate(&s, &hanging(), &cfg, None).unwrap()
}

#[test]
fn from_rest_on_a_2048_count_rig_the_swing_reaches_the_level_set() {
    let run = run_from_rest("rate=1000 encoder=2048 delay=1");
    let t = run.t_level_set.expect("reaches the level set");
    assert!(t < 40.0, "{t}");
    // The same rig without the excitation: never leaves rest, never brakes.
    let still = run_from_rest("rate=1000 encoder=2048 delay=1 excite=off");
    assert_eq!(still.stats.brakings, 0);
    assert!(still.t_level_set.is_none());
    assert!(still.stats.peak_torque[0] < 1e-9);
}

#[test]
fn an_encoder_quantized_noisy_run_is_the_same_bit_for_bit_for_a_seed() {
    let a = run_from_rest("rate=1000 encoder=2048 noise=0.5 seed=7");
    let b = run_from_rest("rate=1000 encoder=2048 noise=0.5 seed=7");
    let c = run_from_rest("rate=1000 encoder=2048 noise=0.5 seed=8");
    assert_eq!(a.samples, b.samples);
    assert_eq!(a.events, b.events);
    assert_ne!(a.samples, c.samples);
}

#[test]
fn the_simulator_reports_a_fault_as_the_run_s_end() {
    let run = run_from_rest("rate=1000 encoder=2048 travel=-0.05:0.05");
    // The excitation moves the arm; the limit keeps it, or the run ends on the fault.
    let peak = run
        .samples
        .iter()
        .map(|s| s.x.q1[0].abs())
        .fold(0.0, f64::max);
    match run.end {
        End::Fault(FaultKind::TravelLimit) => assert!(run.fault.is_some()),
        End::Completed => assert!(peak <= 0.05, "{peak}"),
        e => panic!("{e:?}"),
    }
}

#[test]
fn rig_keys_are_parsed_with_located_errors() {
    let r = Rig::parse(
        "rate=500 encoder=2048,4096 delay=2 cutoff=15 motor_lag=0.002 travel=-2:2",
        1,
    )
    .unwrap();
    assert_eq!(r.rate, 500.0);
    assert_eq!(&r.encoder[..2], &[2048, 4096]);
    assert_eq!(r.delay, 2);
    assert_eq!(r.velocity, Velocity::Observer { bandwidth: 15.0 });
    assert_eq!(r.travel[0], (-2.0, 2.0));
    assert_eq!(r.adapt, dynamics_api::rig::DEFAULT_ADAPT);
    assert_eq!(Rig::parse("adapt=0", 1).unwrap().adapt, 0.0);
    assert!((r.quantum(0) - 2.0 * PI / 2048.0).abs() < 1e-15);
    assert_eq!(
        Rig::parse("encoder=2048", 1).unwrap().velocity,
        Velocity::Observer { bandwidth: 20.0 }
    );
    assert_eq!(
        Rig::parse("encoder=2048 velocity=diff", 1)
            .unwrap()
            .velocity,
        Velocity::Difference { cutoff: 50.0 }
    );
    for (text, column, why) in [
        ("rate=1000 encoder=abc", 11, "not a number"),
        ("rate=0", 1, "out of range"),
        ("rate=1000  delay=1.5", 12, "not a whole number"),
        ("encoder=1,2,3", 1, "expected 1 or 2"),
        ("travel=2:-2", 1, "not below"),
        ("colour=red", 1, "unknown key `colour`"),
        ("rate=1000 rate=500", 11, "given twice"),
        ("delay=1000", 1, "out of range"),
        ("velocity=kalman", 1, "not a velocity estimator"),
        ("rate", 1, "not key=value"),
        ("noise=NaN", 1, "not a finite number"),
        ("rate=1000 adapt=1.5", 11, "out of range"),
    ] {
        let e = Rig::parse(text, 1).expect_err(text);
        assert_eq!(e.column, column, "{text}: {e}");
        assert!(e.to_string().contains(why), "{text}: {e}");
        assert!(e.to_string().starts_with("--rig, column"), "{e}");
    }
}

/// The smallest distance of the plant's passive angle to the upright after `after` s.
fn closest_to_upright(run: &Run<1>, after: f64) -> f64 {
    run.samples
        .iter()
        .filter(|s| s.t >= after)
        .map(|s| wrap_angle(s.x.q2 - 0.5 * PI).abs())
        .fold(f64::INFINITY, f64::min)
}

#[test]
fn on_a_plant_unlike_its_model_the_energy_target_s_loop_brings_the_apex_to_the_upright() {
    let model = common::rotary();
    let mut g = model.0.g;
    g[3] *= 1.1;
    let plant = common::Fixture(common::Rotary { g });
    let run = |text: &str| {
        let mut cfg = config(&model);
        let r = rig(text);
        cfg.rig = Some(r);
        cfg.rate = Some(r.rate);
        cfg.t_end = 60.0;
        simulate_plant(&plant, &model, &hanging(), &cfg, None).unwrap()
    };
    // The paper's fixed target: the law settles with the plant's apex far short of the top.
    let fixed = run("rate=1000 encoder=2048 delay=1 adapt=0");
    assert!(fixed.energy_target.is_none());
    let short = closest_to_upright(&fixed, 40.0);
    assert!(short > 0.3, "{short}");
    // The loop: the apex at the upright within a few hundredths of a radian, the target moved
    // within its cap.
    let adapted = run("rate=1000 encoder=2048 delay=1");
    let near = closest_to_upright(&adapted, 40.0);
    let (target, swings) = adapted.energy_target.expect("the loop's target");
    let nominal = config(&model).swing.level_set().e_des;
    assert!(near < 0.05, "{near} (target {target}, {swings} swings)");
    assert!(swings >= 3, "{swings}");
    let cap = controller::realtime::adapt::CAP_FRACTION * 2.0 * g[3] / 1.1;
    assert!((target - nominal).abs() <= cap + 1e-12 && target != nominal);
}
