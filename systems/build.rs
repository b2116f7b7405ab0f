//! Generates one module per description in `descriptions/`.
fn main() {
    let dir = std::path::Path::new("descriptions");
    if let Err(e) = dynamics_gen::Config::new().compile_dir(dir) {
        eprintln!("{e}");
        std::process::exit(1);
    }
}
