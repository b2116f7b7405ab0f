//! The command-line reference, docs/reference/cli.md, written from the clap definitions. The
//! test `cli_reference` fails when the file differs from what the definitions print;
//! `UPDATE_DOCS=1 cargo test -p underactuated --bin underactuated cli_reference` rewrites it.

use clap::{Arg, Command};

/// Where the reference lives, relative to the workspace root.
pub const PATH: &str = "docs/reference/cli.md";

/// The whole reference: the program, then every command and its options.
pub fn markdown(cmd: &Command) -> String {
    let mut out = String::from(
        "# The command line\n\n\
         <!-- Generated from the clap definitions by src/cli_reference.rs; do not edit. \
         Regenerate: UPDATE_DOCS=1 cargo test -p underactuated --bin underactuated cli_reference -->\n\n",
    );
    let name = cmd.get_name().to_string();
    if let Some(about) = cmd.get_about() {
        out += &format!("{about}\n\n");
    }
    out += &format!(
        "Without a command, `{name}` runs the main job (see [Control and tuning](../guide/control-and-tuning.md#the-main-job)); \
         `{name} --update-assets` runs it and also rewrites `assets/tiptoebot-best.gif`, the README's picture. \
         The docs write `{name} ...`: put it on the PATH once with `cargo install --path .` at the workspace's root, \
         or write `cargo run --release -- ...` in its place. \
         Every command prints its options with `--help`. Where a value must lie, and the work caps: \
         [Bounds of the command line](bounds.md).\n\n"
    );
    out += "| command | what |\n|---|---|\n";
    for sub in cmd.get_subcommands() {
        let anchor = format!("{name}-{}", sub.get_name());
        out += &format!(
            "| [`{}`](#{anchor}) | {} |\n",
            sub.get_name(),
            one_line(sub.get_about().map(|a| a.to_string()).unwrap_or_default())
        );
    }
    for sub in cmd.get_subcommands() {
        out += &command(&name, sub);
    }
    out
}

fn one_line(s: String) -> String {
    s.split_whitespace()
        .collect::<Vec<_>>()
        .join(" ")
        .replace('|', "\\|")
}

fn command(program: &str, cmd: &Command) -> String {
    let mut cmd = cmd
        .clone()
        .bin_name(format!("{program} {}", cmd.get_name()));
    let mut out = format!("\n## {program} {}\n\n", cmd.get_name());
    if let Some(about) = cmd.get_long_about().or(cmd.get_about()) {
        out += &format!("{}\n\n", one_line(about.to_string()));
    }
    let usage = cmd.render_usage().to_string();
    let usage = usage.trim_start_matches("Usage: ").trim();
    out += &format!("```text\n{usage}\n```\n\n");
    let args: Vec<&Arg> = cmd
        .get_arguments()
        .filter(|a| !a.is_hide_set() && a.get_id() != "help" && a.get_id() != "version")
        .collect();
    for a in args {
        out += &format!("- {}\n", argument(a));
    }
    out
}

fn argument(a: &Arg) -> String {
    let names: Vec<String> = a
        .get_value_names()
        .map(|v| v.iter().map(|n| n.to_string()).collect())
        .unwrap_or_else(|| vec![a.get_id().as_str().to_uppercase()]);
    let takes = a.get_num_args().is_some_and(|n| n.takes_values()) || a.is_positional();
    let mut head = if a.is_positional() {
        format!("`<{}>`", names.join("> <"))
    } else {
        let mut s = String::new();
        if let Some(c) = a.get_short() {
            s += &format!("-{c}, ");
        }
        if let Some(l) = a.get_long() {
            s += &format!("--{l}");
        }
        if takes {
            s += &format!(" <{}>", names.join("> <"));
        }
        format!("`{s}`")
    };
    if a.is_required_set() && !a.is_positional() {
        head += " (required)";
    }
    let mut text = a
        .get_long_help()
        .or(a.get_help())
        .map(|h| one_line(h.to_string()))
        .unwrap_or_default();
    let values: Vec<String> = a
        .get_possible_values()
        .iter()
        .filter(|v| !v.is_hide_set())
        .map(|v| format!("`{}`", v.get_name()))
        .collect();
    if takes && !values.is_empty() {
        text += &format!(" Values: {}.", values.join(", "));
    }
    let defaults: Vec<String> = a
        .get_default_values()
        .iter()
        .map(|v| v.to_string_lossy().into_owned())
        .collect();
    if takes && !defaults.is_empty() {
        text += &format!(" Default: `{}`.", defaults.join(","));
    }
    format!("{head}: {}", text.trim())
}

#[cfg(test)]
mod tests {
    use clap::CommandFactory;

    #[test]
    fn cli_reference() {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(super::PATH);
        let now = super::markdown(&underactuated_cli::Cli::command());
        if std::env::var_os("UPDATE_DOCS").is_some() {
            std::fs::write(&path, &now).expect("write docs/reference/cli.md");
            return;
        }
        let old = std::fs::read_to_string(&path).unwrap_or_default();
        assert!(
            old == now,
            "{} is stale: regenerate it with `UPDATE_DOCS=1 cargo test -p underactuated --bin underactuated cli_reference`",
            super::PATH
        );
    }

    #[test]
    fn the_reference_lists_every_command_and_option() {
        let cmd = underactuated_cli::Cli::command();
        let md = super::markdown(&cmd);
        for sub in cmd.get_subcommands() {
            assert!(md.contains(&format!("\n## underactuated {}\n", sub.get_name())));
            for a in sub.get_arguments().filter(|a| a.get_id() != "help") {
                if let Some(l) = a.get_long() {
                    assert!(
                        md.contains(&format!("`--{l}")),
                        "--{l} of {}",
                        sub.get_name()
                    );
                }
            }
        }
        assert!(md.contains("`--torque-limit <TORQUE_LIMIT>`"));
    }
}
