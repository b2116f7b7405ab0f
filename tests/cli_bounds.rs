//! Run-time bounds and messages of the command line (issue 10): options out of range fail up
//! front with the range, a run that would never end stops at its work cap naming the time and
//! the state, and bad output paths fail before the run, naming the path.
//!
//! Every child runs under a generous timeout that kills it (a hang fails the test instead of
//! stalling it); no test asserts how long anything takes.

mod timed;
use timed::*;

const CHAIN8_GAINS: &str = "kp=70,70,70,70,70,70,70 kd=2.8,2.8,2.8,2.8,2.8,2.8,2.8 \
                            kc=1.2,1.2,1.2,1.2,1.2,1.2,1.2 ke=2.2";
const CHAIN8_X0: &str = "0.1,0.1,0.1,0.1,0.1,0.1,0.1,-1.4,0,0,0,0,0,0,0,0";

#[test]
fn controller_rates_out_of_range_fail_up_front_with_the_range() {
    for (sys, rate) in [
        ("tiptoebot", "0.5"),
        ("tiptoebot", "1e-9"),
        ("tiptoebot", "1e9"),
        ("rotary-pendulum", "0.5"),
    ] {
        fails_with(
            &["simulate", sys, "--rate", rate],
            &["--rate", "out of range", "[1.0, 100000.0]"],
        );
    }
    // The ends of the range are accepted (a short run at each).
    for rate in ["1", "100000"] {
        let o = run(&[
            "simulate",
            "rotary-pendulum",
            "--rate",
            rate,
            "--t-end",
            "0.05",
            "--json",
        ]);
        assert!(o.ok, "--rate {rate}: {}", o.stderr);
    }
}

#[test]
fn gains_out_of_range_or_given_twice_are_rejected() {
    fails_with(
        &["simulate", "tiptoebot", "--gains", "ke=1e-320"],
        &[
            "--gains ke",
            "1e-320",
            "out of range",
            "[1e-9, 1000000000.0]",
        ],
    );
    fails_with(
        &["simulate", "tiptoebot", "--gains", "kp=70,1e12"],
        &["--gains kp", "out of range"],
    );
    fails_with(
        &[
            "simulate",
            "tiptoebot",
            "--gains",
            "kp=70,70 kd=1,1 KP=60,60",
        ],
        &["--gains", "`KP` is given twice"],
    );
    fails_with(
        &["simulate", "rotary-pendulum", "--gains", "ke=1 ke=2"],
        &["`ke` is given twice"],
    );
}

#[test]
fn other_options_out_of_range_fail_up_front() {
    for (opt, v, range) in [
        ("--t-end", "1e300", "[1e-6, 1000000.0]"),
        ("--t-end", "0", "[1e-6, 1000000.0]"),
        ("--hold", "-1", "[0.0, 1000000.0]"),
        ("--torque-limit", "1e-320", "[1e-9, 1000000000.0]"),
        ("--mu", "0", "[1e-9, 1000000000.0]"),
    ] {
        fails_with(
            &["simulate", "rotary-pendulum", &format!("{opt}={v}")],
            &[opt, "out of range", range],
        );
    }
    fails_with(
        &["simulate", "rotary-pendulum", "--max-steps", "0"],
        &["--max-steps 0", "out of range"],
    );
    // Issue 31, item 8: 100,000 basin samples were accepted (minutes of estimate).
    fails_with(
        &["simulate", "rotary-pendulum", "--basin-samples", "100000"],
        &["--basin-samples 100000", "out of range", "[1, 10000]"],
    );
}

#[test]
fn a_run_past_its_work_cap_stops_naming_the_time_and_the_state() {
    // A 1 Hz controller cannot hold the pendulum: it spins faster and faster, the steps get
    // short, and the run would go on for its whole horizon.
    let e = fails_with(
        &[
            "simulate",
            "rotary-pendulum",
            "--rate",
            "1",
            "--t-end",
            "20000",
            "--max-steps",
            "30000",
        ],
        &[
            "integrator exceeded 30000 steps (the run's work cap) at t = ",
            ", state [",
        ],
    );
    let t: f64 = e
        .split("at t = ")
        .nth(1)
        .and_then(|r| r.split(',').next())
        .and_then(|v| v.trim().parse().ok())
        .unwrap_or_else(|| panic!("no time in {e}"));
    // 30000 steps of at most h_max = 0.01 s reach no further than 300 s.
    assert!(t > 0.0 && t <= 300.0, "{e}");
}

