//! Drawing data: the points of a mechanism as expressions of `q`, and the segments between
//! them, so that the command line can animate any system with no hand-written code.
//!
//! Where the points come from, in this order:
//!
//! 1. a `[drawing]` table, when the description has one: its points, segments and joints as
//!    written (it replaces anything derived from the masses);
//! 2. a URDF (with no point masses or bodies besides): its joints and links, from its
//!    kinematics (see `urdf`);
//! 3. point masses and bodies: the world origin (`base`), then every point mass or centre of
//!    mass in description order, each rigid body preceded by its joint (see `pivot`);
//! 4. otherwise (`M` given as blocks) there is no drawing.
//!
//! For point masses the segments and joints follow one rule, from the kinematics alone:
//!
//! - a point *moves with* a coordinate when its position depends on it (symbolically, after
//!   expansion);
//! - the *parent* of a point is the latest earlier point (the base counts, and moves with
//!   nothing) whose coordinates are a subset of the point's own: for a serial chain, the
//!   point before it;
//! - a point is joined to its parent by a segment when their distance is the same at every
//!   sampled configuration (a rigid link); a cart that slides away from the base is not;
//! - the joint of a coordinate is at the parent of the first point that moves with it when
//!   that link is rigid (the coordinate turns the link about its parent: a revolute joint),
//!   and at the point itself otherwise (the point slides along the coordinate).

use crate::desc::{DescError, Description, ErrorKind, Inertia};
use crate::expr::{Id, Node, Sym};
use crate::model::{Model, Rng};
use std::collections::BTreeSet;

pub use crate::drawn::{DrawingDef, PointDef, PointKind};

mod urdf;
pub use urdf::ON_LINE;

/// Configurations sampled for the rigid-link test.
const SAMPLES: usize = 16;

/// The default upward direction: `y` for planar drawings, `z` for spatial ones.
fn default_up(dim: usize) -> [f64; 3] {
    if dim == 2 {
        [0.0, 1.0, 0.0]
    } else {
        [0.0, 0.0, 1.0]
    }
}

/// Derives the drawing of `model` from its description (see the module docs); `None` when
/// the description gives neither point masses nor a `[drawing]` table.
pub fn derive(model: &mut Model, desc: &Description) -> Result<Option<DrawingDef>, DescError> {
    if let Some(table) = &desc.drawing {
        let mut points = Vec::with_capacity(table.points.len());
        for p in &table.points {
            let pos =
                p.at.iter()
                    .map(|a| model.lower_in(desc, a))
                    .collect::<Result<Vec<_>, _>>()?;
            points.push(PointDef {
                name: p.name.value.clone(),
                kind: PointKind::Marker,
                pos,
            });
        }
        let mut joints = vec![None; model.coords().len()];
        for &p in &table.masses {
            points[p].kind = PointKind::Mass;
        }
        for &(c, p) in &table.joints {
            joints[c] = Some(p);
            points[p].kind = PointKind::Joint;
        }
        let dim = points[0].pos.len();
        let d = DrawingDef {
            dim,
            points,
            segments: table.segments.clone(),
            joints,
            up: normalize(table.up.unwrap_or_else(|| default_up(dim))),
            origin: "the description's [drawing] table".into(),
        };
        check_finite(model, desc, &d)?;
        return Ok(Some(d));
    }
    let Inertia::Bodies {
        point_masses,
        bodies,
    } = &desc.inertia
    else {
        return Ok(None);
    };
    // Point masses and bodies' centres of mass, in the order they appear in the file.
    let mut masses: Vec<(usize, &crate::desc::Ast, &Vec<crate::desc::Ast>)> = point_masses
        .iter()
        .map(|p| (p.span.start, &p.mass, &p.position))
        .chain(bodies.iter().map(|b| (b.span.start, &b.mass, &b.com)))
        .collect();
    masses.sort_by_key(|m| m.0);
    let zero = model.graph.int(0);
    if masses.is_empty() {
        if let Some(src) = &desc.urdf {
            return Ok(Some(urdf::derive(model, src)));
        }
    }
    let dim = masses.first().map_or(2, |m| m.2.len());
    let mut points = vec![PointDef {
        name: "base".into(),
        kind: PointKind::Base,
        pos: vec![zero; dim],
    }];
    let mut turned = BTreeSet::new();
    for (i, &(_, mass, position)) in masses.iter().enumerate() {
        let pos = position
            .iter()
            .map(|a| {
                let id = model.lower_in(desc, a)?;
                Ok(model.graph.expand(id))
            })
            .collect::<Result<Vec<_>, DescError>>()?;
        if let Some(joint) = pivot(model, i, &pos, &mut turned) {
            points.push(joint);
        }
        let base = match mass {
            crate::desc::Ast::Ident { name, .. } => name.clone(),
            _ => format!("mass{}", i + 1),
        };
        let mut name = base.clone();
        let mut k = 2;
        while points.iter().any(|p| p.name == name) {
            name = format!("{base}_{k}");
            k += 1;
        }
        points.push(PointDef {
            name,
            kind: PointKind::Mass,
            pos,
        });
    }
    let (segments, joints) = chain_rule(model, &points);
    let bodies = if dim == 3 && points.iter().any(|p| p.kind == PointKind::Joint) {
        "rigid"
    } else {
        "planar"
    };
    Ok(Some(DrawingDef {
        dim,
        points,
        segments,
        joints,
        up: default_up(dim),
        origin: format!(
            "the point masses and bodies: base, then the masses and centres of mass in \
             description order, each {} body's joint before it; each point joined to the \
             latest earlier point whose coordinates it shares when their distance is constant",
            bodies
        ),
    }))
}

