//! End-to-end runs on the hand-written fixtures; the same claims are tested against the
//! generated systems in the root package's `tests/paper_*.rs`.

mod common;
use controller::levelset::lemma1_de;
use controller::*;
use dynamics_api::System;
use nalgebra::DMatrix;

fn check_run<const N: usize, S: System<N>>(s: &S, run: &Run<N>, ls: &LevelSet<N>) {
    // V never increases over flows (consecutive samples) and jumps, before the switch.
    let mut prev: Option<&Sample<N>> = None;
    for smp in &run.samples {
        if smp.mode == Mode::Caught {
            break;
        }
        if let Some(p) = prev {
            assert!(
                smp.v <= p.v + 1e-9 * (1.0 + p.v),
                "V rose from {} to {} at t = {}",
                p.v,
                smp.v,
                smp.t
            );
        }
        prev = Some(smp);
    }
    for e in run.events.iter().filter(|e| e.kind == EventKind::Braking) {
        let t = e.before.terms(s);
        let want = lemma1_de(&t, &e.before);
        let de = e.e_after - e.e_before;
        // 1e-9 relative, plus the float resolution of E itself (dE is a difference of two Es).
        let tol = 1e-9 * want.abs() + 4.0 * f64::EPSILON * e.e_before.abs().max(1.0);
        assert!((de - want).abs() <= tol, "dE {de} vs Lemma 1 {want}");
        let dv = ls.lemma2_dv(&t, &e.before);
        // Float resolution of V, inherited from that of E.
        let res = 8.0
            * f64::EPSILON
            * (e.v_before
                + ls.gains.ke * (e.e_before - ls.e_des).abs() * e.e_before.abs().max(1.0));
        assert!(
            dv < 0.0 && e.v_after <= e.v_before + res,
            "braking must lower V (Lemma 2)"
        );
        assert!(((e.v_after - e.v_before) - dv).abs() <= 1e-9 * dv.abs() + res);
    }
}

#[test]
fn tiptoebot_fixture_swings_up_and_lqr_catches() {
    let s = common::tiptoebot();
    let d = s.defaults().unwrap();
    let ls = common::level_set(&s);
    let mut cfg = Config::new(SwingLaw::LevelSet(ls), 10_000.0);
    let law = LinearLaw::lqr(
        &s,
        d.upright_q1,
        d.upright_q2,
        &DMatrix::identity(6, 6),
        &(DMatrix::identity(2, 2) * 2.0),
    )
    .unwrap();
    let rule = SwitchRule::paper(d.upright_q2);
    cfg.catch = Some(Catch {
        law,
        rule: rule.clone(),
    });
    let run = simulate(&s, &common::x0(&s), &cfg, None).unwrap();
    check_run(&s, &run, &ls);
    let sum = run.summary(Some(&rule));
    assert!(sum.brakings >= 2);
    assert!(sum.t_level_set.is_some());
    assert!(sum.t_switch.is_some(), "no switch by t = {}", sum.t_final);
    assert!(sum.caught);
    let last = run.samples.last().unwrap();
    assert!(wrap_angle(last.x.q2 - d.upright_q2).abs() < 0.01 && last.x.q1.norm() < 0.01);
}

#[test]
fn rotary_fixture_ideal_braking_reaches_the_homoclinic_level_and_tau_s_catches() {
    let s = common::rotary();
    let d = s.defaults().unwrap();
    let ls = common::level_set(&s);
    let k = DMatrix::from_row_slice(1, 4, &[-1.4, 20.23, -1.14, 1.98]);
    let law = LinearLaw::from_gain(&s, d.upright_q1, d.upright_q2, k).unwrap();
    // The paper's poles: -37.0 +- 20.0i and -1.0 +- 1.2i.
    let p = law.closed_loop_poles(&s);
    assert!(p.iter().all(|z| z.0 < 0.0));
    let rule = SwitchRule::paper(d.upright_q2);
    let mut cfg = Config::new(SwingLaw::LevelSet(ls), 300.0);
    cfg.catch = Some(Catch {
        law,
        rule: rule.clone(),
    });
    let run = simulate(&s, &common::x0(&s), &cfg, None).unwrap();
    check_run(&s, &run, &ls);
    let sum = run.summary(Some(&rule));
    assert!(sum.t_switch.is_some() && sum.caught, "{sum:?}");
}

#[test]
fn summary_only_runs_give_the_recorded_runs_numbers() {
    // `record = false` (what a sweep uses) keeps no samples or events but the same summary.
    let s = common::rotary();
    let d = s.defaults().unwrap();
    let ls = common::level_set(&s);
    let k = DMatrix::from_row_slice(1, 4, &[-1.4, 20.23, -1.14, 1.98]);
    let law = LinearLaw::from_gain(&s, d.upright_q1, d.upright_q2, k).unwrap();
    let rule = SwitchRule::paper(d.upright_q2);
    let mut cfg = Config::new(SwingLaw::LevelSet(ls), 30.0);
    cfg.catch = Some(Catch {
        law,
        rule: rule.clone(),
    });
    for limit in [None, Some(0.3)] {
        cfg.torque_limit = limit;
        cfg.record = true;
        let full = simulate(&s, &common::x0(&s), &cfg, None).unwrap();
        cfg.record = false;
        let quiet = simulate(&s, &common::x0(&s), &cfg, None).unwrap();
        assert!(quiet.samples.is_empty() && quiet.events.is_empty());
        assert!(!full.samples.is_empty());
        let (a, mut b) = (full.summary(Some(&rule)), quiet.summary(Some(&rule)));
        assert!(!a.braking_de.is_empty() && b.braking_de.is_empty());
        b.braking_de = a.braking_de.clone();
        assert_eq!(a, b);
        // The running numbers agree with the recorded samples.
        let last = full.samples.last().unwrap();
        assert_eq!(a.t_final, last.t);
        let peak = full
            .samples
            .iter()
            .map(|s| s.u[0].abs())
            .fold(0.0, f64::max);
        assert_eq!(a.peak_torque[0], peak);
        let n = full
            .events
            .iter()
            .filter(|e| e.kind == EventKind::Braking)
            .count();
        assert_eq!(a.brakings, n);
    }
}
