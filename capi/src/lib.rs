//! The C ABI: the real-time controller and the simulator's plant of any linked system (or a
//! description file's), for a loop in C, C++, a Simulink S-function, a ROS 2 controller or
//! Python's `ctypes` (docs/guide/deploy.md). The header `include/underactuated.h` is generated
//! from this file by cbindgen (build.rs).
//!
//! A thin layer over the command line's embedding layer (`underactuated_cli::embed`): a
//! system's name or a description file's path, and the command line's words in one string
//! (split as a shell splits them), give the same controller and plant as `underactuated
//! simulate` builds for those words. Every function takes NULL for any pointer without
//! crashing (a NULL object is [`UA_ERR_NULL`]), never unwinds into C (a panic is caught and
//! returned as [`UA_ERR_INTERNAL`], its text kept for [`ua_controller_fault`]), and writes
//! no output unless it succeeds. Arrays follow the state's order: `q` and `qdot` hold
//! `q1.., q2` ([`ua_controller_joints`] values), `u` one torque per active joint
//! ([`ua_controller_active`] values). An object is used by one thread at a time.
#![allow(non_camel_case_types)]

use std::ffi::{c_char, c_int, CStr};
use std::panic::{catch_unwind, AssertUnwindSafe};
use underactuated_cli::embed::{self, DynController, DynPlant};

/// Success.
pub const UA_OK: c_int = 0;
/// `ua_controller_update`: success, and the brake is asked for (the ideal brake's jump now,
/// or a real brake engaged and held while this is returned).
pub const UA_BRAKE: c_int = 1;
/// The controller has latched a fault (or the call was refused): `ua_controller_fault` says
/// why; the outputs hold the safe command (zero torque).
pub const UA_FAULT: c_int = -1;
/// A NULL object or array where one is needed.
pub const UA_ERR_NULL: c_int = -2;
/// A bad argument (a length, a time step, a value out of range); the text says which.
pub const UA_ERR_ARG: c_int = -3;
/// An internal error (a panic, caught before it reached C); the text says where.
pub const UA_ERR_INTERNAL: c_int = -4;

/// Mode: the swing-up law.
pub const UA_MODE_SWING: c_int = 0;
/// Mode: the excitation that leaves a resting equilibrium.
pub const UA_MODE_EXCITE: c_int = 1;
/// Mode: a real brake engaged, motor torque zero.
pub const UA_MODE_BRAKING: c_int = 2;
/// Mode: the linear law at the top.
pub const UA_MODE_CAUGHT: c_int = 3;
/// Mode: a fault latched (the safe command).
pub const UA_MODE_FAULT: c_int = 4;

/// The real-time controller (opaque).
pub struct ua_controller {
    inner: Box<dyn DynController>,
    /// The last refused call's or caught panic's text.
    error: Option<String>,
}

/// The simulator's plant (opaque).
pub struct ua_plant {
    inner: Box<dyn DynPlant>,
    /// The last refused call's text.
    error: Option<String>,
}

/// What the two opaque objects share: the length of `u`, and the text of the last refusal.
trait Object {
    /// Active joints of the object's system.
    fn n_active(&self) -> usize;
    /// The last refused call's (or caught panic's) text.
    fn error(&mut self) -> &mut Option<String>;
}

impl Object for ua_controller {
    fn n_active(&self) -> usize {
        self.inner.n_active()
    }
    fn error(&mut self) -> &mut Option<String> {
        &mut self.error
    }
}

impl Object for ua_plant {
    fn n_active(&self) -> usize {
        self.inner.n_active()
    }
    fn error(&mut self) -> &mut Option<String> {
        &mut self.error
    }
}

/// Runs `f`, turning a panic into its message.
fn guard<T>(f: impl FnOnce() -> T) -> Result<T, String> {
    catch_unwind(AssertUnwindSafe(f)).map_err(|p| {
        let what = p
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| p.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "a panic".into());
        format!("internal error (please report it): {what}")
    })
}

