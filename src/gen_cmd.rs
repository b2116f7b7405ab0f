//! `generate` and `eval`: the two commands for people adding systems.

use std::path::Path;

/// Arguments of `eval`.
#[derive(clap::Args)]
pub struct EvalArgs {
    /// A system name (see `underactuated systems`) or a description file.
    pub target: String,
    /// Active coordinates, comma-separated.
    #[arg(long, allow_hyphen_values = true, value_delimiter = ',')]
    pub q1: Vec<f64>,
    /// Passive coordinate.
    #[arg(long, allow_hyphen_values = true)]
    pub q2: f64,
    /// Active velocities, comma-separated.
    #[arg(long, allow_hyphen_values = true, value_delimiter = ',')]
    pub q1dot: Vec<f64>,
    /// Passive velocity.
    #[arg(long, allow_hyphen_values = true)]
    pub q2dot: f64,
}

pub fn generate(_file: &Path) -> anyhow::Result<()> {
    anyhow::bail!("generate: not wired yet")
}

pub fn eval(_args: &EvalArgs) -> anyhow::Result<()> {
    anyhow::bail!("eval: not wired yet")
}
