//! Safe owners of CasADi SX expressions and Functions; every handle is freed on drop.

use super::ffi;
use super::CasadiError;
use std::ffi::{CStr, CString};
use std::os::raw::{c_char, c_int};
use std::ptr::NonNull;

/// The message of the last failure on this thread, as a [`CasadiError`].
fn last_error(what: &str) -> CasadiError {
    // SAFETY: the shim returns a NUL-terminated thread-local string that lives until the next
    // shim call on this thread; it is copied at once.
    let message = unsafe { CStr::from_ptr(ffi::cs_last_error()) }
        .to_string_lossy()
        .into_owned();
    CasadiError::Shim {
        what: what.to_string(),
        message,
    }
}

fn c_string(s: &str) -> Result<CString, CasadiError> {
    CString::new(s).map_err(|_| CasadiError::Model(format!("name {s:?} contains a NUL byte")))
}

/// Takes ownership of a string allocated by the shim.
fn take_string(p: *mut c_char, what: &str) -> Result<String, CasadiError> {
    if p.is_null() {
        return Err(last_error(what));
    }
    // SAFETY: `p` is a NUL-terminated string from `malloc` in the shim, freed right after.
    let s = unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned();
    unsafe { ffi::cs_string_free(p) };
    Ok(s)
}

/// CasADi's version string.
pub fn version() -> String {
    // SAFETY: a static NUL-terminated string.
    unsafe { CStr::from_ptr(ffi::cs_version()) }
        .to_string_lossy()
        .into_owned()
}

/// A CasADi `SX` matrix expression (scalars are 1x1).
pub struct Sx(NonNull<ffi::CsSx>);

#[derive(Clone, Copy)]
#[repr(i32)]
enum Binary {
    Add = 0,
    Sub = 1,
    Mul = 2,
    Div = 3,
    Pow = 4,
    Mtimes = 5,
}

#[derive(Clone, Copy)]
#[repr(i32)]
enum Unary {
    Neg = 0,
    Sin = 1,
    Cos = 2,
    Tan = 3,
    Sqrt = 4,
    Exp = 5,
    Log = 6,
    Transpose = 7,
    Densify = 8,
    Inv = 9,
}

impl Sx {
    fn from_raw(p: *mut ffi::CsSx, what: &str) -> Result<Sx, CasadiError> {
        NonNull::new(p).map(Sx).ok_or_else(|| last_error(what))
    }

    fn raw(&self) -> *const ffi::CsSx {
        self.0.as_ptr()
    }

    /// A `rows x cols` matrix of fresh symbols named `name_0`, `name_1`, ...
    pub fn sym(name: &str, rows: usize, cols: usize) -> Result<Sx, CasadiError> {
        let name = c_string(name)?;
        // SAFETY: valid NUL-terminated name; the result is checked for NULL.
        Sx::from_raw(
            unsafe { ffi::cs_sx_sym(name.as_ptr(), rows as i64, cols as i64) },
            "sym",
        )
    }

    /// The constant `value` (1x1).
    pub fn constant(value: f64) -> Result<Sx, CasadiError> {
        // SAFETY: no pointers involved; the result is checked for NULL.
        Sx::from_raw(unsafe { ffi::cs_sx_const(value) }, "constant")
    }

    /// A dense `rows x cols` matrix of zeros.
    pub fn zeros(rows: usize, cols: usize) -> Result<Sx, CasadiError> {
        // SAFETY: no pointers involved; the result is checked for NULL.
        Sx::from_raw(
            unsafe { ffi::cs_sx_zeros(rows as i64, cols as i64) },
            "zeros",
        )
    }

    /// `(rows, cols)`.
    pub fn shape(&self) -> (usize, usize) {
        let (mut r, mut c) = (0i64, 0i64);
        // SAFETY: `self` is a live handle and both out-pointers are valid.
        let rc = unsafe { ffi::cs_sx_shape(self.raw(), &mut r, &mut c) };
        debug_assert_eq!(rc, 0);
        (r as usize, c as usize)
    }

