//! One module per command.

pub mod check_gains;
pub mod compare;
pub mod eval;
pub mod generate;
pub mod import;
pub mod merge;
pub mod plot_tradeoff;
pub mod simulate;
pub mod sweep;
pub mod systems;
pub mod tune;

/// The error for a system name that is not generated.
pub fn unknown(name: &str) -> anyhow::Error {
    anyhow::anyhow!(
        "unknown system `{name}`; known: {}",
        systems::names().join(", ")
    )
}
