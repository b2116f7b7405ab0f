//! Dissipation in the plant, `M qdd + h + D qd + f sgn(qd) = [u; 0]`: with `u = 0` the
//! energy decays at the rate `qd' D qd + qd' f sgn(qd)` (the integrated energy against the
//! integral of the rate, by an independent integration), and the simulator's bookkeeping
//! (`Edot = u' q1dot - loss`) agrees with the energy it records.

use controller::dopri::{Dopri5, Options};
use controller::{Config, Gains, LevelSet, State, SwingLaw};
use dynamics_api::{System, Vector};

/// Integrates the free plant (u = 0) to `t_end`: returns `E(t_end) - E(0)` and the integral
/// of the dissipated power (Simpson's rule on each step's interpolant).
fn free_decay<const N: usize, S: System<N>>(s: &S, x0: State<N>, t_end: f64) -> (f64, f64) {
    let d = s.dissipation().expect("the system has dissipation");
    let mut f = |_t: f64, x: &State<N>| {
        let tm = x.terms(s);
        let (q1dd, q2dd) = d.accelerations(&tm, &x.q1dot, x.q2dot, &Vector::zeros());
        Ok(State::new(x.q1dot, x.q2dot, q1dd, q2dd))
    };
    let opts = Options {
        rtol: 1e-11,
        atol: 1e-12,
        h_max: 0.002,
        ..Options::default()
    };
    let mut stepper = Dopri5::new(0.0, x0, opts, &mut f).unwrap();
    let power = |x: &State<N>| d.power(&x.q1dot, x.q2dot);
    let (mut t, mut lost, mut x) = (0.0, 0.0, x0);
    while t < t_end {
        let step = stepper.step(t_end, &mut f).unwrap();
        let mid = step.eval(0.5 * (step.t0 + step.t1));
        lost += (step.t1 - step.t0) / 6.0 * (power(&x) + 4.0 * power(&mid) + power(&step.y1));
        (t, x) = (step.t1, step.y1);
    }
    (x.terms(s).energy - x0.terms(s).energy, lost)
}

#[test]
fn with_u_zero_the_energy_decays_at_the_dissipated_power() {
    // The URDF's damping (0.05 N m s/rad on both joints), generated code.
    let dp = systems::DoublePendulum::default();
    let x0 = State::new(Vector::<1>::new(0.4), -2.5, Vector::<1>::new(1.0), 2.0);
    let (de, lost) = free_decay(&dp, x0, 3.0);
    assert!(
        lost > 0.05 * x0.terms(&dp).energy.abs(),
        "the damping takes energy: {lost}"
    );
    assert!(
        (de + lost).abs() < 1e-7 * lost,
        "dE = {de}, dissipated {lost}"
    );
    // Damping and Coulomb friction from a [dissipation] table, interpreted.
    let path = format!(
        "{}/systems/descriptions/double-pendulum.toml",
        env!("CARGO_MANIFEST_DIR")
    );
    let text = std::fs::read_to_string(&path).unwrap()
        + "\n[dissipation]\njoint2 = { damping = \"0.02\", friction = \"0.003\" }\njoint1 = { friction = \"0.001\" }\n";
    let m = dynamics_gen::model::load(&path, &text).unwrap_or_else(|e| panic!("{e}"));
    let s = dynamics_gen::interpreted::Interpreted::<1>::new(&m).unwrap();
    let d = s.dissipation().unwrap();
    assert_eq!((d.damping_q1[0], d.damping_q2), (0.02, 0.05));
    assert_eq!((d.friction_q1[0], d.friction_q2), (0.003, 0.001));
    let (de, lost) = free_decay(&s, x0, 3.0);
    assert!(
        (de + lost).abs() < 1e-6 * lost,
        "dE = {de}, dissipated {lost}"
    );
}

