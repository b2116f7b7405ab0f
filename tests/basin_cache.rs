//! The basin cache (`cli/src/cache.rs`): a second run of the same binary (or a copy of it)
//! reads the estimate, another build does not (even of the same size and time), and a cache
//! file that is a link, is not a plain estimate or holds numbers the estimate cannot produce,
//! or a cache folder that is a link, is neither read nor written through.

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
    // A copy of the binary is the same build (the key is a hash of its contents).
    let copy = dir.join("underactuated-copy");
    std::fs::copy(&exe, &copy).unwrap();
    assert_eq!(basin(&copy, &cache)["cached"], Value::Bool(true));
    // Two builds of the same size and modification time, differing in one byte (issue 31,
    // item 6: the key was the size and the time): the second estimates afresh.
    let bytes = std::fs::read(&exe).unwrap();
    let mut builds = Vec::new();
    for (k, last) in [0u8, 1].into_iter().enumerate() {
        let p = dir.join(format!("underactuated-build{k}"));
        let mut b = bytes.clone();
        b.push(last);
        std::fs::write(&p, &b).unwrap();
        let f = std::fs::File::options().write(true).open(&p).unwrap();
        f.set_modified(std::time::UNIX_EPOCH + std::time::Duration::from_secs(1_700_000_000))
            .unwrap();
        drop(f);
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            std::fs::set_permissions(&p, std::fs::Permissions::from_mode(0o755)).unwrap();
        }
        builds.push(p);
    }
    let m0 = std::fs::metadata(&builds[0]).unwrap();
    let m1 = std::fs::metadata(&builds[1]).unwrap();
    assert_eq!(
        (m0.len(), m0.modified().unwrap()),
        (m1.len(), m1.modified().unwrap())
    );
    let other = basin(&builds[0], &cache);
    assert_eq!(other["cached"], Value::Bool(false));
    assert_eq!(other["rho"], first["rho"]);
    assert_eq!(basin(&builds[1], &cache)["cached"], Value::Bool(false));
    assert_eq!(cache_files(&cache).len(), 3);
}

/// Issue 31, item 6: a cache file's numbers were trusted (`rho = 1e300` made the switch fire
/// at once, `1e-300` never, a forged horizon moved it); each is estimated afresh.
#[test]
fn a_cached_estimate_the_estimate_cannot_produce_is_not_read() {
    let dir = scratch("forged-numbers");
    let cache = dir.join("cache");
    let exe = PathBuf::from(env!("CARGO_BIN_EXE_underactuated"));
    let honest = basin(&exe, &cache);
    let [file] = cache_files(&cache).try_into().unwrap();
    let text = std::fs::read_to_string(&file).unwrap();
    let v: Value = serde_json::from_str(&text).unwrap();
    let forge = |field: &str, value: Value| {
        let mut w = v.clone();
        w[field] = value;
        std::fs::write(&file, w.to_string()).unwrap();
    };
    let cases = [
        ("rho", serde_json::json!(1e300)),
        ("rho", serde_json::json!(1e-300)),
        ("rho", serde_json::json!(-1.0)),
        (
            "horizon",
            serde_json::json!(v["horizon"].as_f64().unwrap() * 2.0),
        ),
        ("horizon", serde_json::json!(1e300)),
        ("rho_decrease", serde_json::json!(1e300)),
        ("samples", serde_json::json!(1u64 << 60)),
        ("limited_by", serde_json::json!("../x")),
    ];
    for (field, value) in cases {
        forge(field, value.clone());
        let b = basin(&exe, &cache);
        assert_eq!(b["cached"], Value::Bool(false), "{field} = {value}");
        assert_eq!(b["rho"], honest["rho"], "{field} = {value}");
    }
    // The honest file, written back by the last estimate, is read again.
    assert_eq!(basin(&exe, &cache)["cached"], Value::Bool(true));
}

/// Issue 31, item 6: a `basin-cache/` folder that is a symbolic link was read through; it is
/// neither read nor written.
#[cfg(unix)]
#[test]
fn a_linked_cache_folder_is_neither_read_nor_written() {
    let dir = scratch("linked-folder");
    let real = dir.join("real");
    let exe = PathBuf::from(env!("CARGO_BIN_EXE_underactuated"));
    // An honest estimate in the real folder, then its rho forged to a (valid-looking) half.
    let honest = basin(&exe, &real);
    let [file] = cache_files(&real).try_into().unwrap();
    let mut v: Value = serde_json::from_str(&std::fs::read_to_string(&file).unwrap()).unwrap();
    let half = honest["rho"].as_f64().unwrap() / 2.0;
    v["rho"] = serde_json::json!(half);
    std::fs::write(&file, v.to_string()).unwrap();
    assert_eq!(basin(&exe, &real)["rho"].as_f64(), Some(half));
    let link = dir.join("link");
    std::os::unix::fs::symlink(&real, &link).unwrap();
    let b = basin(&exe, &link);
    assert_eq!(b["cached"], Value::Bool(false));
    assert_eq!(b["rho"], honest["rho"]);
    // Nothing written through the link: the forged file is as it was, and alone.
    assert_eq!(cache_files(&real).len(), 1);
    let again: Value = serde_json::from_str(&std::fs::read_to_string(&file).unwrap()).unwrap();
    assert_eq!(again["rho"].as_f64(), Some(half));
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
