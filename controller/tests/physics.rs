//! The physics behind the controller, on the hand-written fixtures: passivity, `Vdot`,
//! Lemma 1, Lemma 2 and the impulse line.

mod common;
use controller::levelset::{b_inverse, brake_jump, lemma1_de};
use controller::*;
use dynamics_api::{System, Vector};
use rand::{rngs::SmallRng, Rng, SeedableRng};

fn random_state<const N: usize>(rng: &mut SmallRng) -> State<N> {
    State::new(
        Vector::from_fn(|_, _| rng.gen_range(-2.0..2.0)),
        rng.gen_range(-4.5..1.5),
        Vector::from_fn(|_, _| rng.gen_range(-3.0..3.0)),
        rng.gen_range(-3.0..3.0),
    )
}

fn flow<const N: usize, S: System<N>>(s: &S, x: &State<N>, u: &Vector<N>) -> State<N> {
    let t = x.terms(s);
    let (q1dd, q2dd) = t.accelerations(u);
    State::new(x.q1dot, x.q2dot, q1dd, q2dd)
}

/// `d/dt f(x(t))` by central differences along the flow under a fixed input.
fn rate<const N: usize, S: System<N>>(
    s: &S,
    x: &State<N>,
    u: &Vector<N>,
    f: &dyn Fn(&State<N>) -> f64,
) -> f64 {
    let h = 1e-6;
    let d = flow(s, x, u);
    (f(&x.add_scaled(h, &d)) - f(&x.add_scaled(-h, &d))) / (2.0 * h)
}

fn check_system<const N: usize, S: System<N>>(s: &S) {
    let d = s.defaults().unwrap();
    let ls = LevelSet::new(Gains::from_defaults(&d).unwrap(), d.energy_target).unwrap();
    let mut rng = SmallRng::seed_from_u64(7);
    for _ in 0..50 {
        let x = random_state::<N>(&mut rng);
        let t = x.terms(s);
        let u = ls.law(&t, &x).unwrap();
        // Passivity: Edot = u' q1dot.
        let edot = rate(s, &x, &u, &|y| y.terms(s).energy);
        assert!(
            (edot - u.dot(&x.q1dot)).abs() < 1e-6 * (1.0 + edot.abs()),
            "Edot {edot} vs {}",
            u.dot(&x.q1dot)
        );
        // Vdot (24) against finite differences, and (28) under the law (23a).
        let vdot_fd = rate(s, &x, &u, &|y| ls.v(&y.terms(s), y));
        let vdot = ls.vdot(&t, &x, &u);
        assert!(
            (vdot - vdot_fd).abs() < 1e-5 * (1.0 + vdot.abs()),
            "Vdot {vdot} vs {vdot_fd}"
        );
        assert!((vdot + ls.braking_function(&t, &x, &u)).abs() < 1e-9 * (1.0 + vdot.abs()));
        // Braking: Lemma 1, Lemma 2, and the passive momentum M12' q1dot + M22 q2dot kept (12).
        let after = brake_jump(&t, &x);
        let ta = after.terms(s);
        let de = ta.energy - t.energy;
        assert!((de - lemma1_de(&t, &x)).abs() <= 1e-12 * (1.0 + de.abs()));
        let dv = ls.v(&ta, &after) - ls.v(&t, &x);
        assert!(
            (dv - ls.lemma2_dv(&t, &x)).abs() <= 1e-10 * (1.0 + dv.abs()),
            "dV {dv} vs {}",
            ls.lemma2_dv(&t, &x)
        );
        let p = |tt: &dynamics_api::Terms<N>, y: &State<N>| tt.m12.dot(&y.q1dot) + tt.m22 * y.q2dot;
        assert!((p(&ta, &after) - p(&t, &x)).abs() < 1e-12);
        assert_eq!(after.q1dot, Vector::<N>::zeros());
        // B^-1 is the Schur complement: B B^-1 = I.
        assert!((t.b * b_inverse(&t) - dynamics_api::Matrix::<N>::identity()).norm() < 1e-10);
    }
}

#[test]
fn rotary_fixture_physics() {
    check_system(&common::rotary());
}

#[test]
fn tiptoebot_fixture_physics() {
    check_system(&common::tiptoebot());
}

#[test]
fn fantoni_lozano_gives_vdot_minus_q1dot_kdelta_q1dot() {
    let s = common::rotary();
    let d = s.defaults().unwrap();
    let ls = LevelSet::new(Gains::from_defaults(&d).unwrap(), d.energy_target).unwrap();
    let fl = FantoniLozano::new(ls, &[0.2]).unwrap();
    let mut rng = SmallRng::seed_from_u64(3);
    for _ in 0..20 {
        let x = random_state::<1>(&mut rng);
        let t = x.terms(&s);
        let u = fl.law(&t, &x).unwrap();
        let vdot = ls.vdot(&t, &x, &u);
        let want = -0.2 * x.q1dot[0] * x.q1dot[0];
        assert!(
            (vdot - want).abs() < 1e-9 * (1.0 + want.abs()),
            "{vdot} vs {want}"
        );
    }
}

#[test]
fn energy_is_conserved_without_input() {
    // A pure flow with u = 0 through the simulator's integrator (fixture consistency).
    let s = common::tiptoebot();
    let x0 = State::new(
        Vector::<2>::new(0.3, -0.5),
        0.2,
        Vector::<2>::new(1.0, -0.4),
        0.7,
    );
    let e0 = x0.terms(&s).energy;
    let mut f = |_t: f64, y: &State<2>| Ok(flow(&s, y, &Vector::zeros()));
    let mut st = controller::dopri::Dopri5::new(0.0, x0, Default::default(), &mut f).unwrap();
    while st.t < 5.0 {
        st.step(5.0, &mut f).unwrap();
    }
    let e1 = st.y.terms(&s).energy;
    assert!((e1 - e0).abs() < 1e-7, "energy drift {}", e1 - e0);
}
