//! Tapes compiled to machine code at run time with Cranelift (the `jit` feature).
//!
//! Why Cranelift: it is a maintained code generator on crates.io (Wasmtime's), pure Rust (no
//! LLVM or C compiler on the user's machine, nothing to download at run time), and it
//! compiles straight-line code of thousands of operations in milliseconds; LLVM through
//! `inkwell` would optimize harder but needs the LLVM libraries installed and compiles an
//! order of magnitude slower, and a C compiler at run time (CasADi's JIT) may be missing.
//! The `jit` feature is off in this crate, whose build scripts and proc macro generate code
//! and never load a description at run time, and on by default in the command line, which
//! does.
//!
//! Each [`Tape`] becomes one function `fn(base, state, out)`: a load per frame slot, the
//! tape's operations in its order (Cranelift does not reassociate or contract floating-point
//! arithmetic, and `sqrt` is the correctly rounded instruction), a store per output (to the
//! slots given, so that the caller's struct is written in place). `dynamics_api::trig`'s
//! `sin_cos` (and its halves `sin`, `cos`) is inlined: its reduction, table read and
//! polynomials in its order, its call of the C library past the reduction's bound in a cold
//! block; the other elementary functions are calls to the Rust functions of
//! [`crate::tape::elem`] registered as symbols, and `powi` is unrolled into the products
//! [`crate::tape::powi`] computes, so a compiled tape gives its interpreter's values bit for
//! bit.

use crate::tape::{elem, Fun, Op, Tape};
use cranelift_codegen::ir::condcodes::FloatCC;
use cranelift_codegen::ir::{
    types, AbiParam, BlockArg, FuncRef, InstBuilder, MemFlags, StackSlot, StackSlotData,
    StackSlotKind, UserFuncName, Value,
};
use cranelift_codegen::settings::{self, Configurable};
use cranelift_frontend::{FunctionBuilder, FunctionBuilderContext};
use cranelift_jit::{JITBuilder, JITModule};
use cranelift_module::{default_libcall_names, FuncId, Linkage, Module};
use std::collections::HashMap;

/// Most instructions of one tape compiled (a longer one is interpreted; the description
/// limits keep real models far below).
pub const MAX_INSTRS: usize = 1 << 20;

/// Why a tape was not compiled (the caller then interprets it).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum JitError {
    /// Cranelift does not support this machine, or failed.
    #[error("Cranelift: {0}")]
    Codegen(String),
    /// A tape longer than [`MAX_INSTRS`].
    #[error("a tape of {0} instructions, more than the {MAX_INSTRS} compiled")]
    TooLong(usize),
}

fn cg(e: impl std::fmt::Display) -> JitError {
    JitError::Codegen(e.to_string())
}

/// A compiled function: `base`, `state`, `out` (see [`Tape::run`]).
type RawFn = unsafe extern "C" fn(*const f64, *const f64, *mut f64);

/// One compiled tape, with the frame lengths it was compiled for.
#[derive(Debug, Clone, Copy)]
struct Entry {
    f: RawFn,
    n_base: usize,
    n_state: usize,
    n_out: usize,
}

/// Machine code for a list of tapes, freed when dropped.
pub struct Code {
    module: Option<JITModule>,
    entries: Vec<Entry>,
    /// Bytes of machine code.
    bytes: usize,
}

impl std::fmt::Debug for Code {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Code")
            .field("functions", &self.entries.len())
            .field("bytes", &self.bytes)
            .finish()
    }
}

// SAFETY: after `finalize_definitions` the module is never used again (only kept to free its
// memory on drop); the functions are pure: they read `base` and `state` and write `out`.
unsafe impl Send for Code {}
// SAFETY: as above; calling a compiled function needs no `&mut`.
unsafe impl Sync for Code {}

impl Drop for Code {
    fn drop(&mut self) {
        if let Some(m) = self.module.take() {
            // SAFETY: the functions' pointers live in `self.entries` only, dropped with it.
            unsafe { m.free_memory() };
        }
    }
}

