//! The latency of single `ua_controller_update` calls through the C ABI, and of the Rust
//! `DynController::update` it wraps, on the same readings (benches/common): 10^6 calls of
//! each, every one timed with `std::time::Instant`; prints the median, the 99th and 99.99th
//! percentiles and the worst, in microseconds, and the timer's own cost (an empty call).
//! A measurement, not a test: the figures depend on the machine and its load.
//!
//! `cargo run --release -p underactuated-capi --example latency [CALLS]`

#[path = "../benches/common/mod.rs"]
mod common;

use std::time::Instant;

/// `(p50, p99, p99.99, max)` in microseconds of `n` single calls of `f(k)`.
fn tail(n: usize, mut f: impl FnMut(usize)) -> [f64; 4] {
    let mut ns = Vec::with_capacity(n);
    for k in 0..n {
        let t0 = Instant::now();
        f(k);
        ns.push(t0.elapsed().as_nanos() as f64);
    }
    ns.sort_by(f64::total_cmp);
    let at = |p: f64| ns[((p * n as f64) as usize).min(n - 1)] / 1e3;
    [at(0.5), at(0.99), at(0.9999), ns[n - 1] / 1e3]
}

fn main() {
    let n: usize = match std::env::args().nth(1) {
        None => 1_000_000,
        Some(a) => a.parse().unwrap_or_else(|_| {
            eprintln!("latency: CALLS must be a count, not `{a}`");
            std::process::exit(2)
        }),
    };
    if n == 0 {
        eprintln!("latency: CALLS must be at least 1");
        std::process::exit(2);
    }
    let mut both = common::Both::new();
    // Warm both up over one pass of the readings.
    for k in 0..20_000 {
        both.rust(k);
        both.abi(k);
    }
    let timer = tail(n, |k| {
        std::hint::black_box(k);
    });
    let rust = tail(n, |k| both.rust(k));
    let abi = tail(n, |k| both.abi(k));
    println!("{n} single calls, options {} (us):", common::OPTIONS);
    println!("           p50     p99  p99.99   worst");
    for (name, r) in [("timer", timer), ("rust", rust), ("c_abi", abi)] {
        println!(
            "{name:>6} {:7.3} {:7.3} {:7.3} {:7.3}",
            r[0], r[1], r[2], r[3]
        );
    }
}
