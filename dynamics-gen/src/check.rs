//! Checks that the derived model has finite values: no constant overflows, no NaN or
//! infinity at sampled states, and no denominator (or `ln`, or `tan` pole) that vanishes
//! anywhere in the checked region, found by interval bisection so that a zero that sampling
//! would miss (`1 / (1 + cos th)` at `th = pi`) is found too.
//!
//! The region is the one the other checks sample: every coordinate in `[-pi, pi]`, the
//! default parameters.

use crate::desc::{DescError, Description, ErrorKind, Func, Span};
use crate::expr::{Graph, Id, Node, Sym};
use crate::hash::{FastMap, FastSet};
use crate::model::{Model, Rng};
use std::f64::consts::PI;

/// Sampled states for the finiteness check.
const SAMPLES: usize = 64;

/// Boxes one denominator's zero search may evaluate before it gives up (undecided: accepted).
pub const MAX_BOXES: usize = 4000;

/// Width below which a box that still may hold a zero is checked at its centre.
const TINY: f64 = 1e-9;

/// Most active coordinates a description may have: the generated code grows as about
/// `n^4` (the linearization) and its generation with it (see the README's "Limits").
pub const MAX_ACTIVE: usize = 16;

/// Limits checked before any derivation.
pub fn check_size(desc: &Description) -> Result<(), DescError> {
    if let Some(extra) = desc.active.get(MAX_ACTIVE) {
        return Err(err(
            desc,
            ErrorKind::TooLarge,
            extra.span,
            format!(
                "{} active coordinates; at most {MAX_ACTIVE} are supported (the generated code grows as n^4)",
                desc.active.len()
            ),
            "model fewer links, or lump the distal ones",
        ));
    }
    Ok(())
}

fn err(desc: &Description, kind: ErrorKind, span: Span, msg: String, hint: &str) -> DescError {
    DescError::new(kind, &desc.path, &desc.text, span, msg, hint)
}

/// Where the parts of a model come from in its description.
pub struct Spans<'a> {
    /// Span of each entry of the full `M`.
    pub m: &'a [Vec<Span>],
    /// The parts of `F` (explicit potential, gravity) with their spans.
    pub f: &'a [(Id, Span)],
}

fn located(model: &Model, kind: ErrorKind, span: Span, msg: String, hint: &str) -> DescError {
    DescError::new(kind, &model.path, &model.text, span, msg, hint)
}

/// The first non-finite constant (number, coefficient or exponent) reachable from `roots`.
pub fn non_finite_constant(g: &Graph, roots: &[Id]) -> Option<f64> {
    let bad = |n: &crate::num::Num| (!n.to_f64().is_finite()).then(|| n.to_f64());
    g.topo(roots).into_iter().find_map(|id| match g.node(id) {
        Node::Num(n) => bad(n),
        Node::Add(ts, c) => bad(c).or_else(|| ts.iter().find_map(|(_, k)| bad(k))),
        Node::Mul(fs) => fs.iter().find_map(|(_, e)| bad(e)),
        _ => None,
    })
}

/// The source expressions of a model: `(root, span, what)`, the entries of `M` then `F`.
fn sources(model: &Model, spans: &Spans) -> Vec<(Id, Span, String)> {
    let n = model.m.len();
    let mut out = Vec::new();
    for i in 0..n {
        for j in i..n {
            out.push((
                model.m[i][j],
                spans.m[i][j],
                format!("M[{}][{}]", i + 1, j + 1),
            ));
        }
    }
    for &(f, span) in spans.f {
        out.push((f, span, "F".into()));
    }
    out
}

/// A non-finite constant of `root` or its first or second derivatives (worked on a copy of
/// the graph, so the model's node ids do not change).
fn second_derivatives_overflow(model: &Model, root: Id) -> Option<f64> {
    let mut g = model.graph.clone();
    let q = model.coords();
    let mut roots = vec![root];
    for &a in &q {
        let d = g.diff(root, a);
        roots.push(d);
        for &b in &q {
            roots.push(g.diff(d, b));
        }
    }
    non_finite_constant(&g, &roots)
}

