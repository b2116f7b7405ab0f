//! The `underactuated` command line: generate and inspect system dynamics, simulate the
//! energy-level-set controller, check gains.

use clap::{Parser, Subcommand};
use std::path::PathBuf;

mod gen_cmd;
mod plots;
mod sim_cmd;

#[derive(Parser)]
#[command(name = "underactuated", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand)]
enum Command {
    /// Print the Rust that a description file generates, with operation counts.
    Generate {
        /// The description file (TOML).
        file: PathBuf,
    },
    /// Evaluate M11 M12 M22 h1 h2 B A F E at one state and print them as JSON.
    Eval(gen_cmd::EvalArgs),
    /// Simulate a system under the level-set controller (or the baseline) and print a summary.
    Simulate(sim_cmd::SimArgs),
    /// Report the conditions of Theorem 2 for a system's gains and initial state.
    CheckGains {
        #[command(flatten)]
        args: sim_cmd::SimArgs,
        /// Grid points per axis for the checks over q.
        #[arg(long, default_value_t = 41)]
        grid: usize,
    },
    /// Compare the level-set law with braking and the Fantoni-Lozano law (Remark 6).
    Compare(sim_cmd::SimArgs),
    /// List the generated systems with coordinates, parameters and the paper's gains.
    Systems,
}

fn main() {
    let cli = Cli::parse();
    let result = match cli.command {
        Some(Command::Generate { file }) => gen_cmd::generate(&file),
        Some(Command::Eval(args)) => gen_cmd::eval(&args),
        Some(Command::Simulate(args)) => sim_cmd::simulate_cmd(args),
        Some(Command::CheckGains { args, grid }) => sim_cmd::check_cmd(args, grid),
        Some(Command::Compare(args)) => sim_cmd::compare_cmd(args),
        Some(Command::Systems) => sim_cmd::systems_cmd(),
        None => sim_cmd::default_run(),
    };
    if let Err(e) = result {
        eprintln!("{e:#}");
        std::process::exit(1);
    }
}
