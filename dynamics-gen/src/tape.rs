//! The one evaluator of the expression graph: a flat, register-allocated tape (after
//! CasADi's `SXFunction` virtual machine), built once and run at every call.
//!
//! A [`Tape`] is a list of [`Instr`]s, each computing one value into a register from earlier
//! registers, from a slot of the *base* frame (parameters, lumped parameters and the
//! parameter-only constants, fixed for one parameter set) or from a slot of the *state* frame
//! (coordinates, velocities, accelerations). [`Builder`] takes the values in SSA form (one
//! virtual register each) and [`Builder::finish`] allocates the registers: a register is
//! reused once its value's last reader has run, so the working set is what is live, not the
//! tape's length.
//!
//! Two producers build tapes:
//! - [`crate::emit::tapes`] lowers the generated code's own statements (the CSE schedule,
//!   the trigonometric lowering, the hoisted constants, the operation order of every `+`,
//!   `*` and `/` chain): what the interpreted and compiled models run, equal to the
//!   generated code bit for bit (see `tests/tape.rs`);
//! - [`Tape::from_graph`] lowers a graph node by node (every `Add` a fold from its constant,
//!   every `Mul` a fold from 1): what [`crate::expr::Graph::eval_many`] runs for the checks
//!   at generation time and `eval`.
//!
//! [`Tape::run`] interprets the tape's program, built with it: one file of constants, base
//! frame, state frame and registers, every operand an index checked when it is built (so a
//! run indexes without checks), the loads and constants copied in once per run instead of
//! being steps, and a product that only the next step reads fused into it (the same two
//! roundings). The `jit` feature compiles a tape to machine code ([`crate::jit`]); [`Op`] is
//! all either has to implement, and the elementary functions are the Rust functions of
//! [`elem`] (or, for `dynamics_api::trig`, its own code) in both.

use crate::desc::Func;
use crate::expr::{Graph, Id, Node};
use std::collections::HashMap;

/// A register (after [`Builder::finish`]) or a virtual register (in a [`Builder`]).
pub type Reg = u32;

/// A function of one argument, called the same way by the interpreter and the compiled code.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Fun {
    /// `dynamics_api::trig::sin`, what the generated code calls.
    Sin,
    /// `dynamics_api::trig::cos`.
    Cos,
    /// `f64::sin` (the C library), what [`Tape::from_graph`] and `Trig::Std` use.
    StdSin,
    /// `f64::cos` (the C library).
    StdCos,
    /// `f64::tan`.
    Tan,
    /// `f64::exp`.
    Exp,
    /// `f64::ln`.
    Ln,
}

impl Fun {
    /// Every function, in declaration order.
    pub const ALL: [Fun; 7] = [
        Fun::Sin,
        Fun::Cos,
        Fun::StdSin,
        Fun::StdCos,
        Fun::Tan,
        Fun::Exp,
        Fun::Ln,
    ];

    /// The Rust function itself.
    pub fn function(self) -> extern "C" fn(f64) -> f64 {
        match self {
            Fun::Sin => elem::sin,
            Fun::Cos => elem::cos,
            Fun::StdSin => elem::std_sin,
            Fun::StdCos => elem::std_cos,
            Fun::Tan => elem::tan,
            Fun::Exp => elem::exp,
            Fun::Ln => elem::ln,
        }
    }

    /// A name for the symbol table of compiled code.
    pub fn symbol(self) -> &'static str {
        match self {
            Fun::Sin => "ua_sin",
            Fun::Cos => "ua_cos",
            Fun::StdSin => "ua_std_sin",
            Fun::StdCos => "ua_std_cos",
            Fun::Tan => "ua_tan",
            Fun::Exp => "ua_exp",
            Fun::Ln => "ua_ln",
        }
    }
}