/// The joint of the `i`-th mass when it is a rigid body that a new coordinate turns: the
/// body point that this coordinate does not move. `turned` holds the coordinates that earlier
/// bodies' orientations depend on; the new one is the body's own joint. `None` for point
/// masses, orientations that depend on several new coordinates or not at a constant rate,
/// and pivots at the origin (at every sampled configuration).
///
/// Planar: if `q_j` turns the body at the rate `w = d angle / d q_j` (a nonzero constant)
/// about a pivot `p` fixed in it, then `d com / d q_j = w R90 (com - p)`, so
/// `p = com - R90^-1 (d com / d q_j) / w`, with `R90^-1 (x, y) = (y, -x)`.
///
/// Spatial: `q_j` turns the body about the axis `w = vee(dR/dq_j R')` (world frame, of
/// constant length), so `d com / d q_j = w x (com - p)` for every `p` on the axis; the one
/// drawn is the axis point nearest the centre of mass, `p = com + w x (d com / d q_j) / |w|^2`.
fn pivot(
    model: &mut Model,
    i: usize,
    com: &[Id],
    turned: &mut BTreeSet<usize>,
) -> Option<PointDef> {
    let body = model.bodies.get(i)?;
    let frame = body.frame.clone();
    let same = body.com.len() == com.len()
        && body
            .com
            .clone()
            .iter()
            .zip(com)
            .all(|(&a, &b)| model.graph.expand(a) == b);
    if !same {
        return None;
    }
    let orientation: Vec<Id> = match &frame {
        crate::body::Frame::Planar { angle, .. } if com.len() == 2 => vec![*angle],
        crate::body::Frame::Spatial { rotation, .. } if com.len() == 3 => {
            rotation.iter().flatten().copied().collect()
        }
        _ => return None,
    };
    let deps = moves_with(model, &orientation);
    let new: Vec<usize> = deps.difference(turned).copied().collect();
    turned.extend(deps);
    let [j] = new[..] else { return None };
    let q = model.coords()[j];
    let g = &mut model.graph;
    let pos: Vec<Id> = match frame {
        crate::body::Frame::Planar { angle, .. } => {
            let w = g.diff(angle, q);
            let w = g.expand(w);
            let w = g.as_num(w)?;
            if w.is_zero() {
                return None;
            }
            let (dx, dy) = (g.diff(com[0], q), g.diff(com[1], q));
            let (sx, sy) = (g.scale(dy, w.recip().neg()), g.scale(dx, w.recip()));
            vec![g.add(com[0], sx), g.add(com[1], sy)]
        }
        crate::body::Frame::Spatial { rotation: r, .. } => {
            let v: Vec<Id> = com.iter().map(|&x| g.diff(x, q)).collect();
            let dr: Vec<Vec<Id>> = r
                .iter()
                .map(|row| row.iter().map(|&e| g.diff(e, q)).collect())
                .collect();
            // (dR R')[a][b] = sum_k dR[a][k] R[b][k]; vee takes (2,1), (0,2), (1,0).
            let w: Vec<Id> = [(2, 1), (0, 2), (1, 0)]
                .iter()
                .map(|&(a, b)| {
                    let items: Vec<Id> = (0..3).map(|k| g.mul(dr[a][k], r[b][k])).collect();
                    let s = g.sum(&items);
                    g.expand(s)
                })
                .collect();
            let items: Vec<Id> = w.iter().map(|&x| g.mul(x, x)).collect();
            let w2 = g.sum(&items);
            let w2 = g.expand(w2);
            let w2 = g.as_num(w2)?;
            if w2.is_zero() {
                return None;
            }
            (0..3)
                .map(|a| {
                    let (b, c) = ((a + 1) % 3, (a + 2) % 3);
                    let p = g.mul(w[b], v[c]);
                    let m = g.mul(w[c], v[b]);
                    let x = g.sub(p, m);
                    let x = g.scale(x, w2.recip());
                    g.add(com[a], x)
                })
                .collect()
        }
        crate::body::Frame::Point => return None,
    };
    let pos: Vec<Id> = pos.into_iter().map(|p| g.expand(p)).collect();
    if pos
        .iter()
        .all(|&p| g.as_num(p).is_some_and(|n| n.is_zero()))
        || at_origin(model, &pos)
    {
        return None;
    }
    Some(PointDef {
        name: format!("{}_joint", model.graph.name(q)),
        kind: PointKind::Joint,
        pos,
    })
}

