//! Generates the rotary pendulum from its description, as `systems/build.rs` does, for a
//! `no_std` crate: the one method of the generated `System` impl that allocates
//! (`parameters`, a `Vec`, with `dynamics-api`'s `std` feature only) is left out, so the
//! trait's default stands in when `std` is on and nothing needs it when it is off.
use std::path::Path;

fn main() {
    let desc = Path::new("../systems/descriptions/rotary-pendulum.toml");
    println!("cargo:rerun-if-changed={}", desc.display());
    let generated = match dynamics_gen::generate_file(desc) {
        Ok(g) => g,
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(1);
        }
    };
    let code = without_parameters(&generated.code).unwrap_or_else(|| {
        eprintln!("rt-demo: the generated code has no `fn parameters` of the expected shape");
        std::process::exit(1);
    });
    let out = Path::new(&std::env::var("OUT_DIR").expect("cargo sets OUT_DIR"))
        .join("rotary_pendulum.rs");
    if let Err(e) = std::fs::write(&out, code) {
        eprintln!("rt-demo: cannot write {}: {e}", out.display());
        std::process::exit(1);
    }
}

/// `code` without the method `fn parameters(&self) -> Vec<f64> { .. }` (from its first line
/// to the closing brace at its indentation).
fn without_parameters(code: &str) -> Option<String> {
    let start = code.find("    fn parameters(&self) -> Vec<f64> {")?;
    let end = start + code[start..].find("\n    }\n")? + "\n    }\n".len();
    Some(format!("{}{}", &code[..start], &code[end..]))
}
