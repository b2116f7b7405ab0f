//! The `no_std` crate's controller ([`rt_demo::Demo`], the core's `Realtime` on the generated
//! rotary pendulum) gives the very commands `controller::Controller::update` gives, sample for
//! sample, on one closed-loop run from rest through the excitation, the swing and its
//! brakings to the catch: the two run one code path (in this test build both with `std`'s
//! elementary functions; the `no_std` build uses libm's, docs/guide/deploy.md).

use controller::realtime::{sensor, Model};
use controller::*;
use dynamics_api::{System, Vector};
use rt_demo::{Demo, RotaryPendulum};
use std::f64::consts::PI;

/// The plant: the model itself, RK4 with ten steps per sample under the held command.
fn step(s: &RotaryPendulum, x: &State<1>, u: f64, dt: f64) -> State<1> {
    let u = Vector::<1>::new(u);
    let f = |x: &State<1>| {
        let (q1dd, q2dd) = x.terms(s).accelerations(&u);
        State::new(x.q1dot, x.q2dot, q1dd, q2dd)
    };
    let mut x = *x;
    let h = dt / 10.0;
    for _ in 0..10 {
        let k1 = f(&x);
        let k2 = f(&x.add_scaled(0.5 * h, &k1));
        let k3 = f(&x.add_scaled(0.5 * h, &k2));
        let k4 = f(&x.add_scaled(h, &k3));
        x = x
            .add_scaled(h / 6.0, &k1)
            .add_scaled(h / 3.0, &k2)
            .add_scaled(h / 3.0, &k3)
            .add_scaled(h / 6.0, &k4);
    }
    x
}

#[test]
fn the_no_std_core_gives_the_controllers_commands_sample_for_sample() {
    let s = RotaryPendulum::default();
    let d = s.defaults().expect("the description's [control] table");
    let ls = LevelSet::new(Gains::from_defaults(&d).unwrap(), d.energy_target).unwrap();
    let mut cfg = Config::new(SwingLaw::LevelSet(ls), 60.0);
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
    let b = Basin::new(up, &cost, 1.0).unwrap();
    let rule = SwitchRule::paper(up.q2).with_basin(b, f64::INFINITY);
    cfg.catch = Some(Catch { law, rule });
    cfg.energy_bound = Some(100.0);
    let r = Rig::parse("rate=1000 encoder=2048 delay=1", 1).unwrap();
    cfg.rate = Some(r.rate);
    cfg.rig = Some(r);
    let mut ctl = Controller::new(Model::Borrowed(&s), &cfg, Some(r)).unwrap();
    let rt = *ctl.core().config();

    let dt = r.period();
    let mut x = State::new(Vector::zeros(), -0.5 * PI, Vector::zeros(), 0.0);
    let read = |x: &State<1>, k: u64| {
        let (reading, _) = sensor::read(x, None, Some(&r), k);
        reading
    };
    let first = read(&x, 0);
    ctl.reset(0.0, &first);
    let mut demo = Demo::new(rt, 0.0, first.q1[0], first.q2);
    let mut seen = [0usize; 5];
    let mut impulses = 0;
    let n = 30_000;
    for k in 1..=n {
        let t = k as f64 * dt;
        let reading = read(&x, k);
        let a = ctl.update(t, &reading);
        let b = demo.update(t, reading.q1[0], reading.q2);
        // Debug text compares the NaNs of a fault's command too.
        assert_eq!(format!("{a:?}"), format!("{b:?}"), "sample {k}");
        seen[a.mode.code() as usize] += 1;
        impulses += a.impulse as usize;
        if a.impulse {
            // The ideal brake's jump (17) on the plant.
            x = levelset::brake_jump(&x.terms(&s), &x);
        }
        x = step(&s, &x, a.u[0], dt);
    }
    // The run went through every mode but the fault, and braked: the comparison covered
    // the excitation, the law, its braking set and the linear law.
    let [swing, excite, braking, caught, fault] = seen;
    assert!(excite > 0 && swing > 0 && caught > 0, "{seen:?}");
    assert_eq!(
        (braking, fault),
        (0, 0),
        "an ideal brake, no fault: {seen:?}"
    );
    assert!(impulses > 5, "{impulses} brakings");
    assert_eq!(ctl.t_switch(), demo.core.t_switch());
    assert_eq!(ctl.energy_target(), demo.core.energy_target());
}
