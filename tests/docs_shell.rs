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
        // A block that tunes and then simulates passes what the tune printed.
        let joined = script.replace("\\\n", " ");
        let simulated: Vec<Vec<String>> = joined
            .lines()
            .filter(|l| !l.trim_start().starts_with('#') && l.contains(" simulate "))
            .map(|l| shlex::split(l).unwrap_or_else(|| panic!("{at}: cannot split `{l}`")))
            .collect();
        for line in stdout.lines().filter(|l| l.starts_with("simulate --")) {
            let printed = shlex::split(line).expect("a printed simulate line splits");
            for opt in options(&printed[1..]) {
                assert!(
                    simulated
                        .iter()
                        .any(|words| words.windows(opt.len()).any(|w| w == opt)),
                    "{at}: the tune printed `{line}`, but no simulate in the block passes {opt:?}"
                );
            }
        }
    }
}

/// A command's options, each with its value if it has one (`["--flag", "value"]` or
/// `["--flag"]`).
fn options(words: &[String]) -> Vec<&[String]> {
    let mut out = Vec::new();
    let mut i = 0;
    while i < words.len() {
        let has_value = words.get(i + 1).is_some_and(|w| !w.starts_with("--"));
        let n = if has_value { 2 } else { 1 };
        out.push(&words[i..i + n]);
        i += n;
    }
    out
}

#[test]
fn a_printed_command_line_splits_into_its_options() {
    let words =
        shlex::split("--controller spong --spong-gains \"kp=1 kd=2\" --no-dissipation --lqr-r 3")
            .expect("split");
    let opts: Vec<Vec<&str>> = options(&words)
        .iter()
        .map(|o| o.iter().map(String::as_str).collect())
        .collect();
    assert_eq!(
        opts,
        [
            vec!["--controller", "spong"],
            vec!["--spong-gains", "kp=1 kd=2"],
            vec!["--no-dissipation"],
            vec!["--lqr-r", "3"],
        ]
    );
}

#[test]
fn runnable_blocks_are_found() {
    assert!(runnable()
        .iter()
        .any(|(at, s)| at.starts_with("README.md") && s.contains("tune my-robot")));
}
