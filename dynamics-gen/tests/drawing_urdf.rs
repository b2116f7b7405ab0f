//! The drawing of a URDF description is its kinematics: joints at the joint origins the
//! file puts them (checked against the independent numeric forward kinematics of
//! `urdf::numeric`), links as segments from joint to joint, a fixed base link as a segment
//! between fixed points, and a centre of mass only where it ends a link or is off it.

mod common;

use common::description;
use dynamics_gen::drawing::{DrawingDef, PointKind};
use dynamics_gen::model::Model;
use dynamics_gen::urdf::numeric::Dynamics;
use dynamics_gen::urdf::Tree;

const G: [f64; 3] = [0.0, 0.0, -9.81];

fn tree(file: &str, passive: &str, active: &[&str]) -> Tree {
    let path = format!(
        "{}/../systems/descriptions/{file}",
        env!("CARGO_MANIFEST_DIR")
    );
    Tree::parse(&std::fs::read_to_string(path).unwrap(), passive, active).unwrap()
}

/// Deterministic configurations in [-pi, pi).
fn configurations(n: usize, count: usize) -> Vec<Vec<f64>> {
    let mut x = 0x9e37_79b9_7f4a_7c15u64;
    (0..count)
        .map(|_| {
            (0..n)
                .map(|_| {
                    x ^= x << 13;
                    x ^= x >> 7;
                    x ^= x << 17;
                    (x >> 11) as f64 / (1u64 << 53) as f64 * 2.0 * std::f64::consts::PI
                        - std::f64::consts::PI
                })
                .collect()
        })
        .collect()
}

/// Every point of the drawing at `q`.
fn points_at(m: &Model, d: &DrawingDef, q: &[f64]) -> Vec<[f64; 3]> {
    let mut v = m.default_values();
    m.set_state(&mut v, q, &vec![0.0; q.len()]);
    d.points
        .iter()
        .map(|p| std::array::from_fn(|k| m.graph.eval(p.pos[k], &v)))
        .collect()
}

fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    (0..3).map(|k| (a[k] - b[k]).powi(2)).sum::<f64>().sqrt()
}

/// The joint of every coordinate is drawn where the numeric kinematics put the joint's
/// child frame, at random configurations; returns the drawing.
fn joints_sit_at_the_joint_origins(name: &str, t: &Tree) -> DrawingDef {
    let m = description(name);
    let d = m.drawing.clone().expect("a drawing");
    let numeric = Dynamics::new(t, G);
    for q in configurations(t.coords.len(), 12) {
        let at = points_at(&m, &d, &q);
        let poses = numeric.poses(&q);
        for (c, &j) in t.coords.iter().enumerate() {
            let joint = &t.joints[j];
            let i = d.joints[c].unwrap_or_else(|| panic!("{name}: no joint for `{}`", joint.name));
            let want = poses[joint.child].1;
            let got = at[i];
            assert!(
                dist(got, [want.x, want.y, want.z]) < 1e-12,
                "{name}: joint `{}` drawn at {got:?}, the URDF puts it at {want:?} (q = {q:?})",
                joint.name
            );
        }
        // Every segment is rigid: the distance between its ends is the one at q = 0.
        let zero = points_at(&m, &d, &vec![0.0; q.len()]);
        for &[a, b] in &d.segments {
            assert!((dist(at[a], at[b]) - dist(zero[a], zero[b])).abs() < 1e-12);
        }
    }
    d
}

fn names(d: &DrawingDef) -> Vec<&str> {
    d.points.iter().map(|p| p.name.as_str()).collect()
}

#[test]
fn acrobot_urdf_draws_the_shoulder_at_the_base_and_the_elbow_one_link_along() {
    let t = tree("acrobot.urdf", "shoulder", &["elbow"]);
    let d = joints_sit_at_the_joint_origins("acrobot-urdf", &t);
    // The shoulder is at the world origin: the base. Link 1's centre of mass is halfway to
    // the elbow (on the link, not drawn); link 2 ends at its centre of mass.
    assert_eq!(names(&d), ["base", "elbow", "lower"]);
    let kinds: Vec<PointKind> = d.points.iter().map(|p| p.kind).collect();
    assert_eq!(kinds, [PointKind::Base, PointKind::Joint, PointKind::Mass]);
    assert_eq!(d.segments, [[0, 1], [1, 2]]);
    // Coordinates [elbow, shoulder]: a braking of the elbow flashes on the elbow.
    assert_eq!(d.joints, [Some(1), Some(0)]);
    assert_eq!(d.dim, 3);
    assert_eq!(d.up, [0.0, 0.0, 1.0]);
    let m = description("acrobot-urdf");
    let numeric = Dynamics::new(&t, G);
    for q in configurations(2, 8) {
        let at = points_at(&m, &d, &q);
        // Link 1 is 1 m long (the elbow's origin); the centre of mass is the numeric one.
        assert!((dist(at[0], at[1]) - 1.0).abs() < 1e-12);
        let lower = t.links.iter().position(|l| l.name == "lower").unwrap();
        let com = numeric.centres_of_mass(&q)[lower].unwrap();
        assert!(dist(at[2], [com.x, com.y, com.z]) < 1e-12);
        // Hand-checked: the elbow at (cos shoulder, 0, sin shoulder).
        let sh = q[1];
        assert!(dist(at[1], [sh.cos(), 0.0, sh.sin()]) < 1e-12, "{at:?}");
    }
}

