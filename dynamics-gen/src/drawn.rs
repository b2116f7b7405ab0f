//! A mechanism's drawing lowered into the graph: the types that the model holds and
//! [`crate::drawing`] derives (apart, so that the model does not import the derivation).

use crate::expr::Id;

/// What a point of a drawing stands for (mirrors `dynamics_api::PointKind`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PointKind {
    /// The fixed base (the world origin for point masses and bodies).
    Base,
    /// A joint: where a coordinate turns the links after it.
    Joint,
    /// A point mass, or a body's centre of mass.
    Mass,
    /// Any other point of a `[drawing]` table.
    Marker,
}

/// One point: its name, what it is, and its position (`dim` expressions of the coordinates).
#[derive(Debug, Clone, PartialEq)]
pub struct PointDef {
    /// Name shown in the drawing: `base`, a point mass's mass parameter (`mass<i>` when
    /// the mass is an expression), a URDF link's name, or the `[drawing]` name.
    pub name: String,
    /// What it stands for.
    pub kind: PointKind,
    /// World position, `dim` expressions of the coordinates.
    pub pos: Vec<Id>,
}

/// A mechanism's drawing, lowered into the model's graph.
#[derive(Debug, Clone, PartialEq)]
pub struct DrawingDef {
    /// 2 (planar) or 3 (spatial).
    pub dim: usize,
    /// The points: a `[drawing]` table's in file order; a derived drawing's base first,
    /// then the masses in file order.
    pub points: Vec<PointDef>,
    /// Pairs of indices into `points`.
    pub segments: Vec<[usize; 2]>,
    /// For each coordinate `[q1.., q2]`, the point where its joint sits.
    pub joints: Vec<Option<usize>>,
    /// Upward unit vector.
    pub up: [f64; 3],
    /// Where the drawing comes from and which rule found its segments, for reports.
    pub origin: String,
}