/// Copies `msg` into the C buffer `buf` of `len` bytes, cut at a character boundary and
/// NUL-terminated; nothing when `buf` is NULL or `len` is 0.
///
/// # Safety
/// `buf` is NULL or points to `len` writable bytes.
unsafe fn write_text(msg: &str, buf: *mut c_char, len: usize) {
    if buf.is_null() || len == 0 {
        return;
    }
    let mut n = msg.len().min(len - 1);
    while !msg.is_char_boundary(n) {
        n -= 1;
    }
    // SAFETY: `buf` has `len > n` bytes (the caller's contract); the regions do not overlap.
    unsafe {
        std::ptr::copy_nonoverlapping(msg.as_ptr(), buf.cast::<u8>(), n);
        *buf.add(n) = 0;
    }
}

/// [`write_text`], returning the full text's length in bytes (as a `c_int`, saturated).
///
/// # Safety
/// As [`write_text`].
unsafe fn report(text: &str, buf: *mut c_char, len: usize) -> c_int {
    // SAFETY: the caller's contract.
    unsafe { write_text(text, buf, len) };
    text.len().min(c_int::MAX as usize) as c_int
}

/// The Rust string of a C string argument.
///
/// # Safety
/// `s` is NULL or a NUL-terminated string.
unsafe fn arg<'a>(what: &str, s: *const c_char) -> Result<&'a str, String> {
    if s.is_null() {
        return Err(format!("{what} is NULL"));
    }
    // SAFETY: non-NULL and NUL-terminated (the caller's contract).
    unsafe { CStr::from_ptr(s) }
        .to_str()
        .map_err(|_| format!("{what} is not UTF-8"))
}

/// The system and the words of `options`.
///
/// # Safety
/// As [`arg`], for both.
unsafe fn resolve(
    system: *const c_char,
    options: *const c_char,
) -> Result<(dynamics_api::AnySystem, Vec<String>), String> {
    // SAFETY: forwarded from the caller.
    let (name, opts) = unsafe { (arg("system", system)?, arg("options", options)?) };
    let words = embed::split_options(opts).map_err(|e| format!("options: {e:#}"))?;
    let sys = embed::resolve(&systems::REGISTRY, name).map_err(|e| format!("{e:#}"))?;
    Ok((sys, words))
}

/// A new object of `system` under `options` from the embedding layer's constructor `make`
/// (boxed, with no error), or NULL with the message in `err`.
///
/// # Safety
/// The pointers as for [`ua_controller_new`].
unsafe fn build<T, B: ?Sized>(
    system: *const c_char,
    options: *const c_char,
    err: *mut c_char,
    err_len: usize,
    make: fn(&dynamics_api::AnySystem, &[&str]) -> anyhow::Result<Box<B>>,
    wrap: fn(Box<B>) -> T,
) -> *mut T {
    let made = guard(|| {
        // SAFETY: forwarded from the caller.
        let (sys, words) = unsafe { resolve(system, options)? };
        let words: Vec<&str> = words.iter().map(String::as_str).collect();
        make(&sys, &words).map_err(|e| format!("{e:#}"))
    });
    let (obj, msg) = match made {
        Ok(Ok(inner)) => (Box::into_raw(Box::new(wrap(inner))), String::new()),
        Ok(Err(msg)) | Err(msg) => (std::ptr::null_mut(), msg),
    };
    // SAFETY: `err` as the caller gave it.
    unsafe { write_text(&msg, err, err_len) };
    obj
}

/// Frees an object made by [`build`] (NULL is ignored).
///
/// # Safety
/// `p` is NULL or from [`build`], not used after this.
unsafe fn free<T>(p: *mut T) {
    if !p.is_null() {
        // SAFETY: made by `Box::into_raw` in `build`, freed once (the caller's contract).
        let _ = guard(|| drop(unsafe { Box::from_raw(p) }));
    }
}

/// The active joints of an object, or [`UA_ERR_NULL`].
///
/// # Safety
/// `p` is NULL or a live object.
unsafe fn active<T: Object>(p: *const T) -> c_int {
    // SAFETY: the caller's contract.
    match unsafe { p.as_ref() } {
        Some(o) => o.n_active() as c_int,
        None => UA_ERR_NULL,
    }
}

