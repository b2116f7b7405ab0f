//! Spong's swing-up (`controller::spong`, `--controller spong`): the simulator applies the
//! collocated partial feedback linearization on the damped plant exactly, the pump's sign is
//! the one that swings an acrobot up, and the descriptions that choose it are caught.

mod common;

use common::*;
use controller::{Config, Gains, LevelSet, Mode, Spong, State, SwingLaw};
use dynamics_api::{System, Vector};
use serde_json::Value;

fn spong_law<S: System<1>>(s: &S, kp: f64, kd: f64, ke: f64) -> Spong<1> {
    let d = s.defaults().unwrap();
    let g = Gains::<1>::new(&[1.0], &[1.0], &[1.0], 1.0).unwrap();
    let ls = LevelSet::new(g, d.energy_target)
        .unwrap()
        .about(d.upright_q1);
    Spong::new(ls, &[kp], &[kd], &[ke], f64::INFINITY).unwrap()
}

/// Along a run of the damped double pendulum (no torque limit), the motor's torque makes the
/// damped plant's active acceleration, `q1dd` of `M qdd + h + D qd = [u; 0]`, equal the
/// outer loop's reference `v`; with the plant's damping off, the conservative plant's.
#[test]
fn the_active_joint_follows_the_reference_on_the_damped_plant() {
    let dp = systems::DoublePendulum::default();
    let law = spong_law(&dp, 20.0, 3.0, -40.0);
    let x0 = State::new(Vector::<1>::new(0.0), -3.0, Vector::<1>::new(0.0), 0.0);
    for damped in [true, false] {
        let mut cfg = Config::new(SwingLaw::Spong(law), 1.5);
        cfg.dissipation = damped;
        let run = controller::simulate(&dp, &x0, &cfg, None).unwrap();
        let d = System::<1>::dissipation(&dp).unwrap();
        let mut checked = 0;
        let mut worst: f64 = 0.0;
        for s in run.samples.iter().filter(|s| s.mode == Mode::Swing) {
            let tm = s.x.terms(&dp);
            let q1dd = if damped {
                d.accelerations(&tm, &s.x.q1dot, s.x.q2dot, &s.u).0
            } else {
                tm.accelerations(&s.u).0
            };
            let v = law.reference(&tm, &s.x);
            worst = worst.max((q1dd - v).norm() / v.norm().max(1.0));
            checked += 1;
        }
        assert!(checked > 50, "{checked} samples");
        assert!(
            worst < 1e-9,
            "damped {damped}: |q1dd - v| / |v| up to {worst}"
        );
    }
}

/// The acrobot with Drake's parameters and gains: `ke < 0` (Spong 1996's sign) swings it up
/// and is caught; `ke > 0` leaves it near the bottom.
#[test]
fn the_pump_sign_that_swings_an_acrobot_up() {
    let run = |ke: &str| {
        run_json(&[
            "simulate",
            "acrobot",
            "--controller",
            "spong",
            "--spong-gains",
            &format!("kp=50 kd=5 ke={ke}"),
            "--t-end",
            "60",
            "--json",
        ])
    };
    let up = run("-5");
    assert_eq!(up["caught"], Value::Bool(true), "{up}");
    let down = run("5");
    assert_eq!(down["caught"], Value::Bool(false));
    assert!(down["t_near_level_set"].is_null(), "{down}");
}

/// The descriptions that choose Spong's law are caught from their starts by a plain
/// `simulate` within the stated times and torque limits.
#[test]
fn plain_runs_of_the_spong_descriptions_are_caught() {
    for (system, limit, t_catch) in [
        ("acrobot", 20.0, 10.0),
        ("double-pendulum", 2.0, 3.0),
        ("cart-pole", 10.0, 10.0),
        ("reaction-wheel", 0.4, 5.0),
    ] {
        let js = run_json(&["simulate", system, "--json", "--t-end", "30"]);
        assert_eq!(js["controller"], "spong", "{system}");
        assert_eq!(js["caught"], Value::Bool(true), "{system}");
        let t = js["t_caught"].as_f64().unwrap();
        assert!(t <= t_catch, "{system}: caught at {t} s");
        let peak = js["peak_torque_swing"][0].as_f64().unwrap();
        assert!(peak <= limit * (1.0 + 1e-12), "{system}: peak {peak}");
    }
}

/// Bad gains and combinations are refused with what to change.
#[test]
fn bad_spong_options_are_refused() {
    for (gains, says) in [
        ("kp=-1", "spong kp"),
        ("ke=0", "spong ke"),
        ("kq=1", "unknown gain `kq`"),
        ("sat=0", "spong pump limit"),
    ] {
        let args = [
            "simulate",
            "acrobot",
            "--controller",
            "spong",
            "--spong-gains",
            gains,
        ];
        let e = run_err(&args);
        assert!(e.contains(says), "{gains}: {e}");
    }
    let e = run_err(&[
        "simulate",
        "double-pendulum",
        "--controller",
        "spong",
        "--damped-law",
        "1",
    ]);
    assert!(e.contains("already linearizes"), "{e}");
}
