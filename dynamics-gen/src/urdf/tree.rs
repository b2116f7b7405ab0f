//! The kinematic tree of a URDF file: its values read with `urdf-rs`, the positions of its
//! elements found with `quick-xml` (for located errors), and the checks.

use super::error::{UrdfError, Where};
use crate::desc::{ErrorKind, Span};
use nalgebra::{Matrix3, Vector3};
use quick_xml::events::{BytesStart, Event};
use std::collections::HashMap;

/// The kind of a joint that the model takes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointKind {
    /// Revolute or continuous: a rotation about the axis (a revolute joint's `<limit>` is
    /// [`Joint::limit`]).
    Revolute,
    /// A translation along the axis.
    Prismatic,
    /// No motion.
    Fixed,
}

/// A link's `<inertial>`: mass, centre of mass and inertia about it.
#[derive(Debug, Clone, PartialEq)]
pub struct Inertial {
    /// `<mass value>` (kg).
    pub mass: f64,
    /// Centre of mass in the link frame (the `<origin xyz>` of `<inertial>`).
    pub com: [f64; 3],
    /// The `<origin rpy>` of `<inertial>`.
    pub rpy: [f64; 3],
    /// Rotation from the inertial frame to the link frame (from `rpy`).
    pub rotation: Matrix3<f64>,
    /// `ixx, ixy, ixz, iyy, iyz, izz` about the centre of mass, in the inertial frame.
    pub inertia: [f64; 6],
}

impl Inertial {
    /// The inertia tensor about the centre of mass, in the inertial frame.
    pub fn tensor(&self) -> Matrix3<f64> {
        let [xx, xy, xz, yy, yz, zz] = self.inertia;
        Matrix3::new(xx, xy, xz, xy, yy, yz, xz, yz, zz)
    }
}

/// A link of the tree.
#[derive(Debug, Clone, PartialEq)]
pub struct Link {
    /// `<link name>`, as written.
    pub name: String,
    /// The name made into an identifier (the prefix of its parameters' names).
    pub ident: String,
    /// The joint whose child this link is (`None` for the root).
    pub joint: Option<usize>,
    /// Its `<inertial>`; a link without one has no mass and is not a body.
    pub inertial: Option<Inertial>,
    /// True when a moving joint lies between the root and this link.
    pub moving: bool,
    /// The `<link ...>` start tag in the URDF text.
    pub span: Span,
}

/// A joint of the tree.
#[derive(Debug, Clone, PartialEq)]
pub struct Joint {
    /// `<joint name>`, as written (what `passive` and `active` name).
    pub name: String,
    /// The name made into an identifier: the coordinate's name.
    pub ident: String,
    /// How it moves.
    pub kind: JointKind,
    /// Index of the parent link in [`Tree::links`] (it comes before the child).
    pub parent: usize,
    /// Index of the child link in [`Tree::links`].
    pub child: usize,
    /// The `<origin xyz>` (m): the child frame's origin at joint zero, in the parent frame.
    pub xyz: [f64; 3],
    /// The `<origin rpy>` (rad): roll, pitch, yaw of the child frame at joint zero.
    pub rpy: [f64; 3],
    /// The rotation of `rpy`, `Rz(yaw) Ry(pitch) Rx(roll)`.
    pub rotation: Matrix3<f64>,
    /// `<axis xyz>` as written (in the child frame).
    pub axis_raw: [f64; 3],
    /// `axis_raw` normalized to unit length.
    pub axis: Vector3<f64>,
    /// Index of the joint's coordinate in `[q1.., q2]`, for a moving joint.
    pub coord: Option<usize>,
    /// `<dynamics damping>`: viscous damping (N m s/rad, or N s/m for a prismatic joint;
    /// 0 when absent).
    pub damping: f64,
    /// `<dynamics friction>`: Coulomb friction (N m, or N; 0 when absent).
    pub friction: f64,
    /// `<limit lower upper>` of a revolute or prismatic joint (rad, or m), when it gives a
    /// range (`lower < upper`); a continuous joint has none, whatever its file says.
    pub limit: Option<(f64, f64)>,
    /// The `<joint ...>` start tag in the URDF text.
    pub span: Span,
}

