//! The hash-consed expression DAG.
//!
//! Every node is interned once in a [`Graph`] and addressed by an [`Id`], so structurally
//! equal expressions share one node and comparing them is comparing ids. The constructors
//! keep sums and products canonical: flattened, sorted by id, like terms collected,
//! constants folded (exact rationals where the input is rational), numeric factors
//! distributed over sums, and odd/even symmetry of the trigonometric functions applied.

use crate::desc::Func;
use crate::hash::FastMap;
use crate::num::Num;
use std::collections::{BTreeMap, HashMap};

/// The address of an interned node.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Id(pub u32);

/// A symbol: a coordinate, velocity, input, parameter or auxiliary variable.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Sym(pub u32);

/// One node of the DAG.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub enum Node {
    /// A constant.
    Num(Num),
    /// The constant pi, kept exact.
    Pi,
    /// A symbol.
    Sym(Sym),
    /// `constant + sum coeff_i * term_i`; terms sorted by id, none a number or a sum.
    Add(Box<[(Id, Num)]>, Num),
    /// `prod base_i ^ exp_i`; bases sorted by id, none a product (nor a number unless the
    /// exponent is fractional).
    Mul(Box<[(Id, Num)]>),
    /// A function of one argument.
    Call(Func, Id),
}

/// The arena: interned nodes, symbol names and the memo tables of the passes.
#[derive(Debug, Default, Clone)]
pub struct Graph {
    nodes: Vec<Node>,
    index: FastMap<Node, Id>,
    names: Vec<String>,
    pub(crate) diff_memo: FastMap<(Id, Sym), Id>,
    pub(crate) expand_memo: FastMap<Id, Id>,
    /// What the trigonometric normal form may still spend in this graph.
    pub expand_budget: crate::expand::ExpandBudget,
}

impl Graph {
    /// An empty graph.
    pub fn new() -> Graph {
        Graph::default()
    }

