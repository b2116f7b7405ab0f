//! Bad input gets a clear error that says where and why.

mod common;
use common::{Fixture, Singular};
use controller::*;
use dynamics_api::Vector;

#[test]
fn gains_of_the_wrong_size() {
    let e = Gains::<2>::new(&[1.0], &[1.0, 1.0], &[1.0, 1.0], 1.0).unwrap_err();
    assert_eq!(
        e,
        Error::GainSize {
            name: "Kp",
            expected: 2,
            got: 1
        }
    );
    assert!(e.to_string().contains("expected 2"));
}

#[test]
fn gains_of_the_wrong_sign_or_not_finite() {
    let e = Gains::<2>::new(&[1.0, 1.0], &[1.0, -0.5], &[1.0, 1.0], 1.0).unwrap_err();
    assert_eq!(
        e,
        Error::GainSign {
            name: "Kd",
            index: 1,
            value: -0.5
        }
    );
    assert!(matches!(
        Gains::<1>::new(&[1.0], &[1.0], &[f64::NAN], 1.0),
        Err(Error::GainSign { name: "Kc", .. })
    ));
    assert!(matches!(
        Gains::<1>::new(&[1.0], &[1.0], &[1.0], 0.0),
        Err(Error::GainSign { name: "Ke", .. })
    ));
}

#[test]
fn non_finite_initial_state() {
    let s = common::rotary();
    let cfg = Config::new(SwingLaw::LevelSet(common::level_set(&s)), 1.0);
    let x0 = State::new(Vector::<1>::new(0.0), f64::NAN, Vector::<1>::new(0.0), 0.0);
    let e = simulate(&s, &x0, &cfg, None).unwrap_err();
    assert!(matches!(e, Error::NonFiniteState { index: 1, .. }), "{e}");
}

#[test]
fn state_outside_the_domain() {
    let s = common::rotary();
    let cfg = Config::new(SwingLaw::LevelSet(common::level_set(&s)), 1.0);
    let x0 = State::new(Vector::<1>::new(0.0), 2.0, Vector::<1>::new(0.0), 0.0);
    let e = simulate(&s, &x0, &cfg, None).unwrap_err();
    assert!(matches!(e, Error::OutsideDomain { .. }), "{e}");
    assert!(e.to_string().contains("-3pi/2 < q2 < pi/2"));
}

#[test]
fn blow_up_reports_time_and_last_good_state() {
    // The model is NaN beyond q2 = 0.5, which the rotor reaches at t = 0.5.
    let s = Fixture(Singular);
    let fl = FantoniLozano::new(common::level_set(&s), &[1.0]).unwrap();
    let cfg = Config::new(SwingLaw::FantoniLozano(fl), 2.0);
    let x0 = State::new(Vector::<1>::new(0.0), 0.0, Vector::<1>::new(0.0), 1.0);
    match simulate(&s, &x0, &cfg, None) {
        Err(Error::BlowUp {
            t,
            t_good,
            last_good,
        }) => {
            assert!(
                t_good <= t && (t - 0.5).abs() < 1e-6,
                "t = {t}, t_good = {t_good}"
            );
            assert!(last_good.starts_with('['));
        }
        other => panic!("expected a blow-up, got {other:?}"),
    }
}

#[test]
fn integrator_that_cannot_meet_its_tolerance() {
    let s = common::rotary();
    let mut cfg = Config::new(SwingLaw::LevelSet(common::level_set(&s)), 1.0);
    cfg.solver.rtol = 0.0;
    cfg.solver.atol = 1e-300;
    let e = simulate(&s, &common::x0(&s), &cfg, None).unwrap_err();
    assert!(matches!(e, Error::Tolerance { .. }), "{e}");
    assert!(e.to_string().contains("cannot meet its tolerance"));
}

#[test]
fn bad_simulation_parameters() {
    let s = common::rotary();
    let mut cfg = Config::new(SwingLaw::LevelSet(common::level_set(&s)), 1.0);
    cfg.torque_limit = Some(-1.0);
    assert!(matches!(
        simulate(&s, &common::x0(&s), &cfg, None),
        Err(Error::BadParameter {
            name: "torque limit",
            ..
        })
    ));
    cfg.torque_limit = None;
    cfg.brake = Brake::Friction {
        time_constant: 0.001,
        limit: 3.4,
        mu: -0.1,
    };
    assert!(matches!(
        simulate(&s, &common::x0(&s), &cfg, None),
        Err(Error::BadParameter { name: "mu", .. })
    ));
}
