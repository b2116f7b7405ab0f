//! The law (23a) and the scale-free catch do not depend on the gains' common scale: with
//! `Kp, Kd, Kc, Ke` all multiplied by 1e-3 or 1e3 the brakings, the switch, the catch and every
//! reported outcome are the same; under the paper's rule `V <= 0.05` the time to the level set is not.

use controller::switch::default_catch;
use controller::*;
use dynamics_api::System;

struct Result {
    braking_times: Vec<f64>,
    out: Outcome,
    caught: bool,
    t_level: Option<f64>,
}

fn run<const N: usize, S: System<N>>(s: &S, factor: f64, scale_free: bool, t_end: f64) -> Result {
    let d = s.defaults().unwrap();
    let mut g = Gains::from_defaults(&d).unwrap();
    g.kp *= factor;
    g.kd *= factor;
    g.kc *= factor;
    g.ke *= factor;
    let ls = LevelSet::new(g, d.energy_target).unwrap();
    let free = SwitchRule::for_system(
        s,
        d.upright_q1,
        d.upright_q2,
        d.energy_target,
        &Tolerances::default(),
    )
    .unwrap();
    let rule = if scale_free {
        free.clone()
    } else {
        SwitchRule::paper(d.upright_q2)
    };
    let (_, law) = default_catch(s, &free, None).unwrap();
    let mut cfg = Config::new(SwingLaw::LevelSet(ls), t_end);
    cfg.level = rule.v_level(&ls);
    cfg.catch = Some(Catch {
        law,
        rule: rule.clone(),
    });
    let x0 = State::from(
        d.initial_state
            .expect("the description gives an initial state"),
    );
    let r = simulate(s, &x0, &cfg, None).unwrap();
    let sum = r.summary(Some(&rule));
    Result {
        braking_times: r
            .events
            .iter()
            .filter(|e| e.kind == EventKind::Braking)
            .map(|e| e.t)
            .collect(),
        out: Outcome::of(s, &r, &rule, cfg.hold),
        caught: sum.caught,
        t_level: sum.t_level_set,
    }
}

fn close(a: Option<f64>, b: Option<f64>, tol: f64) -> bool {
    match (a, b) {
        (Some(x), Some(y)) => (x - y).abs() <= tol * x.abs().max(1.0),
        (None, None) => true,
        _ => false,
    }
}

fn same(a: &Result, b: &Result) {
    assert_eq!(a.braking_times.len(), b.braking_times.len());
    for (x, y) in a.braking_times.iter().zip(&b.braking_times) {
        assert!((x - y).abs() <= 1e-7 * x.max(1.0), "braking at {x} vs {y}");
    }
    assert_eq!(a.out.brakings, b.out.brakings);
    assert_eq!(a.caught, b.caught);
    for (x, y) in [
        (a.out.t_switch, b.out.t_switch),
        (a.out.t_caught, b.out.t_caught),
        (a.out.t_level_set, b.out.t_level_set),
        (a.t_level, b.t_level),
    ] {
        assert!(close(x, y, 1e-8), "{x:?} vs {y:?}");
    }
    for (x, y) in a
        .out
        .peak_swing
        .iter()
        .chain(&a.out.peak_catch)
        .zip(b.out.peak_swing.iter().chain(&b.out.peak_catch))
    {
        assert!((x - y).abs() <= 1e-6 * x.max(1e-3), "peak {x} vs {y}");
    }
}

#[test]
fn rotary_pendulum_outcomes_do_not_depend_on_the_gains_scale() {
    let s = systems::RotaryPendulum::default();
    let base = run(&s, 1.0, true, 100.0);
    assert!(base.out.t_caught.is_some() && base.caught, "{:?}", base.out);
    for f in [1e-3, 1e3] {
        same(&base, &run(&s, f, true, 100.0));
    }
}

#[test]
fn tiptoebot_outcomes_do_not_depend_on_the_gains_scale_and_switch_as_under_the_paper_rule() {
    let s = systems::Tiptoebot::default();
    let base = run(&s, 1.0, true, 3000.0);
    assert!(base.out.t_caught.is_some() && base.caught, "{:?}", base.out);
    for f in [1e-3, 1e3] {
        same(&base, &run(&s, f, true, 3000.0));
    }
    // The same physics as the paper's rule: the passive angle's tolerance decides the switch.
    let paper = run(&s, 1.0, false, 3000.0);
    assert!(close(paper.out.t_switch, base.out.t_switch, 1e-9));
    assert_eq!(paper.braking_times.len(), base.braking_times.len());
    // Under the paper's rule `V <= 0.05`, scaling the gains by 1e3 moves the time to the level
    // set from 30 s to 2146 s (V is 1e3 times larger).
    let big = run(&s, 1e3, false, 3000.0);
    assert!(
        !close(big.t_level, paper.t_level, 1e-3),
        "{:?} {:?}",
        big.t_level,
        paper.t_level
    );
}
