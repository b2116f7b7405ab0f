//! `tune`: deterministic for a seed whatever the number of threads, and every constraint it
//! claims holds again when `check-gains` (its own grid and root finding) checks the gains.

mod common;

use common::*;
use serde_json::Value;

// The box switch and the description's weights: what these tests check (determinism, the
// claims against check-gains) does not need the basin estimates, which cost seconds each.
const ROTARY: &[&str] = &[
    "tune",
    "rotary-pendulum",
    "--switch",
    "box",
    "--keep-weights",
    "--torque-limit",
    "0.3",
    "--budget",
    "24",
    "--starts",
    "2",
    "--spread",
    "0.01",
    "--margin-iii",
    "0.001",
    "--horizon",
    "12",
    "--json",
];

#[test]
fn tune_is_deterministic_for_a_seed_and_its_claims_pass_check_gains() {
    let one = run_tune_json(&[ROTARY, &["--threads", "1"]].concat());
    let two = run_tune_json(&[ROTARY, &["--threads", "2"]].concat());
    assert_eq!(one["gains"], two["gains"]);
    assert_eq!(one["objective"], two["objective"]);
    assert_eq!(one["starts"], two["starts"]);
    let other = run_tune_json(&[ROTARY, &["--threads", "1", "--seed", "7"]].concat());
    assert_ne!(one["gains"], other["gains"], "the seed changes the search");

    assert_eq!(one["feasible"], Value::Bool(true), "{one}");
    let margin_i = one["margins"]["i"]["margin"].as_f64().unwrap();
    assert!(margin_i >= 0.05 - 1e-12);
    let gains = one["gains_arg"].as_str().unwrap();
    let x0 = one["starts"][0]["x0"].as_array().unwrap();
    let x0: Vec<String> = x0.iter().map(|v| v.to_string()).collect();
    let chk = run_json(&[
        "check-gains",
        "rotary-pendulum",
        "--gains",
        gains,
        "--x0",
        &x0.join(","),
        "--t-end",
        "1",
        "--grid",
        "201",
        "--json",
    ]);
    // (i): rho <= 1 - m means Kd + Ke (F - Edes) B^-1 >= (1 - rho) Kd at every q.
    let kd = one["gains"]["kd"][0].as_f64().unwrap();
    let pointwise = chk["i"]["pointwise"]["min_eigenvalue"].as_f64().unwrap();
    assert!(
        pointwise >= margin_i * kd * (1.0 - 1e-9),
        "{pointwise} < {margin_i} x {kd}"
    );
    // (ii) and (iii) as check-gains finds them.
    assert_eq!(chk["ii"]["holds"], Value::Bool(true));
    let rel = chk["iii"]["relative_margin"].as_f64().unwrap();
    let claimed = one["margins"]["iii"][0].as_f64().unwrap();
    assert!(
        (rel - claimed).abs() < 1e-9 && rel >= 0.001,
        "{rel} vs {claimed}"
    );
}

#[test]
fn tune_rejects_options_out_of_range() {
    for (opt, val, says) in [
        ("--margin", "1.5", "--margin"),
        ("--horizon", "0", "--horizon"),
        ("--torque-limit", "0", "--torque-limit"),
        ("--budget", "0", "--budget"),
        ("--quantile", "0", "--quantile"),
        ("--margin-iii", "nan", "--margin-iii"),
    ] {
        let e = run_err(&["tune", "rotary-pendulum", &format!("{opt}={val}")]);
        assert!(e.contains(says), "{opt} {val}: {e}");
    }
    let e = run_err(&["tune", "rotary-pendulum", "--x0", "0,10,0,0"]);
    assert!(e.contains("domain"), "{e}");
}

#[test]
fn tune_says_when_iii_cannot_have_the_margin_asked() {
    // From 0.1 rad off the bottom at rest (the default start, --spread 0: every start is x0),
    // no gain set gives (iii) the default 5%: at most 1 - ((1 + cos 0.1) / 2)^2 = 0.499%.
    // Asked for explicitly, the 5% is refused; by default tune takes half the ceiling.
    let e = run_err(&[
        "tune",
        "reaction-wheel",
        "--controller",
        "level-set",
        "--switch",
        "box",
        "--keep-weights",
        "--horizon",
        "10",
        "--heuristic",
        "--budget",
        "1",
        "--spread",
        "0",
        "--margin-iii",
        "0.05",
    ]);
    assert!(
        e.contains("cannot have a margin of 0.05") && e.contains("at most 0.00499"),
        "{e}"
    );
    let e = run_err(&[
        "tune",
        "acrobot",
        "--controller",
        "level-set",
        "--heuristic",
        "--gains",
        "kp=1 kd=1 kc=1 ke=1",
    ]);
    assert!(e.contains("--heuristic") && e.contains("--gains"), "{e}");
}

#[test]
fn tune_heuristic_starts_from_the_scales_even_when_the_description_has_gains() {
    let js = run_tune_json(&[
        "tune",
        "acrobot",
        "--controller",
        "level-set",
        "--switch",
        "box",
        "--keep-weights",
        "--horizon",
        "15",
        "--heuristic",
        "--budget",
        "1",
        "--spread",
        "0.01",
        "--margin-iii",
        "0.001",
        "--json",
    ]);
    let init = &js["initial"];
    assert_eq!(init["feasible"], Value::Bool(true), "{init}");
    // Ke = 1 / E_swing^2 with E_swing = 2 (m1 lc1 + m2 (l1 + lc2)) g = 49.05 J.
    let ke = init["gains"]["ke"].as_f64().unwrap();
    assert!((ke * 49.05f64.powi(2) - 1.0).abs() < 1e-9, "{ke}");
    // Not the description's Kd (0.01605).
    let kd = init["gains"]["kd"][0].as_f64().unwrap();
    assert!((kd - 0.01605).abs() > 1e-3, "{kd}");
}

