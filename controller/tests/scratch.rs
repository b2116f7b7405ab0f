mod common;
use controller::*;
use dynamics_api::System;

#[test]
fn scratch_tiptoe() {
    let sys = common::tiptoebot();
    let d = sys.defaults().unwrap();
    let ls = LevelSet::new(Gains::from_defaults(&d).unwrap(), d.energy_target).unwrap();
    let x0 = State::new(d.q1, d.q2, d.q1dot, d.q2dot);
    let mut cfg = Config::new(SwingLaw::LevelSet(ls), 20000.0);
    let q = nalgebra::DMatrix::identity(6, 6);
    let r = nalgebra::DMatrix::identity(2, 2) * 2.0;
    let law = LinearLaw::lqr(&sys, d.upright_q1, d.upright_q2, &q, &r).unwrap();
    println!("poles {:?}", law.closed_loop_poles(&sys));
    cfg.catch = Some(Catch { law, rule: SwitchRule::paper(d.upright_q2) });
    let run = simulate(&sys, &x0, &cfg, None).unwrap();
    let s = run.summary(Some(&SwitchRule::paper(d.upright_q2)));
    println!("brakings {} tls {:?} tsw {:?} caught {} peak {:?} vfin {} maxinc {} mincond {} at {} final {:?}", s.brakings, s.t_level_set, s.t_switch, s.caught, s.peak_torque, s.v_final, s.max_v_increase, s.min_cond_i, s.t_min_cond_i, s.final_state);
    for e in run.events.iter().take(30) { println!("{:.4} {:?} dE={:.4} dV={:.4}", e.t, e.kind, e.e_after-e.e_before, e.v_after-e.v_before); }
    println!("steps {} evals {}", run.steps, run.rhs_evals);
}

#[test]
fn scratch_profile() {
    let sys = common::tiptoebot();
    let d = sys.defaults().unwrap();
    let ls = LevelSet::new(Gains::from_defaults(&d).unwrap(), d.energy_target).unwrap();
    let x0 = State::new(d.q1, d.q2, d.q1dot, d.q2dot);
    let cfg = Config::new(SwingLaw::LevelSet(ls), 2000.0);
    let run = simulate(&sys, &x0, &cfg, None).unwrap();
    let mut next = 1.0;
    let mut maxq2 = f64::NEG_INFINITY;
    for s in &run.samples {
        maxq2 = maxq2.max(s.x.q2);
        if s.t >= next {
            println!("t {:8.1} V {:.3e} E-Edes {:+.3e} q1 {:+.2e} {:+.2e} max q2 so far {:.4}", s.t, s.v, s.energy - d.energy_target, s.x.q1[0], s.x.q1[1], maxq2);
            next *= 2.0; maxq2 = f64::NEG_INFINITY;
        }
    }
    let mut min_err = f64::INFINITY;
    for s in &run.samples { min_err = min_err.min(wrap_angle(s.x.q2 - d.upright_q2).abs()); }
    println!("min angle err {min_err} resets {}", run.events.iter().filter(|e| matches!(e.kind, EventKind::ResetUp|EventKind::ResetDown)).count());
}

#[test]
fn scratch_rotary() {
    let sys = common::rotary();
    let d = sys.defaults().unwrap();
    let ls = LevelSet::new(Gains::from_defaults(&d).unwrap(), d.energy_target).unwrap();
    let x0 = State::new(d.q1, d.q2, d.q1dot, d.q2dot);
    let k = nalgebra::DMatrix::from_row_slice(1, 4, &[-1.4, 20.23, -1.14, 1.98]);
    let law = LinearLaw::from_gain(&sys, d.upright_q1, d.upright_q2, k).unwrap();
    println!("tau_s poles {:?}", law.closed_loop_poles(&sys));
    let lq = LinearLaw::lqr(&sys, d.upright_q1, d.upright_q2, &nalgebra::DMatrix::identity(4,4), &(nalgebra::DMatrix::identity(1,1)*2.0)).unwrap();
    println!("lqr K {} poles {:?}", lq.k, lq.closed_loop_poles(&sys));
    for brake in [Brake::Ideal, Brake::high_gain(), Brake::friction()] {
        let mut cfg = Config::new(SwingLaw::LevelSet(ls), 300.0);
        cfg.brake = brake;
        cfg.catch = Some(Catch { law: law.clone(), rule: SwitchRule::paper(d.upright_q2) });
        match simulate(&sys, &x0, &cfg, None) {
            Ok(run) => {
                let s = run.summary(Some(&SwitchRule::paper(d.upright_q2)));
                println!("{brake:?}: brakings {} resets {} tls {:?} tsw {:?} caught {} peak {:?} pb {:?} vfin {} maxinc {} mincond {} final {:?}", s.brakings, s.resets, s.t_level_set, s.t_switch, s.caught, s.peak_torque, s.peak_brake_torque, s.v_final, s.max_v_increase, s.min_cond_i, s.final_state);
            }
            Err(e) => println!("{brake:?}: {e}"),
        }
    }
    let fl = FantoniLozano::new(ls, &[d.kc[0]]).unwrap();
    let mut cfg = Config::new(SwingLaw::FantoniLozano(fl), 300.0);
    cfg.catch = Some(Catch { law: law.clone(), rule: SwitchRule::paper(d.upright_q2) });
    match simulate(&sys, &x0, &cfg, None) {
        Ok(run) => { let s = run.summary(Some(&SwitchRule::paper(d.upright_q2)));
            println!("FL: tls {:?} tsw {:?} caught {} peak {:?} vfin {} mincond {}", s.t_level_set, s.t_switch, s.caught, s.peak_torque, s.v_final, s.min_cond_i); }
        Err(e) => println!("FL: {e}"),
    }
}

#[test]
fn scratch_conditions() {
    let sys = common::tiptoebot();
    let d = sys.defaults().unwrap();
    let ls = LevelSet::new(Gains::from_defaults(&d).unwrap(), d.energy_target).unwrap();
    let x0 = State::new(d.q1, d.q2, d.q1dot, d.q2dot);
    println!("{}", controller::conditions::check(&sys, &ls, &x0, 61, None));
    let sys = common::rotary();
    let d = sys.defaults().unwrap();
    let ls = LevelSet::new(Gains::from_defaults(&d).unwrap(), d.energy_target).unwrap();
    let x0 = State::new(d.q1, d.q2, d.q1dot, d.q2dot);
    println!("{}", controller::conditions::check(&sys, &ls, &x0, 61, None));
}
