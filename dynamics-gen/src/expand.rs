//! The trigonometric normal form: products distributed over sums, and products of sines
//! and cosines turned into sums of sines and cosines of sums of angles.
//!
//! After [`Graph::expand`] a polynomial in sines and cosines is a linear combination of
//! monomials each holding at most one `sin` or `cos` factor; since arguments are canonical
//! sums and the functions' symmetry is applied at construction, two such expressions are
//! equal exactly when their ids are. This is what lets `M` derived from point masses be
//! compared with a lumped form by id, and keeps the mass matrix of a chain small
//! (`cos a cos b + sin a sin b` collapses to `cos(a - b)`).

use crate::desc::Func;
use crate::expr::{Graph, Id, Node};
use crate::hash::FastSet;
use crate::num::Num;
use std::collections::BTreeMap;

/// Highest positive integer power of a sum that is multiplied out.
const MAX_EXPAND_POWER: i64 = 8;

/// Highest total degree in sines and cosines of one monomial that is turned into a sum.
pub const MAX_TRIG_DEGREE: i64 = 32;

/// Most terms one expanded expression may have; a product whose expansion would be larger
/// keeps its factored form.
pub const MAX_TERMS: usize = 2048;

/// The work the normal form may do in one graph, in term products (one product of two
/// monomials, or one product-to-sum step, is one unit). Past it, every further product
/// keeps its factored form, which is still exact.
pub const DEFAULT_EXPAND_BUDGET: u64 = 4_000_000;

/// How much of the normal form's budget a graph has used.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ExpandBudget {
    /// Work units spent so far.
    pub used: u64,
    /// Work units allowed.
    pub limit: u64,
    /// Products that were left factored because expanding them was too large or the
    /// budget ran out.
    pub kept_factored: u64,
}

impl Default for ExpandBudget {
    fn default() -> Self {
        ExpandBudget {
            used: 0,
            limit: DEFAULT_EXPAND_BUDGET,
            kept_factored: 0,
        }
    }
}

impl ExpandBudget {
    /// Takes `units` from the budget; false (and nothing taken) when they do not fit.
    fn take(&mut self, units: u64) -> bool {
        if self.used.saturating_add(units) > self.limit {
            return false;
        }
        self.used += units;
        true
    }
}

impl Graph {
    /// The normal form of `id` (memoized). A product whose expansion exceeds
    /// [`MAX_TERMS`] or [`MAX_TRIG_DEGREE`], or the graph's [`ExpandBudget`], is kept as a
    /// product of expanded factors: the result is always equal to `id`, and in normal form
    /// whenever it stays small. Iterative, so the depth of `id` costs no stack.
    pub fn expand(&mut self, id: Id) -> Id {
        if let Some(&e) = self.expand_memo.get(&id) {
            return e;
        }
        for n in self.unmemoized_postorder(id) {
            let e = self.expand_node(n);
            self.expand_memo.insert(n, e);
            self.expand_memo.insert(e, e);
        }
        self.expand_memo[&id]
    }

    /// Nodes below `id` (itself included) that have no normal form yet, children first.
    fn unmemoized_postorder(&self, id: Id) -> Vec<Id> {
        let mut seen: FastSet<Id> = FastSet::default();
        let mut out = Vec::new();
        let mut stack = vec![(id, false)];
        while let Some((n, done)) = stack.pop() {
            if done {
                out.push(n);
                continue;
            }
            if self.expand_memo.contains_key(&n) || !seen.insert(n) {
                continue;
            }
            stack.push((n, true));
            for c in self.children(n).into_iter().rev() {
                if !self.expand_memo.contains_key(&c) && !seen.contains(&c) {
                    stack.push((c, false));
                }
            }
        }
        out
    }

    /// The normal form of one node whose children are already expanded.
    fn expand_node(&mut self, id: Id) -> Id {
        match self.node(id).clone() {
            Node::Num(_) | Node::Pi | Node::Sym(_) => id,
            Node::Add(ts, c) => {
                let mut items: Vec<(Id, Num)> =
                    ts.iter().map(|&(t, k)| (self.expand_memo[&t], k)).collect();
                let cid = self.num(c);
                items.push((cid, Num::ONE));
                self.linear(&items)
            }
            Node::Mul(fs) => {
                let factors: Vec<(Id, Num)> =
                    fs.iter().map(|&(b, e)| (self.expand_memo[&b], e)).collect();
                match self.expand_product(&factors) {
                    Some(e) => e,
                    None => {
                        self.expand_budget.kept_factored += 1;
                        self.product(&factors)
                    }
                }
            }
            Node::Call(f, a) => {
                let a = self.expand_memo[&a];
                self.call(f, a)
            }
        }
    }

