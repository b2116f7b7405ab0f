//! Description files: the TOML schema, the expression syntax, and located errors.

mod ast;
mod error;

pub use ast::*;
pub use error::*;
