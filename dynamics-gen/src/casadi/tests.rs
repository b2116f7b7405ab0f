use super::*;

#[test]
fn shim_errors_come_back_as_rust_errors() {
    let a = Sx::sym("a", 2, 2).unwrap();
    let b = Sx::sym("b", 3, 1).unwrap();
    let err = a.mtimes(&b).unwrap_err();
    match &err {
        CasadiError::Shim { what, message } => {
            assert_eq!(what, "mtimes");
            assert!(message.contains("incompatible dimensions"), "{message}");
        }
        other => panic!("unexpected error {other:?}"),
    }
    // The thread still works after the failure.
    let c = a.mtimes(&Sx::sym("c", 2, 1).unwrap()).unwrap();
    assert_eq!(c.shape(), (2, 1));
    assert!(a.get(2, 0).is_err());
    assert!(a.add(&b).is_err());
    let f = Function::new("f", &[&a], &[&c], true);
    assert!(
        f.is_err(),
        "an output depending on a free symbol must be refused"
    );
}

#[test]
fn eval_rejects_wrong_input_sizes() {
    let x = Sx::sym("x", 2, 1).unwrap();
    let f = Function::new("f", &[&x], &[&x.sin().unwrap()], false).unwrap();
    assert!(f.eval(&[&[1.0]]).is_err());
    assert!(f.eval(&[]).is_err());
    let y = f.eval(&[&[0.5, -1.0]]).unwrap();
    assert_eq!(y, vec![vec![0.5f64.sin(), (-1.0f64).sin()]]);
}

#[test]
fn jacobian_matches_finite_differences() {
    let x = Sx::sym("x", 2, 1).unwrap();
    let (x0, x1) = (x.get(0, 0).unwrap(), x.get(1, 0).unwrap());
    let g = x0.mul(&x1.cos().unwrap()).unwrap();
    let g = g.add(&x1.exp().unwrap().mul(&x0).unwrap()).unwrap();
    let jac = g.jacobian(&x).unwrap().densify().unwrap();
    let fg = Function::new("g", &[&x], &[&g], false).unwrap();
    let fj = Function::new("j", &[&x], &[&jac], true).unwrap();
    let p = [0.3, -0.7];
    let j = &fj.eval(&[&p]).unwrap()[0];
    for k in 0..2 {
        let h = 1e-6;
        let (mut a, mut b) = (p, p);
        a[k] += h;
        b[k] -= h;
        let fd = (fg.eval(&[&a]).unwrap()[0][0] - fg.eval(&[&b]).unwrap()[0][0]) / (2.0 * h);
        assert!((fd - j[k]).abs() < 1e-8, "d/dx{k}: {fd} vs {}", j[k]);
    }
}

#[test]
fn cse_shrinks_the_instruction_count_and_codegen_names_the_function() {
    let x = Sx::sym("x", 1, 1).unwrap();
    let c = x.cos().unwrap();
    let e = c
        .mul(&x.cos().unwrap())
        .unwrap()
        .add(&x.cos().unwrap())
        .unwrap();
    let plain = Function::new("plain", &[&x], &[&e], false).unwrap();
    let cse = Function::new("shared", &[&x], &[&e], true).unwrap();
    assert!(cse.n_instructions().unwrap() < plain.n_instructions().unwrap());
    assert_eq!(plain.eval(&[&[0.4]]).unwrap(), cse.eval(&[&[0.4]]).unwrap());
    let code = cse.codegen("shared.c").unwrap();
    assert!(
        code.contains("int shared(const casadi_real** arg"),
        "{code}"
    );
    assert!(version().starts_with("3.8"), "{}", version());
}

fn description(file: &str) -> crate::desc::Description {
    let path = format!(
        "{}/../systems/descriptions/{file}",
        env!("CARGO_MANIFEST_DIR")
    );
    let text = std::fs::read_to_string(&path).unwrap();
    crate::desc::parse(&path, &text).unwrap()
}

