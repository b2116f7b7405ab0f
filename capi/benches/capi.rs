//! `ua_controller_update` through the C ABI against the Rust update it wraps
//! (`DynController::update` of the embedding layer, the same controller behind a trait
//! object), in one process on the same readings (benches/common: 20 s of the rotary
//! pendulum's 1 kHz loop from hanging at rest, cycled). The tail of 10^6 single calls:
//! examples/latency.rs.
//!
//! `cargo bench -p underactuated-capi --bench capi`; the medians are in
//! `target/criterion/update/{rust,c_abi}/new/estimates.json`.

mod common;

use criterion::Criterion;

fn main() {
    println!("options: {}", common::OPTIONS);
    let mut both = common::Both::new();
    let mut c = Criterion::default().configure_from_args();
    let mut g = c.benchmark_group("update");
    let mut k = 0usize;
    g.bench_function("rust", |b| {
        b.iter(|| {
            both.rust(k);
            k += 1;
        })
    });
    k = 0;
    g.bench_function("c_abi", |b| {
        b.iter(|| {
            both.abi(k);
            k += 1;
        })
    });
    g.finish();
    c.final_summary();
}