/// A URDF kinematic tree with its coordinates chosen.
#[derive(Debug, Clone, PartialEq)]
pub struct Tree {
    /// The `<robot name>`.
    pub name: String,
    /// Links, parents before children; `links[0]` is the root, whose frame is the world.
    pub links: Vec<Link>,
    /// Joints, in the order of their child links.
    pub joints: Vec<Joint>,
    /// The joint of each coordinate, `[q1.., q2]` (the active joints in the order given,
    /// then the passive one).
    pub coords: Vec<usize>,
}

/// Suffixes of a link's inertia parameters, in the order of [`Inertial::inertia`].
pub const INERTIA_KEYS: [&str; 6] = ["ixx", "ixy", "ixz", "iyy", "iyz", "izz"];

/// The names of one link's parameters.
#[derive(Debug, Clone, PartialEq)]
pub struct LinkParams {
    /// `<ident>_mass`.
    pub mass: String,
    /// `<ident>_com_x`, `_com_y`, `_com_z`: the centre of mass in the link frame.
    pub com: [String; 3],
    /// `<ident>_ixx` .. `<ident>_izz`, in the order of [`INERTIA_KEYS`].
    pub inertia: [String; 6],
}

impl LinkParams {
    /// The parameter names of a link whose identifier is `ident`.
    pub fn of(ident: &str) -> LinkParams {
        LinkParams {
            mass: format!("{ident}_mass"),
            com: ["x", "y", "z"].map(|c| format!("{ident}_com_{c}")),
            inertia: INERTIA_KEYS.map(|k| format!("{ident}_{k}")),
        }
    }
}

const KEYWORDS: [&str; 41] = [
    "as", "async", "await", "break", "const", "continue", "crate", "dyn", "else", "enum", "extern",
    "false", "fn", "for", "if", "impl", "in", "let", "loop", "match", "mod", "move", "mut", "pub",
    "ref", "return", "self", "static", "struct", "super", "trait", "true", "type", "unsafe", "use",
    "where", "while", "gen", "pi", "sin", "cos",
];

/// A URDF name made into an identifier: lower case, every character other than an ASCII
/// letter, digit or `_` replaced by `_`, prefixed with `j_` when it starts with a digit,
/// suffixed with `_` when it is a Rust keyword or a name of the description language.
pub fn identifier(name: &str) -> String {
    let mut s: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() {
                c.to_ascii_lowercase()
            } else {
                '_'
            }
        })
        .collect();
    if s.is_empty() || s.starts_with(|c: char| c.is_ascii_digit()) {
        s.insert_str(0, "j_");
    }
    if KEYWORDS.contains(&s.as_str()) || ["tan", "sqrt", "exp", "ln"].contains(&s.as_str()) {
        s.push('_');
    }
    s
}

/// Where the link and joint elements are in the text.
struct Scan {
    robot: Span,
    /// Name, start tag, whether it has an `<inertial>`.
    links: Vec<(String, Span, bool)>,
    /// Name, start tag, the `<mimic>` tag if any.
    joints: Vec<(String, Span, Option<Span>)>,
}

fn name_attr(e: &BytesStart) -> Option<String> {
    e.try_get_attribute("name")
        .ok()
        .flatten()
        .and_then(|a| a.unescape_value().ok().map(|v| v.into_owned()))
}

fn xml_error(at: usize, message: String) -> UrdfError {
    UrdfError::new(
        ErrorKind::Syntax,
        Where::Urdf(Span { start: at, end: at }),
        format!("malformed URDF: {message}"),
        "fix the XML here (every element closed, attributes quoted)",
    )
}

/// Deepest element nesting read: the URDF reader behind [`Tree::parse`] recurses per level, so
/// depth is checked here first (a URDF's deepest element, `<inertia>` in `<inertial>` in
/// `<link>` in `<robot>`, is 4 deep; meshes and extensions add a few).
pub const MAX_XML_DEPTH: usize = 64;

