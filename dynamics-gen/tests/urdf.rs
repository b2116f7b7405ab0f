//! URDF input: the numeric CRBA/RNEA path checked on its own (against a closed form, and
//! against itself), the symbolic forward kinematics against the numeric one, and one
//! located error per kind.

use dynamics_gen::desc::ErrorKind;
use dynamics_gen::expr::Graph;
use dynamics_gen::model::{self, Model};
use dynamics_gen::urdf::numeric::Dynamics;
use dynamics_gen::urdf::{symbolic, Tree, UrdfError, Where};
use nalgebra::{DMatrix, DVector};
use std::collections::HashMap;

const G: [f64; 3] = [0.0, 0.0, -9.81];

fn fixture(name: &str) -> String {
    let path = format!("{}/tests/urdf/{name}", env!("CARGO_MANIFEST_DIR"));
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"))
}

fn acrobot() -> Tree {
    Tree::parse(&fixture("acrobot-test.urdf"), "shoulder", &["elbow"]).expect("acrobot parses")
}

fn spatial() -> Tree {
    Tree::parse(
        &fixture("spatial-tree.urdf"),
        "tilt",
        &["base_yaw", "slide", "wrist"],
    )
    .expect("spatial tree parses")
}

/// A deterministic generator (splitmix64), uniform in `[lo, hi)`.
struct Rng(u64);

impl Rng {
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        lo + (hi - lo) * ((z >> 11) as f64 / (1u64 << 53) as f64)
    }

    fn vector(&mut self, n: usize, r: f64) -> Vec<f64> {
        (0..n).map(|_| self.uniform(-r, r)).collect()
    }
}

fn rel(a: f64, b: f64, scale: f64) -> f64 {
    (a - b).abs() / scale.max(1e-300)
}

#[test]
fn crba_matches_the_closed_form_double_pendulum() {
    // Links hanging along -z, both joints about +y; m1 = m2 = 1, l1 = 1, lc1 = 0.5, lc2 = 1,
    // I1 = 0.083, I2 = 0.33 about the centres of mass. q = [elbow, shoulder].
    let tree = acrobot();
    assert_eq!(tree.coord_names(), ["elbow", "shoulder"]);
    let dynamics = Dynamics::new(&tree, G);
    let (m1, m2, l1, lc1, lc2, i1, i2, g) = (1.0, 1.0, 1.0, 0.5, 1.0, 0.083, 0.33, 9.81);
    let mut rng = Rng(7);
    for _ in 0..20 {
        let q = rng.vector(2, 3.0);
        let qd = rng.vector(2, 2.0);
        let (e, s) = (q[0], q[1]);
        let (ed, sd) = (qd[0], qd[1]);
        let c2 = e.cos();
        let m_ss = i1 + i2 + m1 * lc1 * lc1 + m2 * (l1 * l1 + lc2 * lc2 + 2.0 * l1 * lc2 * c2);
        let m_se = i2 + m2 * (lc2 * lc2 + l1 * lc2 * c2);
        let m_ee = i2 + m2 * lc2 * lc2;
        let m = dynamics.mass_matrix(&q);
        let expect = DMatrix::from_row_slice(2, 2, &[m_ee, m_se, m_se, m_ss]);
        assert!(
            (&m - &expect).norm() < 1e-12 * expect.norm(),
            "{m} vs {expect}"
        );
        // Spong's h with the angles from the downward vertical.
        let s2 = e.sin();
        let h_s = -2.0 * m2 * l1 * lc2 * s2 * sd * ed - m2 * l1 * lc2 * s2 * ed * ed
            + (m1 * lc1 + m2 * l1) * g * s.sin()
            + m2 * lc2 * g * (s + e).sin();
        let h_e = m2 * l1 * lc2 * s2 * sd * sd + m2 * lc2 * g * (s + e).sin();
        let h = dynamics.bias(&q, &qd);
        assert!(
            rel(h[0], h_e, 10.0) < 1e-12 && rel(h[1], h_s, 10.0) < 1e-12,
            "{h}"
        );
        let f = -(m1 * lc1 + m2 * l1) * g * s.cos() - m2 * lc2 * g * (s + e).cos();
        assert!(rel(dynamics.potential(&q), f, 10.0) < 1e-12);
    }
}

