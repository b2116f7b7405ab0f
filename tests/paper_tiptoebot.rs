//! The tiptoebot case of Sect. 5 on the generated system: initial state (37), gains (38),
//! (40), LQR with Q = I, R = 2I, the switching rule of Sect. 5.4.

use controller::conditions;
use controller::levelset::lemma1_de;
use controller::*;
use dynamics_api::System;
use nalgebra::DMatrix;
use std::f64::consts::PI;
use systems::Tiptoebot;

fn setup() -> (Tiptoebot, LevelSet<2>, State<2>, Config<2>, SwitchRule<2>) {
    let s = Tiptoebot::default();
    let d = s.defaults().expect("tiptoebot has the paper's defaults");
    let ls = LevelSet::new(Gains::from_defaults(&d).unwrap(), d.energy_target).unwrap();
    let x0 = State::from(
        d.initial_state
            .expect("the description gives an initial state"),
    );
    let law = LinearLaw::lqr(
        &s,
        d.upright_q1,
        d.upright_q2,
        &DMatrix::identity(6, 6),
        &(DMatrix::identity(2, 2) * 2.0),
    )
    .unwrap();
    let rule = SwitchRule::paper(d.upright_q2);
    let mut cfg = Config::new(SwingLaw::LevelSet(ls), 20_000.0);
    cfg.catch = Some(Catch {
        law,
        rule: rule.clone(),
    });
    (s, ls, x0, cfg, rule)
}

#[test]
fn paper_defaults_are_eqs_36_to_40() {
    let (s, ls, x0, _, _) = setup();
    assert_eq!(x0.to_vec(), vec![PI, PI, 0.0, 0.0, 0.0, 0.0]);
    assert!((ls.e_des - (1.764 + 1.176 + 0.588)).abs() < 1e-12);
    assert_eq!(ls.gains.kp.as_slice(), &[70.0, 70.0]);
    assert_eq!(ls.gains.ke, 2.2);
    // Coiled up at (37): E = F = 0.
    assert!(x0.terms(&s).energy.abs() < 1e-12);
}

#[test]
fn paper_tiptoebot_swings_up_brakes_by_lemma_1_and_lqr_catches() {
    let (s, ls, x0, mut cfg, rule) = setup();
    cfg.hold = 20.0;
    let run = simulate(&s, &x0, &cfg, None).unwrap();
    let mut prev = f64::INFINITY;
    for smp in run.samples.iter().take_while(|s| s.mode != Mode::Caught) {
        assert!(
            smp.v <= prev + 1e-9 * (1.0 + prev),
            "V rose to {} at t = {}",
            smp.v,
            smp.t
        );
        prev = smp.v;
    }
    let brakings: Vec<&Event<2>> = run
        .events
        .iter()
        .filter(|e| e.kind == EventKind::Braking)
        .collect();
    assert!(brakings.len() >= 2);
    for e in &brakings {
        let want = lemma1_de(&e.before.terms(&s), &e.before);
        let tol = 1e-9 * want.abs() + 4.0 * f64::EPSILON * e.e_before.abs().max(1.0);
        assert!(
            ((e.e_after - e.e_before) - want).abs() <= tol,
            "t = {}",
            e.t
        );
        // Lemma 2: the formula is negative, and the jump in V agrees with it to 1e-9 relative
        // plus the float resolution of V, which inherits that of E (late brakings move V by
        // less than that).
        let dv = ls.lemma2_dv(&e.before.terms(&s), &e.before);
        let res = 8.0
            * f64::EPSILON
            * (e.v_before
                + ls.gains.ke * (e.e_before - ls.e_des).abs() * e.e_before.abs().max(1.0));
        assert!(
            dv < 0.0 && e.v_after <= e.v_before + res,
            "Lemma 2 at t = {}",
            e.t
        );
        assert!(
            ((e.v_after - e.v_before) - dv).abs() <= 1e-9 * dv.abs() + res,
            "t = {}",
            e.t
        );
    }
    // The first two brakings take out most of the energy error (the two drops of Fig. 3a).
    assert!(brakings[0].e_after - brakings[0].e_before < -1.0);
    let sum = run.summary(Some(&rule));
    let t_ls = sum.t_level_set.expect("V reaches 0.05");
    let t_sw = sum.t_switch.expect("the switching rule is met");
    assert!(t_ls < t_sw);
    assert!(sum.caught);
    let last = run.samples.last().unwrap();
    assert!(last.t >= t_sw + 19.999);
    assert!(
        wrap_angle(last.x.q2 - PI / 2.0).abs() < 0.01
            && last.x.q1.amax() < 0.01
            && last.x.q1dot.amax() < 0.05
    );
    // No reset happens in the paper's run ("virtual impulsive inputs are not applied").
    assert_eq!(sum.resets, 0);
}

#[test]
fn paper_tiptoebot_theorem_2_conditions() {
    let (s, ls, x0, _, _) = setup();
    let r = conditions::check(&s, &ls, &x0, 41, None);
    assert!(r.i.pointwise_holds() && r.i.bound_holds(), "{r}");
    assert!(r.ii.holds(), "{r}");
    // The spurious equilibrium is the hanging configuration q2* = -pi/2, E* = -Edes.
    assert_eq!(r.ii.spurious.len(), 1);
    let e = &r.ii.spurious[0];
    assert!((e.q2 + PI / 2.0).abs() < 1e-9 && (e.energy + ls.e_des).abs() < 1e-9);
    // (iii) fails at (37): the paper drops the Kp term, V(0) = 1/2 [Kp |q1|^2 + Ke Edes^2].
    let v0 = 0.5 * (70.0 * 2.0 * PI * PI + 2.2 * ls.e_des * ls.e_des);
    assert!((r.v0 - v0).abs() < 1e-9);
    assert!((r.v_spurious_min - 2.0 * 2.2 * ls.e_des * ls.e_des).abs() < 1e-9);
    assert!(!r.iii_holds());
}
