//! Raw declarations of the shim's C API (`shim/casadi_shim.h`).

use std::os::raw::{c_char, c_int};

#[repr(C)]
pub struct CsSx {
    _private: [u8; 0],
}

#[repr(C)]
pub struct CsFn {
    _private: [u8; 0],
}

extern "C" {
    pub fn cs_last_error() -> *const c_char;
    pub fn cs_version() -> *const c_char;

    pub fn cs_sx_sym(name: *const c_char, rows: i64, cols: i64) -> *mut CsSx;
    pub fn cs_sx_const(value: f64) -> *mut CsSx;
    pub fn cs_sx_zeros(rows: i64, cols: i64) -> *mut CsSx;
    pub fn cs_sx_clone(x: *const CsSx) -> *mut CsSx;
    pub fn cs_sx_free(x: *mut CsSx);
    pub fn cs_sx_shape(x: *const CsSx, rows: *mut i64, cols: *mut i64) -> c_int;
    pub fn cs_sx_binary(op: c_int, a: *const CsSx, b: *const CsSx) -> *mut CsSx;
    pub fn cs_sx_unary(op: c_int, a: *const CsSx) -> *mut CsSx;
    pub fn cs_sx_get(a: *const CsSx, row: i64, col: i64) -> *mut CsSx;
    pub fn cs_sx_cat(vertical: c_int, xs: *const *const CsSx, n: i64) -> *mut CsSx;
    pub fn cs_sx_jacobian(f: *const CsSx, x: *const CsSx) -> *mut CsSx;
    pub fn cs_sx_gradient(f: *const CsSx, x: *const CsSx) -> *mut CsSx;
    pub fn cs_sx_solve(a: *const CsSx, b: *const CsSx) -> *mut CsSx;
    pub fn cs_sx_repr(x: *const CsSx) -> *mut c_char;

    pub fn cs_fn_new(
        name: *const c_char,
        inputs: *const *const CsSx,
        n_in: i64,
        outputs: *const *const CsSx,
        n_out: i64,
        cse: c_int,
    ) -> *mut CsFn;
    pub fn cs_fn_free(f: *mut CsFn);
    pub fn cs_fn_n_instructions(f: *const CsFn) -> i64;
    pub fn cs_fn_shape(
        f: *const CsFn,
        is_output: c_int,
        i: i64,
        rows: *mut i64,
        cols: *mut i64,
    ) -> c_int;
    pub fn cs_fn_work(
        f: *const CsFn,
        sz_arg: *mut i64,
        sz_res: *mut i64,
        sz_iw: *mut i64,
        sz_w: *mut i64,
    ) -> c_int;
    pub fn cs_fn_eval(f: *const CsFn, inputs: *const *const f64, outputs: *const *mut f64)
        -> c_int;
    pub fn cs_fn_codegen(f: *const CsFn, file_name: *const c_char) -> *mut c_char;

    pub fn cs_string_free(s: *mut c_char);
}
