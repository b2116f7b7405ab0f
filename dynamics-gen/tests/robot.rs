//! A public, CAD-exported URDF (Gepetto's double pendulum, systems/descriptions/) as a user
//! brings it: its values overridden under `[parameters]`, the equilibrium check's tolerance
//! and its nearest-equilibrium error, and the joints' dissipation.

use dynamics_gen::desc::ErrorKind;
use dynamics_gen::model::{self, Model};
use dynamics_gen::urdf::numeric::Dynamics;
use dynamics_gen::urdf::Tree;

fn descriptions() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../systems/descriptions")
}

fn read(name: &str) -> (String, String) {
    let path = descriptions().join(name);
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{e}"));
    (path.display().to_string(), text)
}

/// The double pendulum's description with its text edited, loaded from the same folder (so
/// that the URDF is found).
fn load_edited(edit: impl Fn(&str) -> String) -> Result<Model, dynamics_gen::DescError> {
    let (path, text) = read("double-pendulum.toml");
    model::load(&path, &edit(&text))
}

fn without_overrides(text: &str) -> String {
    text.lines()
        .filter(|l| !l.starts_with("link1_com_y") && !l.starts_with("link2_com_y"))
        .collect::<Vec<_>>()
        .join("\n")
}

/// The file's tree with the description's overrides applied, for the independent CRBA/RNEA.
fn cleaned_tree() -> Tree {
    let text = std::fs::read_to_string(descriptions().join("double-pendulum.urdf")).unwrap();
    let mut tree = Tree::parse(&text, "joint1", &["joint2"]).expect("the URDF parses");
    for l in &mut tree.links {
        if l.moving {
            l.inertial
                .as_mut()
                .expect("moving links have inertials")
                .com[1] = 0.0;
        }
    }
    tree
}

#[test]
fn the_double_pendulum_matches_crba_and_rnea_with_its_overrides() {
    let (path, text) = read("double-pendulum.toml");
    let m = model::load(&path, &text).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(m.overridden, ["link1_com_y", "link2_com_y"]);
    let tree = cleaned_tree();
    let dy = Dynamics::new(&tree, [0.0, 0.0, -9.81]);
    let mut x = 0x1234_5678_u64;
    let mut uniform = |lo: f64, hi: f64| {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        lo + (hi - lo) * (x as f64 / u64::MAX as f64)
    };
    for _ in 0..20 {
        let q = [uniform(-3.0, 3.0), uniform(-3.0, 3.0)];
        let qd = [uniform(-4.0, 4.0), uniform(-4.0, 4.0)];
        let e = m.evaluate(&q[..1], q[1], &qd[..1], qd[1]).unwrap();
        let mm = dy.mass_matrix(&q);
        let h = dy.bias(&q, &qd);
        let scale = mm.amax();
        let got = [[e.m11[0][0], e.m12[0]], [e.m12[0], e.m22]];
        for i in 0..2 {
            for j in 0..2 {
                assert!((got[i][j] - mm[(i, j)]).abs() < 1e-12 * scale, "M at {q:?}");
            }
        }
        let hs = h.amax().max(1e-3);
        assert!((e.h1[0] - h[0]).abs() < 1e-11 * hs && (e.h2 - h[1]).abs() < 1e-11 * hs);
        assert!((e.f - dy.potential(&q)).abs() < 1e-12 * (1.0 + e.f.abs()));
    }
    // The upright is an exact equilibrium of the cleaned data: no gravity torque (RNEA).
    let g0 = dy.bias(&[0.0, 0.0], &[0.0, 0.0]);
    assert!(g0.amax() < 1e-15, "{g0}");
    // The URDF's damping, 0.05 N m s/rad on both joints, no friction.
    let v = m.default_values();
    for i in 0..2 {
        assert_eq!(m.graph.eval(m.damping[i], &v), 0.05);
        assert_eq!(m.graph.eval(m.friction[i], &v), 0.0);
    }
}

#[test]
fn without_the_overrides_the_error_gives_the_nearest_equilibrium_and_the_noise() {
    let e = load_edited(without_overrides).expect_err("the CAD noise moves the equilibrium");
    assert_eq!(e.kind, ErrorKind::Convention);
    let msg = e.to_string();
    assert!(msg.contains("nearest equilibrium is `upright = ["), "{msg}");
    assert!(
        msg.contains("noise") && msg.contains("link1_com_y = 2.1727e-6"),
        "{msg}"
    );
    // The equilibrium it gives is one: the independent RNEA with the file's values has no
    // gravity torque there, and has one at the upright.
    let start = msg.find("upright = [").unwrap() + "upright = [".len();
    let end = start + msg[start..].find(']').unwrap();
    let q: Vec<f64> = msg[start..end]
        .split(", ")
        .map(|x| x.parse().unwrap())
        .collect();
    let text = std::fs::read_to_string(descriptions().join("double-pendulum.urdf")).unwrap();
    let tree = Tree::parse(&text, "joint1", &["joint2"]).unwrap();
    let dy = Dynamics::new(&tree, [0.0, 0.0, -9.81]);
    let at_upright = dy.bias(&[0.0, 0.0], &[0.0, 0.0]).amax();
    let at_nearest = dy.bias(&q, &[0.0, 0.0]).amax();
    assert!(
        at_upright > 1e-6 && at_nearest < 1e-12 * at_upright.max(1.0),
        "{q:?}"
    );
    assert!(q.iter().all(|x| x.abs() < 1e-3 && *x != 0.0), "{q:?}");
}

