//! `generate` and `eval` on the command line: deterministic output, and one clear, located
//! message for each kind of bad file or state.

use std::path::PathBuf;
use std::process::{Command, Output};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_underactuated"))
}

fn run(args: &[&str]) -> Output {
    bin().args(args).output().unwrap()
}

fn stderr_of_failure(args: &[&str]) -> String {
    let out = run(args);
    assert!(!out.status.success(), "{args:?} should fail");
    String::from_utf8(out.stderr).unwrap()
}

const ROTARY: &str = "systems/descriptions/rotary-pendulum.toml";

fn rotary_text() -> String {
    std::fs::read_to_string(ROTARY).unwrap()
}

/// A scratch file of this test binary.
fn scratch(name: &str, bytes: &[u8]) -> String {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("cli_generate");
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, bytes).unwrap();
    p.display().to_string()
}

const STATE: [&str; 8] = ["--q1", "0.1", "--q2", "0.2", "--q1dot", "0", "--q2dot", "1"];

#[test]
fn generate_prints_the_same_bytes_every_run() {
    let a = run(&["generate", ROTARY]);
    let b = run(&["generate", ROTARY]);
    assert!(a.status.success());
    assert_eq!(a.stdout, b.stdout);
    assert!(a.stderr.is_empty(), "no timings unless asked");
    let t = run(&["generate", ROTARY, "--timings"]);
    assert_eq!(t.stdout, a.stdout, "--timings does not change stdout");
    let err = String::from_utf8(t.stderr).unwrap();
    assert!(err.contains("parse") && err.contains("emit"), "{err}");
}

#[test]
fn missing_and_non_utf8_files_are_reported_once() {
    for cmd in [&["generate"][..], &["eval"][..]] {
        let mut args: Vec<&str> = cmd.to_vec();
        args.push("no-such-file.toml");
        if cmd[0] == "eval" {
            args.extend(STATE);
        }
        let e = stderr_of_failure(&args);
        assert_eq!(e.matches("No such file").count(), 1, "{e}");
        assert!(e.contains("no-such-file.toml"), "{e}");
    }
    let mut bytes = b"# comment\n".to_vec();
    bytes.extend(b"x = \"\xff\"\n");
    let p = scratch("latin1.toml", &bytes);
    let e = stderr_of_failure(&["generate", &p]);
    assert_eq!(e.matches("not valid UTF-8").count(), 1, "{e}");
    assert!(
        e.contains("latin1.toml:2:6"),
        "located at line 2, column 6: {e}"
    );
}

#[test]
fn cr_only_line_endings_have_a_message() {
    let p = scratch("cr.toml", rotary_text().replace('\n', "\r").as_bytes());
    let e = stderr_of_failure(&["generate", &p]);
    assert!(e.contains("carriage return"), "{e}");
    assert!(e.contains("cr.toml:1:"), "{e}");
    assert!(!e.starts_with("error: \n"), "{e}");
}

#[test]
fn eval_takes_a_file_whatever_its_extension() {
    let p = scratch("rotary.txt", rotary_text().as_bytes());
    let mut args = vec!["eval", p.as_str()];
    args.extend(STATE);
    let out = run(&args);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let e = stderr_of_failure(&["eval", "no-such-system", "--q2", "0", "--q2dot", "0"]);
    assert!(e.contains("unknown system"), "{e}");
}

#[test]
fn eval_fails_when_an_output_is_not_finite() {
    for target in ["rotary-pendulum", ROTARY] {
        let e = stderr_of_failure(&[
            "eval", target, "--q1", "0", "--q2", "1e308", "--q1dot", "0", "--q2dot", "1e308",
        ]);
        assert!(e.contains("not finite"), "{target}: {e}");
        assert!(e.contains('E'), "names the output: {e}");
    }
}
