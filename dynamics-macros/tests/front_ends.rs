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
