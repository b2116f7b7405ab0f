//! The generated code's statements lowered into [`Tape`]s: the CSE'd graph is scheduled,
//! named and written by the emitter exactly as for the generated file, and each statement
//! (`let t3 = c_q2 * t1 - 0.5 * self.k[2];`) is parsed back with `syn` and lowered one
//! operation at a time, with Rust's own precedence and left-to-right association. So a tape
//! performs the generated code's operations in the generated code's order: the same
//! roundings, and with `dynamics_api::trig::sin_cos` for every angle (the generated code's
//! `sin_cos_n` lanes are equal to it bit for bit), the same values bit for bit.

use super::{emit_inner, sanitize, BlockTokens, Captured, Trig};
use crate::model::Model;
use crate::tape::{Builder, Fun, Op, Reg, Tape};
use proc_macro2::TokenStream;
use std::collections::HashMap;
use syn::{BinOp, Expr, Lit, Pat, Stmt, UnOp};

/// Why a model's emitted statements could not be lowered into a tape (a statement of a
/// shape the lowering does not know: a bug of this crate, never of a description).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum TapeError {
    /// A statement or expression the lowering does not take.
    #[error("the emitted code `{0}` is not lowered into a tape")]
    Unsupported(String),
    /// A name read before it is bound.
    #[error("the emitted code reads `{0}`, which nothing binds")]
    Unbound(String),
}

/// Every tape of one model, and the layout of their frames.
///
/// The *state* frame is `[q1.., q2, q1dot.., q2dot, qdd..]` (`3 (N + 1)` values; the
/// accelerations only for [`Tapes::jac`]). The *base* frame holds every symbol of the
/// emitter's graph at its index (the parameters at [`Tapes::params`], the lumped parameters
/// at the slots of [`Tapes::lumped`]), then the parameter-only constants `k` from
/// [`Tapes::k_offset`] on: [`Tapes::base`] fills it for a parameter set.
#[derive(Debug, Clone, PartialEq)]
pub struct Tapes {
    /// The generated `terms`: `m11` (row-major), `m12`, `m22`, `h1`, `h2`, `potential`,
    /// `energy`, `b` (row-major), `a`.
    pub terms: Tape,
    /// The generated `potential`.
    pub potential: Tape,
    /// `linearize`'s first block: `M` (full, row-major), then `h`.
    pub mh: Tape,
    /// `linearize`'s second block: `d(M qdd + h)_i / d(q, qd)_k`, row-major `(n, 2n)` (with
    /// the first block's statements, whose names it reads).
    pub jac: Tape,
    /// Damping then friction per coordinate (a model with a `[dissipation]` table).
    pub dissipation: Option<Tape>,
    /// The drawing's points, `x, y, z` each.
    pub points: Option<Tape>,
    /// Each lumped parameter: its base slot and its definition, in order (each reads the
    /// base frame, the earlier ones set).
    pub lumped: Vec<(u32, Tape)>,
    /// The constants `k`, of the base frame (lumped parameters set).
    pub k: Tape,
    /// Base slot of `k[0]`.
    pub k_offset: usize,
    /// `[control] energy_target`, of the base frame.
    pub energy_target: Option<Tape>,
    /// Base slot of each physical parameter, in declaration order.
    pub params: Vec<u32>,
    /// Length of the base frame.
    pub n_base: usize,
    /// Length of the state frame.
    pub n_state: usize,
}

impl Tapes {
    /// The base frame for the physical parameters `params` (declaration order): symbols
    /// not set are NaN.
    pub fn base(&self, params: &[f64]) -> Vec<f64> {
        let mut base = vec![f64::NAN; self.n_base];
        for (&s, &x) in self.params.iter().zip(params) {
            base[s as usize] = x;
        }
        for (s, t) in &self.lumped {
            base[*s as usize] = t.eval(&base, &[])[0];
        }
        let k = self.k.eval(&base, &[]);
        base[self.k_offset..self.k_offset + k.len()].copy_from_slice(&k);
        base
    }

    /// Every tape, for counts and compilation: `(name, tape)`.
    pub fn all(&self) -> Vec<(&'static str, &Tape)> {
        let mut v = vec![
            ("terms", &self.terms),
            ("potential", &self.potential),
            ("mh", &self.mh),
            ("jac", &self.jac),
        ];
        v.extend(self.points.iter().map(|t| ("points", t)));
        v
    }
}

/// The tapes of `model`: the emitter run as for the generated file (default [`Trig`], with
/// no file assembled), its blocks lowered.
pub fn tapes(model: &Model) -> Result<Tapes, TapeError> {
    let (_, cap) = emit_inner(model, Trig::Inline, None);
    lower(model, &cap)
}

