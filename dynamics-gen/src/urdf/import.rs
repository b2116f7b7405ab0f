//! The description a URDF tree becomes, printed with `[[body]]` entries (spatial form), so
//! that a user can see and edit it: `underactuated import FILE.urdf --passive J --active J1,J2`.
//!
//! Each link with an `<inertial>` is one body. Its rotation is the product, root to link, of
//! each joint's `<origin rpy>` (as `z` yaw, `y` pitch, `x` roll) and its motion (a rotation
//! about `x`, `y` or `z` when the axis is one of them, else `R0 Rz(q) R0'` with
//! `R0 = Rz(alpha) Ry(beta)` taking `z` to the axis), then the `<inertial>`'s `rpy`. The
//! centre of mass is the same chain applied to the link's offsets, multiplied out.

use super::tree::{JointKind, LinkParams, Tree};
use crate::expr::{Graph, Id};
use std::collections::HashMap;

/// An elementary rotation axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Axis {
    X,
    Y,
    Z,
}

impl Axis {
    fn name(self) -> &'static str {
        match self {
            Axis::X => "x",
            Axis::Y => "y",
            Axis::Z => "z",
        }
    }
}

/// The angle of an elementary rotation: a constant, or a joint's coordinate (negated when the
/// joint's axis points along the negative axis).
#[derive(Debug, Clone, Copy, PartialEq)]
enum Angle {
    Const(f64),
    Coord { joint: usize, negated: bool },
}

/// A decimal as short as it round-trips (`0.2`, not `0.20000000000000001`).
fn number(v: f64) -> String {
    let v = if v == 0.0 { 0.0 } else { v };
    format!("{v:?}")
}

fn rpy_rotations(rpy: [f64; 3]) -> Vec<(Axis, Angle)> {
    [(Axis::Z, rpy[2]), (Axis::Y, rpy[1]), (Axis::X, rpy[0])]
        .into_iter()
        .filter(|(_, a)| *a != 0.0)
        .map(|(axis, a)| (axis, Angle::Const(a)))
        .collect()
}

/// The rotation of a revolute joint as elementary rotations.
fn joint_rotations(tree: &Tree, j: usize) -> Vec<(Axis, Angle)> {
    let a = tree.joints[j].axis;
    let coord = |negated| Angle::Coord { joint: j, negated };
    for (i, axis) in [Axis::X, Axis::Y, Axis::Z].into_iter().enumerate() {
        let others = (0..3).filter(|&k| k != i).all(|k| a[k] == 0.0);
        if others {
            return vec![(axis, coord(a[i] < 0.0))];
        }
    }
    // R0 takes z to a: one rotation about x or y when a lies in the y-z or x-z plane, else
    // R0 = Rz(alpha) Ry(beta).
    let (r0, r0_inverse) = if a.x == 0.0 {
        let t = -a.y.atan2(a.z);
        (vec![(Axis::X, t)], vec![(Axis::X, -t)])
    } else if a.y == 0.0 {
        let t = a.x.atan2(a.z);
        (vec![(Axis::Y, t)], vec![(Axis::Y, -t)])
    } else {
        let beta = a.z.clamp(-1.0, 1.0).acos();
        let alpha = a.y.atan2(a.x);
        (
            vec![(Axis::Z, alpha), (Axis::Y, beta)],
            vec![(Axis::Y, -beta), (Axis::Z, -alpha)],
        )
    };
    let constant = |v: Vec<(Axis, f64)>| v.into_iter().map(|(x, t)| (x, Angle::Const(t)));
    constant(r0)
        .chain([(Axis::Z, coord(false))])
        .chain(constant(r0_inverse))
        .collect()
}

/// `list` with consecutive constant rotations about the same axis merged, and zero ones
/// dropped.
fn merged(list: &[(Axis, Angle)]) -> Vec<(Axis, Angle)> {
    let mut out: Vec<(Axis, Angle)> = Vec::new();
    for &(axis, a) in list {
        if let (Some((last_axis, Angle::Const(t))), Angle::Const(u)) = (out.last_mut(), a) {
            if *last_axis == axis {
                *t += u;
                if *t == 0.0 {
                    out.pop();
                }
                continue;
            }
        }
        if a != Angle::Const(0.0) {
            out.push((axis, a));
        }
    }
    out
}

fn angle_text(tree: &Tree, a: Angle) -> String {
    match a {
        Angle::Const(v) => number(v),
        Angle::Coord { joint, negated } => {
            let name = &tree.joints[joint].ident;
            if negated {
                format!("-{name}")
            } else {
                name.clone()
            }
        }
    }
}