/// Most links of a URDF description (see docs/reference/limits.md for what they cost).
pub const MAX_URDF_LINKS: usize = 64;

/// Most active joints of a URDF description: its bodies are spatial rigid bodies, whose
/// rotations make `M` and the linearization much larger than a point-mass chain's.
pub const MAX_URDF_ACTIVE: usize = 3;

/// Largest URDF file read, in bytes.
pub const MAX_URDF_BYTES: u64 = 8 << 20;

/// Reads the element structure of `text`, checking that it is well-formed XML (a file that
/// does not start with `<` is said to be not XML, without showing its text).
fn scan(text: &str) -> Result<Scan, UrdfError> {
    let start = text.trim_start_matches('\u{feff}').trim_start();
    if !start.starts_with('<') {
        return Err(UrdfError::new(
            ErrorKind::Syntax,
            Where::Urdf(Span::default()),
            "not an XML file: it does not start with `<` (its content is not shown)",
            "give the path of a URDF (XML) file",
        )
        .without_text());
    }
    let mut reader = quick_xml::Reader::from_str(text);
    let mut stack: Vec<(Vec<u8>, usize)> = Vec::new();
    let mut scan = Scan {
        robot: Span::default(),
        links: Vec::new(),
        joints: Vec::new(),
    };
    let mut seen_root = false;
    loop {
        let before = reader.buffer_position() as usize;
        let event = reader
            .read_event()
            .map_err(|e| xml_error(reader.error_position() as usize, e.to_string()))?;
        let after = reader.buffer_position() as usize;
        let tag = Span {
            start: before,
            end: after,
        };
        let (e, empty) = match &event {
            Event::Start(e) => (e, false),
            Event::Empty(e) => (e, true),
            Event::End(_) => {
                stack.pop();
                continue;
            }
            Event::Eof => break,
            _ => continue,
        };
        for attr in e.attributes() {
            attr.map_err(|err| xml_error(before, format!("in this tag: {err}")))?;
        }
        let name = e.local_name().as_ref().to_vec();
        match stack.len() {
            0 => {
                if seen_root || name != b"robot" {
                    return Err(xml_error(
                        before,
                        "the document's one root element must be <robot>".into(),
                    ));
                }
                seen_root = true;
                scan.robot = tag;
            }
            1 => match name.as_slice() {
                b"link" => scan
                    .links
                    .push((name_attr(e).unwrap_or_default(), tag, false)),
                b"joint" => scan
                    .joints
                    .push((name_attr(e).unwrap_or_default(), tag, None)),
                _ => {}
            },
            2 => match (stack[1].0.as_slice(), name.as_slice()) {
                (b"link", b"inertial") => {
                    if let Some(l) = scan.links.last_mut() {
                        l.2 = true;
                    }
                }
                (b"joint", b"mimic") => {
                    if let Some(j) = scan.joints.last_mut() {
                        j.2 = Some(tag);
                    }
                }
                _ => {}
            },
            _ => {}
        }
        if !empty {
            if stack.len() >= MAX_XML_DEPTH {
                return Err(UrdfError::new(
                    ErrorKind::TooLarge,
                    Where::Urdf(tag),
                    format!("elements nested more than {MAX_XML_DEPTH} deep (a URDF needs 4)"),
                    "a URDF's links and joints are siblings under <robot>; the tree is given by the joints' parent and child",
                ));
            }
            stack.push((name, before));
        }
    }
    if let Some((name, at)) = stack.last() {
        return Err(xml_error(
            *at,
            format!(
                "<{}> is not closed before the end of the file",
                String::from_utf8_lossy(name)
            ),
        ));
    }
    if !seen_root {
        return Err(xml_error(0, "no <robot> element".into()));
    }
    Ok(scan)
}

