//! URDF input: a kinematic tree read with `urdf-rs`, its symbolic forward kinematics into the
//! expression graph, and an independent numeric path (Featherstone's CRBA and RNEA) to check
//! the symbolic one against.
//!
//! Conventions: the root link's frame is the world frame; every joint's zero is the URDF's
//! zero (the child frame at the joint's `<origin>`); a revolute or continuous joint turns
//! the child about its unit `<axis>` (normalized here) by the right-hand rule, a prismatic
//! joint moves it along the axis; gravity is a constant vector in the world frame and
//! `F = -sum m g . com` over every link with an `<inertial>`, with no constant dropped.
//! Each link's inertia is taken in the frame of its `<inertial>` origin (its `rpy`
//! included), about its centre of mass.

mod error;
pub mod import;
pub mod numeric;
mod source;
pub mod symbolic;
mod tree;

pub use error::{UrdfError, Where};
pub use source::Source;
pub use tree::{
    identifier, Inertial, Joint, JointKind, Link, LinkParams, Tree, INERTIA_KEYS, MAX_URDF_BYTES,
    MAX_XML_DEPTH,
};
