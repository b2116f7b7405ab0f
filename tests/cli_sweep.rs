//! The `sweep` and `merge` commands: files, figures, kill -9 and --resume, shards and merge.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_underactuated"))
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("cli-sweep-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

const ARGS: [&str; 7] = [
    "sweep",
    "rotary-pendulum",
    "--over",
    "theta=-2.6:-0.6:8 theta_dot=-1.5:1.5:5",
    "--t-end",
    "20",
    "--compare",
];

fn sweep(out: &Path, extra: &[&str]) {
    let o = bin()
        .args(ARGS)
        .args(["--out", out.to_str().unwrap()])
        .args(extra)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

fn read(d: &Path, f: &str) -> String {
    std::fs::read_to_string(d.join(f)).unwrap()
}

#[test]
fn cli_sweep_writes_its_files_and_survives_kill_and_resume() {
    let full = tmp("full");
    sweep(&full, &["--threads", "2"]);
    for f in [
        "runs.csv",
        "summary.json",
        "timing.csv",
        "sweep.json",
        "roa_level-set.png",
        "roa_fantoni-lozano.svg",
        "time_to_catch.png",
    ] {
        assert!(full.join(f).exists(), "{f} missing");
    }
    assert_eq!(read(&full, "runs.csv").lines().count(), 1 + 80);
    // Kill -9 midway (chunks of 4 runs, one thread), then resume.
    let cut = tmp("cut");
    let mut child = bin()
        .args(ARGS)
        .args([
            "--out",
            cut.to_str().unwrap(),
            "--threads",
            "1",
            "--chunk",
            "4",
        ])
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    loop {
        let n = std::fs::read_to_string(cut.join("runs.csv")).map_or(0, |t| t.lines().count());
        if n > 8 || t0.elapsed() > Duration::from_secs(60) {
            break;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    let partial = read(&cut, "runs.csv").lines().count();
    assert!(partial > 8 && partial < 81, "killed after {partial} lines");
    // Without --resume the directory is refused; with it the sweep completes.
    let o = bin()
        .args(ARGS)
        .args(["--out", cut.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(!o.status.success() && String::from_utf8_lossy(&o.stderr).contains("--resume"));
    sweep(&cut, &["--resume"]);
    for f in ["runs.csv", "summary.json"] {
        assert_eq!(read(&full, f), read(&cut, f), "{f}");
    }
    // Shards through the command line, merged.
    let shards: Vec<PathBuf> = (0..3).map(|k| tmp(&format!("shard{k}"))).collect();
    for (k, d) in shards.iter().enumerate() {
        sweep(d, &["--shard", &format!("{k}/3")]);
    }
    let merged = tmp("merged");
    let o = bin()
        .args(["merge", "--out", merged.to_str().unwrap()])
        .args(shards.iter().map(|p| p.to_str().unwrap()))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for f in ["runs.csv", "summary.json"] {
        assert_eq!(read(&full, f), read(&merged, f), "{f}");
    }
    for d in [full, cut, merged].iter().chain(&shards) {
        let _ = std::fs::remove_dir_all(d);
    }
}

#[test]
fn cli_sweep_bad_input_is_a_clear_error() {
    let err = |args: &[&str]| {
        let o = bin().args(args).output().unwrap();
        assert!(!o.status.success(), "{args:?}");
        String::from_utf8_lossy(&o.stderr).to_string()
    };
    let e = err(&[
        "sweep",
        "rotary-pendulum",
        "--over",
        "thta=0:1:2",
        "--out",
        "/tmp/x-never",
    ]);
    assert!(e.contains("unknown name `thta`"), "{e}");
    let e = err(&[
        "sweep",
        "rotary-pendulum",
        "--over",
        "theta=-2:-1:2",
        "--out",
        "/tmp/x-never",
        "--noise",
        "theta=0.01",
    ]);
    assert!(e.contains("--noise needs --rate"), "{e}");
    let e = err(&[
        "sweep",
        "rotary-pendulum",
        "--over",
        "theta=-2:-1:2",
        "--out",
        "/tmp/x-never",
        "--shard",
        "4/4",
    ]);
    assert!(e.contains("K/N"), "{e}");
}