/// Where a bare name in emitted code points.
enum Name {
    State(u32),
    Base(u32),
}

struct Names {
    /// Coordinates, velocities and `qdd_i` of the methods.
    state: HashMap<String, u32>,
    /// Parameters and lumped parameters (bare in `new`, `self.params.x` and `self.x` in
    /// methods).
    params: HashMap<String, u32>,
    k_offset: u32,
}

fn lower(model: &Model, cap: &Captured) -> Result<Tapes, TapeError> {
    let coords = model.coords();
    let vels = model.velocities();
    let n = coords.len();
    let mut state = HashMap::new();
    for (i, s) in coords.iter().chain(&vels).enumerate() {
        if let Some(name) = cap.state_names.get(s) {
            state.insert(name.clone(), i as u32);
        }
    }
    for i in 0..n {
        state.insert(format!("qdd_{i}"), (2 * n + i) as u32);
    }
    let mut params = HashMap::new();
    for p in &model.params {
        params.insert(sanitize(&p.name), p.sym.0);
    }
    for l in &model.lumped {
        params.insert(sanitize(&l.name), l.sym.0);
    }
    let k_offset = cap.n_symbols;
    let n_k = cap.k.exprs.len();
    let names = Names {
        state,
        params,
        k_offset: k_offset as u32,
    };
    let n_base = k_offset + n_k;
    let n_state = 3 * n;
    let method = |b: &BlockTokens| Lowering::block(&names, false, b, n_base, n_state);
    let one = |t: &TokenStream, ctor: bool| {
        Lowering::block(
            &names,
            ctor,
            &BlockTokens {
                stmts: Vec::new(),
                exprs: vec![t.clone()],
            },
            n_base,
            n_state,
        )
    };
    Ok(Tapes {
        terms: method(&cap.terms)?,
        potential: method(&cap.potential)?,
        mh: method(&cap.mh)?,
        // The second block reads the first's names: its tape runs both (the first's
        // outputs unused).
        jac: method(&BlockTokens {
            stmts: cap.mh.stmts.iter().chain(&cap.jac.stmts).cloned().collect(),
            exprs: cap.jac.exprs.clone(),
        })?,
        dissipation: cap.dissipation.as_ref().map(method).transpose()?,
        points: cap.points.as_ref().map(method).transpose()?,
        lumped: model
            .lumped
            .iter()
            .zip(&cap.lumped)
            .map(|(l, t)| Ok((l.sym.0, one(t, true)?)))
            .collect::<Result<_, TapeError>>()?,
        k: Lowering::block(&names, true, &cap.k, n_base, n_state)?,
        k_offset,
        energy_target: cap
            .energy_target
            .as_ref()
            .map(|t| one(t, false))
            .transpose()?,
        params: model.params.iter().map(|p| p.sym.0).collect(),
        n_base,
        n_state,
    })
}

struct Lowering<'a> {
    b: Builder,
    locals: HashMap<String, Reg>,
    names: &'a Names,
    /// In `new`: parameters are bare names, nothing reads `self`.
    ctor: bool,
}

fn unsupported(t: &impl quote::ToTokens) -> TapeError {
    let mut s = t.to_token_stream().to_string();
    if s.len() > 120 {
        let mut end = 117;
        while !s.is_char_boundary(end) {
            end -= 1;
        }
        s.truncate(end);
        s.push_str("...");
    }
    TapeError::Unsupported(s)
}

impl<'a> Lowering<'a> {
    fn block(
        names: &'a Names,
        ctor: bool,
        blk: &BlockTokens,
        n_base: usize,
        n_state: usize,
    ) -> Result<Tape, TapeError> {
        let mut l = Lowering {
            b: Builder::new(),
            locals: HashMap::new(),
            names,
            ctor,
        };
        for s in &blk.stmts {
            let stmt: Stmt = syn::parse2(s.clone()).map_err(|_| unsupported(s))?;
            l.stmt(&stmt)?;
        }
        let mut out = Vec::with_capacity(blk.exprs.len());
        for e in &blk.exprs {
            let expr: Expr = syn::parse2(e.clone()).map_err(|_| unsupported(e))?;
            out.push(l.expr(&expr)?);
        }
        Ok(l.b.finish(&out, n_base, n_state))
    }

    fn bind(&mut self, pat: &Pat, r: Reg) -> Result<(), TapeError> {
        match pat {
            Pat::Ident(p) => {
                self.locals.insert(p.ident.to_string(), r);
                Ok(())
            }
            Pat::Wild(_) => Ok(()),
            p => Err(unsupported(p)),
        }
    }

