//! Every shell block marked runnable (info string `sh runnable`) in README.md and docs/ runs
//! with `bash -euo pipefail` from the workspace root and succeeds. It builds and runs the
//! release binary, so it is slow: ignored in `cargo test`, run by `.ci/docs` as
//! `cargo test --test docs_shell -- --ignored`. Files a block adds to
//! `systems/descriptions/` are removed afterwards, passing or failing.

mod markdown;

use markdown::{all_blocks, root};
use std::collections::BTreeSet;
use std::path::PathBuf;
use std::process::Command;

/// `(page:line, script)` of every runnable block: `sh` or `bash`, marked `runnable`.
fn runnable() -> Vec<(String, String)> {
    all_blocks()
        .into_iter()
        .filter(|b| {
            matches!(b.lang(), Some("sh" | "bash")) && b.info.iter().any(|w| w == "runnable")
        })
        .map(|b| (b.at, b.text))
        .collect()
}

fn descriptions() -> BTreeSet<PathBuf> {
    std::fs::read_dir(root().join("systems/descriptions"))
        .expect("systems/descriptions")
        .map(|e| e.expect("entry").path())
        .collect()
}

/// Removes the files a block added to `systems/descriptions/`, when dropped.
struct Restore(BTreeSet<PathBuf>);

impl Drop for Restore {
    fn drop(&mut self) {
        for p in descriptions().difference(&self.0) {
            let _ = std::fs::remove_file(p);
        }
    }
}

#[test]
#[ignore = "slow (builds the release binary, tunes a new system): run by .ci/docs"]
fn every_runnable_shell_block_succeeds() {
    let blocks = runnable();
    assert!(!blocks.is_empty(), "no block is marked `sh runnable`");
    for (at, script) in blocks {
        let _restore = Restore(descriptions());
        let out = Command::new("bash")
            .args(["-euo", "pipefail", "-c", &script])
            .current_dir(root())
            .output()
            .expect("bash");
        let stdout = String::from_utf8_lossy(&out.stdout);
        assert!(
            out.status.success(),
            "{at} failed ({}):\n{stdout}\n{}",
            out.status,
            String::from_utf8_lossy(&out.stderr)
        );
        // A block that tunes and then simulates passes what the tune printed, as printed.
        let joined = script.replace("\\\n", " ");
        for line in stdout.lines().filter(|l| l.starts_with("simulate --")) {
            for opt in options(line) {
                assert!(
                    joined.contains(&opt),
                    "{at}: the tune printed `{line}`, but the block does not pass `{opt}`"
                );
            }
        }
    }
}

/// The options of a printed command line, each with its value as printed (`--flag value`,
/// `--flag "a b"`, or a lone `--flag`), after the leading word.
fn options(line: &str) -> Vec<String> {
    let mut words = Vec::new();
    let mut cur = String::new();
    let mut quoted = false;
    for c in line.chars() {
        match c {
            '"' => {
                quoted = !quoted;
                cur.push(c);
            }
            c if c.is_whitespace() && !quoted => {
                if !cur.is_empty() {
                    words.push(std::mem::take(&mut cur));
                }
            }
            c => cur.push(c),
        }
    }
    if !cur.is_empty() {
        words.push(cur);
    }
    let mut out: Vec<String> = Vec::new();
    for w in words.into_iter().skip(1) {
        match out.last_mut() {
            Some(last) if !w.starts_with("--") && !last.contains(' ') => {
                last.push(' ');
                last.push_str(&w);
            }
            _ => out.push(w),
        }
    }
    out
}

#[test]
fn a_printed_command_line_splits_into_its_options() {
    assert_eq!(
        options(
            "simulate --controller spong --spong-gains \"kp=1 kd=2\" --no-dissipation --lqr-r 3"
        ),
        [
            "--controller spong",
            "--spong-gains \"kp=1 kd=2\"",
            "--no-dissipation",
            "--lqr-r 3"
        ]
    );
}

#[test]
fn runnable_blocks_are_found() {
    assert!(runnable()
        .iter()
        .any(|(at, s)| at.starts_with("README.md") && s.contains("tune my-robot")));
}
