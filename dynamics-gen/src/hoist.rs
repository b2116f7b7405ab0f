//! Parameter abstraction: every parameter-only subexpression becomes a constant computed
//! once per parameter set, and the terms of every sum are grouped by their state-dependent
//! part, so `m2 l1 l2 cos th2 + m3 l1 l2 cos th2` is emitted as `k[3] * cos th2`.

use crate::expr::{Graph, Id, Node, Sym};
use crate::hash::{FastMap, FastSet};
use crate::num::Num;
use std::collections::BTreeMap;

/// The rewrite, with the constants it introduced.
pub struct Abstraction {
    state: FastSet<Sym>,
    dep: FastMap<Id, bool>,
    memo: FastMap<Id, Id>,
    by_def: FastMap<Id, Sym>,
    /// Constants in order of creation: a symbol and its parameter-only definition.
    pub consts: Vec<(Sym, Id)>,
}

impl Abstraction {
    /// An abstraction where `state` are the symbols that vary between calls.
    pub fn new(state: impl IntoIterator<Item = Sym>) -> Abstraction {
        Abstraction {
            state: state.into_iter().collect(),
            dep: FastMap::default(),
            memo: FastMap::default(),
            by_def: FastMap::default(),
            consts: Vec::new(),
        }
    }

    fn depends(&mut self, g: &Graph, id: Id) -> bool {
        if let Some(&d) = self.dep.get(&id) {
            return d;
        }
        for n in g.topo(&[id]) {
            if self.dep.contains_key(&n) {
                continue;
            }
            let d = match g.node(n) {
                Node::Sym(s) => self.state.contains(s),
                Node::Num(_) | Node::Pi => false,
                _ => g.children(n).iter().any(|c| self.dep[c]),
            };
            self.dep.insert(n, d);
        }
        self.dep[&id]
    }

    /// A parameter-only expression as a leaf: itself if atomic, else a constant symbol.
    fn constant(&mut self, g: &mut Graph, def: Id) -> Id {
        if matches!(g.node(def), Node::Num(_) | Node::Sym(_) | Node::Pi) {
            return def;
        }
        if let Some(&s) = self.by_def.get(&def) {
            return g.sym(s);
        }
        let (s, id) = g.symbol(&format!("k{}", self.consts.len()));
        self.dep.insert(id, false);
        self.by_def.insert(def, s);
        self.consts.push((s, def));
        id
    }

    /// Splits a term into its parameter-only factor and its state-dependent factor.
    fn split(&mut self, g: &mut Graph, t: Id) -> (Id, Id) {
        match g.node(t).clone() {
            Node::Mul(fs) => {
                let mut p = Vec::new();
                let mut s = Vec::new();
                for &(b, e) in fs.iter() {
                    if self.depends(g, b) {
                        s.push((b, e));
                    } else {
                        p.push((b, e));
                    }
                }
                (g.product(&p), g.product(&s))
            }
            _ if self.depends(g, t) => (g.int(1), t),
            _ => (t, g.int(1)),
        }
    }

    /// The rewritten `id`.
    pub fn rewrite(&mut self, g: &mut Graph, id: Id) -> Id {
        if let Some(&r) = self.memo.get(&id) {
            return r;
        }
        let r = if !self.depends(g, id) {
            self.constant(g, id)
        } else {
            match g.node(id).clone() {
                Node::Num(_) | Node::Pi | Node::Sym(_) => id,
                Node::Add(ts, c) => {
                    let mut groups: BTreeMap<Id, Vec<(Id, Num)>> = BTreeMap::new();
                    let mut order = Vec::new();
                    let cid = g.num(c);
                    let one = g.int(1);
                    groups.entry(one).or_default().push((cid, Num::ONE));
                    for &(t, k) in ts.iter() {
                        let (p, s) = self.split(g, t);
                        if !groups.contains_key(&s) {
                            order.push(s);
                        }
                        groups.entry(s).or_default().push((p, k));
                    }
                    let mut items = Vec::new();
                    for s in order.into_iter().chain([one]) {
                        let coeff = g.linear(&groups[&s]);
                        let s2 = if s == one { one } else { self.rewrite(g, s) };
                        let (num, rest) = match g.node(coeff).clone() {
                            Node::Num(n) => (n, None),
                            Node::Add(ts, c) if ts.len() == 1 && c.is_zero() => {
                                (ts[0].1, Some(ts[0].0))
                            }
                            _ => (Num::ONE, Some(coeff)),
                        };
                        let term = match rest {
                            None => s2,
                            Some(r) => {
                                let k = self.constant(g, r);
                                g.mul(k, s2)
                            }
                        };
                        items.push((term, num));
                    }
                    g.linear(&items)
                }
                Node::Mul(_) => {
                    let (p, s) = self.split(g, id);
                    let (num, rest) = match g.node(p).clone() {
                        Node::Num(n) => (n, None),
                        Node::Add(ts, c) if ts.len() == 1 && c.is_zero() => {
                            (ts[0].1, Some(ts[0].0))
                        }
                        _ => (Num::ONE, Some(p)),
                    };
                    let Node::Mul(fs) = g.node(s).clone() else {
                        let s2 = self.rewrite(g, s);
                        let t = match rest {
                            Some(r) => {
                                let k = self.constant(g, r);
                                g.mul(k, s2)
                            }
                            None => s2,
                        };
                        return self.finish(g, id, t, num);
                    };
                    let mut items: Vec<(Id, Num)> =
                        fs.iter().map(|&(b, e)| (self.rewrite(g, b), e)).collect();
                    if let Some(r) = rest {
                        items.push((self.constant(g, r), Num::ONE));
                    }
                    let t = g.product(&items);
                    return self.finish(g, id, t, num);
                }
                Node::Call(f, a) => {
                    let a = self.rewrite(g, a);
                    g.call(f, a)
                }
            }
        };
        self.memo.insert(id, r);
        r
    }

    fn finish(&mut self, g: &mut Graph, id: Id, t: Id, num: Num) -> Id {
        let r = g.scale(t, num);
        self.memo.insert(id, r);
        r
    }
}
