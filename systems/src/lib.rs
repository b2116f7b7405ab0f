//! Generated systems.
