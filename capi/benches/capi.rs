//! `ua_controller_update` through the C ABI against the Rust update it wraps
//! (`DynController::update` of the embedding layer, the same controller behind a trait
//! object), in one process on the same readings: the rotary pendulum from hanging at rest on a
//! 2048-count, 1 kHz rig (the readings of 20 s of the closed loop through the ABI's plant,
//! cycled, with a reset at each cycle's start). Then the tail: 10^6 single calls of each,
//! timed one by one, their 50th, 99th, 99.99th percentiles and the worst.
//!
//! `cargo bench -p underactuated-capi --bench capi`

use criterion::Criterion;
use std::ffi::CString;
use std::hint::black_box;
use std::time::Instant;
use underactuated_capi::*;
use underactuated_cli::embed;

const OPTIONS: &str = "--from-rest --rig \"rate=1000 encoder=2048 delay=1\"";
const SAMPLES: usize = 20_000;

/// The readings of the closed loop through the ABI: `(t, q)` per sample.
fn readings() -> Vec<(f64, [f64; 2])> {
    let (sys, opts) = (
        CString::new("rotary-pendulum").unwrap(),
        CString::new(OPTIONS).unwrap(),
    );
    let mut err = [0 as std::ffi::c_char; 1024];
    // SAFETY: valid strings and buffers; the objects are freed below.
    unsafe {
        let c = ua_controller_new(sys.as_ptr(), opts.as_ptr(), err.as_mut_ptr(), err.len());
        let p = ua_plant_new(sys.as_ptr(), opts.as_ptr(), err.as_mut_ptr(), err.len());
        assert!(
            !c.is_null() && !p.is_null(),
            "the controller and plant of {OPTIONS}"
        );
        let dt = ua_controller_period(c);
        let (mut q, mut qd, mut u, mut prev) = ([0.0; 2], [0.0; 2], [0.0; 1], ([0.0; 1], 0));
        ua_plant_read(p, q.as_mut_ptr(), qd.as_mut_ptr());
        ua_controller_reset(c, 0.0, q.as_ptr());
        let mut out = Vec::with_capacity(SAMPLES);
        for k in 0..SAMPLES {
            let t = k as f64 * dt;
            out.push((t, q));
            let rc = ua_controller_update(c, t, q.as_ptr(), u.as_mut_ptr(), std::ptr::null_mut());
            assert!(rc >= 0, "the loop faulted at t = {t}");
            // The rig's one sample of delay.
            let acting = prev;
            prev = (u, rc);
            ua_plant_brake(p, (acting.1 == UA_BRAKE) as i32);
            assert_eq!(
                ua_plant_step(p, dt, acting.0.as_ptr(), q.as_mut_ptr(), qd.as_mut_ptr()),
                UA_OK
            );
        }
        ua_plant_free(p);
        ua_controller_free(c);
        out
    }
}

/// One call of each kind per `call(k)`, cycling the readings.
struct Both {
    abi: *mut ua_controller,
    rust: Box<dyn embed::DynController>,
    data: Vec<(f64, [f64; 2])>,
}

impl Both {
    fn new() -> Self {
        let data = readings();
        let (sys, opts) = (
            CString::new("rotary-pendulum").unwrap(),
            CString::new(OPTIONS).unwrap(),
        );
        let mut err = [0 as std::ffi::c_char; 1024];
        // SAFETY: valid strings and buffer.
        let abi =
            unsafe { ua_controller_new(sys.as_ptr(), opts.as_ptr(), err.as_mut_ptr(), err.len()) };
        assert!(!abi.is_null());
        let s = embed::resolve(&systems::REGISTRY, "rotary-pendulum").unwrap();
        let words = embed::split_options(OPTIONS).unwrap();
        let words: Vec<&str> = words.iter().map(String::as_str).collect();
        let rust = embed::controller(&s, &words).unwrap();
        Self { abi, rust, data }
    }

    fn abi(&mut self, k: usize, u: &mut [f64; 1]) {
        let (t, q) = self.data[k % self.data.len()];
        // SAFETY: a live controller and arrays of its sizes.
        unsafe {
            if k.is_multiple_of(self.data.len()) {
                ua_controller_reset(self.abi, t, q.as_ptr());
            }
            black_box(ua_controller_update(
                self.abi,
                t,
                q.as_ptr(),
                u.as_mut_ptr(),
                std::ptr::null_mut(),
            ));
        }
    }

    fn rust(&mut self, k: usize, u: &mut [f64; 1]) {
        let (t, q) = self.data[k % self.data.len()];
        if k.is_multiple_of(self.data.len()) {
            self.rust.reset(t, &q, None).unwrap();
        }
        let _ = black_box(self.rust.update(t, &q, u));
    }
}

/// `(p50, p99, p99.99, max)` in microseconds of `n` single calls.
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
    let mut both = Both::new();
    let mut c = Criterion::default().configure_from_args();
    let mut g = c.benchmark_group("update");
    let mut u = [0.0; 1];
    let mut k = 0usize;
    g.bench_function("rust", |b| {
        b.iter(|| {
            both.rust(k, &mut u);
            k += 1;
        })
    });
    k = 0;
    g.bench_function("c_abi", |b| {
        b.iter(|| {
            both.abi(k, &mut u);
            k += 1;
        })
    });
    g.finish();
    c.final_summary();
    let n = 1_000_000;
    let r = tail(n, |k| both.rust(k, &mut u));
    let a = tail(n, |k| both.abi(k, &mut u));
    println!("10^6 single calls (us): p50, p99, p99.99, max");
    println!("  rust   {:.3} {:.3} {:.3} {:.3}", r[0], r[1], r[2], r[3]);
    println!("  c_abi  {:.3} {:.3} {:.3} {:.3}", a[0], a[1], a[2], a[3]);
    // SAFETY: made by ua_controller_new, freed once.
    unsafe { ua_controller_free(both.abi) };
}
