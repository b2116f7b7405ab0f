//! The `underactuated` command line: generate and inspect system dynamics, simulate the
//! energy-level-set controller, check gains.
//!
//! Layout: `cmd::<command>` holds one command each; `report` holds the text, JSON, CSV and
//! figure output they share; `options` and `setup` turn the shared simulation options and a
//! description's `[control]` defaults into a run.
//!
//! The crate names no system: the binary passes the [`Registry`] of the systems it links to
//! [`main`], and every command runs on an erased system ([`dynamics_api::Erased`]), so that
//! its code is compiled once per number of active coordinates, here, and editing a
//! description does not rebuild it (docs/internals/workspace.md).

use clap::{Parser, Subcommand};
use dynamics_api::Registry;
use std::sync::OnceLock;

mod cache;
mod cmd;
pub mod embed;
mod options;
mod ranges;
mod report;
mod riglog;
mod robust;
mod setup;

/// The command line's definitions (for the reference in docs/reference/cli.md).
#[derive(Parser)]
#[command(
    name = "underactuated",
    version,
    about,
    args_conflicts_with_subcommands = true
)]
pub struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
    /// With the main job (no command): also rewrite `assets/tiptoebot-best.gif`, the README's
    /// picture, from the GIF it draws in `out/tiptoebot-best/` (at the workspace's root only).
    #[arg(long)]
    update_assets: bool,
}

#[derive(Subcommand)]
enum Command {
    /// Print the Rust that a description file generates, with operation counts.
    Generate(cmd::generate::Args),
    /// Evaluate M11 M12 M22 h1 h2 B A F E at one state and print them as JSON.
    Eval(cmd::eval::Args),
    /// Simulate a system under the level-set controller (or the baseline) and print a summary.
    Simulate(cmd::simulate::Args),
    /// Report the conditions of Theorem 2 for a system's gains and initial state.
    CheckGains(cmd::check_gains::Args),
    /// Compare the level-set law with braking and the Fantoni-Lozano law (Remark 6).
    Compare(options::SimArgs),
    /// Print the description a URDF file becomes, with `[[body]]` entries, to read and edit.
    Import(cmd::import::Args),
    /// List the generated systems with coordinates, parameters and the paper's gains.
    Systems,
    /// Run many simulations over initial states, parameters and imperfections (region of
    /// attraction, robustness, Remark 6 as statistics), in parallel, resumable, shardable.
    Sweep(cmd::sweep::Args),
    /// Search for gains that satisfy Theorem 2 with a margin (certified for all q) and catch
    /// fastest under a torque limit (CMA-ES over the simulated starts).
    Tune(cmd::tune::Args),
    /// Join the shard directories of a sweep into the files of one unsharded run.
    Merge(cmd::sweep::MergeArgs),
    /// Draw the tiptoebot trade-off figure from scripts/tradeoff/tiptoebot.sh's CSV.
    PlotTradeoff(cmd::plot_tradeoff::Args),
    /// Feed a rig's log (`simulate --rig-log`, or a rig's own) to a fresh controller of the
    /// same options and report where its commands differ from the logged ones.
    Replay(cmd::replay::Args),
}

/// The systems the binary links, set once by [`main`].
static SYSTEMS: OnceLock<&'static Registry> = OnceLock::new();

/// The linked systems (none before [`main`] runs).
fn registry() -> &'static Registry {
    const NONE: Registry = Registry {
        names: &[],
        get: |_| None,
    };
    SYSTEMS.get().copied().unwrap_or(&NONE)
}

/// Runs the command line over `systems` and exits non-zero with the error's chain on failure.
pub fn main(systems: &'static Registry) {
    // A closed stdout (`underactuated systems | head -c 1`) ends the program quietly, as it
    // does other tools, rather than a panic in `println!` with exit 101 (issue 31, item 9):
    // Rust ignores SIGPIPE, so the default action is restored.
    #[cfg(unix)]
    // SAFETY: called first thing in `main`, before any thread is spawned; SIG_DFL is a valid
    // handler for SIGPIPE.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    let _ = SYSTEMS.set(systems);
    let cli = Cli::parse();
    let result = match cli.command {
        Some(Command::Generate(args)) => cmd::generate::run(&args),
        Some(Command::Eval(args)) => cmd::eval::run(&args),
        Some(Command::Simulate(args)) => cmd::simulate::run(args),
        Some(Command::CheckGains(args)) => cmd::check_gains::run(args),
        Some(Command::Compare(args)) => cmd::compare::run(args),
        Some(Command::Import(args)) => cmd::import::run(&args),
        Some(Command::Systems) => cmd::systems::run(),
        Some(Command::Sweep(args)) => cmd::sweep::run(args),
        Some(Command::Merge(args)) => cmd::merge::run(args),
        Some(Command::Tune(args)) => cmd::tune::run(args),
        Some(Command::PlotTradeoff(args)) => cmd::plot_tradeoff::run(args),
        Some(Command::Replay(args)) => cmd::replay::run(args),
        None => cmd::simulate::default_run(cli.update_assets),
    };
    if let Err(e) = result {
        eprintln!("{e:#}");
        std::process::exit(1);
    }
}

#[cfg(test)]
mod tests {
    /// The edit-run loop's premise: an edited description rebuilds `systems` and the thin
    /// binary, not this crate, which must therefore not depend on `systems`.
    #[test]
    fn the_command_line_does_not_depend_on_the_generated_systems() {
        let manifest = include_str!("../Cargo.toml");
        for line in manifest.lines().map(str::trim) {
            let key = line.split(['=', ' ', '.']).next().unwrap_or("");
            assert!(
                key != "systems" && !line.contains("dependencies.systems"),
                "cli/Cargo.toml: {line}"
            );
        }
    }
}
