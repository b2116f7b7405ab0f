//! Running the command line from integration tests.

use serde_json::Value;
use std::process::Command;

/// Runs `underactuated ARGS`, which must succeed, and parses its stdout as JSON.
#[allow(dead_code)] // each test crate compiles this module; not all of them use it
pub fn run_json(args: &[&str]) -> Value {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_underactuated"));
    cmd.args(args);
    command_json(cmd)
}

/// Runs `cmd` (a binary, its arguments and environment as set), which must succeed, and
/// parses its stdout as JSON.
pub fn command_json(mut cmd: Command) -> Value {
    let out = cmd.output().unwrap();
    assert!(
        out.status.success(),
        "{cmd:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

/// Runs `underactuated tune ARGS` and parses its stdout as JSON: it must succeed, or fail
/// only for the verdict that the tuned gains are not usable (printed all the same).
#[allow(dead_code)] // each test crate compiles this module; not all of them use it
pub fn run_tune_json(args: &[&str]) -> Value {
    let out = Command::new(env!("CARGO_BIN_EXE_underactuated"))
        .args(args)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        out.status.success() || err.contains("not a usable controller"),
        "{args:?}: {err}"
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

/// Runs `underactuated ARGS`, which must fail, and returns its stderr.
#[allow(dead_code)] // each test crate compiles this module; not all of them use it
pub fn run_err(args: &[&str]) -> String {
    let out = Command::new(env!("CARGO_BIN_EXE_underactuated"))
        .args(args)
        .output()
        .unwrap();
    assert!(!out.status.success(), "{args:?} should fail");
    String::from_utf8(out.stderr).unwrap()
}
