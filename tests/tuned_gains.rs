//! The gains `tune` found (README, "Tuning gains") catch in `simulate` within the stated
//! times and torques, and `check-gains` certifies the conditions they were tuned to meet;
//! the gains committed to the descriptions (`committed`) from the descriptions' defaults alone.

mod common;

use common::*;
use serde_json::Value;

fn peak(js: &Value) -> f64 {
    ["peak_torque_swing", "peak_torque_catch"]
        .iter()
        .flat_map(|k| {
            js[k]
                .as_array()
                .unwrap()
                .iter()
                .map(|v| v.as_f64().unwrap())
        })
        .fold(0.0, f64::max)
}

/// `check-gains --json` found (i) with 5% of the smallest Kd to spare, and (ii).
fn i_and_ii_hold(chk: &Value, system: &str) {
    let kd_min = chk["gains"]["kd"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .fold(f64::INFINITY, f64::min);
    let i = chk["i"]["pointwise"]["min_eigenvalue"].as_f64().unwrap();
    assert!(i >= 0.05 * kd_min, "{system}: (i) {i} vs 5% of {kd_min}");
    assert_eq!(chk["ii"]["holds"], Value::Bool(true), "{system}");
}

/// Simulates and checks: near the level set by `t_level`, caught and held (5 s) by
/// `t_catch`, peak torque within `limit`.
fn catches(system: &str, gains: &str, limit: &str, extra: &[&str], t_level: f64, t_catch: f64) {
    let args = [
        &[
            "simulate",
            system,
            "--switch",
            "box",
            "--json",
            "--torque-limit",
            limit,
            "--gains",
            gains,
        ][..],
        extra,
    ]
    .concat();
    let js = run_json(&args);
    let lvl = js["t_near_level_set"].as_f64().unwrap();
    let caught = js["t_caught"].as_f64().unwrap();
    assert!(lvl <= t_level, "{system} {gains}: level set at {lvl} s");
    assert!(caught <= t_catch, "{system} {gains}: caught at {caught} s");
    assert_eq!(js["caught"], Value::Bool(true));
    let limit: f64 = limit.parse().unwrap();
    assert!(peak(&js) <= limit * (1.0 + 1e-12), "{}", peak(&js));
    // check-gains simulates only 1 s: the run's own --t-end is left out.
    let rest: Vec<&str> = extra
        .iter()
        .enumerate()
        .filter(|&(i, a)| *a != "--t-end" && (i == 0 || extra[i - 1] != "--t-end"))
        .map(|(_, a)| *a)
        .collect();
    let chk = run_json(
        &[
            &[
                "check-gains",
                system,
                "--json",
                "--gains",
                gains,
                "--t-end",
                "1",
            ][..],
            &rest,
        ]
        .concat(),
    );
    i_and_ii_hold(&chk, system);
}

const TIPTOE_WIDE: &str = "kp=29.85,15.02 kd=4.963,1.042 kc=1.547,0.02841 ke=2.2";
const TIPTOE: &str = "kp=21.85,19.35 kd=1.672,0.966 kc=0.256,0.252 ke=2.2";
const ROTARY: &str = "kp=0.4188 kd=0.2707 kc=0.002381 ke=100";

#[test]
fn tiptoebot_tuned_gains_catch_in_3_4_s_under_11_n_m_with_a_0_2_rad_window() {
    let wide = ["--switch-angle", "0.2", "--switch-q1", "0.2"];
    catches("tiptoebot", TIPTOE_WIDE, "11", &wide, 3.0, 3.5);
}

#[test]
fn tiptoebot_tuned_gains_with_the_default_window_reach_the_level_set_in_1_2_s() {
    catches("tiptoebot", TIPTOE, "11", &[], 1.2, 600.0);
}

#[test]
fn rotary_tuned_gains_catch_in_26_3_s_under_0_3_n_m_and_satisfy_iii() {
    catches("rotary-pendulum", ROTARY, "0.3", &[], 6.0, 26.3);
    let chk = run_json(&[
        "check-gains",
        "rotary-pendulum",
        "--json",
        "--gains",
        ROTARY,
        "--t-end",
        "1",
    ]);
    assert_eq!(chk["iii"]["holds"], Value::Bool(true));
}

/// The 10 s under 0.3 N m: the rotary set with a 0.3 rad switching window (passive
/// angle and arm; Bryson's weights follow the window), from (47).
#[test]
fn rotary_tuned_gains_catch_in_7_s_under_0_3_n_m_with_a_0_3_rad_window() {
    let wide = ["--switch-angle", "0.3", "--switch-q1", "0.3"];
    catches("rotary-pendulum", ROTARY, "0.3", &wide, 5.3, 7.1);
}

/// The same gains and window catch every start of a Latin hypercube over the README's box
/// (theta in [-3, 0], theta_dot in [-2, 2]) within 10 s, never above 0.3 N m.
#[test]
fn rotary_tuned_gains_with_a_0_3_rad_window_catch_every_start_of_the_box_within_10_s() {
    let out = std::env::temp_dir().join(format!("tuned-rotary-box-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let status = std::process::Command::new(env!("CARGO_BIN_EXE_underactuated"))
        .args([
            "sweep",
            "rotary-pendulum",
            "--gains",
            ROTARY,
            "--torque-limit",
            "0.3",
        ])
        .args([
            "--switch",
            "box",
            "--switch-angle",
            "0.3",
            "--switch-q1",
            "0.3",
            "--t-end",
            "20",
        ])
        .args([
            "--over",
            "theta=-3.0:0.0 theta_dot=-2:2",
            "--samples",
            "200",
        ])
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        status.status.success(),
        "{}",
        String::from_utf8_lossy(&status.stderr)
    );
    let csv = std::fs::read_to_string(out.join("runs.csv")).unwrap();
    let mut lines = csv.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| head.iter().position(|h| *h == name).unwrap();
    let (outcome, t_switch, peak) = (col("outcome"), col("t_switch"), col("peak_torque"));
    let mut n = 0;
    for line in lines {
        let f: Vec<&str> = line.split(',').collect();
        assert_eq!(f[outcome], "caught", "{line}");
        let t: f64 = f[t_switch].parse().unwrap();
        assert!(t <= 10.0, "caught at {t} s: {line}");
        let u: f64 = f[peak].parse().unwrap();
        assert!(u <= 0.3 * (1.0 + 1e-12), "{line}");
        n += 1;
    }
    assert_eq!(n, 200);
    let _ = std::fs::remove_dir_all(&out);
}

/// A gain set committed to a description's `[control]` table: `simulate SYSTEM --json` with
/// the description's defaults only (gains, start, torque limit, switching window) reaches the
/// level set by `t_level`, is caught and held by `t_catch`, never above `limit`; and
/// `check-gains SYSTEM --json` (its own grid and root finding) finds (i) with 5% of the
/// smallest Kd to spare, (ii), and (iii) with a relative margin of at least `iii`.
fn committed(system: &str, limit: f64, t_level: f64, t_catch: f64, iii: f64) {
    committed_with(system, "box", limit, t_level, t_catch, iii)
}

/// [`committed`] under the switching rule `switch` (`box` or the default `basin`).
fn committed_with(system: &str, switch: &str, limit: f64, t_level: f64, t_catch: f64, iii: f64) {
    let t_end = format!("{}", 2.0 * t_catch + 10.0);
    let js = run_json(&[
        "simulate",
        system,
        "--controller",
        "level-set",
        "--switch",
        switch,
        "--json",
        "--t-end",
        &t_end,
    ]);
    let lvl = js["t_near_level_set"].as_f64().unwrap_or(f64::INFINITY);
    let caught = js["t_caught"].as_f64().unwrap_or(f64::INFINITY);
    assert!(
        lvl <= t_level,
        "{system}: level set at {lvl} s, stated {t_level}"
    );
    assert!(
        caught <= t_catch,
        "{system}: caught at {caught} s, stated {t_catch}"
    );
    assert_eq!(js["caught"], Value::Bool(true), "{system}");
    assert!(
        peak(&js) <= limit * (1.0 + 1e-12),
        "{system}: {}",
        peak(&js)
    );
    let chk = run_json(&["check-gains", system, "--json", "--t-end", "1"]);
    i_and_ii_hold(&chk, system);
    assert_eq!(chk["iii"]["holds"], Value::Bool(true), "{system}");
    let rel = chk["iii"]["relative_margin"].as_f64().unwrap();
    assert!(rel >= iii, "{system}: (iii) margin {rel} < {iii}");
}

#[test]
fn rotary_pendulum_body_takes_the_rotary_gains_and_catches_in_28_s() {
    committed("rotary-pendulum-body", 0.3, 5.93, 28.0, 0.011);
}

#[test]
fn acrobot_tuned_gains_catch_in_497_s_under_20_n_m() {
    committed("acrobot", 20.0, 161.4, 497.1, 0.004);
    committed("acrobot-urdf", 20.0, 161.4, 497.1, 0.004);
}

#[test]
fn cart_pole_tuned_gains_catch_in_12_s_under_10_n_with_the_basin_switch() {
    committed_with("cart-pole", "basin", 10.0, 13.2, 12.0, 0.004);
}

#[test]
fn pendubot_tuned_gains_catch_in_22_4_s_under_7_n_m() {
    committed("pendubot", 7.0, 10.1, 22.4, 0.004);
}

#[test]
fn reaction_wheel_tuned_gains_catch_in_40_s_under_0_4_n_m_with_the_basin_switch() {
    committed_with("reaction-wheel", "basin", 0.4, 40.5, 39.5, 0.004);
}