/// The elementary functions as `extern "C"` Rust functions: the interpreter calls them and
/// the compiled code calls them through its symbol table, so both give the same bits.
pub mod elem {
    /// `dynamics_api::trig::sin`.
    pub extern "C" fn sin(x: f64) -> f64 {
        dynamics_api::trig::sin(x)
    }
    /// `dynamics_api::trig::cos`.
    pub extern "C" fn cos(x: f64) -> f64 {
        dynamics_api::trig::cos(x)
    }
    /// `dynamics_api::trig::sin_cos`, the sine to `out[0]`, the cosine to `out[1]`.
    ///
    /// # Safety
    /// `out` points to two writable `f64`s.
    pub unsafe extern "C" fn sin_cos(x: f64, out: *mut f64) {
        let (s, c) = dynamics_api::trig::sin_cos(x);
        // SAFETY: the caller passes two writable f64s.
        unsafe {
            *out = s;
            *out.add(1) = c;
        }
    }
    /// `f64::sin`.
    pub extern "C" fn std_sin(x: f64) -> f64 {
        x.sin()
    }
    /// `f64::cos`.
    pub extern "C" fn std_cos(x: f64) -> f64 {
        x.cos()
    }
    /// `f64::tan`.
    pub extern "C" fn tan(x: f64) -> f64 {
        x.tan()
    }
    /// `f64::exp`.
    pub extern "C" fn exp(x: f64) -> f64 {
        x.exp()
    }
    /// `f64::ln`.
    pub extern "C" fn ln(x: f64) -> f64 {
        x.ln()
    }
    /// `f64::powf`.
    pub extern "C" fn powf(x: f64, e: f64) -> f64 {
        x.powf(e)
    }
}

/// `x^n` by repeated squaring, the sequence of products of `f64::powi` (LLVM's expansion of a
/// constant exponent and compiler-rt's `__powidf2` alike): the compiled code unrolls the
/// same products ([`dynamics_api::math::powi_by_squaring`], which a `no_std` build of the
/// generated code calls).
pub fn powi(x: f64, n: i32) -> f64 {
    dynamics_api::math::powi_by_squaring(x, n)
}

/// One operation; its operands are registers.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Op {
    /// A constant.
    Const(f64),
    /// Slot of the base frame.
    Base(u32),
    /// Slot of the state frame.
    State(u32),
    /// `a + b`.
    Add(Reg, Reg),
    /// `a - b`.
    Sub(Reg, Reg),
    /// `a * b`.
    Mul(Reg, Reg),
    /// `a / b`.
    Div(Reg, Reg),
    /// `-a`.
    Neg(Reg),
    /// `a.sqrt()` (correctly rounded, an instruction in compiled code).
    Sqrt(Reg),
    /// `a.powi(n)`, see [`powi`].
    Powi(Reg, i32),
    /// `a.powf(e)`.
    Powf(Reg, f64),
    /// `f(a)`.
    Call(Fun, Reg),
    /// `dynamics_api::trig::sin_cos(a)`: the sine to the instruction's register, the cosine
    /// to the second register given here.
    SinCos(Reg, Reg),
}

impl Op {
    /// The registers read (at most two).
    fn reads(&self) -> ([Reg; 2], usize) {
        match *self {
            Op::Const(_) | Op::Base(_) | Op::State(_) => ([0, 0], 0),
            Op::Add(a, b) | Op::Sub(a, b) | Op::Mul(a, b) | Op::Div(a, b) => ([a, b], 2),
            Op::Neg(a)
            | Op::Sqrt(a)
            | Op::Powi(a, _)
            | Op::Powf(a, _)
            | Op::Call(_, a)
            | Op::SinCos(a, _) => ([a, 0], 1),
        }
    }