#[test]
fn the_budget_covers_the_weight_scan_and_the_level_set_column_is_the_swings() {
    // Every scaling the LQR weight scan tries is one evaluation of --budget (issue 31, item
    // 8): 3 leaves the scan 2 (the set-up's own weights first) and the search 1.
    let js = run_tune_json(&[
        "tune",
        "rotary-pendulum",
        "--budget",
        "3",
        "--starts",
        "1",
        "--json",
    ]);
    assert_eq!(js["weight_scan_evaluations"], 2, "{js}");
    assert_eq!(js["evaluations"], 1, "{js}");
    let notes: Vec<&str> = js["notes"]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(Value::as_str)
        .collect();
    assert!(
        notes.iter().any(|n| n.contains("Q1 x 1e0, R x 1e0")
            && n.contains("of 2 scalings")
            && n.contains("the scan stopped at 2 scalings")),
        "{notes:?}"
    );
    // The "level set" column is the swing's (issue 31, item 14): never a time after the
    // catch's switch, when the linear law drives V down near the upright.
    for r in js["starts"].as_array().unwrap() {
        if let (Some(l), Some(c)) = (r["t_level_set"].as_f64(), r["t_caught"].as_f64()) {
            assert!(l <= c, "level set at {l} s after the catch at {c} s: {r}");
        }
    }
    // --budget 1 leaves the scan nothing: the weights are kept and the note says why.
    let one = run_tune_json(&[
        "tune",
        "rotary-pendulum",
        "--budget",
        "1",
        "--starts",
        "1",
        "--json",
    ]);
    assert_eq!(one["weight_scan_evaluations"], 0);
    assert!(one["notes"]
        .to_string()
        .contains("LQR weights kept as they are: --budget 1"));
}

/// The default starts (issue 27, item 4): x0 and Latin-hypercube points over the passive
/// angle +-0.1 rad and its rate +-0.1 rad/s around x0, the very points `sweep --samples`
/// draws over the region `tune` reports, for the same seed; `--perturbed` (or `--spread`) gives
/// back the earlier x0 and 8 perturbations.
#[test]
fn tune_starts_by_default_where_a_sweep_of_the_region_around_x0_starts() {
    let base = [
        "tune",
        "rotary-pendulum",
        "--switch",
        "box",
        "--keep-weights",
        "--budget",
        "1",
        "--horizon",
        "12",
        "--json",
    ];
    let js = run_tune_json(&[&base[..], &["--starts", "5", "--seed", "3"]].concat());
    let starts: Vec<Vec<f64>> = js["starts"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| {
            s["x0"]
                .as_array()
                .unwrap()
                .iter()
                .map(|v| v.as_f64().unwrap())
                .collect()
        })
        .collect();
    assert_eq!(starts.len(), 6, "{js}");
    let x0 = &starts[0];
    for s in &starts[1..] {
        // phi, theta, phi_dot, theta_dot: the arm's angle and rate stay at x0's.
        assert_eq!((s[0], s[2]), (x0[0], x0[2]), "{s:?}");
        assert!((s[1] - x0[1]).abs() <= 0.1 + 1e-12, "{s:?}");
        assert!((s[3] - x0[3]).abs() <= 0.1 + 1e-12, "{s:?}");
    }
    let over = js["starts_design"]["over"].as_str().unwrap().to_string();
    let dir = std::env::temp_dir().join(format!("tune-region-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let out = dir.to_str().unwrap();
    let sweep = std::process::Command::new(env!("CARGO_BIN_EXE_underactuated"))
        .args([
            "sweep",
            "rotary-pendulum",
            "--switch",
            "box",
            "--over",
            over.as_str(),
            "--samples",
            "5",
            "--seed",
            "3",
            "--t-end",
            "0.01",
            "--threads",
            "1",
            "--out",
            out,
        ])
        .output()
        .unwrap();
    assert!(sweep.status.success(), "{sweep:?}");
    let csv = std::fs::read_to_string(dir.join("runs.csv")).unwrap();
    let mut rows = csv.lines();
    let head: Vec<&str> = rows.next().unwrap().split(',').collect();
    let col = |name: &str| head.iter().position(|h| *h == name).unwrap();
    let (a, r) = (col("theta"), col("theta_dot"));
    let swept: Vec<(f64, f64)> = rows
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            (f[a].parse().unwrap(), f[r].parse().unwrap())
        })
        .collect();
    let tuned: Vec<(f64, f64)> = starts[1..].iter().map(|s| (s[1], s[3])).collect();
    // The printed axes round their ends to 12 decimals (`-1.52`, not `-1.5200000000000002`),
    // so the sweep of that text draws the same points to within an ulp or two of them.
    assert_eq!(
        tuned.len(),
        swept.len(),
        "tune's starts are not sweep's over {over}"
    );
    for (t, w) in tuned.iter().zip(&swept) {
        let close = (t.0 - w.0).abs() <= 1e-12 && (t.1 - w.1).abs() <= 1e-12;
        assert!(
            close,
            "tune's starts {tuned:?} are not sweep's {swept:?} over {over}"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);

    let old = run_tune_json(&[&base[..], &["--perturbed"]].concat());
    assert_eq!(old["starts"].as_array().unwrap().len(), 9, "{old}");
    assert_eq!(old["starts_design"]["over"], Value::Null);
    let spread = run_tune_json(&[&base[..], &["--spread", "0.01"]].concat());
    assert_eq!(spread["starts"].as_array().unwrap().len(), 9);
    assert!(spread["starts_design"]["text"]
        .as_str()
        .unwrap()
        .contains("8 perturbations of 0.01"));
}
