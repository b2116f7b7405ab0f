//! Sweeps of the generated rotary pendulum: deterministic across threads and shards, merge
//! equals the unsharded run, resume after a torn write, 0% mismatch equals none, the heat
//! map's shape and labels.

use controller::*;
use dynamics_api::System;
use nalgebra::DMatrix;
use serde_json::json;
use std::path::{Path, PathBuf};
use sweep::spec::{self, Design};
use sweep::{maps, store, Plan, RunOptions};
use systems::RotaryPendulum;

fn plan(over: &str, mismatch: &str) -> Plan<1> {
    let s = RotaryPendulum::default();
    let d = s.defaults().unwrap();
    let ls = LevelSet::new(Gains::from_defaults(&d).unwrap(), d.energy_target).unwrap();
    let k = DMatrix::from_row_slice(1, 4, &[-1.4, 20.23, -1.14, 1.98]);
    let law = LinearLaw::from_gain(&s, d.upright_q1, d.upright_q2, k).unwrap();
    let rule = SwitchRule::paper(d.upright_q2);
    let mut cfg = Config::new(SwingLaw::LevelSet(ls), 15.0);
    cfg.catch = Some(Catch {
        law,
        rule: rule.clone(),
    });
    let axes = spec::parse_axes(s.info(), over, false).unwrap();
    let fl = FantoniLozano::new(ls, ls.gains.kc.as_slice()).unwrap();
    Plan {
        starts: spec::points(&axes, Design::Grid, 1),
        axes,
        laws: vec![
            ("level-set".into(), SwingLaw::LevelSet(ls)),
            ("fantoni-lozano".into(), SwingLaw::FantoniLozano(fl)),
        ],
        x0: State::from(
            d.initial_state
                .expect("the description gives an initial state"),
        ),
        cfg,
        rule: Some(rule),
        mismatch: spec::parse_mismatch(s.info(), mismatch).unwrap(),
        noise: None,
        seed: 1,
    }
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("sweep-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn go(p: &Plan<1>, dir: &Path, threads: usize, shard: (usize, usize)) {
    let manifest = json!({"runs": p.total(), "shard": [shard.0, shard.1], "axes": [["theta", 4], ["theta_dot", 3]]});
    let opts = RunOptions {
        threads,
        shard,
        resume: false,
        chunk: 5,
        progress: &|_, _| {},
    };
    sweep::run(p, &RotaryPendulum::default(), &manifest, dir, &opts).unwrap();
}

fn read(dir: &Path, f: &str) -> String {
    std::fs::read_to_string(dir.join(f)).unwrap()
}

const OVER: &str = "theta=-2.0:-1.2:4 theta_dot=-1:1:3";

#[test]
fn threads_shards_and_merge_give_the_same_files() {
    let p = plan(OVER, "");
    let (a, b) = (tmp("t1"), tmp("t2"));
    go(&p, &a, 1, (0, 1));
    go(&p, &b, 2, (0, 1));
    for f in ["runs.csv", "summary.json"] {
        assert_eq!(read(&a, f), read(&b, f), "{f}");
    }
    let runs = read(&a, "runs.csv");
    assert_eq!(runs.lines().count(), 1 + 4 * 3 * 2);
    assert!(runs
        .lines()
        .next()
        .unwrap()
        .starts_with("index,law,theta,theta_dot,outcome,"));
    assert!(runs.contains(",caught,"), "{runs}");
    let shards: Vec<PathBuf> = (0..3).map(|k| tmp(&format!("s{k}"))).collect();
    for (k, d) in shards.iter().enumerate() {
        go(&p, d, 2, (k, 3));
    }
    let m = tmp("merged");
    let refs: Vec<&Path> = shards.iter().map(PathBuf::as_path).collect();
    // An incomplete set of shards is refused.
    assert!(sweep::merge(&m, &refs[..2]).is_err());
    sweep::merge(&m, &refs).unwrap();
    for f in ["runs.csv", "summary.json"] {
        assert_eq!(read(&a, f), read(&m, f), "{f}");
    }
    // Summary keys and the heat map's data.
    let s: serde_json::Value = serde_json::from_str(&read(&a, "summary.json")).unwrap();
    let ls = &s["laws"]["level-set"];
    assert_eq!(ls["runs"], 12);
    let w = ls["wilson95"].as_array().unwrap();
    assert!(w[0].as_f64().unwrap() <= ls["success_rate"].as_f64().unwrap());
    let t = store::Table::read(&a.join("runs.csv")).unwrap();
    let hm = maps::heat_maps(&t, &[("theta".into(), 4), ("theta_dot".into(), 3)]);
    assert_eq!(hm.len(), 2);
    assert_eq!(
        (hm[0].law.as_str(), hm[1].law.as_str()),
        ("level-set", "fantoni-lozano")
    );
    assert_eq!(
        (hm[0].x_label.as_str(), hm[0].y_label.as_str()),
        ("theta", "theta_dot")
    );
    assert_eq!(
        hm[0].xs,
        vec![-2.0, -2.0 + 0.8 / 3.0, -2.0 + 1.6 / 3.0, -1.2]
    );
    assert_eq!(hm[0].ys, vec![-1.0, 0.0, 1.0]);
    assert_eq!(hm[0].cells.len(), 3);
    assert!(hm[0].cells.iter().all(|r| r.len() == 4));
    // Cell (ix = 1, iy = 2) is run index (1 * 3 + 2) * 2 = 10.
    let row10 = &t.rows[10];
    assert_eq!(row10[0], "10");
    match &hm[0].cells[2][1] {
        maps::Cell::Caught(tc) => {
            assert_eq!(row10[4], "caught");
            assert_eq!(*tc, row10[6].parse::<f64>().unwrap());
        }
        maps::Cell::Failed(k) => assert_eq!(*k, row10[4]),
    }
    for d in [a, b, m].iter().chain(&shards) {
        let _ = std::fs::remove_dir_all(d);
    }
}

#[test]
fn resume_after_a_torn_write_completes_without_loss() {
    let p = plan(OVER, "");
    let (a, b) = (tmp("full"), tmp("torn"));
    go(&p, &a, 2, (0, 1));
    go(&p, &b, 2, (0, 1));
    // Cut runs.csv in the middle of row 9 (as a kill -9 during a write leaves it).
    let runs = read(&b, "runs.csv");
    let cut = runs.match_indices('\n').nth(9).unwrap().0 + 5;
    std::fs::write(b.join("runs.csv"), &runs[..cut]).unwrap();
    // The kill came while chunk 5..9 was being written: its checksums were not yet appended.
    let sums = read(&b, "runs.sums");
    std::fs::write(
        b.join("runs.sums"),
        sums.lines().next().unwrap().to_string() + "\n",
    )
    .unwrap();
    std::fs::remove_file(b.join("summary.json")).unwrap();
    let manifest =
        json!({"runs": p.total(), "shard": [0, 1], "axes": [["theta", 4], ["theta_dot", 3]]});
    let mut opts = RunOptions {
        threads: 1,
        shard: (0, 1),
        resume: false,
        chunk: 5,
        progress: &|_, _| {},
    };
    // Without --resume the directory is refused.
    assert!(sweep::run(&p, &RotaryPendulum::default(), &manifest, &b, &opts).is_err());
    opts.resume = true;
    let done = sweep::run(&p, &RotaryPendulum::default(), &manifest, &b, &opts).unwrap();
    assert_eq!(
        done,
        24 - 5,
        "rows 0..4 were kept, the chunk of rows 5..9 was torn"
    );
    assert_eq!(read(&a, "runs.csv"), read(&b, "runs.csv"));
    assert_eq!(read(&a, "summary.json"), read(&b, "summary.json"));
    // Resuming with other options is refused.
    let other = json!({"runs": 1, "shard": [0, 1]});
    assert!(sweep::run(&p, &RotaryPendulum::default(), &other, &b, &opts).is_err());
    let _ = std::fs::remove_dir_all(a);
    let _ = std::fs::remove_dir_all(b);
}

#[test]
fn zero_mismatch_gives_the_same_rows_as_none_and_a_real_one_differs() {
    let model = RotaryPendulum::default();
    let none = plan(OVER, "");
    let zero = plan(OVER, "gamma4=0%");
    let ten = plan(OVER, "gamma4=+10%");
    assert_eq!(ten.mismatch[0].1, 0.119 * 1.1);
    let rows = |p: &Plan<1>| {
        (0..p.total())
            .map(|i| sweep::run_one(p, &model, i))
            .collect::<Vec<_>>()
    };
    assert_eq!(rows(&none), rows(&zero));
    assert_ne!(rows(&none), rows(&ten));
    // A parameter axis acts on the plant.
    let p = plan("gamma4=-10%:10%:3", "");
    assert_eq!(p.starts[0][0], 0.119 * 0.9);
    let r = rows(&p);
    // The outcome columns (after index, law and the axis value).
    let tail = |s: &str| s.splitn(4, ',').nth(3).unwrap().to_string();
    let nominal = rows(&plan("theta=-1.42:-1.42:1", ""));
    // The middle value is the nominal one up to rounding, so the plant is a rebuilt system
    // (the simulator's exact event path): the same numbers to 1e-8.
    let (a, b) = (tail(&r[2]), tail(&nominal[0]));
    for (x, y) in a.split(',').zip(b.split(',')) {
        match (x.parse::<f64>(), y.parse::<f64>()) {
            (Ok(x), Ok(y)) => assert!((x - y).abs() <= 1e-8 * y.abs().max(1e-3), "{a} vs {b}"),
            _ => assert_eq!(x, y),
        }
    }
    assert_ne!(tail(&r[0]), tail(&r[2]));
}

#[test]
fn bad_specifications_are_clear_errors() {
    let info = RotaryPendulum::default().info();
    let e = spec::parse_axes(info, "thta=0:1:3", false)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("unknown name `thta`") && e.contains("theta_dot") && e.contains("gamma1"),
        "{e}"
    );
    let e = spec::parse_axes(info, "theta=0:1", false)
        .unwrap_err()
        .to_string();
    assert!(e.contains("from:to:points"), "{e}");
    assert!(spec::parse_axes(info, "theta=0:1", true).is_ok());
    let e = spec::parse_axes(info, "theta=0:1:3 theta=1:2:2", false)
        .unwrap_err()
        .to_string();
    assert!(e.contains("twice"), "{e}");
    let e = spec::parse_mismatch(info, "theta=+10%")
        .unwrap_err()
        .to_string();
    assert!(e.contains("not a parameter"), "{e}");
    let e = spec::parse_axes(info, "theta=a:1:3", false)
        .unwrap_err()
        .to_string();
    assert!(e.contains("`a` is not a number"), "{e}");
    assert!(sweep::parse_shard("3/3").is_err() && sweep::parse_shard("1/4").unwrap() == (1, 4));
}

#[test]
fn latin_hypercube_fills_every_stratum_once_per_axis() {
    let info = RotaryPendulum::default().info();
    let axes = spec::parse_axes(info, "theta=-3:0 theta_dot=-2:2", true).unwrap();
    let n = 50;
    let pts = spec::points(&axes, Design::LatinHypercube { n }, 9);
    assert_eq!(
        pts,
        spec::points(&axes, Design::LatinHypercube { n }, 9),
        "seeded"
    );
    assert_ne!(pts, spec::points(&axes, Design::LatinHypercube { n }, 10));
    for (j, a) in axes.iter().enumerate() {
        let mut strata: Vec<usize> = pts
            .iter()
            .map(|p| (((p[j] - a.from) / (a.to - a.from)) * n as f64).floor() as usize)
            .collect();
        strata.sort();
        assert_eq!(strata, (0..n).collect::<Vec<_>>());
    }
}
