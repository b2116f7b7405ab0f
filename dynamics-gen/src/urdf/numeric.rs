//! Featherstone's algorithms over a URDF tree in plain `f64`, written from *Rigid Body
//! Dynamics Algorithms* (2008): the composite-rigid-body algorithm for the mass matrix
//! (Table 6.2) and the recursive Newton-Euler algorithm for the bias forces (Table 5.1),
//! with spatial vectors `[angular; linear]`. It shares nothing with the symbolic path but the
//! parsed tree, and is there to check it.
//!
//! Coordinates are ordered as in [`Tree::coords`]: `[q1.., q2]`.

use super::tree::{JointKind, Tree};
use nalgebra::{DMatrix, DVector, Matrix3, Matrix6, Rotation3, Unit, Vector3, Vector6};

fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

/// The motion transform from frame A to frame B, `[E 0; -E r~ E]`, where `E` rotates
/// A-coordinates into B-coordinates and `r` is B's origin in A-coordinates.
fn motion_transform(e: &Matrix3<f64>, r: &Vector3<f64>) -> Matrix6<f64> {
    let mut x = Matrix6::zeros();
    x.fixed_view_mut::<3, 3>(0, 0).copy_from(e);
    x.fixed_view_mut::<3, 3>(3, 3).copy_from(e);
    x.fixed_view_mut::<3, 3>(3, 0).copy_from(&(-e * skew(r)));
    x
}

/// Spatial cross product for motion vectors, `v x`.
fn crm(v: &Vector6<f64>) -> Matrix6<f64> {
    let w = skew(&v.fixed_rows::<3>(0).into_owned());
    let u = skew(&v.fixed_rows::<3>(3).into_owned());
    let mut m = Matrix6::zeros();
    m.fixed_view_mut::<3, 3>(0, 0).copy_from(&w);
    m.fixed_view_mut::<3, 3>(3, 3).copy_from(&w);
    m.fixed_view_mut::<3, 3>(3, 0).copy_from(&u);
    m
}

/// Spatial cross product for force vectors, `v x* = -(v x)^T`.
fn crf(v: &Vector6<f64>) -> Matrix6<f64> {
    -crm(v).transpose()
}

/// The spatial inertia of a body of mass `m`, centre of mass `c` and rotational inertia
/// `ic` about the centre of mass, all in the body's frame.
fn spatial_inertia(m: f64, c: &Vector3<f64>, ic: &Matrix3<f64>) -> Matrix6<f64> {
    let cx = skew(c);
    let mut i = Matrix6::zeros();
    i.fixed_view_mut::<3, 3>(0, 0)
        .copy_from(&(ic + m * cx * cx.transpose()));
    i.fixed_view_mut::<3, 3>(0, 3).copy_from(&(m * cx));
    i.fixed_view_mut::<3, 3>(3, 0)
        .copy_from(&(m * cx.transpose()));
    i.fixed_view_mut::<3, 3>(3, 3)
        .copy_from(&(m * Matrix3::identity()));
    i
}

/// The numeric dynamics of a tree with its default (file) parameters.
#[derive(Debug, Clone)]
pub struct Dynamics<'a> {
    tree: &'a Tree,
    gravity: Vector3<f64>,
    /// Spatial inertia of every link about its origin, in its frame.
    inertia: Vec<Matrix6<f64>>,
}

/// The pose of a joint's child in its parent: rotation (child to parent) and origin.
fn joint_pose(tree: &Tree, j: usize, q: &[f64]) -> (Matrix3<f64>, Vector3<f64>) {
    let joint = &tree.joints[j];
    let qj = joint.coord.map_or(0.0, |c| q[c]);
    let origin = Vector3::from(joint.xyz);
    match joint.kind {
        JointKind::Fixed => (joint.rotation, origin),
        JointKind::Revolute => {
            let r = Rotation3::from_axis_angle(&Unit::new_normalize(joint.axis), qj);
            (joint.rotation * r.matrix(), origin)
        }
        JointKind::Prismatic => (joint.rotation, origin + joint.rotation * joint.axis * qj),
    }
}