/// The type name a robot's name becomes: `double_pendulum` -> `DoublePendulum`.
pub fn type_name(tree: &Tree) -> String {
    camel(&tree.name)
}

fn camel(name: &str) -> String {
    let mut out = String::new();
    for part in name.split(|c: char| !c.is_ascii_alphanumeric()) {
        let mut chars = part.chars();
        if let Some(c) = chars.next() {
            out.push(c.to_ascii_uppercase());
            out.extend(chars);
        }
    }
    if !out.starts_with(|c: char| c.is_ascii_uppercase()) {
        out.insert_str(0, "Robot");
    }
    out
}

/// `text` without one pair of parentheses around all of it.
fn unwrap_parens(text: String) -> String {
    let Some(inner) = text.strip_prefix('(').and_then(|t| t.strip_suffix(')')) else {
        return text;
    };
    let mut depth = 0i32;
    for c in inner.chars() {
        depth += match c {
            '(' => 1,
            ')' => -1,
            _ => 0,
        };
        if depth < 0 {
            return text;
        }
    }
    inner.to_string()
}

/// `s` as a TOML string, escaped by the `toml` crate's serializer.
fn quoted(s: &str) -> String {
    toml::Value::String(s.to_string()).to_string()
}

/// `s` for a `#` comment line: control characters (a newline would end the comment and
/// start TOML) written as `\u{..}` escapes.
fn comment(s: &str) -> String {
    s.chars()
        .map(|c| {
            if c.is_control() {
                format!("\\u{{{:x}}}", c as u32)
            } else {
                c.to_string()
            }
        })
        .collect()
}

/// What a `[urdf]` description adds to its URDF, carried into the printed description as
/// written: values replacing the file's link parameters (`name`, value: its `[parameters]`
/// overrides), parameters beyond the links' (`name = { value, unit }`), lumped parameters
/// (`name`, expression) and a potential `F` beside gravity.
#[derive(Debug, Clone, Default, PartialEq)]
pub(crate) struct Extra {
    pub overrides: Vec<(String, f64)>,
    pub params: Vec<(String, f64, String)>,
    pub lumped: Vec<(String, String)>,
    pub f: Option<String>,
}

/// The description of `tree` with `[[body]]` entries, for gravity `gravity` (world frame);
/// `file` and `command` say where it came from (in the header and `source`).
pub fn description(tree: &Tree, gravity: [f64; 3], file: &str, command: &str) -> String {
    description_with(tree, gravity, file, command, &Extra::default())
}

