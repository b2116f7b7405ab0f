//! The tuner's starting point for a system without gains (`controller::tune::heuristic_gains`
//! and `Problem::feasible_start`): feasible for (i) and (ii) with the 5% margin on every
//! system with an upright, from the hanging start; and the gain-independent ceiling of (iii)
//! rejects a margin no gain set can have, with the numbers, instead of searching in vain.

use controller::switch::default_catch;
use controller::tune::{heuristic_gains, iii_ceiling, starts, Problem, Task};
use controller::*;
use dynamics_api::System;

fn task<const N: usize, S: System<N>>(s: &S, spread: f64, margin_iii: f64) -> Task<N> {
    let d = s.defaults().expect("a [control] table");
    let x0 = State::new(
        d.upright_q1,
        d.upright_q2 - std::f64::consts::PI + 0.1,
        dynamics_api::Vector::zeros(),
        0.0,
    );
    let rule = SwitchRule::for_system(
        s,
        d.upright_q1,
        d.upright_q2,
        d.energy_target,
        &Tolerances::default(),
    )
    .unwrap();
    let (_, law) = default_catch(s, &rule, None).unwrap();
    Task {
        e_des: d.energy_target,
        catch: Catch {
            law,
            rule: rule.clone(),
        },
        starts: starts(&x0, 8, spread, 1),
        torque_limit: None,
        horizon: 5.0,
        hold: 1.0,
        margin: 0.05,
        margin_iii,
        quantile: 0.9,
        dissipation: true,
        damped_law: None,
    }
}

/// The heuristic's gains, repaired, satisfy (i) and (ii); returns the doublings it took.
fn feasible<const N: usize, S: System<N> + Sync>(s: &S, margin_iii: f64) -> usize {
    let name = s.info().name;
    let d = s.defaults().unwrap();
    let g = heuristic_gains(s, d.energy_target);
    let p = Problem::new(s, task(s, 0.01, margin_iii), g.ke).unwrap();
    let (g2, doublings) = p
        .feasible_start(&g)
        .unwrap_or_else(|e| panic!("{name}: {e}"));
    let ev = p.constraints(&g2);
    assert!(ev.feasible, "{name}: {ev:?}");
    assert!(ev.i.unwrap().margin() >= 0.05, "{name}");
    assert!(ev.ii.iter().all(|b| *b), "{name}");
    doublings
}

#[test]
fn the_heuristic_start_is_feasible_on_every_system_with_an_upright() {
    // The reaction wheel: the old start (Kd = 2 E_swing lambda with Ke = 1, Kp = Kc = Kd)
    // met (i) but was reported infeasible for (iii) at the default 5% margin, which no gain
    // set can have from 0.1 rad off the bottom (see the next test).
    let rw = systems::ReactionWheel::default();
    assert_eq!(feasible(&rw, 0.001), 0, "no repair needed");
    let g = heuristic_gains(&rw, rw.defaults().unwrap().energy_target);
    // Kd against Ke times the inertia scale: B^-1 of the wheel is about 3.2e-5 kg m^2.
    let e_swing = 2.0 * (0.02 * 0.063 + 0.3 * 0.125) * 9.804;
    assert!((g.ke * e_swing * e_swing - 1.0).abs() < 1e-6, "{g:?}");
    let kd_over = g.kd[0] / (g.ke * e_swing);
    assert!((6.0e-5..6.6e-5).contains(&kd_over), "{kd_over}");
    feasible(&systems::Acrobot::default(), 0.001);
    feasible(&systems::AcrobotUrdf::default(), 0.001);
    feasible(&systems::CartPole::default(), 0.001);
    feasible(&systems::Pendubot::default(), 0.0002);
    feasible(&systems::RotaryPendulum::default(), 0.001);
    feasible(&systems::RotaryPendulumBody::default(), 0.001);
}

#[test]
fn iii_ceiling_rejects_a_margin_no_gains_can_have() {
    let rw = systems::ReactionWheel::default();
    let t = task(&rw, 0.0, 0.05);
    let c =
        iii_ceiling(&rw, t.e_des, &t.catch.law.x_eq.q1, &t.starts).expect("the hanging solution");
    // From 0.1 rad off the bottom at rest: 1 - ((1 + cos 0.1) / 2)^2.
    let want = 1.0 - ((1.0 + 0.1f64.cos()) / 2.0).powi(2);
    assert!((c.most - want).abs() < 1e-9, "{c:?} vs {want}");
    assert!((c.q2 + std::f64::consts::FRAC_PI_2).abs() < 1e-9, "{c:?}");
    let g = heuristic_gains(&rw, t.e_des);
    match Problem::new(&rw, t, g.ke) {
        Err(Error::IiiUnreachable { asked, most, .. }) => {
            assert_eq!(asked, 0.05);
            assert!((most - want).abs() < 1e-9);
        }
        Err(e) => panic!("{e}"),
        Ok(_) => panic!("5% of (iii) accepted from the hanging start"),
    }
    // Just below the ceiling is accepted, and the evaluated margin respects the ceiling.
    let p = Problem::new(&rw, task(&rw, 0.0, want - 1e-6), g.ke).unwrap();
    let ev = p.constraints(&g);
    assert!(ev.iii.iter().all(|m| *m <= want + 1e-12), "{:?}", ev.iii);
}
