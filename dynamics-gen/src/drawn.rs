//! A mechanism's drawing lowered into the graph: the types that the model holds and
//! [`crate::drawing`] derives (apart, so that the model does not import the derivation).

use crate::expr::Id;

/// What a point of a drawing stands for (mirrors `dynamics_api::PointKind`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PointKind {
    Base,
    Joint,
    Mass,
    Marker,
}

/// One point: its name, what it is, and its position (`dim` expressions of the coordinates).
#[derive(Debug, Clone, PartialEq)]
pub struct PointDef {
    pub name: String,
    pub kind: PointKind,
    pub pos: Vec<Id>,
}

/// A mechanism's drawing, lowered into the model's graph.
#[derive(Debug, Clone, PartialEq)]
pub struct DrawingDef {
    /// 2 (planar) or 3 (spatial).
    pub dim: usize,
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
