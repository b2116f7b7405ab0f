//! Description files: the TOML schema, the expression syntax, and located errors.

mod ast;
mod error;
// Errors are rare and carry their whole location; boxing them would buy nothing here.
#[allow(clippy::result_large_err)]
mod parse;
#[allow(clippy::result_large_err)]
mod syntax;
#[cfg(test)]
mod tests;

pub use ast::*;
pub use error::*;
pub(crate) use parse::edit_distance;
pub use parse::parse;
pub use syntax::{parse_expr, parse_expr_placed, Placement};
