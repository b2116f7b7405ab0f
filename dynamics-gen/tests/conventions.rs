//! The `[control]` table against the model: the upright must be an equilibrium with a
//! controllable linearization, and `energy_target` must be `F(upright)` unless the file says
//! why not. Among the rejected: the cart-pendulum template the README carried before these
//! checks, whose `M12` measures the pole from the vertical and whose `F` from the horizontal.

use dynamics_gen::desc::ErrorKind;
use dynamics_gen::model::load;

/// The template the README carried before these checks, with the upright it silently defaulted to.
const OLD_TEMPLATE: &str = r#"[system]
name = "MyRobot"
doc = "A cart with a passive pendulum."
source = "my notes, eq. (3)"

[coordinates]
active = ["x"]
passive = "th"

[parameters]
mc = { value = 1.0, unit = "kg" }
mp = { value = 0.2, unit = "kg" }
l = { value = 0.5, unit = "m" }
g = { value = 9.81, unit = "m/s^2" }

[lumped]
ml = "mp * l"

[mass_matrix]
M11 = [["mc + mp"]]
M12 = ["ml * cos(th)"]
M22 = "mp * l^2"

[potential]
F = "ml * g * sin(th)"

[control]
upright = [0.0, 1.5707963267948966]
"#;

/// The consistent version: the pole's angle from the horizontal in both `M12` and `F`
/// (pole tip at `(x + l cos th, l sin th)`).
fn consistent() -> String {
    OLD_TEMPLATE.replace("M12 = [\"ml * cos(th)\"]", "M12 = [\"-ml * sin(th)\"]")
}

fn line_col(text: &str, needle: &str) -> (usize, usize) {
    let at = text.find(needle).expect("needle in text");
    let line = text[..at].matches('\n').count() + 1;
    let col = at - text[..at].rfind('\n').map_or(0, |i| i + 1) + 1;
    (line, col)
}

#[track_caller]
fn rejected(text: &str, at: &str, says: &str) {
    let e = match load("my-robot.toml", text) {
        Ok(_) => panic!("expected a [control] error mentioning `{says}`"),
        Err(e) => e,
    };
    assert_eq!(e.kind, ErrorKind::Convention, "{e}");
    assert_eq!((e.line, e.column), line_col(text, at), "{e}");
    assert!(e.to_string().contains(says), "`{says}` not in: {e}");
}

#[test]
fn the_old_readme_template_is_rejected_as_uncontrollable() {
    rejected(
        OLD_TEMPLATE,
        "[0.0, 1.5707963267948966]",
        "is not controllable",
    );
}

#[test]
fn the_consistent_template_passes() {
    let m = load("my-robot.toml", &consistent()).unwrap_or_else(|e| panic!("{e}"));
    let c = m.control.expect("control");
    assert!(c.energy_target.is_none());
    assert!(c.gains.is_none() && c.initial_state.is_none());
}

#[test]
fn an_upright_that_is_not_an_equilibrium_is_rejected() {
    let text = consistent().replace("1.5707963267948966]", "1.2]");
    rejected(&text, "[0.0, 1.2]", "is not an equilibrium");
    // The hanging equilibrium is an equilibrium, but refused as the upright (issue 31, item
    // 10; see the test below).
}

#[test]
fn an_energy_target_other_than_f_upright_needs_a_reason() {
    let text = consistent() + "energy_target = \"0.9 * ml * g\"\n";
    rejected(&text, "0.9 * ml * g", "but F(upright)");
    let ok = consistent() + "energy_target = \"ml * g\"\n";
    load("my-robot.toml", &ok).unwrap_or_else(|e| panic!("{e}"));
    let why = text.clone() + "energy_target_differs = \"a lower orbit, on purpose\"\n";
    load("my-robot.toml", &why).unwrap_or_else(|e| panic!("{e}"));
}

#[test]
fn a_reason_without_a_target_is_rejected() {
    let text = consistent() + "energy_target_differs = \"why\"\n";
    let e = load("my-robot.toml", &text).expect_err("an error");
    assert_eq!(e.kind, ErrorKind::InvalidValue, "{e}");
    assert!(e.to_string().contains("without an `energy_target`"), "{e}");
}