/// The checks of this module, run on a derived model.
pub fn check_model(model: &Model, spans: &Spans) -> Result<(), DescError> {
    let srcs = sources(model, spans);
    for (root, span, what) in &srcs {
        if let Some(v) = second_derivatives_overflow(model, *root) {
            return Err(located(
                model,
                ErrorKind::InvalidValue,
                *span,
                format!("a constant of {what} or of its derivatives overflows to {v}"),
                "scale the constants and exponents down (the derivation multiplies them)",
            ));
        }
    }
    let derived: Vec<Id> = model
        .h
        .iter()
        .chain(model.s.iter().flatten())
        .chain(model.b.iter().flatten())
        .chain(&model.a)
        .chain([&model.e])
        .copied()
        .collect();
    if let Some(v) = non_finite_constant(&model.graph, &derived) {
        return Err(located(
            model,
            ErrorKind::InvalidValue,
            spans.m[0][0],
            format!("a constant derived from the mass matrix overflows to {v}"),
            "scale the constants down",
        ));
    }
    check_denominators(model, &srcs)?;
    check_sampled(model, &srcs, spans)
}

/// Evaluates `M`, `F` and every derived term at sampled states.
fn check_sampled(
    model: &Model,
    srcs: &[(Id, Span, String)],
    spans: &Spans,
) -> Result<(), DescError> {
    let g = &model.graph;
    let mut rng = Rng::new(0xF1_417E);
    let mut v = model.default_values();
    let n = model.m.len();
    let derived: Vec<(Id, &str)> = model
        .h
        .iter()
        .map(|&h| (h, "h"))
        .chain(model.b.iter().flatten().map(|&b| (b, "B")))
        .chain(model.a.iter().map(|&a| (a, "A")))
        .chain([(model.e, "E")])
        .collect();
    let mut roots: Vec<Id> = srcs.iter().map(|s| s.0).collect();
    roots.extend(derived.iter().map(|d| d.0));
    let tape = crate::tape::Tape::from_graph(g, &roots);
    for sample in 0..SAMPLES {
        let q: Vec<f64> = (0..n)
            .map(|_| {
                if sample == 0 {
                    0.0
                } else {
                    rng.uniform(-PI, PI)
                }
            })
            .collect();
        let qd: Vec<f64> = (0..n).map(|_| rng.uniform(-2.0, 2.0)).collect();
        model.set_state(&mut v, &q, &qd);
        let vals = crate::eval::eval_tape(&tape, &v);
        let state = || {
            model
                .coords()
                .iter()
                .zip(&q)
                .map(|(s, x)| format!("{} = {x:.4}", g.name(*s)))
                .collect::<Vec<_>>()
                .join(", ")
        };
        for (k, (_, span, what)) in srcs.iter().enumerate() {
            if !vals[k].is_finite() {
                return Err(located(
                    model,
                    ErrorKind::InvalidValue,
                    *span,
                    format!(
                        "{what} is {} at {} with the default parameters",
                        vals[k],
                        state()
                    ),
                    "M and F must be finite at every configuration (check square roots, logarithms and divisions)",
                ));
            }
        }
        for (k, (_, what)) in derived.iter().enumerate() {
            let x = vals[srcs.len() + k];
            if !x.is_finite() {
                let (span, hint) = if *what == "B" || *what == "A" {
                    (
                        spans.m[0][0],
                        "the Schur complement M11 - M12 M12'/M22 must be invertible: check the mass matrix",
                    )
                } else {
                    (
                        spans.f.first().map_or(spans.m[0][0], |f| f.1),
                        "the derivatives of M and F must be finite at every configuration",
                    )
                };
                return Err(located(
                    model,
                    ErrorKind::InvalidValue,
                    span,
                    format!(
                        "the derived term {what} is {x} at {} with the default parameters",
                        state()
                    ),
                    hint,
                ));
            }
        }
    }
    Ok(())
}

/// A closed interval; `lo > hi` never happens, NaN bounds mean "anything".
#[derive(Debug, Clone, Copy, PartialEq)]
struct Iv {
    lo: f64,
    hi: f64,
}

const WHOLE: Iv = Iv {
    lo: f64::NEG_INFINITY,
    hi: f64::INFINITY,
};

impl Iv {
    fn point(x: f64) -> Iv {
        if x.is_nan() {
            WHOLE
        } else {
            Iv { lo: x, hi: x }
        }
    }

    fn new(a: f64, b: f64) -> Iv {
        if a.is_nan() || b.is_nan() {
            return WHOLE;
        }
        // Widened a little, to stay conservative without directed rounding.
        let pad = 1e-13 * a.abs().max(b.abs());
        Iv {
            lo: a.min(b) - pad,
            hi: a.max(b) + pad,
        }
    }