#[test]
fn the_simulator_books_the_dissipated_energy() {
    let dp = systems::DoublePendulum::default();
    let up = dp.potential(&Vector::<1>::zeros(), 0.0);
    let gains = Gains::<1>::new(&[1.0], &[0.05], &[0.01], 0.01).unwrap();
    let ls = LevelSet::new(gains, up).unwrap();
    let x0 = State::new(Vector::<1>::zeros(), -3.0, Vector::<1>::zeros(), 0.0);
    let mut cfg = Config::new(SwingLaw::LevelSet(ls), 2.0);
    cfg.solver.h_max = 0.001;
    let run = controller::simulate(&dp, &x0, &cfg, None).unwrap();
    let conservative = {
        let mut c = cfg.clone();
        c.dissipation = false;
        controller::simulate(&dp, &x0, &c, None).unwrap()
    };
    let end = run.events.first().map_or(f64::INFINITY, |e| e.t);
    let d = dp.dissipation();
    let samples: Vec<_> = run.samples.iter().take_while(|s| s.t < end).collect();
    assert!(
        samples.len() > 100,
        "{} samples before the first event",
        samples.len()
    );
    let rate = |s: &controller::Sample<1>| {
        (s.u + s.brake).dot(&s.x.q1dot) - d.power(&s.x.q1dot, s.x.q2dot)
    };
    let (mut integral, mut lost) = (0.0, 0.0);
    for w in samples.windows(2) {
        let h = w[1].t - w[0].t;
        integral += 0.5 * h * (rate(w[0]) + rate(w[1]));
        lost +=
            0.5 * h * (d.power(&w[0].x.q1dot, w[0].x.q2dot) + d.power(&w[1].x.q1dot, w[1].x.q2dot));
    }
    let de = samples.last().unwrap().energy - samples[0].energy;
    assert!(lost > 1e-4, "energy was dissipated: {lost}");
    assert!(
        (de - integral).abs() < 1e-3 * lost,
        "dE = {de}, booked {integral}, lost {lost}"
    );
    let last = |r: &controller::Run<1>| r.samples.iter().rev().find(|s| s.t < end).unwrap().energy;
    assert!(
        last(&conservative) > last(&run),
        "--no-dissipation keeps more energy"
    );
}

fn simulate(s: &[&str]) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_underactuated"))
        .args(s)
        .output()
        .unwrap()
}