    fn stmt(&mut self, s: &Stmt) -> Result<(), TapeError> {
        let Stmt::Local(local) = s else {
            return Err(unsupported(s));
        };
        let Some(init) = &local.init else {
            return Err(unsupported(s));
        };
        let e = &*init.expr;
        match &local.pat {
            Pat::Tuple(t) if t.elems.len() == 2 => {
                if let (Pat::Slice(sins), Pat::Slice(coss)) = (&t.elems[0], &t.elems[1]) {
                    // `let ([s_a, ..], [c_a, ..]) = trig::sin_cos_n([a, ..]);`
                    let args = match e {
                        Expr::Call(c) if path_is(&c.func, &["trig", "sin_cos_n"]) => {
                            match c.args.first() {
                                Some(Expr::Array(a)) if c.args.len() == 1 => &a.elems,
                                _ => return Err(unsupported(s)),
                            }
                        }
                        _ => return Err(unsupported(s)),
                    };
                    if sins.elems.len() != args.len() || coss.elems.len() != args.len() {
                        return Err(unsupported(s));
                    }
                    for (i, a) in args.iter().enumerate() {
                        let a = self.expr(a)?;
                        let (sv, cv) = self.b.sin_cos(a);
                        self.bind(&sins.elems[i], sv)?;
                        self.bind(&coss.elems[i], cv)?;
                    }
                    return Ok(());
                }
                // `let (s_a, c_a) = trig::sin_cos(a);`
                let a = match e {
                    Expr::Call(c)
                        if path_is(&c.func, &["trig", "sin_cos"]) && c.args.len() == 1 =>
                    {
                        &c.args[0]
                    }
                    _ => return Err(unsupported(s)),
                };
                let a = self.expr(a)?;
                let (sv, cv) = self.b.sin_cos(a);
                self.bind(&t.elems[0], sv)?;
                self.bind(&t.elems[1], cv)
            }
            Pat::Ident(_) => {
                let r = self.expr(e)?;
                self.bind(&local.pat, r)
            }
            _ => Err(unsupported(s)),
        }
    }

    fn name(&mut self, n: &str) -> Result<Reg, TapeError> {
        if let Some(&r) = self.locals.get(n) {
            return Ok(r);
        }
        let found = if self.ctor {
            self.names.params.get(n).map(|&s| Name::Base(s))
        } else {
            self.names.state.get(n).map(|&s| Name::State(s))
        };
        match found {
            Some(Name::State(s)) => Ok(self.b.state(s)),
            Some(Name::Base(s)) => Ok(self.b.base(s)),
            None => Err(TapeError::Unbound(n.to_string())),
        }
    }

    fn constant(e: &Expr) -> Option<f64> {
        match e {
            Expr::Lit(l) => match &l.lit {
                Lit::Float(f) => f.base10_parse::<f64>().ok(),
                Lit::Int(i) => i.base10_parse::<i64>().ok().map(|i| i as f64),
                _ => None,
            },
            Expr::Unary(u) if matches!(u.op, UnOp::Neg(_)) => Self::constant(&u.expr).map(|x| -x),
            Expr::Paren(p) => Self::constant(&p.expr),
            Expr::Path(p) => {
                let segs: Vec<String> = p
                    .path
                    .segments
                    .iter()
                    .map(|s| s.ident.to_string())
                    .collect();
                let segs: Vec<&str> = segs.iter().map(|s| s.as_str()).collect();
                match segs.as_slice() {
                    ["f64", "NAN"] => Some(f64::NAN),
                    ["f64", "INFINITY"] => Some(f64::INFINITY),
                    ["f64", "NEG_INFINITY"] => Some(f64::NEG_INFINITY),
                    ["core" | "std", "f64", "consts", "PI"] => Some(std::f64::consts::PI),
                    _ => None,
                }
            }
            _ => None,
        }
    }