#[test]
fn rnea_and_crba_agree_and_gravity_is_the_gradient_of_f() {
    let tree = spatial();
    let n = tree.n_coords();
    let dynamics = Dynamics::new(&tree, G);
    let mut rng = Rng(11);
    for _ in 0..20 {
        let q = rng.vector(n, 3.0);
        let qd = rng.vector(n, 2.0);
        let qdd = rng.vector(n, 2.0);
        let m = dynamics.mass_matrix(&q);
        assert!(m.clone().cholesky().is_some(), "M is positive definite");
        let tau = dynamics.inverse_dynamics(&q, &qd, &qdd);
        let h = dynamics.bias(&q, &qd);
        let mq = &m * DVector::from_vec(qdd.clone());
        let scale = tau.norm() + mq.norm();
        assert!((&tau - &h - &mq).norm() < 1e-12 * scale);
        // RNEA at rest is dF/dq (central differences).
        let gq = dynamics.bias(&q, &vec![0.0; n]);
        for i in 0..n {
            let step = 1e-6;
            let (mut a, mut b) = (q.clone(), q.clone());
            a[i] += step;
            b[i] -= step;
            let d = (dynamics.potential(&a) - dynamics.potential(&b)) / (2.0 * step);
            assert!(
                (d - gq[i]).abs() < 1e-7 * (1.0 + gq.norm()),
                "{d} vs {}",
                gq[i]
            );
        }
        // The velocity-product terms h(q, qd) - h(q, 0) are quadratic in qd.
        let h0 = dynamics.bias(&q, &vec![0.0; n]);
        let qd2: Vec<f64> = qd.iter().map(|x| 2.0 * x).collect();
        let h2 = dynamics.bias(&q, &qd2);
        assert!(((&h2 - &h0) - 4.0 * (&h - &h0)).norm() < 1e-10 * (1.0 + (&h2 - &h0).norm()));
    }
}

/// The symbolic link poses evaluated at `q`, against the numeric ones.
fn check_poses(tree: &Tree) {
    let n = tree.n_coords();
    let mut g = Graph::new();
    let q: Vec<_> = tree
        .coord_names()
        .iter()
        .map(|name| g.symbol(name).1)
        .collect();
    let poses = symbolic::poses(&mut g, tree, &q);
    let dynamics = Dynamics::new(tree, G);
    let mut rng = Rng(3);
    for _ in 0..20 {
        let qv = rng.vector(n, 3.0);
        let values: Vec<f64> = qv.clone();
        let numeric = dynamics.poses(&qv);
        for ((r, p), (rn, pn)) in poses.iter().zip(&numeric) {
            for i in 0..3 {
                assert!((g.eval(p[i], &values) - pn[i]).abs() < 1e-12 * (1.0 + pn.norm()));
                for j in 0..3 {
                    assert!((g.eval(r[i][j], &values) - rn[(i, j)]).abs() < 1e-12);
                }
            }
        }
    }
}

#[test]
fn symbolic_poses_match_the_numeric_ones() {
    check_poses(&acrobot());
    check_poses(&spatial());
}

