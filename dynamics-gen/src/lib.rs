//! Description files -> symbolic model -> specialized Rust source.
//!
//! Pipeline: [`desc`] parses a TOML description into a spanned AST, [`model`] lowers it
//! into the hash-consed expression DAG of [`expr`] and derives the dynamics terms, and
//! [`emit`] writes Rust for them.

pub mod desc;
pub mod diff;
pub mod eval;
pub mod expand;
pub mod expr;
pub mod num;
#[cfg(feature = "casadi")] pub mod casadi;