impl<'a> Dynamics<'a> {
    /// The dynamics of `tree` under `gravity` (world frame, m/s^2).
    pub fn new(tree: &'a Tree, gravity: [f64; 3]) -> Dynamics<'a> {
        let inertia = tree
            .links
            .iter()
            .map(|l| match &l.inertial {
                Some(i) => {
                    let ic = i.rotation * i.tensor() * i.rotation.transpose();
                    spatial_inertia(i.mass, &Vector3::from(i.com), &ic)
                }
                None => Matrix6::zeros(),
            })
            .collect();
        Dynamics {
            tree,
            gravity: Vector3::from(gravity),
            inertia,
        }
    }

    /// The motion subspace of a moving joint, in its child's frame.
    fn subspace(&self, j: usize) -> Vector6<f64> {
        let joint = &self.tree.joints[j];
        let a = joint.axis;
        match joint.kind {
            JointKind::Revolute => Vector6::new(a.x, a.y, a.z, 0.0, 0.0, 0.0),
            JointKind::Prismatic => Vector6::new(0.0, 0.0, 0.0, a.x, a.y, a.z),
            JointKind::Fixed => Vector6::zeros(),
        }
    }

    /// The motion transform from each link's parent to it (`None` for the root).
    fn transforms(&self, q: &[f64]) -> Vec<Option<Matrix6<f64>>> {
        self.tree
            .links
            .iter()
            .map(|l| {
                l.joint.map(|j| {
                    let (r, p) = joint_pose(self.tree, j, q);
                    motion_transform(&r.transpose(), &p)
                })
            })
            .collect()
    }

    /// The joint-space mass matrix `M(q)` (CRBA).
    pub fn mass_matrix(&self, q: &[f64]) -> DMatrix<f64> {
        let tree = self.tree;
        let n = tree.n_coords();
        let x = self.transforms(q);
        let mut ic = self.inertia.clone();
        for k in (1..tree.links.len()).rev() {
            let (Some(j), Some(xk)) = (tree.links[k].joint, x[k]) else {
                continue;
            };
            let p = tree.joints[j].parent;
            let add = xk.transpose() * ic[k] * xk;
            ic[p] += add;
        }
        let mut m = DMatrix::zeros(n, n);
        for k in 1..tree.links.len() {
            let Some(j) = tree.links[k].joint else {
                continue;
            };
            let Some(ck) = tree.joints[j].coord else {
                continue;
            };
            let s = self.subspace(j);
            let mut f = ic[k] * s;
            m[(ck, ck)] = s.dot(&f);
            let mut i = k;
            while let Some(ji) = tree.links[i].joint {
                let p = tree.joints[ji].parent;
                if tree.links[p].joint.is_none() {
                    break;
                }
                f = x[i].unwrap_or_else(Matrix6::identity).transpose() * f;
                i = p;
                let jp = tree.links[i].joint.unwrap_or(0);
                if let Some(cp) = tree.joints[jp].coord {
                    let v = f.dot(&self.subspace(jp));
                    m[(ck, cp)] = v;
                    m[(cp, ck)] = v;
                }
            }
        }
        m
    }

    /// The generalized forces `M(q) qdd + h(q, qd)` (RNEA, gravity included).
    pub fn inverse_dynamics(&self, q: &[f64], qd: &[f64], qdd: &[f64]) -> DVector<f64> {
        let tree = self.tree;
        let nl = tree.links.len();
        let x = self.transforms(q);
        let mut v = vec![Vector6::zeros(); nl];
        let mut a = vec![Vector6::zeros(); nl];
        let mut f = vec![Vector6::zeros(); nl];
        // The root accelerates upwards at g instead of every body feeling gravity.
        let g = self.gravity;
        a[0] = Vector6::new(0.0, 0.0, 0.0, -g.x, -g.y, -g.z);
        for k in 1..nl {
            let (Some(j), Some(xk)) = (tree.links[k].joint, x[k]) else {
                continue;
            };
            let p = tree.joints[j].parent;
            let s = self.subspace(j);
            let (qdj, qddj) = tree.joints[j].coord.map_or((0.0, 0.0), |c| (qd[c], qdd[c]));
            v[k] = xk * v[p] + s * qdj;
            a[k] = xk * a[p] + s * qddj + crm(&v[k]) * s * qdj;
            f[k] = self.inertia[k] * a[k] + crf(&v[k]) * self.inertia[k] * v[k];
        }
        let mut tau = DVector::zeros(tree.n_coords());
        for k in (1..nl).rev() {
            let (Some(j), Some(xk)) = (tree.links[k].joint, x[k]) else {
                continue;
            };
            if let Some(c) = tree.joints[j].coord {
                tau[c] = self.subspace(j).dot(&f[k]);
            }
            let p = tree.joints[j].parent;
            let up = xk.transpose() * f[k];
            f[p] += up;
        }
        tau
    }

    /// The bias forces `h(q, qd) = C(q, qd) qd + dF/dq`.
    pub fn bias(&self, q: &[f64], qd: &[f64]) -> DVector<f64> {
        self.inverse_dynamics(q, qd, &vec![0.0; q.len()])
    }

    /// Every link's pose in the world: rotation (link to world) and origin.
    pub fn poses(&self, q: &[f64]) -> Vec<(Matrix3<f64>, Vector3<f64>)> {
        let tree = self.tree;
        let mut out: Vec<(Matrix3<f64>, Vector3<f64>)> =
            vec![(Matrix3::identity(), Vector3::zeros()); tree.links.len()];
        for k in 1..tree.links.len() {
            if let Some(j) = tree.links[k].joint {
                let (r, p) = joint_pose(tree, j, q);
                let (rp, pp) = out[tree.joints[j].parent];
                out[k] = (rp * r, pp + rp * p);
            }
        }
        out
    }

    /// Every link's centre of mass in the world (`None` without an `<inertial>`).
    pub fn centres_of_mass(&self, q: &[f64]) -> Vec<Option<Vector3<f64>>> {
        self.poses(q)
            .iter()
            .zip(&self.tree.links)
            .map(|((r, p), l)| l.inertial.as_ref().map(|i| p + r * Vector3::from(i.com)))
            .collect()
    }

    /// The potential energy `F(q) = -sum m g . com`.
    pub fn potential(&self, q: &[f64]) -> f64 {
        self.centres_of_mass(q)
            .iter()
            .zip(&self.tree.links)
            .filter_map(|(c, l)| Some(-l.inertial.as_ref()?.mass * self.gravity.dot(c.as_ref()?)))
            .sum()
    }
}
