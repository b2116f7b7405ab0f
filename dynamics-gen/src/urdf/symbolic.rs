//! Symbolic forward kinematics of a URDF tree in the expression graph: every link's pose,
//! and every link with an `<inertial>` as a rigid body (mass, world centre of mass,
//! body-to-world rotation, inertia in body axes), with its mass, centre-of-mass offset and
//! inertia entries as parameters.
//!
//! A joint rotation about the unit axis `a` by `q` is `cos q I + sin q [a]x + (1 - cos q) a a'`
//! (Rodrigues); the axis is exact when it is given as a unit vector in decimals (such as
//! `0 0.6 0.8`), else it is normalized in floating point. Constant rotations (`rpy`) are
//! floats, with entries within 1e-15 of 0 or 1 exact. Every entry is kept in the
//! trigonometric normal form, so that angle sums collapse as the chain is walked.

use super::tree::{JointKind, LinkParams, Tree};
use crate::expr::{Graph, Id};
use crate::num::Num;

/// A 3x3 matrix of expressions, row-major.
pub type Mat3 = [[Id; 3]; 3];
/// A 3-vector of expressions.
pub type Vec3 = [Id; 3];

/// A link with an `<inertial>`, as a rigid body.
#[derive(Debug, Clone, PartialEq)]
pub struct Body {
    /// Index of the link in [`Tree::links`].
    pub link: usize,
    /// The mass: the symbol of the link's parameter `<ident>_mass`.
    pub mass: Id,
    /// The centre of mass in the world frame.
    pub com: Vec3,
    /// Body (inertial frame) to world.
    pub rotation: Mat3,
    /// The inertia about the centre of mass, in body axes (symmetric).
    pub inertia: Mat3,
}

/// A decimal written in the file, as the exact number it reads as (`0.1` is `1/10`).
pub(crate) fn decimal(v: f64) -> Num {
    let text = format!("{:?}", v.abs());
    let n = Num::parse(&text).unwrap_or(Num::float(v.abs()));
    if v < 0.0 {
        n.neg()
    } else {
        n
    }
}

/// A computed constant: exact when it is 0 or +-1, else a float.
fn float(g: &mut Graph, v: f64) -> Id {
    if v == 0.0 || v.abs() == 1.0 {
        g.int(v as i64)
    } else {
        g.num(Num::float(v))
    }
}

fn constant_matrix(g: &mut Graph, m: &nalgebra::Matrix3<f64>) -> Mat3 {
    let mut out = [[Id(0); 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            out[i][j] = float(g, m[(i, j)]);
        }
    }
    out
}

/// `a b`, each entry in normal form.
pub fn mat_mul(g: &mut Graph, a: &Mat3, b: &Mat3) -> Mat3 {
    let mut out = [[Id(0); 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            let terms: Vec<Id> = (0..3).map(|k| g.mul(a[i][k], b[k][j])).collect();
            let s = g.sum(&terms);
            out[i][j] = g.expand(s);
        }
    }
    out
}

/// `a v`, each entry in normal form.
pub fn mat_vec(g: &mut Graph, a: &Mat3, v: &Vec3) -> Vec3 {
    let mut out = [Id(0); 3];
    for i in 0..3 {
        let terms: Vec<Id> = (0..3).map(|k| g.mul(a[i][k], v[k])).collect();
        let s = g.sum(&terms);
        out[i] = g.expand(s);
    }
    out
}

fn vec_add(g: &mut Graph, a: &Vec3, b: &Vec3) -> Vec3 {
    let mut out = [Id(0); 3];
    for i in 0..3 {
        let s = g.add(a[i], b[i]);
        out[i] = g.expand(s);
    }
    out
}

/// The joint's unit axis as constants: exact when the decimals given have norm 1 exactly.
fn axis(g: &mut Graph, raw: [f64; 3], unit: &nalgebra::Vector3<f64>) -> Vec3 {
    let exact = raw.map(decimal);
    let norm2 = exact.iter().fold(Num::ZERO, |acc, &x| acc.add(x.mul(x)));
    if norm2 == Num::ONE {
        exact.map(|x| g.num(x))
    } else {
        [0, 1, 2].map(|i| float(g, unit[i]))
    }
}

