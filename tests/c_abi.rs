//! The C ABI (capi/): the loop of capi/examples/loop.c, compiled with the system's C compiler
//! against the checked-in header and the cdylib, and the same loop in Python's ctypes
//! (capi/examples/ctypes_loop.py), each run on the rotary pendulum from hanging at rest at
//! 1 kHz through the ABI's controller and plant, reproduce `underactuated simulate --rig ...
//! --rig-log` of the same options bit for bit: the same time and torques at every sample, the
//! same modes. And a C program's bad calls, refused with their messages.
//!
//! Here rather than in capi/tests/ because it needs both the binary (`CARGO_BIN_EXE_*` is
//! given to this package's tests only) and the cdylib: `underactuated-capi` is a
//! dev-dependency of this package, so cargo builds `libunderactuated_capi.so` into this test's
//! own `deps/` folder before the test runs (a path dependency's cdylib has no hash in its
//! name). Nothing is skipped: a missing library, C compiler or `python3` fails the test with
//! what is missing.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

const OPTIONS: &str = "--from-rest --rig \"rate=1000 encoder=2048 delay=1\" --t-end 20";

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("ua-capi-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The folder of the capi cdylib that cargo built for this test (the test binary's `deps/`).
fn lib_dir() -> PathBuf {
    let exe = std::env::current_exe().unwrap();
    let deps = exe.parent().unwrap().to_path_buf();
    let so = deps.join("libunderactuated_capi.so");
    assert!(
        so.is_file(),
        "{} is missing: cargo builds it for this test through the dev-dependency on \
         underactuated-capi (Cargo.toml); was the test binary moved out of its target folder?",
        so.display()
    );
    deps
}

/// Compiles the C file `src` into `exe` against the checked-in header and the cdylib in
/// `lib` (found at run time through the rpath), with every warning an error.
fn compile_c(src: &Path, exe: &Path, lib: &Path) {
    let cc = std::env::var("CC").unwrap_or_else(|_| "cc".into());
    let mut build = Command::new(&cc);
    build
        .args(["-std=c99", "-Wall", "-Wextra", "-Werror"])
        .arg(src)
        .arg("-I")
        .arg(root().join("capi/include"))
        .arg("-L")
        .arg(lib)
        .arg(format!("-Wl,-rpath,{}", lib.display()))
        .arg("-lunderactuated_capi")
        .arg("-o")
        .arg(exe);
    output(build);
}

/// `(t, torques, mode name)` per sample of a rig log.
fn log_rows(text: &str) -> Vec<(f64, Vec<f64>, String)> {
    let mut lines = text.lines().skip_while(|l| l.starts_with('#'));
    assert_eq!(lines.next(), Some("t,q1_1,q2,u_1,mode,brake"));
    lines
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            (
                f[0].parse().unwrap(),
                vec![f[3].parse().unwrap()],
                f[4].to_string(),
            )
        })
        .collect()
}

const MODES: [&str; 5] = ["swing", "excite", "braking", "caught", "fault"];

/// `(t, torques, mode name, return code)` per line of the loops' output.
fn loop_rows(text: &str) -> Vec<(f64, Vec<f64>, String, i32)> {
    text.lines()
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            let mode: usize = f[2].parse().unwrap();
            (
                f[0].parse().unwrap(),
                vec![f[1].parse().unwrap()],
                MODES[mode].to_string(),
                f[3].parse().unwrap(),
            )
        })
        .collect()
}

/// Every sample the same to the bit (time, torques) and the same mode.
fn assert_same(what: &str, log: &[(f64, Vec<f64>, String)], out: &[(f64, Vec<f64>, String, i32)]) {
    assert_eq!(log.len(), out.len(), "{what}: samples");
    for (k, (a, b)) in log.iter().zip(out).enumerate() {
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(a.0.to_bits(), b.0.to_bits(), "{what}: t at sample {k}");
        assert_eq!(
            bits(&a.1),
            bits(&b.1),
            "{what}: torques at sample {k} (t = {}): {:?} against {:?}",
            a.0,
            a.1,
            b.1
        );
        assert_eq!(a.2, b.2, "{what}: mode at sample {k} (t = {})", a.0);
    }
}

/// The rig log of `simulate rotary-pendulum OPTIONS`.
fn simulated(d: &Path) -> Vec<(f64, Vec<f64>, String)> {
    let log = d.join("log.csv");
    let mut args = vec!["simulate", "rotary-pendulum"];
    let words = shlex::split(OPTIONS).unwrap();
    args.extend(words.iter().map(String::as_str));
    args.extend(["--json", "--rig-log", log.to_str().unwrap()]);
    let run = common::run_json(&args);
    assert!(run["t_caught"].as_f64().is_some(), "{run}");
    log_rows(&std::fs::read_to_string(&log).unwrap())
}

