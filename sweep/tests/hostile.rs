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

/// Rewrites `runs.sums` of `dir` to match its `runs.csv` as it is (one chunk), as anyone who
/// edits a sweep folder can.
fn resum(dir: &Path) {
    let runs = std::fs::read_to_string(dir.join("runs.csv")).unwrap();
    let rows: Vec<&str> = runs.lines().skip(1).collect();
    let mut l = rows.len().to_string();
    for r in &rows {
        l.push_str(&format!(" {:08x}", crc32fast::hash(r.as_bytes())));
    }
    std::fs::write(dir.join("runs.sums"), l + "\n").unwrap();
}

fn shards(root: &Path, n: usize) -> Vec<PathBuf> {
    let v: Vec<PathBuf> = (0..n).map(|k| root.join(format!("s{k}"))).collect();
    for (k, s) in v.iter().enumerate() {
        go(s, (k, n), false).unwrap();
    }
    v
}

fn merge(out: &Path, dirs: &[PathBuf]) -> Result<(), String> {
    let refs: Vec<&Path> = dirs.iter().map(PathBuf::as_path).collect();
    sweep::merge(out, &refs).map_err(|e| e.to_string())
}

/// Issue 31, item 1: the `law` column named figure files (`roa_{law}.png`), so a row saying
/// `../../x/victim` wrote outside `--out`. Merge and resume refuse a law no sweep writes.
#[test]
fn a_law_that_is_a_path_is_refused_by_merge_and_resume() {
    let root = tmp("law-path");
    let s = shards(&root, 2);
    let forged = std::fs::read_to_string(s[0].join("runs.csv"))
        .unwrap()
        .replace(",level-set,", ",../../../x/victim,");
    std::fs::write(s[0].join("runs.csv"), forged).unwrap();
    resum(&s[0]);
    let e = merge(&root.join("merged"), &s).unwrap_err();
    assert!(
        e.contains("the law `../../../x/victim` is not one of"),
        "{e}"
    );
    assert!(!root.join("merged").exists());

    let d = root.join("one");
    go(&d, (0, 1), false).unwrap();
    let forged = std::fs::read_to_string(d.join("runs.csv"))
        .unwrap()
        .replace(",level-set,", ",../victim,");
    std::fs::write(d.join("runs.csv"), forged).unwrap();
    resum(&d);
    let e = go(&d, (0, 1), true).unwrap_err().to_string();
    assert!(e.contains("names the law `../victim`"), "{e}");
    let _ = std::fs::remove_dir_all(root);
}

/// Issue 31, item 2: merge trusted `sweep.json`'s numbers (`[0,0]` divided by zero, 10^12
/// runs spun, axes whose product wrapped indexed out of bounds). Each is an error, at once.
#[test]
fn merge_checks_the_numbers_of_sweep_json() {
    let root = tmp("numbers");
    let s = shards(&root, 1);
    let m = s[0].join("sweep.json");
    let cases = [
        (json!({"runs": 9, "shard": [0, 0]}), "\"shard\" [0, 0]"),
        (json!({"runs": 9, "shard": [3, 2]}), "\"shard\" [3, 2]"),
        (json!({"runs": 9, "shard": "0/1"}), "not [K, N]"),
        (
            json!({"runs": 1_000_000_000_000u64, "shard": [0, 1]}),
            "\"runs\"",
        ),
        (json!({"runs": -1, "shard": [0, 1]}), "\"runs\""),
        (
            json!({"runs": 9, "shard": [0, 1], "design": "grid",
                   "axes": [["theta", 4_294_967_296u64], ["theta_dot", 4_294_967_296u64]]}),
            "product",
        ),
        (
            json!({"runs": 9, "shard": [0, 1], "design": "grid", "axes": [["theta", 0]]}),
            "product",
        ),
    ];
    for (v, want) in cases {
        std::fs::write(&m, v.to_string()).unwrap();
        let t0 = std::time::Instant::now();
        let e = bounded({
            let (out, s) = (root.join("merged"), s.clone());
            move || merge(&out, &s)
        })
        .unwrap_err();
        assert!(e.contains(want), "{v}: {e}");
        assert!(t0.elapsed() < Duration::from_secs(5), "{v}: slow");
    }
    let _ = std::fs::remove_dir_all(root);
}

/// Issue 31, item 3: merge cut a shard's torn last row in place; it reads its inputs only.
#[test]
fn merge_does_not_change_a_shard_without_its_final_newline() {
    let root = tmp("merge-ro");
    let s = shards(&root, 2);
    let p = s[0].join("runs.csv");
    let mut text = std::fs::read_to_string(&p).unwrap();
    text.pop();
    std::fs::write(&p, &text).unwrap();
    let e = merge(&root.join("merged"), &s).unwrap_err();
    assert!(e.contains("torn row"), "{e}");
    assert!(e.contains("--resume"), "{e}");
    assert_eq!(std::fs::read_to_string(&p).unwrap(), text);
    let _ = std::fs::remove_dir_all(root);
}

