//! Rigid bodies and gravity: `M` and `F` of the body-form descriptions against closed forms
//! derived by hand or taken from their sources (symbolically: equal expressions have equal
//! ids in normal form; and numerically, with the source's formula in the source's own
//! coordinates carried to ours, so that the hand substitution is checked too).

mod common;

use common::{
    assert_entries, assert_numerically, assert_potential, close, congruence, description,
    lumped_value, Rng,
};
use dynamics_gen::model::Model;
use nalgebra::{DMatrix, DVector};
use std::f64::consts::FRAC_PI_2;

/// The acrobot in Spong's form (coordinates: q1 = elbow, q2 = shoulder from the horizontal).
#[test]
fn acrobot_bodies_give_spongs_mass_matrix_and_potential() {
    let mut m = description("acrobot");
    assert_entries(
        &mut m,
        &[
            ((0, 0), "m2*lc2^2 + ic2"),
            ((0, 1), "m2*(lc2^2 + l1*lc2*cos(elbow)) + ic2"),
            (
                (1, 1),
                "m1*lc1^2 + m2*(l1^2 + lc2^2 + 2*l1*lc2*cos(elbow)) + ic1 + ic2",
            ),
        ],
    );
    assert_potential(
        &mut m,
        "(m1*lc1 + m2*l1)*g*sin(shoulder) + m2*lc2*g*sin(shoulder + elbow)",
    );
}

/// Fantoni & Lozano, Ch. 7: D = [[d11, I2], [I2, I2]] in (pendulum, wheel) order, potential
/// mbar g (cos q - 1) with q from the upward vertical. Ours: (wheel, pendulum), pendulum =
/// q + pi/2, so F = mbar g (cos q - 1) + mbar g.
#[test]
fn reaction_wheel_is_fantoni_and_lozanos_inertia_wheel_pendulum() {
    let mut m = description("reaction-wheel");
    assert_entries(
        &mut m,
        &[
            ((0, 0), "i2"),
            ((0, 1), "i2"),
            ((1, 1), "m1*lc1^2 + m2*l1^2 + i1 + i2"),
        ],
    );
    assert_potential(&mut m, "(m1*lc1 + m2*l1)*g*sin(pendulum)");

    let (m1, m2, l1, lc1, i1, i2, g) = (0.02, 0.3, 0.125, 0.063, 47e-6, 32e-6, 9.804);
    let mbar = m1 * lc1 + m2 * l1;
    let d11 = m1 * lc1 * lc1 + m2 * l1 * l1 + i1 + i2;
    assert_numerically(&m, 30, 1e-13, |q| {
        let book_q = q[1] - FRAC_PI_2;
        let book_f = mbar * g * (book_q.cos() - 1.0);
        // (book q, book wheel) = T (wheel, pendulum) + const.
        let t = [[0.0, 1.0], [1.0, 0.0]];
        (congruence([[d11, i2], [i2, i2]], t), book_f + mbar * g)
    });
}

/// The textbook cart-pole with th from the upward vertical, clockwise positive:
/// M = [[mc + mp, mp l cos th], [., 4/3 mp l^2]], F = mp g l cos th; ours: pole = pi/2 - th.
#[test]
fn cart_pole_is_the_textbook_cart_pole() {
    let mut m = description("cart-pole");
    assert_entries(
        &mut m,
        &[
            ((0, 0), "mc + mp"),
            ((0, 1), "-mp*l*sin(pole)"),
            ((1, 1), "4/3*mp*l^2"),
        ],
    );
    assert_potential(&mut m, "mp*g*l*sin(pole)");

    let (mc, mp, l, g) = (1.0, 0.1, 0.5, 9.8);
    assert_numerically(&m, 30, 1e-13, |q| {
        let th = FRAC_PI_2 - q[1];
        let book = [
            [mc + mp, mp * l * th.cos()],
            [mp * l * th.cos(), 4.0 / 3.0 * mp * l * l],
        ];
        let t = [[1.0, 0.0], [0.0, -1.0]];
        (congruence(book, t), mp * g * l * th.cos())
    });
}