    fn binary(&self, op: Binary, other: &Sx, what: &str) -> Result<Sx, CasadiError> {
        // SAFETY: both handles are live; the result is checked for NULL.
        Sx::from_raw(
            unsafe { ffi::cs_sx_binary(op as c_int, self.raw(), other.raw()) },
            what,
        )
    }

    fn unary(&self, op: Unary, what: &str) -> Result<Sx, CasadiError> {
        // SAFETY: the handle is live; the result is checked for NULL.
        Sx::from_raw(unsafe { ffi::cs_sx_unary(op as c_int, self.raw()) }, what)
    }

    /// Elementwise sum (a 1x1 operand broadcasts).
    pub fn add(&self, other: &Sx) -> Result<Sx, CasadiError> {
        self.binary(Binary::Add, other, "add")
    }
    /// Elementwise difference.
    pub fn sub(&self, other: &Sx) -> Result<Sx, CasadiError> {
        self.binary(Binary::Sub, other, "sub")
    }
    /// Elementwise product.
    pub fn mul(&self, other: &Sx) -> Result<Sx, CasadiError> {
        self.binary(Binary::Mul, other, "mul")
    }
    /// Elementwise quotient.
    pub fn div(&self, other: &Sx) -> Result<Sx, CasadiError> {
        self.binary(Binary::Div, other, "div")
    }
    /// Elementwise power.
    pub fn pow(&self, other: &Sx) -> Result<Sx, CasadiError> {
        self.binary(Binary::Pow, other, "pow")
    }
    /// Matrix product.
    pub fn mtimes(&self, other: &Sx) -> Result<Sx, CasadiError> {
        self.binary(Binary::Mtimes, other, "mtimes")
    }
    /// Negation.
    pub fn neg(&self) -> Result<Sx, CasadiError> {
        self.unary(Unary::Neg, "neg")
    }
    /// Elementwise sine.
    pub fn sin(&self) -> Result<Sx, CasadiError> {
        self.unary(Unary::Sin, "sin")
    }
    /// Elementwise cosine.
    pub fn cos(&self) -> Result<Sx, CasadiError> {
        self.unary(Unary::Cos, "cos")
    }
    /// Elementwise tangent.
    pub fn tan(&self) -> Result<Sx, CasadiError> {
        self.unary(Unary::Tan, "tan")
    }
    /// Elementwise square root.
    pub fn sqrt(&self) -> Result<Sx, CasadiError> {
        self.unary(Unary::Sqrt, "sqrt")
    }
    /// Elementwise exponential.
    pub fn exp(&self) -> Result<Sx, CasadiError> {
        self.unary(Unary::Exp, "exp")
    }
    /// Elementwise natural logarithm.
    pub fn ln(&self) -> Result<Sx, CasadiError> {
        self.unary(Unary::Log, "log")
    }
    /// Transpose.
    pub fn t(&self) -> Result<Sx, CasadiError> {
        self.unary(Unary::Transpose, "transpose")
    }
    /// The same matrix with every structural zero made an explicit zero entry.
    pub fn densify(&self) -> Result<Sx, CasadiError> {
        self.unary(Unary::Densify, "densify")
    }
    /// Symbolic inverse (CasADi's `inv`: closed form up to 3x3, symbolic QR beyond).
    pub fn inv(&self) -> Result<Sx, CasadiError> {
        self.unary(Unary::Inv, "inv")
    }

    /// Element `(row, col)` as a 1x1 expression.
    pub fn get(&self, row: usize, col: usize) -> Result<Sx, CasadiError> {
        // SAFETY: the handle is live; bounds are checked by the shim.
        Sx::from_raw(
            unsafe { ffi::cs_sx_get(self.raw(), row as i64, col as i64) },
            "get",
        )
    }

    fn cat(vertical: bool, parts: &[&Sx], what: &str) -> Result<Sx, CasadiError> {
        let raw: Vec<*const ffi::CsSx> = parts.iter().map(|p| p.raw()).collect();
        // SAFETY: `raw` holds `parts.len()` live handles.
        Sx::from_raw(
            unsafe { ffi::cs_sx_cat(vertical as c_int, raw.as_ptr(), raw.len() as i64) },
            what,
        )
    }

    /// Stacks `parts` vertically.
    pub fn vertcat(parts: &[&Sx]) -> Result<Sx, CasadiError> {
        Sx::cat(true, parts, "vertcat")
    }

