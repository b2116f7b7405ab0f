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

/// The range of every gain's size in `[control]` (`kp kd kc ke`, and `spong`'s `|kp| |kd|
/// |ke| sat`): the command line's `--gains` range (`controller::tune::GAIN_RANGE`, checked
/// equal by the command line's tests), so that a description holds no gain the command line
/// refuses (1e300, or the subnormal 1e-320 that slows every step).
pub const GAIN_RANGE: (f64, f64) = (1e-9, 1e9);
pub use syntax::{parse_expr, parse_expr_placed, Placement};
