//! Generates the rotary pendulum and the tiptoebot from their descriptions, as
//! `systems/build.rs` does, for a `no_std` crate: the one method of the generated `System`
//! impl that allocates (`parameters`, a `Vec`, with `dynamics-api`'s `std` feature only) is
//! left out, so the trait's default stands in when `std` is on and nothing needs it when it
//! is off.
use std::path::Path;

/// The descriptions (in `systems/descriptions/`) and the files generated from them.
const SYSTEMS: [(&str, &str); 2] = [
    ("rotary-pendulum.toml", "rotary_pendulum.rs"),
    ("tiptoebot.toml", "tiptoebot.rs"),
];

fn main() {
    let dir = Path::new(&std::env::var("OUT_DIR").expect("cargo sets OUT_DIR")).to_path_buf();
    for (file, generated_name) in SYSTEMS {
        let desc = Path::new("../systems/descriptions").join(file);
        println!("cargo:rerun-if-changed={}", desc.display());
        let generated = match dynamics_gen::generate_file(&desc) {
            Ok(g) => g,
            Err(e) => {
                eprintln!("{e}");
                std::process::exit(1);
            }
        };
        let code = without_parameters(&generated.code).unwrap_or_else(|| {
            eprintln!(
                "rt-demo: the code generated from {} has no `fn parameters` of the expected shape",
                desc.display()
            );
            std::process::exit(1);
        });
        let out = dir.join(generated_name);
        if let Err(e) = std::fs::write(&out, code) {
            eprintln!("rt-demo: cannot write {}: {e}", out.display());
            std::process::exit(1);
        }
    }
}

/// `code` without the method `fn parameters(&self) -> Vec<f64> { .. }` (from its first line
/// to the closing brace at its indentation).
fn without_parameters(code: &str) -> Option<String> {
    let start = code.find("    fn parameters(&self) -> Vec<f64> {")?;
    let end = start + code[start..].find("\n    }\n")? + "\n    }\n".len();
    Some(format!("{}{}", &code[..start], &code[end..]))
}
