//! Every shell block marked runnable (info string `sh runnable`) in README.md and docs/ runs
//! with `bash -euo pipefail` from the workspace root and succeeds. It builds and runs the
//! release binary, so it is slow: ignored in `cargo test`, run by hand (not by
//! `.ci/run`) as `cargo test --test docs_shell -- --ignored`. Files a block adds to
//! `systems/descriptions/` are removed afterwards, passing or failing.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn pages() -> Vec<PathBuf> {
    fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
        let mut entries: Vec<_> = std::fs::read_dir(dir)
            .expect("docs/")
            .map(|e| e.expect("entry").path())
            .collect();
        entries.sort();
        for p in entries {
            if p.is_dir() {
                walk(&p, out);
            } else if p.extension().is_some_and(|x| x == "md") {
                out.push(p);
            }
        }
    }
    let mut out = vec![root().join("README.md")];
    walk(&root().join("docs"), &mut out);
    out
}

/// `(page:line, script)` of every runnable block.
fn runnable() -> Vec<(String, String)> {
    let mut out = Vec::new();
    for page in pages() {
        let text = std::fs::read_to_string(&page).expect("page");
        let name = page
            .strip_prefix(root())
            .unwrap_or(&page)
            .display()
            .to_string();
        let mut open: Option<(usize, bool, String)> = None;
        for (i, line) in text.lines().enumerate() {
            let t = line.trim_start();
            match &mut open {
                Some((start, run, body)) if t.starts_with("```") => {
                    if *run {
                        out.push((format!("{name}:{}", *start + 1), std::mem::take(body)));
                    }
                    open = None;
                }
                Some((_, _, body)) => {
                    body.push_str(line);
                    body.push('\n');
                }
                None if t.starts_with("```") => {
                    let info: Vec<&str> = t[3..].split_whitespace().collect();
                    let run = matches!(info.first(), Some(&"sh") | Some(&"bash"))
                        && info.contains(&"runnable");
                    open = Some((i, run, String::new()));
                }
                None => {}
            }
        }
    }
    out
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
