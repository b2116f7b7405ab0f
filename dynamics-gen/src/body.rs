//! Rigid bodies and point masses of the lowered model, and what they contribute: the mass
//! matrix `M = sum m Jv' Jv + Jw' I Jw` and the gravitational potential `-sum m g . com`.
//!
//! Angular velocity. A planar body's is `d angle/dt`, so its `Jw` is the row `d angle/dq`.
//! A spatial body's comes from its rotation matrix `R(q)` (body to world): the body-frame
//! angular velocity is `vee(R' Rdot)`, so column `i` of the body-frame Jacobian is
//! `vee(R' dR/dq_i)`, and `Jw' I_world Jw = Jb' I_body Jb` with `I_body` the inertia about
//! the centre of mass in body axes. `R` is differentiated symbolically and `R' dR/dq_i` is
//! brought to the trigonometric normal form, in which it is skew exactly (the normal form
//! reduces `sin^2 + cos^2`).

use crate::desc::{Axis, Span};
use crate::expr::{Graph, Id, Sym};
use crate::num::Num;

/// A body of the lowered model: a point mass, a planar rigid body or a spatial rigid body.
/// Every expression is an id in the model's [`Graph`]; coordinates and parameters are its
/// symbols.
///
/// To build one without a description (from a URDF tree, say): in the graph of a
/// [`crate::model::Lowered`], make the expressions with the graph's arithmetic (`mul`, `add`,
/// `call(Func::Cos, ..)`, ...) over the coordinate symbols `q1`, `q2` and the parameter
/// symbols, then push `RigidBody { name, mass, com, frame: Frame::Spatial { rotation,
/// inertia }, span }` onto `Lowered::bodies`. `rotation` may be any product of rotations
/// (for example with [`rotation_about`] and [`mat_mul`]); the mass and inertia should
/// depend on parameters only, and `span` is where errors about the body point (the entry,
/// or the table it came from).
#[derive(Debug, Clone, PartialEq)]
pub struct RigidBody {
    /// A name for messages and drawings (`body 2` when the description gives none).
    pub name: String,
    /// Mass, an expression of the parameters.
    pub mass: Id,
    /// Centre of mass in world coordinates, 2 (planar) or 3 (spatial) expressions.
    pub com: Vec<Id>,
    /// Orientation and rotational inertia (none for a point mass).
    pub frame: Frame,
    /// Where errors about the body point.
    pub span: Span,
}

/// A body's orientation and rotational inertia.
#[derive(Debug, Clone, PartialEq)]
pub enum Frame {
    /// A point mass: no rotational inertia.
    Point,
    /// Planar: the angle of the body in the plane, and its moment of inertia about the centre
    /// of mass.
    Planar {
        /// Orientation in the plane (rad), an expression of the coordinates.
        angle: Id,
        /// Moment of inertia about the centre of mass, parameters only.
        inertia: Id,
    },
    /// Spatial: the rotation matrix body -> world, row by row, and the inertia about the centre
    /// of mass in body axes (symmetric).
    Spatial {
        /// `R(q)`, body to world, `rotation[i][j]` row `i`, column `j`.
        rotation: [[Id; 3]; 3],
        /// The inertia about the centre of mass in body axes, symmetric, parameters only.
        inertia: [[Id; 3]; 3],
    },
}

/// A 3 x 3 matrix of expressions.
pub type Mat3 = [[Id; 3]; 3];

/// The identity matrix.
pub fn identity(g: &mut Graph) -> Mat3 {
    let (zero, one) = (g.int(0), g.int(1));
    std::array::from_fn(|i| std::array::from_fn(|j| if i == j { one } else { zero }))
}

/// The elementary rotation by `angle` about `axis` (the matrix taking rotated to fixed axes).
pub fn rotation_about(g: &mut Graph, axis: Axis, angle: Id) -> Mat3 {
    let c = g.call(crate::desc::Func::Cos, angle);
    let s = g.call(crate::desc::Func::Sin, angle);
    let ns = g.neg(s);
    let (zero, one) = (g.int(0), g.int(1));
    match axis {
        Axis::X => [[one, zero, zero], [zero, c, ns], [zero, s, c]],
        Axis::Y => [[c, zero, s], [zero, one, zero], [ns, zero, c]],
        Axis::Z => [[c, ns, zero], [s, c, zero], [zero, zero, one]],
    }
}

