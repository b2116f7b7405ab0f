//! `simulate --rig ... --rig-log` and `replay`: a simulated log replays bit for bit, a tampered
//! one shows its difference at the tampered sample, bad logs are refused with their place.

mod common;

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Command;

const RIG: &str = "rate=1000 encoder=2048 delay=1";

/// The options of the run, as simulate and replay take them.
fn options() -> Vec<&'static str> {
    vec!["--from-rest", "--rig", RIG, "--t-end", "20"]
}

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("ua-replay-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Simulates the rotary pendulum from rest with the rig's log in `d/log.csv`.
fn simulate(d: &Path) -> (Value, PathBuf) {
    let log = d.join("log.csv");
    let mut args = vec!["simulate", "rotary-pendulum"];
    args.extend(options());
    args.extend(["--json", "--rig-log", log.to_str().unwrap()]);
    (common::run_json(&args), log)
}

fn replay(log: &Path, extra: &[&str]) -> Value {
    let mut args = vec!["replay", "rotary-pendulum", log.to_str().unwrap()];
    args.extend(options());
    args.push("--json");
    args.extend(extra);
    common::run_json(&args)
}

fn replay_err(log: &Path) -> String {
    let mut args = vec!["replay", "rotary-pendulum", log.to_str().unwrap()];
    args.extend(options());
    common::run_err(&args)
}

/// The rows of a log: (line number, fields).
fn rows(text: &str) -> (Vec<String>, usize) {
    let lines: Vec<String> = text.lines().map(str::to_string).collect();
    let header = lines.iter().position(|l| !l.starts_with('#')).unwrap();
    (lines, header)
}

#[test]
fn a_simulated_log_replays_bit_for_bit_and_a_tampered_one_differs_where_it_was_tampered() {
    let d = dir("exact");
    let (run, log) = simulate(&d);
    assert!(run["t_caught"].as_f64().is_some(), "{run}");
    let text = std::fs::read_to_string(&log).unwrap();
    assert!(text.starts_with("# underactuated rig log 1\n# system: rotary-pendulum\n"));
    let (lines, header) = rows(&text);
    assert_eq!(lines[header], "t,q1_1,q2,u_1,mode,brake");
    let n_rows = lines.len() - header - 1;
    // One row per sample of the 1 kHz controller, from 0 to the last before the run's end.
    let t_final = run["t_final"].as_f64().unwrap();
    assert_eq!(n_rows as f64, (t_final * 1000.0).round(), "{t_final}");

    let r = replay(&log, &[]);
    assert_eq!(r["matches"], true, "{r}");
    assert_eq!(r["rows"].as_u64(), Some(n_rows as u64));
    assert_eq!(r["first_difference"], Value::Null);
    assert_eq!(r["largest_difference"], Value::Null);
    let logged = &r["mode_changes"]["logged"];
    assert_eq!(logged, &r["mode_changes"]["replayed"]);
    // From rest: the excitation, the swing (with brakings), the catch.
    let changes = logged["changes"].as_array().unwrap();
    assert_eq!(changes[0]["from"], "excite", "{logged}");
    assert_eq!(changes.last().unwrap()["to"], "caught", "{logged}");
    assert!(
        lines[header + 1..].iter().any(|l| l.ends_with(",1")),
        "no braking logged"
    );

    // A torque changed by one unit in the last place at sample 4000: that sample alone.
    let k = 4000;
    let mut f: Vec<String> = lines[header + 1 + k].split(',').map(String::from).collect();
    let u: f64 = f[3].parse().unwrap();
    f[3] = format!("{:?}", f64::from_bits(u.to_bits() + 1));
    let mut tampered = lines.clone();
    tampered[header + 1 + k] = f.join(",");
    let bad = d.join("torque.csv");
    std::fs::write(&bad, tampered.join("\n") + "\n").unwrap();
    let r = replay(&bad, &[]);
    assert_eq!(r["matches"], false);
    assert_eq!(r["differing_samples"], 1, "{r}");
    let first = &r["first_difference"];
    assert_eq!(first["sample"], k);
    assert_eq!(first["line"], header + 2 + k);
    assert_eq!(first["column"], "u_1");
    assert_eq!(first["replayed"].as_f64(), Some(u));
    assert_eq!(r["largest_difference"]["sample"], k);
    // Within a tolerance it matches.
    let r = replay(&bad, &["--tolerance", "1e-9"]);
    assert_eq!(r["matches"], true, "{r}");

    // A reading moved by one encoder count at sample 6000: the commands differ from there.
    let k = 6000;
    let mut f: Vec<String> = lines[header + 1 + k].split(',').map(String::from).collect();
    let q2: f64 = f[2].parse().unwrap();
    f[2] = format!("{:?}", q2 + 2.0 * std::f64::consts::PI / 2048.0);
    let mut tampered = lines.clone();
    tampered[header + 1 + k] = f.join(",");
    let bad = d.join("reading.csv");
    std::fs::write(&bad, tampered.join("\n") + "\n").unwrap();
    let r = replay(&bad, &[]);
    assert_eq!(r["first_difference"]["sample"], k, "{r}");
    assert!(r["differing_samples"].as_u64().unwrap() > 1, "{r}");
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn replay_draws_both_and_refuses_bad_logs_with_their_place() {
    let d = dir("bad");
    let (_, log) = simulate(&d);
    let html = d.join("replay.html");
    let r = replay(&log, &["--html", html.to_str().unwrap()]);
    assert_eq!(r["matches"], true);
    let page = std::fs::read_to_string(&html).unwrap();
    assert!(page.contains("<svg") && page.contains("torque u_1") && page.contains("replayed"));

    let text = std::fs::read_to_string(&log).unwrap();
    let (lines, header) = rows(&text);
    let write = |name: &str, lines: &[String]| {
        let p = d.join(name);
        std::fs::write(&p, lines.join("\n") + "\n").unwrap();
        p
    };
    let h = header + 1;
    // A missing column.
    let mut l = lines.clone();
    l[header] = l[header].replace(",u_1", ",u_x");
    let e = replay_err(&write("column.csv", &l));
    assert!(
        e.contains(&format!("column.csv:{h}:")) && e.contains("unknown column `u_x`"),
        "{e}"
    );
    // Time going back at sample 100.
    let mut l = lines.clone();
    let (a, b) = (l[header + 100].clone(), l[header + 101].clone());
    (l[header + 100], l[header + 101]) = (b, a);
    let e = replay_err(&write("time.csv", &l));
    assert!(
        e.contains(&format!("time.csv:{}:1: column `t`", h + 101)),
        "{e}"
    );
    // NaN in an angle.
    let mut l = lines.clone();
    let mut f: Vec<&str> = l[header + 7].split(',').collect();
    f[2] = "NaN";
    l[header + 7] = f.join(",");
    let e = replay_err(&write("nan.csv", &l));
    assert!(
        e.contains(&format!("nan.csv:{}:", h + 7)) && e.contains("`NaN` is not a finite number"),
        "{e}"
    );
    // A link to the log.
    #[cfg(unix)]
    {
        let link = d.join("link.csv");
        std::os::unix::fs::symlink(&log, &link).unwrap();
        let e = replay_err(&link);
        assert!(e.contains("is a symbolic link"), "{e}");
        // The page is not written through a link either.
        let out = d.join("out-link.html");
        std::os::unix::fs::symlink(d.join("elsewhere.html"), &out).unwrap();
        let mut args = vec!["replay", "rotary-pendulum", log.to_str().unwrap()];
        args.extend(options());
        args.extend(["--html", out.to_str().unwrap()]);
        let e = common::run_err(&args);
        assert!(e.contains("symbolic link"), "{e}");
        assert!(!d.join("elsewhere.html").exists());
    }
    // --html over the log itself.
    let mut args = vec!["replay", "rotary-pendulum", log.to_str().unwrap()];
    args.extend(options());
    args.extend(["--html", log.to_str().unwrap()]);
    let e = common::run_err(&args);
    assert!(e.contains("is the log itself"), "{e}");
    // Replay without the rig, and a rig log without a sampled controller.
    let e = common::run_err(&["replay", "rotary-pendulum", log.to_str().unwrap()]);
    assert!(e.contains("pass the --rig"), "{e}");
    let e = common::run_err(&[
        "simulate",
        "rotary-pendulum",
        "--rig-log",
        d.join("x.csv").to_str().unwrap(),
    ]);
    assert!(e.contains("--rig-log needs a sampled controller"), "{e}");
    let _ = std::fs::remove_dir_all(&d);
}

/// `--require-match` fails on a difference, after the report.
#[test]
fn require_match_fails_on_a_difference() {
    let d = dir("require");
    let (_, log) = simulate(&d);
    let text = std::fs::read_to_string(&log).unwrap();
    let (mut lines, header) = rows(&text);
    let k = header + 1 + 50;
    let mut f: Vec<String> = lines[k].split(',').map(String::from).collect();
    f[4] = "caught".into();
    lines[k] = f.join(",");
    let bad = d.join("mode.csv");
    std::fs::write(&bad, lines.join("\n") + "\n").unwrap();
    let mut args = vec!["replay", "rotary-pendulum", bad.to_str().unwrap()];
    args.extend(options());
    args.push("--require-match");
    let out = Command::new(env!("CARGO_BIN_EXE_underactuated"))
        .args(&args)
        .output()
        .unwrap();
    assert!(!out.status.success());
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.contains("the first at sample 50") && stdout.contains("mode logged"),
        "{stdout}"
    );
    assert!(String::from_utf8_lossy(&out.stderr).contains("--require-match"));
    let _ = std::fs::remove_dir_all(&d);
}