/// [`description`] with `extra` added.
pub(crate) fn description_with(
    tree: &Tree,
    gravity: [f64; 3],
    file: &str,
    command: &str,
    extra: &Extra,
) -> String {
    let mut g = Graph::new();
    let q: Vec<Id> = tree.coord_names().iter().map(|n| g.symbol(n).1).collect();
    let params = tree.params();
    let ids: HashMap<String, Id> = params
        .iter()
        .map(|(name, _, _)| (name.clone(), g.symbol(name).1))
        .collect();
    // Rotation lists of every link, root to link.
    let mut lists: Vec<Vec<(Axis, Angle)>> = vec![Vec::new(); tree.links.len()];
    for k in 1..tree.links.len() {
        let Some(j) = tree.links[k].joint else {
            continue;
        };
        let joint = &tree.joints[j];
        let mut list = lists[joint.parent].clone();
        list.extend(rpy_rotations(joint.rpy));
        if let (JointKind::Revolute, Some(_)) = (joint.kind, joint.coord) {
            list.extend(joint_rotations(tree, j));
        }
        lists[k] = list;
    }
    // Centres of mass from the symbolic forward kinematics.
    let bodies = super::symbolic::bodies(&mut g, tree, &q, &mut |_, n| ids[n]);

    let mut out = String::new();
    out += &format!("# Generated by `{}`:\n", comment(command));
    out += &format!(
        "# the URDF robot `{}` in {}, as [[body]] entries. The world frame is the root link's\n",
        comment(&tree.name),
        comment(file)
    );
    out += "# (`";
    out += &comment(&tree.links[0].name);
    out += "`); every joint's zero is the URDF's; F = -sum m g . com, from the world origin.\n";
    out += "# Parameters: each link's mass, centre of mass (in its link frame) and inertia (about the\n";
    out += "# centre of mass, in the axes of its <inertial> origin), with the file's values.\n";
    if !extra.overrides.is_empty() {
        let names: Vec<&str> = extra.overrides.iter().map(|(n, _)| n.as_str()).collect();
        out += &format!(
            "# Except, replaced by the description's [parameters]: {}.\n",
            comment(&names.join(", "))
        );
    }
    out += "\n";
    out += "[system]\n";
    out += &format!("name = {}\n", quoted(&camel(&tree.name)));
    out += &format!(
        "doc = {}\n",
        quoted(&format!("The URDF robot `{}`, imported.", tree.name))
    );
    out += &format!("source = {}\n\n", quoted(file));
    let names = tree.coord_names();
    let n = names.len();
    out += "[coordinates]\n";
    out += &format!(
        "active = [{}]\n",
        names[..n - 1]
            .iter()
            .map(|s| quoted(s))
            .collect::<Vec<_>>()
            .join(", ")
    );
    out += &format!("passive = {}\n\n", quoted(&names[n - 1]));
    out += "[parameters]\n";
    for (name, value, unit) in &params {
        let value = extra
            .overrides
            .iter()
            .find(|(n, _)| n == name)
            .map_or(value, |(_, v)| v);
        out += &format!(
            "{name} = {{ value = {}, unit = {} }}\n",
            number(*value),
            quoted(unit)
        );
    }
    for (name, value, unit) in &extra.params {
        out += &format!(
            "{name} = {{ value = {}, unit = {} }}\n",
            number(*value),
            quoted(unit)
        );
    }
    if !extra.lumped.is_empty() {
        out += "\n[lumped]\n";
        for (name, text) in &extra.lumped {
            out += &format!("{name} = {}\n", quoted(text));
        }
    }
    for (k, link) in tree.links.iter().enumerate() {
        let Some(inertial) = &link.inertial else {
            continue;
        };
        let names = LinkParams::of(&link.ident);
        let Some(body) = bodies.iter().find(|b| b.link == k) else {
            continue;
        };
        let com: Vec<String> = body
            .com
            .iter()
            .map(|&c| unwrap_parens(g.display(c)))
            .collect();
        let mut list = lists[k].clone();
        list.extend(rpy_rotations(inertial.rpy));
        let mut list = merged(&list);
        if list.is_empty() {
            list.push((Axis::Z, Angle::Const(0.0)));
        }
        let rotation: Vec<String> = list
            .iter()
            .map(|&(axis, a)| format!("[\"{}\", {}]", axis.name(), quoted(&angle_text(tree, a))))
            .collect();
        let i = &names.inertia;
        out += &format!("\n[[body]]   # link `{}`\n", comment(&link.name));
        out += &format!("mass = {}\n", quoted(&names.mass));
        out += "com = [\n";
        for c in &com {
            out += &format!("    {},\n", quoted(c));
        }
        out += "]\n";
        out += &format!("rotation = [{}]\n", rotation.join(", "));
        out += &format!(
            "inertia = [[{}, {}, {}], [{}, {}], [{}]]\n",
            quoted(&i[0]),
            quoted(&i[1]),
            quoted(&i[2]),
            quoted(&i[3]),
            quoted(&i[4]),
            quoted(&i[5])
        );
    }
    out += "\n[potential]\n";
    if let Some(f) = &extra.f {
        out += &format!("F = {}\n", quoted(f));
    }
    out += &format!(
        "gravity = [{}]\n",
        gravity
            .iter()
            .map(|&x| quoted(&number(x)))
            .collect::<Vec<_>>()
            .join(", ")
    );
    let found = dissipation(tree);
    if !found.is_empty() {
        out += "\n[dissipation]   # the joints' <dynamics damping friction>\n";
        for (name, d, f) in &found {
            let mut items = Vec::new();
            if *d != 0.0 {
                items.push(format!("damping = {}", quoted(&number(*d))));
            }
            if *f != 0.0 {
                items.push(format!("friction = {}", quoted(&number(*f))));
            }
            out += &format!("{name} = {{ {} }}\n", items.join(", "));
        }
    }
    out
}

/// The coordinates whose joints have `<dynamics damping friction>`, with the two values.
pub fn dissipation(tree: &Tree) -> Vec<(String, f64, f64)> {
    tree.coord_names()
        .into_iter()
        .zip(tree.dissipation())
        .filter(|(_, (d, f))| *d != 0.0 || *f != 0.0)
        .map(|(n, (d, f))| (n, d, f))
        .collect()
}