/// The rotation by `q` about the unit axis `a`, `cos q I + sin q [a]x + (1 - cos q) a a'`.
fn axis_rotation(g: &mut Graph, a: &Vec3, q: Id) -> Mat3 {
    let (c, s) = (g.cos(q), g.sin(q));
    let one = g.int(1);
    let one_minus_c = g.sub(one, c);
    // [a]x: the cross-product matrix.
    let zero = g.int(0);
    let neg = |g: &mut Graph, x: Id| g.neg(x);
    let k = [
        [zero, neg(g, a[2]), a[1]],
        [a[2], zero, neg(g, a[0])],
        [neg(g, a[1]), a[0], zero],
    ];
    let mut r = [[zero; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            let diag = if i == j { c } else { zero };
            let sk = g.mul(s, k[i][j]);
            let aa = g.mul(a[i], a[j]);
            let outer = g.mul(one_minus_c, aa);
            let e = g.sum(&[diag, sk, outer]);
            r[i][j] = g.expand(e);
        }
    }
    r
}

/// The world pose of every link, rotation (link to world) and origin, for the coordinates
/// `q` (`[q1.., q2]`, as expressions).
pub fn poses(g: &mut Graph, tree: &Tree, q: &[Id]) -> Vec<(Mat3, Vec3)> {
    let one = g.int(1);
    let zero = g.int(0);
    let identity = [[one, zero, zero], [zero, one, zero], [zero, zero, one]];
    let mut out = vec![(identity, [zero; 3]); tree.links.len()];
    for k in 1..tree.links.len() {
        let Some(j) = tree.links[k].joint else {
            continue;
        };
        let joint = &tree.joints[j];
        let (rp, pp) = out[joint.parent];
        let origin = constant_matrix(g, &joint.rotation);
        let mut offset = joint.xyz.map(|x| g.num(decimal(x)));
        let local = match (joint.kind, joint.coord) {
            (JointKind::Revolute, Some(c)) => {
                let a = axis(g, joint.axis_raw, &joint.axis);
                let rq = axis_rotation(g, &a, q[c]);
                mat_mul(g, &origin, &rq)
            }
            (JointKind::Prismatic, Some(c)) => {
                let a = axis(g, joint.axis_raw, &joint.axis);
                let along = a.map(|x| g.mul(x, q[c]));
                let shift = mat_vec(g, &origin, &along);
                offset = vec_add(g, &offset, &shift);
                origin
            }
            _ => origin,
        };
        let rw = mat_mul(g, &rp, &local);
        let step = mat_vec(g, &rp, &offset);
        let pw = vec_add(g, &pp, &step);
        out[k] = (rw, pw);
    }
    out
}

/// Every link with an `<inertial>` as a rigid body; `param` gives the node of a parameter
/// by its name (see [`LinkParams`]).
pub fn bodies(
    g: &mut Graph,
    tree: &Tree,
    q: &[Id],
    param: &mut dyn FnMut(&mut Graph, &str) -> Id,
) -> Vec<Body> {
    let poses = poses(g, tree, q);
    let mut out = Vec::new();
    for (k, link) in tree.links.iter().enumerate() {
        let Some(inertial) = &link.inertial else {
            continue;
        };
        let names = LinkParams::of(&link.ident);
        let (rw, pw) = poses[k];
        let c = [0, 1, 2].map(|i| param(g, &names.com[i]));
        let offset = mat_vec(g, &rw, &c);
        let com = vec_add(g, &pw, &offset);
        let ri = constant_matrix(g, &inertial.rotation);
        let rotation = mat_mul(g, &rw, &ri);
        let e: Vec<Id> = names.inertia.iter().map(|n| param(g, n)).collect();
        let inertia = [[e[0], e[1], e[2]], [e[1], e[3], e[4]], [e[2], e[4], e[5]]];
        out.push(Body {
            link: k,
            mass: param(g, &names.mass),
            com,
            rotation,
            inertia,
        });
    }
    out
}

/// `F = -sum m g . com` over `bodies`, for gravity `gravity` (world frame), in normal form.
pub fn potential(g: &mut Graph, bodies: &[Body], gravity: [f64; 3]) -> Id {
    let mut items = Vec::new();
    for b in bodies {
        for i in 0..3 {
            if gravity[i] == 0.0 {
                continue;
            }
            let t = g.mul(b.mass, b.com[i]);
            items.push((t, decimal(gravity[i]).neg()));
        }
    }
    let f = g.linear(&items);
    g.expand(f)
}