/// Issue 31, item 3: resume cut and appended in place, so a hard-linked snapshot (`cp -al`)
/// changed too; it writes new files renamed into place.
#[test]
fn resume_leaves_a_hard_linked_snapshot_as_it_was() {
    let root = tmp("resume-link");
    let d = root.join("sweep");
    go(&d, (0, 1), false).unwrap();
    // An interrupted sweep: its last row torn.
    let p = d.join("runs.csv");
    let full = std::fs::read_to_string(&p).unwrap();
    let torn = &full[..full.len() - 10];
    std::fs::remove_file(&p).unwrap();
    std::fs::write(&p, torn).unwrap();
    // The kill came before the torn chunk's checksums (the last chunk, one row).
    let sp = d.join("runs.sums");
    let sums = std::fs::read_to_string(&sp).unwrap();
    let kept: Vec<&str> = sums.lines().collect();
    std::fs::remove_file(&sp).unwrap();
    std::fs::write(&sp, kept[..kept.len() - 1].join("\n") + "\n").unwrap();
    let snap = root.join("snap");
    std::fs::create_dir(&snap).unwrap();
    let names = ["runs.csv", "runs.sums", "timing.csv"];
    let before: Vec<String> = names
        .iter()
        .map(|f| std::fs::read_to_string(d.join(f)).unwrap())
        .collect();
    for f in names {
        std::fs::hard_link(d.join(f), snap.join(f)).unwrap();
    }
    go(&d, (0, 1), true).unwrap();
    assert_eq!(std::fs::read_to_string(&p).unwrap(), full);
    for (f, b) in names.iter().zip(&before) {
        assert_eq!(&std::fs::read_to_string(snap.join(f)).unwrap(), b, "{f}");
    }
    let _ = std::fs::remove_dir_all(root);
}

/// Issue 31, item 4: a shard folder holding another shard's files (`cp s1/runs.* s2/`) was
/// merged with indices duplicated; every row's index is checked against its shard.
#[test]
fn merge_refuses_a_shard_holding_another_shards_files() {
    let root = tmp("other-shard");
    let s = shards(&root, 3);
    for f in ["runs.csv", "runs.sums", "timing.csv"] {
        std::fs::copy(s[1].join(f), s[2].join(f)).unwrap();
    }
    let e = merge(&root.join("merged"), &s).unwrap_err();
    assert!(e.contains("where shard 2/3 has run 2"), "{e}");
    assert!(!root.join("merged").join("runs.csv").exists());
    let _ = std::fs::remove_dir_all(root);
}

/// Issue 31, item 5: after `rm runs.csv`, a fresh sweep appended to the leftover `runs.sums`
/// and `timing.csv` and the folder could not be resumed; it starts its files fresh.
#[test]
fn a_fresh_sweep_starts_its_files_fresh() {
    let root = tmp("fresh");
    let d = root.join("sweep");
    go(&d, (0, 1), false).unwrap();
    let want: Vec<String> = ["runs.csv", "runs.sums", "timing.csv"]
        .iter()
        .map(|f| std::fs::read_to_string(d.join(f)).unwrap())
        .collect();
    std::fs::remove_file(d.join("runs.csv")).unwrap();
    go(&d, (0, 1), false).unwrap();
    assert_eq!(
        std::fs::read_to_string(d.join("runs.csv")).unwrap(),
        want[0]
    );
    assert_eq!(
        std::fs::read_to_string(d.join("runs.sums")).unwrap(),
        want[1]
    );
    let timing = std::fs::read_to_string(d.join("timing.csv")).unwrap();
    assert_eq!(timing.lines().count(), want[2].lines().count());
    assert_eq!(go(&d, (0, 1), true).unwrap(), 0);
    merge(&root.join("merged"), &[d]).unwrap();
    let _ = std::fs::remove_dir_all(root);
}

/// Issue 31, item 2: axis sizes from `sweep.json` whose product wraps past 2^64 no longer
/// index out of bounds: no heat map is drawn.
#[test]
fn heat_maps_of_axes_whose_product_wraps_are_empty() {
    let t = sweep::store::Table {
        header: ["index", "law", "theta", "theta_dot", "outcome", "t_switch"]
            .map(String::from)
            .to_vec(),
        rows: vec![["0", "level-set", "0", "0", "caught", "1"]
            .map(String::from)
            .to_vec()],
    };
    let big = 1usize << 32;
    let axes = [("theta".to_string(), big), ("theta_dot".to_string(), big)];
    assert!(sweep::maps::heat_maps(&t, &axes).is_empty());
    let axes = [("theta".to_string(), 0), ("theta_dot".to_string(), 1)];
    assert!(sweep::maps::heat_maps(&t, &axes).is_empty());
    let axes = [("theta".to_string(), 1), ("theta_dot".to_string(), 1)];
    assert_eq!(sweep::maps::heat_maps(&t, &axes).len(), 1);
}