    fn contains_zero(self) -> bool {
        self.lo <= 0.0 && self.hi >= 0.0
    }

    fn add(self, o: Iv) -> Iv {
        Iv::new(self.lo + o.lo, self.hi + o.hi)
    }

    fn scale(self, k: f64) -> Iv {
        Iv::new(self.lo * k, self.hi * k)
    }

    fn mul(self, o: Iv) -> Iv {
        let c = [
            self.lo * o.lo,
            self.lo * o.hi,
            self.hi * o.lo,
            self.hi * o.hi,
        ];
        if c.iter().any(|x| x.is_nan()) {
            return WHOLE;
        }
        Iv::new(
            c.iter().copied().fold(f64::INFINITY, f64::min),
            c.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        )
    }

    fn powi(self, n: i64) -> Iv {
        if n == 0 {
            return Iv::point(1.0);
        }
        if n < 0 {
            let p = self.powi(-n);
            if p.contains_zero() {
                return WHOLE;
            }
            return Iv::new(1.0 / p.hi, 1.0 / p.lo);
        }
        let n = i32::try_from(n).unwrap_or(i32::MAX);
        let (a, b) = (self.lo.powi(n), self.hi.powi(n));
        if n % 2 == 0 && self.contains_zero() {
            Iv::new(0.0, a.max(b))
        } else {
            Iv::new(a, b)
        }
    }

    fn powf(self, e: f64) -> Iv {
        if self.lo < 0.0 {
            return WHOLE;
        }
        Iv::new(self.lo.powf(e), self.hi.powf(e))
    }

    fn cos(self) -> Iv {
        let width = self.hi - self.lo;
        if width.is_nan() || width >= 2.0 * PI {
            return Iv { lo: -1.0, hi: 1.0 };
        }
        let has = |t: f64| {
            // Is there an integer k with t + 2 pi k in [lo, hi]?
            let k = ((self.lo - t) / (2.0 * PI)).ceil();
            t + 2.0 * PI * k <= self.hi
        };
        let (a, b) = (self.lo.cos(), self.hi.cos());
        let hi = if has(0.0) { 1.0 } else { a.max(b) };
        let lo = if has(PI) { -1.0 } else { a.min(b) };
        Iv::new(lo, hi)
    }

    fn monotone(self, f: fn(f64) -> f64) -> Iv {
        Iv::new(f(self.lo), f(self.hi))
    }
}

/// Evaluates `root` over intervals; `vals` holds each symbol's interval.
fn eval_iv(g: &Graph, order: &[Id], vals: &FastMap<Sym, Iv>, memo: &mut FastMap<Id, Iv>) {
    memo.clear();
    for &id in order {
        let v = match g.node(id) {
            Node::Num(n) => Iv::point(n.to_f64()),
            Node::Pi => Iv::point(PI),
            Node::Sym(s) => vals.get(s).copied().unwrap_or(WHOLE),
            Node::Add(ts, c) => ts.iter().fold(Iv::point(c.to_f64()), |acc, &(t, k)| {
                acc.add(memo[&t].scale(k.to_f64()))
            }),
            Node::Mul(fs) => fs.iter().fold(Iv::point(1.0), |acc, &(b, e)| {
                let x = memo[&b];
                acc.mul(match e.as_int() {
                    Some(n) => x.powi(n),
                    None => x.powf(e.to_f64()),
                })
            }),
            Node::Call(f, a) => {
                let x = memo[a];
                match f {
                    Func::Cos => x.cos(),
                    Func::Sin => Iv::new(x.lo - PI / 2.0, x.hi - PI / 2.0).cos(),
                    Func::Exp => x.monotone(f64::exp),
                    Func::Ln if x.lo > 0.0 => x.monotone(f64::ln),
                    Func::Sqrt if x.lo >= 0.0 => x.monotone(f64::sqrt),
                    Func::Tan => {
                        let c = Iv::new(x.lo - PI / 2.0, x.hi - PI / 2.0).cos();
                        if c.contains_zero() {
                            WHOLE
                        } else {
                            x.monotone(f64::tan)
                        }
                    }
                    _ => WHOLE,
                }
            }
        };
        memo.insert(id, v);
    }
}