/// Records a refused call's text and returns `code`.
fn refuse(o: &mut impl Object, code: c_int, msg: String) -> c_int {
    *o.error() = Some(msg);
    code
}

/// The return code of a guarded call's outcome `r` of the function `what`: `ok` of its
/// value (the refusal forgotten), or the refusal recorded.
fn outcome<T, E: std::fmt::Display>(
    o: &mut impl Object,
    what: &str,
    r: Result<Result<T, E>, String>,
    ok: impl FnOnce(T) -> c_int,
) -> c_int {
    match r {
        Ok(Ok(v)) => {
            *o.error() = None;
            ok(v)
        }
        Ok(Err(e)) => refuse(o, UA_ERR_ARG, format!("{what}: {e}")),
        Err(msg) => refuse(o, UA_ERR_INTERNAL, msg),
    }
}

/// A new controller of `system` (a linked system's name, or a description file's path) under
/// `options`, the words of `underactuated simulate` in one string (for example
/// `--torque-limit 0.3 --rig "rate=1000 encoder=2048"`; "" for the defaults). On any error
/// returns NULL with the message in `err` (`err_len` bytes, NUL-terminated, cut to fit; `err`
/// may be NULL). Design (the gains, the LQR, the basin estimate) happens here and may take
/// seconds; the updates then allocate nothing.
///
/// # Safety
/// `system` and `options` are NULL or NUL-terminated strings; `err` is NULL or points to
/// `err_len` writable bytes.
#[no_mangle]
pub unsafe extern "C" fn ua_controller_new(
    system: *const c_char,
    options: *const c_char,
    err: *mut c_char,
    err_len: usize,
) -> *mut ua_controller {
    // SAFETY: forwarded from the caller.
    unsafe {
        build(system, options, err, err_len, embed::controller, |inner| {
            ua_controller { inner, error: None }
        })
    }
}

/// Frees a controller (NULL is ignored).
///
/// # Safety
/// `c` is NULL or a controller from [`ua_controller_new`], not used after this.
#[no_mangle]
pub unsafe extern "C" fn ua_controller_free(c: *mut ua_controller) {
    // SAFETY: the caller's contract.
    unsafe { free(c) }
}

/// Active joints of the controller's system (the length of `u`), or [`UA_ERR_NULL`].
///
/// # Safety
/// `c` is NULL or a live controller.
#[no_mangle]
pub unsafe extern "C" fn ua_controller_active(c: *const ua_controller) -> c_int {
    // SAFETY: the caller's contract.
    unsafe { active(c) }
}

/// Joints of the controller's system (the length of `q`: the active ones, then the passive
/// one), or [`UA_ERR_NULL`].
///
/// # Safety
/// `c` is NULL or a live controller.
#[no_mangle]
pub unsafe extern "C" fn ua_controller_joints(c: *const ua_controller) -> c_int {
    // SAFETY: the caller's contract.
    match unsafe { active(c) } {
        n if n >= 0 => n + 1,
        e => e,
    }
}

/// The sample period of the controller's rig (s), or 0 without a rig (NULL: 0).
///
/// # Safety
/// `c` is NULL or a live controller.
#[no_mangle]
pub unsafe extern "C" fn ua_controller_period(c: *const ua_controller) -> f64 {
    // SAFETY: the caller's contract.
    unsafe { c.as_ref() }
        .and_then(|c| c.inner.period())
        .unwrap_or(0.0)
}

/// Starts over at `t0` from the reading `q` (the encoder angles, [`ua_controller_joints`]
/// values), at rest: the swing mode, no fault, a fresh estimator. Returns [`UA_OK`], or a
/// negative code.
///
/// # Safety
/// `c` is NULL or a live controller; `q` is NULL or points to `ua_controller_joints(c)`
/// doubles.
#[no_mangle]
pub unsafe extern "C" fn ua_controller_reset(
    c: *mut ua_controller,
    t0: f64,
    q: *const f64,
) -> c_int {
    // SAFETY: the caller's contract.
    let Some(c) = (unsafe { c.as_mut() }) else {
        return UA_ERR_NULL;
    };
    if q.is_null() {
        return refuse(c, UA_ERR_NULL, "ua_controller_reset: q is NULL".into());
    }
    let n = c.inner.n_joints();
    // SAFETY: `q` points to `n` doubles (the caller's contract).
    let q = unsafe { std::slice::from_raw_parts(q, n) };
    let r = guard(|| c.inner.reset(t0, q, None));
    outcome(c, "ua_controller_reset", r, |()| UA_OK)
}

