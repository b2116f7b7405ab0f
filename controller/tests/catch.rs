//! The switching rules and the default catch, on the hand-written fixtures.

mod common;

use controller::switch::{default_catch, ellipsoid_torque, energy_swing, region_size};
use controller::*;
use dynamics_api::{System, Vector};

#[test]
fn paper_rule_is_v_and_angle_scale_free_rule_is_energy_angle_and_q1() {
    let up = std::f64::consts::FRAC_PI_2;
    let paper = SwitchRule::<2>::paper(up);
    let at = |q1: f64, q2: f64| State::new(Vector::<2>::new(q1, 0.0), q2, Vector::zeros(), 0.0);
    assert!(paper.holds(0.0, 0.05, &at(1.0, up + 0.0499)));
    assert!(!paper.holds(0.0, 0.0501, &at(0.0, up)));
    assert!(!paper.holds(0.0, 0.0, &at(0.0, up - 0.0501)));
    // The angle error is wrapped: -3pi/2 is the upright too.
    assert!(paper.holds(0.0, 0.0, &at(0.0, up - 2.0 * std::f64::consts::PI)));
    let tol = Tolerances::default();
    let free = SwitchRule::scale_free(Vector::<2>::zeros(), up, 3.0, 6.0, &tol).unwrap();
    assert_eq!(free.energy_tol(), Some(0.02 * 6.0));
    assert!(free.holds(3.0 + 0.1199, 1e9, &at(0.0499, up - 0.0499)));
    assert!(!free.holds(3.0 - 0.1201, 0.0, &at(0.0, up)));
    assert!(!free.holds(3.0, 0.0, &at(0.0501, up)));
    assert!(!free.holds(3.0, 0.0, &at(0.0, up + 0.0501)));
    // margin = 1 - the largest ratio, so it is dimensionless and its sign is the rule.
    assert!((free.margin(3.06, 0.0, &at(0.0, up)) - 0.5).abs() < 1e-12);
    assert!(SwitchRule::scale_free(Vector::<2>::zeros(), up, 3.0, -1.0, &tol).is_err());
    let bad = Tolerances {
        energy: f64::NAN,
        ..tol
    };
    assert!(SwitchRule::scale_free(Vector::<2>::zeros(), up, 3.0, 6.0, &bad).is_err());
}

#[test]
fn energy_swing_is_edes_minus_the_lowest_potential() {
    // Tiptoebot: F = beta1 sin th1 + beta2 sin(th1 + th2) + beta3 sin(th1 + th2 + th3), lowest
    // -(beta1 + beta2 + beta3) = -Edes, reached on the grid (th1 = -pi/2, th2 = th3 = 0).
    let s = common::tiptoebot();
    let e_des = s.defaults().unwrap().energy_target;
    assert!((energy_swing(&s, e_des) - 2.0 * e_des).abs() < 1e-12);
}

fn check_default_catch<const N: usize, S: System<N>>(s: &S, limit: Option<f64>) {
    let d = s.defaults().unwrap();
    let rule = SwitchRule::for_system(
        s,
        d.upright_q1,
        d.upright_q2,
        d.energy_target,
        &Tolerances::default(),
    )
    .unwrap();
    let x = region_size(s, &rule).unwrap();
    let (w, law) = default_catch(s, &rule, limit).unwrap();
    // Bryson: Q = 1 / x_max^2 entry by entry; R the same on every joint.
    for (q, xm) in w.q.iter().zip(&x) {
        assert!((q * xm * xm - 1.0).abs() < 1e-12);
    }
    assert!(w.r.iter().all(|r| *r == w.r[0]));
    // The law is the LQR of these weights (solved in scaled units, same gain).
    let direct = LinearLaw::lqr(s, d.upright_q1, d.upright_q2, &w.q_matrix(), &w.r_matrix());
    if let Ok(direct) = direct {
        assert!((&direct.k - &law.k).norm() <= 1e-6 * law.k.norm());
    }
    assert!(law.closed_loop_poles(s).iter().all(|p| p.0 < 0.0));
    if let Some(l) = limit {
        let peak = ellipsoid_torque(&law, &x);
        assert!(peak.iter().all(|p| *p <= l * (1.0 + 1e-9)), "{peak:?}");
        assert!(
            peak.iter().any(|p| *p >= 0.9 * l),
            "R was raised more than needed: {peak:?}"
        );
    }
}

#[test]
fn default_catch_is_bryson_stabilizes_and_keeps_the_torque_over_the_region() {
    check_default_catch(&common::rotary(), Some(0.3));
    check_default_catch(&common::rotary(), None);
    check_default_catch(&common::tiptoebot(), Some(11.0));
    check_default_catch(&common::tiptoebot(), None);
}

#[test]
fn near_level_set_counts_energy_active_kinetic_energy_and_q1() {
    let s = common::rotary();
    let d = s.defaults().unwrap();
    let rule = SwitchRule::for_system(
        &s,
        d.upright_q1,
        d.upright_q2,
        d.energy_target,
        &Tolerances::default(),
    )
    .unwrap();
    let up = State::new(d.upright_q1, d.upright_q2, Vector::zeros(), 0.0);
    assert_eq!(rule.near_level_set(&up.terms(&s), &up), Some(true));
    // Hanging at rest: E - Edes = -2 gamma4.
    let down = State::new(
        d.upright_q1,
        d.upright_q2 - std::f64::consts::PI,
        Vector::zeros(),
        0.0,
    );
    assert_eq!(rule.near_level_set(&down.terms(&s), &down), Some(false));
    // At the upright with the arm spinning: the braking would take out more than the tolerance.
    let spin = State::new(d.upright_q1, d.upright_q2, Vector::repeat(3.0), 0.0);
    assert_eq!(rule.near_level_set(&spin.terms(&s), &spin), Some(false));
    assert_eq!(
        SwitchRule::<1>::paper(d.upright_q2).near_level_set(&up.terms(&s), &up),
        None
    );
}
