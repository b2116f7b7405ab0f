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
mod points;
mod to_tape;
mod tokens;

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
            Some(n) if i32::try_from(n).is_ok() => {
                let r = wrap(base, Prec::Atom);
                let n = proc_macro2::Literal::i32_unsuffixed(n as i32);
                quote!(#r.powi(#n))
            }
            _ if e == Num::rat(1, 2) => {
                let r = wrap(base, Prec::Atom);
                quote!(#r.sqrt())
            }
            _ => {
                let r = wrap(base, Prec::Atom);
                let v = float(e.to_f64());
                quote!(#r.powf(#v))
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
    emit_inner(model, trig, true).0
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

/// [`emit_with`]; `code` false skips the file's assembly and formatting. Returns what the
/// tapes are lowered from too.
fn emit_inner(model: &Model, trig: Trig, code: bool) -> (Emitted, Captured) {
    let mut cap = Captured::default();
    let mut em = Emitter::new(model, trig);
    let na = model.n_active();
    let n = na + 1;
    let g = &mut em.g;
    // Implicit differentiation of M(q) qdd + h(q, qd) = [u; 0]: column k of
    // M d(qdd)/dx_k = -(dM/dx_k qdd + dh/dx_k), with qdd bound to numbers at run time.
    let qdd_ids: Vec<Id> = em.qdd.iter().map(|&s| g.sym(s)).collect();
    let mut jac = Vec::with_capacity(n * 2 * n);
    let coords = model.coords();
    let vels = model.velocities();
    for i in 0..n {
        for &qk in &coords {
            let mut items = Vec::new();
            for (j, &qdd_j) in qdd_ids.iter().enumerate() {
                let d = g.diff(model.m[i][j], qk);
                items.push(g.mul(d, qdd_j));
            }
            items.push(g.diff(model.h[i], qk));
            jac.push(g.sum(&items));
        }
        for &vk in &vels {
            jac.push(g.diff(model.h[i], vk));
        }
    }
    let (b, a): (Vec<Id>, Vec<Id>) = (model.b.iter().flatten().copied().collect(), model.a.clone());
    let raw = Roots {
        m11: (0..na)
            .flat_map(|i| (0..na).map(move |j| (i, j)))
            .map(|(i, j)| model.m[i][j])
            .collect(),
        m12: (0..na).map(|i| model.m[i][na]).collect(),
        m22: model.m[na][na],
        h1: model.h[..na].to_vec(),
        h2: model.h[na],
        b,
        a,
        f: model.f,
        e: model.e,
        m_full: model.m.iter().flatten().copied().collect(),
        jac,
    };
    let before = |g: &Graph, roots: &[Id]| cse::tree_ops(g, roots);
    let state: Vec<Sym> = coords.iter().chain(&vels).chain(&em.qdd).copied().collect();
    let mut abstraction = Abstraction::new(state);
    let mut lower_all = |em: &mut Emitter, v: &[Id]| -> Vec<Id> {
        v.iter()
            .map(|&id| {
                let l = em.lowering.lower(&mut em.g, id);
                abstraction.rewrite(&mut em.g, l)
            })
            .collect()
    };
    let l = Roots {
        m11: lower_all(&mut em, &raw.m11),
        m12: lower_all(&mut em, &raw.m12),
        m22: lower_all(&mut em, &[raw.m22])[0],
        h1: lower_all(&mut em, &raw.h1),
        h2: lower_all(&mut em, &[raw.h2])[0],
        b: lower_all(&mut em, &raw.b),
        a: lower_all(&mut em, &raw.a),
        f: lower_all(&mut em, &[raw.f])[0],
        e: lower_all(&mut em, &[raw.e])[0],
        m_full: lower_all(&mut em, &raw.m_full),
        jac: lower_all(&mut em, &raw.jac),
    };
    // Damping, then friction, per coordinate: only for a model that has some, so that the
    // code of every other model stays as it was.
    let dissipation: Vec<Id> = if model.has_dissipation() {
        let roots = cat_ids(&[&model.damping, &model.friction]);
        lower_all(&mut em, &roots)
    } else {
        Vec::new()
    };
    // Reciprocals exist as nodes, so that a divisor shared by several products can be
    // inverted once (see `Emitter::block`).
    let every: Vec<Id> = [
        &l.m11,
        &l.m12,
        &l.h1,
        &l.b,
        &l.a,
        &l.m_full,
        &l.jac,
        &dissipation,
    ]
    .iter()
    .flat_map(|v| v.iter().copied())
    .chain([l.m22, l.h2, l.f, l.e])
    .collect();
    for id in em.g.topo(&every) {
        if let Node::Mul(fs) = em.g.node(id).clone() {
            for &(b, e) in fs.iter() {
                if e.is_negative() {
                    em.g.pow(b, e);
                }
            }
        }
    }
    for (i, &(k, def)) in abstraction.consts.iter().enumerate() {
        let id = em.g.sym(k);
        em.hoisted.insert(id, i);
        em.consts.push(def);
    }

    let mut stats = Stats {
        precomputed: em.hoisted.len(),
        nodes: em.g.len(),
        non_finite: crate::check::non_finite_constant(&em.g, &every).is_some()
            || crate::check::non_finite_constant(&em.g, &em.consts).is_some(),
        ..Stats::default()
    };
    let cat =
        |parts: &[&[Id]]| -> Vec<Id> { parts.iter().flat_map(|p| p.iter().copied()).collect() };

    let mut methods = Vec::new();
    let ty = format_ident!("{}", model.type_name);
    let nlit = proc_macro2::Literal::usize_unsuffixed(na);
    let nfull = proc_macro2::Literal::usize_unsuffixed(n);
    let ncols = proc_macro2::Literal::usize_unsuffixed(2 * n);

    // Simple methods: one block, one return expression built from the block's outputs.
    let specs: [MethodSpec; 9] = [
        ("m11", "Active block of the mass matrix, `M11(q)`.", &l.m11, &raw.m11, false, Shape::Matrix),
        ("m12", "Coupling block of the mass matrix, `M12(q)`.", &l.m12, &raw.m12, false, Shape::Vector),
        ("m22", "Passive block of the mass matrix, `M22(q)`.", std::slice::from_ref(&l.m22), std::slice::from_ref(&raw.m22), false, Shape::Scalar),
        ("h1", "Coriolis, centrifugal and gravity terms of the active equations, eq. (8a).", &l.h1, &raw.h1, true, Shape::Vector),
        ("h2", "Coriolis, centrifugal and gravity term of the passive equation, eq. (8b).", std::slice::from_ref(&l.h2), std::slice::from_ref(&raw.h2), true, Shape::Scalar),
        ("potential", "Potential energy `F(q)`.", std::slice::from_ref(&l.f), std::slice::from_ref(&raw.f), false, Shape::Scalar),
        ("energy", "Total mechanical energy `E = 1/2 qd' M qd + F`, eq. (2).", std::slice::from_ref(&l.e), std::slice::from_ref(&raw.e), true, Shape::Scalar),
        ("b", "Inverse Schur complement `B = (M11 - M12 M12' / M22)^-1`, eq. (10); a Cholesky factorization written out for three or more active coordinates (NaN if `S` is not positive definite).", &l.b, &raw.b, false, Shape::Matrix),
        ("a", "Drift of the active accelerations `A = B (M12 h2 / M22 - h1)`, eq. (11).", &l.a, &raw.a, true, Shape::Vector),
    ];
    for &(name, doc, roots, raw_roots, velocities, shape) in &specs {
        // The tapes take `potential` alone of these (none of them changes the graph).
        if !code && name != "potential" {
            continue;
        }
        let mut named = FastMap::default();
        let mut taken = FastSet::default();
        let (inputs, used) = em.bind_inputs(roots);
        let labels = labels_for(name, shape, na);
        let blk = em.block(roots, &labels, &mut named, &mut taken, Scope::Method);
        if name == "potential" {
            cap.potential = BlockTokens::from(&blk);
        }
        stats.functions.push(FnStats {
            name: name.into(),
            ops_before: before(&em.g, raw_roots),
            ops_after: blk.ops,
        });
        let exprs = &blk.exprs;
        let (ret_ty, ret) = match shape {
            Shape::Matrix => (
                quote!(Matrix<#nlit>),
                quote!(Matrix::<#nlit>::from_row_slice(&[#(#exprs),*])),
            ),
            Shape::Vector => (
                quote!(Vector<#nlit>),
                quote!(Vector::<#nlit>::from_row_slice(&[#(#exprs),*])),
            ),
            Shape::Scalar => (quote!(f64), quote!(#(#exprs)*)),
        };
        let args = signature(used, velocities, &nlit);
        let doc = format!(" {doc}");
        let name = ident(name);
        let stmts = blk.stmts;
        methods.push(quote! {
            #[doc = #doc]
            pub fn #name(&self, #args) -> #ret_ty {
                #(#inputs)*
                #(#stmts)*
                #ret
            }
        });
    }
    // `terms`: everything at once (and `terms_x4`, the same at four states in SIMD lanes).
    let (mut x4_method, mut x4_item) = (None, None);
    {
        let roots = cat(&[
            &l.m11,
            &l.m12,
            &[l.m22],
            &l.h1,
            &[l.h2],
            &[l.f],
            &[l.e],
            &l.b,
            &l.a,
        ]);
        let raw_roots = cat(&[
            &raw.m11,
            &raw.m12,
            &[raw.m22],
            &raw.h1,
            &[raw.h2],
            &[raw.f],
            &[raw.e],
            &raw.b,
            &raw.a,
        ]);
        let mut named = FastMap::default();
        let mut taken = FastSet::default();
        let (inputs, used) = em.bind_inputs(&roots);
        let labels: Vec<String> = [
            ("m11", Shape::Matrix),
            ("m12", Shape::Vector),
            ("m22", Shape::Scalar),
            ("h1", Shape::Vector),
            ("h2", Shape::Scalar),
            ("potential", Shape::Scalar),
            ("energy", Shape::Scalar),
            ("b", Shape::Matrix),
            ("a", Shape::Vector),
        ]
        .iter()
        .flat_map(|&(n, k)| labels_for(n, k, na))
        .collect();
        if em.trig != Trig::Std && code {
            let (method, item) = lanes::terms_x4(&em, &roots, &labels, na);
            x4_method = Some(method);
            x4_item = Some(item);
        }
        let blk = em.block(&roots, &labels, &mut named, &mut taken, Scope::Method);
        cap.terms = BlockTokens::from(&blk);
        stats.functions.push(FnStats {
            name: "terms".into(),
            ops_before: before(&em.g, &raw_roots),
            ops_after: blk.ops,
        });
        let x = &blk.exprs;
        let mut at = 0;
        let mut take = |k: usize| {
            let v = x[at..at + k].to_vec();
            at += k;
            v
        };
        let m11 = take(na * na);
        let m12 = take(na);
        let m22 = take(1);
        let h1 = take(na);
        let h2 = take(1);
        let f = take(1);
        let e = take(1);
        let stmts = blk.stmts;
        let (b, a) = (take(na * na), take(na));
        let args = signature(used, true, &nlit);
        let (m22, h2, f, e) = (
            field("m22", &m22[0]),
            field("h2", &h2[0]),
            field("potential", &f[0]),
            field("energy", &e[0]),
        );
        methods.push(quote! {
            /// Every term at once, sharing subexpressions (see [`Terms`]).
            pub fn terms(&self, #args) -> Terms<#nlit> {
                #(#inputs)*
                #(#stmts)*
                Terms {
                    m11: Matrix::<#nlit>::from_row_slice(&[#(#m11),*]),
                    b: Matrix::<#nlit>::from_row_slice(&[#(#b),*]),
                    a: Vector::<#nlit>::from_row_slice(&[#(#a),*]),
                    m12: Vector::<#nlit>::from_row_slice(&[#(#m12),*]),
                    #m22,
                    h1: Vector::<#nlit>::from_row_slice(&[#(#h1),*]),
                    #h2,
                    #f,
                    #e,
                }
            }
        });
        methods.extend(x4_method);
    }

    // `linearize`: implicit differentiation with a numeric Cholesky solve.
    {
        let mut named = FastMap::default();
        let mut taken = FastSet::default();
        let first = cat(&[&l.m_full, &l.h1, &[l.h2]]);
        let all_roots = cat(&[&first, &l.jac]);
        let (inputs, used) = em.bind_inputs(&all_roots);
        let labels: Vec<String> = (0..n)
            .flat_map(|i| (0..n).map(move |j| format!("m_{i}_{j}")))
            .chain((0..n).map(|i| format!("h_{i}")))
            .collect();
        let blk1 = em.block(&first, &labels, &mut named, &mut taken, Scope::Method);
        for (i, &q) in em.qdd.iter().enumerate() {
            let id = em.g.node_id(&Node::Sym(q)).unwrap_or(Id(0));
            let n = format_ident!("qdd_{}", i);
            named.insert(id, quote!(#n));
        }
        let blk2 = em.block(&l.jac, &[], &mut named, &mut taken, Scope::Method);
        cap.mh = BlockTokens::from(&blk1);
        cap.jac = BlockTokens::from(&blk2);
        let raw_roots = cat(&[&raw.m_full, &raw.h1, &[raw.h2], &raw.jac]);
        stats.functions.push(FnStats {
            name: "linearize".into(),
            ops_before: before(&em.g, &raw_roots),
            ops_after: blk1.ops + blk2.ops,
        });
        let m_exprs = &blk1.exprs[..n * n];
        let h_exprs = &blk1.exprs[n * n..];
        let rhs: Vec<TokenStream> = (0..n)
            .map(|i| {
                let h = &h_exprs[i];
                if i < na {
                    let i = proc_macro2::Literal::usize_unsuffixed(i);
                    quote!(u[#i] - (#h))
                } else {
                    quote!(-(#h))
                }
            })
            .collect();
        // Only the accelerations that the Jacobian uses (none when `M` is constant).
        let in_jac: std::collections::HashSet<Id> = em.g.topo(&l.jac).into_iter().collect();
        let qdd_binds: Vec<TokenStream> = (0..n)
            .filter(|&i| {
                em.g.node_id(&Node::Sym(em.qdd[i]))
                    .is_some_and(|id| in_jac.contains(&id))
            })
            .map(|i| {
                let nm = format_ident!("qdd_{}", i);
                let i = proc_macro2::Literal::usize_unsuffixed(i);
                quote!(let #nm = qdd[#i];)
            })
            .collect();
        let jac_exprs = &blk2.exprs;
        let eye: Vec<TokenStream> = (0..n)
            .flat_map(|i| (0..na).map(move |j| if i == j { float(1.0) } else { float(0.0) }))
            .collect();
        let (s1, s2) = (blk1.stmts, blk2.stmts);
        let args = signature(used, true, &nlit);
        let na_lit = nlit.clone();
        let last_col = proc_macro2::Literal::usize_unsuffixed(2 * na + 1);
        methods.push(quote! {
            /// Jacobians of the open-loop accelerations (9a)-(9b) with respect to the state and
            /// the input. Computed by implicit differentiation of `M(q) qdd + h(q, qd) = [u; 0]`:
            /// `M d(qdd)/dx = -(dM/dx qdd + dh/dx)` and `M d(qdd)/du = [I; 0]`, with the symbolic
            /// derivatives of `M` and `h` and one numeric Cholesky factorization of `M`
            /// (never a symbolic inverse). NaN if `M` is not positive definite.
            pub fn linearize(&self, #args, u: &Vector<#nlit>) -> Linearization<#nlit> {
                #(#inputs)*
                #(#s1)*
                let m = SMatrix::<f64, #nfull, #nfull>::from_row_slice(&[#(#m_exprs),*]);
                let Some(chol) = m.cholesky() else {
                    return Linearization::<#nlit>::nan();
                };
                let qdd = chol.solve(&SVector::<f64, #nfull>::from_row_slice(&[#(#rhs),*]));
                #(#qdd_binds)*
                #(#s2)*
                let jx = -chol.solve(&SMatrix::<f64, #nfull, #ncols>::from_row_slice(&[#(#jac_exprs),*]));
                let ju = chol.solve(&SMatrix::<f64, #nfull, #na_lit>::from_row_slice(&[#(#eye),*]));
                Linearization {
                    q1dd: qdd.fixed_rows::<#na_lit>(0).into_owned(),
                    q2dd: qdd[#na_lit],
                    dq1dd_dq1: jx.fixed_view::<#na_lit, #na_lit>(0, 0).into_owned(),
                    dq1dd_dq2: jx.fixed_view::<#na_lit, 1>(0, #na_lit).into_owned(),
                    dq1dd_dq1dot: jx.fixed_view::<#na_lit, #na_lit>(0, #nfull).into_owned(),
                    dq1dd_dq2dot: jx.fixed_view::<#na_lit, 1>(0, #last_col).into_owned(),
                    dq1dd_du: ju.fixed_view::<#na_lit, #na_lit>(0, 0).into_owned(),
                    dq2dd_dq1: jx.fixed_view::<1, #na_lit>(#na_lit, 0).transpose(),
                    dq2dd_dq2: jx[(#na_lit, #na_lit)],
                    dq2dd_dq1dot: jx.fixed_view::<1, #na_lit>(#na_lit, #nfull).transpose(),
                    dq2dd_dq2dot: jx[(#na_lit, #last_col)],
                    dq2dd_du: ju.fixed_view::<1, #na_lit>(#na_lit, 0).transpose(),
                }
            }
        });
    }

    let mut trait_items = TokenStream::new();
    trait_items.extend(x4_item);
    if !dissipation.is_empty() {
        let mut named = FastMap::default();
        let mut taken = FastSet::default();
        let labels: Vec<String> = ["damping", "friction"]
            .iter()
            .flat_map(|k| (0..n).map(move |i| format!("{k}_{i}")))
            .collect();
        let blk = em.block(&dissipation, &labels, &mut named, &mut taken, Scope::Method);
        cap.dissipation = Some(BlockTokens::from(&blk));
        stats.functions.push(FnStats {
            name: "dissipation".into(),
            ops_before: before(&em.g, &cat_ids(&[&model.damping, &model.friction])),
            ops_after: blk.ops,
        });
        let x = &blk.exprs;
        let (d1, d2, f1, f2) = (&x[..na], &x[na], &x[n..n + na], &x[n + na]);
        let stmts = blk.stmts;
        methods.push(quote! {
            /// Viscous damping and Coulomb friction per coordinate (see
            /// [`dynamics_api::Dissipation`]).
            pub fn dissipation(&self) -> dynamics_api::Dissipation<#nlit> {
                #(#stmts)*
                dynamics_api::Dissipation {
                    damping_q1: Vector::<#nlit>::from_row_slice(&[#(#d1),*]),
                    damping_q2: #d2,
                    friction_q1: Vector::<#nlit>::from_row_slice(&[#(#f1),*]),
                    friction_q2: #f2,
                }
            }
        });
        trait_items.extend(quote! {
            fn dissipation(&self) -> Option<dynamics_api::Dissipation<#nlit>> {
                Some(#ty::dissipation(self))
            }
        });
    }
    if !model.overridden.is_empty() {
        let names = &model.overridden;
        trait_items.extend(quote! {
            fn overridden(&self) -> &'static [&'static str] {
                &[#(#names),*]
            }
        });
    }
    let drawing = points::emit(&mut em, &nlit);
    methods.extend(drawing.methods.iter().cloned());
    cap.points = drawing.block.clone();
    // `new`, as `assemble` writes it: the lumped definitions, then the block of `k`.
    let mut named = FastMap::default();
    let mut taken = FastSet::default();
    cap.lumped = model
        .lumped
        .iter()
        .map(|l| em.render(l.def, &named, Scope::Constructor).0)
        .collect();
    let hoisted = em.consts.clone();
    cap.k = BlockTokens::from(&em.block(&hoisted, &[], &mut named, &mut taken, Scope::Constructor));
    cap.energy_target = model
        .control
        .as_ref()
        .and_then(|c| c.energy_target)
        .map(|et| em.render(et, &FastMap::default(), Scope::Method).0);
    cap.state_names = em.state_names.clone();
    cap.n_symbols = em.g.n_symbols();
    let code = if code {
        assemble(&em, &ty, &nlit, methods, &drawing, &trait_items)
    } else {
        String::new()
    };
    (Emitted { code, stats }, cap)
}

fn cat_ids(parts: &[&[Id]]) -> Vec<Id> {
    parts.iter().flat_map(|p| p.iter().copied()).collect()
}

/// A simple method: name, doc, lowered roots, roots before lowering, whether it takes the
/// velocities, and what it returns.
type MethodSpec<'a> = (&'a str, &'a str, &'a [Id], &'a [Id], bool, Shape);