#[test]
fn control_keys_are_checked() {
    let bad = [
        ("kp = [1.0]\n", "gives some gains but not `kd`"),
        ("switch_energy = -0.1\n", "`switch_energy` must be positive"),
        ("lqr_r = [1.0, 2.0]\n", "`lqr_r` has 2 entries, expected 1"),
        ("lqr_q = [1, 1, 0, 1]\n", "not positive"),
        ("torque_limit = 0\n", "`torque_limit` must be positive"),
        (
            "initial_state = [0, 1]\n",
            "`initial_state` has 2 entries, expected 4",
        ),
        ("colour = \"red\"\n", "unknown field `colour`"),
    ];
    for (line, says) in bad {
        let text = consistent() + line;
        let e = load("my-robot.toml", &text).expect_err("an error");
        assert!(e.to_string().contains(says), "`{says}` not in: {e}");
    }
    let text = consistent().replace(
        "[control]\nupright = [0.0, 1.5707963267948966]\n",
        "[control]\nke = 1.0\n",
    );
    let e = load("my-robot.toml", &text).expect_err("an error");
    assert!(e.to_string().contains("missing key `upright`"), "{e}");
    let all = consistent()
        + "initial_state = [0, -1.4, 0, 0]\nkp = [1.0]\nkd = [0.5]\nkc = [0.2]\nke = 3.0\n"
        + "switch_energy = 0.03\nswitch_angle = 0.1\nswitch_q1 = 0.2\nlqr_q = [1, 10, 1, 1]\nlqr_r = [0.5]\ntorque_limit = 20.0\n";
    let m = load("my-robot.toml", &all).unwrap_or_else(|e| panic!("{e}"));
    let c = m.control.expect("control");
    assert_eq!(c.switch, [Some(0.03), Some(0.1), Some(0.2)]);
    assert_eq!(c.lqr_r, Some(vec![0.5]));
    assert_eq!(c.torque_limit, Some(20.0));
    assert_eq!(c.gains.map(|g| g.3), Some(3.0));
}

/// Issue 31, item 10: the hanging pose given as the upright built, then `simulate` stopped
/// with an unlocated "invalid E_swing"; it is a located error on `upright` that says where the
/// upright is.
#[test]
fn the_hanging_pose_as_the_upright_is_rejected_with_where_the_upright_is() {
    let text = consistent().replace(
        "upright = [0.0, 1.5707963267948966]",
        "upright = [0.0, -1.5707963267948966]",
    );
    rejected(
        &text,
        "[0.0, -1.5707963267948966]",
        "is the stable (hanging) equilibrium",
    );
    let e = load("my-robot.toml", &text).unwrap_err().to_string();
    assert!(e.contains("upright = [0.0, 1.5707963267948966]"), "{e}");
}

/// Issue 31, item 9: description gains of 1e300 or 1e-320 (which `--gains` refuses) were taken.
#[test]
fn description_gains_outside_the_command_lines_range_are_rejected() {
    let base = consistent();
    for (gains, at, key) in [
        (
            "kp = [1e300]\nkd = [1.0]\nkc = [1.0]\nke = 1.0\n",
            "[1e300]",
            "`kp`",
        ),
        (
            "kp = [1.0]\nkd = [1.0]\nkc = [1.0]\nke = 1e-320\n",
            "1e-320",
            "`ke`",
        ),
        (
            "spong = { kp = [1.0], kd = [1e300], ke = [-1.0] }\n",
            "[1e300]",
            "`kd`",
        ),
        (
            "spong = { kp = [1.0], kd = [1.0], ke = [-1e-320] }\n",
            "[-1e-320]",
            "`ke`",
        ),
        (
            "spong = { kp = [1.0], kd = [1.0], ke = [-1.0], sat = 1e300 }\n",
            "1e300",
            "`sat`",
        ),
    ] {
        let text = format!("{base}{gains}");
        let e = load("my-robot.toml", &text).expect_err(gains);
        assert_eq!(e.kind, ErrorKind::InvalidValue, "{e}");
        assert_eq!((e.line, e.column), line_col(&text, at), "{e}");
        assert!(
            e.to_string().contains(key) && e.to_string().contains("outside"),
            "{e}"
        );
    }
    let ok = format!("{base}kp = [1e9]\nkd = [1e-9]\nkc = [1.0]\nke = 1.0\n");
    load("my-robot.toml", &ok).unwrap_or_else(|e| panic!("{e}"));
}
