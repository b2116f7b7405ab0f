//! The drawing of a URDF's tree, from its kinematics: what the file describes rather than
//! where the masses are.
//!
//! - points: the world origin (`base`), then every moving joint at its child link's frame
//!   origin (merged into the point it would coincide with at every configuration, as a
//!   shoulder at the world origin is the base), then the centre of mass of every moving link
//!   that is off its link's segments;
//! - segments: each moving joint is joined to the joint its parent link turns about (the
//!   base for links fixed to the world, so a fixed base link is a segment between two fixed
//!   points), when their distance is constant (not across a prismatic joint's slide);
//!   a centre of mass drawn is joined to its link's joint;
//! - a centre of mass is on its link's segments when it lies within [`ON_LINE`] of the
//!   segment's length from one of them (a link's own joint to a next one); a link with no
//!   next joint (the last of a chain) always shows its centre of mass, which ends it;
//! - the joint of a coordinate is its joint's point; links fixed to another by fixed joints
//!   are part of it.

use super::rigid;
use crate::drawn::{DrawingDef, PointDef, PointKind};
use crate::expr::Id;
use crate::model::{Model, Rng};
use crate::urdf::{symbolic, LinkParams, Source};

/// A centre of mass closer than this fraction of a segment's length to it is on the link.
pub const ON_LINE: f64 = 0.01;

/// Largest distance between two points over sampled configurations (parameters at their
/// values).
fn max_distance(model: &Model, a: &[Id], b: &[Id]) -> f64 {
    super::sampled_distances(model, a, b, 0x0D1F)
        .into_iter()
        .fold(0.0, f64::max)
}

/// `name`, or `name_2`, `name_3`, ... when a point already has it.
fn unique(points: &[PointDef], name: &str) -> String {
    let mut out = name.to_string();
    let mut k = 2;
    while points.iter().any(|p| p.name == out) {
        out = format!("{name}_{k}");
        k += 1;
    }
    out
}

/// The distance from `p` to the segment `a b`, and the segment's length.
fn to_segment(p: &[f64], a: &[f64], b: &[f64]) -> (f64, f64) {
    let d: Vec<f64> = a.iter().zip(b).map(|(x, y)| y - x).collect();
    let len2: f64 = d.iter().map(|x| x * x).sum();
    let t = if len2 > 0.0 {
        (p.iter()
            .zip(a)
            .zip(&d)
            .map(|((p, a), d)| (p - a) * d)
            .sum::<f64>()
            / len2)
            .clamp(0.0, 1.0)
    } else {
        0.0
    };
    let dist2: f64 = p
        .iter()
        .zip(a)
        .zip(&d)
        .map(|((p, a), d)| (p - a - t * d).powi(2))
        .sum();
    (dist2.sqrt(), len2.sqrt())
}

/// The drawing of the tree of `src` in the graph of `model` (see the module docs).
pub(super) fn derive(model: &mut Model, src: &Source) -> DrawingDef {
    let tree = &src.tree;
    let coords = model.coords();
    let q: Vec<Id> = coords.iter().map(|&s| model.graph.sym(s)).collect();
    let poses = symbolic::poses(&mut model.graph, tree, &q);
    let zero = model.graph.int(0);
    let mut points = vec![PointDef {
        name: "base".into(),
        kind: PointKind::Base,
        pos: vec![zero; 3],
    }];
    let mut segments: Vec<[usize; 2]> = Vec::new();
    let mut joints = vec![None; q.len()];
    let n = tree.links.len();
    // The point a link turns about, and the link that owns its geometry (itself when its
    // joint moves, else the one it is fixed to); the root is the base.
    let mut anchor = vec![0usize; n];
    let mut owner: Vec<usize> = (0..n).collect();
    // Segments from each owner's joint to the next joints.
    let mut owned: Vec<Vec<usize>> = vec![Vec::new(); n];
    for k in 1..n {
        let Some(j) = tree.links[k].joint else {
            continue;
        };
        let joint = &tree.joints[j];
        let from = anchor[joint.parent];
        let Some(c) = joint.coord else {
            anchor[k] = from;
            owner[k] = owner[joint.parent];
            continue;
        };
        let pos = poses[k].1.to_vec();
        let at = if max_distance(model, &points[from].pos, &pos) <= 1e-12 {
            from
        } else {
            let name = unique(&points, &joint.ident);
            points.push(PointDef {
                name,
                kind: PointKind::Joint,
                pos,
            });
            let i = points.len() - 1;
            if rigid(model, &points[from].pos, &points[i].pos) {
                segments.push([from, i]);
                owned[owner[joint.parent]].push(segments.len() - 1);
            }
            i
        };
        anchor[k] = at;
        joints[c] = Some(at);
    }
    // One configuration to place the centres of mass against their links' segments.
    let mut v = model.default_values();
    let mut rng = Rng::new(0xC0A1);
    for s in &coords {
        v[s.0 as usize] = rng.uniform(-std::f64::consts::PI, std::f64::consts::PI);
    }
    for (k, link) in tree.links.iter().enumerate() {
        if !link.moving || link.inertial.is_none() {
            continue;
        }
        let names = LinkParams::of(&link.ident);
        let c = names.com.clone().map(|name| {
            let p = model
                .params
                .iter()
                .find(|p| p.name == name)
                .map(|p| p.sym)
                .expect("the description declares every link parameter");
            model.graph.sym(p)
        });
        let (rw, pw) = poses[k];
        let offset = symbolic::mat_vec(&mut model.graph, &rw, &c);
        let com: Vec<Id> = (0..3)
            .map(|i| {
                let s = model.graph.add(pw[i], offset[i]);
                model.graph.expand(s)
            })
            .collect();
        let at =
            |ids: &[Id]| -> Vec<f64> { ids.iter().map(|&x| model.graph.eval(x, &v)).collect() };
        let p = at(&com);
        let on_line = owned[owner[k]].iter().any(|&s| {
            let [a, b] = segments[s];
            let (dist, len) = to_segment(&p, &at(&points[a].pos), &at(&points[b].pos));
            dist <= ON_LINE * len
        });
        if on_line {
            continue;
        }
        let a = anchor[k];
        let away = max_distance(model, &points[a].pos, &com) > 1e-12;
        let name = unique(&points, &link.ident);
        points.push(PointDef {
            name,
            kind: PointKind::Mass,
            pos: com,
        });
        if away {
            segments.push([a, points.len() - 1]);
        }
    }
    let g = src.gravity;
    let norm = (g[0] * g[0] + g[1] * g[1] + g[2] * g[2]).sqrt();
    let up = if norm > 0.0 {
        // Against gravity, with no negative zeros.
        g.map(|x| if x == 0.0 { 0.0 } else { -x / norm })
    } else {
        [0.0, 0.0, 1.0]
    };
    DrawingDef {
        dim: 3,
        points,
        segments,
        joints,
        up,
        origin: "the URDF's joints: base, then every moving joint at its child link's origin, \
                 joined to the joint its parent link turns about, then the centres of mass off \
                 those segments"
            .into(),
    }
}