#[test]
fn double_pendulum_draws_its_base_link_as_a_fixed_segment_and_its_links_joint_to_joint() {
    let t = tree("double-pendulum.urdf", "joint1", &["joint2"]);
    let d = joints_sit_at_the_joint_origins("double-pendulum", &t);
    // base_link is fixed to the world: a segment from the origin to joint1, both fixed.
    // link1's centre of mass is within 1% of its length from joint1-joint2 (0.3 mm off, CAD);
    // link2, the last, ends at its centre of mass.
    assert_eq!(names(&d), ["base", "joint1", "joint2", "link2"]);
    assert_eq!(d.segments, [[0, 1], [1, 2], [2, 3]]);
    assert_eq!(d.joints, [Some(2), Some(1)]);
    let m = description("double-pendulum");
    let qs = configurations(2, 8);
    let first = points_at(&m, &d, &qs[0]);
    for q in &qs {
        let at = points_at(&m, &d, q);
        assert_eq!(at[0], [0.0; 3]);
        assert!(dist(at[1], first[1]) < 1e-15, "joint1 is fixed");
        // joint2 is joint2's origin in link1, |(0.023, 0, 0.1)| from joint1.
        assert!((dist(at[1], at[2]) - 0.023f64.hypot(0.1)).abs() < 1e-12);
    }
    assert!(dist(first[1], [0.0060872, 0.0, 0.035]) < 1e-12);
}

/// The `[[body]]` description that `import` prints for a URDF draws its joints too: each
/// spatial body's joint is the point of its turning axis nearest its centre of mass, here
/// the elbow at the end of link 1.
#[test]
fn imported_bodies_are_joined_at_their_joints() {
    let t = tree("acrobot.urdf", "shoulder", &["elbow"]);
    let text = dynamics_gen::urdf::import::description(&t, G, "acrobot.urdf", "test");
    let m = dynamics_gen::model::load("imported.toml", &text).unwrap_or_else(|e| panic!("{e}"));
    let d = m.drawing.clone().expect("a drawing");
    let kinds: Vec<PointKind> = d.points.iter().map(|p| p.kind).collect();
    assert_eq!(
        kinds,
        [
            PointKind::Base,
            PointKind::Mass,
            PointKind::Joint,
            PointKind::Mass
        ]
    );
    assert_eq!(d.segments, [[0, 1], [1, 2], [2, 3]]);
    assert_eq!(d.joints, [Some(2), Some(0)]);
    let numeric = Dynamics::new(&t, G);
    for q in configurations(2, 8) {
        let at = points_at(&m, &d, &q);
        let elbow = numeric.poses(&q)[t.joints[t.coords[0]].child].1;
        assert!(dist(at[2], [elbow.x, elbow.y, elbow.z]) < 1e-12, "{at:?}");
    }
}

/// The rotary pendulum as spatial bodies: the pendulum hangs from the arm's end A, where
/// `theta` turns it about the arm, `la (cos phi, sin phi, 0)` from the base.
#[test]
fn rotary_pendulum_bodies_hinge_at_the_arms_end() {
    let m = description("rotary-pendulum-body");
    let d = m.drawing.clone().expect("a drawing");
    assert_eq!(names(&d), ["base", "ma", "theta_joint", "mp"]);
    assert_eq!(d.segments, [[0, 1], [1, 2], [2, 3]]);
    assert_eq!(d.joints, [Some(0), Some(2)]);
    let la = m.params.iter().find(|p| p.name == "la").unwrap().value;
    for q in configurations(2, 8) {
        let at = points_at(&m, &d, &q);
        let phi = q[0];
        assert!(
            dist(at[2], [la * phi.cos(), la * phi.sin(), 0.0]) < 1e-12,
            "{at:?}"
        );
    }
}
