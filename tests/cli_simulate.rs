//! The command line: summaries as JSON, the default run's files, and clear errors.

use serde_json::Value;
use std::process::Command;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_underactuated"))
}

fn run_ok(args: &[&str]) -> String {
    let out = bin().args(args).output().unwrap();
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

fn run_err(args: &[&str]) -> String {
    let out = bin().args(args).output().unwrap();
    assert!(!out.status.success(), "{args:?} should fail");
    String::from_utf8(out.stderr).unwrap()
}

#[test]
fn cli_simulate_rotary_json_has_the_summary_keys() {
    let js: Value = serde_json::from_str(&run_ok(&[
        "simulate",
        "rotary-pendulum",
        "--switch",
        "box",
        "--json",
        "--t-end",
        "100",
    ]))
    .unwrap();
    for k in [
        "brakings",
        "t_level_set",
        "t_switch",
        "caught",
        "peak_torque",
        "final_state",
    ] {
        assert!(js.get(k).is_some(), "missing {k}");
    }
    assert!(js["brakings"].as_u64().unwrap() > 0);
    assert_eq!(js["caught"], Value::Bool(true));
    assert_eq!(js["peak_torque"].as_array().unwrap().len(), 1);
    assert_eq!(js["final_state"].as_array().unwrap().len(), 4);
    assert!(js["t_level_set"].as_f64().unwrap() < js["t_switch"].as_f64().unwrap());
}

#[test]
fn cli_simulate_without_catch_reports_null_switch() {
    let js: Value = serde_json::from_str(&run_ok(&[
        "simulate",
        "rotary-pendulum",
        "--json",
        "--t-end",
        "2",
        "--catch",
        "none",
    ]))
    .unwrap();
    assert!(js["t_switch"].is_null() && js["t_level_set"].is_null());
    assert_eq!(js["caught"], Value::Bool(false));
}

#[test]
fn cli_compare_runs_both_controllers_under_one_limit() {
    let js: Value = serde_json::from_str(&run_ok(&[
        "compare",
        "rotary-pendulum",
        "--json",
        "--t-end",
        "60",
        "--torque-limit",
        "0.3",
    ]))
    .unwrap();
    let runs = js["runs"].as_array().unwrap();
    assert_eq!(runs.len(), 2);
    assert_eq!(runs[0]["controller"], "level-set");
    assert_eq!(runs[1]["controller"], "fantoni-lozano");
    assert_eq!(runs[1]["brakings"], 0);
    for r in runs {
        assert!(r["peak_torque"][0].as_f64().unwrap() <= 0.3 + 1e-12);
    }
}

#[test]
fn cli_check_gains_reports_the_conditions() {
    let out = run_ok(&["check-gains", "rotary-pendulum", "--t-end", "30"]);
    // The paper's (48): the Sect. 4.2 bound is not met, but (i) holds, certified.
    assert!(
        out.contains("(i) Sect. 4.2 bound (sufficient only)") && out.contains(": not met"),
        "{out}"
    );
    assert!(
        out.contains("verdict\n  (i) holds: certified for all q"),
        "{out}"
    );
    assert!(
        out.contains("\n  (i) where a run from x0 can go, V <= V(x0) = 2.800193"),
        "{out}"
    );
    assert!(out.contains("  (ii) holds\n  (iii) holds"), "{out}");
    assert!(!out.contains("FAILS"), "{out}");
    assert!(out.contains("(iii) V(0) = 2.800193"), "{out}");
    assert!(out.contains("closed-loop poles"), "{out}");
}

#[test]
fn cli_check_gains_certifies_condition_i_where_a_run_from_rest_can_go() {
    // The pendubot's energy gain raised for a rig with a wrong model (docs/guide/rig.md): the
    // literal (i), for all q, fails; on {V <= V(rest)} it is certified, as it is for the
    // description's own gains.
    let json = |gains: Option<&str>| -> Value {
        let mut a = vec![
            "check-gains",
            "pendubot",
            "--from-rest",
            "--t-end",
            "5",
            "--json",
        ];
        if let Some(g) = gains {
            a.extend(["--gains", g]);
        }
        serde_json::from_str(&run_ok(&a)).unwrap()
    };
    let raised = json(Some("kd=0.02 ke=0.045"));
    assert_eq!(raised["verdict"]["i"], "FAILS", "{raised}");
    let sub = &raised["i"]["sublevel"];
    assert_eq!(sub["holds"], true, "{sub}");
    assert!(
        sub["relative_margin"].as_f64().unwrap() >= 0.05 - 1e-12,
        "{sub}"
    );
    let half = sub["q1_half_width"][0].as_f64().unwrap();
    let v0 = sub["v0"].as_f64().unwrap();
    assert!(
        (half - (2.0 * v0 / 0.0815f64).sqrt()).abs() < 1e-12,
        "{sub}"
    );
    let own = json(None);
    assert_eq!(own["verdict"]["i"], "holds");
    assert_eq!(own["i"]["sublevel"]["holds"], true);
    // Too large a gain fails there too, at a state of the set.
    let high = json(Some("ke=0.1"));
    assert_eq!(high["i"]["sublevel"]["verdict"], "FAILS", "{high}");
    let q1 = high["i"]["sublevel"]["at_q"][0].as_f64().unwrap();
    assert!(q1.abs() <= (2.0 * high["i"]["sublevel"]["v0"].as_f64().unwrap() / 0.0815f64).sqrt());
}

#[test]
fn cli_check_gains_rejects_a_start_outside_the_domain_or_not_finite() {
    for x0 in ["0,10,0,0", "0,NaN,0,0", "0,-1.42,inf,0"] {
        let err = run_err(&["check-gains", "rotary-pendulum", "--t-end", "1", "--x0", x0]);
        assert!(
            err.contains("outside the domain") || err.contains("non-finite"),
            "{x0}: {err}"
        );
    }
}

#[test]
fn cli_systems_lists_every_system() {
    let out = run_ok(&["systems"]);
    for n in ["rotary-pendulum", "tiptoebot", "chain-2", "chain-8"] {
        assert!(out.contains(n), "{n}");
    }
    assert!(out.contains("Kp = [70.0, 70.0]"));
}

#[test]
fn cli_bad_input_is_a_clear_error() {
    let e = run_err(&["simulate", "tiptoebot", "--gains", "kp=70"]);
    assert!(e.contains("Kp") && e.contains("expected 2"), "{e}");
    let e = run_err(&["simulate", "tiptoebot", "--gains", "kd=2.8,-1"]);
    assert!(e.contains("Kd[1] = -1"), "{e}");
    let e = run_err(&["simulate", "rotary-pendulum", "--x0", "0,NaN,0,0"]);
    assert!(e.contains("non-finite"), "{e}");
    let e = run_err(&["simulate", "rotary-pendulum", "--x0", "0,2.0,0,0"]);
    assert!(e.contains("outside the domain"), "{e}");
    let e = run_err(&["simulate", "rotary-pendulum", "--x0", "0,1"]);
    assert!(e.contains("expected 4 values"), "{e}");
    let e = run_err(&["simulate", "chain-2"]);
    assert!(e.contains("pass --upright"), "{e}");
    let e = run_err(&["simulate", "chain-2", "--upright", "0,1.5707963267948966"]);
    assert!(e.contains("gives no gains") && e.contains("tune"), "{e}");
    let e = run_err(&["simulate", "no-such-system"]);
    assert!(e.contains("unknown system"), "{e}");
}

#[test]
fn cli_default_run_writes_the_tiptoebot_figures() {
    let dir = std::env::temp_dir().join(format!("underactuated-cli-{}", std::process::id()));
    // A workspace root as far as the main job can tell (it could write the README's GIF).
    std::fs::create_dir_all(dir.join("assets")).unwrap();
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    std::fs::copy(
        root.join("assets/DejaVuSans.ttf"),
        dir.join("assets/DejaVuSans.ttf"),
    )
    .unwrap();
    let out = bin().current_dir(&dir).output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("caught and held at the end: true"), "{text}");
    assert!(text.contains("Theorem 2 conditions"));
    let o = dir.join("out/tiptoebot");
    for f in [
        "timeseries.csv",
        "events.csv",
        "summary.json",
        "fig2.png",
        "fig2.svg",
        "fig3.png",
        "fig3.svg",
        "fig2_full.png",
        "fig3_full.svg",
        "torque.png",
    ] {
        let m = std::fs::metadata(o.join(f)).unwrap_or_else(|_| panic!("{f} missing"));
        assert!(m.len() > 1000, "{f} is too small");
    }
    let svg = std::fs::read_to_string(o.join("fig3.svg")).unwrap();
    assert!(
        svg.contains("stroke-dasharray") || svg.contains("level set"),
        "level set dashed in Fig. 3a"
    );
    let ev = std::fs::read_to_string(o.join("events.csv")).unwrap();
    assert!(ev.lines().nth(1).unwrap().contains(",braking,"));
    // The best controller: its files, its catch, and the side-by-side.
    let b = dir.join("out/tiptoebot-best");
    for f in [
        "timeseries.csv",
        "events.csv",
        "fig2.png",
        "report.html",
        "tiptoebot-best.gif",
    ] {
        let m = std::fs::metadata(b.join(f)).unwrap_or_else(|_| panic!("best: {f} missing"));
        assert!(m.len() > 1000, "best: {f} is too small");
    }
    let best: Value =
        serde_json::from_str(&std::fs::read_to_string(b.join("summary.json")).unwrap()).unwrap();
    let t = best["t_caught"].as_f64().expect("the best run is caught");
    assert!(t < 4.0, "best run caught at {t} s");
    assert!(best["peak_torque"]
        .as_array()
        .unwrap()
        .iter()
        .all(|u| u.as_f64().unwrap() <= 11.0 + 1e-9));
    let table = &text[text
        .find("against the project's best controller")
        .expect("side-by-side")..];
    for row in [
        "near the level set",
        "caught",
        "brakings",
        "peak |u| swing",
        "peak |u| catch",
        "Theorem 2",
    ] {
        assert!(table.contains(row), "side-by-side lacks {row}:\n{table}");
    }
    assert!(
        table.contains("2471.06 s") && table.contains(&format!("{t:.2} s")),
        "{table}"
    );
    // A plain main job never writes the tracked `assets/` (issue 31, item 7: it copied its GIF
    // there); `--update-assets` does.
    assert!(
        !dir.join("assets/tiptoebot-best.gif").exists(),
        "a plain main job wrote assets/tiptoebot-best.gif"
    );
    // The README's picture is what the main job draws now.
    let gif = std::fs::read(b.join("tiptoebot-best.gif")).unwrap();
    assert!(
        gif == std::fs::read(root.join("assets/tiptoebot-best.gif")).unwrap_or_default(),
        "assets/tiptoebot-best.gif is stale: run `cargo run --release -- --update-assets` at the workspace's root and commit it"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn cli_upright_and_energy_target_options() {
    // Not an equilibrium: the passive link held at 1 rad from the horizontal.
    let e = run_err(&[
        "simulate",
        "tiptoebot",
        "--upright",
        "0,0,1.0",
        "--t-end",
        "1",
    ]);
    assert!(e.contains("not an equilibrium"), "{e}");
    let e = run_err(&["simulate", "tiptoebot", "--upright", "0,1.5707963267948966"]);
    assert!(e.contains("expected 3 finite values"), "{e}");
    let e = run_err(&["simulate", "tiptoebot", "--energy-target", "nan"]);
    assert!(e.contains("must be finite"), "{e}");
    // The upright given explicitly, equal to the description's: the same run.
    let base = ["simulate", "rotary-pendulum", "--json", "--t-end", "40"];
    let a: Value = serde_json::from_str(&run_ok(&base)).unwrap();
    let mut with: Vec<&str> = base.to_vec();
    with.extend(["--upright", "0,1.5707963267948966"]);
    let b: Value = serde_json::from_str(&run_ok(&with)).unwrap();
    assert_eq!(a["t_switch"], b["t_switch"]);
    assert_eq!(a["brakings"], b["brakings"]);
    // A lower level set changes the run.
    with.extend(["--energy-target", "0.11"]);
    let c: Value = serde_json::from_str(&run_ok(&with)).unwrap();
    assert_ne!(a["t_level_set"], c["t_level_set"]);
}

/// Issue 31, item 11: a run that is not caught exited 0 and said nothing of why. From an
/// equilibrium at rest it says so and what to do; `--require-catch` exits non-zero.
#[test]
fn a_run_not_caught_says_why_and_require_catch_fails() {
    // The rotary pendulum hanging at rest (its upright is theta = pi/2), 0.5 s: not caught.
    let hanging = format!(
        "0,{},0,0",
        std::f64::consts::FRAC_PI_2 - std::f64::consts::PI
    );
    let args = [
        "simulate",
        "rotary-pendulum",
        "--x0",
        &hanging,
        "--t-end",
        "0.5",
    ];
    let out = bin().args(args).output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("not caught")
            && err.contains("at rest at an equilibrium")
            && err.contains("--x0"),
        "{err}"
    );
    let mut strict = args.to_vec();
    strict.push("--require-catch");
    let e = run_err(&strict);
    assert!(
        e.contains("not caught") && e.contains("--require-catch"),
        "{e}"
    );
    // Off the equilibrium, the reason is the horizon.
    let e = run_err(&[
        "simulate",
        "rotary-pendulum",
        "--t-end",
        "0.5",
        "--require-catch",
    ]);
    assert!(e.contains("no catch held within the 0.5 s"), "{e}");
    // A caught run passes.
    run_ok(&[
        "simulate",
        "rotary-pendulum",
        "--t-end",
        "60",
        "--require-catch",
    ]);
}

/// Issue 31, item 15: `--gains` with Spong's law (the acrobot description's) was ignored.
#[test]
fn gains_with_spongs_law_are_an_error() {
    let e = run_err(&["simulate", "acrobot", "--gains", "kp=0.02", "--t-end", "1"]);
    assert!(
        e.contains("--gains") && e.contains("--controller level-set"),
        "{e}"
    );
    let e = run_err(&[
        "simulate",
        "acrobot",
        "--controller",
        "spong",
        "--gains",
        "kp=0.02",
        "--t-end",
        "1",
    ]);
    assert!(e.contains("--spong-gains"), "{e}");
}

/// Issue 31, item 9: `--spong-gains "sat=NaN"` said "sat: one value".
#[test]
fn a_nan_pump_bound_gets_the_laws_own_error() {
    let e = run_err(&[
        "simulate",
        "acrobot",
        "--spong-gains",
        "sat=NaN",
        "--t-end",
        "1",
    ]);
    assert!(!e.contains("one value") && e.contains("pump limit"), "{e}");
}

/// Issue 31, item 9: a closed stdout (`underactuated systems | head -c 1`) panicked with exit
/// 101; the program ends quietly.
#[cfg(unix)]
#[test]
fn a_closed_stdout_ends_the_program_quietly() {
    use std::os::fd::{FromRawFd, OwnedFd};
    use std::process::Stdio;
    // A pipe whose read end is closed before the program starts: its first write fails.
    let mut fds = [0; 2];
    assert_eq!(unsafe { libc::pipe(fds.as_mut_ptr()) }, 0);
    unsafe { libc::close(fds[0]) };
    // SAFETY: fds[1] is the open write end just made, owned by nothing else.
    let stdout = Stdio::from(unsafe { OwnedFd::from_raw_fd(fds[1]) });
    let out = bin()
        .arg("systems")
        .stdout(stdout)
        .stderr(Stdio::piped())
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!err.contains("panicked"), "{err}");
    assert_ne!(out.status.code(), Some(101), "{err}");
}