    fn map_reads(self, f: impl Fn(Reg) -> Reg) -> Op {
        match self {
            Op::Add(a, b) => Op::Add(f(a), f(b)),
            Op::Sub(a, b) => Op::Sub(f(a), f(b)),
            Op::Mul(a, b) => Op::Mul(f(a), f(b)),
            Op::Div(a, b) => Op::Div(f(a), f(b)),
            Op::Neg(a) => Op::Neg(f(a)),
            Op::Sqrt(a) => Op::Sqrt(f(a)),
            Op::Powi(a, n) => Op::Powi(f(a), n),
            Op::Powf(a, e) => Op::Powf(f(a), e),
            Op::Call(g, a) => Op::Call(g, f(a)),
            Op::SinCos(a, c) => Op::SinCos(f(a), c),
            op => op,
        }
    }

    /// Whether the operation is arithmetic (counted in [`Tape::arithmetic`]), not a load.
    pub fn is_arithmetic(&self) -> bool {
        !matches!(self, Op::Const(_) | Op::Base(_) | Op::State(_))
    }
}

/// One instruction: `op` into register `dst`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Instr {
    /// The register written.
    pub dst: Reg,
    /// What is computed.
    pub op: Op,
}

/// A register-allocated tape (see the module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct Tape {
    instrs: Vec<Instr>,
    outputs: Vec<Reg>,
    n_regs: usize,
    n_base: usize,
    n_state: usize,
    prog: Program,
}

/// What an interpreter step computes into `file[dst]` (the operands are `file[a]`, `file[b]`,
/// `file[c]`). The fused steps round as the two operations they replace do.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
enum Kind {
    Add,
    Sub,
    Mul,
    Div,
    Neg,
    Sqrt,
    /// `a * a`, which is `a.powi(2)`.
    Square,
    /// `powi(a, b as i32)`.
    Powi,
    /// `a.powf(file[b])`.
    Powf,
    Sin,
    Cos,
    StdSin,
    StdCos,
    Tan,
    Exp,
    Ln,
    /// `sin a` to `dst`, `cos a` to `file[b]`.
    SinCos,
    /// `(a * b) + c`.
    MulAdd,
    /// `(a * b) - c`.
    MulSub,
    /// `c - (a * b)`.
    SubMul,
    /// `(a * b) * c`.
    MulMul,
}

/// One step of the interpreter (16 bytes: the operation and four indices of the file).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Step {
    kind: Kind,
    dst: u32,
    a: u32,
    b: u32,
    c: u32,
}

/// The interpreter's form of a tape, built with it: every operand is an index of one file
/// `[constants | base frame | state frame | registers]`, so constants and loads are copied in
/// once per run instead of being steps, and a multiplication whose product only the next
/// operation reads is fused into it. Every index is below `len` by construction.
#[derive(Debug, Clone, PartialEq, Default)]
struct Program {
    steps: Vec<Step>,
    consts: Vec<f64>,
    /// The file index of each output.
    out: Vec<u32>,
    /// The file's length.
    len: usize,
}