/// `Rz(yaw) Ry(pitch) Rx(roll)`, with sines and cosines within 1e-15 of 0 or 1 made exact
/// (so that `rpy="1.5707963267948966 0 0"` is an exact quarter turn).
pub(crate) fn rpy_matrix(rpy: [f64; 3]) -> Matrix3<f64> {
    let sc = |a: f64| {
        let snap = |x: f64| {
            if x.abs() < 1e-15 {
                0.0
            } else if (x.abs() - 1.0).abs() < 1e-15 {
                x.signum()
            } else {
                x
            }
        };
        (snap(a.sin()), snap(a.cos()))
    };
    let (sr, cr) = sc(rpy[0]);
    let (sp, cp) = sc(rpy[1]);
    let (sy, cy) = sc(rpy[2]);
    let rx = Matrix3::new(1.0, 0.0, 0.0, 0.0, cr, -sr, 0.0, sr, cr);
    let ry = Matrix3::new(cp, 0.0, sp, 0.0, 1.0, 0.0, -sp, 0.0, cp);
    let rz = Matrix3::new(cy, -sy, 0.0, sy, cy, 0.0, 0.0, 0.0, 1.0);
    rz * ry * rx
}

fn finite(values: &[f64]) -> bool {
    values.iter().all(|x| x.is_finite())
}