    /// `prod b_i ^ e_i` (bases in normal form) multiplied out, or `None` when that is too large.
    fn expand_product(&mut self, factors: &[(Id, Num)]) -> Option<Id> {
        let mut acc = self.int(1);
        for &(b, e) in factors {
            match e.as_int() {
                Some(n) if (1..=MAX_EXPAND_POWER).contains(&n) => {
                    for _ in 0..n {
                        acc = self.mul_expanded(acc, b)?;
                    }
                }
                _ => {
                    let p = self.pow(b, e);
                    acc = self.mul_expanded(acc, p)?;
                }
            }
        }
        Some(acc)
    }

    /// The terms of a sum in normal form, as `(monomial, coefficient)`; constants as `(1, c)`.
    fn terms_of(&mut self, id: Id) -> Vec<(Id, Num)> {
        match self.node(id).clone() {
            Node::Add(ts, c) => {
                let mut v = ts.to_vec();
                if !c.is_zero() {
                    let one = self.int(1);
                    v.push((one, c));
                }
                v
            }
            Node::Num(n) => {
                let one = self.int(1);
                vec![(one, n)]
            }
            _ => vec![(id, Num::ONE)],
        }
    }

    /// Number of terms of the argument of a sine or cosine.
    fn angle_size(&self, t: Id) -> usize {
        match self.node(t) {
            Node::Call(_, a) => self.n_terms(*a),
            _ => 1,
        }
    }

    /// Number of terms of a sum (1 for anything else).
    fn n_terms(&self, id: Id) -> usize {
        match self.node(id) {
            Node::Add(ts, c) => ts.len() + usize::from(!c.is_zero()),
            _ => 1,
        }
    }

    /// Product of two expressions in normal form, in normal form; `None` when it would
    /// exceed [`MAX_TERMS`] or the budget.
    fn mul_expanded(&mut self, a: Id, b: Id) -> Option<Id> {
        let (na, nb) = (self.n_terms(a), self.n_terms(b));
        if na.saturating_mul(nb) > 4 * MAX_TERMS || !self.expand_budget.take((na * nb) as u64) {
            return None;
        }
        let ta = self.terms_of(a);
        let tb = self.terms_of(b);
        let mut items = Vec::with_capacity(ta.len() * tb.len());
        for &(ma, ka) in &ta {
            for &(mb, kb) in &tb {
                let m = self.mul(ma, mb);
                for (t, k) in self.reduce_trig(m, 0)? {
                    items.push((t, k.mul(ka).mul(kb)));
                }
            }
        }
        let r = self.linear(&items);
        (self.n_terms(r) <= MAX_TERMS).then_some(r)
    }