/// Whether `pos` is at the origin at every sampled configuration (parameters at their
/// values): a pivot there is the base.
fn at_origin(model: &Model, pos: &[Id]) -> bool {
    let mut rng = Rng::new(0x0A16);
    let mut v = model.default_values();
    let coords = model.coords();
    (0..SAMPLES).all(|_| {
        for s in &coords {
            v[s.0 as usize] = rng.uniform(-std::f64::consts::PI, std::f64::consts::PI);
        }
        pos.iter().all(|&x| model.graph.eval(x, &v).abs() <= 1e-12)
    })
}

/// The coordinates (indices into `[q1.., q2]`) that `pos` depends on.
fn moves_with(model: &Model, pos: &[Id]) -> BTreeSet<usize> {
    let coords: Vec<Sym> = model.coords();
    model
        .graph
        .topo(pos)
        .into_iter()
        .filter_map(|id| match model.graph.node(id) {
            Node::Sym(s) => coords.iter().position(|c| c == s),
            _ => None,
        })
        .collect()
}

/// Segments and joints of points listed base first (see the module docs).
fn chain_rule(model: &Model, points: &[PointDef]) -> (Vec<[usize; 2]>, Vec<Option<usize>>) {
    let deps: Vec<BTreeSet<usize>> = points.iter().map(|p| moves_with(model, &p.pos)).collect();
    let n = model.coords().len();
    let mut segments = Vec::new();
    let mut rigid_parent = vec![None; points.len()];
    for i in 1..points.len() {
        let parent = (0..i)
            .rev()
            .find(|&j| deps[j].is_subset(&deps[i]))
            .unwrap_or(0);
        if rigid(model, &points[parent].pos, &points[i].pos) {
            segments.push([parent, i]);
            rigid_parent[i] = Some(parent);
        }
    }
    let joints = (0..n)
        .map(|c| {
            let first = (0..points.len()).find(|&i| deps[i].contains(&c))?;
            Some(rigid_parent[first].unwrap_or(first))
        })
        .collect();
    (segments, joints)
}

/// The distance between two points at `SAMPLES` configurations drawn from `seed` (parameters
/// at their values); infinite where it is not finite.
pub(crate) fn sampled_distances(model: &Model, a: &[Id], b: &[Id], seed: u64) -> Vec<f64> {
    let mut rng = Rng::new(seed);
    let mut v = model.default_values();
    let coords = model.coords();
    (0..SAMPLES)
        .map(|_| {
            for s in &coords {
                v[s.0 as usize] = rng.uniform(-std::f64::consts::PI, std::f64::consts::PI);
            }
            let d2: f64 = a
                .iter()
                .zip(b)
                .map(|(&x, &y)| (model.graph.eval(x, &v) - model.graph.eval(y, &v)).powi(2))
                .sum();
            if d2.is_finite() {
                d2.sqrt()
            } else {
                f64::INFINITY
            }
        })
        .collect()
}

/// Whether the distance between two points is the same at every sampled configuration.
fn rigid(model: &Model, a: &[Id], b: &[Id]) -> bool {
    let d = sampled_distances(model, a, b, 0xD2A7);
    d.iter()
        .all(|x| x.is_finite() && (x - d[0]).abs() <= 1e-9 * (1.0 + d[0]))
}

/// A `[drawing]` point that is not finite at a sampled configuration is an error at the table.
fn check_finite(model: &Model, desc: &Description, d: &DrawingDef) -> Result<(), DescError> {
    let mut rng = Rng::new(0xF1A7);
    let mut v = model.default_values();
    let coords = model.coords();
    for _ in 0..SAMPLES {
        for s in &coords {
            v[s.0 as usize] = rng.uniform(-std::f64::consts::PI, std::f64::consts::PI);
        }
        for (p, src) in d
            .points
            .iter()
            .zip(desc.drawing.iter().flat_map(|t| &t.points))
        {
            for (&id, ast) in p.pos.iter().zip(&src.at) {
                let x = model.graph.eval(id, &v);
                if !x.is_finite() {
                    return Err(DescError::new(
                        ErrorKind::InvalidValue,
                        &desc.path,
                        &desc.text,
                        ast.span(),
                        format!(
                            "this coordinate of the point `{}` evaluates to {x} at a sampled configuration",
                            p.name
                        ),
                        "a drawing point must be finite at every configuration",
                    ));
                }
            }
        }
    }
    Ok(())
}

fn normalize(u: [f64; 3]) -> [f64; 3] {
    let n = (u[0] * u[0] + u[1] * u[1] + u[2] * u[2]).sqrt();
    [u[0] / n, u[1] / n, u[2] / n]
}