/// The product `a b`, each entry in normal form.
pub fn mat_mul(g: &mut Graph, a: &Mat3, b: &Mat3) -> Mat3 {
    let mut out = [[Id(0); 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            let items: Vec<Id> = (0..3).map(|k| g.mul(a[i][k], b[k][j])).collect();
            let s = g.sum(&items);
            out[i][j] = g.expand(s);
        }
    }
    out
}

/// The columns of the angular velocity Jacobian, one row per coordinate: for a planar body
/// the scalar `d angle/dq_i`, for a spatial body the body-frame `vee(R' dR/dq_i)`.
fn angular_jacobian(g: &mut Graph, frame: &Frame, q: &[Sym]) -> Vec<Vec<Id>> {
    match frame {
        Frame::Point => Vec::new(),
        Frame::Planar { angle, .. } => q
            .iter()
            .map(|&qi| {
                let d = g.diff(*angle, qi);
                vec![g.expand(d)]
            })
            .collect(),
        Frame::Spatial { rotation: r, .. } => q
            .iter()
            .map(|&qi| {
                let dr: Vec<Vec<Id>> = r
                    .iter()
                    .map(|row| {
                        row.iter()
                            .map(|&e| {
                                let d = g.diff(e, qi);
                                g.expand(d)
                            })
                            .collect()
                    })
                    .collect();
                // (R' dR)[a][b] = sum_k R[k][a] dR[k][b]; vee takes (2,1), (0,2), (1,0).
                [(2, 1), (0, 2), (1, 0)]
                    .iter()
                    .map(|&(a, b)| {
                        let items: Vec<Id> = (0..3).map(|k| g.mul(r[k][a], dr[k][b])).collect();
                        let s = g.sum(&items);
                        g.expand(s)
                    })
                    .collect()
            })
            .collect(),
    }
}

/// `M` (upper triangle filled, `m[a][b]` for `a <= b`, mirrored) summed over `bodies`, in
/// normal form.
pub fn mass_matrix(g: &mut Graph, bodies: &[RigidBody], q: &[Sym]) -> Vec<Vec<Id>> {
    let n = q.len();
    let mut items: Vec<Vec<Vec<(Id, Num)>>> = vec![vec![Vec::new(); n]; n];
    for b in bodies {
        let jv: Vec<Vec<Id>> = b
            .com
            .iter()
            .map(|&x| {
                let x = g.expand(x);
                q.iter().map(|&qk| g.diff(x, qk)).collect()
            })
            .collect();
        let jw = angular_jacobian(g, &b.frame, q);
        for i in 0..n {
            for j in i..n {
                for row in &jv {
                    let t =
                        g.product(&[(b.mass, Num::ONE), (row[i], Num::ONE), (row[j], Num::ONE)]);
                    items[i][j].push((t, Num::ONE));
                }
                match &b.frame {
                    Frame::Point => {}
                    Frame::Planar { inertia, .. } => {
                        let t = g.product(&[
                            (*inertia, Num::ONE),
                            (jw[i][0], Num::ONE),
                            (jw[j][0], Num::ONE),
                        ]);
                        items[i][j].push((t, Num::ONE));
                    }
                    Frame::Spatial { inertia, .. } => {
                        for a in 0..3 {
                            for c in 0..3 {
                                let t = g.product(&[
                                    (jw[i][a], Num::ONE),
                                    (inertia[a][c], Num::ONE),
                                    (jw[j][c], Num::ONE),
                                ]);
                                items[i][j].push((t, Num::ONE));
                            }
                        }
                    }
                }
            }
        }
    }
    let mut m = vec![vec![Id(0); n]; n];
    for i in 0..n {
        for j in i..n {
            let s = g.linear(&items[i][j]);
            let s = g.expand(s);
            m[i][j] = s;
            m[j][i] = s;
        }
    }
    m
}

/// The potential of uniform gravity `gravity` (world frame, as many entries as the
/// positions): `-sum m g . com`, in normal form.
pub fn gravity_potential(g: &mut Graph, bodies: &[RigidBody], gravity: &[Id]) -> Id {
    let mut items = Vec::new();
    for b in bodies {
        for (&x, &gk) in b.com.iter().zip(gravity) {
            let t = g.product(&[(b.mass, Num::ONE), (gk, Num::ONE), (x, Num::ONE)]);
            items.push((t, Num::MINUS_ONE));
        }
    }
    let f = g.linear(&items);
    g.expand(f)
}