#[test]
fn equilibrium_tolerance_accepts_the_noise_when_asked() {
    let edit = |t: &str| {
        without_overrides(t).replace(
            "upright = [0.0, 0.0]",
            "upright = [0.0, 0.0]\nequilibrium_tolerance = 1e-3",
        )
    };
    load_edited(edit).unwrap_or_else(|e| panic!("{e}"));
    // A wrong angle convention is not noise: the hint says so.
    let flipped = |t: &str| t.replace("upright = [0.0, 0.0]", "upright = [0.3, 0.0]");
    let msg = load_edited(flipped)
        .expect_err("not an equilibrium")
        .to_string();
    assert!(msg.contains("another origin"), "{msg}");
}

#[test]
fn an_override_keeps_the_urdf_unit() {
    let edit = |t: &str| {
        t.replace(
            "link1_com_y = { value = 0.0, unit = \"m\" }",
            "link1_com_y = { value = 0.0, unit = \"mm\" }",
        )
    };
    let e = load_edited(edit).expect_err("mm is not the URDF's unit");
    assert!(e.to_string().contains("which is in m, not mm"), "{e}");
}

#[test]
fn the_dissipation_table_replaces_the_urdf_and_is_checked() {
    fn table(entry: &'static str) -> impl Fn(&str) -> String {
        move |t: &str| format!("{t}\n[dissipation]\n{entry}\n")
    }
    let m = load_edited(table(
        "joint2 = { damping = \"2 * link2_mass\", friction = \"0.01\" }",
    ))
    .unwrap_or_else(|e| panic!("{e}"));
    let v = m.default_values();
    assert!((m.graph.eval(m.damping[0], &v) - 2.0 * 0.33238).abs() < 1e-15);
    assert_eq!(m.graph.eval(m.friction[0], &v), 0.01);
    assert_eq!(
        m.graph.eval(m.damping[1], &v),
        0.05,
        "joint1 keeps the URDF's"
    );
    let e = load_edited(table("elbow = { damping = \"0.1\" }")).expect_err("no such coordinate");
    assert_eq!(e.kind, ErrorKind::UnknownIdentifier);
    assert!(e.to_string().contains("joint2, joint1"), "{e}");
    let e = load_edited(table("joint1 = { friction = \"-0.1\" }")).expect_err("negative");
    assert!(e.to_string().contains("nonnegative"), "{e}");
    let e = load_edited(table("joint1 = { damping = \"joint2\" }")).expect_err("a coordinate");
    assert_eq!(e.kind, ErrorKind::WrongKindOfName, "{e}");
}

#[test]
fn the_equivalent_body_description_keeps_the_overrides() {
    // What the CasADi oracle derives from: the `[urdf]` table as `[[body]]` entries.
    let (path, text) = read("double-pendulum.toml");
    let desc = dynamics_gen::desc::parse(&path, &text).unwrap_or_else(|e| panic!("{e}"));
    let equivalent = desc.urdf.as_ref().expect("[urdf]").equivalent(&desc);
    let bodies = model::load(&path, &equivalent).unwrap_or_else(|e| panic!("{e}\n{equivalent}"));
    let ours = model::load(&path, &text).unwrap_or_else(|e| panic!("{e}"));
    for k in 0..20 {
        let (q, qd) = (
            [0.31 * k as f64 - 3.0, 2.9 - 0.27 * k as f64],
            [0.4 * k as f64 - 4.0, 1.5 - 0.13 * k as f64],
        );
        let a = ours.evaluate(&q[..1], q[1], &qd[..1], qd[1]).unwrap();
        let b = bodies.evaluate(&q[..1], q[1], &qd[..1], qd[1]).unwrap();
        let (m, h) = (
            a.m11[0][0].abs().max(a.m22.abs()),
            a.h1[0].abs().max(a.h2.abs()),
        );
        let close = |x: f64, y: f64, scale: f64| (x - y).abs() <= 1e-12 * scale;
        assert!(
            close(a.m11[0][0], b.m11[0][0], m) && close(a.m12[0], b.m12[0], m),
            "M at {q:?}"
        );
        assert!(close(a.m22, b.m22, m), "M22 at {q:?}");
        assert!(
            close(a.h1[0], b.h1[0], h) && close(a.h2, b.h2, h),
            "h at {q:?}"
        );
        assert!(close(a.f, b.f, 1.0 + a.f.abs()), "F at {q:?}");
    }
    let values = |m: &Model| -> Vec<(String, f64)> {
        m.params.iter().map(|p| (p.name.clone(), p.value)).collect()
    };
    assert_eq!(values(&bodies), values(&ours));
}