#[test]
fn compare_from_a_huge_arm_speed_ends_at_the_work_cap_of_the_baseline() {
    // The level-set law brakes the arm at once; the Fantoni-Lozano law has no brake, and
    // integrating a 1e6 rad/s arm takes steps of microseconds.
    let o = run(&["simulate", "rotary-pendulum", "--x0", "0,0,1e6,0", "--json"]);
    assert!(o.ok, "{}", o.stderr);
    fails_with(
        &["compare", "rotary-pendulum", "--x0", "0,0,1e6,0"],
        &[
            "FantoniLozano",
            "integrator exceeded 1000000 steps",
            "state [",
        ],
    );
}

fn refs(v: &[String]) -> Vec<&str> {
    v.iter().map(String::as_str).collect()
}

#[test]
fn chain8_with_explicit_gains_is_bounded_in_every_command() {
    let base = [
        "--gains",
        CHAIN8_GAINS,
        "--x0",
        CHAIN8_X0,
        "--upright",
        "0,0,0,0,0,0,0,1.5707963267948966",
    ];
    let with = |cmd: &str, more: &[&'static str]| -> Vec<String> {
        let mut v = vec![cmd.to_string(), "chain-8".to_string()];
        v.extend(base.iter().map(|s| s.to_string()));
        v.extend(more.iter().map(|s| s.to_string()));
        v
    };
    // This start never reaches the upright (the chain hangs with q2 about -3 rad from it), so
    // the run goes to its work cap.
    for cmd in ["simulate", "compare"] {
        let a = with(cmd, &["--max-steps", "20000"]);
        fails_with(&refs(&a), &["integrator exceeded 20000 steps", "state ["]);
    }
    // check-gains reports the failed trajectory and still checks the conditions.
    let a = with("check-gains", &["--max-steps", "20000"]);
    let o = run(&refs(&a));
    assert!(o.ok, "{}", o.stderr);
    assert!(
        o.stdout
            .contains("not checked, the simulation failed: integrator exceeded 20000 steps"),
        "{}",
        o.stdout
    );
    assert!(o.stdout.contains("grid: 4 points per axis"), "{}", o.stdout);
}

#[test]
fn check_gains_grid_out_of_range_fails_with_the_range() {
    for g in ["0", "1", "100000"] {
        fails_with(
            &["check-gains", "rotary-pendulum", "--grid", g],
            &["--grid", "out of range", "[2, 447]", "2 coordinates"],
        );
    }
    fails_with(
        &["check-gains", "tiptoebot", "--grid", "100"],
        &["[2, 58]", "3 coordinates"],
    );
    let o = run(&[
        "check-gains",
        "rotary-pendulum",
        "--grid",
        "447",
        "--t-end",
        "1",
    ]);
    assert!(o.ok, "{}", o.stderr);
    assert!(
        o.stdout.contains("grid: 447 points per axis"),
        "{}",
        o.stdout
    );
}

#[test]
fn bad_out_paths_fail_before_the_run_naming_the_path() {
    let file = tmp("a-file");
    std::fs::write(&file, "x").unwrap();
    let f = file.to_str().unwrap();
    for cmd in ["simulate", "compare"] {
        // A run of 20000 s would take long: the error comes first.
        let e = fails_with(
            &[cmd, "rotary-pendulum", "--out", f, "--t-end", "20000"],
            &["--out", f, "not a folder"],
        );
        assert!(!e.contains("steps"), "{e}");
        fails_with(
            &[
                cmd,
                "rotary-pendulum",
                "--out",
                "/proc/x",
                "--t-end",
                "20000",
            ],
            &["--out /proc/x", "No such file or directory"],
        );
    }
    let dir = tmp("a-dir");
    std::fs::create_dir_all(&dir).unwrap();
    fails_with(
        &[
            "simulate",
            "rotary-pendulum",
            "--html",
            dir.to_str().unwrap(),
        ],
        &["--html", "is a directory"],
    );
    let _ = std::fs::remove_file(&file);
    let _ = std::fs::remove_dir_all(&dir);
}
