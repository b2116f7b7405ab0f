//! The basin cache (`cli/src/cache.rs`): a second run of the same binary reads the estimate,
//! another build does not, and a cache file that is a link or is not a plain estimate is
//! neither read nor written through.

mod common;

use common::command_json;
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Command;

fn scratch(name: &str) -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("basin_cache-{name}"));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The basin of a short `simulate rotary-pendulum` with the cache in `cache`, run by `exe`.
fn basin(exe: &Path, cache: &Path) -> Value {
    let mut cmd = Command::new(exe);
    cmd.args(["simulate", "rotary-pendulum", "--t-end", "1", "--json"])
        .env("UNDERACTUATED_CACHE", cache);
    command_json(cmd)["basin"].clone()
}

fn cache_files(dir: &Path) -> Vec<PathBuf> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "json"))
        .collect()
}

#[test]
fn the_same_build_reads_it_another_build_does_not() {
    let dir = scratch("builds");
    let cache = dir.join("cache");
    let exe = PathBuf::from(env!("CARGO_BIN_EXE_underactuated"));
    let first = basin(&exe, &cache);
    assert_eq!(first["cached"], Value::Bool(false));
    let second = basin(&exe, &cache);
    assert_eq!(second["cached"], Value::Bool(true));
    assert_eq!(first["rho"], second["rho"]);
    // A copy of the binary has another modification time: another build, a fresh estimate.
    let copy = dir.join("underactuated-copy");
    std::fs::copy(&exe, &copy).unwrap();
    let other = basin(&copy, &cache);
    assert_eq!(other["cached"], Value::Bool(false));
    assert_eq!(other["rho"], first["rho"]);
    assert_eq!(cache_files(&cache).len(), 2);
}

#[cfg(unix)]
#[test]
fn a_link_or_a_forged_file_in_the_cache_is_not_read_nor_written_through() {
    let dir = scratch("hostile");
    let cache = dir.join("cache");
    let exe = PathBuf::from(env!("CARGO_BIN_EXE_underactuated"));
    let honest = basin(&exe, &cache)["rho"].as_f64().unwrap();
    let [file] = cache_files(&cache).try_into().unwrap();
    // A link to a forged estimate with a much larger basin.
    let forged = dir.join("forged.json");
    let text = std::fs::read_to_string(&file)
        .unwrap()
        .replace(&format!("\"rho\":{honest}"), "\"rho\":1e9");
    assert!(text.contains("1e9"), "{text}");
    std::fs::write(&forged, &text).unwrap();
    std::fs::remove_file(&file).unwrap();
    std::os::unix::fs::symlink(&forged, &file).unwrap();
    let b = basin(&exe, &cache);
    assert_eq!(b["cached"], Value::Bool(false));
    assert_eq!(b["rho"].as_f64(), Some(honest));
    // The estimate was written in the link's place, not through it.
    assert_eq!(std::fs::read_to_string(&forged).unwrap(), text);
    assert!(!std::fs::symlink_metadata(&file)
        .unwrap()
        .file_type()
        .is_symlink());
    // A file too large to be an estimate is not read either.
    std::fs::write(&file, " ".repeat(70 * 1024)).unwrap();
    assert_eq!(basin(&exe, &cache)["cached"], Value::Bool(false));
}