impl Code {
    /// Runs compiled tape `i` (in the order given to [`compile`]). Panics if a frame is
    /// shorter than the tape's.
    pub fn call(&self, i: usize, base: &[f64], state: &[f64], out: &mut [f64]) {
        let e = self.entries[i];
        assert!(
            base.len() >= e.n_base && state.len() >= e.n_state && out.len() >= e.n_out,
            "compiled tape: frames too short"
        );
        // SAFETY: the function reads `n_base` and `n_state` values and writes `n_out`, all
        // checked above; the code lives as long as `self`.
        unsafe { (e.f)(base.as_ptr(), state.as_ptr(), out.as_mut_ptr()) }
    }

    /// [`Code::call`] into a raw `out`, for a caller writing a struct in place.
    ///
    /// # Safety
    /// `out` is valid for writes of as many `f64`s as the tape's outputs (or one past the
    /// largest slot it was compiled with, see [`compile_with`]).
    pub unsafe fn call_ptr(&self, i: usize, base: &[f64], state: &[f64], out: *mut f64) {
        let e = self.entries[i];
        assert!(
            base.len() >= e.n_base && state.len() >= e.n_state,
            "compiled tape: frames too short"
        );
        // SAFETY: the frames were checked above, `out` is the caller's.
        unsafe { (e.f)(base.as_ptr(), state.as_ptr(), out) }
    }

    /// Bytes of machine code.
    pub fn bytes(&self) -> usize {
        self.bytes
    }
}

/// Compiles every tape of `tapes` into one module.
pub fn compile(tapes: &[&Tape]) -> Result<Code, JitError> {
    let list: Vec<(&Tape, Option<&[u32]>)> = tapes.iter().map(|&t| (t, None)).collect();
    compile_with(&list)
}

