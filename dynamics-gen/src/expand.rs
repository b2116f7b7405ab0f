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
use crate::num::Num;

/// Highest positive integer power of a sum that is multiplied out.
const MAX_EXPAND_POWER: i64 = 8;

impl Graph {
    /// The normal form of `id` (memoized).
    pub fn expand(&mut self, id: Id) -> Id {
        if let Some(&e) = self.expand_memo.get(&id) {
            return e;
        }
        let e = match self.node(id).clone() {
            Node::Num(_) | Node::Pi | Node::Sym(_) => id,
            Node::Add(ts, c) => {
                let mut items: Vec<(Id, Num)> =
                    ts.iter().map(|&(t, k)| (self.expand(t), k)).collect();
                let cid = self.num(c);
                items.push((cid, Num::ONE));
                self.linear(&items)
            }
            Node::Mul(fs) => {
                let mut acc = self.int(1);
                for &(b, e) in fs.iter() {
                    let b = self.expand(b);
                    match e.as_int() {
                        Some(n) if (1..=MAX_EXPAND_POWER).contains(&n) => {
                            for _ in 0..n {
                                acc = self.mul_expanded(acc, b);
                            }
                        }
                        _ => {
                            let p = self.pow(b, e);
                            acc = self.mul_expanded(acc, p);
                        }
                    }
                }
                acc
            }
            Node::Call(f, a) => {
                let a = self.expand(a);
                self.call(f, a)
            }
        };
        self.expand_memo.insert(id, e);
        self.expand_memo.insert(e, e);
        e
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

    /// Product of two expressions in normal form, in normal form.
    fn mul_expanded(&mut self, a: Id, b: Id) -> Id {
        let ta = self.terms_of(a);
        let tb = self.terms_of(b);
        let mut items = Vec::with_capacity(ta.len() * tb.len());
        for &(ma, ka) in &ta {
            for &(mb, kb) in &tb {
                let m = self.mul(ma, mb);
                let m = self.reduce_trig(m);
                items.push((m, ka.mul(kb)));
            }
        }
        self.linear(&items)
    }

    /// Applies the product-to-sum identities to a monomial until at most one trigonometric
    /// factor is left.
    fn reduce_trig(&mut self, m: Id) -> Id {
        let (coeff, body) = match self.node(m).clone() {
            Node::Add(ts, c) if ts.len() == 1 && c.is_zero() => (ts[0].1, ts[0].0),
            _ => (Num::ONE, m),
        };
        let Node::Mul(fs) = self.node(body).clone() else {
            return m;
        };
        let is_trig = |g: &Graph, b: Id| matches!(g.node(b), Node::Call(Func::Sin | Func::Cos, _));
        let mut trig: Vec<usize> = Vec::new();
        for (i, &(b, e)) in fs.iter().enumerate() {
            if is_trig(self, b) && e.as_int().is_some_and(|n| n > 0) {
                trig.push(i);
            }
        }
        let degree: i64 = trig.iter().map(|&i| fs[i].1.as_int().unwrap_or(0)).sum();
        if degree < 2 {
            return m;
        }
        let first = trig[0];
        let second = if fs[first].1.as_int() >= Some(2) {
            first
        } else {
            trig[1]
        };
        let mut rest: Vec<(Id, Num)> = fs.to_vec();
        rest[first].1 = rest[first].1.add(Num::MINUS_ONE);
        rest[second].1 = rest[second].1.add(Num::MINUS_ONE);
        let pair = self.product_to_sum(fs[first].0, fs[second].0);
        let rest = self.product(&rest);
        let r = self.mul_expanded(rest, pair);
        self.scale(r, coeff)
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
