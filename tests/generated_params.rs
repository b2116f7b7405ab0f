//! Generated systems built from parameters other than the description's defaults: the
//! constants computed once in `new` must follow the parameters. Compared with the symbolic
//! model evaluated at the same parameters.

use dynamics_api::{Matrix, System, Terms, Vector};
use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};

fn model(name: &str) -> dynamics_gen::Model {
    let path = format!(
        "{}/systems/descriptions/{name}.toml",
        env!("CARGO_MANIFEST_DIR")
    );
    dynamics_gen::model::load(&path, &std::fs::read_to_string(&path).unwrap()).unwrap()
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-10 * (1.0 + a.abs().max(b.abs()))
}

fn compare<const N: usize>(name: &str, s: &impl System<N>, params: &[f64], rng: &mut SmallRng) {
    let m = model(name);
    for _ in 0..20 {
        let q1 = Vector::<N>::from_fn(|_, _| rng.gen_range(-3.0..3.0));
        let q1d = Vector::<N>::from_fn(|_, _| rng.gen_range(-2.0..2.0));
        let (q2, q2d) = (rng.gen_range(-4.7..1.6), rng.gen_range(-2.0..2.0));
        let t: Terms<N> = s.terms(&q1, q2, &q1d, q2d);
        let (v1, vd1): (Vec<f64>, Vec<f64>) =
            (q1.iter().copied().collect(), q1d.iter().copied().collect());
        let e = m.evaluate_with(params, &v1, q2, &vd1, q2d).unwrap();
        let m11 = Matrix::<N>::from_fn(|i, j| e.m11[i][j]);
        let b = Matrix::<N>::from_fn(|i, j| e.b[i][j]);
        let pairs = [
            ((t.m11 - m11).amax(), t.m11.amax()),
            ((t.b - b).amax(), t.b.amax()),
            (
                (t.m12 - Vector::<N>::from_column_slice(&e.m12)).amax(),
                t.m12.amax(),
            ),
            (
                (t.h1 - Vector::<N>::from_column_slice(&e.h1)).amax(),
                t.h1.amax(),
            ),
            (
                (t.a - Vector::<N>::from_column_slice(&e.a)).amax(),
                t.a.amax(),
            ),
        ];
        for (k, (d, scale)) in pairs.iter().enumerate() {
            assert!(
                *d <= 1e-9 * (1.0 + scale),
                "{name}: block {k} differs by {d}"
            );
        }
        for (a, b) in [
            (t.m22, e.m22),
            (t.h2, e.h2),
            (t.potential, e.f),
            (t.energy, e.e),
        ] {
            assert!(close(a, b), "{name}: {a} vs {b}");
        }
    }
}

#[test]
fn rotary_pendulum_with_other_parameters() {
    let mut rng = SmallRng::seed_from_u64(1);
    let p = [0.02, 0.005, 0.004, 0.3];
    let s = systems::RotaryPendulum::new(systems::RotaryPendulumParams {
        gamma1: p[0],
        gamma2: p[1],
        gamma3: p[2],
        gamma4: p[3],
    });
    compare("rotary-pendulum", &s, &p, &mut rng);
    // The level set follows the parameters: E_des = gamma4.
    assert_eq!(s.defaults().unwrap().energy_target, 0.3);
}

#[test]
fn tiptoebot_with_other_parameters() {
    let mut rng = SmallRng::seed_from_u64(2);
    let p = [0.3, 0.2, 0.15, 0.5, 0.4, 0.7, 9.81];
    let s = systems::Tiptoebot::new(systems::TiptoebotParams {
        m1: p[0],
        m2: p[1],
        m3: p[2],
        l1: p[3],
        l2: p[4],
        l3: p[5],
        g: p[6],
    });
    compare("tiptoebot", &s, &p, &mut rng);
    let beta =
        (p[0] + p[1] + p[2]) * p[3] * p[6] + (p[1] + p[2]) * p[4] * p[6] + p[2] * p[5] * p[6];
    assert!(close(s.defaults().unwrap().energy_target, beta));
    assert!(close(s.a4, (p[1] + p[2]) * p[3] * p[4]));
}

#[test]
fn chain_with_other_parameters() {
    let mut rng = SmallRng::seed_from_u64(3);
    let p = [1.3, 0.7, 1.1, 0.9, 0.8, 1.2, 0.6, 1.4, 9.0];
    let s = systems::Chain4::new(systems::Chain4Params {
        m1: p[0],
        m2: p[1],
        m3: p[2],
        m4: p[3],
        l1: p[4],
        l2: p[5],
        l3: p[6],
        l4: p[7],
        g: p[8],
    });
    compare("chain-4", &s, &p, &mut rng);
}