    /// Applies the product-to-sum identities to a monomial until each term has at most one
    /// trigonometric factor; the result as `(monomial, coefficient)` terms. The trigonometric
    /// factors are multiplied in one at a time into a sum over distinct angles, so `cos(x)^n`
    /// costs `O(n^2)` steps.
    fn reduce_trig(&mut self, m: Id, depth: u32) -> Option<Vec<(Id, Num)>> {
        let (coeff, body) = match self.node(m).clone() {
            Node::Add(ts, c) if ts.len() == 1 && c.is_zero() => (ts[0].1, ts[0].0),
            _ => (Num::ONE, m),
        };
        let Node::Mul(fs) = self.node(body).clone() else {
            return Some(vec![(m, Num::ONE)]);
        };
        let is_trig = |g: &Graph, b: Id| matches!(g.node(b), Node::Call(Func::Sin | Func::Cos, _));
        let mut trig: Vec<(Id, i64)> = Vec::new();
        let mut rest: Vec<(Id, Num)> = Vec::new();
        for &(b, e) in fs.iter() {
            match e.as_int() {
                Some(n) if n > 0 && is_trig(self, b) => trig.push((b, n)),
                _ => rest.push((b, e)),
            }
        }
        let degree = trig.iter().fold(0i64, |d, t| d.saturating_add(t.1));
        if degree < 2 {
            return Some(vec![(m, Num::ONE)]);
        }
        if degree > MAX_TRIG_DEGREE || depth > 4 {
            return None;
        }
        // A sum over single sines/cosines (or 1), keyed by node, multiplied by each factor.
        let one = self.int(1);
        let mut acc: BTreeMap<Id, Num> = BTreeMap::from([(one, coeff)]);
        for &(t, n) in &trig {
            for _ in 0..n {
                if !self.expand_budget.take(acc.len() as u64) {
                    return None;
                }
                let mut next: BTreeMap<Id, Num> = BTreeMap::new();
                for (&a, &k) in &acc {
                    let pair = if a == one {
                        t
                    } else {
                        // Adding the two angles touches every term of both.
                        let size = self.angle_size(a) + self.angle_size(t);
                        if !self.expand_budget.take(size as u64) {
                            return None;
                        }
                        self.product_to_sum(a, t)
                    };
                    for (p, kp) in self.terms_of(pair) {
                        let e = next.entry(p).or_insert(Num::ZERO);
                        *e = e.add(k.mul(kp));
                    }
                }
                next.retain(|_, k| !k.is_zero());
                if next.len() > MAX_TERMS {
                    return None;
                }
                acc = next;
            }
        }
        let rest = self.product(&rest);
        let mut out = Vec::new();
        for (mr, kr) in self.terms_of(rest) {
            for (&a, &k) in &acc {
                let p = self.mul(mr, a);
                for (t, kt) in self.reduce_trig(p, depth + 1)? {
                    out.push((t, kt.mul(k).mul(kr)));
                }
            }
        }
        Some(out)
    }

    /// `t1 * t2` for two sines/cosines, as a sum of sines/cosines of the sum and difference.
    fn product_to_sum(&mut self, t1: Id, t2: Id) -> Id {
        let (Node::Call(f1, a), Node::Call(f2, b)) = (self.node(t1).clone(), self.node(t2).clone())
        else {
            unreachable!("product_to_sum takes two trigonometric calls");
        };
        let sum = self.add(a, b);
        let diff = self.sub(a, b);
        let half = Num::rat(1, 2);
        let (x, kx, y, ky) = match (f1, f2) {
            (Func::Sin, Func::Sin) => (self.cos(diff), half, self.cos(sum), half.neg()),
            (Func::Cos, Func::Cos) => (self.cos(diff), half, self.cos(sum), half),
            (Func::Sin, Func::Cos) => (self.sin(sum), half, self.sin(diff), half),
            (Func::Cos, Func::Sin) => {
                let d = self.sub(b, a);
                (self.sin(sum), half, self.sin(d), half)
            }
            _ => unreachable!("only sin and cos are reduced"),
        };
        self.linear(&[(x, kx), (y, ky)])
    }
}

#[cfg(test)]
mod tests {
    use crate::expr::Graph;
    use crate::num::Num;

    #[test]
    fn pythagoras_and_angle_difference() {
        let mut g = Graph::new();
        let (_, a) = g.symbol("a");
        let (_, b) = g.symbol("b");
        let (sa, ca, sb, cb) = (g.sin(a), g.cos(a), g.sin(b), g.cos(b));
        let s2 = g.mul(sa, sa);
        let c2 = g.mul(ca, ca);
        let one = g.add(s2, c2);
        let one = g.expand(one);
        assert_eq!(g.as_num(one), Some(Num::ONE));
        let p = g.mul(ca, cb);
        let q = g.mul(sa, sb);
        let e = g.add(p, q);
        let e = g.expand(e);
        let d = g.sub(a, b);
        let expect = g.cos(d);
        assert_eq!(e, expect);
    }

    #[test]
    fn squares_of_sums_multiply_out() {
        let mut g = Graph::new();
        let (_, x) = g.symbol("x");
        let (_, y) = g.symbol("y");
        let s = g.add(x, y);
        let sq = g.pow(s, Num::int(2));
        let e = g.expand(sq);
        let x2 = g.mul(x, x);
        let y2 = g.mul(y, y);
        let xy = g.mul(x, y);
        let expect = g.linear(&[(x2, Num::ONE), (y2, Num::ONE), (xy, Num::int(2))]);
        assert_eq!(e, expect);
    }
}
