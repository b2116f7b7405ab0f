//! The proc-macro front end gives the same system as the build-script front end.

use dynamics_api::{System, Vector};

#[allow(clippy::approx_constant)]
mod rotary {
    dynamics_macros::include_system!("../systems/descriptions/rotary-pendulum.toml");
}

// Tokens from a proc macro carry no line breaks, which confuses this lint.
#[allow(clippy::possible_missing_comma)]
mod inline {
    dynamics_macros::system!(
        r#"
[system]
name = "Pendulum"
doc = "A pendulum on a cart-free rotary base."
source = "test"
[coordinates]
active = ["x"]
passive = "th"
[parameters]
m = { value = 2.0, unit = "kg" }
l = { value = 0.5, unit = "m" }
g = { value = 9.81, unit = "m/s^2" }
[mass_matrix]
M11 = [["1 + m"]]
M12 = ["m * l * cos(th)"]
M22 = "m * l^2"
[potential]
F = "m * g * l * sin(th)"
"#
    );
}

#[test]
fn macro_and_build_script_agree() {
    let a = rotary::RotaryPendulum::default();
    let b = systems::RotaryPendulum::default();
    for i in 0..20 {
        let x = i as f64 * 0.37;
        let q1 = Vector::<1>::new(x.sin());
        let q1d = Vector::<1>::new(x.cos());
        let ta = a.terms(&q1, x - 2.0, &q1d, 0.5 - x);
        let tb = b.terms(&q1, x - 2.0, &q1d, 0.5 - x);
        assert_eq!(ta, tb);
    }
}

#[test]
fn inline_description_generates() {
    let p = inline::Pendulum::default();
    let t = p.terms(&Vector::<1>::new(0.0), 0.0, &Vector::<1>::new(0.0), 1.0);
    // E = 1/2 m l^2 thdot^2 at th = 0 (F = 0 there).
    assert!((t.energy - 0.5 * 2.0 * 0.25).abs() < 1e-15);
    assert_eq!(p.info().name, "inline");
}

// Coordinates named like the generated methods' own locals must not shadow them.
#[allow(clippy::possible_missing_comma)]
mod clashing_names {
    dynamics_macros::system!(
        r#"
[system]
name = "Clash"
doc = "Coordinates named like internal locals."
source = "test"
[coordinates]
active = ["u", "q1"]
passive = "m"
[parameters]
chol = { value = 1.5, unit = "kg" }
[mass_matrix]
M11 = [["2 * chol + cos(m)", "0.1 * cos(u)"], ["chol"]]
M12 = ["0.2 * cos(m + q1)", "0.1"]
M22 = "chol"
[potential]
F = "chol * sin(m) + u^2 + q1^2"
"#
    );
}

#[test]
fn coordinates_named_like_internal_locals_still_work() {
    let s = clashing_names::Clash::default();
    let (q1, q1d) = (Vector::<2>::new(0.3, -0.4), Vector::<2>::new(0.5, 0.1));
    let t = s.terms(&q1, 0.7, &q1d, -0.2);
    assert!((t.m11[(0, 0)] - (3.0 + 0.7f64.cos())).abs() < 1e-12);
    assert!((t.m11[(0, 1)] - 0.1 * 0.3f64.cos()).abs() < 1e-12);
    let lin = s.linearize(&q1, 0.7, &q1d, -0.2, &Vector::<2>::new(1.0, -1.0));
    assert!(lin.is_finite());
    let (a1, _) = t.accelerations(&Vector::<2>::new(1.0, -1.0));
    assert!((lin.q1dd - a1).amax() < 1e-10);
}
