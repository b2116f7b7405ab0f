//! `plot-tradeoff`: draws the committed trade-off CSV, and says what is wrong with a bad one.

use std::process::Command;

fn run_err(args: &[&str]) -> String {
    let out = Command::new(env!("CARGO_BIN_EXE_underactuated"))
        .args(args)
        .output()
        .unwrap();
    assert!(!out.status.success(), "{args:?} should fail");
    String::from_utf8(out.stderr).unwrap()
}

fn dir(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("plot-tradeoff-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn plot_tradeoff_draws_the_committed_csv() {
    let out = dir("ok");
    let csv = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/scripts/tradeoff/tiptoebot.csv"
    );
    let st = Command::new(env!("CARGO_BIN_EXE_underactuated"))
        .args(["plot-tradeoff", csv, "--out"])
        .arg(&out)
        .status()
        .unwrap();
    assert!(st.success());
    let svg = std::fs::read_to_string(out.join("tradeoff.svg")).unwrap();
    assert!(
        svg.contains("starts caught") && svg.contains("torque limit"),
        "svg"
    );
    assert!(std::fs::metadata(out.join("tradeoff.png")).unwrap().len() > 1000);
}

#[test]
fn plot_tradeoff_rejects_a_csv_without_its_columns() {
    let d = dir("bad");
    let bad = d.join("bad.csv");
    std::fs::write(&bad, "limit_n_m,margin_iii\n7,-4\n").unwrap();
    let e = run_err(&[
        "plot-tradeoff",
        bad.to_str().unwrap(),
        "--out",
        d.to_str().unwrap(),
    ]);
    assert!(e.contains("no column `x0_caught_s`"), "{e}");
    std::fs::write(
        &bad,
        "limit_n_m,margin_iii,x0_caught_s,caught_of_9\nseven,-4,NA,0\n",
    )
    .unwrap();
    let e = run_err(&[
        "plot-tradeoff",
        bad.to_str().unwrap(),
        "--out",
        d.to_str().unwrap(),
    ]);
    assert!(e.contains("`seven` is not a number"), "{e}");
}

/// `jq @csv` quotes its fields and the gains hold commas: a quoted field before the columns
/// read must not shift them (a plain split on commas would read `19.76 kd=3.194` as the limit).
#[test]
fn plot_tradeoff_reads_quoted_fields_with_commas() {
    let d = dir("quoted");
    let csv = d.join("quoted.csv");
    std::fs::write(
        &csv,
        "gains,limit_n_m,margin_iii,x0_caught_s,caught_of_9\n\
         \"kp=25.86,19.76 kd=3.194,0.8814\",\"7\",\"-4\",\"NA\",0\n\
         \"kp=29.85,15.02 kd=4.963,1.042\",\"11\",\"-4\",3.41,8\n",
    )
    .unwrap();
    let st = Command::new(env!("CARGO_BIN_EXE_underactuated"))
        .args(["plot-tradeoff", csv.to_str().unwrap(), "--out"])
        .arg(&d)
        .status()
        .unwrap();
    assert!(st.success());
    assert!(std::fs::metadata(d.join("tradeoff.png")).unwrap().len() > 1000);
}