/// The rotary pendulum's h, derived by hand from (41)-(43): with M11 = g1 + g2 cos^2,
/// M12 = g3 sin, M22 = g2, F = g4 sin,
/// h1 = -2 g2 cos sin thd phid + g3 cos thd^2 and h2 = g2 cos sin phid^2 + g4 cos.
#[test]
fn rotary_pendulum_matches_the_hand_derivation() {
    let m = CasadiModel::new(&description("rotary-pendulum.toml"), "rp").unwrap();
    let p = m.default_params();
    let (g1, g2, g3, g4) = (p[0], p[1], p[2], p[3]);
    for &(phi, th, phid, thd) in &[
        (0.3, 1.1, -0.7, 2.0),
        (-2.0, -0.4, 1.5, 0.3),
        (1.0, 3.0, 0.0, -1.0),
    ] {
        let t = m.terms(&[phi], th, &[phid], thd).unwrap();
        let (s, c) = f64::sin_cos(th);
        let m11 = g1 + g2 * c * c;
        let m12 = g3 * s;
        let h1 = -2.0 * g2 * c * s * thd * phid + g3 * c * thd * thd;
        let h2 = g2 * c * s * phid * phid + g4 * c;
        let schur = m11 - m12 * m12 / g2;
        let kinetic = 0.5 * (m11 * phid * phid + 2.0 * m12 * phid * thd + g2 * thd * thd);
        let want = [
            (t.m11[0], m11),
            (t.m12[0], m12),
            (t.m22, g2),
            (t.h1[0], h1),
            (t.h2, h2),
            (t.b[0], 1.0 / schur),
            (t.a[0], (m12 * h2 - h1 * g2) / (g2 * schur)),
            (t.potential, g4 * s),
            (t.energy, kinetic + g4 * s),
        ];
        for (i, (got, want)) in want.iter().enumerate() {
            assert!(
                (got - want).abs() <= 1e-13 * want.abs().max(1e-3),
                "term {i}: {got} vs {want}"
            );
        }
    }
}

/// Passivity along the open-loop flow: dE/dt = u' q1dot, with dE/dt by central differences.
#[test]
fn casadi_model_is_passive() {
    for file in ["tiptoebot.toml", "chain-4.toml"] {
        let m = CasadiModel::new(&description(file), "pass").unwrap();
        let n = m.n;
        let q1: Vec<f64> = (0..n).map(|i| 0.4 - 0.3 * i as f64).collect();
        let q1dot: Vec<f64> = (0..n).map(|i| 0.5 + 0.2 * i as f64).collect();
        let u: Vec<f64> = (0..n).map(|i| 0.8 - 0.5 * i as f64).collect();
        let (q2, q2dot) = (0.9, -0.6);
        let t = m.terms(&q1, q2, &q1dot, q2dot).unwrap();
        let q1dd: Vec<f64> = (0..n)
            .map(|i| t.a[i] + (0..n).map(|j| t.b[i + n * j] * u[j]).sum::<f64>())
            .collect();
        let q2dd = -(t.m12.iter().zip(&q1dd).map(|(a, b)| a * b).sum::<f64>() + t.h2) / t.m22;
        let energy = |dt: f64| {
            let a: Vec<f64> = (0..n).map(|i| q1[i] + dt * q1dot[i]).collect();
            let b: Vec<f64> = (0..n).map(|i| q1dot[i] + dt * q1dd[i]).collect();
            m.terms(&a, q2 + dt * q2dot, &b, q2dot + dt * q2dd)
                .unwrap()
                .energy
        };
        let h = 1e-5;
        let edot = (energy(h) - energy(-h)) / (2.0 * h);
        let power: f64 = u.iter().zip(&q1dot).map(|(a, b)| a * b).sum();
        assert!(
            (edot - power).abs() < 1e-6 * power.abs().max(1.0),
            "{file}: dE/dt {edot} vs u'q1dot {power}"
        );
    }
}

#[test]
fn fixed_parameters_give_the_same_values_and_wrong_counts_are_errors() {
    let desc = description("tiptoebot.toml");
    let m = CasadiModel::new(&desc, "tt").unwrap();
    let f = CasadiModel::with_fixed_params(&desc, "tt_folded", &m.default_params()).unwrap();
    let (q1, q1dot) = ([0.2, -0.9], [1.1, 0.4]);
    let (a, b) = (
        m.terms(&q1, 0.3, &q1dot, -0.2).unwrap(),
        f.terms(&q1, 0.3, &q1dot, -0.2).unwrap(),
    );
    for (x, y) in a.b.iter().zip(&b.b).chain(a.h1.iter().zip(&b.h1)) {
        assert!((x - y).abs() <= 1e-12 * x.abs().max(1.0), "{x} vs {y}");
    }
    assert!(CasadiModel::with_fixed_params(&desc, "bad", &[1.0]).is_err());
    assert!(m.terms(&[0.0], 0.0, &[0.0, 0.0], 0.0).is_err());
}