/// One sample: the encoder angles `q` at time `t` (s) in; the torques written to `u` (one per
/// active joint) and the mode (`UA_MODE_*`) to `mode` (may be NULL). The velocities are
/// estimated by the rig's estimator (a controller whose rig measures them takes
/// [`ua_controller_update_exact`]). Returns [`UA_OK`], [`UA_BRAKE`] when the brake is asked
/// for, or a negative code: [`UA_FAULT`] when the controller has latched a fault (the outputs
/// are then the safe command, zero torque; [`ua_controller_fault`] says why; it holds until
/// [`ua_controller_reset`]).
///
/// # Safety
/// `c` is NULL or a live controller; `q` is NULL or points to `ua_controller_joints(c)`
/// doubles, `u` to `ua_controller_active(c)` writable doubles, `mode` is NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn ua_controller_update(
    c: *mut ua_controller,
    t: f64,
    q: *const f64,
    u: *mut f64,
    mode: *mut c_int,
) -> c_int {
    // SAFETY: forwarded from the caller.
    unsafe { update("ua_controller_update", c, t, q, None, u, mode) }
}

/// [`ua_controller_update`] with the measured velocities `qdot` (`ua_controller_joints(c)`
/// values), for a rig with tachometers (`velocity=exact`, or no rig).
///
/// # Safety
/// As [`ua_controller_update`]; `qdot` is NULL or points to `ua_controller_joints(c)` doubles.
#[no_mangle]
pub unsafe extern "C" fn ua_controller_update_exact(
    c: *mut ua_controller,
    t: f64,
    q: *const f64,
    qdot: *const f64,
    u: *mut f64,
    mode: *mut c_int,
) -> c_int {
    // SAFETY: forwarded from the caller.
    unsafe { update("ua_controller_update_exact", c, t, q, Some(qdot), u, mode) }
}

/// The update behind both entry points (`qdot` None: estimated; Some: measured, not NULL).
///
/// # Safety
/// As [`ua_controller_update_exact`].
unsafe fn update(
    what: &str,
    c: *mut ua_controller,
    t: f64,
    q: *const f64,
    qdot: Option<*const f64>,
    u: *mut f64,
    mode: *mut c_int,
) -> c_int {
    // SAFETY: the caller's contract.
    let Some(c) = (unsafe { c.as_mut() }) else {
        return UA_ERR_NULL;
    };
    let null = [("q", q.is_null()), ("u", u.is_null())]
        .into_iter()
        .chain(qdot.map(|v| ("qdot", v.is_null())))
        .find(|w| w.1);
    if let Some((which, _)) = null {
        return refuse(c, UA_ERR_NULL, format!("{what}: {which} is NULL"));
    }
    let n = c.inner.n_active();
    // SAFETY: `q` (and `qdot`) point to `n + 1` doubles, `u` to `n` writable ones, and none
    // overlaps another (the caller's contract).
    let (q, qdot, u) = unsafe {
        (
            std::slice::from_raw_parts(q, n + 1),
            qdot.map(|v| std::slice::from_raw_parts(v, n + 1)),
            std::slice::from_raw_parts_mut(u, n),
        )
    };
    let r = guard(|| c.inner.step(t, q, qdot, u, None));
    outcome(c, what, r, |up| {
        if !mode.is_null() {
            // SAFETY: writable (the caller's contract).
            unsafe { *mode = up.mode.code() };
        }
        if up.mode == controller::ControlMode::Fault {
            UA_FAULT
        } else if up.brake || up.impulse {
            UA_BRAKE
        } else {
            UA_OK
        }
    })
}