/// The quantities that must not vanish in `root`: bases of negative powers, arguments of
/// `ln`, and `cos` of the arguments of `tan`; only those that depend on a coordinate.
fn denominators(g: &mut Graph, root: Id, coords: &FastSet<Sym>) -> Vec<Id> {
    let mut out = Vec::new();
    let depends = |g: &Graph, id: Id| {
        g.topo(&[id])
            .into_iter()
            .any(|n| matches!(g.node(n), Node::Sym(s) if coords.contains(s)))
    };
    for id in g.topo(&[root]) {
        match g.node(id).clone() {
            Node::Mul(fs) => {
                for &(b, e) in fs.iter() {
                    if e.is_negative() && depends(g, b) {
                        out.push(b);
                    }
                }
            }
            Node::Call(Func::Ln, a) if depends(g, a) => out.push(a),
            Node::Call(Func::Tan, a) if depends(g, a) => out.push(g.cos(a)),
            _ => {}
        }
    }
    out.sort();
    out.dedup();
    out
}

/// Searches `[-pi, pi]^n` for a point where `d` vanishes (depth first, bisecting the
/// widest side); the point, if one is found within [`MAX_BOXES`] boxes.
fn find_zero(g: &Graph, d: Id, model: &Model, base: &[f64]) -> Option<Vec<(Sym, f64)>> {
    let order = g.topo(&[d]);
    let syms: Vec<Sym> = order
        .iter()
        .filter_map(|&n| match g.node(n) {
            Node::Sym(s) if model.coords().contains(s) => Some(*s),
            _ => None,
        })
        .collect();
    let mut vals: FastMap<Sym, Iv> = FastMap::default();
    for (i, &x) in base.iter().enumerate() {
        if x.is_finite() {
            vals.insert(Sym(i as u32), Iv::point(x));
        }
    }
    let mut memo = FastMap::default();
    let mut stack: Vec<Vec<Iv>> = vec![vec![Iv { lo: -PI, hi: PI }; syms.len()]];
    let mut point = base.to_vec();
    let mut boxes = 0;
    while let Some(b) = stack.pop() {
        boxes += 1;
        if boxes > MAX_BOXES {
            return None;
        }
        for (s, iv) in syms.iter().zip(&b) {
            vals.insert(*s, *iv);
        }
        eval_iv(g, &order, &vals, &mut memo);
        if !memo[&d].contains_zero() {
            continue;
        }
        let (k, width) = b
            .iter()
            .enumerate()
            .map(|(k, iv)| (k, iv.hi - iv.lo))
            .fold((0, 0.0), |a, x| if x.1 > a.1 { x } else { a });
        if width < TINY {
            for (s, iv) in syms.iter().zip(&b) {
                point[s.0 as usize] = 0.5 * (iv.lo + iv.hi);
            }
            let x = g.eval(d, &point);
            if !x.is_finite() || x.abs() <= 1e-6 {
                return Some(syms.iter().map(|&s| (s, point[s.0 as usize])).collect());
            }
            continue;
        }
        let mid = 0.5 * (b[k].lo + b[k].hi);
        let (mut left, mut right) = (b.clone(), b);
        left[k].hi = mid;
        right[k].lo = mid;
        stack.push(right);
        stack.push(left);
    }
    None
}

fn short(text: String) -> String {
    if text.chars().count() <= 60 {
        text
    } else {
        format!("{}...", text.chars().take(57).collect::<String>())
    }
}

/// Reports a denominator of `M` or `F` that vanishes in the checked region.
fn check_denominators(model: &Model, srcs: &[(Id, Span, String)]) -> Result<(), DescError> {
    let mut g = model.graph.clone();
    let coords: FastSet<Sym> = model.coords().into_iter().collect();
    let base = model.default_values();
    let mut done: FastSet<Id> = FastSet::default();
    for (root, span, what) in srcs {
        for d in denominators(&mut g, *root, &coords) {
            if !done.insert(d) {
                continue;
            }
            if let Some(at) = find_zero(&g, d, model, &base) {
                let state: Vec<String> = at
                    .iter()
                    .map(|(s, x)| format!("{} = {x:.6}", g.name(*s)))
                    .collect();
                return Err(located(
                    model,
                    ErrorKind::InvalidValue,
                    *span,
                    format!(
                        "{what} is singular: `{}` vanishes at {} with the default parameters",
                        short(g.display(d)),
                        state.join(", ")
                    ),
                    "M and F must be finite at every configuration; keep denominators, ln and tan away from their poles",
                ));
            }
        }
    }
    Ok(())
}
