//! `generate FILE`: the Rust a description generates, with operation counts.

use std::io::Write;
use std::path::PathBuf;

/// Arguments of `generate`.
#[derive(clap::Args)]
pub struct Args {
    /// The description file (TOML).
    pub file: PathBuf,
    /// Also print the time of each stage (parse, derive, emit) to stderr.
    #[arg(long)]
    pub timings: bool,
}

/// Prints the generated Rust for a description, preceded by the operation counts. The
/// output depends on the description only (the stage timings go to stderr on request).
pub fn run(args: &Args) -> anyhow::Result<()> {
    let g = dynamics_gen::generate_file(&args.file)?;
    let mut text = format!(
        "// {} ({}): operation counts per call\n// {:<10} {:>14} {:>12}\n",
        g.model.type_name, g.model.cli_name, "function", "before CSE", "after CSE"
    );
    for f in &g.stats.functions {
        text += &format!(
            "// {:<10} {:>14.0} {:>12}\n",
            f.name, f.ops_before, f.ops_after
        );
    }
    text += &format!(
        "// {} parameter-only constants computed once per parameter set; {} graph nodes\n",
        g.stats.precomputed, g.stats.nodes
    );
    if !g.model.overridden.is_empty() {
        text += &format!(
            "// [parameters] overrides the URDF's values of: {}\n",
            g.model.overridden.join(", ")
        );
    }
    if g.model.has_dissipation() {
        text += "// dissipation: damping and friction per coordinate, in `dissipation()`\n";
    }
    if args.timings {
        eprintln!(
            "generation: parse {:?}, derive {:?}, emit {:?}",
            g.timings.parse, g.timings.derive, g.timings.emit
        );
    }
    text += &g.code;
    match std::io::stdout().lock().write_all(text.as_bytes()) {
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
        r => Ok(r?),
    }
}
