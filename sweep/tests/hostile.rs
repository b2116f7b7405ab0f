//! A sweep directory from outside is hostile (issue 17): no write through a link, no merge
//! into one of its own shards, edited rows found by their checksums, FIFOs refused at once.

use controller::*;
use dynamics_api::System;
use serde_json::json;
use std::os::unix::fs::symlink;
use std::path::{Path, PathBuf};
use std::sync::mpsc;
use std::time::Duration;
use sweep::spec::{self, Design};
use sweep::{Plan, RunOptions};
use systems::RotaryPendulum;

fn plan() -> Plan<1> {
    let s = RotaryPendulum::default();
    let d = s.defaults().unwrap();
    let ls = LevelSet::new(Gains::from_defaults(&d).unwrap(), d.energy_target).unwrap();
    let axes = spec::parse_axes(s.info(), "theta=-2.0:-1.2:3 theta_dot=-1:1:3", false).unwrap();
    Plan {
        starts: spec::points(&axes, Design::Grid, 1),
        axes,
        laws: vec![("level-set".into(), SwingLaw::LevelSet(ls))],
        x0: State::from(d.initial_state.unwrap()),
        cfg: Config::new(SwingLaw::LevelSet(ls), 2.0),
        rule: Some(SwitchRule::paper(d.upright_q2)),
        mismatch: vec![],
        noise: None,
        seed: 1,
    }
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("sweep-hostile-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn manifest(shard: (usize, usize)) -> serde_json::Value {
    json!({"runs": 9, "shard": [shard.0, shard.1]})
}

fn go(dir: &Path, shard: (usize, usize), resume: bool) -> Result<usize, sweep::Error> {
    let opts = RunOptions {
        threads: 1,
        shard,
        resume,
        chunk: 2,
        progress: &|_, _| {},
    };
    sweep::run(
        &plan(),
        &RotaryPendulum::default(),
        &manifest(shard),
        dir,
        &opts,
    )
}

/// Runs `f` on a thread and fails (rather than hanging) when it takes over 60 s.
fn bounded<T: Send + 'static>(f: impl FnOnce() -> T + Send + 'static) -> T {
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        let _ = tx.send(f());
    });
    rx.recv_timeout(Duration::from_secs(60))
        .expect("blocked: a FIFO was opened or read")
}

#[test]
fn resume_does_not_write_summary_through_a_link() {
    let root = tmp("link");
    let d = root.join("sweep");
    go(&d, (0, 1), false).unwrap();
    let victim = root.join("victim");
    std::fs::write(&victim, "precious").unwrap();
    std::fs::remove_file(d.join("summary.json")).unwrap();
    symlink(&victim, d.join("summary.json")).unwrap();
    let e = go(&d, (0, 1), true).unwrap_err().to_string();
    assert!(e.contains("symbolic link"), "{e}");
    assert_eq!(std::fs::read_to_string(&victim).unwrap(), "precious");
    let _ = std::fs::remove_dir_all(root);
}

#[test]
fn a_dangling_link_as_runs_csv_is_refused_and_not_created() {
    let root = tmp("dangling");
    let d = root.join("sweep");
    std::fs::create_dir(&d).unwrap();
    let target = root.join("created-through-link");
    symlink(&target, d.join("runs.csv")).unwrap();
    let e = go(&d, (0, 1), false).unwrap_err().to_string();
    assert!(e.contains("symbolic link"), "{e}");
    assert!(!target.exists());
    let _ = std::fs::remove_dir_all(root);
}

#[test]
fn resume_finds_an_edited_row_and_names_it() {
    let d = tmp("edited");
    go(&d, (0, 1), false).unwrap();
    let runs = std::fs::read_to_string(d.join("runs.csv")).unwrap();
    let mut lines: Vec<String> = runs.lines().map(str::to_string).collect();
    // Row 4 (line 6): its outcome changed.
    let before = lines[5].clone();
    lines[5] = if before.contains(",caught,") {
        before.replace(",caught,", ",not-caught,")
    } else {
        before.replacen(",", ",x", 2)
    };
    assert_ne!(lines[5], before);
    std::fs::write(d.join("runs.csv"), lines.join("\n") + "\n").unwrap();
    let e = go(&d, (0, 1), true).unwrap_err().to_string();
    assert!(e.contains("runs.csv:6: row 4 does not match"), "{e}");
    let _ = std::fs::remove_dir_all(d);
}

#[test]
fn merge_refuses_its_own_shard_as_out_and_an_edited_shard() {
    let root = tmp("merge");
    let shards: Vec<PathBuf> = (0..2).map(|k| root.join(format!("s{k}"))).collect();
    for (k, s) in shards.iter().enumerate() {
        go(s, (k, 2), false).unwrap();
    }
    let refs: Vec<&Path> = shards.iter().map(PathBuf::as_path).collect();
    let before = std::fs::read_to_string(shards[0].join("runs.csv")).unwrap();
    for out in [
        shards[0].clone(),
        shards[0].join("inside"),
        root.join("s1/./"),
    ] {
        let e = sweep::merge(&out, &refs).unwrap_err().to_string();
        assert!(e.contains("is the shard"), "{e}");
    }
    assert_eq!(
        std::fs::read_to_string(shards[0].join("runs.csv")).unwrap(),
        before
    );
    sweep::merge(&root.join("merged"), &refs).unwrap();
    // The merged directory carries checksums that resume accepts.
    assert_eq!(go(&root.join("merged"), (0, 1), true).unwrap(), 0);
    let edited = before.replacen("level-set", "level-sex", 1);
    std::fs::write(shards[0].join("runs.csv"), edited).unwrap();
    let e = sweep::merge(&root.join("merged2"), &refs)
        .unwrap_err()
        .to_string();
    assert!(e.contains("runs.csv:2: row 0 does not match"), "{e}");
    let _ = std::fs::remove_dir_all(root);
}

#[test]
fn a_fifo_as_runs_csv_fails_at_once() {
    let d = tmp("fifo");
    go(&d, (0, 1), false).unwrap();
    std::fs::remove_file(d.join("runs.csv")).unwrap();
    let c = std::ffi::CString::new(d.join("runs.csv").to_str().unwrap()).unwrap();
    assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o600) }, 0);
    let dd = d.clone();
    let e = bounded(move || go(&dd, (0, 1), true).map_err(|e| e.to_string()));
    let e = e.unwrap_err();
    assert!(e.contains("FIFO"), "{e}");
    let _ = std::fs::remove_dir_all(d);
}
