//! The rotary pendulum of Sect. 6 on the generated system: initial state (47), gains (48),
//! the paper's linear law tau_s, ideal and non-ideal braking, and the Fantoni-Lozano baseline.

use controller::conditions;
use controller::*;
use dynamics_api::System;
use nalgebra::DMatrix;
use std::f64::consts::PI;
use systems::RotaryPendulum;

fn setup(
    brake: Brake,
) -> (
    RotaryPendulum,
    LevelSet<1>,
    State<1>,
    Config<1>,
    SwitchRule<1>,
) {
    let s = RotaryPendulum::default();
    let d = s.defaults().unwrap();
    let ls = LevelSet::new(Gains::from_defaults(&d).unwrap(), d.energy_target).unwrap();
    let x0 = State::from(
        d.initial_state
            .expect("the description gives an initial state"),
    );
    let rule = SwitchRule::paper(d.upright_q2);
    let mut cfg = Config::new(SwingLaw::LevelSet(ls), 600.0);
    cfg.catch = Some(Catch {
        law: tau_s(&s),
        rule: rule.clone(),
    });
    cfg.brake = brake;
    (s, ls, x0, cfg, rule)
}

/// tau_s = 1.4 phi - 20.23 (theta + 3pi/2) + 1.14 phidot - 1.98 thetadot, as u = -K e.
fn tau_s(s: &RotaryPendulum) -> LinearLaw<1> {
    let d = s.defaults().unwrap();
    let k = DMatrix::from_row_slice(1, 4, &[-1.4, 20.23, -1.14, 1.98]);
    LinearLaw::from_gain(s, d.upright_q1, d.upright_q2, k).unwrap()
}

#[test]
fn paper_tau_s_poles() {
    let s = RotaryPendulum::default();
    let p = tau_s(&s).closed_loop_poles(&s);
    // Printed: -37.0 +- 20.0i and -1.0 +- 1.2i.
    let near = |re: f64, im: f64| {
        p.iter()
            .any(|z| (z.0 - re).abs() < 0.5 && (z.1 - im).abs() < 0.5)
    };
    assert!(
        near(-37.0, 20.0) && near(-37.0, -20.0) && near(-1.0, 1.2) && near(-1.0, -1.2),
        "{p:?}"
    );
    // The law written about -3pi/2 acts the same about pi/2 (angle error wrapped).
    let law = tau_s(&s);
    let a = law.input(&State::new(
        nalgebra::Vector1::new(0.1),
        -1.5 * PI + 0.02,
        nalgebra::Vector1::new(0.0),
        0.0,
    ));
    let b = law.input(&State::new(
        nalgebra::Vector1::new(0.1),
        0.5 * PI + 0.02,
        nalgebra::Vector1::new(0.0),
        0.0,
    ));
    assert!((a - b).amax() < 1e-12);
    assert!((a[0] - (1.4 * 0.1 - 20.23 * 0.02)).abs() < 1e-12);
}

#[test]
fn paper_rotary_ideal_braking_reaches_the_homoclinic_level_and_tau_s_catches() {
    let (s, ls, x0, cfg, rule) = setup(Brake::Ideal);
    assert!((ls.e_des - 0.1190).abs() < 1e-12);
    let run = simulate(&s, &x0, &cfg, None).unwrap();
    let sum = run.summary(Some(&rule));
    assert!(sum.max_v_increase <= 1e-9, "{}", sum.max_v_increase);
    assert!(sum.brakings > 0 && sum.t_level_set.is_some());
    assert!(sum.t_switch.is_some() && sum.caught, "{sum:?}");
    let last = run.samples.last().unwrap();
    assert!(wrap_angle(last.x.q2 - PI / 2.0).abs() < 0.01);
}