#[test]
fn symbolic_potential_matches_the_numeric_one() {
    for tree in [acrobot(), spatial()] {
        let mut g = Graph::new();
        let names = tree.coord_names();
        let q: Vec<_> = names.iter().map(|name| g.symbol(name).1).collect();
        let params = tree.params();
        let mut ids = HashMap::new();
        for (name, _, _) in &params {
            ids.insert(name.clone(), g.symbol(name).1);
        }
        let bodies = symbolic::bodies(&mut g, &tree, &q, &mut |_, name| ids[name]);
        let f = symbolic::potential(&mut g, &bodies, G);
        let dynamics = Dynamics::new(&tree, G);
        let mut rng = Rng(5);
        for _ in 0..20 {
            let mut values = rng.vector(names.len(), 3.0);
            values.extend(params.iter().map(|p| p.1));
            let expect = dynamics.potential(&values[..names.len()]);
            assert!((g.eval(f, &values) - expect).abs() < 1e-12 * (1.0 + expect.abs()));
        }
    }
}

fn parse_err(text: &str, passive: &str, active: &[&str]) -> UrdfError {
    Tree::parse(text, passive, active).expect_err("the URDF is rejected")
}

/// The text at the error's place in `text`.
fn at(text: &str, e: &UrdfError) -> String {
    match e.at {
        Where::Urdf(span) => text[span.start..].chars().take(40).collect(),
        w => format!("{w:?}"),
    }
}

#[test]
fn unknown_joint_points_at_the_choice() {
    let text = fixture("acrobot-test.urdf");
    let e = parse_err(&text, "shoulder", &["elbw"]);
    assert_eq!(
        (e.kind, e.at),
        (ErrorKind::UnknownIdentifier, Where::Active(0))
    );
    assert!(e.message.contains("no joint `elbw`"), "{}", e.message);
    assert_eq!(e.hint, "did you mean `elbow`?");
    let e = parse_err(&text, "hip", &["elbow"]);
    assert_eq!(
        (e.kind, e.at),
        (ErrorKind::UnknownIdentifier, Where::Passive)
    );
}

#[test]
fn passive_prismatic_is_rejected() {
    let text = fixture("spatial-tree.urdf");
    let e = parse_err(&text, "slide", &["base_yaw", "tilt", "wrist"]);
    assert_eq!((e.kind, e.at), (ErrorKind::InvalidValue, Where::Passive));
    assert!(e.message.contains("is prismatic"), "{}", e.message);
}

#[test]
fn a_moving_joint_left_out_is_located() {
    let text = fixture("spatial-tree.urdf");
    let e = parse_err(&text, "tilt", &["base_yaw", "wrist"]);
    assert_eq!(e.kind, ErrorKind::MissingBlock);
    assert!(
        at(&text, &e).starts_with("<joint name=\"slide\""),
        "{}",
        at(&text, &e)
    );
    assert!(e.message.contains("`slide` moves"), "{}", e.message);
}

#[test]
fn floating_planar_and_mimic_joints_are_rejected() {
    let text = fixture("acrobot-test.urdf");
    for kind in ["floating", "planar"] {
        let bad = text.replace(
            "name=\"elbow\" type=\"continuous\"",
            &format!("name=\"elbow\" type=\"{kind}\""),
        );
        let e = parse_err(&bad, "shoulder", &["elbow"]);
        assert_eq!(e.kind, ErrorKind::InvalidValue);
        assert!(at(&bad, &e).starts_with("<joint name=\"elbow\""));
        assert!(e.message.contains(&format!("is {kind}")), "{}", e.message);
    }
    let bad = text.replace(
        "<origin xyz=\"0 0 -1\"/>\n    <axis",
        "<origin xyz=\"0 0 -1\"/>\n    <mimic joint=\"shoulder\"/>\n    <axis",
    );
    let e = parse_err(&bad, "shoulder", &["elbow"]);
    assert_eq!(e.kind, ErrorKind::InvalidValue);
    assert!(at(&bad, &e).starts_with("<mimic joint"), "{}", at(&bad, &e));
}

#[test]
fn a_moving_link_without_inertial_is_located() {
    let text = fixture("acrobot-test.urdf");
    let start = text.find("<link name=\"lower\">").unwrap();
    let end = text[start..].find("</link>").unwrap() + start + "</link>".len();
    let bad = format!("{}<link name=\"lower\"/>{}", &text[..start], &text[end..]);
    let e = parse_err(&bad, "shoulder", &["elbow"]);
    assert_eq!(e.kind, ErrorKind::MissingBlock);
    assert!(at(&bad, &e).starts_with("<link name=\"lower\"/>"));
    assert!(e.message.contains("no <inertial>"));
}

