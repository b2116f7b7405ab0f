//! Bad input through the C ABI's functions (called from Rust, as C calls them): NULL
//! pointers, an unknown system, bad options, an error buffer too short, invalid readings.
//! Each is refused with a return code and a message that says what and where; none aborts.
//! The same functions through the cdylib from C: the root package's tests/c_abi.rs.

use std::ffi::{c_char, c_int, CStr, CString};
use std::ptr::{null, null_mut};
use underactuated_capi::*;

/// `ua_controller_new(system, options)` with a 512-byte error buffer: the object (maybe
/// NULL) and the buffer's text.
fn controller(system: &str, options: &str) -> (*mut ua_controller, String) {
    let (s, o) = (
        CString::new(system).unwrap(),
        CString::new(options).unwrap(),
    );
    let mut err = [1 as c_char; 512];
    // SAFETY: valid strings, a buffer of its length.
    let c = unsafe { ua_controller_new(s.as_ptr(), o.as_ptr(), err.as_mut_ptr(), err.len()) };
    (c, text(&err))
}

/// The NUL-terminated text of a buffer (which must hold a NUL).
fn text(buf: &[c_char]) -> String {
    assert!(buf.contains(&0), "the buffer is not NUL-terminated");
    // SAFETY: NUL-terminated within the buffer.
    unsafe { CStr::from_ptr(buf.as_ptr()) }
        .to_str()
        .expect("the message is UTF-8")
        .to_string()
}

/// The controller's fault or refusal text.
fn fault(c: *const ua_controller) -> String {
    let mut buf = [1 as c_char; 512];
    // SAFETY: a live controller, a buffer of its length.
    let n = unsafe { ua_controller_fault(c, buf.as_mut_ptr(), buf.len()) };
    let t = text(&buf);
    assert_eq!(n as usize, t.len(), "the returned length of `{t}`");
    t
}

fn plant_error(p: *const ua_plant) -> String {
    let mut buf = [1 as c_char; 512];
    // SAFETY: a live plant, a buffer of its length.
    unsafe { ua_plant_error(p, buf.as_mut_ptr(), buf.len()) };
    text(&buf)
}

#[test]
fn an_unknown_system_and_bad_options_are_null_with_the_message() {
    for (system, options, want) in [
        ("no-such-system", "", "unknown system `no-such-system`"),
        (
            "rotary-pendulum",
            "--torque-limt 1",
            "unexpected argument '--torque-limt'",
        ),
        ("rotary-pendulum", "--torque-limit -3", "--torque-limit"),
        (
            "rotary-pendulum",
            "--rig \"rate=1000 encodr=2048\"",
            "--rig, column 11: `encodr=2048`: unknown key",
        ),
        (
            "rotary-pendulum",
            "--rig \"rate=1000",
            "options: `--rig \"rate=1000`: an unclosed quote",
        ),
        ("/no/such/dir/x.toml", "", "x.toml"),
    ] {
        let (c, msg) = controller(system, options);
        assert!(c.is_null(), "{system} {options}: made");
        assert!(
            msg.contains(want),
            "{system} {options}: `{msg}` lacks `{want}`"
        );
        let (s, o) = (
            CString::new(system).unwrap(),
            CString::new(options).unwrap(),
        );
        let mut err = [1 as c_char; 512];
        // SAFETY: valid strings, a buffer of its length.
        let p = unsafe { ua_plant_new(s.as_ptr(), o.as_ptr(), err.as_mut_ptr(), err.len()) };
        assert!(p.is_null(), "{system} {options}: plant made");
        assert_eq!(text(&err), msg, "the plant's message");
    }
}

