//! Prints the operation counts and generation times of description files:
//! `cargo run -p dynamics-gen --example opcounts -- systems/descriptions/*.toml`.
fn main() {
    for arg in std::env::args().skip(1) {
        match dynamics_gen::generate_file(std::path::Path::new(&arg)) {
            Ok(g) => {
                let t = g
                    .stats
                    .function("terms")
                    .map_or((0.0, 0), |f| (f.ops_before, f.ops_after));
                println!(
                    "{:<16} terms: {:>9.0} ops before CSE, {:>6} after; {:>4} constants; parse {:?} derive {:?} emit {:?}",
                    g.model.cli_name, t.0, t.1, g.stats.precomputed, g.timings.parse, g.timings.derive, g.timings.emit
                );
            }
            Err(e) => eprintln!("{e}"),
        }
    }
}
