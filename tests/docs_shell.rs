//! Every shell block marked runnable (info string `sh runnable`) in README.md and docs/ runs
//! with `bash -euo pipefail` from the workspace root and succeeds. It builds and runs the
//! release binary, so it is slow: ignored in `cargo test`, run by hand (not by
//! `.ci/run`) as `cargo test --test docs_shell -- --ignored`. Files a block adds to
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
#[ignore = "slow (builds the release binary, tunes a new system): run by hand, cargo test --test docs_shell -- --ignored"]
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
        assert!(
            out.status.success(),
            "{at} failed ({}):\n{}\n{}",
            out.status,
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        );
    }
}

#[test]
fn runnable_blocks_are_found() {
    assert!(runnable()
        .iter()
        .any(|(at, s)| at.starts_with("README.md") && s.contains("tune my-robot")));
}
