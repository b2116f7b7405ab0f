//! The embedding layer (`underactuated_cli::embed`) against the command line: the same
//! summary bit for bit, the same errors, and the erased controller and plant closing a rig's
//! loop.

mod common;

use serde_json::Value;
use underactuated_cli::embed;

fn system(name: &str) -> dynamics_api::AnySystem {
    embed::resolve(&systems::REGISTRY, name).unwrap()
}

fn cli_stdout(args: &[&str]) -> String {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_underactuated"))
        .args(args)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

#[test]
fn simulate_gives_the_command_lines_json_bit_for_bit() {
    let words = ["--switch", "box", "--t-end", "30", "--torque-limit", "0.3"];
    let run = embed::simulate(&system("rotary-pendulum"), &words).unwrap();
    let mut args = vec!["simulate", "rotary-pendulum", "--json"];
    args.extend_from_slice(&words);
    let cli = cli_stdout(&args);
    assert_eq!(run.summary().to_string(), cli.trim_end());
    let s = run.samples();
    let n = s.t.len();
    assert!(n > 100);
    assert_eq!(s.x.len(), n * 4);
    assert_eq!(s.u.len(), n);
    assert_eq!(run.caught(), run.summary()["caught"].as_bool().unwrap());
    assert_eq!(run.t_switch(), run.summary()["t_switch"].as_f64());
    let e = run.events();
    assert_eq!(
        e.kind.iter().filter(|k| **k == "braking").count() as u64,
        run.summary()["brakings"].as_u64().unwrap()
    );
}

#[test]
fn a_description_file_and_a_rig_are_the_command_lines_too() {
    let file = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/systems/descriptions/acrobot.toml"
    );
    let words = [
        "--switch",
        "box",
        "--rig",
        "rate=500 encoder=4096",
        "--t-end",
        "5",
    ];
    let run = embed::simulate(&embed::resolve(&systems::REGISTRY, file).unwrap(), &words).unwrap();
    let mut args = vec!["simulate", file, "--json"];
    args.extend_from_slice(&words);
    let cli: Value = serde_json::from_str(&cli_stdout(&args)).unwrap();
    assert_eq!(run.summary(), &cli);
}

#[test]
fn errors_are_the_command_lines_messages() {
    let s = system("rotary-pendulum");
    let e = format!(
        "{:#}",
        embed::simulate(&s, &["--torque-limt", "1"]).err().unwrap()
    );
    assert!(e.contains("unexpected argument '--torque-limt'"), "{e}");
    let e = format!(
        "{:#}",
        embed::controller(&s, &["--rig", "rate=1000 encodr=2048"])
            .err()
            .unwrap()
    );
    assert!(
        e.contains("--rig, column 11: `encodr=2048`: unknown key"),
        "{e}"
    );
    let e = format!(
        "{:#}",
        embed::resolve(&systems::REGISTRY, "no-such").err().unwrap()
    );
    assert!(e.contains("unknown system `no-such`"), "{e}");
    let dir = std::env::temp_dir().join(format!("ua-embed-bad-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bad = dir.join("bad.toml");
    std::fs::write(&bad, "[system]\nname = \"bad\"\n[parameters\n").unwrap();
    let e = format!(
        "{:#}",
        embed::resolve(&systems::REGISTRY, bad.to_str().unwrap())
            .err()
            .unwrap()
    );
    assert!(e.contains("bad.toml") && e.contains("line 3"), "{e}");
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn check_gains_is_the_command_lines_json() {
    let words = ["--grid", "11", "--t-end", "20", "--switch", "box"];
    let js = embed::check_gains(&system("rotary-pendulum"), &words).unwrap();
    let mut args = vec!["check-gains", "rotary-pendulum", "--json"];
    args.extend_from_slice(&words);
    let cli: Value = serde_json::from_str(&cli_stdout(&args)).unwrap();
    assert_eq!(js, cli);
}

#[test]
fn slices_of_the_wrong_length_and_missing_velocities_are_errors() {
    let s = system("rotary-pendulum");
    let mut exact = embed::controller(&s, &["--switch", "box"]).unwrap();
    assert_eq!((exact.n_active(), exact.n_joints()), (1, 2));
    assert!(!exact.estimates_velocities());
    let mut u = [7.0];
    let e = exact.update(0.0, &[0.0, -1.5], &mut u).unwrap_err();
    assert_eq!(e, embed::EmbedError::NeedsVelocities);
    assert_eq!(u, [7.0]);
    let e = exact
        .update_exact(0.0, &[0.0], &[0.0, 0.0], &mut u)
        .unwrap_err();
    assert!(e.to_string().contains("q: expected 2 values"), "{e}");
    let mut u2 = [0.0; 2];
    let e = exact
        .update_exact(0.0, &[0.0, -1.5], &[0.0, 0.0], &mut u2)
        .unwrap_err();
    assert!(e.to_string().contains("u: expected 1 values"), "{e}");
    exact
        .update_exact(0.0, &[0.0, -1.5], &[0.0, 1.0], &mut u)
        .unwrap();
    assert!(u[0].is_finite());
}

/// The erased controller and plant close a 1 kHz, 2048-count rig's loop from exactly
/// hanging at rest, as a Python or C caller would: the controller excites, swings up and
/// catches the rotary pendulum, the brake applied on the plant when asked.
#[test]
fn the_erased_controller_and_plant_catch_the_rotary_pendulum_from_rest() {
    let s = system("rotary-pendulum");
    let words = ["--from-rest", "--rig", "rate=1000 encoder=2048"];
    let mut c = embed::controller(&s, &words).unwrap();
    let mut p = embed::plant(&s, &words).unwrap();
    assert!(c.estimates_velocities());
    let dt = c.period().unwrap();
    let (mut q, mut qdot, mut u) = ([0.0; 2], [0.0; 2], [0.0; 1]);
    let mut x = [0.0; 4];
    p.state(&mut x).unwrap();
    q.copy_from_slice(&[x[0], x[1]]);
    c.reset(0.0, &q, None).unwrap();
    let quantum = 2.0 * std::f64::consts::PI / 2048.0;
    let mut modes = [0usize; 5];
    let mut caught_at = None;
    for k in 1..=20_000 {
        let t = k as f64 * dt;
        p.step(dt, &u, &mut q, &mut qdot).unwrap();
        let read = q.map(|v| (v / quantum).round() * quantum);
        let out = c.update(t, &read, &mut u).unwrap();
        modes[out.mode.code() as usize] += 1;
        p.set_brake(out.impulse || out.brake);
        if out.mode == controller::ControlMode::Caught && caught_at.is_none() {
            caught_at = Some(t);
        }
        if caught_at.is_some_and(|tc| t > tc + 3.0) {
            break;
        }
    }
    assert!(c.fault().is_none(), "{:?}", c.fault());
    assert!(modes[1] > 0, "no excitation: {modes:?}");
    let tc = caught_at.unwrap_or_else(|| panic!("not caught: {modes:?}"));
    assert!(tc < 15.0, "caught at {tc}");
    assert_eq!(c.t_switch(), Some(tc));
    p.state(&mut x).unwrap();
    let up = std::f64::consts::FRAC_PI_2;
    assert!(controller::wrap_angle(x[1] - up).abs() < 0.05, "{x:?}");
}
