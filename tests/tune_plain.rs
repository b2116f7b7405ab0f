//! A plain `tune SYSTEM --torque-limit L` (no other flag) gives a usable controller: exit 0,
//! gains certified for (i)-(iii) with the margins it states (for the paper's law; Spong's has
//! no conditions), and a held catch from the description's start under the basin switch,
//! which `simulate` with the printed gains and weights reproduces.

mod common;

use common::run_json;
use serde_json::Value;

fn list(v: &Value) -> String {
    v.as_array()
        .expect("array")
        .iter()
        .map(|x| x.as_f64().expect("number").to_string())
        .collect::<Vec<_>>()
        .join(",")
}

/// The starts of the tests that CI runs: the default design (Latin-hypercube points over the
/// region around x0), 8 of them instead of the default 32, so that an evaluation costs the 9
/// runs it cost before the default grew (CI time); the tiptoebot's test, run by hand, is
/// plain.
const CI_STARTS: &[&str] = &["--starts", "8"];

fn plain(system: &str, limit: &str, goal: f64) {
    plain_with(system, limit, goal, &[]);
}

fn plain_with(system: &str, limit: &str, goal: f64, extra: &[&str]) {
    plain_starts(system, limit, goal, extra, CI_STARTS);
}

fn plain_starts(system: &str, limit: &str, goal: f64, extra: &[&str], starts: &[&str]) {
    let args = [
        &["tune", system, "--torque-limit", limit, "--json"][..],
        extra,
        starts,
    ]
    .concat();
    let js = run_json(&args);
    assert_eq!(js["feasible"], Value::Bool(true), "{system}: {js}");
    let t = js["starts"][0]["t_caught"]
        .as_f64()
        .unwrap_or_else(|| panic!("{system}: x0 not caught: {js}"));
    assert!(t <= goal, "{system}: caught at {t} s, goal {goal} s");
    let peak = js["starts"][0]["peak_torque"].as_f64().expect("peak");
    let l: f64 = limit.parse().expect("limit");
    assert!(peak <= l * (1.0 + 1e-12), "{system}: peak {peak}");
    // The printed set, simulated on its own, is caught at the same time.
    let gains = js["gains_arg"].as_str().expect("gains_arg").to_string();
    let w = &js["lqr_weights"];
    let (q, r, t_end) = (list(&w["q"]), list(&w["r"]), format!("{}", goal + 10.0));
    let sim = [
        &[
            "simulate",
            system,
            "--torque-limit",
            limit,
            "--gains",
            &gains,
            "--lqr-q",
            &q,
            "--lqr-r",
            &r,
            "--t-end",
            &t_end,
            "--json",
        ][..],
        extra,
    ]
    .concat();
    let run = run_json(&sim);
    let ts = run["t_caught"].as_f64().expect("simulate: caught");
    assert!(
        (ts - t).abs() < 1e-6 * t.max(1.0),
        "tune {t} s, simulate {ts} s"
    );
}

#[test]
fn plain_tune_of_the_rotary_pendulum_catches_within_10_s_under_0_3_n_m() {
    plain("rotary-pendulum", "0.3", 10.0);
}

#[test]
fn plain_tune_of_the_pendubot_catches_within_10_s_under_7_n_m() {
    plain("pendubot", "7", 10.0);
}

/// The paper's law on the cart-pole: the description's gains are already the best CMA-ES
/// finds (under a second; 530 s before the rollouts ended at the first fall past `pi/4`).
#[test]
fn plain_tune_of_the_cart_pole_catches_within_13_s_under_10_n() {
    plain_with("cart-pole", "10", 13.0, &["--controller", "level-set"]);
}

/// The paper's law on the reaction wheel (about 9 s in release; 2 minutes before the
/// rollouts ended early).
#[test]
fn plain_tune_of_the_reaction_wheel_catches_within_50_s_under_0_4_n_m() {
    plain_with(
        "reaction-wheel",
        "0.4",
        50.0,
        &["--controller", "level-set"],
    );
}