#[test]
fn malformed_xml_is_located() {
    let text = fixture("acrobot-test.urdf");
    // An unclosed element: the error points at it.
    let bad = text.replace("<child link=\"lower\"/>", "<child link=\"lower\">");
    let e = parse_err(&bad, "shoulder", &["elbow"]);
    assert_eq!(e.kind, ErrorKind::Syntax);
    let Where::Urdf(span) = e.at else {
        panic!("{e:?}")
    };
    let line = bad[..span.start].matches('\n').count() + 1;
    let expect = bad[..bad.find("<child link=\"lower\">").unwrap()]
        .matches('\n')
        .count()
        + 1;
    assert!(
        line >= expect,
        "line {line}, expected at or after {expect}: {e:?}"
    );
    // An unquoted attribute.
    let bad = text.replace("<mass value=\"1\"/>", "<mass value=1/>");
    let e = parse_err(&bad, "shoulder", &["elbow"]);
    assert_eq!(e.kind, ErrorKind::Syntax);
    let located = e.locate("acrobot-test.urdf", &bad, None);
    let line = bad[..bad.find("<mass value=1/>").unwrap()]
        .matches('\n')
        .count()
        + 1;
    assert_eq!((located.line, located.column), (line, 7), "{located}");
    assert!(
        located.to_string().contains("acrobot-test.urdf:8:7"),
        "{located}"
    );
}

#[test]
fn import_prints_every_body() {
    let tree = spatial();
    let text = dynamics_gen::urdf::import::description(&tree, G, "spatial-tree.urdf", "test");
    println!("{text}");
    assert_eq!(text.matches("\n[[body]]").count(), 5);
}