/// The stdout of `cmd`, which must run (a missing program fails with its name) and succeed.
fn output(mut cmd: Command) -> String {
    let out = cmd.output().unwrap_or_else(|e| {
        panic!(
            "{cmd:?} could not be run ({e}): this test needs a C compiler (`cc`, or $CC) and \
             python3 on the PATH"
        )
    });
    assert!(
        out.status.success(),
        "{cmd:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

#[test]
fn the_c_loop_and_the_ctypes_loop_reproduce_the_simulated_rig_bit_for_bit() {
    let d = dir("loop");
    let log = simulated(&d);
    let lib = lib_dir();
    let samples = log.len().to_string();

    let exe = d.join("loop");
    compile_c(&root().join("capi/examples/loop.c"), &exe, &lib);
    let mut run = Command::new(&exe);
    run.current_dir(root())
        .args(["rotary-pendulum", OPTIONS, &samples]);
    let c = loop_rows(&output(run));
    assert_same("C", &log, &c);
    // From rest: excited, swung up with brakings (return code 1), caught.
    assert!(c.iter().any(|r| r.3 == 1), "no braking asked for");
    assert_eq!(c.last().unwrap().2, "caught");

    let mut py = Command::new("python3");
    py.current_dir(root())
        .arg(root().join("capi/examples/ctypes_loop.py"))
        .arg(lib.join("libunderactuated_capi.so"))
        .args(["rotary-pendulum", OPTIONS, &samples]);
    let p = loop_rows(&output(py));
    assert_same("ctypes", &log, &p);
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn the_c_abi_refuses_with_a_message_and_survives_null() {
    let d = dir("errors");
    let lib = lib_dir();
    let src = d.join("errors.c");
    std::fs::write(
        &src,
        r#"
#include <stdio.h>
#include <string.h>
#include "underactuated.h"
int main(void) {
    char err[256];
    double q[2] = {0, -1.5707963267948966}, u[1] = {7};
    int mode = -7;
    if (ua_controller_new("no-such-system", "", err, sizeof err)) return 10;
    printf("unknown: %s\n", err);
    if (ua_controller_new("rotary-pendulum", "--torque-limit -3", err, sizeof err)) return 11;
    printf("bad option: %s\n", err);
    if (ua_controller_new("rotary-pendulum", "--rig \"rate=1000", err, sizeof err)) return 12;
    printf("quote: %s\n", err);
    if (ua_controller_new(NULL, NULL, NULL, 0)) return 13;
    char tiny[4];
    if (ua_controller_new("no-such-system", "", tiny, sizeof tiny)) return 14;
    printf("tiny: [%s] %zu\n", tiny, strlen(tiny));
    /* NULL objects. */
    if (ua_controller_reset(NULL, 0, q) != UA_ERR_NULL) return 20;
    if (ua_controller_update(NULL, 0, q, u, &mode) != UA_ERR_NULL) return 21;
    if (ua_controller_fault(NULL, err, sizeof err) != UA_ERR_NULL) return 22;
    if (ua_plant_step(NULL, 0.001, u, q, NULL) != UA_ERR_NULL) return 23;
    if (ua_controller_active(NULL) != UA_ERR_NULL) return 24;
    ua_controller_free(NULL);
    ua_plant_free(NULL);
    ua_controller *c = ua_controller_new("rotary-pendulum", "--switch box --rig \"rate=1000 encoder=2048\"", err, sizeof err);
    if (!c) { printf("%s\n", err); return 30; }
    if (ua_controller_update(c, 0, NULL, u, &mode) != UA_ERR_NULL) return 31;
    ua_controller_fault(c, err, sizeof err);
    printf("null q: %s\n", err);
    if (ua_controller_reset(c, 0, q) != UA_OK) return 32;
    if (ua_controller_update(c, 0.001, q, u, NULL) < 0) return 33;
    /* A NaN reading is a latched fault with its text; the torque is the safe command. */
    double bad[2] = {0, 0.0 / 0.0};
    if (ua_controller_update(c, 0.002, bad, u, &mode) != UA_FAULT) return 34;
    if (mode != UA_MODE_FAULT || u[0] != 0.0) return 35;
    int len = ua_controller_fault(c, err, sizeof err);
    printf("fault: %s (%d)\n", err, len);
    if (ua_controller_update(c, 0.003, q, u, &mode) != UA_FAULT) return 36;
    if (ua_controller_reset(c, 1.0, q) != UA_OK || ua_controller_fault(c, err, sizeof err) != 0) return 37;
    ua_plant *p = ua_plant_new("rotary-pendulum", "--switch box", err, sizeof err);
    if (!p) { printf("%s\n", err); return 40; }
    double nan_u[1] = {0.0 / 0.0};
    if (ua_plant_step(p, 0.001, nan_u, q, NULL) != UA_ERR_ARG) return 41;
    ua_plant_error(p, err, sizeof err);
    printf("plant: %s\n", err);
    if (ua_plant_step(p, -1, u, q, NULL) != UA_ERR_ARG) return 42;
    ua_plant_free(p);
    ua_controller_free(c);
    return 0;
}
"#,
    )
    .unwrap();
    let exe = d.join("errors");
    compile_c(&src, &exe, &lib);
    let mut run = Command::new(&exe);
    run.current_dir(root());
    let text = output(run);
    for want in [
        "unknown: unknown system `no-such-system`",
        "bad option: --torque-limit",
        "quote: options:",
        "tiny: [unk] 3",
        "null q: ua_controller_update: q is NULL",
        "fault: non-finite at t = 0.002000 s: joint 1: the reading NaN is not finite",
        "plant: ua_plant_step: u = NaN",
    ] {
        assert!(text.contains(want), "missing `{want}` in:\n{text}");
    }
    let _ = std::fs::remove_dir_all(&d);
}