    /// Number of interned nodes.
    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    /// True when no node is interned.
    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }

    /// The node behind `id`.
    pub fn node(&self, id: Id) -> &Node {
        &self.nodes[id.0 as usize]
    }

    /// The id of `node` if it is already interned (nothing is inserted).
    pub fn node_id(&self, node: &Node) -> Option<Id> {
        self.index.get(node).copied()
    }

    /// Interns `node`, returning the existing id when an equal node exists.
    fn intern(&mut self, node: Node) -> Id {
        if let Some(&id) = self.index.get(&node) {
            return id;
        }
        let id = Id(self.nodes.len() as u32);
        self.nodes.push(node.clone());
        self.index.insert(node, id);
        id
    }

    /// Declares a new symbol and returns its node.
    pub fn symbol(&mut self, name: &str) -> (Sym, Id) {
        let s = Sym(self.names.len() as u32);
        self.names.push(name.to_string());
        (s, self.intern(Node::Sym(s)))
    }

    /// The name a symbol was declared with.
    pub fn name(&self, s: Sym) -> &str {
        &self.names[s.0 as usize]
    }

    /// Number of declared symbols.
    pub fn n_symbols(&self) -> usize {
        self.names.len()
    }

    /// The node of an already declared symbol.
    pub fn sym(&mut self, s: Sym) -> Id {
        self.intern(Node::Sym(s))
    }

    /// The constant `n`.
    pub fn num(&mut self, n: Num) -> Id {
        self.intern(Node::Num(n))
    }

    /// The integer constant `n`.
    pub fn int(&mut self, n: i64) -> Id {
        self.num(Num::int(n))
    }

    /// The exact constant pi.
    pub fn pi(&mut self) -> Id {
        self.intern(Node::Pi)
    }

    /// The constant value of `id`, if it is a number.
    pub fn as_num(&self, id: Id) -> Option<Num> {
        match self.node(id) {
            Node::Num(n) => Some(*n),
            _ => None,
        }
    }

    fn make_add(&mut self, terms: BTreeMap<Id, Num>, constant: Num) -> Id {
        let terms: Vec<(Id, Num)> = terms.into_iter().filter(|(_, k)| !k.is_zero()).collect();
        match terms.as_slice() {
            [] => self.num(constant),
            [(t, k)] if k.is_one() && constant.is_zero() => *t,
            _ => self.intern(Node::Add(terms.into_boxed_slice(), constant)),
        }
    }

    fn accumulate(&self, id: Id, scale: Num, terms: &mut BTreeMap<Id, Num>, constant: &mut Num) {
        match self.node(id) {
            Node::Num(n) => *constant = constant.add(n.mul(scale)),
            Node::Add(ts, c) => {
                *constant = constant.add(c.mul(scale));
                for &(t, k) in ts.iter() {
                    let e = terms.entry(t).or_insert(Num::ZERO);
                    *e = e.add(k.mul(scale));
                }
            }
            _ => {
                let e = terms.entry(id).or_insert(Num::ZERO);
                *e = e.add(scale);
            }
        }
    }

    /// `sum k_i * x_i`.
    pub fn linear(&mut self, items: &[(Id, Num)]) -> Id {
        let mut terms = BTreeMap::new();
        let mut constant = Num::ZERO;
        for &(id, k) in items {
            self.accumulate(id, k, &mut terms, &mut constant);
        }
        self.make_add(terms, constant)
    }

    /// The sum of `items`.
    pub fn sum(&mut self, items: &[Id]) -> Id {
        let items: Vec<(Id, Num)> = items.iter().map(|&i| (i, Num::ONE)).collect();
        self.linear(&items)
    }

    /// `a + b`.
    pub fn add(&mut self, a: Id, b: Id) -> Id {
        self.linear(&[(a, Num::ONE), (b, Num::ONE)])
    }

    /// `a - b`.
    pub fn sub(&mut self, a: Id, b: Id) -> Id {
        self.linear(&[(a, Num::ONE), (b, Num::MINUS_ONE)])
    }

    /// `-a`.
    pub fn neg(&mut self, a: Id) -> Id {
        self.scale(a, Num::MINUS_ONE)
    }

    /// `k * a`, distributing the number over a sum.
    pub fn scale(&mut self, a: Id, k: Num) -> Id {
        self.linear(&[(a, k)])
    }

    fn accumulate_factors(
        &self,
        id: Id,
        exp: Num,
        coeff: &mut Num,
        factors: &mut BTreeMap<Id, Num>,
    ) -> bool {
        let int_exp = exp.as_int();
        match self.node(id) {
            Node::Num(n) => match int_exp {
                Some(e) => *coeff = coeff.mul(n.powi(e)),
                None => {
                    let f = factors.entry(id).or_insert(Num::ZERO);
                    *f = f.add(exp);
                }
            },
            Node::Mul(fs) if int_exp.is_some() => {
                for &(b, e) in fs.iter() {
                    let f = factors.entry(b).or_insert(Num::ZERO);
                    *f = f.add(e.mul(exp));
                }
            }
            Node::Add(ts, c) if ts.len() == 1 && c.is_zero() && int_exp.is_some() => {
                let (t, k) = ts[0];
                *coeff = coeff.mul(k.powi(int_exp.unwrap_or(1)));
                return self.accumulate_factors(t, exp, coeff, factors);
            }
            _ => {
                let f = factors.entry(id).or_insert(Num::ZERO);
                *f = f.add(exp);
            }
        }
        true
    }

    /// `prod x_i ^ e_i`.
    pub fn product(&mut self, items: &[(Id, Num)]) -> Id {
        let mut coeff = Num::ONE;
        let mut factors = BTreeMap::new();
        for &(id, e) in items {
            self.accumulate_factors(id, e, &mut coeff, &mut factors);
        }
        if coeff.is_zero() {
            return self.num(Num::ZERO);
        }
        // A power of a power with a fractional outer exponent stays as written; here all
        // exponents are merged per base.
        let factors: Vec<(Id, Num)> = factors.into_iter().filter(|(_, e)| !e.is_zero()).collect();
        let rest = match factors.as_slice() {
            [] => return self.num(coeff),
            [(b, e)] if e.is_one() => *b,
            _ => self.intern(Node::Mul(factors.into_boxed_slice())),
        };
        self.scale(rest, coeff)
    }

    /// `a * b`.
    pub fn mul(&mut self, a: Id, b: Id) -> Id {
        self.product(&[(a, Num::ONE), (b, Num::ONE)])
    }

    /// `a / b`.
    pub fn div(&mut self, a: Id, b: Id) -> Id {
        self.product(&[(a, Num::ONE), (b, Num::MINUS_ONE)])
    }

    /// `a ^ e` for a constant exponent.
    pub fn pow(&mut self, a: Id, e: Num) -> Id {
        self.product(&[(a, e)])
    }

    /// True when `id` reads as negative: a negative number, or a sum or scaled term whose
    /// first coefficient is negative. Used to normalize the arguments of odd and even functions.
    fn leads_negative(&self, id: Id) -> bool {
        match self.node(id) {
            Node::Num(n) => n.is_negative(),
            Node::Add(ts, c) => match ts.first() {
                Some((_, k)) => k.is_negative(),
                None => c.is_negative(),
            },
            _ => false,
        }
    }

    /// `f(a)`, with `sin(-x) = -sin x`, `cos(-x) = cos x`, `tan(-x) = -tan x`, the values at 0,
    /// `sqrt` as the power 1/2, and `ln(exp x) = x`.
    pub fn call(&mut self, f: Func, a: Id) -> Id {
        match f {
            Func::Sqrt => return self.pow(a, Num::rat(1, 2)),
            Func::Sin | Func::Tan | Func::Cos => {
                if self.as_num(a) == Some(Num::ZERO) {
                    return self.int(if f == Func::Cos { 1 } else { 0 });
                }
                if self.leads_negative(a) {
                    let m = self.neg(a);
                    let v = self.call(f, m);
                    return if f == Func::Cos { v } else { self.neg(v) };
                }
            }
            Func::Ln => {
                if let Node::Call(Func::Exp, x) = *self.node(a) {
                    return x;
                }
                if self.as_num(a) == Some(Num::ONE) {
                    return self.int(0);
                }
            }
            Func::Exp => {
                if self.as_num(a) == Some(Num::ZERO) {
                    return self.int(1);
                }
            }
        }
        self.intern(Node::Call(f, a))
    }

    /// `sin a`.
    pub fn sin(&mut self, a: Id) -> Id {
        self.call(Func::Sin, a)
    }

    /// `cos a`.
    pub fn cos(&mut self, a: Id) -> Id {
        self.call(Func::Cos, a)
    }

    /// The children of a node, in order.
    pub fn children(&self, id: Id) -> Vec<Id> {
        match self.node(id) {
            Node::Num(_) | Node::Pi | Node::Sym(_) => vec![],
            Node::Add(ts, _) => ts.iter().map(|t| t.0).collect(),
            Node::Mul(fs) => fs.iter().map(|f| f.0).collect(),
            Node::Call(_, a) => vec![*a],
        }
    }

    /// Nodes reachable from `roots`, children before parents.
    pub fn topo(&self, roots: &[Id]) -> Vec<Id> {
        let mut seen = vec![false; self.nodes.len()];
        let mut out = Vec::new();
        let mut stack: Vec<(Id, bool)> = roots.iter().rev().map(|&r| (r, false)).collect();
        while let Some((id, expanded)) = stack.pop() {
            if expanded {
                out.push(id);
                continue;
            }
            if seen[id.0 as usize] {
                continue;
            }
            seen[id.0 as usize] = true;
            stack.push((id, true));
            for c in self.children(id).into_iter().rev() {
                if !seen[c.0 as usize] {
                    stack.push((c, false));
                }
            }
        }
        out
    }

    /// Replaces symbols by expressions everywhere in `id` (memoized within the call).
    pub fn substitute(&mut self, id: Id, map: &HashMap<Sym, Id>) -> Id {
        let mut memo: HashMap<Id, Id> = HashMap::new();
        for n in self.topo(&[id]) {
            let new = match self.node(n).clone() {
                Node::Sym(s) => map.get(&s).copied().unwrap_or(n),
                Node::Num(_) | Node::Pi => n,
                Node::Add(ts, c) => {
                    let mut items: Vec<(Id, Num)> =
                        ts.iter().map(|&(t, k)| (memo[&t], k)).collect();
                    let cid = self.num(c);
                    items.push((cid, Num::ONE));
                    self.linear(&items)
                }
                Node::Mul(fs) => {
                    let items: Vec<(Id, Num)> = fs.iter().map(|&(b, e)| (memo[&b], e)).collect();
                    self.product(&items)
                }
                Node::Call(f, a) => {
                    let a = memo[&a];
                    self.call(f, a)
                }
            };
            memo.insert(n, new);
        }
        memo[&id]
    }

    /// Renders `id` in the description language (for messages and tests).
    pub fn display(&self, id: Id) -> String {
        match self.node(id) {
            Node::Num(n) => {
                if n.is_negative() {
                    format!("({n})")
                } else {
                    n.to_string()
                }
            }
            Node::Pi => "pi".into(),
            Node::Sym(s) => self.name(*s).to_string(),
            Node::Add(ts, c) => {
                let mut s = String::new();
                for (i, &(t, k)) in ts.iter().enumerate() {
                    let body = self.display(t);
                    let sign = if k.is_negative() { "-" } else { "+" };
                    let mag = if k.is_negative() { k.neg() } else { k };
                    if i == 0 {
                        if k.is_negative() {
                            s.push('-');
                        }
                    } else {
                        s.push_str(&format!(" {sign} "));
                    }
                    if mag.is_one() {
                        s.push_str(&body);
                    } else {
                        s.push_str(&format!("{mag}*{body}"));
                    }
                }
                if !c.is_zero() {
                    let mag = if c.is_negative() { c.neg() } else { *c };
                    s.push_str(&format!(
                        " {} {mag}",
                        if c.is_negative() { "-" } else { "+" }
                    ));
                }
                format!("({s})")
            }
            Node::Mul(fs) => fs
                .iter()
                .map(|&(b, e)| match e.as_int() {
                    Some(1) => self.display(b),
                    Some(n) if n > 0 => format!("{}^{n}", self.display(b)),
                    _ => format!("{}^({e})", self.display(b)),
                })
                .collect::<Vec<_>>()
                .join("*"),
            Node::Call(f, a) => format!("{}({})", f.name(), self.display(*a)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hash_consing_shares_equal_expressions() {
        let mut g = Graph::new();
        let (_, x) = g.symbol("x");
        let (_, y) = g.symbol("y");
        let a = g.add(x, y);
        let b = g.add(y, x);
        assert_eq!(a, b);
        let s1 = g.sin(a);
        let s2 = g.sin(b);
        assert_eq!(s1, s2);
    }

    #[test]
    fn like_terms_collect_and_constants_fold() {
        let mut g = Graph::new();
        let (_, x) = g.symbol("x");
        let two = g.int(2);
        let xx = g.add(x, x);
        let two_x = g.mul(two, x);
        assert_eq!(xx, two_x);
        let zero = g.sub(xx, two_x);
        assert_eq!(g.as_num(zero), Some(Num::ZERO));
        let x2 = g.mul(x, x);
        let p = g.pow(x, Num::int(2));
        assert_eq!(x2, p);
        let back = g.div(x2, x);
        assert_eq!(back, x);
        let half = g.num(Num::rat(1, 2));
        let h2 = g.add(half, half);
        assert_eq!(g.as_num(h2), Some(Num::ONE));
    }

    #[test]
    fn trig_symmetry() {
        let mut g = Graph::new();
        let (_, x) = g.symbol("x");
        let mx = g.neg(x);
        let c1 = g.cos(mx);
        let c2 = g.cos(x);
        assert_eq!(c1, c2);
        let s1 = g.sin(mx);
        let s2 = g.sin(x);
        let ns2 = g.neg(s2);
        assert_eq!(s1, ns2);
    }

    #[test]
    fn substitution() {
        let mut g = Graph::new();
        let (sx, x) = g.symbol("x");
        let (_, y) = g.symbol("y");
        let e = g.mul(x, x);
        let yp1 = {
            let one = g.int(1);
            g.add(y, one)
        };
        let map = HashMap::from([(sx, yp1)]);
        let r = g.substitute(e, &map);
        let expect = g.pow(yp1, Num::int(2));
        assert_eq!(r, expect);
    }
}
