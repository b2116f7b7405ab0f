//! Builds the CasADi shim when the `casadi` feature is on; does nothing otherwise.
fn main() {
    println!("cargo:rerun-if-changed=build.rs");
}
