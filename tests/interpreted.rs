//! The interpreted model (a description file run with no generated code) against the
//! generated code of the same description: every term, the Jacobians, the dissipation and
//! the drawing, at random states.

use dynamics_api::{System, Vector};
use dynamics_gen::interpreted::Interpreted;
use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};

fn model(file: &str) -> dynamics_gen::Model {
    let path = format!("{}/systems/descriptions/{file}", env!("CARGO_MANIFEST_DIR"));
    dynamics_gen::load_file(std::path::Path::new(&path)).unwrap_or_else(|e| panic!("{e}"))
}

fn close(what: &str, a: f64, b: f64, scale: f64) {
    assert!(
        (a - b).abs() <= 1e-10 * (scale + a.abs().max(b.abs())),
        "{what}: interpreted {a} vs generated {b}"
    );
}

fn same<const N: usize, S: System<N>>(generated: &S, file: &str) {
    let interp = Interpreted::<N>::new(&model(file)).expect("N active coordinates");
    assert!(interp
        .evaluation()
        .is_some_and(|e| e.contains("from the description")));
    assert_eq!(interp.info().params, generated.info().params);
    assert_eq!(interp.overridden(), generated.overridden());
    assert_eq!(interp.dissipation(), generated.dissipation());
    let mut rng = SmallRng::seed_from_u64(7);
    for _ in 0..25 {
        let q1 = Vector::<N>::from_fn(|_, _| rng.gen_range(-3.0..3.0));
        let q1dot = Vector::<N>::from_fn(|_, _| rng.gen_range(-2.0..2.0));
        let (q2, q2dot) = (rng.gen_range(-4.0..1.5), rng.gen_range(-2.0..2.0));
        let u = Vector::<N>::from_fn(|_, _| rng.gen_range(-1.0..1.0));
        let (a, b) = (
            interp.terms(&q1, q2, &q1dot, q2dot),
            generated.terms(&q1, q2, &q1dot, q2dot),
        );
        let s = b.m22.abs() + b.h2.abs();
        close("m22", a.m22, b.m22, s);
        close("h2", a.h2, b.h2, s);
        close("energy", a.energy, b.energy, b.energy.abs());
        for (x, y) in a
            .m11
            .iter()
            .zip(b.m11.iter())
            .chain(a.b.iter().zip(b.b.iter()))
        {
            close("M11 / B", *x, *y, s);
        }
        for (x, y) in
            a.h1.iter()
                .zip(b.h1.iter())
                .chain(a.a.iter().zip(b.a.iter()))
        {
            close("h1 / A", *x, *y, s);
        }
        let (la, lb) = (
            interp.linearize(&q1, q2, &q1dot, q2dot, &u),
            generated.linearize(&q1, q2, &q1dot, q2dot, &u),
        );
        let scale = lb.dq2dd_dq2.abs() + lb.dq2dd_du.amax() + 1.0;
        close("dq2dd/dq2", la.dq2dd_dq2, lb.dq2dd_dq2, scale);
        close("dq2dd/dq2dot", la.dq2dd_dq2dot, lb.dq2dd_dq2dot, scale);
        for (x, y) in la.dq1dd_dq1.iter().zip(lb.dq1dd_dq1.iter()) {
            close("dq1dd/dq1", *x, *y, scale);
        }
        for (x, y) in la.dq2dd_du.iter().zip(lb.dq2dd_du.iter()) {
            close("dq2dd/du", *x, *y, scale);
        }
        let mut pa = [dynamics_api::Point::origin(); 16];
        let mut pb = pa;
        let na = interp.points_into(&q1, q2, &mut pa);
        assert_eq!(na, generated.points_into(&q1, q2, &mut pb));
        for (x, y) in pa[..na].iter().zip(&pb[..na]) {
            assert!((x - y).norm() < 1e-12, "points");
        }
    }
    let d = generated
        .defaults()
        .map(|d| (d.upright_q2, d.energy_target));
    let e = interp.defaults().map(|d| (d.upright_q2, d.energy_target));
    assert_eq!(d.map(|x| x.0), e.map(|x| x.0));
    if let (Some(d), Some(e)) = (d, e) {
        close("energy target", d.1, e.1, 1.0);
    }
}

#[test]
fn interpreted_models_equal_the_generated_code() {
    same(&systems::AcrobotUrdf::default(), "acrobot-urdf.toml");
    same(&systems::DoublePendulum::default(), "double-pendulum.toml");
    same(&systems::Tiptoebot::default(), "tiptoebot.toml");
    same(&systems::CartPole::default(), "cart-pole.toml");
}

#[test]
fn interpreted_parameters_are_those_of_the_generated_code() {
    let g = systems::DoublePendulum::default();
    let i = Interpreted::<1>::new(&model("double-pendulum.toml")).unwrap();
    let mut p = g.parameters();
    p[0] *= 1.5;
    let (g2, i2) = (
        g.with_parameters(&p).unwrap(),
        i.with_parameters(&p).unwrap(),
    );
    let (q1, qd) = (Vector::<1>::new(0.4), Vector::<1>::new(-0.3));
    let (a, b) = (i2.terms(&q1, 0.2, &qd, 1.0), g2.terms(&q1, 0.2, &qd, 1.0));
    close("energy", a.energy, b.energy, 1.0);
    assert_ne!(a.energy, i.terms(&q1, 0.2, &qd, 1.0).energy);
}
