//! The build-script front end's choices: `only` picks descriptions by stem, and `std(false)`
//! generates code for a `#![no_std]` crate (no `System::parameters`, which returns a `Vec`,
//! and no registry, which needs the erased systems). `rt-demo` builds that code without
//! `std` (rt-demo/tests/no_panic.rs).

use std::path::PathBuf;

fn out(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("dg-config-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn files(d: &PathBuf) -> Vec<String> {
    let mut f: Vec<String> = std::fs::read_dir(d)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    f.sort();
    f
}

#[test]
fn only_and_no_std_generate_the_chosen_systems_without_allocation_or_registry() {
    let descriptions = std::path::Path::new("../systems/descriptions");
    let no_std = out("no-std");
    let g = dynamics_gen::Config::new()
        .rerun_if_changed(false)
        .out_dir(&no_std)
        .only(["rotary-pendulum", "tiptoebot"])
        .std(false)
        .compile_dir(descriptions)
        .unwrap();
    assert_eq!(files(&no_std), ["rotary_pendulum.rs", "tiptoebot.rs"]);
    let with_std = out("std");
    let h = dynamics_gen::Config::new()
        .rerun_if_changed(false)
        .out_dir(&with_std)
        .only(["tiptoebot"])
        .compile_dir(descriptions)
        .unwrap();
    assert_eq!(files(&with_std), ["systems.rs", "tiptoebot.rs"]);

    for code in g.iter().map(|g| &g.code) {
        assert!(!code.contains("fn parameters"), "{code}");
        assert!(
            !code.contains("Vec<") && !code.contains("vec!["),
            "allocates"
        );
    }
    // The same file but for that one method.
    let std_code = &h[0].code;
    let start = std_code
        .find("    fn parameters(&self) -> Vec<f64> {")
        .expect("the method with std");
    let end = start + std_code[start..].find("\n    }\n").unwrap() + "\n    }\n".len();
    let without = format!("{}{}", &std_code[..start], &std_code[end..]);
    assert_eq!(without, g[1].code);
    let _ = std::fs::remove_dir_all(no_std);
    let _ = std::fs::remove_dir_all(with_std);
}