#[test]
fn a_bad_description_file_is_refused_with_its_line_and_column() {
    let dir = std::env::temp_dir().join(format!("ua-capi-bad-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bad = dir.join("bad.toml");
    std::fs::write(&bad, "[system]\nname = \"bad\"\n[parameters\n").unwrap();
    let (c, msg) = controller(bad.to_str().unwrap(), "");
    assert!(c.is_null());
    assert!(
        msg.contains("bad.toml:3:12") && msg.contains("invalid table header"),
        "{msg}"
    );
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn null_and_non_utf8_strings_are_refused() {
    let mut err = [1 as c_char; 256];
    let opts = CString::new("").unwrap();
    let sys = CString::new("rotary-pendulum").unwrap();
    let latin1 = [0xe9u8 as c_char, 0];
    // SAFETY: each pointer NULL or a NUL-terminated string; the buffer of its length.
    unsafe {
        assert!(ua_controller_new(null(), opts.as_ptr(), err.as_mut_ptr(), err.len()).is_null());
        assert_eq!(text(&err), "system is NULL");
        assert!(ua_controller_new(sys.as_ptr(), null(), err.as_mut_ptr(), err.len()).is_null());
        assert_eq!(text(&err), "options is NULL");
        assert!(
            ua_plant_new(latin1.as_ptr(), opts.as_ptr(), err.as_mut_ptr(), err.len()).is_null()
        );
        assert_eq!(text(&err), "system is not UTF-8");
        // No buffer at all: NULL, nothing written.
        assert!(ua_controller_new(null(), null(), null_mut(), 0).is_null());
        assert!(ua_plant_new(null(), null(), null_mut(), 99).is_null());
    }
}

#[test]
fn a_short_error_buffer_gets_the_message_cut_and_nul_terminated() {
    let sys = CString::new("no-such-system-é").unwrap();
    let opts = CString::new("").unwrap();
    let full = controller("no-such-system-é", "").1;
    let at = full.find('é').unwrap();
    for len in [
        1,
        2,
        4,
        17,
        at + 1,
        at + 2,
        at + 3,
        full.len(),
        full.len() + 1,
    ] {
        let mut err = vec![1 as c_char; len + 8];
        // SAFETY: valid strings; `len` of the buffer's bytes offered.
        let c = unsafe { ua_controller_new(sys.as_ptr(), opts.as_ptr(), err.as_mut_ptr(), len) };
        assert!(c.is_null());
        let got = text(&err);
        assert!(got.len() < len, "{len}: `{got}` does not fit");
        assert!(
            full.starts_with(&got),
            "{len}: `{got}` is not a prefix of `{full}`"
        );
        // Cut at a character boundary: the longest prefix that fits.
        let mut n = (len - 1).min(full.len());
        while !full.is_char_boundary(n) {
            n -= 1;
        }
        assert_eq!(got.len(), n, "{len}: `{got}`");
        assert!(
            err[len..].iter().all(|&b| b == 1),
            "{len}: written past the end"
        );
    }
    // A zero length writes nothing.
    let mut err = [1 as c_char; 4];
    // SAFETY: valid strings; no byte offered.
    unsafe { ua_controller_new(sys.as_ptr(), opts.as_ptr(), err.as_mut_ptr(), 0) };
    assert_eq!(err, [1; 4]);
}

#[test]
fn every_function_is_safe_on_null_objects() {
    let (q, mut qd, mut u, mut mode) = ([0.0, -1.5], [0.0; 2], [7.0], -7 as c_int);
    let mut buf = [1 as c_char; 16];
    let mut qm = q;
    // SAFETY: NULL objects; the arrays are valid either way.
    unsafe {
        assert_eq!(
            ua_controller_reset(null_mut(), 0.0, q.as_ptr()),
            UA_ERR_NULL
        );
        let (qp, up) = (q.as_ptr(), u.as_mut_ptr());
        assert_eq!(
            ua_controller_update(null_mut(), 0.0, qp, up, &mut mode),
            UA_ERR_NULL
        );
        let e = ua_controller_update_exact(null_mut(), 0.0, qp, qd.as_ptr(), up, &mut mode);
        assert_eq!(e, UA_ERR_NULL);
        assert_eq!(
            ua_controller_fault(null(), buf.as_mut_ptr(), buf.len()),
            UA_ERR_NULL
        );
        assert_eq!(ua_controller_active(null()), UA_ERR_NULL);
        assert_eq!(ua_controller_joints(null()), UA_ERR_NULL);
        assert_eq!(ua_controller_period(null()), 0.0);
        assert_eq!(ua_plant_active(null()), UA_ERR_NULL);
        assert_eq!(
            ua_plant_error(null(), buf.as_mut_ptr(), buf.len()),
            UA_ERR_NULL
        );
        assert_eq!(
            ua_plant_read(null_mut(), qm.as_mut_ptr(), qd.as_mut_ptr()),
            UA_ERR_NULL
        );
        assert_eq!(ua_plant_brake(null_mut(), 1), UA_ERR_NULL);
        let e = ua_plant_step(null_mut(), 0.001, u.as_ptr(), qm.as_mut_ptr(), null_mut());
        assert_eq!(e, UA_ERR_NULL);
        ua_controller_free(null_mut());
        ua_plant_free(null_mut());
    }
    assert_eq!(
        (u, mode, buf),
        ([7.0], -7, [1; 16]),
        "an output was written"
    );
}

#[test]
fn null_arrays_nan_readings_and_missing_velocities_are_refused_with_their_text() {
    let (c, msg) = controller(
        "rotary-pendulum",
        "--switch box --rig \"rate=1000 encoder=2048\"",
    );
    assert!(!c.is_null(), "{msg}");
    assert_eq!(msg, "", "the error buffer of a success");
    let (exact, msg) = controller("rotary-pendulum", "--switch box");
    assert!(!exact.is_null(), "{msg}");
    let q = [0.0, -std::f64::consts::FRAC_PI_2];
    let (mut u, mut mode) = ([7.0], -7 as c_int);
    // SAFETY: live controllers, arrays of their lengths (or NULL).
    unsafe {
        assert_eq!((ua_controller_active(c), ua_controller_joints(c)), (1, 2));
        assert_eq!(ua_controller_period(c), 1e-3);
        assert_eq!(ua_controller_period(exact), 0.0);
        assert_eq!(ua_controller_reset(c, 0.0, null()), UA_ERR_NULL);
        assert_eq!(fault(c), "ua_controller_reset: q is NULL");
        let e = ua_controller_update(c, 0.0, null(), u.as_mut_ptr(), &mut mode);
        assert_eq!(e, UA_ERR_NULL);
        assert_eq!(fault(c), "ua_controller_update: q is NULL");
        assert_eq!(
            ua_controller_update(c, 0.0, q.as_ptr(), null_mut(), &mut mode),
            UA_ERR_NULL
        );
        assert_eq!(fault(c), "ua_controller_update: u is NULL");
        let e = ua_controller_update_exact(c, 0.0, q.as_ptr(), null(), u.as_mut_ptr(), null_mut());
        assert_eq!(e, UA_ERR_NULL);
        assert_eq!(fault(c), "ua_controller_update_exact: qdot is NULL");
        assert_eq!((u, mode), ([7.0], -7), "written by a refused call");

        // A good sample clears the refusal; a short buffer gets the fault's text cut.
        assert_eq!(ua_controller_reset(c, 0.0, q.as_ptr()), UA_OK);
        assert_eq!(fault(c), "");
        assert!(ua_controller_update(c, 0.001, q.as_ptr(), u.as_mut_ptr(), null_mut()) >= 0);
        assert!(u[0].is_finite());
        let bad = [0.0, f64::NAN];
        let e = ua_controller_update(c, 0.002, bad.as_ptr(), u.as_mut_ptr(), &mut mode);
        assert_eq!((e, mode, u), (UA_FAULT, UA_MODE_FAULT, [0.0]));
        let why = fault(c);
        assert!(
            why.contains("non-finite at t = 0.002000 s: joint 1: the reading NaN is not finite"),
            "{why}"
        );
        let mut short = [1 as c_char; 8];
        let n = ua_controller_fault(c, short.as_mut_ptr(), short.len());
        assert_eq!(
            (n as usize, text(&short)),
            (why.len(), why[..7].to_string())
        );
        // Latched until reset.
        let e = ua_controller_update(c, 0.003, q.as_ptr(), u.as_mut_ptr(), &mut mode);
        assert_eq!((e, mode), (UA_FAULT, UA_MODE_FAULT));
        assert_eq!(ua_controller_reset(c, 1.0, q.as_ptr()), UA_OK);
        assert_eq!(fault(c), "");

        // Without a rig the velocities are needed.
        let e = ua_controller_update(exact, 0.0, q.as_ptr(), u.as_mut_ptr(), &mut mode);
        assert_eq!(e, UA_ERR_ARG);
        assert!(
            fault(exact).contains("ua_controller_update: this controller reads exact velocities")
        );
        let qd = [0.0, 0.0];
        let e = ua_controller_update_exact(
            exact,
            0.0,
            q.as_ptr(),
            qd.as_ptr(),
            u.as_mut_ptr(),
            &mut mode,
        );
        assert_eq!((e, mode), (UA_OK, UA_MODE_SWING));
        ua_controller_free(c);
        ua_controller_free(exact);
    }
}

#[test]
fn the_plant_refuses_bad_steps_and_leaves_its_outputs() {
    let sys = CString::new("rotary-pendulum").unwrap();
    let opts = CString::new("--switch box --from-rest").unwrap();
    let mut err = [1 as c_char; 256];
    // SAFETY: valid strings and buffers; the plant freed at the end.
    unsafe {
        let p = ua_plant_new(sys.as_ptr(), opts.as_ptr(), err.as_mut_ptr(), err.len());
        assert!(!p.is_null(), "{}", text(&err));
        assert_eq!(ua_plant_active(p), 1);
        let (mut q, mut qd) = ([9.0; 2], [9.0; 2]);
        assert_eq!(ua_plant_read(p, q.as_mut_ptr(), qd.as_mut_ptr()), UA_OK);
        assert_eq!(q[1], -std::f64::consts::FRAC_PI_2, "hanging at rest");
        let mut q2 = [9.0; 2];
        for (dt, u, want) in [
            (
                1e-3,
                f64::NAN,
                "ua_plant_step: u = NaN: every torque must be finite",
            ),
            (
                -1.0,
                0.0,
                "ua_plant_step: dt = -1: the step must be finite and > 0",
            ),
            (f64::INFINITY, 0.0, "ua_plant_step: dt = inf"),
        ] {
            let e = ua_plant_step(p, dt, [u].as_ptr(), q2.as_mut_ptr(), null_mut());
            assert_eq!(e, UA_ERR_ARG);
            assert!(plant_error(p).contains(want), "{}", plant_error(p));
            assert_eq!(q2, [9.0; 2], "written by a refused step");
        }
        assert_eq!(
            ua_plant_step(p, 1e-3, null(), q2.as_mut_ptr(), null_mut()),
            UA_ERR_NULL
        );
        assert_eq!(plant_error(p), "ua_plant_step: u is NULL");
        assert_eq!(
            ua_plant_step(p, 1e-3, [0.0].as_ptr(), null_mut(), null_mut()),
            UA_ERR_NULL
        );
        assert_eq!(plant_error(p), "ua_plant_step: q is NULL");
        assert_eq!(ua_plant_read(p, null_mut(), null_mut()), UA_ERR_NULL);
        assert_eq!(
            ua_plant_step(p, 1e-3, [0.0].as_ptr(), q2.as_mut_ptr(), null_mut()),
            UA_OK
        );
        assert_eq!(plant_error(p), "");
        assert!(q2.iter().all(|v| v.is_finite()));
        ua_plant_free(p);
    }
}
