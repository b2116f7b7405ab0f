//! Files and names from outside (issue 17), through the command line: no write through a
//! link, merge not into its own shard, edited sweep rows found, negative durations read as
//! numbers and range-checked, sizes capped before any work, hostile stems and non-XML files.
//!
//! Every child runs under a timeout that kills it; no test asserts how long anything takes.

mod timed;
use timed::*;

use std::os::unix::fs::symlink;

/// A small, quick sweep of the rotary pendulum into `out`.
fn sweep_args<'a>(out: &'a str, extra: &[&'a str]) -> Vec<&'a str> {
    let mut v = vec![
        "sweep",
        "rotary-pendulum",
        "--over",
        "theta=-2.0:-1.6:2",
        "--t-end",
        "2",
        "--threads",
        "1",
        "--out",
        out,
    ];
    v.extend(extra);
    v
}

#[test]
fn sweep_resume_does_not_overwrite_through_a_summary_link() {
    let root = tmp("sweep-link");
    std::fs::create_dir_all(&root).unwrap();
    let out = root.join("s");
    let o = out.to_str().unwrap();
    let r = run(&sweep_args(o, &[]));
    assert!(r.ok, "{}", r.stderr);
    let victim = root.join("victim");
    std::fs::write(&victim, "precious").unwrap();
    std::fs::remove_file(out.join("summary.json")).unwrap();
    symlink(&victim, out.join("summary.json")).unwrap();
    fails_with(&sweep_args(o, &["--resume"]), &["symbolic link"]);
    assert_eq!(std::fs::read_to_string(&victim).unwrap(), "precious");
}

#[test]
fn merge_into_one_of_its_shards_is_refused() {
    let root = tmp("merge-self");
    std::fs::create_dir_all(&root).unwrap();
    let s0 = root.join("s0");
    let s1 = root.join("s1");
    for (k, s) in [&s0, &s1].iter().enumerate() {
        let shard = format!("{k}/2");
        let r = run(&sweep_args(s.to_str().unwrap(), &["--shard", &shard]));
        assert!(r.ok, "{}", r.stderr);
    }
    let before = std::fs::read_to_string(s0.join("runs.csv")).unwrap();
    fails_with(
        &[
            "merge",
            "--out",
            s0.to_str().unwrap(),
            s0.to_str().unwrap(),
            s1.to_str().unwrap(),
        ],
        &["is the shard"],
    );
    assert_eq!(
        std::fs::read_to_string(s0.join("runs.csv")).unwrap(),
        before
    );
}

#[test]
fn resume_refuses_an_edited_outcome() {
    let root = tmp("edited");
    std::fs::create_dir_all(&root).unwrap();
    let out = root.join("s");
    let o = out.to_str().unwrap();
    assert!(run(&sweep_args(o, &[])).ok);
    let runs = std::fs::read_to_string(out.join("runs.csv")).unwrap();
    let mut lines: Vec<String> = runs.lines().map(str::to_string).collect();
    let f: Vec<&str> = lines[1].split(',').collect();
    let outcome = if f[3] == "caught" { "zeno" } else { "caught" };
    let mut g: Vec<String> = f.iter().map(|s| s.to_string()).collect();
    g[3] = outcome.into();
    lines[1] = g.join(",");
    std::fs::write(out.join("runs.csv"), lines.join("\n") + "\n").unwrap();
    fails_with(
        &sweep_args(o, &["--resume"]),
        &["runs.csv:2: row 0 does not match"],
    );
}

#[test]
fn simulate_outputs_refuse_links() {
    let root = tmp("sim-links");
    let out = root.join("out");
    std::fs::create_dir_all(&out).unwrap();
    let victim = root.join("victim");
    std::fs::write(&victim, "precious").unwrap();
    symlink(&victim, out.join("summary.json")).unwrap();
    let base = ["simulate", "rotary-pendulum", "--t-end", "1"];
    let mut a = base.to_vec();
    a.extend(["--out", out.to_str().unwrap()]);
    fails_with(&a, &["symbolic link"]);
    let html = root.join("r.html");
    symlink(&victim, &html).unwrap();
    let mut a = base.to_vec();
    a.extend(["--html", html.to_str().unwrap()]);
    fails_with(&a, &["symbolic link"]);
    let gif = root.join("r.gif");
    symlink(&victim, &gif).unwrap();
    let mut a = base.to_vec();
    a.extend(["--gif", gif.to_str().unwrap()]);
    fails_with(&a, &["symbolic link"]);
    // A linked output folder is refused too.
    let real = root.join("real");
    std::fs::create_dir_all(&real).unwrap();
    symlink(&real, root.join("linked")).unwrap();
    let mut a = base.to_vec();
    let linked = root.join("linked");
    a.extend(["--out", linked.to_str().unwrap()]);
    fails_with(&a, &["symbolic link"]);
    assert_eq!(std::fs::read_dir(&real).unwrap().count(), 0);
    assert_eq!(std::fs::read_to_string(&victim).unwrap(), "precious");
}

#[test]
fn negative_durations_read_as_numbers_and_get_the_range_error() {
    fails_with(
        &["simulate", "rotary-pendulum", "--hold", "-1"],
        &["--hold", "out of range"],
    );
    let root = tmp("delay");
    let o = root.join("s");
    let o = o.to_str().unwrap();
    for (opt, v) in [
        ("--brake-delay", "-1"),
        ("--brake-delay", "-1e300"),
        ("--brake-delay", "inf"),
    ] {
        fails_with(&sweep_args(o, &[opt, v]), &[opt, "out of range"]);
    }
    fails_with(
        &sweep_args(o, &["--brake", "high-gain", "--brake-time", "-0.01"]),
        &["--brake-time", "out of range"],
    );
    fails_with(
        &["simulate", "rotary-pendulum", "--switch-angle", "-0.1"],
        &["--switch-angle", "out of range"],
    );
}

#[test]
fn sweep_and_tune_sizes_are_capped_before_any_work() {
    let root = tmp("caps");
    let o = root.join("s");
    let o = o.to_str().unwrap();
    fails_with(
        &sweep_args(o, &["--samples", "1000000000000"]),
        &["--samples", "out of range"],
    );
    let mut a = sweep_args(o, &[]);
    a[3] = "theta=-2:2:50000 theta_dot=-1:1:50000";
    fails_with(&a, &["--over", "grid has 50000 x 50000 points"]);
    let mut a = sweep_args(o, &[]);
    a[7] = "100000";
    fails_with(&a, &["--threads", "out of range"]);
    fails_with(
        &["tune", "rotary-pendulum", "--spread", "1e308"],
        &["--spread", "out of range"],
    );
    fails_with(
        &["tune", "rotary-pendulum", "--starts", "10000"],
        &["--starts", "out of range"],
    );
    assert!(!root.join("s").join("runs.csv").exists());
}

#[test]
fn generate_refuses_a_stem_that_would_inject_code() {
    let root = tmp("stem");
    std::fs::create_dir_all(&root).unwrap();
    let f = root.join("x\nfn injected() {}\n.toml");
    std::fs::copy("systems/descriptions/rotary-pendulum.toml", &f).unwrap();
    let e = fails_with(&["generate", f.to_str().unwrap()], &["Rust identifier"]);
    assert!(!e.contains("\nfn injected"), "{e}");
}

#[test]
fn import_of_a_file_that_is_not_xml_does_not_echo_it() {
    let root = tmp("import-echo");
    std::fs::create_dir_all(&root).unwrap();
    let f = root.join("env.urdf");
    std::fs::write(&f, "AWS_SECRET=hunter2\nHOME=/root\n").unwrap();
    let e = fails_with(
        &[
            "import",
            f.to_str().unwrap(),
            "--passive",
            "a",
            "--active",
            "b",
        ],
        &["not an XML file"],
    );
    assert!(!e.contains("hunter2"), "{e}");
    fails_with(
        &["import", "/dev/zero", "--passive", "a", "--active", "b"],
        &["not a regular file"],
    );
}