/// Spong's theta form in his coordinates (s: shoulder from the horizontal, e: elbow relative
/// to link 1): D = [[t1 + t2 + 2 t3 cos e, t2 + t3 cos e], [., t2]], P = t4 g sin s +
/// t5 g sin(s + e). Ours: s = shoulder + pi/2, e = link2 - shoulder - pi/2.
#[test]
fn pendubot_is_spongs_theta_form() {
    let mut m = description("pendubot");
    assert_entries(
        &mut m,
        &[
            ((0, 0), "theta1"),
            ((0, 1), "theta3*sin(link2 - shoulder)"),
            ((1, 1), "theta2"),
        ],
    );
    assert_potential(&mut m, "g*(theta4*cos(shoulder) + theta5*sin(link2))");

    let th: Vec<f64> = (1..=5)
        .map(|i| lumped_value(&m, &format!("theta{i}")))
        .collect();
    let g = 9.82;
    assert_numerically(&m, 30, 1e-13, |q| {
        let s = q[0] + FRAC_PI_2;
        let e = q[1] - q[0] - FRAC_PI_2;
        let c = e.cos();
        let d = [
            [th[0] + th[1] + 2.0 * th[2] * c, th[1] + th[2] * c],
            [th[1] + th[2] * c, th[1]],
        ];
        let t = [[1.0, 0.0], [-1.0, 1.0]];
        let p = th[3] * g * s.sin() + th[4] * g * (s + e).sin();
        (congruence(d, t), p)
    });
}

/// The source's own equations: Deisenroth (2010), App. C, as printed in PILCO's
/// `dynamics_pendubot.m` (UCL-SML/pilco-matlab): two uniform rods, absolute angles th1, th2
/// from the upward vertical, `A [th1dd; th2dd] = b` with the torque `f` on the inner link,
/// and the total energy. Ours: th1 = shoulder, th2 = link2 - pi/2, so the velocities agree
/// and `M` must equal `A`, `F` the energy's potential part, and the accelerations `A^-1 b`.
#[test]
fn pendubot_matches_deisenroths_equations() {
    let m = description("pendubot");
    let (m1, m2, l1, l2, g) = (0.5, 0.5, 0.5, 0.5, 9.82);
    let (i1, i2) = (m1 * l1 * l1 / 12.0, m2 * l2 * l2 / 12.0);
    let mut rng = Rng::new(2010);
    for _ in 0..30 {
        let (s, l) = (rng.uniform(-3.2, 3.2), rng.uniform(-3.2, 3.2));
        let (sd, ld) = (rng.uniform(-4.0, 4.0), rng.uniform(-4.0, 4.0));
        let f = rng.uniform(-2.0, 2.0);
        let (th1, th2) = (s, l - FRAC_PI_2);
        let c = (th1 - th2).cos();
        let sn = (th1 - th2).sin();
        let a = [
            [l1 * l1 * (0.25 * m1 + m2) + i1, 0.5 * m2 * l1 * l2 * c],
            [0.5 * m2 * l1 * l2 * c, l2 * l2 * 0.25 * m2 + i2],
        ];
        let b = [
            g * l1 * th1.sin() * (0.5 * m1 + m2) - 0.5 * m2 * l1 * l2 * ld * ld * sn + f,
            0.5 * m2 * l2 * (l1 * sd * sd * sn + g * th2.sin()),
        ];
        let potential =
            m1 * g * l1 * th1.cos() / 2.0 + m2 * g * (l1 * th1.cos() + l2 * th2.cos() / 2.0);
        let kinetic = m1 * l1 * l1 * sd * sd / 8.0
            + i1 * sd * sd / 2.0
            + m2 / 2.0 * (l1 * l1 * sd * sd + l2 * l2 * ld * ld / 4.0 + l1 * l2 * sd * ld * c)
            + i2 * ld * ld / 2.0;

        let e = m.evaluate(&[s], l, &[sd], ld).unwrap();
        let ours = [[e.m11[0][0], e.m12[0]], [e.m12[0], e.m22]];
        for i in 0..2 {
            for j in 0..2 {
                assert!(
                    close(ours[i][j], a[i][j], 1e-13),
                    "M[{i}][{j}] at {s}, {l}: ours {}, source {}",
                    ours[i][j],
                    a[i][j]
                );
            }
        }
        assert!(
            close(e.f, potential, 1e-13),
            "F: ours {}, source {potential}",
            e.f
        );
        assert!(
            close(e.e, kinetic + potential, 1e-13),
            "E: ours {}, source {}",
            e.e,
            kinetic + potential
        );
        // Accelerations from M qdd + h = [f; 0] against A^-1 b.
        let solve = |mm: [[f64; 2]; 2], r: [f64; 2]| {
            let det = mm[0][0] * mm[1][1] - mm[0][1] * mm[1][0];
            [
                (mm[1][1] * r[0] - mm[0][1] * r[1]) / det,
                (mm[0][0] * r[1] - mm[1][0] * r[0]) / det,
            ]
        };
        let got = solve(ours, [f - e.h1[0], -e.h2]);
        let want = solve(a, b);
        for k in 0..2 {
            assert!(
                close(got[k], want[k], 1e-12),
                "acceleration {k} at ({s}, {l}, {sd}, {ld}), torque {f}: ours {}, source {}",
                got[k],
                want[k]
            );
        }
    }
}

