//! No panic is reachable from the real-time core's `update`: `rt-demo` is built alone (so
//! `dynamics-api`, `nalgebra` and the core are `no_std`, with libm) as a `staticlib` with the
//! `rt-check` profile (panics abort, fat LTO, one codegen unit) and the `panic-check`
//! feature, whose panic handler calls `rt_demo_panic_is_reachable`, a symbol defined
//! nowhere; a C `main` that calls the entry points (`rt_demo_init`, `rt_demo_update`) is
//! then linked against it. The link succeeds only if the optimizer removed every path to
//! the panic handler. The same build with `panic-selftest`, which adds an entry point that
//! indexes out of bounds, must fail to link with that symbol: the check can fail.
//!
//! It does so for each system of [`SYSTEMS`] (the rotary pendulum, one active joint; the
//! tiptoebot, two), and prints the text size of each staticlib's Rust object (the core, the
//! generated system, the parts of libm and nalgebra they use), which docs/guide/deploy.md
//! reports, and checks it is under 200 KiB.
//!
//! Cost: one release build of the `no_std` tree into `target/rt-check` (about 1.5 min on two
//! cores from scratch), a rebuild of `rt-demo` alone per system and for the self-test, three
//! C links.

use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("rt-demo is in the workspace")
        .to_path_buf()
}

/// Builds the staticlib with `features`; its path, or cargo's error text.
fn build(features: &str) -> Result<PathBuf, String> {
    let target = root().join("target").join("rt-check");
    let out = Command::new(env!("CARGO"))
        .current_dir(root())
        .args(["rustc", "-p", "rt-demo", "--lib", "--profile", "rt-check"])
        .args(["--crate-type", "staticlib", "--features", features])
        .arg("--target-dir")
        .arg(&target)
        .env_remove("RUSTFLAGS")
        .output()
        .expect("cargo runs");
    if !out.status.success() {
        return Err(String::from_utf8_lossy(&out.stderr).into_owned());
    }
    Ok(target.join("rt-check").join("librt_demo.a"))
}

/// The systems whose images are checked: the feature that selects the entry points, the
/// C declarations and the calls of `main` (linked, never run).
const SYSTEMS: [(&str, &str, &str); 2] = [
    (
        "rotary pendulum",
        "",
        r#"struct cmd { double u; _Bool brake, impulse; int mode; };
extern size_t rt_demo_size(void);
extern void rt_demo_init(void *, const void *, double, double, double);
extern void rt_demo_update(void *, double, double, double, struct cmd *);
int run(int argc) {
    void *d = malloc(rt_demo_size());
    struct cmd c;
    if (argc > 10) rt_demo_init(d, NULL, 0.0, 0.0, 0.0);
    rt_demo_update(d, 0.001, 0.0, -1.5707963267948966, &c);
    free(d);
    return c.mode;
}"#,
    ),
    (
        "tiptoebot",
        "tiptoebot",
        r#"struct cmd { double u[2]; _Bool brake, impulse; int mode; };
extern size_t rt_tiptoe_size(void);
extern void rt_tiptoe_init(void *, const void *, double, const double *);
extern void rt_tiptoe_update(void *, double, const double *, struct cmd *);
int run(int argc) {
    void *d = malloc(rt_tiptoe_size());
    double q[3] = {0.0, 0.0, -1.5707963267948966};
    struct cmd c;
    if (argc > 10) rt_tiptoe_init(d, NULL, 0.0, q);
    rt_tiptoe_update(d, 0.001, q, &c);
    free(d);
    return c.mode;
}"#,
    ),
];

/// Links a C `main` calling `entries` (a [`SYSTEMS`] row's source) against `lib`; the
/// linker's error text.
fn link(lib: &Path, entries: &str, selftest: bool) -> Result<(), String> {
    let dir = std::env::temp_dir().join(format!(
        "rt-demo-link-{}-{selftest}-{}",
        std::process::id(),
        entries.len()
    ));
    std::fs::create_dir_all(&dir).unwrap();
    let extra = if selftest {
        "extern double rt_demo_reachable_panic(size_t);\n"
    } else {
        ""
    };
    let call = if selftest {
        "if (argc > 5) return (int)rt_demo_reachable_panic((size_t)argc);"
    } else {
        ""
    };
    let main = format!(
        r#"#include <stddef.h>
#include <stdlib.h>
{entries}
{extra}
int main(int argc, char **argv) {{
    (void)argv;
    {call}
    return run(argc);
}}
"#
    );
    let src = dir.join("main.c");
    std::fs::write(&src, main).unwrap();
    let out = Command::new("cc")
        .arg(&src)
        .arg(lib)
        .args(["-lm", "-o"])
        .arg(dir.join("main"))
        .output()
        .expect("a C compiler (cc) runs");
    let _ = std::fs::remove_dir_all(&dir);
    if out.status.success() {
        Ok(())
    } else {
        Err(String::from_utf8_lossy(&out.stderr).into_owned())
    }
}

/// Text bytes of the staticlib's Rust object (`size`'s first column on the `rt_demo` member).
fn rust_text(lib: &Path) -> usize {
    let out = Command::new("size").arg(lib).output().expect("size runs");
    let text = String::from_utf8_lossy(&out.stdout);
    let line = text
        .lines()
        .find(|l| l.contains("rt_demo") && !l.contains("compiler_builtins"))
        .unwrap_or_else(|| panic!("no rt_demo object in {text}"));
    println!("size {}:\n{text}", lib.display());
    line.split_whitespace()
        .next()
        .and_then(|t| t.parse().ok())
        .expect("size's text column")
}

#[test]
fn no_panic_is_reachable_from_the_cores_update_and_the_core_is_small() {
    for (name, feature, entries) in SYSTEMS {
        let features = format!("panic-check {feature}");
        let lib = build(&features).unwrap_or_else(|e| panic!("the no_std build fails:\n{e}"));
        link(&lib, entries, false)
            .unwrap_or_else(|e| panic!("{name}: a panic is reachable (or the link fails):\n{e}"));
        let text = rust_text(&lib);
        println!("the core's text for the {name}: {text} bytes");
        assert!(text < 200 * 1024, "{name}: {text} bytes");
    }

    // The check can fail: one reachable panic, and the link does.
    let lib = build("panic-check panic-selftest").unwrap_or_else(|e| panic!("{e}"));
    let err = link(&lib, SYSTEMS[0].2, true).expect_err("a reachable panic must fail the link");
    assert!(err.contains("rt_demo_panic_is_reachable"), "{err}");
}
