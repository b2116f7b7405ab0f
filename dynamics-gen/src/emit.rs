//! Rust source for a model: a parameter struct, a system struct holding the lumped
//! parameters and every parameter-only subexpression (computed once in `new`), and
//! allocation-free methods over fixed-size nalgebra types, formatted with prettyplease.

use crate::cse::{self, Schedule};
use crate::desc::Func;
use crate::expr::{Graph, Id, Node, Sym};
use crate::hash::{FastMap, FastSet};
use crate::hoist::Abstraction;
use crate::model::Model;
use crate::num::Num;
use crate::trig::TrigLowering;
use proc_macro2::TokenStream;
use quote::{format_ident, quote};

mod assemble;
mod lanes;
mod pipeline;
mod points;
mod to_tape;
mod tokens;

use pipeline::emit_inner;

use assemble::assemble;
pub use assemble::doc_text;
pub use to_tape::{tapes, TapeError, Tapes};
use tokens::{
    field, float, grouped_product, grouped_sum, ident, labels_for, num_tokens, sanitize, signature,
    to_upper_snake, wrap, Prec, Shape, MAX_FLAT,
};

/// Operation counts of one generated function.
#[derive(Debug, Clone, PartialEq)]
pub struct FnStats {
    /// The generated method's name (`m11`, `h1`, `b`, `a`, `terms`, `linearize`, ...).
    pub name: String,
    /// Operations of the expression trees, every shared node recomputed ("before CSE").
    pub ops_before: f64,
    /// Operations of the emitted code, each shared node once ("after CSE"), not counting
    /// the parameter-only work done once in `new` nor a numeric Cholesky solve.
    pub ops_after: u64,
}

/// What [`emit`] measured.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Stats {
    /// One entry per generated method, in the order emitted.
    pub functions: Vec<FnStats>,
    /// Parameter-only constants computed once per parameter set.
    pub precomputed: usize,
    /// Nodes in the expression graph after derivation.
    pub nodes: usize,
    /// True when a constant of the emitted code is not finite (an overflow in the
    /// derivation); [`crate::generate`] turns it into a located error.
    pub non_finite: bool,
}

impl Stats {
    /// The counts of one function.
    pub fn function(&self, name: &str) -> Option<&FnStats> {
        self.functions.iter().find(|f| f.name == name)
    }
}

/// Generated source with its statistics.
#[derive(Debug, Clone)]
pub struct Emitted {
    /// The formatted Rust source of the system's module.
    pub code: String,
    /// What was measured while emitting it.
    pub stats: Stats,
}

/// How symbols are written: inside methods (`self.params.m1`) or inside `new` (`m1`).
#[derive(Clone, Copy, PartialEq)]
enum Scope {
    Method,
    Constructor,
}

/// How the generated code computes `sin` and `cos`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum Trig {
    /// `dynamics_api::trig` (inlined, one shared range reduction; within 2 ulp of the C
    /// library, see its documentation), the angles of one block together in SIMD lanes
    /// (`trig::sin_cos_n`) when there are two or more.
    #[default]
    Inline,
    /// As [`Trig::Inline`] with one `trig::sin_cos` per angle (the code before the lanes):
    /// for comparisons. Both give the same values bit for bit.
    InlineEach,
    /// `f64::sin_cos`, `f64::sin`, `f64::cos` (the C library): for comparisons.
    Std,
}

struct Emitter<'m> {
    model: &'m Model,
    trig: Trig,
    /// Set when the code calls `trig::` (so that the file imports it only then).
    trig_used: std::cell::Cell<bool>,
    /// Set while emitting `terms_x4`: state-dependent values are `dynamics_api::lanes::X4`.
    x4: std::cell::Cell<bool>,
    g: Graph,
    lowering: TrigLowering,
    /// Local name of each coordinate and velocity.
    state_names: FastMap<Sym, String>,
    /// Accelerations, as auxiliary symbols of the linearization.
    qdd: Vec<Sym>,
    param_syms: FastSet<Sym>,
    lumped_syms: FastSet<Sym>,
    /// Constant symbols (nodes) stored in `self.k`, with their index.
    hoisted: FastMap<Id, usize>,
    /// Definitions of the constants, in index order.
    consts: Vec<Id>,
    reserved: FastSet<String>,
}

/// A block of straight-line code: statements, then one expression per root.
struct Block {
    stmts: Vec<TokenStream>,
    exprs: Vec<TokenStream>,
    ops: u64,
}