impl Program {
    /// The program of the allocated `instrs` (registers below `n_regs`, loads within
    /// `n_base` and `n_state`).
    fn new(
        instrs: &[Instr],
        outputs: &[Reg],
        n_regs: usize,
        n_base: usize,
        n_state: usize,
    ) -> Program {
        let mut consts: Vec<f64> = Vec::new();
        let mut const_at: HashMap<u64, u32> = HashMap::new();
        for ins in instrs {
            let c = match ins.op {
                Op::Const(c) | Op::Powf(_, c) => c,
                _ => continue,
            };
            const_at.entry(c.to_bits()).or_insert_with(|| {
                consts.push(c);
                (consts.len() - 1) as u32
            });
        }
        let base0 = consts.len();
        let state0 = base0 + n_base;
        let reg0 = state0 + n_state;
        let len = reg0 + n_regs;
        // Where each register's current value is in the file.
        let mut loc: Vec<u32> = (0..n_regs).map(|r| (reg0 + r) as u32).collect();
        let mut steps: Vec<Step> = Vec::with_capacity(instrs.len());
        for ins in instrs {
            let d = ins.dst as usize;
            let at = |r: Reg| loc[r as usize];
            let step = |kind, a, b| Step {
                kind,
                dst: (reg0 + d) as u32,
                a,
                b,
                c: 0,
            };
            let st = match ins.op {
                Op::Const(c) => {
                    loc[d] = const_at[&c.to_bits()];
                    continue;
                }
                Op::Base(i) => {
                    loc[d] = (base0 + i as usize) as u32;
                    continue;
                }
                Op::State(i) => {
                    loc[d] = (state0 + i as usize) as u32;
                    continue;
                }
                Op::Add(a, b) => step(Kind::Add, at(a), at(b)),
                Op::Sub(a, b) => step(Kind::Sub, at(a), at(b)),
                Op::Mul(a, b) => step(Kind::Mul, at(a), at(b)),
                Op::Div(a, b) => step(Kind::Div, at(a), at(b)),
                Op::Neg(a) => step(Kind::Neg, at(a), 0),
                Op::Sqrt(a) => step(Kind::Sqrt, at(a), 0),
                Op::Powi(a, 2) => step(Kind::Square, at(a), 0),
                Op::Powi(a, n) => step(Kind::Powi, at(a), n as u32),
                Op::Powf(a, e) => step(Kind::Powf, at(a), const_at[&e.to_bits()]),
                Op::Call(f, a) => {
                    let kind = match f {
                        Fun::Sin => Kind::Sin,
                        Fun::Cos => Kind::Cos,
                        Fun::StdSin => Kind::StdSin,
                        Fun::StdCos => Kind::StdCos,
                        Fun::Tan => Kind::Tan,
                        Fun::Exp => Kind::Exp,
                        Fun::Ln => Kind::Ln,
                    };
                    step(kind, at(a), 0)
                }
                Op::SinCos(a, c) => step(Kind::SinCos, at(a), (reg0 + c as usize) as u32),
            };
            if let Op::SinCos(_, c) = ins.op {
                loc[c as usize] = (reg0 + c as usize) as u32;
            }
            loc[d] = (reg0 + d) as u32;
            steps.push(st);
        }
        let out: Vec<u32> = outputs.iter().map(|&o| loc[o as usize]).collect();
        let steps = fuse(steps, &out, len);
        Program {
            steps,
            consts,
            out,
            len,
        }
    }
}

/// The file indices a step reads (at most three).
fn step_reads(s: &Step) -> ([u32; 3], usize) {
    match s.kind {
        Kind::Add | Kind::Sub | Kind::Mul | Kind::Div | Kind::Powf => ([s.a, s.b, 0], 2),
        Kind::MulAdd | Kind::MulSub | Kind::SubMul | Kind::MulMul => ([s.a, s.b, s.c], 3),
        _ => ([s.a, 0, 0], 1),
    }
}

/// Fuses each multiplication whose product only the next step reads (once) into that step,
/// where it is an `Add`, a `Sub` or a `Mul`: the same two roundings, one dispatch fewer.
fn fuse(steps: Vec<Step>, out: &[u32], len: usize) -> Vec<Step> {
    let n = steps.len();
    // dead[i]: step i's result is not read after step i + 1 (nor an output).
    let mut dead = vec![false; n];
    let mut live = vec![false; len];
    for &o in out {
        live[o as usize] = true;
    }
    for j in (0..n).rev() {
        if j > 0 {
            let d = steps[j - 1].dst;
            dead[j - 1] = steps[j].dst == d || !live[d as usize];
        }
        let s = &steps[j];
        live[s.dst as usize] = false;
        if s.kind == Kind::SinCos {
            live[s.b as usize] = false;
        }
        let (r, k) = step_reads(s);
        for &x in &r[..k] {
            live[x as usize] = true;
        }
    }
    let mut fused = Vec::with_capacity(n);
    let mut i = 0;
    while i < n {
        let s = steps[i];
        if s.kind == Kind::Mul && dead[i] && i + 1 < n {
            let t = steps[i + 1];
            let m = s.dst;
            let two = matches!(t.kind, Kind::Add | Kind::Sub | Kind::Mul);
            // The other operand of the next step, and whether the product is its left one.
            let other = match (t.a == m, t.b == m) {
                (true, false) => Some((t.b, true)),
                (false, true) => Some((t.a, false)),
                _ => None,
            };
            if let (true, Some((c, left))) = (two, other) {
                // Addition and multiplication commute bit for bit; subtraction does not.
                let kind = match (t.kind, left) {
                    (Kind::Add, _) => Kind::MulAdd,
                    (Kind::Mul, _) => Kind::MulMul,
                    (Kind::Sub, true) => Kind::MulSub,
                    _ => Kind::SubMul,
                };
                fused.push(Step {
                    kind,
                    dst: t.dst,
                    a: s.a,
                    b: s.b,
                    c,
                });
                i += 2;
                continue;
            }
        }
        fused.push(s);
        i += 1;
    }
    fused
}