    /// Stacks `parts` horizontally.
    pub fn horzcat(parts: &[&Sx]) -> Result<Sx, CasadiError> {
        Sx::cat(false, parts, "horzcat")
    }

    /// `d self / d x` by CasADi's algorithmic differentiation (rows: entries of `self`).
    pub fn jacobian(&self, x: &Sx) -> Result<Sx, CasadiError> {
        // SAFETY: both handles are live; the result is checked for NULL.
        Sx::from_raw(
            unsafe { ffi::cs_sx_jacobian(self.raw(), x.raw()) },
            "jacobian",
        )
    }

    /// `d self / d x` of a scalar `self`, as a column like `x`, by CasADi's `gradient`
    /// (reverse mode).
    pub fn gradient(&self, x: &Sx) -> Result<Sx, CasadiError> {
        // SAFETY: both handles are live; the result is checked for NULL.
        Sx::from_raw(
            unsafe { ffi::cs_sx_gradient(self.raw(), x.raw()) },
            "gradient",
        )
    }

    /// Solution `X` of `self X = b`.
    pub fn solve(&self, b: &Sx) -> Result<Sx, CasadiError> {
        // SAFETY: both handles are live; the result is checked for NULL.
        Sx::from_raw(unsafe { ffi::cs_sx_solve(self.raw(), b.raw()) }, "solve")
    }
}

impl Clone for Sx {
    fn clone(&self) -> Sx {
        // SAFETY: the handle is live. Copying an SX only bumps a reference count, so a NULL
        // here means the allocator failed, which we treat like Rust's own allocation failure.
        let p = unsafe { ffi::cs_sx_clone(self.raw()) };
        Sx(NonNull::new(p).expect("out of memory while cloning a CasADi expression"))
    }
}

impl Drop for Sx {
    fn drop(&mut self) {
        // SAFETY: the handle is owned by `self` and freed exactly once.
        unsafe { ffi::cs_sx_free(self.0.as_ptr()) }
    }
}

impl std::fmt::Debug for Sx {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        // SAFETY: the handle is live; the string is taken over and freed.
        match take_string(unsafe { ffi::cs_sx_repr(self.raw()) }, "repr") {
            Ok(s) => f.write_str(&s),
            Err(e) => write!(f, "<SX: {e}>"),
        }
    }
}

/// Sizes of the work arrays that CasADi's generated C needs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct WorkSizes {
    /// Length of the `arg` array of input pointers (`sz_arg` of `<name>_work`).
    pub arg: usize,
    /// Length of the `res` array of output pointers (`sz_res`).
    pub res: usize,
    /// Length of the integer work array `iw` (`sz_iw`, `casadi_int`s).
    pub iw: usize,
    /// Length of the real work array `w` (`sz_w`, `casadi_real`s).
    pub w: usize,
}

/// A CasADi `Function` of dense symbolic inputs.
pub struct Function {
    raw: NonNull<ffi::CsFn>,
    inputs: Vec<(usize, usize)>,
    outputs: Vec<(usize, usize)>,
}

impl Function {
    /// A function `name(inputs) -> outputs`; `cse` turns on CasADi's common subexpression
    /// elimination. Inputs must be purely symbolic.
    pub fn new(
        name: &str,
        inputs: &[&Sx],
        outputs: &[&Sx],
        cse: bool,
    ) -> Result<Function, CasadiError> {
        let cname = c_string(name)?;
        let ins: Vec<*const ffi::CsSx> = inputs.iter().map(|p| p.raw()).collect();
        let outs: Vec<*const ffi::CsSx> = outputs.iter().map(|p| p.raw()).collect();
        // SAFETY: the arrays hold live handles and their lengths are passed along.
        let p = unsafe {
            ffi::cs_fn_new(
                cname.as_ptr(),
                ins.as_ptr(),
                ins.len() as i64,
                outs.as_ptr(),
                outs.len() as i64,
                cse as c_int,
            )
        };
        let raw = NonNull::new(p).ok_or_else(|| last_error("Function"))?;
        let shape = |is_output: bool, i: usize| -> Result<(usize, usize), CasadiError> {
            let (mut r, mut c) = (0i64, 0i64);
            // SAFETY: `raw` is live and the index is in range; out-pointers are valid.
            let rc = unsafe {
                ffi::cs_fn_shape(raw.as_ptr(), is_output as c_int, i as i64, &mut r, &mut c)
            };
            if rc != 0 {
                return Err(last_error("Function shape"));
            }
            Ok((r as usize, c as usize))
        };
        let mut f = Function {
            raw,
            inputs: Vec::new(),
            outputs: Vec::new(),
        };
        for i in 0..inputs.len() {
            f.inputs.push(shape(false, i)?);
        }
        for i in 0..outputs.len() {
            f.outputs.push(shape(true, i)?);
        }
        Ok(f)
    }