impl<'m> Emitter<'m> {
    fn new(model: &'m Model, trig: Trig) -> Emitter<'m> {
        let mut g = model.graph.clone();
        let qdd = (0..model.m.len())
            .map(|i| g.symbol(&format!("qdd_{i}")).0)
            .collect();
        let mut state_names = FastMap::default();
        // Locals of the generated methods; a coordinate with one of these names is renamed.
        const INTERNAL: &[&str] = &[
            "q1", "q2", "q1dot", "q2dot", "u", "m", "chol", "qdd", "jx", "ju", "params",
        ];
        let mut reserved: FastSet<String> = INTERNAL.iter().map(|s| s.to_string()).collect();
        for s in model.coords().into_iter().chain(model.velocities()) {
            let mut name = sanitize(model.graph.name(s));
            while reserved.contains(&name) || name.starts_with("qdd_") {
                name.push('_');
            }
            reserved.insert(name.clone());
            state_names.insert(s, name);
        }
        for p in &model.params {
            reserved.insert(p.name.clone());
        }
        for l in &model.lumped {
            reserved.insert(l.name.clone());
        }
        Emitter {
            model,
            trig,
            trig_used: std::cell::Cell::new(false),
            x4: std::cell::Cell::new(false),
            g,
            lowering: TrigLowering::new(&model.coords()),
            state_names,
            qdd,
            param_syms: model.params.iter().map(|p| p.sym).collect(),
            lumped_syms: model.lumped.iter().map(|l| l.sym).collect(),
            hoisted: FastMap::default(),
            consts: Vec::new(),
            reserved,
        }
    }

    fn sym_tokens(&self, s: Sym, scope: Scope) -> TokenStream {
        let name = self.g.name(s);
        if let Some(n) = self.state_names.get(&s) {
            let i = ident(n);
            return quote!(#i);
        }
        if let Some(i) = self.qdd.iter().position(|&q| q == s) {
            let i = format_ident!("qdd_{}", i);
            return quote!(#i);
        }
        let i = ident(&sanitize(name));
        match (
            scope,
            self.param_syms.contains(&s),
            self.lumped_syms.contains(&s),
        ) {
            (Scope::Method, true, _) => quote!(self.params.#i),
            (Scope::Method, _, true) => quote!(self.#i),
            _ => quote!(#i),
        }
    }

    /// Writes `id`, referring to `named` nodes by name.
    fn render(
        &self,
        id: Id,
        named: &FastMap<Id, TokenStream>,
        scope: Scope,
    ) -> (TokenStream, Prec) {
        if let Some(t) = named.get(&id) {
            return (t.clone(), Prec::Atom);
        }
        if scope == Scope::Method {
            if let Some(&k) = self.hoisted.get(&id) {
                let k = proc_macro2::Literal::usize_unsuffixed(k);
                return (quote!(self.k[#k]), Prec::Atom);
            }
        }
        match self.g.node(id) {
            Node::Num(n) => num_tokens(*n),
            Node::Pi => (quote!(::core::f64::consts::PI), Prec::Atom),
            Node::Sym(s) => (self.sym_tokens(*s, scope), Prec::Atom),
            Node::Add(ts, c) => {
                let mut terms = Vec::with_capacity(ts.len());
                for &(t, k) in ts.iter() {
                    let neg = k.is_negative();
                    let mag = if neg { k.neg() } else { k };
                    let body = if mag.is_one() {
                        wrap(self.render(t, named, scope), Prec::Product)
                    } else {
                        let m = float(mag.to_f64());
                        let b = wrap(self.render(t, named, scope), Prec::Product);
                        quote!(#m * #b)
                    };
                    terms.push((neg, body));
                }
                let mut out = grouped_sum(terms);
                if !c.is_zero() {
                    let m = float(c.to_f64().abs());
                    out = if c.is_negative() {
                        quote!(#out - #m)
                    } else {
                        quote!(#out + #m)
                    };
                }
                let single = ts.len() == 1 && c.is_zero();
                let prec = match (single, ts[0].1.is_negative()) {
                    (true, true) => Prec::Neg,
                    (true, false) => Prec::Product,
                    _ => Prec::Sum,
                };
                (out, prec)
            }
            Node::Mul(fs) => {
                let mut num = Vec::new();
                let mut den = Vec::new();
                for &(b, e) in fs.iter() {
                    let inv = self.g.node_id(&Node::Mul(Box::new([(b, e)])));
                    if let Some(inv) =
                        inv.filter(|r| e.is_negative() && fs.len() > 1 && named.contains_key(r))
                    {
                        num.push(self.power(inv, Num::ONE, named, scope, false));
                    } else if e.is_negative() {
                        den.push(self.power(b, e.neg(), named, scope, true));
                    } else {
                        num.push(self.power(b, e, named, scope, false));
                    }
                }
                let mut out = grouped_product(num);
                if den.len() > MAX_FLAT {
                    let d = grouped_product(den);
                    out.extend(quote!(/ (#d)));
                } else {
                    for d in den {
                        out.extend(quote!(/ #d));
                    }
                }
                (out, Prec::Product)
            }
            Node::Call(f, a) => (self.call(*f, *a, named, scope), Prec::Atom),
        }
    }

    /// `f(a)`: a method call, or `trig::sin(a)` and `trig::cos(a)` (see [`Trig`]).
    fn call(&self, f: Func, a: Id, named: &FastMap<Id, TokenStream>, scope: Scope) -> TokenStream {
        let m = ident(f.name());
        if self.x4.get() {
            let (arg, _) = self.render(a, named, scope);
            return lanes::call_x4(f, arg);
        }
        if self.trig != Trig::Std && matches!(f, Func::Sin | Func::Cos) {
            let (arg, _) = self.render(a, named, scope);
            self.trig_used.set(true);
            return quote!(trig::#m(#arg));
        }
        let recv = wrap(self.render(a, named, scope), Prec::Atom);
        quote!(#recv.#m())
    }

    /// `(sin a, cos a)` in one call.
    fn sin_cos(&self, a: Id, named: &FastMap<Id, TokenStream>, scope: Scope) -> TokenStream {
        if self.x4.get() {
            let (arg, _) = self.render(a, named, scope);
            return quote!(dynamics_api::lanes::x4(#arg).sin_cos());
        }
        if self.trig != Trig::Std {
            let (arg, _) = self.render(a, named, scope);
            self.trig_used.set(true);
            return quote!(trig::sin_cos(#arg));
        }
        let recv = wrap(self.render(a, named, scope), Prec::Atom);
        quote!(#recv.sin_cos())
    }

    /// `b^e` for `e > 0`; as a divisor it must be atomic.
    fn power(
        &self,
        b: Id,
        e: Num,
        named: &FastMap<Id, TokenStream>,
        scope: Scope,
        divisor: bool,
    ) -> TokenStream {
        let base = self.render(b, named, scope);
        let atomic_name = named.contains_key(&b) || matches!(self.g.node(b), Node::Sym(_));
        if self.x4.get() && e.as_int() != Some(1) && !(e.as_int() == Some(2) && atomic_name) {
            return lanes::power_x4(base.0, e);
        }
        let t = match e.as_int() {
            Some(1) => {
                let t = wrap(base, if divisor { Prec::Atom } else { Prec::Product });
                return t;
            }
            Some(2) if atomic_name => {
                let t = base.0;
                quote!(#t * #t)
            }
            // `dynamics_api::math`'s functions, not `f64`'s methods (which are `std`'s): the
            // same calls with `std`, libm's or repeated squaring in a `no_std` crate.
            Some(n) if i32::try_from(n).is_ok() => {
                let r = base.0;
                let n = proc_macro2::Literal::i32_unsuffixed(n as i32);
                quote!(dynamics_api::math::powi(#r, #n))
            }
            _ if e == Num::rat(1, 2) => {
                let r = base.0;
                quote!(dynamics_api::math::sqrt(#r))
            }
            _ => {
                let r = base.0;
                let v = float(e.to_f64());
                quote!(dynamics_api::math::powf(#r, #v))
            }
        };
        if divisor && e.as_int() == Some(2) && atomic_name {
            quote!((#t))
        } else {
            t
        }
    }

    fn fresh(&self, taken: &mut FastSet<String>, want: &str) -> String {
        let mut name = sanitize(want);
        while self.reserved.contains(&name) || taken.contains(&name) {
            name.push('_');
        }
        taken.insert(name.clone());
        name
    }

    /// Straight-line code for `roots` (already lowered). `named` holds what earlier blocks
    /// of the same function bound; it is extended with this block's names.
    fn block(
        &self,
        roots: &[Id],
        labels: &[String],
        named: &mut FastMap<Id, TokenStream>,
        taken: &mut FastSet<String>,
        scope: Scope,
    ) -> Block {
        let mut label_of: FastMap<Id, &str> = FastMap::default();
        for (r, l) in roots.iter().zip(labels) {
            label_of.entry(*r).or_insert(l.as_str());
        }
        let hoisted = &self.hoisted;
        let g = &self.g;
        let is_leaf = |id: Id| {
            named.contains_key(&id)
                || (scope == Scope::Method && hoisted.contains_key(&id))
                || matches!(g.node(id), Node::Sym(_) | Node::Num(_) | Node::Pi)
        };
        let Schedule {
            bound,
            order,
            mut ops,
            ..
        } = cse::schedule(g, roots, &is_leaf);
        // Divisors shared by several products are inverted once and multiplied: the node
        // `b^e` (e < 0) is bound right after `b`.
        let mut divisions: FastMap<Id, usize> = FastMap::default();
        for &id in &order {
            if let Node::Mul(fs) = g.node(id) {
                if fs.len() < 2 {
                    continue;
                }
                for &(b, e) in fs.iter() {
                    if e.is_negative() && !matches!(g.node(b), Node::Num(_)) {
                        if let Some(r) = g.node_id(&Node::Mul(Box::new([(b, e)]))) {
                            *divisions.entry(r).or_insert(0) += 1;
                        }
                    }
                }
            }
        }
        let mut recips: FastMap<Id, Vec<Id>> = FastMap::default();
        for (&r, &count) in &divisions {
            if count >= 2 {
                if let Node::Mul(fs) = g.node(r) {
                    recips.entry(fs[0].0).or_default().push(r);
                }
            }
        }
        for v in recips.values_mut() {
            v.sort();
        }
        let mut stmts = Vec::new();
        let mut counter = 0usize;
        let mut paired: FastSet<Id> = FastSet::default();
        let bound_set: FastSet<Id> = bound.iter().copied().collect();
        self.group_angles(&bound, named, taken, scope, &mut stmts, &mut paired);
        for &id in &bound {
            if paired.contains(&id) {
                continue;
            }
            if let Node::Call(f @ (Func::Sin | Func::Cos), a) = *g.node(id) {
                let other = if f == Func::Sin { Func::Cos } else { Func::Sin };
                let twin = g
                    .node_id(&Node::Call(other, a))
                    .filter(|t| bound_set.contains(t));
                let base = self.angle_label(a);
                let (sin_id, cos_id) = if f == Func::Sin {
                    (Some(id), twin)
                } else {
                    (twin, Some(id))
                };
                match (sin_id, cos_id) {
                    (Some(s), Some(c)) => {
                        let sn = ident(&self.fresh(taken, &format!("s_{base}")));
                        let cn = ident(&self.fresh(taken, &format!("c_{base}")));
                        let both = self.sin_cos(a, named, scope);
                        stmts.push(quote!(let (#sn, #cn) = #both;));
                        named.insert(s, quote!(#sn));
                        named.insert(c, quote!(#cn));
                        paired.insert(s);
                        paired.insert(c);
                    }
                    _ => {
                        let prefix = if f == Func::Sin { "s" } else { "c" };
                        let n = ident(&self.fresh(taken, &format!("{prefix}_{base}")));
                        let e = self.call(f, a, named, scope);
                        stmts.push(quote!(let #n = #e;));
                        named.insert(id, quote!(#n));
                    }
                }
                continue;
            }
            let want = match label_of
                .get(&id)
                .map(|l| l.to_string())
                .or_else(|| self.lowering.names.get(&id).cloned())
            {
                Some(n) => n,
                None => {
                    counter += 1;
                    format!("t{counter}")
                }
            };
            let n = ident(&self.fresh(taken, &want));
            let (e, _) = self.render(id, named, scope);
            stmts.push(quote!(let #n = #e;));
            named.insert(id, quote!(#n));
            for &r in recips.get(&id).map_or(&[][..], |v| v.as_slice()) {
                if named.contains_key(&r) {
                    continue;
                }
                let inv = ident(&self.fresh(taken, &format!("inv_{n}")));
                let (e, _) = self.render(r, named, scope);
                stmts.push(quote!(let #inv = #e;));
                ops += cse::node_ops(g, r);
                named.insert(r, quote!(#inv));
            }
        }
        let exprs = roots
            .iter()
            .map(|&r| self.render(r, named, scope).0)
            .collect();
        Block { stmts, exprs, ops }
    }

    /// A short label for an angle, for `s_<label>` names.
    fn angle_label(&self, a: Id) -> String {
        match self.g.node(a) {
            Node::Sym(s) => sanitize(self.g.name(*s)),
            _ => format!("a{}", a.0),
        }
    }

    /// Input bindings for the coordinates and velocities the code refers to.
    fn bind_inputs(&self, roots: &[Id]) -> (Vec<TokenStream>, [bool; 4]) {
        let used: FastSet<Sym> = self
            .g
            .topo(roots)
            .into_iter()
            .filter_map(|id| match self.g.node(id) {
                Node::Sym(s) => Some(*s),
                _ => None,
            })
            .collect();
        let mut out = Vec::new();
        let mut flags = [false; 4];
        let groups: [(&[Sym], &str, usize); 4] = [
            (&self.model.q1, "q1", 0),
            (std::slice::from_ref(&self.model.q2), "q2", 1),
            (&self.model.q1dot, "q1dot", 2),
            (std::slice::from_ref(&self.model.q2dot), "q2dot", 3),
        ];
        for (syms, input, flag) in groups {
            let src = ident(input);
            for (i, s) in syms.iter().enumerate() {
                if !used.contains(s) {
                    continue;
                }
                flags[flag] = true;
                let n = ident(&self.state_names[s]);
                if self.x4.get() {
                    out.push(lanes::bind_x4(
                        &n,
                        &src,
                        (flag == 0 || flag == 2).then_some(i),
                    ));
                } else if flag == 1 || flag == 3 {
                    out.push(quote!(let #n = #src;));
                } else {
                    let i = proc_macro2::Literal::usize_unsuffixed(i);
                    out.push(quote!(let #n = #src[#i];));
                }
            }
        }
        (out, flags)
    }
}

/// The outputs every method needs, in normal form (before trig lowering).
struct Roots {
    m11: Vec<Id>,
    m12: Vec<Id>,
    m22: Id,
    h1: Vec<Id>,
    h2: Id,
    b: Vec<Id>,
    a: Vec<Id>,
    f: Id,
    e: Id,
    m_full: Vec<Id>,
    jac: Vec<Id>,
}

/// Generates the Rust source for `model`.
pub fn emit(model: &Model) -> Emitted {
    emit_with(model, Trig::default())
}

/// Generates the Rust source for `model`, with `sin` and `cos` computed as `trig` says.
pub fn emit_with(model: &Model, trig: Trig) -> Emitted {
    emit_for(model, trig, true)
}

/// [`emit_with`] for a crate with `std` or without (then without `System::parameters`, the
/// one method that allocates).
pub fn emit_for(model: &Model, trig: Trig, std: bool) -> Emitted {
    emit_inner(model, trig, Some(std)).0
}

/// A block's statements and output expressions, as emitted.
#[derive(Clone, Default)]
struct BlockTokens {
    stmts: Vec<TokenStream>,
    exprs: Vec<TokenStream>,
}

impl From<&Block> for BlockTokens {
    fn from(b: &Block) -> Self {
        BlockTokens {
            stmts: b.stmts.clone(),
            exprs: b.exprs.clone(),
        }
    }
}

/// The blocks of the emitted methods that a tape is lowered from ([`to_tape`]).
#[derive(Default)]
struct Captured {
    terms: BlockTokens,
    potential: BlockTokens,
    /// `linearize`'s first block (`M`, `h`) and its second (the Jacobian, reading `qdd_i`).
    mh: BlockTokens,
    jac: BlockTokens,
    dissipation: Option<BlockTokens>,
    points: Option<BlockTokens>,
    /// `new`: each lumped parameter's definition, then the constants `k`.
    lumped: Vec<TokenStream>,
    k: BlockTokens,
    energy_target: Option<TokenStream>,
    /// The local name of each coordinate and velocity, and of each parameter and lumped
    /// parameter.
    state_names: FastMap<Sym, String>,
    n_symbols: usize,
}

/// A simple method: name, doc, lowered roots, roots before lowering, whether it takes the
/// velocities, and what it returns.
type MethodSpec<'a> = (&'a str, &'a str, &'a [Id], &'a [Id], bool, Shape);