#[test]
fn paper_rotary_non_ideal_brakes_zero_motor_torque_and_release_at_mu() {
    for brake in [Brake::high_gain(), Brake::friction()] {
        let (s, _, x0, mut cfg, _) = setup(brake);
        cfg.t_end = 60.0;
        let run = simulate(&s, &x0, &cfg, None).unwrap();
        let engaged = run
            .events
            .iter()
            .filter(|e| e.kind == EventKind::BrakeEngage)
            .count();
        assert!(engaged > 0, "{brake:?}");
        for smp in run.samples.iter().filter(|s| s.mode == Mode::Braking) {
            assert_eq!(smp.u[0], 0.0, "motor torque is zero while braking");
        }
        for e in run
            .events
            .iter()
            .filter(|e| e.kind == EventKind::BrakeRelease)
        {
            assert!(e.before.q1dot.norm() <= 0.1 + 1e-9);
        }
        for e in run
            .events
            .iter()
            .filter(|e| e.kind == EventKind::BrakeEngage)
        {
            assert!(e.before.q1dot.norm() > 0.1 - 1e-9);
        }
        if let Brake::Friction { limit, .. } = brake {
            assert!(run.samples.iter().all(|s| s.brake.amax() <= limit));
        }
        // Every braking lasts at least the dwell.
        let engage = run
            .events
            .iter()
            .filter(|e| e.kind == EventKind::BrakeEngage);
        let release = run
            .events
            .iter()
            .filter(|e| e.kind == EventKind::BrakeRelease);
        for (a, b) in engage.zip(release) {
            assert!(
                b.t - a.t >= cfg.brake_dwell * (1.0 - 1e-9),
                "{} -> {}",
                a.t,
                b.t
            );
        }
        let _ = s;
    }
}

#[test]
fn paper_rotary_fantoni_lozano_never_raises_v() {
    let (s, ls, x0, mut cfg, rule) = setup(Brake::Ideal);
    cfg.swing = SwingLaw::FantoniLozano(FantoniLozano::new(ls, ls.gains.kc.as_slice()).unwrap());
    cfg.t_end = 100.0;
    let run = simulate(&s, &x0, &cfg, None).unwrap();
    let sum = run.summary(Some(&rule));
    assert_eq!(sum.brakings, 0);
    assert!(sum.max_v_increase <= 1e-9);
    assert!(sum.t_level_set.is_some());
}

#[test]
fn paper_rotary_theorem_2_conditions() {
    let (s, ls, x0, _, _) = setup(Brake::Ideal);
    let r = conditions::check(&s, &ls, &x0, 61, None);
    // (i) holds pointwise, but the sufficient bound of Sect. 4.2 does not:
    // Kd/Ke = 0.003 < 2 gamma4 max lambda(B^-1) = 0.238 x 0.0162.
    assert!(r.i.pointwise_holds() && !r.i.bound_holds(), "{r}");
    assert!((r.i.lambda_max_binv - 0.0162).abs() < 1e-9);
    assert!(r.ii.holds());
    // (iii): V(0) < 2 Ke gamma4^2 = 2.8322, narrowly.
    assert!((r.v_spurious_min - 2.0 * 100.0 * 0.119f64.powi(2)).abs() < 1e-9);
    assert!(r.iii_holds());
}

#[test]
fn paper_rotary_friction_brake_stalls_in_its_dead_band() {
    // The paper's literal rule (no dwell): the brake released as soon as |phidot| <= mu and
    // not engaged again inside that band (footnote 8); Vdot takes both signs there and V
    // stops falling short of the switching window (which needs
    // |E - Edes| <~ gamma4 (1 - cos 0.05) = 1.5e-4 J).
    let (s, ls, x0, mut cfg, rule) = setup(Brake::friction());
    cfg.brake_dwell = 0.0;
    cfg.t_end = 300.0;
    let run = simulate(&s, &x0, &cfg, None).unwrap();
    let sum = run.summary(Some(&rule));
    assert!(sum.t_level_set.is_some() && sum.t_switch.is_none());
    let v_at = |t: f64| run.samples.iter().find(|s| s.t >= t).unwrap().v;
    let (v100, v300) = (v_at(100.0), sum.v_final);
    assert!(
        v300 > 1e-3 && (v100 - v300).abs() < 0.2 * v100,
        "V(100) = {v100}, V(300) = {v300}"
    );
    let last = run.samples.last().unwrap();
    assert!((last.energy - ls.e_des).abs() > 1.5e-4);
    // Late in the run the brake no longer engages although V does not decrease.
    assert!(run
        .events
        .iter()
        .all(|e| e.t < 100.0 || e.kind != EventKind::BrakeEngage));
    // The ideal brake from the same state does reach the window.
    let (s, _, x0, cfg, rule) = setup(Brake::Ideal);
    assert!(
        simulate(&s, &x0, &cfg, None)
            .unwrap()
            .summary(Some(&rule))
            .caught
    );
}

