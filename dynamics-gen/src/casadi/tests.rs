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