impl Tree {
    /// Parses `text`, a URDF file, and takes `passive` as the passive coordinate and
    /// `active` (in order) as the active ones. Every other joint must be fixed.
    pub fn parse(text: &str, passive: &str, active: &[&str]) -> Result<Tree, UrdfError> {
        let scan = scan(text)?;
        if scan.links.len() > MAX_URDF_LINKS {
            return Err(UrdfError::new(
                ErrorKind::TooLarge,
                Where::Urdf(scan.links[MAX_URDF_LINKS].1),
                format!(
                    "{} links, past the {MAX_URDF_LINKS} a description may have (each link with an <inertial> adds 10 parameters and a rigid body to M)",
                    scan.links.len()
                ),
                "lump rigidly joined links into one, or model part of the robot separately",
            ));
        }
        if active.len() > MAX_URDF_ACTIVE {
            return Err(UrdfError::new(
                ErrorKind::TooLarge,
                Where::Active(MAX_URDF_ACTIVE),
                format!(
                    "{} active joints, past the {MAX_URDF_ACTIVE} of a URDF description (spatial bodies: the generated code and its generation time grow about as n^4)",
                    active.len()
                ),
                "fix some joints, or describe the system with point masses",
            ));
        }
        let robot = urdf_rs::read_from_string(text).map_err(|e| {
            UrdfError::new(
                ErrorKind::InvalidValue,
                Where::Urdf(scan.robot),
                format!("the URDF reader rejects this file: {e}"),
                "check the attributes' values: numbers where numbers are expected, every required element present",
            )
        })?;
        let link_span = |name: &str| {
            scan.links
                .iter()
                .find(|l| l.0 == name)
                .map_or(scan.robot, |l| l.1)
        };
        let joint_span = |name: &str| {
            scan.joints
                .iter()
                .find(|j| j.0 == name)
                .map_or(scan.robot, |j| j.1)
        };
        let at = Where::Urdf;

        // Links by name.
        let mut link_index: HashMap<&str, usize> = HashMap::new();
        for (i, l) in robot.links.iter().enumerate() {
            if link_index.insert(&l.name, i).is_some() {
                let span = scan
                    .links
                    .iter()
                    .filter(|s| s.0 == l.name)
                    .nth(1)
                    .map_or(scan.robot, |s| s.1);
                return Err(UrdfError::new(
                    ErrorKind::DuplicateName,
                    at(span),
                    format!("two links are named `{}`", l.name),
                    "give every link its own name",
                ));
            }
        }

        // Joints: kinds, links, and the parent of each link.
        let mut parent_joint: Vec<Option<usize>> = vec![None; robot.links.len()];
        let mut children: Vec<Vec<usize>> = vec![Vec::new(); robot.links.len()];
        let mut joint_names: HashMap<&str, usize> = HashMap::new();
        for (ji, j) in robot.joints.iter().enumerate() {
            let span = joint_span(&j.name);
            if joint_names.insert(&j.name, ji).is_some() {
                return Err(UrdfError::new(
                    ErrorKind::DuplicateName,
                    at(scan
                        .joints
                        .iter()
                        .filter(|s| s.0 == j.name)
                        .nth(1)
                        .map_or(span, |s| s.1)),
                    format!("two joints are named `{}`", j.name),
                    "give every joint its own name",
                ));
            }
            use urdf_rs::JointType as T;
            match j.joint_type {
                T::Revolute | T::Continuous | T::Prismatic | T::Fixed => {}
                T::Floating | T::Planar | T::Spherical => {
                    return Err(UrdfError::new(
                        ErrorKind::InvalidValue,
                        at(span),
                        format!(
                            "joint `{}` is {}, which has more than one degree of freedom",
                            j.name,
                            format!("{:?}", j.joint_type).to_lowercase()
                        ),
                        "only revolute, continuous, prismatic and fixed joints are supported: split it into one-axis joints",
                    ));
                }
            }
            if j.mimic.is_some() {
                let mimic = scan
                    .joints
                    .iter()
                    .find(|s| s.0 == j.name)
                    .and_then(|s| s.2)
                    .unwrap_or(span);
                return Err(UrdfError::new(
                    ErrorKind::InvalidValue,
                    at(mimic),
                    format!("joint `{}` mimics another joint", j.name),
                    "mimic joints are not supported: make the joint its own coordinate, or fixed",
                ));
            }
            let find = |name: &str, role: &str| {
                link_index.get(name).copied().ok_or_else(|| {
                    UrdfError::new(
                        ErrorKind::UnknownIdentifier,
                        at(span),
                        format!(
                            "joint `{}` names the {role} link `{name}`, which does not exist",
                            j.name
                        ),
                        "name a link defined in this file",
                    )
                })
            };
            let p = find(&j.parent.link, "parent")?;
            let c = find(&j.child.link, "child")?;
            if parent_joint[c].is_some() {
                return Err(UrdfError::new(
                    ErrorKind::InvalidValue,
                    at(span),
                    format!(
                        "link `{}` is the child of two joints; a URDF must be a tree",
                        j.child.link
                    ),
                    "give every link at most one parent joint",
                ));
            }
            parent_joint[c] = Some(ji);
            children[p].push(ji);
        }

        // The root and the order parents-before-children.
        let roots: Vec<usize> = (0..robot.links.len())
            .filter(|&i| parent_joint[i].is_none())
            .collect();
        if roots.len() != 1 {
            let (message, span) = match roots.get(1) {
                Some(&r) => (
                    format!(
                        "links `{}` and `{}` both have no parent joint; a URDF must have one root",
                        robot.links[roots[0]].name, robot.links[r].name
                    ),
                    link_span(&robot.links[r].name),
                ),
                None => (
                    "every link has a parent joint, so the joints form a cycle".into(),
                    scan.robot,
                ),
            };
            return Err(UrdfError::new(
                ErrorKind::InvalidValue,
                at(span),
                message,
                "connect every link to one root link through joints",
            ));
        }
        let mut order = vec![roots[0]];
        let mut k = 0;
        while k < order.len() {
            for &ji in &children[order[k]] {
                order.push(link_index[robot.joints[ji].child.link.as_str()]);
            }
            k += 1;
        }
        if order.len() != robot.links.len() {
            let lost = (0..robot.links.len())
                .find(|i| !order.contains(i))
                .unwrap_or(0);
            return Err(UrdfError::new(
                ErrorKind::InvalidValue,
                at(link_span(&robot.links[lost].name)),
                format!(
                    "link `{}` is not reachable from the root `{}`: its joints form a cycle",
                    robot.links[lost].name, robot.links[roots[0]].name
                ),
                "a URDF must be a tree",
            ));
        }
        let position: HashMap<usize, usize> =
            order.iter().enumerate().map(|(k, &i)| (i, k)).collect();

        // The chosen coordinates.
        let moving_names: Vec<&str> = robot
            .joints
            .iter()
            .filter(|j| j.joint_type != urdf_rs::JointType::Fixed)
            .map(|j| j.name.as_str())
            .collect();
        let list = || {
            if moving_names.is_empty() {
                "it has no moving joints".to_string()
            } else {
                format!("its moving joints are {}", moving_names.join(", "))
            }
        };
        let lookup = |name: &str, w: Where| {
            joint_names.get(name).copied().ok_or_else(|| {
                let near = moving_names
                    .iter()
                    .map(|n| (crate::desc::edit_distance(name, n), *n))
                    .min();
                let hint = match near {
                    Some((d, n)) if d <= 2 => format!("did you mean `{n}`?"),
                    _ => "name one of the URDF's moving joints".into(),
                };
                UrdfError::new(
                    ErrorKind::UnknownIdentifier,
                    w,
                    format!("the URDF has no joint `{name}`; {}", list()),
                    hint,
                )
            })
        };
        let pj = lookup(passive, Where::Passive)?;
        match robot.joints[pj].joint_type {
            urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous => {}
            ref t => {
                return Err(UrdfError::new(
                    ErrorKind::InvalidValue,
                    Where::Passive,
                    format!(
                        "the passive joint `{passive}` is {}, but the passive coordinate must be an angle",
                        format!("{t:?}").to_lowercase()
                    ),
                    "Assumption 1: choose a revolute or continuous joint as the passive one",
                ))
            }
        }
        let mut coord_joints = Vec::new();
        for (i, name) in active.iter().enumerate() {
            let ji = lookup(name, Where::Active(i))?;
            if robot.joints[ji].joint_type == urdf_rs::JointType::Fixed {
                return Err(UrdfError::new(
                    ErrorKind::InvalidValue,
                    Where::Active(i),
                    format!("joint `{name}` is fixed, so it has no coordinate"),
                    "list only revolute, continuous and prismatic joints",
                ));
            }
            if ji == pj || coord_joints.contains(&ji) {
                return Err(UrdfError::new(
                    ErrorKind::DuplicateName,
                    Where::Active(i),
                    format!("joint `{name}` is listed twice"),
                    "list every moving joint once: the passive one, and the others as active",
                ));
            }
            coord_joints.push(ji);
        }
        if active.is_empty() {
            return Err(UrdfError::new(
                ErrorKind::MissingBlock,
                Where::Active(0),
                "no active joints",
                "list at least one actuated joint",
            ));
        }
        coord_joints.push(pj);
        if let Some(j) = robot
            .joints
            .iter()
            .enumerate()
            .find(|(ji, j)| j.joint_type != urdf_rs::JointType::Fixed && !coord_joints.contains(ji))
            .map(|(_, j)| j)
        {
            return Err(UrdfError::new(
                ErrorKind::MissingBlock,
                at(joint_span(&j.name)),
                format!(
                    "joint `{}` moves, but it is neither the passive joint nor listed as active",
                    j.name
                ),
                "add it to the active joints, or make it fixed in the URDF",
            ));
        }

        // Joints in the order of their child links (links[0] is the root).
        let joint_order: Vec<usize> = order[1..]
            .iter()
            .map(|&l| parent_joint[l].unwrap_or(0))
            .collect();
        let new_joint: HashMap<usize, usize> = joint_order
            .iter()
            .enumerate()
            .map(|(k, &j)| (j, k))
            .collect();
        let mut joints = Vec::with_capacity(joint_order.len());
        for &ji in &joint_order {
            let j = &robot.joints[ji];
            let span = joint_span(&j.name);
            let (xyz, rpy, axis) = (*j.origin.xyz, *j.origin.rpy, *j.axis.xyz);
            if !finite(&xyz) || !finite(&rpy) || !finite(&axis) {
                return Err(UrdfError::new(
                    ErrorKind::InvalidValue,
                    at(span),
                    format!("joint `{}` has a value that is not a finite number", j.name),
                    "give finite numbers in <origin> and <axis>",
                ));
            }
            let kind = match j.joint_type {
                urdf_rs::JointType::Prismatic => JointKind::Prismatic,
                urdf_rs::JointType::Fixed => JointKind::Fixed,
                _ => JointKind::Revolute,
            };
            let axis_v = Vector3::from(axis);
            if kind != JointKind::Fixed && axis_v.norm() < 1e-12 {
                return Err(UrdfError::new(
                    ErrorKind::InvalidValue,
                    at(span),
                    format!("joint `{}` has a zero axis", j.name),
                    "give the axis as a nonzero vector, as in <axis xyz=\"0 0 1\"/>",
                ));
            }
            // Issue 31, item 9: a negative or non-finite damping or friction was written into
            // descriptions that then failed far from the URDF.
            if let Some(d) = &j.dynamics {
                for (what, v) in [("damping", d.damping), ("friction", d.friction)] {
                    if !(v.is_finite() && v >= 0.0) {
                        return Err(UrdfError::new(
                            ErrorKind::InvalidValue,
                            at(span),
                            format!("joint `{}` has <dynamics {what}=\"{v}\">: must be finite and >= 0", j.name),
                            "a joint's damping and friction dissipate energy: give a value >= 0, or leave the attribute out (0)",
                        ));
                    }
                }
            }
            let limited = matches!(
                j.joint_type,
                urdf_rs::JointType::Revolute | urdf_rs::JointType::Prismatic
            );
            let (lower, upper) = (j.limit.lower, j.limit.upper);
            if limited && !(lower.is_finite() && upper.is_finite()) {
                return Err(UrdfError::new(
                    ErrorKind::InvalidValue,
                    at(span),
                    format!("joint `{}` has <limit lower=\"{lower}\" upper=\"{upper}\">: not finite numbers", j.name),
                    "give the joint's travel as finite numbers, lower < upper (rad, or m)",
                ));
            }
            // `urdf-rs` reads an absent `<limit>` as 0..0: no range, so no travel limit.
            let limit = (limited && lower < upper).then_some((lower, upper));
            let axis_unit = if kind == JointKind::Fixed {
                Vector3::x()
            } else {
                axis_v / axis_v.norm()
            };
            joints.push(Joint {
                name: j.name.clone(),
                ident: identifier(&j.name),
                kind,
                parent: position[&link_index[j.parent.link.as_str()]],
                child: position[&link_index[j.child.link.as_str()]],
                xyz,
                rpy,
                rotation: rpy_matrix(rpy),
                axis_raw: axis,
                axis: axis_unit,
                coord: coord_joints.iter().position(|&c| c == ji),
                damping: j.dynamics.as_ref().map_or(0.0, |d| d.damping),
                friction: j.dynamics.as_ref().map_or(0.0, |d| d.friction),
                limit,
                span,
            });
        }

        let mut links: Vec<Link> = Vec::with_capacity(order.len());
        for &li in &order {
            let l = &robot.links[li];
            let span = link_span(&l.name);
            let has_inertial = scan.links.iter().any(|s| s.0 == l.name && s.2);
            let joint = parent_joint[li].map(|j| new_joint[&j]);
            let moving = joint.is_some_and(|j| {
                joints[j].kind != JointKind::Fixed || links[joints[j].parent].moving
            });
            let inertial = if has_inertial {
                let i = &l.inertial;
                let t = &i.inertia;
                let inertia = [t.ixx, t.ixy, t.ixz, t.iyy, t.iyz, t.izz];
                let (com, rpy) = (*i.origin.xyz, *i.origin.rpy);
                if !finite(&inertia) || !finite(&com) || !finite(&rpy) || !i.mass.value.is_finite()
                {
                    return Err(UrdfError::new(
                        ErrorKind::InvalidValue,
                        at(span),
                        format!(
                            "the <inertial> of link `{}` has a value that is not a finite number",
                            l.name
                        ),
                        "give finite numbers for the mass, origin and inertia",
                    ));
                }
                if i.mass.value < 0.0 {
                    return Err(UrdfError::new(
                        ErrorKind::InvalidValue,
                        at(span),
                        format!("link `{}` has a negative mass, {}", l.name, i.mass.value),
                        "masses are at least 0",
                    ));
                }
                Some(Inertial {
                    mass: i.mass.value,
                    com,
                    rpy,
                    rotation: rpy_matrix(rpy),
                    inertia,
                })
            } else {
                None
            };
            if moving && inertial.is_none() {
                return Err(UrdfError::new(
                    ErrorKind::MissingBlock,
                    at(span),
                    format!("link `{}` moves but has no <inertial>", l.name),
                    "give it an <inertial> with <mass> and <inertia> (a massless link needs them as zeros)",
                ));
            }
            links.push(Link {
                name: l.name.clone(),
                ident: identifier(&l.name),
                joint,
                inertial,
                moving,
                span,
            });
        }

        // Identifiers must stay distinct.
        for (k, j) in joints.iter().enumerate() {
            if j.coord.is_some() {
                if let Some(o) = joints[..k]
                    .iter()
                    .find(|o| o.coord.is_some() && o.ident == j.ident)
                {
                    return Err(UrdfError::new(
                        ErrorKind::DuplicateName,
                        at(j.span),
                        format!(
                            "joints `{}` and `{}` both become the coordinate `{}`",
                            o.name, j.name, j.ident
                        ),
                        "rename one of the joints",
                    ));
                }
            }
        }
        for (k, l) in links.iter().enumerate() {
            if l.inertial.is_some() {
                if let Some(o) = links[..k]
                    .iter()
                    .find(|o| o.inertial.is_some() && o.ident == l.ident)
                {
                    return Err(UrdfError::new(
                        ErrorKind::DuplicateName,
                        at(l.span),
                        format!(
                            "links `{}` and `{}` both give parameters named `{}_...`",
                            o.name, l.name, l.ident
                        ),
                        "rename one of the links",
                    ));
                }
            }
        }
        let mut coords = vec![0; coord_joints.len()];
        for (k, j) in joints.iter().enumerate() {
            if let Some(c) = j.coord {
                coords[c] = k;
            }
        }
        Ok(Tree {
            name: robot.name,
            links,
            joints,
            coords,
        })
    }