/// A tape in SSA form: every value its own virtual register, loads and constants shared.
#[derive(Debug, Default)]
pub struct Builder {
    /// `ops[v]` defines virtual register `v`; a `SinCos` defines `v` (sine) and `v + 1`
    /// (cosine, whose own entry is a placeholder).
    ops: Vec<Op>,
    consts: HashMap<u64, Reg>,
    base: HashMap<u32, Reg>,
    state: HashMap<u32, Reg>,
}

/// The placeholder for the second value of a `SinCos`.
const SECOND: Op = Op::Const(f64::NAN);

impl Builder {
    /// An empty tape.
    pub fn new() -> Builder {
        Builder::default()
    }

    fn push(&mut self, op: Op) -> Reg {
        self.ops.push(op);
        (self.ops.len() - 1) as Reg
    }

    /// Virtual registers so far.
    pub fn len(&self) -> usize {
        self.ops.len()
    }

    /// Whether nothing was added.
    pub fn is_empty(&self) -> bool {
        self.ops.is_empty()
    }

    /// A constant (one register per distinct value).
    pub fn constant(&mut self, c: f64) -> Reg {
        if let Some(&r) = self.consts.get(&c.to_bits()) {
            return r;
        }
        let r = self.push(Op::Const(c));
        self.consts.insert(c.to_bits(), r);
        r
    }

    /// Slot `i` of the base frame.
    pub fn base(&mut self, i: u32) -> Reg {
        if let Some(&r) = self.base.get(&i) {
            return r;
        }
        let r = self.push(Op::Base(i));
        self.base.insert(i, r);
        r
    }

    /// Slot `i` of the state frame.
    pub fn state(&mut self, i: u32) -> Reg {
        if let Some(&r) = self.state.get(&i) {
            return r;
        }
        let r = self.push(Op::State(i));
        self.state.insert(i, r);
        r
    }

    /// An arithmetic operation or a call on earlier virtual registers (not a load, a
    /// constant or a `SinCos`: see [`Builder::sin_cos`]).
    pub fn op(&mut self, op: Op) -> Reg {
        debug_assert!(op.is_arithmetic() && !matches!(op, Op::SinCos(..)));
        self.push(op)
    }

    /// `(sin a, cos a)` by one `dynamics_api::trig::sin_cos`.
    pub fn sin_cos(&mut self, a: Reg) -> (Reg, Reg) {
        let s = self.push(Op::SinCos(a, 0));
        let c = self.push(SECOND);
        (s, c)
    }