/// [`compile`], each tape with the slots of `out` its outputs are stored to (`None`: output
/// `k` to `out[k]`).
pub fn compile_with(tapes: &[(&Tape, Option<&[u32]>)]) -> Result<Code, JitError> {
    if let Some((t, _)) = tapes.iter().find(|(t, _)| t.instrs().len() > MAX_INSTRS) {
        return Err(JitError::TooLong(t.instrs().len()));
    }
    if tapes
        .iter()
        .any(|(t, s)| s.is_some_and(|s| s.len() != t.outputs().len()))
    {
        return Err(JitError::Codegen(
            "output slots of another length than the outputs".into(),
        ));
    }
    let mut flags = settings::builder();
    flags.set("opt_level", "speed").map_err(cg)?;
    flags.set("use_colocated_libcalls", "false").map_err(cg)?;
    flags.set("is_pic", "false").map_err(cg)?;
    // The IR is built by this module alone, and its tests compare the code compiled from it
    // with the interpreter bit for bit: the verifier is not run at every load.
    flags.set("enable_verifier", "false").map_err(cg)?;
    let isa = cranelift_native::builder()
        .map_err(cg)?
        .finish(settings::Flags::new(flags))
        .map_err(cg)?;
    let mut jb = JITBuilder::with_isa(isa, default_libcall_names());
    for f in Fun::ALL {
        jb.symbol(f.symbol(), f.function() as *const u8);
    }
    jb.symbol("ua_sin_cos", elem::sin_cos as *const u8);
    jb.symbol("ua_powf", elem::powf as *const u8);
    let mut module = JITModule::new(jb);
    let ptr = module.target_config().pointer_type();

    let mut unary = module.make_signature();
    unary.params.push(AbiParam::new(types::F64));
    unary.returns.push(AbiParam::new(types::F64));
    let mut binary = unary.clone();
    binary.params.push(AbiParam::new(types::F64));
    let mut sincos = module.make_signature();
    sincos.params.push(AbiParam::new(types::F64));
    sincos.params.push(AbiParam::new(ptr));
    let mut imports: HashMap<&'static str, FuncId> = HashMap::new();
    for f in Fun::ALL {
        let id = module
            .declare_function(f.symbol(), Linkage::Import, &unary)
            .map_err(cg)?;
        imports.insert(f.symbol(), id);
    }
    imports.insert(
        "ua_sin_cos",
        module
            .declare_function("ua_sin_cos", Linkage::Import, &sincos)
            .map_err(cg)?,
    );
    imports.insert(
        "ua_powf",
        module
            .declare_function("ua_powf", Linkage::Import, &binary)
            .map_err(cg)?,
    );

    let mut sig = module.make_signature();
    for _ in 0..3 {
        sig.params.push(AbiParam::new(ptr));
    }
    let mut ctx = module.make_context();
    let mut fctx = FunctionBuilderContext::new();
    let mut ids = Vec::with_capacity(tapes.len());
    let mut bytes = 0;
    for (k, &(tape, slots)) in tapes.iter().enumerate() {
        let id = module
            .declare_function(&format!("tape{k}"), Linkage::Local, &sig)
            .map_err(cg)?;
        ctx.func.signature = sig.clone();
        ctx.func.name = UserFuncName::user(0, id.as_u32());
        {
            let mut b = FunctionBuilder::new(&mut ctx.func, &mut fctx);
            let block = b.create_block();
            b.append_block_params_for_function_params(block);
            b.switch_to_block(block);
            let (base, state, out) = {
                let p = b.block_params(block);
                (p[0], p[1], p[2])
            };
            let mut refs: HashMap<&'static str, FuncRef> = HashMap::new();
            let mut fref = |b: &mut FunctionBuilder, name: &'static str| {
                *refs
                    .entry(name)
                    .or_insert_with(|| module.declare_func_in_func(imports[name], b.func))
            };
            let slot =
                b.create_sized_stack_slot(StackSlotData::new(StackSlotKind::ExplicitSlot, 16, 3));
            let mut reg: Vec<Option<Value>> = vec![None; tape.n_regs()];
            let flags = MemFlags::trusted();
            for ins in tape.instrs() {
                let r = |x: u32| reg[x as usize].expect("a register read before it is written");
                let v = match ins.op {
                    Op::Const(c) => b.ins().f64const(c),
                    Op::Base(i) => b.ins().load(types::F64, flags, base, 8 * i as i32),
                    Op::State(i) => b.ins().load(types::F64, flags, state, 8 * i as i32),
                    Op::Add(x, y) => b.ins().fadd(r(x), r(y)),
                    Op::Sub(x, y) => b.ins().fsub(r(x), r(y)),
                    Op::Mul(x, y) => b.ins().fmul(r(x), r(y)),
                    Op::Div(x, y) => b.ins().fdiv(r(x), r(y)),
                    Op::Neg(x) => b.ins().fneg(r(x)),
                    Op::Sqrt(x) => b.ins().sqrt(r(x)),
                    Op::Powi(x, n) => {
                        // The products of `tape::powi`, in its order.
                        let mut acc: Option<Value> = None;
                        let mut square = r(x);
                        let mut k = n.unsigned_abs();
                        while k != 0 {
                            if k & 1 == 1 {
                                acc = Some(match acc {
                                    Some(a) => b.ins().fmul(a, square),
                                    None => square,
                                });
                            }
                            k >>= 1;
                            if k != 0 {
                                square = b.ins().fmul(square, square);
                            }
                        }
                        let acc = acc.unwrap_or_else(|| b.ins().f64const(1.0));
                        if n < 0 {
                            let one = b.ins().f64const(1.0);
                            b.ins().fdiv(one, acc)
                        } else {
                            acc
                        }
                    }
                    Op::Powf(x, e) => {
                        let f = fref(&mut b, "ua_powf");
                        let e = b.ins().f64const(e);
                        let call = b.ins().call(f, &[r(x), e]);
                        b.inst_results(call)[0]
                    }
                    Op::Call(Fun::Sin, x) => {
                        let f = fref(&mut b, "ua_sin_cos");
                        sin_cos(&mut b, r(x), f, slot, ptr).0
                    }
                    Op::Call(Fun::Cos, x) => {
                        let f = fref(&mut b, "ua_sin_cos");
                        sin_cos(&mut b, r(x), f, slot, ptr).1
                    }
                    Op::Call(fun, x) => {
                        let f = fref(&mut b, fun.symbol());
                        let call = b.ins().call(f, &[r(x)]);
                        b.inst_results(call)[0]
                    }
                    Op::SinCos(x, c) => {
                        let f = fref(&mut b, "ua_sin_cos");
                        let (s, co) = sin_cos(&mut b, r(x), f, slot, ptr);
                        reg[c as usize] = Some(co);
                        s
                    }
                };
                reg[ins.dst as usize] = Some(v);
            }
            for (i, &o) in tape.outputs().iter().enumerate() {
                let v = reg[o as usize].expect("an output register is written");
                let at = slots.map_or(i, |s| s[i] as usize);
                b.ins().store(flags, v, out, 8 * at as i32);
            }
            b.ins().return_(&[]);
            b.seal_all_blocks();
            b.finalize();
        }
        module.define_function(id, &mut ctx).map_err(cg)?;
        bytes += ctx
            .compiled_code()
            .map_or(0, |c| c.code_info().total_size as usize);
        module.clear_context(&mut ctx);
        ids.push(id);
    }
    module.finalize_definitions().map_err(cg)?;
    let entries = ids
        .iter()
        .zip(tapes)
        .map(|(&id, &(t, slots))| Entry {
            // SAFETY: the function was defined with the signature `RawFn` (three pointers,
            // no result) in the platform's C calling convention.
            f: unsafe {
                std::mem::transmute::<*const u8, RawFn>(module.get_finalized_function(id))
            },
            n_base: t.n_base(),
            n_state: t.n_state(),
            n_out: slots
                .and_then(|s| s.iter().max())
                .map_or(t.outputs().len(), |&m| m as usize + 1),
        })
        .collect();
    Ok(Code {
        module: Some(module),
        entries,
        bytes,
    })
}