    /// Shapes `(rows, cols)` of the inputs.
    pub fn input_shapes(&self) -> &[(usize, usize)] {
        &self.inputs
    }

    /// Shapes `(rows, cols)` of the outputs.
    pub fn output_shapes(&self) -> &[(usize, usize)] {
        &self.outputs
    }

    /// Number of instructions of CasADi's virtual machine for this function.
    pub fn n_instructions(&self) -> Result<usize, CasadiError> {
        // SAFETY: the handle is live.
        let n = unsafe { ffi::cs_fn_n_instructions(self.raw.as_ptr()) };
        usize::try_from(n).map_err(|_| last_error("n_instructions"))
    }

    /// Work array sizes of the generated C.
    pub fn work_sizes(&self) -> Result<WorkSizes, CasadiError> {
        let (mut arg, mut res, mut iw, mut w) = (0i64, 0i64, 0i64, 0i64);
        // SAFETY: the handle is live; out-pointers are valid.
        let rc = unsafe { ffi::cs_fn_work(self.raw.as_ptr(), &mut arg, &mut res, &mut iw, &mut w) };
        if rc != 0 {
            return Err(last_error("work sizes"));
        }
        Ok(WorkSizes {
            arg: arg as usize,
            res: res as usize,
            iw: iw as usize,
            w: w as usize,
        })
    }

    /// Evaluates numerically. Each input is dense, column-major; so is each output.
    pub fn eval(&self, inputs: &[&[f64]]) -> Result<Vec<Vec<f64>>, CasadiError> {
        if inputs.len() != self.inputs.len() {
            return Err(CasadiError::Model(format!(
                "function takes {} inputs, {} given",
                self.inputs.len(),
                inputs.len()
            )));
        }
        for (i, (x, &(r, c))) in inputs.iter().zip(&self.inputs).enumerate() {
            if x.len() != r * c {
                return Err(CasadiError::Model(format!(
                    "input {i} is {r}x{c} ({} numbers), {} given",
                    r * c,
                    x.len()
                )));
            }
        }
        let mut outputs: Vec<Vec<f64>> = self
            .outputs
            .iter()
            .map(|&(r, c)| vec![0.0; r * c])
            .collect();
        let ins: Vec<*const f64> = inputs.iter().map(|x| x.as_ptr()).collect();
        let outs: Vec<*mut f64> = outputs.iter_mut().map(|x| x.as_mut_ptr()).collect();
        // SAFETY: every input and output buffer has exactly the size of its (dense) shape.
        let rc = unsafe { ffi::cs_fn_eval(self.raw.as_ptr(), ins.as_ptr(), outs.as_ptr()) };
        if rc != 0 {
            return Err(last_error("eval"));
        }
        Ok(outputs)
    }

    /// Self-contained C source written by CasADi's `CodeGenerator` for this function.
    pub fn codegen(&self, file_name: &str) -> Result<String, CasadiError> {
        let name = c_string(file_name)?;
        // SAFETY: the handle is live; the string is taken over and freed.
        take_string(
            unsafe { ffi::cs_fn_codegen(self.raw.as_ptr(), name.as_ptr()) },
            "codegen",
        )
    }
}

impl Drop for Function {
    fn drop(&mut self) {
        // SAFETY: the handle is owned by `self` and freed exactly once.
        unsafe { ffi::cs_fn_free(self.raw.as_ptr()) }
    }
}