    /// The tape computing `outputs`, with registers allocated; dead values dropped.
    /// `n_base` and `n_state` bound the frames' lengths; the tape's are what its loads reach
    /// (checked by [`Tape::run`]).
    pub fn finish(self, outputs: &[Reg], n_base: usize, n_state: usize) -> Tape {
        let n = self.ops.len();
        let is_second = |v: usize| v > 0 && matches!(self.ops[v - 1], Op::SinCos(..));
        // Liveness: which values are needed, and the last instruction reading each.
        let mut live = vec![false; n];
        for &o in outputs {
            live[o as usize] = true;
        }
        for v in (0..n).rev() {
            if is_second(v) && live[v] {
                live[v - 1] = true;
            }
            if live[v] && !is_second(v) {
                let (r, k) = self.ops[v].reads();
                for &x in &r[..k] {
                    live[x as usize] = true;
                }
            }
        }
        const OUT: usize = usize::MAX;
        let mut last = vec![0usize; n];
        for v in 0..n {
            if live[v] && !is_second(v) {
                let (r, k) = self.ops[v].reads();
                for &x in &r[..k] {
                    last[x as usize] = v;
                }
            }
        }
        for &o in outputs {
            last[o as usize] = OUT;
        }
        let mut phys = vec![Reg::MAX; n];
        let mut free: Vec<Reg> = Vec::new();
        let mut n_regs: Reg = 0;
        let mut alloc = |free: &mut Vec<Reg>| {
            free.pop().unwrap_or_else(|| {
                n_regs += 1;
                n_regs - 1
            })
        };
        let mut instrs = Vec::with_capacity(n);
        for v in 0..n {
            if !live[v] || is_second(v) {
                continue;
            }
            let op = self.ops[v].map_reads(|x| phys[x as usize]);
            // Operands read for the last time free their registers first (an instruction
            // reads before it writes).
            let (r, k) = self.ops[v].reads();
            for (i, &x) in r[..k].iter().enumerate() {
                if last[x as usize] == v && !r[..i].contains(&x) {
                    free.push(phys[x as usize]);
                }
            }
            let dst = alloc(&mut free);
            phys[v] = dst;
            let op = match op {
                Op::SinCos(a, _) => {
                    let c = alloc(&mut free);
                    phys[v + 1] = c;
                    Op::SinCos(a, c)
                }
                op => op,
            };
            instrs.push(Instr { dst, op });
            // A value nobody reads frees its register at once.
            if last[v] == 0 && !outputs.contains(&(v as Reg)) {
                free.push(dst);
            }
            if matches!(op, Op::SinCos(..))
                && last[v + 1] == 0
                && !outputs.contains(&((v + 1) as Reg))
            {
                free.push(phys[v + 1]);
            }
        }
        // What `run` relies on to index without checks: the frames' lengths are the loads'
        // reach (within the bounds given).
        let (mut reach_base, mut reach_state) = (0, 0);
        for ins in &instrs {
            match ins.op {
                Op::Base(i) => reach_base = reach_base.max(i as usize + 1),
                Op::State(i) => reach_state = reach_state.max(i as usize + 1),
                _ => {}
            }
        }
        assert!(
            reach_base <= n_base && reach_state <= n_state,
            "a load outside its frame"
        );
        let outputs: Vec<Reg> = outputs.iter().map(|&o| phys[o as usize]).collect();
        let n_regs = n_regs as usize;
        let prog = Program::new(&instrs, &outputs, n_regs, reach_base, reach_state);
        Tape {
            instrs,
            outputs,
            n_regs,
            n_base: reach_base,
            n_state: reach_state,
            prog,
        }
    }
}

impl Tape {
    /// The instructions, in order.
    pub fn instrs(&self) -> &[Instr] {
        &self.instrs
    }

    /// The registers holding the outputs after the last instruction.
    pub fn outputs(&self) -> &[Reg] {
        &self.outputs
    }

    /// Registers a run needs.
    pub fn n_regs(&self) -> usize {
        self.n_regs
    }

    /// Length of the base frame read.
    pub fn n_base(&self) -> usize {
        self.n_base
    }

    /// Length of the state frame read.
    pub fn n_state(&self) -> usize {
        self.n_state
    }

    /// Arithmetic operations and calls (loads and constants not counted).
    pub fn arithmetic(&self) -> usize {
        self.instrs.iter().filter(|i| i.op.is_arithmetic()).count()
    }

