//! The `underactuated` command line: generate and inspect system dynamics, simulate the
//! energy-level-set controller, check gains.

use clap::{Parser, Subcommand};
use std::path::PathBuf;

mod gen_cmd;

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
}

fn main() {
    let cli = Cli::parse();
    let result = match cli.command {
        Some(Command::Generate { file }) => gen_cmd::generate(&file),
        Some(Command::Eval(args)) => gen_cmd::eval(&args),
        None => Ok(()),
    };
    if let Err(e) = result {
        eprintln!("{e:#}");
        std::process::exit(1);
    }
}