    fn expr(&mut self, e: &Expr) -> Result<Reg, TapeError> {
        if let Some(c) = Self::constant(e) {
            return Ok(self.b.constant(c));
        }
        Ok(match e {
            Expr::Paren(p) => self.expr(&p.expr)?,
            Expr::Group(g) => self.expr(&g.expr)?,
            Expr::Unary(u) if matches!(u.op, UnOp::Neg(_)) => {
                let a = self.expr(&u.expr)?;
                self.b.op(Op::Neg(a))
            }
            Expr::Binary(b) => {
                let (l, r) = (self.expr(&b.left)?, self.expr(&b.right)?);
                let op = match b.op {
                    BinOp::Add(_) => Op::Add(l, r),
                    BinOp::Sub(_) => Op::Sub(l, r),
                    BinOp::Mul(_) => Op::Mul(l, r),
                    BinOp::Div(_) => Op::Div(l, r),
                    _ => return Err(unsupported(e)),
                };
                self.b.op(op)
            }
            Expr::Path(p) if p.path.get_ident().is_some() && p.qself.is_none() => {
                self.name(&p.path.segments[0].ident.to_string())?
            }
            Expr::Field(f) if !self.ctor => {
                // `self.params.x` or `self.x`.
                let member = match &f.member {
                    syn::Member::Named(i) => i.to_string(),
                    _ => return Err(unsupported(e)),
                };
                let ok = match &*f.base {
                    Expr::Path(p) => p.path.is_ident("self"),
                    Expr::Field(g) => {
                        matches!(&g.member, syn::Member::Named(i) if i == "params")
                            && matches!(&*g.base, Expr::Path(p) if p.path.is_ident("self"))
                    }
                    _ => false,
                };
                match self.names.params.get(&member) {
                    Some(&s) if ok => self.b.base(s),
                    _ => return Err(unsupported(e)),
                }
            }
            Expr::Index(ix) if !self.ctor => {
                // `self.k[i]`.
                let is_k = matches!(&*ix.expr, Expr::Field(f)
                    if matches!(&f.member, syn::Member::Named(i) if i == "k")
                        && matches!(&*f.base, Expr::Path(p) if p.path.is_ident("self")));
                let i = match &*ix.index {
                    Expr::Lit(l) => match &l.lit {
                        Lit::Int(i) => i.base10_parse::<u32>().ok(),
                        _ => None,
                    },
                    _ => None,
                };
                match i {
                    Some(i) if is_k => self.b.base(self.names.k_offset + i),
                    _ => return Err(unsupported(e)),
                }
            }
            Expr::MethodCall(m) => {
                let a = self.expr(&m.receiver)?;
                let arg = |k: usize| m.args.get(k).and_then(Self::constant);
                let op = match (m.method.to_string().as_str(), m.args.len()) {
                    ("sqrt", 0) => Op::Sqrt(a),
                    ("sin", 0) => Op::Call(Fun::StdSin, a),
                    ("cos", 0) => Op::Call(Fun::StdCos, a),
                    ("tan", 0) => Op::Call(Fun::Tan, a),
                    ("exp", 0) => Op::Call(Fun::Exp, a),
                    ("ln", 0) => Op::Call(Fun::Ln, a),
                    ("powi", 1) => match arg(0) {
                        Some(n) if n == (n as i32) as f64 => Op::Powi(a, n as i32),
                        _ => return Err(unsupported(e)),
                    },
                    ("powf", 1) => match arg(0) {
                        Some(x) => Op::Powf(a, x),
                        None => return Err(unsupported(e)),
                    },
                    _ => return Err(unsupported(e)),
                };
                self.b.op(op)
            }
            Expr::Call(c) => {
                let math = |name: &str| path_is(&c.func, &["dynamics_api", "math", name]);
                let constant = |k: usize| c.args.get(k).and_then(Self::constant);
                let op = match c.args.len() {
                    1 if path_is(&c.func, &["trig", "sin"]) => {
                        Op::Call(Fun::Sin, self.expr(&c.args[0])?)
                    }
                    1 if path_is(&c.func, &["trig", "cos"]) => {
                        Op::Call(Fun::Cos, self.expr(&c.args[0])?)
                    }
                    1 if math("sqrt") => Op::Sqrt(self.expr(&c.args[0])?),
                    2 if math("powi") => match constant(1) {
                        Some(n) if n == (n as i32) as f64 => {
                            Op::Powi(self.expr(&c.args[0])?, n as i32)
                        }
                        _ => return Err(unsupported(e)),
                    },
                    2 if math("powf") => match constant(1) {
                        Some(x) => Op::Powf(self.expr(&c.args[0])?, x),
                        None => return Err(unsupported(e)),
                    },
                    _ => return Err(unsupported(e)),
                };
                self.b.op(op)
            }
            _ => return Err(unsupported(e)),
        })
    }
}

/// Whether `e` is the path `segs` (`trig::sin`).
fn path_is(e: &Expr, segs: &[&str]) -> bool {
    match e {
        Expr::Path(p) => {
            p.qself.is_none()
                && p.path.segments.len() == segs.len()
                && p.path.segments.iter().zip(segs).all(|(s, w)| s.ident == w)
        }
        _ => false,
    }
}
