//! The `underactuated` binary: the command line of `underactuated-cli` over the systems of
//! `systems`. Kept this thin so that editing a description rebuilds `systems` and this file
//! only, then relinks (docs/internals/workspace.md).

#[cfg(test)]
mod cli_reference;

fn main() {
    underactuated_cli::main(&systems::REGISTRY);
}