/// `dynamics_api::trig::sin_cos(x)` inlined: its reduction, table read and polynomials in
/// its order (from `dynamics_api::trig::parts`), with the call of `ua_sin_cos` (through
/// `slot`) in a cold block for `|x|` past the reduction's bound, as `sin_cos` itself does.
fn sin_cos(
    b: &mut FunctionBuilder,
    x: Value,
    libm: FuncRef,
    slot: StackSlot,
    ptr: types::Type,
) -> (Value, Value) {
    use dynamics_api::trig::parts::*;
    let fast = b.create_block();
    let cold = b.create_block();
    let join = b.create_block();
    b.append_block_param(join, types::F64);
    b.append_block_param(join, types::F64);
    b.set_cold_block(cold);
    let ax = b.ins().fabs(x);
    let bound = b.ins().f64const(REDUCTION_BOUND);
    let big = b.ins().fcmp(FloatCC::GreaterThan, ax, bound);
    b.ins().brif(big, cold, &[], fast, &[]);

    b.switch_to_block(fast);
    let k = |b: &mut FunctionBuilder, c: f64| b.ins().f64const(c);
    // t = x 64/pi + ROUNDER, k = t - ROUNDER, r = (((x - k P1) - k P2) - k P3) - k P4.
    let c = k(b, SIXTY_FOUR_OVER_PI);
    let xs = b.ins().fmul(x, c);
    let rounder = k(b, ROUNDER);
    let t = b.ins().fadd(xs, rounder);
    let kk = b.ins().fsub(t, rounder);
    let mut r = x;
    for p in [P1, P2, P3, P4] {
        let p = k(b, p);
        let kp = b.ins().fmul(kk, p);
        r = b.ins().fsub(r, kp);
    }
    // The row `t.to_bits() & 127` of the table, 32 bytes a row.
    let bits = b.ins().bitcast(types::I64, MemFlags::new(), t);
    let j = b.ins().band_imm(bits, 127);
    let off = b.ins().ishl_imm(j, 5);
    let off = if ptr == types::I64 {
        off
    } else {
        b.ins().ireduce(ptr, off)
    };
    let table = b.ins().iconst(ptr, table().as_ptr() as i64);
    let row = b.ins().iadd(table, off);
    let flags = MemFlags::trusted().with_readonly();
    let [sh, sl, ch, cl] = [0, 8, 16, 24].map(|o| b.ins().load(types::F64, flags, row, o));
    // The kernel: s = r + r r2 (((r2 S7) + S5) r2 + S3), cm1 = r2 (((r2 C6) + C4) r2 + C2).
    let r2 = b.ins().fmul(r, r);
    let horner = |b: &mut FunctionBuilder, c: [f64; 3]| {
        let c0 = k(b, c[0]);
        let v = b.ins().fmul(r2, c0);
        let c1 = k(b, c[1]);
        let v = b.ins().fadd(v, c1);
        let v = b.ins().fmul(v, r2);
        let c2 = k(b, c[2]);
        b.ins().fadd(v, c2)
    };
    let ps = horner(b, [S7, S5, S3]);
    let rr2 = b.ins().fmul(r, r2);
    let sr = b.ins().fmul(rr2, ps);
    let s = b.ins().fadd(r, sr);
    let pc = horner(b, [C6, C4, C2]);
    let cm1 = b.ins().fmul(r2, pc);
    // sin = sh + (sl + (sh cm1 + ch s)), cos = ch + (cl + (ch cm1 - sh s)).
    let a = b.ins().fmul(sh, cm1);
    let bb = b.ins().fmul(ch, s);
    let v = b.ins().fadd(a, bb);
    let v = b.ins().fadd(sl, v);
    let sin = b.ins().fadd(sh, v);
    let a = b.ins().fmul(ch, cm1);
    let bb = b.ins().fmul(sh, s);
    let v = b.ins().fsub(a, bb);
    let v = b.ins().fadd(cl, v);
    let cos = b.ins().fadd(ch, v);
    b.ins()
        .jump(join, &[BlockArg::Value(sin), BlockArg::Value(cos)]);

    b.switch_to_block(cold);
    let addr = b.ins().stack_addr(ptr, slot, 0);
    b.ins().call(libm, &[x, addr]);
    let s = b.ins().stack_load(types::F64, slot, 0);
    let c = b.ins().stack_load(types::F64, slot, 8);
    b.ins()
        .jump(join, &[BlockArg::Value(s), BlockArg::Value(c)]);

    b.switch_to_block(join);
    let p = b.block_params(join);
    (p[0], p[1])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tape::Builder;

    /// A tape with every operation, each elementary function at its argument.
    fn every_op() -> Tape {
        let mut b = Builder::new();
        let (x, y) = (b.state(0), b.state(1));
        let k = b.base(0);
        let c = b.constant(-0.37);
        let mut outs = vec![
            b.op(Op::Add(x, y)),
            b.op(Op::Sub(x, k)),
            b.op(Op::Mul(x, c)),
            b.op(Op::Div(y, x)),
            b.op(Op::Neg(y)),
            b.op(Op::Sqrt(x)),
            b.op(Op::Powf(x, 1.37)),
            b.op(Op::Powf(y, -2.5)),
        ];
        for n in -7..=9 {
            outs.push(b.op(Op::Powi(y, n)));
        }
        for f in Fun::ALL {
            outs.push(b.op(Op::Call(f, x)));
            outs.push(b.op(Op::Call(f, y)));
        }
        let (s, co) = b.sin_cos(y);
        let t = b.op(Op::Mul(s, co));
        outs.extend([s, co, t]);
        b.finish(&outs, 1, 2)
    }

    #[test]
    fn compiled_tapes_equal_the_interpreter_bit_for_bit() {
        let tape = every_op();
        let code = compile(&[&tape]).unwrap();
        assert!(code.bytes() > 0);
        let mut seed = 0x9e37_79b9_7f4a_7c15_u64;
        let mut next = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        let n = tape.outputs().len();
        let (mut a, mut b) = (vec![0.0; n], vec![0.0; n]);
        let mut regs = vec![0.0; tape.scratch_len()];
        // Small and large arguments (past the trigonometric reduction's bound too), of both
        // signs (NaN from `sqrt` and `ln` of negatives), and the edges.
        let mut cases: Vec<[f64; 2]> = (0..3000)
            .map(|i| {
                let scale = [1.0, 10.0, 1e3, 1e6][i % 4];
                [(next() - 0.3) * scale, (next() - 0.5) * scale]
            })
            .collect();
        cases.extend([[0.0, -0.0], [f64::INFINITY, f64::NAN], [1e-310, -1e300]]);
        for st in cases {
            let base = [st[0] * 0.5 - 1.0];
            tape.run(&base, &st, &mut regs, &mut a);
            code.call(0, &base, &st, &mut b);
            for (i, (x, y)) in a.iter().zip(&b).enumerate() {
                assert!(
                    x.to_bits() == y.to_bits() || (x.is_nan() && y.is_nan()),
                    "output {i} at {st:?}: interpreted {x:e}, compiled {y:e}"
                );
            }
        }
    }

    #[test]
    fn several_tapes_compile_into_one_module() {
        let mut b = Builder::new();
        let x = b.state(0);
        let y = b.op(Op::Mul(x, x));
        let square = b.finish(&[y], 0, 1);
        let tape = every_op();
        let code = compile(&[&square, &tape, &square]).unwrap();
        let mut out = [0.0];
        code.call(2, &[], &[3.0], &mut out);
        assert_eq!(out, [9.0]);
    }
}
