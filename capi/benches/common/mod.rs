//! The readings the benchmark (benches/capi.rs) and the latency example
//! (examples/latency.rs) feed to two copies of one controller, one through the C ABI and one
//! through the Rust trait it wraps: the rotary pendulum from hanging at rest on a
//! 2048-count, 1 kHz rig with one sample of delay, 20 s of the closed loop through the ABI's
//! plant.

use std::ffi::{c_char, CString};
use std::hint::black_box;
use underactuated_capi::*;
use underactuated_cli::embed;

/// The options of both controllers and of the plant.
pub const OPTIONS: &str = "--from-rest --rig \"rate=1000 encoder=2048 delay=1\"";
const SYSTEM: &str = "rotary-pendulum";
const SAMPLES: usize = 20_000;

/// `ua_controller_new(SYSTEM, OPTIONS)`, or a panic with the message.
fn abi_controller() -> *mut ua_controller {
    let (sys, opts) = (
        CString::new(SYSTEM).unwrap(),
        CString::new(OPTIONS).unwrap(),
    );
    let mut err = [0 as c_char; 1024];
    // SAFETY: valid strings and buffer.
    let c = unsafe { ua_controller_new(sys.as_ptr(), opts.as_ptr(), err.as_mut_ptr(), err.len()) };
    assert!(!c.is_null(), "{:?}", err.map(|b| b as u8 as char));
    c
}

/// The readings of the closed loop through the ABI: `(t, q)` per sample.
fn readings() -> Vec<(f64, [f64; 2])> {
    let (sys, opts) = (
        CString::new(SYSTEM).unwrap(),
        CString::new(OPTIONS).unwrap(),
    );
    let c = abi_controller();
    let mut err = [0 as c_char; 1024];
    // SAFETY: valid strings, buffers of the controller's and plant's lengths; both freed below.
    unsafe {
        let p = ua_plant_new(sys.as_ptr(), opts.as_ptr(), err.as_mut_ptr(), err.len());
        assert!(!p.is_null(), "the plant of {OPTIONS}");
        let dt = ua_controller_period(c);
        let (mut q, mut qd, mut u) = ([0.0; 2], [0.0; 2], [0.0; 1]);
        let mut in_flight = ([0.0; 1], UA_OK);
        ua_plant_read(p, q.as_mut_ptr(), qd.as_mut_ptr());
        ua_controller_reset(c, 0.0, q.as_ptr());
        let mut out = Vec::with_capacity(SAMPLES);
        for k in 0..SAMPLES {
            let t = k as f64 * dt;
            out.push((t, q));
            let rc = ua_controller_update(c, t, q.as_ptr(), u.as_mut_ptr(), std::ptr::null_mut());
            assert!(rc >= 0, "the loop faulted at t = {t}");
            // The rig's one sample of delay: the command of the previous sample acts now.
            let acting = std::mem::replace(&mut in_flight, (u, rc));
            ua_plant_brake(p, (acting.1 == UA_BRAKE) as i32);
            let rc = ua_plant_step(p, dt, acting.0.as_ptr(), q.as_mut_ptr(), qd.as_mut_ptr());
            assert_eq!(rc, UA_OK);
        }
        ua_plant_free(p);
        ua_controller_free(c);
        out
    }
}

/// Two copies of the controller, through the ABI and through Rust, and the readings they
/// are fed in turn (each reset at the start of every pass over them).
pub struct Both {
    abi: *mut ua_controller,
    rust: Box<dyn embed::DynController>,
    data: Vec<(f64, [f64; 2])>,
    u: [f64; 1],
}

impl Both {
    /// Designs both controllers and records the readings (several seconds).
    pub fn new() -> Self {
        let s = embed::resolve(&systems::REGISTRY, SYSTEM).unwrap();
        let words = embed::split_options(OPTIONS).unwrap();
        let words: Vec<&str> = words.iter().map(String::as_str).collect();
        let rust = embed::controller(&s, &words).unwrap();
        Self {
            abi: abi_controller(),
            rust,
            data: readings(),
            u: [0.0],
        }
    }

    /// Sample `k` (cycling) through `ua_controller_update`.
    pub fn abi(&mut self, k: usize) {
        let (t, q) = self.data[k % self.data.len()];
        // SAFETY: a live controller and arrays of its lengths.
        unsafe {
            if k.is_multiple_of(self.data.len()) {
                ua_controller_reset(self.abi, t, q.as_ptr());
            }
            black_box(ua_controller_update(
                self.abi,
                t,
                q.as_ptr(),
                self.u.as_mut_ptr(),
                std::ptr::null_mut(),
            ));
        }
    }

    /// Sample `k` (cycling) through `DynController::update`.
    pub fn rust(&mut self, k: usize) {
        let (t, q) = self.data[k % self.data.len()];
        if k.is_multiple_of(self.data.len()) {
            self.rust.reset(t, &q, None).unwrap();
        }
        let _ = black_box(self.rust.update(t, &q, &mut self.u));
    }
}

impl Drop for Both {
    fn drop(&mut self) {
        // SAFETY: made by ua_controller_new, freed once.
        unsafe { ua_controller_free(self.abi) };
    }
}