/// The rotary pendulum from its arm and pendulum: symbolically (41)-(42) with the gammas of
/// the rods, numerically every term of rotary-pendulum.toml given those gammas, and the
/// gammas are the printed (43) to its last digit.
#[test]
fn rotary_pendulum_bodies_reduce_to_the_lumped_form() {
    let mut m = description("rotary-pendulum-body");
    assert_entries(
        &mut m,
        &[
            ((0, 0), "gamma1 + gamma2*cos(theta)^2"),
            ((0, 1), "gamma3*sin(theta)"),
            ((1, 1), "gamma2"),
        ],
    );
    assert_potential(&mut m, "gamma4*sin(theta)");

    let gammas: Vec<f64> = (1..=4)
        .map(|i| lumped_value(&m, &format!("gamma{i}")))
        .collect();
    let printed = [0.0120, 0.0042, -0.0038, 0.1190];
    for (i, (&got, &want)) in gammas.iter().zip(&printed).enumerate() {
        assert!(
            (got - want).abs() <= 0.5e-4,
            "gamma{}: the physical parameters give {got}, (43) prints {want}",
            i + 1
        );
    }

    let lumped = description("rotary-pendulum");
    let mut rng = Rng::new(41);
    for _ in 0..30 {
        let (phi, theta) = (rng.uniform(-3.2, 3.2), rng.uniform(-3.2, 3.2));
        let (phid, thetad) = (rng.uniform(-3.0, 3.0), rng.uniform(-3.0, 3.0));
        let body = m.evaluate(&[phi], theta, &[phid], thetad).unwrap();
        let want = lumped
            .evaluate_with(&gammas, &[phi], theta, &[phid], thetad)
            .unwrap();
        let pairs = [
            ("M11", body.m11[0][0], want.m11[0][0]),
            ("M12", body.m12[0], want.m12[0]),
            ("M22", body.m22, want.m22),
            ("h1", body.h1[0], want.h1[0]),
            ("h2", body.h2, want.h2),
            ("B", body.b[0][0], want.b[0][0]),
            ("A", body.a[0], want.a[0]),
            ("F", body.f, want.f),
            ("E", body.e, want.e),
        ];
        for (name, got, exp) in pairs {
            assert!(
                close(got, exp, 1e-12),
                "{name} at (phi, theta, phidot, thetadot) = ({phi}, {theta}, {phid}, {thetad}): bodies {got}, lumped {exp}"
            );
        }
    }
}

/// Each new system's upright is an equilibrium (grad F = 0) and its linearization there is
/// controllable: x' = [[0, I], [-M^-1 K, 0]] x + [0; M^-1 e_q1] u with K the Hessian of F.
#[test]
fn uprights_are_controllable_equilibria() {
    for (name, upright) in [
        ("reaction-wheel", [0.0, FRAC_PI_2]),
        ("cart-pole", [0.0, FRAC_PI_2]),
        ("pendubot", [0.0, FRAC_PI_2]),
        ("rotary-pendulum-body", [0.0, FRAC_PI_2]),
    ] {
        let mut m = description(name);
        check_controllable_equilibrium(&mut m, &upright, name);
    }
}

fn check_controllable_equilibrium(m: &mut Model, q: &[f64], name: &str) {
    let coords = m.coords();
    let n = coords.len();
    let mut v = m.default_values();
    m.set_state(&mut v, q, &vec![0.0; n]);
    let mut k = DMatrix::zeros(n, n);
    for (i, &qi) in coords.iter().enumerate() {
        let d = m.graph.diff(m.f, qi);
        let d = m.graph.expand(d);
        let grad = m.graph.eval(d, &v);
        let scale = m.graph.eval(m.f, &v).abs().max(1.0);
        assert!(
            grad.abs() <= 1e-12 * scale,
            "{name}: dF/d{} = {grad} at the upright {q:?}",
            m.graph.name(qi)
        );
        for (j, &qj) in coords.iter().enumerate() {
            let dd = m.graph.diff(d, qj);
            k[(i, j)] = m.graph.eval(dd, &v);
        }
    }
    let minv = m.eval_m(&v).try_inverse().expect("M invertible");
    let mut a = DMatrix::zeros(2 * n, 2 * n);
    a.view_mut((0, n), (n, n))
        .copy_from(&DMatrix::identity(n, n));
    a.view_mut((n, 0), (n, n)).copy_from(&(-&minv * &k));
    let mut b = DVector::zeros(2 * n);
    b.rows_mut(n, n).copy_from(&minv.column(0));
    let mut c = DMatrix::zeros(2 * n, 2 * n);
    let mut col = b;
    for j in 0..2 * n {
        c.set_column(j, &col);
        col = &a * &col;
    }
    let sv = c.clone().svd(false, false).singular_values;
    let ratio = sv.min() / sv.max();
    assert!(
        ratio > 1e-10,
        "{name}: the linearization at the upright is not controllable (singular values {sv:?})"
    );
}