/// The generated body-form rotary pendulum (arm and pendulum as rigid bodies) equals the
/// generated lumped one given the gammas of its rods, (42) with their inertias, at states
/// spread over the torus.
#[test]
fn body_form_rotary_pendulum_generates_the_lumped_dynamics() {
    use systems::{RotaryPendulumBody, RotaryPendulumParams};
    let body = RotaryPendulumBody::default();
    let p = *body.params();
    let lumped = RotaryPendulum::new(RotaryPendulumParams {
        gamma1: p.ma * p.la * p.la / 3.0 + p.mp * p.la * p.la,
        gamma2: p.mp * p.lp * p.lp / 3.0,
        gamma3: -p.mp * p.la * p.lp / 2.0,
        gamma4: p.mp * p.g * p.lp / 2.0,
    });
    for k in 0..40 {
        let x = |i: usize| ((k * 5 + i * 3) as f64 * 0.9137).sin() * 3.2;
        let (q1, q2) = (dynamics_api::Vector::<1>::new(x(0)), x(1));
        let (q1d, q2d) = (dynamics_api::Vector::<1>::new(x(2)), x(3));
        let a = body.terms(&q1, q2, &q1d, q2d);
        let b = lumped.terms(&q1, q2, &q1d, q2d);
        let pairs = [
            ("M11", a.m11[0], b.m11[0]),
            ("M12", a.m12[0], b.m12[0]),
            ("M22", a.m22, b.m22),
            ("h1", a.h1[0], b.h1[0]),
            ("h2", a.h2, b.h2),
            ("B", a.b[0], b.b[0]),
            ("A", a.a[0], b.a[0]),
            ("F", a.potential, b.potential),
            ("E", a.energy, b.energy),
        ];
        for (name, u, v) in pairs {
            assert!(
                (u - v).abs() <= 1e-12 * u.abs().max(v.abs()).max(1.0),
                "{name} at q = ({}, {q2}), qdot = ({}, {q2d}): bodies {u}, lumped {v}",
                q1[0],
                q1d[0]
            );
        }
    }
}

/// Figs. 5 and 6: the paper's gains (48) from (47), mu = 0.1, the high-gain brake and the
/// 3.4 N m friction brake, each held at least the default dwell (0.04 s, the rig's average
/// braking): the basin switch catches both within 30 s and holds the catch. With the paper's
/// literal release (no dwell) the same runs stall short of the level set and are not caught in
/// 60 s: each braking then leaves the arm moving at mu, and the law spends `Kc mu^2 / 2` of V
/// turning it round.
#[test]
fn figs_5_and_6_non_ideal_brakes_are_caught_within_30_s() {
    use controller::basin::cost_matrix;
    use controller::roa::{estimate, Options};
    use controller::switch::{default_catch, Tolerances, BASIN_SAFETY};
    let (s, ls, x0, _, _) = setup(Brake::Ideal);
    let d = s.defaults().unwrap();
    let reports = SwitchRule::for_system(
        &s,
        d.upright_q1,
        d.upright_q2,
        d.energy_target,
        &Tolerances::default(),
    )
    .unwrap();
    let (w, law) = default_catch(&s, &reports, None).unwrap();
    let cost = cost_matrix(&s, &law, Some((&w.q, &w.r))).unwrap();
    let opts = Options {
        boundary: 96,
        interior: 48,
        bisections: 8,
        ..Default::default()
    };
    let est = estimate(&s, &ls, &law, &cost, None, &opts).unwrap();
    let rule = SwitchRule::basin(&reports, est.basin, BASIN_SAFETY);
    for brake in [Brake::high_gain(), Brake::friction()] {
        for dwell in [
            Config::<1>::new(SwingLaw::LevelSet(ls), 1.0).brake_dwell,
            0.0,
        ] {
            let mut cfg = Config::new(
                SwingLaw::LevelSet(ls),
                if dwell > 0.0 { 30.0 } else { 60.0 },
            );
            cfg.brake = brake;
            cfg.brake_dwell = dwell;
            cfg.catch = Some(Catch {
                law: law.clone(),
                rule: rule.clone(),
            });
            let run = simulate(&s, &x0, &cfg, None).unwrap();
            let sum = run.summary(Some(&rule));
            if dwell > 0.0 {
                assert!((dwell - 0.04).abs() < 1e-12);
                let ts = sum
                    .t_switch
                    .unwrap_or_else(|| panic!("{brake:?}: not caught"));
                assert!(ts < 25.0 && sum.caught, "{brake:?}: switch at {ts} s");
                assert!(run.samples.last().unwrap().t >= ts + cfg.hold * (1.0 - 1e-12));
            } else {
                assert!(sum.t_switch.is_none(), "{brake:?} without a dwell: caught");
                assert!(sum.v_final > 1e-3, "{brake:?}: V = {}", sum.v_final);
            }
        }
    }
}