    /// Scratch values [`Tape::run`] needs: the interpreter's file of constants, frames and
    /// registers.
    pub fn scratch_len(&self) -> usize {
        self.prog.len
    }

    /// Interpreter steps per run (the arithmetic operations, some pairs fused into one).
    pub fn steps(&self) -> usize {
        self.prog.steps.len()
    }

    /// Runs the tape: `scratch` holds at least [`Tape::scratch_len`] values, `out` receives
    /// the outputs. Panics if a frame or a buffer is too short.
    pub fn run(&self, base: &[f64], state: &[f64], scratch: &mut [f64], out: &mut [f64]) {
        assert!(out.len() >= self.outputs.len(), "tape output too short");
        self.run_with(base, state, scratch, |k, v| out[k] = v);
    }

    /// [`Tape::run`], handing output `k` to `store(k, value)` (each once, in order).
    #[inline]
    pub fn run_with(
        &self,
        base: &[f64],
        state: &[f64],
        scratch: &mut [f64],
        mut store: impl FnMut(usize, f64),
    ) {
        let p = &self.prog;
        assert!(
            base.len() >= self.n_base && state.len() >= self.n_state && scratch.len() >= p.len,
            "tape frames too short"
        );
        let (nc, nb, ns) = (p.consts.len(), self.n_base, self.n_state);
        scratch[..nc].copy_from_slice(&p.consts);
        scratch[nc..nc + nb].copy_from_slice(&base[..nb]);
        scratch[nc + nb..nc + nb + ns].copy_from_slice(&state[..ns]);
        let f = scratch.as_mut_ptr();
        // SAFETY: `Program::new` built every index of every step and output below `p.len`,
        // and `scratch` was checked to hold `p.len` values.
        unsafe {
            let r = |x: u32| *f.add(x as usize);
            for s in &p.steps {
                let v = match s.kind {
                    Kind::Add => r(s.a) + r(s.b),
                    Kind::Sub => r(s.a) - r(s.b),
                    Kind::Mul => r(s.a) * r(s.b),
                    Kind::Div => r(s.a) / r(s.b),
                    Kind::MulAdd => r(s.a) * r(s.b) + r(s.c),
                    Kind::MulSub => r(s.a) * r(s.b) - r(s.c),
                    Kind::SubMul => r(s.c) - r(s.a) * r(s.b),
                    Kind::MulMul => r(s.a) * r(s.b) * r(s.c),
                    Kind::Neg => -r(s.a),
                    Kind::Sqrt => r(s.a).sqrt(),
                    Kind::Square => {
                        let a = r(s.a);
                        a * a
                    }
                    Kind::Powi => powi(r(s.a), s.b as i32),
                    Kind::Powf => elem::powf(r(s.a), r(s.b)),
                    Kind::Sin => dynamics_api::trig::sin(r(s.a)),
                    Kind::Cos => dynamics_api::trig::cos(r(s.a)),
                    Kind::StdSin => r(s.a).sin(),
                    Kind::StdCos => r(s.a).cos(),
                    Kind::Tan => r(s.a).tan(),
                    Kind::Exp => r(s.a).exp(),
                    Kind::Ln => r(s.a).ln(),
                    Kind::SinCos => {
                        let (sn, co) = dynamics_api::trig::sin_cos(r(s.a));
                        *f.add(s.b as usize) = co;
                        sn
                    }
                };
                *f.add(s.dst as usize) = v;
            }
            for (k, &x) in p.out.iter().enumerate() {
                store(k, r(x));
            }
        }
    }

    /// Runs the tape into a new vector, with scratch of its own.
    pub fn eval(&self, base: &[f64], state: &[f64]) -> Vec<f64> {
        let mut scratch = vec![0.0; self.prog.len];
        let mut out = vec![0.0; self.outputs.len()];
        self.run(base, state, &mut scratch, &mut out);
        out
    }