    /// Number of coordinates (active and passive).
    pub fn n_coords(&self) -> usize {
        self.coords.len()
    }

    /// The coordinates' names `[q1.., q2]`.
    pub fn coord_names(&self) -> Vec<String> {
        self.coords
            .iter()
            .map(|&j| self.joints[j].ident.clone())
            .collect()
    }

    /// The `<dynamics damping friction>` of each coordinate's joint, in `[q1.., q2]` order.
    pub fn dissipation(&self) -> Vec<(f64, f64)> {
        self.coords
            .iter()
            .map(|&j| (self.joints[j].damping, self.joints[j].friction))
            .collect()
    }

    /// The `<limit lower upper>` of each active coordinate's joint, in `q1..` order (see
    /// [`Joint::limit`]).
    pub fn travel(&self) -> Vec<Option<(f64, f64)>> {
        let active = &self.coords[..self.coords.len().saturating_sub(1)];
        active.iter().map(|&j| self.joints[j].limit).collect()
    }

    /// Every parameter, `(name, default value, unit)`: per link with an `<inertial>`, in
    /// link order, its mass, centre of mass and inertia entries.
    pub fn params(&self) -> Vec<(String, f64, &'static str)> {
        let mut out = Vec::new();
        for l in &self.links {
            let Some(i) = &l.inertial else { continue };
            let p = LinkParams::of(&l.ident);
            out.push((p.mass, i.mass, "kg"));
            for (name, v) in p.com.into_iter().zip(i.com) {
                out.push((name, v, "m"));
            }
            for (name, v) in p.inertia.into_iter().zip(i.inertia) {
                out.push((name, v, "kg m^2"));
            }
        }
        out
    }
}