/// `simulate --mismatch`: the rotary pendulum from rest on a rig, its plant's `gamma4` 10%
/// above the model's. The paper's fixed target settles short of the upright; the rig's
/// energy target loop (`adapt`) catches it, and the summary says which plant it ran on.
#[test]
fn cli_simulate_on_a_plant_unlike_its_model_is_caught_with_the_energy_target_s_loop() {
    let run = |adapt: &str| -> Value {
        let rig = format!("rate=1000 encoder=2048 delay=1 travel=-2:2 adapt={adapt}");
        let args = [
            "simulate",
            "rotary-pendulum",
            "--from-rest",
            "--rig",
            &rig,
            "--mismatch",
            "gamma4=+10%",
            "--t-end",
            "20",
            "--json",
        ];
        let out = run_ok(&args);
        serde_json::from_str(out.lines().next().unwrap()).unwrap()
    };
    let fixed = run("0");
    let plant = &fixed["plant_parameters"]["gamma4"];
    assert!(
        (plant["plant"].as_f64().unwrap() - 0.1309).abs() < 1e-12,
        "{plant}"
    );
    assert_eq!(plant["model"].as_f64(), Some(0.119));
    assert_eq!(fixed["caught"], false, "{fixed}");
    assert!(fixed.get("energy_target").is_none());
    let adapted = run("0.5");
    // The rig's default is the loop at 0.5.
    let default = run_ok(&[
        "simulate",
        "rotary-pendulum",
        "--from-rest",
        "--rig",
        "rate=1000 encoder=2048 delay=1 travel=-2:2",
        "--mismatch",
        "gamma4=+10%",
        "--t-end",
        "20",
        "--json",
    ]);
    let default: Value = serde_json::from_str(default.lines().next().unwrap()).unwrap();
    assert_eq!(default["energy_target"], adapted["energy_target"]);
    assert_eq!(adapted["caught"], true, "{adapted}");
    let e = &adapted["energy_target"];
    assert!(
        e["final"].as_f64().unwrap() > 0.119 && e["swings"].as_u64().unwrap() >= 1,
        "{e}"
    );
}

#[test]
fn cli_simulate_mismatch_names_what_is_wrong() {
    for (words, why) in [
        ("theta=1", "is a state component, not a parameter"),
        ("gamma9=1", "gamma9"),
        ("gamma4", "is not name=value"),
        ("", "no parameter given"),
    ] {
        let err = run_err(&[
            "simulate",
            "rotary-pendulum",
            "--t-end",
            "1",
            "--mismatch",
            words,
        ]);
        assert!(err.contains(why), "{words}: {err}");
    }
}
