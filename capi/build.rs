//! Generates the C header into `OUT_DIR/underactuated.h` with cbindgen (tests/header.rs
//! compares it with the checked-in `include/underactuated.h`; nothing tracked is written here).

fn main() {
    let dir = std::env::var("CARGO_MANIFEST_DIR").expect("cargo sets CARGO_MANIFEST_DIR");
    let out = std::env::var("OUT_DIR").expect("cargo sets OUT_DIR");
    println!("cargo:rerun-if-changed=src/lib.rs");
    println!("cargo:rerun-if-changed=cbindgen.toml");
    let config = cbindgen::Config::from_file(format!("{dir}/cbindgen.toml"))
        .expect("capi/cbindgen.toml is a valid cbindgen configuration");
    cbindgen::Builder::new()
        .with_src(format!("{dir}/src/lib.rs"))
        .with_config(config)
        .generate()
        .expect("cbindgen generates the header from capi/src/lib.rs")
        .write_to_file(format!("{out}/underactuated.h"));
}