#[test]
fn a_damped_sweep_and_an_interpreted_run_work_from_the_command_line() {
    let dir = std::env::temp_dir().join(format!("underactuated-damped-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let desc = format!(
        "{}/systems/descriptions/double-pendulum.toml",
        env!("CARGO_MANIFEST_DIR")
    );
    // The description's law (Spong's, whose gains are its own: `--gains` would be refused).
    let out = simulate(&[
        "simulate", &desc, "--t-end", "2", "--switch", "box", "--json",
    ]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert!(
        err.contains("from the description") && err.contains("us each"),
        "{err}"
    );
    let out = simulate(&[
        "sweep",
        "double-pendulum",
        "--switch",
        "box",
        "--over",
        "joint1=-3.1:-2.9:2 joint2=-0.1:0.1:2",
        "--t-end",
        "2",
        "--threads",
        "1",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// The catch is designed on the plant it runs on: the double pendulum's linearization carries
/// its joint damping (`A`'s velocity block is the conservative one minus `M^-1 D`, checked
/// here against finite differences of the damped accelerations), and the LQR designed on it
/// holds the pendulum from 0.05 rad with the URDF's damping in the plant (the LQR designed on
/// the conservative model was lost from 0.001 rad in 0.33 s, its elbow at 141 rad/s).
#[test]
fn the_catch_of_a_damped_plant_is_designed_on_the_damped_linearization() {
    use controller::switch::{holding_input, linear_model};
    let s = systems::DoublePendulum::default();
    let d = System::dissipation(&s).expect("the URDF's damping");
    let def = s.defaults().expect("defaults");
    let up = State::new(def.upright_q1, def.upright_q2, Vector::zeros(), 0.0);
    let u = holding_input(&s, &up);
    let (a, _) = linear_model(&s, &up, &u);
    // Finite differences of the damped accelerations in the velocities, at the upright.
    let h = 1e-6;
    let acc = |x: &State<1>| {
        let t = x.terms(&s);
        let (q1dd, q2dd) = d.accelerations(&t, &x.q1dot, x.q2dot, &u);
        [q1dd[0], q2dd]
    };
    for (col, bump) in [(2usize, [h, 0.0]), (3, [0.0, h])] {
        let mut p = up;
        p.q1dot[0] += bump[0];
        p.q2dot += bump[1];
        let mut m = up;
        m.q1dot[0] -= bump[0];
        m.q2dot -= bump[1];
        let (fp, fm) = (acc(&p), acc(&m));
        for row in 0..2 {
            let fd = (fp[row] - fm[row]) / (2.0 * h);
            let lin = a[(2 + row, col)];
            assert!(
                (fd - lin).abs() <= 1e-6 * fd.abs().max(1.0),
                "d qdd_{row} / d qd_{col}: finite differences {fd}, linearization {lin}"
            );
        }
    }
    let out = simulate(&[
        "simulate",
        "double-pendulum",
        "--switch",
        "box",
        "--x0=0,0.05,0,0",
        "--switch-angle",
        "0.1",
        "--t-end",
        "5",
        "--json",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let js: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(js["end"], "completed", "{js}");
    assert_eq!(js["caught"], serde_json::Value::Bool(true), "{js}");
}

/// The swing law on the damped model (`controller::damped`): along a damped run, between
/// events, `V` changes at `-q1dd' Kc q1dot - Ke (E - Edes) R`, with `q1dd` the plant's damped
/// accelerations under the recorded torque and `R` the passive loss the active joint cannot
/// pay; on a conservative system the law is the paper's, run for run.
#[test]
fn the_damped_law_changes_v_at_its_derived_rate() {
    use controller::damped::DampedLaw;
    let dp = systems::DoublePendulum::default();
    let up = dp.potential(&Vector::<1>::zeros(), 0.0);
    let gains = Gains::<1>::new(&[0.1], &[0.0027], &[1e-4], 0.4452).unwrap();
    let ls = LevelSet::new(gains, up).unwrap();
    let law = DampedLaw { speed: 1.0 };
    let x0 = State::new(Vector::<1>::zeros(), -3.0, Vector::<1>::zeros(), 0.5);
    let mut cfg = Config::new(SwingLaw::LevelSet(ls), 3.0);
    cfg.solver.h_max = 0.0005;
    cfg.damped_law = Some(law);
    let run = controller::simulate(&dp, &x0, &cfg, None).unwrap();
    let end = run.events.first().map_or(f64::INFINITY, |e| e.t);
    let samples: Vec<_> = run.samples.iter().take_while(|s| s.t < end).collect();
    assert!(
        samples.len() > 100,
        "{} samples before the first event",
        samples.len()
    );
    let d = dp.dissipation();
    let rate = |s: &controller::Sample<1>| {
        let x = &s.x;
        let t = dp.terms(&x.q1, x.q2, &x.q1dot, x.q2dot);
        let (q1dd, _) = d.accelerations(&t, &x.q1dot, x.q2dot, &s.u);
        -q1dd.dot(&ls.gains.kc.component_mul(&x.q1dot))
            - ls.gains.ke * (t.energy - ls.e_des) * law.residual(x, &d)
    };
    let (mut integral, mut scale) = (0.0, 0.0);
    for w in samples.windows(2) {
        let h = w[1].t - w[0].t;
        integral += 0.5 * h * (rate(w[0]) + rate(w[1]));
        scale += 0.5 * h * (rate(w[0]).abs() + rate(w[1]).abs());
    }
    let dv = samples.last().unwrap().v - samples[0].v;
    assert!(scale > 1e-4, "V moved: {scale}");
    assert!(
        (dv - integral).abs() < 1e-3 * scale,
        "dV = {dv}, derived {integral}, scale {scale}"
    );
    // On the damped plant the damped law is not the paper's: the runs differ.
    let mut paper = cfg.clone();
    paper.damped_law = None;
    let p = controller::simulate(&dp, &x0, &paper, None).unwrap();
    assert_ne!(p.samples, run.samples);

    let ac = systems::Acrobot::default();
    assert!(ac.dissipation().is_none(), "the acrobot is conservative");
    let d_ac = ac.defaults().unwrap();
    let ls = LevelSet::new(Gains::from_defaults(&d_ac).unwrap(), d_ac.energy_target).unwrap();
    let x0 = State::new(Vector::<1>::zeros(), -3.0, Vector::<1>::zeros(), 0.0);
    let mut cfg = Config::new(SwingLaw::LevelSet(ls), 5.0);
    let paper = controller::simulate(&ac, &x0, &cfg, None).unwrap();
    cfg.damped_law = Some(law);
    let damped = controller::simulate(&ac, &x0, &cfg, None).unwrap();
    assert_eq!(paper.samples, damped.samples);
}