fn description(name: &str) -> (String, String) {
    let path = format!("{}/tests/urdf/{name}", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    (path, text)
}

/// M, h and F of a model at a state, `[q1.., q2]` order.
fn terms(model: &Model, q: &[f64], qd: &[f64]) -> (DMatrix<f64>, DVector<f64>, f64) {
    let n = q.len();
    let e = model
        .evaluate(&q[..n - 1], q[n - 1], &qd[..n - 1], qd[n - 1])
        .expect("sizes match");
    let mut m = DMatrix::zeros(n, n);
    for i in 0..n - 1 {
        for j in 0..n - 1 {
            m[(i, j)] = e.m11[i][j];
        }
        m[(i, n - 1)] = e.m12[i];
        m[(n - 1, i)] = e.m12[i];
    }
    m[(n - 1, n - 1)] = e.m22;
    let mut h = e.h1.clone();
    h.push(e.h2);
    (m, DVector::from_vec(h), e.f)
}

fn close(what: &str, a: f64, b: f64, scale: f64, tol: f64) {
    assert!(
        (a - b).abs() <= tol * scale.max(1.0),
        "{what}: {a} vs {b} (scale {scale})"
    );
}

/// The symbolic model of a `[urdf]` description against CRBA, RNEA and F of its tree.
fn check_against_numeric(desc: &str, urdf: &str, passive: &str, active: &[&str], g: [f64; 3]) {
    let (path, text) = description(desc);
    let model = model::load(&path, &text).unwrap_or_else(|e| panic!("{e}"));
    let tree = Tree::parse(&fixture(urdf), passive, active).expect("parses");
    let dynamics = Dynamics::new(&tree, g);
    let n = tree.n_coords();
    let mut rng = Rng(0xACE);
    for _ in 0..30 {
        let q = rng.vector(n, 3.0);
        let qd = rng.vector(n, 2.0);
        let (m, h, f) = terms(&model, &q, &qd);
        let (mn, hn, fn_) = (
            dynamics.mass_matrix(&q),
            dynamics.bias(&q, &qd),
            dynamics.potential(&q),
        );
        for i in 0..n {
            for j in 0..n {
                close("M", m[(i, j)], mn[(i, j)], mn.norm(), 1e-12);
            }
            close("h", h[i], hn[i], hn.norm(), 1e-12);
        }
        close("F", f, fn_, fn_.abs(), 1e-12);
    }
}

#[test]
fn urdf_descriptions_match_crba_and_rnea() {
    check_against_numeric(
        "acrobot-test.toml",
        "acrobot-test.urdf",
        "shoulder",
        &["elbow"],
        G,
    );
    check_against_numeric("tilted.toml", "tilted.urdf", "tilt", &["yaw"], G);
    check_against_numeric(
        "spatial-tree.toml",
        "spatial-tree.urdf",
        "tilt",
        &["base_yaw", "slide", "wrist"],
        [0.5, -1.0, -9.81],
    );
}

fn systems_description(name: &str) -> Model {
    let path = format!(
        "{}/../systems/descriptions/{name}",
        env!("CARGO_MANIFEST_DIR")
    );
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    model::load(&path, &text).unwrap_or_else(|e| panic!("{e}"))
}

/// Two models with the same coordinates give the same M, h and F at random states.
fn same_terms(a: &Model, b: &Model, n: usize, tol: f64) {
    let mut rng = Rng(0xB0D7);
    for _ in 0..30 {
        let q = rng.vector(n, 3.0);
        let qd = rng.vector(n, 2.0);
        let (ma, ha, fa) = terms(a, &q, &qd);
        let (mb, hb, fb) = terms(b, &q, &qd);
        for i in 0..n {
            for j in 0..n {
                close("M", ma[(i, j)], mb[(i, j)], mb.norm(), tol);
            }
            close("h", ha[i], hb[i], hb.norm(), tol);
        }
        close("F", fa, fb, fb.abs(), tol);
    }
}

#[test]
fn the_urdf_acrobot_equals_the_body_acrobot() {
    let urdf = systems_description("acrobot-urdf.toml");
    let bodies = systems_description("acrobot.toml");
    assert_eq!(urdf.graph.name(urdf.q2), "shoulder");
    assert_eq!(urdf.graph.name(urdf.q1[0]), "elbow");
    same_terms(&urdf, &bodies, 2, 1e-12);
}

#[test]
fn the_imported_description_generates_the_same_terms() {
    for (desc, urdf, passive, active, g) in [
        (
            "acrobot-test.toml",
            "acrobot-test.urdf",
            "shoulder",
            vec!["elbow"],
            G,
        ),
        ("tilted.toml", "tilted.urdf", "tilt", vec!["yaw"], G),
    ] {
        let (path, text) = description(desc);
        let from_urdf = model::load(&path, &text).unwrap_or_else(|e| panic!("{e}"));
        let tree = Tree::parse(&fixture(urdf), passive, &active).expect("parses");
        let printed = dynamics_gen::urdf::import::description(&tree, g, urdf, "test");
        let imported =
            model::load("imported.toml", &printed).unwrap_or_else(|e| panic!("{e}\n{printed}"));
        same_terms(&imported, &from_urdf, tree.n_coords(), 1e-12);
    }
}

/// A `[urdf]` description beside the fixtures, with the table's body given.
fn urdf_desc(table: &str) -> Result<Model, dynamics_gen::DescError> {
    let path = format!("{}/tests/urdf/inline.toml", env!("CARGO_MANIFEST_DIR"));
    let text =
        format!("[system]\nname = \"Inline\"\ndoc = \"d\"\nsource = \"s\"\n\n[urdf]\n{table}\n");
    model::load(&path, &text)
}

#[test]
fn urdf_table_errors_point_into_the_description() {
    let e = urdf_desc(
        "file = \"acrobot-test.urdf\"\npassive = \"shoulder\"\nactive = [\"elbw\"]\ngravity = [0.0, 0.0, -9.81]",
    )
    .expect_err("unknown joint");
    assert_eq!(e.kind, ErrorKind::UnknownIdentifier);
    assert_eq!(
        (e.line, e.column, e.snippet.as_str()),
        (9, 12, "elbw"),
        "{e}"
    );
    assert!(e.path.ends_with("inline.toml"));

    let e = urdf_desc(
        "file = \"acrobot-test.urdf\"\npassive = \"shoulder\"\nactive = [\"elbow\"]\ngravity = [0.0, -9.81]",
    )
    .expect_err("gravity of the wrong size");
    assert_eq!((e.kind, e.line), (ErrorKind::WrongSize, 10), "{e}");

    let e = urdf_desc(
        "file = \"missing.urdf\"\npassive = \"shoulder\"\nactive = [\"elbow\"]\ngravity = [0.0, 0.0, -9.81]",
    )
    .expect_err("no such file");
    assert_eq!((e.line, e.snippet.as_str()), (7, "missing.urdf"), "{e}");

    let e = urdf_desc(
        "file = \"spatial-tree.urdf\"\npassive = \"tilt\"\nactive = [\"base_yaw\", \"wrist\"]\ngravity = [0.0, 0.0, -9.81]",
    )
    .expect_err("a moving joint left out");
    assert!(e.path.ends_with("spatial-tree.urdf"), "{e}");
    assert_eq!(e.line, 49, "{e}");

    let e = urdf_desc(
        "file = \"acrobot-test.urdf\"\npassive = \"shoulder\"\nactive = [\"elbow\"]\ngravity = [0.0, 0.0, -9.81]\n\n[coordinates]\nactive = [\"a\"]\npassive = \"b\"",
    )
    .expect_err("coordinates beside [urdf]");
    assert_eq!((e.kind, e.line), (ErrorKind::InvalidValue, 12), "{e}");
}

#[test]
fn link_parameters_are_parameters() {
    let (path, text) = description("acrobot-test.toml");
    let model = model::load(&path, &text).expect("loads");
    let names: Vec<&str> = model.params.iter().map(|p| p.name.as_str()).collect();
    assert_eq!(
        &names[..10],
        [
            "upper_mass",
            "upper_com_x",
            "upper_com_y",
            "upper_com_z",
            "upper_ixx",
            "upper_ixy",
            "upper_ixz",
            "upper_iyy",
            "upper_iyz",
            "upper_izz"
        ]
    );
    // A heavier lower link, as a parameter, against CRBA on the URDF edited the same way.
    let mut values: Vec<f64> = model.params.iter().map(|p| p.value).collect();
    let k = names.iter().position(|&n| n == "lower_mass").unwrap();
    values[k] = 2.5;
    let heavier = fixture("acrobot-test.urdf").replacen(
        "<mass value=\"1\"/>\n      <inertia ixx=\"0.3\"",
        "<mass value=\"2.5\"/>\n      <inertia ixx=\"0.3\"",
        1,
    );
    let tree = Tree::parse(&heavier, "shoulder", &["elbow"]).expect("parses");
    let dynamics = Dynamics::new(&tree, G);
    let (q, qd) = ([0.3, -1.1], [0.7, 0.2]);
    let e = model
        .evaluate_with(&values, &q[..1], q[1], &qd[..1], qd[1])
        .expect("sizes");
    let m = dynamics.mass_matrix(&q);
    close("M22", e.m22, m[(1, 1)], m.norm(), 1e-12);
    close("F", e.f, dynamics.potential(&q), 10.0, 1e-12);
    assert!((e.m22 - terms(&model, &q, &qd).0[(1, 1)]).abs() > 0.1);
}

#[test]
fn the_urdf_file_is_an_input_of_the_generation() {
    let (path, text) = description("acrobot-test.toml");
    let g = dynamics_gen::generate(&path, &text).expect("generates");
    assert_eq!(g.inputs.len(), 1);
    assert!(g.inputs[0].ends_with("acrobot-test.urdf"), "{:?}", g.inputs);
    assert!(g.inputs[0].exists());
}

/// Issue 31, item 9: `damping="-1"` said "`-1.0` is not a number" far from the URDF, and NaN
/// or inf were imported into descriptions `eval` rejects; each is a located URDF error.
#[test]
fn a_negative_or_non_finite_damping_is_a_urdf_error() {
    for (attr, bad) in [("damping", "-1"), ("damping", "NaN"), ("friction", "inf")] {
        let text = fixture("acrobot-test.urdf").replace(
            "<axis xyz=\"0 1 0\"/>\n  </joint>\n</robot>",
            &format!(
                "<axis xyz=\"0 1 0\"/>\n    <dynamics {attr}=\"{bad}\"/>\n  </joint>\n</robot>"
            ),
        );
        assert!(text.contains("<dynamics"), "fixture changed");
        let e = Tree::parse(&text, "shoulder", &["elbow"]).unwrap_err();
        assert_eq!(e.kind, ErrorKind::InvalidValue, "{e}");
        let s = e.to_string();
        assert!(
            s.contains("joint `elbow`") && s.contains("must be finite and >= 0"),
            "{s}"
        );
    }
}

/// The acrobot fixture with its elbow made `revolute` with `limit`, described beside it in a
/// fresh folder with a `[control]` table and `extra` appended; the parsed description.
fn limited_acrobot(limit: &str, extra: &str) -> Result<dynamics_gen::desc::Description, String> {
    let dir = std::env::temp_dir().join(format!(
        "ua-urdf-limit-{}-{}",
        std::process::id(),
        limit.len() + 31 * extra.len()
    ));
    std::fs::create_dir_all(&dir).unwrap();
    let urdf = fixture("acrobot-test.urdf").replace(
        "<joint name=\"elbow\" type=\"continuous\">",
        &format!("<joint name=\"elbow\" type=\"revolute\">\n    {limit}"),
    );
    std::fs::write(dir.join("acrobot-test.urdf"), urdf).unwrap();
    let (_, text) = description("acrobot-test.toml");
    let text = format!("{text}\n[control]\nupright = [0.0, -3.141592653589793]\n{extra}");
    let path = dir.join("acrobot-test.toml");
    let out = dynamics_gen::desc::parse(path.to_str().unwrap(), &text).map_err(|e| e.to_string());
    let _ = std::fs::remove_dir_all(&dir);
    out
}

#[test]
fn a_revolute_joints_limit_is_its_travel_on_every_rig() {
    let limit = "<limit lower=\"-1.5\" upper=\"2\" effort=\"1\" velocity=\"1\"/>";
    let d = limited_acrobot(limit, "").unwrap();
    assert_eq!(d.travel.as_deref(), Some("travel=-1.5:2.0"));
    assert_eq!(d.rig, None);
    // The table's own travel comes after the URDF's, so it wins; both are checked.
    let d = limited_acrobot(limit, "[rig]\nencoder = 2048\ntravel = [[-1.0, 1.0]]\n").unwrap();
    let r = dynamics_api::rig::Rig::default()
        .parse_onto(d.travel.as_deref().unwrap(), 1, "urdf")
        .unwrap()
        .parse_onto(&d.rig.unwrap().words, 1, "[rig]")
        .unwrap();
    assert_eq!(r.travel[0], (-1.0, 1.0));
    // An absent <limit> (urdf-rs reads 0..0) and a continuous joint's limit are no travel.
    let d = limited_acrobot("", "").unwrap();
    assert_eq!(d.travel, None);
    let e = limited_acrobot(
        "<limit lower=\"-inf\" upper=\"1\" effort=\"1\" velocity=\"1\"/>",
        "",
    );
    assert!(e.as_ref().is_err_and(|e| e.contains("not finite")), "{e:?}");
}
