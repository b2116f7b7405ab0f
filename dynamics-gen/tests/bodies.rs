//! Rigid bodies and gravity: `M` and `F` of the body-form descriptions against closed forms
//! derived by hand (symbolically: equal expressions have equal ids in normal form).

use dynamics_gen::model::{load, Model};

fn description(name: &str) -> Model {
    let path = format!(
        "{}/../systems/descriptions/{name}.toml",
        env!("CARGO_MANIFEST_DIR")
    );
    let text = std::fs::read_to_string(&path).unwrap();
    load(&path, &text).unwrap_or_else(|e| panic!("{e}"))
}

fn normal(m: &mut Model, text: &str) -> dynamics_gen::expr::Id {
    let id = m.expr(text).unwrap_or_else(|e| panic!("{e}"));
    let id = m.graph.expand(id);
    m.inline_lumped(id)
}

fn assert_entries(m: &mut Model, expected: &[((usize, usize), &str)]) {
    for &((i, j), text) in expected {
        let want = normal(m, text);
        let got = m.m[i][j];
        let got = m.inline_lumped(got);
        assert_eq!(
            got,
            want,
            "M[{i}][{j}]: derived {} but expected {}",
            m.graph.display(got),
            m.graph.display(want)
        );
        assert_eq!(m.m[j][i], m.m[i][j]);
    }
}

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
    let want = normal(
        &mut m,
        "(m1*lc1 + m2*l1)*g*sin(shoulder) + m2*lc2*g*sin(shoulder + elbow)",
    );
    let f = m.f;
    assert_eq!(m.inline_lumped(f), want, "F = {}", m.graph.display(f));
}
