//! Builds the CasADi shim when the `casadi` feature is on; does nothing otherwise.
//!
//! CasADi is found through `CASADI_DIR` (the `casadi` directory of the PyPI wheel, holding
//! `libcasadi.so` and `include/`), or else by asking `python3` (or `$PYTHON`) where its
//! `casadi` package lives.
fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    if std::env::var_os("CARGO_FEATURE_CASADI").is_some() {
        #[cfg(feature = "casadi")]
        casadi::build();
    }
}

#[cfg(feature = "casadi")]
mod casadi {
    use std::path::{Path, PathBuf};
    use std::process::Command;

    const HOW_TO_INSTALL: &str =
        "install the pinned wheel with `python3 -m pip install casadi==3.8.2` \
         (or run .ci/casadi, which unpacks it under /opt/casadi-3.8.2), or point CASADI_DIR at the \
         wheel's `casadi` directory (the one holding libcasadi.so and include/)";

    fn fail(why: &str) -> ! {
        eprintln!(
            "error: the `casadi` feature of dynamics-gen needs CasADi 3.8.2, but {why}.\n\
             To fix: {HOW_TO_INSTALL}."
        );
        std::process::exit(1);
    }

    fn find() -> PathBuf {
        if let Some(dir) = std::env::var_os("CASADI_DIR") {
            let dir = PathBuf::from(dir);
            check(&dir, "CASADI_DIR");
            return dir;
        }
        let python = std::env::var("PYTHON").unwrap_or_else(|_| "python3".to_string());
        let out = Command::new(&python)
            .args([
                "-c",
                "import casadi, os; print(os.path.dirname(casadi.__file__))",
            ])
            .output();
        match out {
            Ok(out) if out.status.success() => {
                let dir = PathBuf::from(String::from_utf8_lossy(&out.stdout).trim());
                check(&dir, &format!("the casadi package of {python}"));
                dir
            }
            _ => fail(&format!(
                "CASADI_DIR is not set and `{python}` has no `casadi` package"
            )),
        }
    }

    fn check(dir: &Path, from: &str) {
        for needed in ["libcasadi.so", "include/casadi/casadi.hpp"] {
            if !dir.join(needed).exists() {
                fail(&format!("{} (from {from}) has no {needed}", dir.display()));
            }
        }
    }

    pub fn build() {
        println!("cargo:rerun-if-env-changed=CASADI_DIR");
        println!("cargo:rerun-if-env-changed=PYTHON");
        println!("cargo:rerun-if-changed=shim/casadi_shim.cpp");
        println!("cargo:rerun-if-changed=shim/casadi_shim.h");
        let dir = find();
        let dir = dir.canonicalize().unwrap_or(dir);
        let include = dir.join("include");

        cc::Build::new()
            .cpp(true)
            .std("c++17")
            .file("shim/casadi_shim.cpp")
            .flag(format!("-isystem{}", include.display()))
            .define("CASADI_SNPRINTF", "snprintf")
            .define("CASADI_WITH_THREADSAFE_SYMBOLICS", None)
            .define("CASADI_WITH_THREAD", None)
            .define(
                "CASADI_SHIM_PLUGIN_DIR",
                format!("\"{}\"", dir.display()).as_str(),
            )
            .compile("casadi_shim");

        // Link through symlinks inside OUT_DIR: cargo puts link-search directories that lie in
        // the target directory on LD_LIBRARY_PATH for dependents' build scripts, tests and runs.
        let out = PathBuf::from(std::env::var_os("OUT_DIR").expect("cargo sets OUT_DIR"));
        let libdir = out.join("casadi-lib");
        std::fs::create_dir_all(&libdir)
            .unwrap_or_else(|e| fail(&format!("{} cannot be created ({e})", libdir.display())));
        for name in ["libcasadi.so", "libcasadi.so.3.7"] {
            let target = dir.join(name);
            let link = libdir.join(name);
            let _ = std::fs::remove_file(&link);
            if target.exists() {
                std::os::unix::fs::symlink(&target, &link).unwrap_or_else(|e| {
                    fail(&format!("{} cannot be linked ({e})", link.display()))
                });
            }
        }
        println!("cargo:rustc-link-search=native={}", libdir.display());
        println!("cargo:rustc-link-lib=dylib=casadi");
        println!("cargo:rustc-link-arg=-Wl,-rpath,{}", dir.display());
        println!("cargo:libdir={}", dir.display());
        println!("cargo:include={}", include.display());
    }
}