    /// The roots of `g` node by node: symbol `s` is slot `s` of the base frame (the state
    /// frame is empty). `Add` folds `acc + k * t` from its constant, `Mul` folds `acc * b^e`
    /// from 1 (`powi` for exponents that are `i32`s, `powf` otherwise), functions are the C
    /// library's: the semantics the checks at generation time were written against.
    pub fn from_graph(g: &Graph, roots: &[Id]) -> Tape {
        let order = g.topo(roots);
        let mut b = Builder::new();
        let mut reg: HashMap<Id, Reg> = HashMap::with_capacity(order.len());
        for id in order {
            let v = match g.node(id) {
                Node::Num(n) => b.constant(n.to_f64()),
                Node::Pi => b.constant(std::f64::consts::PI),
                Node::Sym(s) => b.base(s.0),
                Node::Add(ts, c) => {
                    let mut acc = b.constant(c.to_f64());
                    for &(t, k) in ts.iter() {
                        let k = b.constant(k.to_f64());
                        let kt = b.op(Op::Mul(k, reg[&t]));
                        acc = b.op(Op::Add(acc, kt));
                    }
                    acc
                }
                Node::Mul(fs) => {
                    let mut acc = b.constant(1.0);
                    for &(x, e) in fs.iter() {
                        let p = match e.as_int().and_then(|n| i32::try_from(n).ok()) {
                            Some(n) => b.op(Op::Powi(reg[&x], n)),
                            None => b.op(Op::Powf(reg[&x], e.to_f64())),
                        };
                        acc = b.op(Op::Mul(acc, p));
                    }
                    acc
                }
                Node::Call(f, a) => {
                    let f = match f {
                        Func::Sin => Fun::StdSin,
                        Func::Cos => Fun::StdCos,
                        Func::Tan => Fun::Tan,
                        Func::Exp => Fun::Exp,
                        Func::Ln => Fun::Ln,
                        Func::Sqrt => {
                            let v = b.op(Op::Sqrt(reg[a]));
                            reg.insert(id, v);
                            continue;
                        }
                    };
                    b.op(Op::Call(f, reg[a]))
                }
            };
            reg.insert(id, v);
        }
        let outputs: Vec<Reg> = roots.iter().map(|r| reg[r]).collect();
        b.finish(&outputs, g.n_symbols(), 0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn powi_is_the_standard_library_s_bit_for_bit() {
        let mut x = 0.37_f64;
        for _ in 0..2000 {
            x = (x * 7.31 + 0.113).fract() * 6.0 - 3.0;
            for n in -9..=9 {
                let (a, b) = (powi(x, n), x.powi(n));
                assert!(
                    a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan()),
                    "{x}^{n}"
                );
            }
        }
    }

    #[test]
    fn registers_are_reused_once_their_values_are_read() {
        // ((s0 + s1) * s2) - s3, with a dead value in the middle.
        let mut b = Builder::new();
        let (s0, s1, s2, s3) = (b.state(0), b.state(1), b.state(2), b.state(3));
        let a = b.op(Op::Add(s0, s1));
        let _dead = b.op(Op::Mul(s0, s0));
        let m = b.op(Op::Mul(a, s2));
        let d = b.op(Op::Sub(m, s3));
        let t = b.finish(&[d, a], 0, 4);
        assert_eq!(t.instrs().len(), 7);
        assert!(t.n_regs() <= 4, "{} registers", t.n_regs());
        let out = t.eval(&[], &[1.0, 2.0, 3.0, 4.0]);
        assert_eq!(out, vec![5.0, 3.0]);
    }

    #[test]
    fn sin_cos_writes_both_registers() {
        let mut b = Builder::new();
        let x = b.state(0);
        let (s, c) = b.sin_cos(x);
        let y = b.op(Op::Add(s, c));
        let t = b.finish(&[y, c], 0, 1);
        let out = t.eval(&[], &[0.7]);
        let (s0, c0) = dynamics_api::trig::sin_cos(0.7);
        assert_eq!(out, vec![s0 + c0, c0]);
    }
}