/// Writes why the controller is faulted (or why its last call was refused) into `buf` (`len`
/// bytes, NUL-terminated, cut to fit; "" when neither), and returns the full text's length in
/// bytes (0 when there is none), or [`UA_ERR_NULL`] for a NULL controller.
///
/// # Safety
/// `c` is NULL or a live controller; `buf` is NULL or points to `len` writable bytes.
#[no_mangle]
pub unsafe extern "C" fn ua_controller_fault(
    c: *const ua_controller,
    buf: *mut c_char,
    len: usize,
) -> c_int {
    // SAFETY: the caller's contract.
    let Some(c) = (unsafe { c.as_ref() }) else {
        return UA_ERR_NULL;
    };
    let text = match guard(|| c.inner.fault().map(|f| f.to_string())) {
        Ok(Some(f)) => f,
        Ok(None) => c.error.clone().unwrap_or_default(),
        Err(msg) => msg,
    };
    // SAFETY: the caller's contract.
    unsafe { report(&text, buf, len) }
}

/// A new plant of `system` under `options` (as [`ua_controller_new`]): the simulator's model
/// of the system at the run's initial state (`--x0`, `--from-rest`, or the description's),
/// with the run's brake and dissipation, read through the rig's encoders. NULL and the
/// message in `err` on any error.
///
/// # Safety
/// As [`ua_controller_new`].
#[no_mangle]
pub unsafe extern "C" fn ua_plant_new(
    system: *const c_char,
    options: *const c_char,
    err: *mut c_char,
    err_len: usize,
) -> *mut ua_plant {
    // SAFETY: forwarded from the caller.
    unsafe {
        build(system, options, err, err_len, embed::plant, |inner| {
            ua_plant { inner, error: None }
        })
    }
}

/// Frees a plant (NULL is ignored).
///
/// # Safety
/// `p` is NULL or a plant from [`ua_plant_new`], not used after this.
#[no_mangle]
pub unsafe extern "C" fn ua_plant_free(p: *mut ua_plant) {
    // SAFETY: the caller's contract.
    unsafe { free(p) }
}

/// Active joints of the plant's system, or [`UA_ERR_NULL`].
///
/// # Safety
/// `p` is NULL or a live plant.
#[no_mangle]
pub unsafe extern "C" fn ua_plant_active(p: *const ua_plant) -> c_int {
    // SAFETY: the caller's contract.
    unsafe { active(p) }
}

/// Writes why the plant's last call was refused into `buf` (`len` bytes, NUL-terminated, cut
/// to fit; "" when it was not), and returns the full text's length in bytes, or
/// [`UA_ERR_NULL`] for a NULL plant.
///
/// # Safety
/// `p` is NULL or a live plant; `buf` is NULL or points to `len` writable bytes.
#[no_mangle]
pub unsafe extern "C" fn ua_plant_error(p: *const ua_plant, buf: *mut c_char, len: usize) -> c_int {
    // SAFETY: the caller's contract.
    match unsafe { p.as_ref() } {
        // SAFETY: the caller's contract.
        Some(p) => unsafe { report(p.error.as_deref().unwrap_or(""), buf, len) },
        None => UA_ERR_NULL,
    }
}

/// Copies a reading out to C.
///
/// # Safety
/// `q` points to `qq.len()` writable doubles; `qdot` is NULL or points to `vv.len()`.
unsafe fn copy_out(qq: &[f64], vv: &[f64], q: *mut f64, qdot: *mut f64) {
    // SAFETY: the caller's contract.
    unsafe {
        std::ptr::copy_nonoverlapping(qq.as_ptr(), q, qq.len());
        if !qdot.is_null() {
            std::ptr::copy_nonoverlapping(vv.as_ptr(), qdot, vv.len());
        }
    }
}