/// The tiptoebot from the paper's gains (38), which are not caught within the 300 s horizon,
/// with the default starts (33, the region's; no `--starts`): with the 9 perturbed starts of
/// before it was 139 s of search on 2 cores in release, 249 s in the test profile, which CI
/// cannot spare, and the region's starts cost about 3.7 times as much per evaluation: run by
/// hand with `cargo test --release --test tune_plain -- --ignored`.
#[test]
#[ignore = "minutes in release (2.3 with the 9 starts of before; 33 now); run by hand (see the doc comment)"]
fn plain_tune_of_the_tiptoebot_catches_within_5_s_under_11_n_m() {
    plain_starts("tiptoebot", "11", 5.0, &[], &[]);
}

/// The acrobot's description chooses Spong's law, so its plain `tune` tunes that law
/// (`controller::tune::spong`): exit 0 and a held catch from the start within 10 s under the
/// limit, which `simulate` with the printed gains and weights reproduces.
#[test]
fn plain_tune_of_the_acrobot_tunes_spong_and_catches_within_10_s_under_20_n_m() {
    plain_spong("acrobot", "20", 10.0, &[]);
}

/// The cart-pole's description chooses Spong's law too. Its basin is wide (the hanging state
/// lies inside the rollout's gate), which made this search take over 17 minutes before the
/// rollouts ended at the first fall past `pi/4`; about 10 s in release now.
#[test]
fn plain_tune_of_the_cart_pole_tunes_spong_and_catches_within_10_s_under_10_n() {
    plain_spong("cart-pole", "10", 10.0, &[]);
}

/// The reaction wheel's description chooses Spong's law (about 15 s in release).
#[test]
fn plain_tune_of_the_reaction_wheel_tunes_spong_and_catches_within_30_s_under_0_4_n_m() {
    plain_spong("reaction-wheel", "0.4", 30.0, &[]);
}

/// The damped double pendulum, Spong's law as its description chooses (about 10 s in release).
#[test]
fn plain_tune_of_the_double_pendulum_catches_within_3_s_under_2_n_m() {
    plain_spong("double-pendulum", "2", 3.0, &[]);
}

/// The certified acrobot is slow ((ii) bounds `Kp`, docs/results/catch.md); about 10 s of
/// search in release.
#[test]
fn tune_of_the_acrobot_with_the_papers_law_catches_within_120_s_under_20_n_m() {
    plain_with("acrobot", "20", 120.0, &["--controller", "level-set"]);
}

fn plain_spong(system: &str, limit: &str, goal: f64, extra: &[&str]) {
    let args = [
        &["tune", system, "--torque-limit", limit, "--json"][..],
        extra,
        CI_STARTS,
    ]
    .concat();
    let js = run_json(&args);
    assert_eq!(js["swing_law"], "spong", "{system}");
    let t = js["starts"][0]["t_caught"]
        .as_f64()
        .unwrap_or_else(|| panic!("{system}: x0 not caught: {js}"));
    assert!(t <= goal, "{system}: caught at {t} s, goal {goal} s");
    let gains = js["spong_gains_arg"].as_str().expect("spong_gains_arg");
    let w = &js["lqr_weights"];
    let run = run_json(&[
        "simulate",
        system,
        "--torque-limit",
        limit,
        "--spong-gains",
        gains,
        "--lqr-q",
        &list(&w["q"]),
        "--lqr-r",
        &list(&w["r"]),
        "--t-end",
        &format!("{}", goal + 10.0),
        "--json",
    ]);
    assert_eq!(run["controller"], "spong");
    let ts = run["t_caught"].as_f64().expect("simulate catches");
    assert!((ts - t).abs() <= 1e-6 * t.max(1.0), "{system}: {ts} vs {t}");
    let peak = run["peak_torque_swing"][0].as_f64().expect("peak");
    let l: f64 = limit.parse().expect("limit");
    assert!(peak <= l * (1.0 + 1e-12), "{system}: peak {peak}");
}