/// The plant's reading now: the encoder angles into `q` and the exact velocities into `qdot`
/// (each `ua_plant_active(p) + 1` doubles; `qdot` may be NULL). Returns [`UA_OK`] or a
/// negative code.
///
/// # Safety
/// `p` is NULL or a live plant; `q` is NULL or points to `ua_plant_active(p) + 1` writable
/// doubles, `qdot` likewise.
#[no_mangle]
pub unsafe extern "C" fn ua_plant_read(p: *mut ua_plant, q: *mut f64, qdot: *mut f64) -> c_int {
    // SAFETY: the caller's contract.
    let Some(p) = (unsafe { p.as_mut() }) else {
        return UA_ERR_NULL;
    };
    if q.is_null() {
        return refuse(p, UA_ERR_NULL, "ua_plant_read: q is NULL".into());
    }
    let n = p.inner.n_active() + 1;
    let (mut qq, mut vv) = (vec![0.0; n], vec![0.0; n]);
    let r = guard(|| p.inner.read(&mut qq, &mut vv));
    outcome(p, "ua_plant_read", r, |()| {
        // SAFETY: `q` (and `qdot`) point to `n` writable doubles (the caller's contract).
        unsafe { copy_out(&qq, &vv, q, qdot) };
        UA_OK
    })
}

/// Engages (`on` non-zero) or releases the plant's brake: with the ideal brake, `on` applies
/// its jump at once (the active joints stop); a real brake stays engaged until released.
/// Returns [`UA_OK`] or a negative code.
///
/// # Safety
/// `p` is NULL or a live plant.
#[no_mangle]
pub unsafe extern "C" fn ua_plant_brake(p: *mut ua_plant, on: c_int) -> c_int {
    // SAFETY: the caller's contract.
    let Some(p) = (unsafe { p.as_mut() }) else {
        return UA_ERR_NULL;
    };
    let r = guard(|| p.inner.set_brake(on != 0)).map(Ok::<(), String>);
    outcome(p, "ua_plant_brake", r, |()| UA_OK)
}

/// Integrates the plant `dt` seconds under the motor torques `u` (one per active joint), then
/// writes its reading: the encoder angles to `q`, the exact velocities to `qdot` (may be
/// NULL). Returns [`UA_OK`], or a negative code ([`UA_ERR_ARG`]: a `dt` not > 0, a torque not
/// finite, the integration failed; [`ua_plant_error`] says which), the outputs then untouched.
///
/// # Safety
/// `p` is NULL or a live plant; `u` is NULL or points to `ua_plant_active(p)` doubles, `q` to
/// `ua_plant_active(p) + 1` writable doubles, `qdot` is NULL or likewise.
#[no_mangle]
pub unsafe extern "C" fn ua_plant_step(
    p: *mut ua_plant,
    dt: f64,
    u: *const f64,
    q: *mut f64,
    qdot: *mut f64,
) -> c_int {
    // SAFETY: the caller's contract.
    let Some(p) = (unsafe { p.as_mut() }) else {
        return UA_ERR_NULL;
    };
    if u.is_null() || q.is_null() {
        let which = if u.is_null() { "u" } else { "q" };
        return refuse(p, UA_ERR_NULL, format!("ua_plant_step: {which} is NULL"));
    }
    let n = p.inner.n_active();
    let (mut qq, mut vv) = (vec![0.0; n + 1], vec![0.0; n + 1]);
    // SAFETY: `u` points to `n` doubles (the caller's contract).
    let u = unsafe { std::slice::from_raw_parts(u, n) };
    let r = guard(|| p.inner.step(dt, u, &mut qq, &mut vv));
    outcome(p, "ua_plant_step", r, |()| {
        // SAFETY: `q` (and `qdot`) point to `n + 1` writable doubles (the caller's contract).
        unsafe { copy_out(&qq, &vv, q, qdot) };
        UA_OK
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_panic_is_caught_and_becomes_its_message() {
        let hook = std::panic::take_hook();
        std::panic::set_hook(Box::new(|_| {}));
        let s: Result<(), _> = guard(|| panic!("the {} case", "formatted"));
        let r: Result<(), _> = guard(|| panic!("a literal"));
        let o: Result<(), _> = guard(|| std::panic::panic_any(7));
        std::panic::set_hook(hook);
        assert_eq!(
            s,
            Err("internal error (please report it): the formatted case".into())
        );
        assert_eq!(
            r,
            Err("internal error (please report it): a literal".into())
        );
        assert_eq!(o, Err("internal error (please report it): a panic".into()));
        assert_eq!(guard(|| 3), Ok(3));
    }
}
