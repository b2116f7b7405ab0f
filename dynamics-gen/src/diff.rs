//! Symbolic differentiation, memoized per (node, variable) in the graph.

use crate::desc::Func;
use crate::expr::{Graph, Id, Node, Sym};
use crate::hash::FastSet;
use crate::num::Num;

impl Graph {
    /// `d id / d s`. Results are memoized, so differentiating a shared subexpression twice
    /// costs one lookup. Iterative, so the depth of `id` costs no stack.
    pub fn diff(&mut self, id: Id, s: Sym) -> Id {
        if let Some(&d) = self.diff_memo.get(&(id, s)) {
            return d;
        }
        let mut seen: FastSet<Id> = FastSet::default();
        let mut stack = vec![(id, false)];
        while let Some((n, done)) = stack.pop() {
            if done {
                let d = self.diff_node(n, s);
                self.diff_memo.insert((n, s), d);
                continue;
            }
            if self.diff_memo.contains_key(&(n, s)) || !seen.insert(n) {
                continue;
            }
            stack.push((n, true));
            for c in self.children(n).into_iter().rev() {
                if !self.diff_memo.contains_key(&(c, s)) && !seen.contains(&c) {
                    stack.push((c, false));
                }
            }
        }
        self.diff_memo[&(id, s)]
    }

    /// The derivative of one node whose children's derivatives are memoized.
    fn diff_node(&mut self, id: Id, s: Sym) -> Id {
        match self.node(id).clone() {
            Node::Num(_) | Node::Pi => self.int(0),
            Node::Sym(t) => self.int(i64::from(t == s)),
            Node::Add(ts, _) => {
                let items: Vec<(Id, Num)> = ts.iter().map(|&(t, k)| (self.diff(t, s), k)).collect();
                self.linear(&items)
            }
            Node::Mul(fs) => {
                let mut terms = Vec::with_capacity(fs.len());
                for i in 0..fs.len() {
                    let (b, e) = fs[i];
                    let db = self.diff(b, s);
                    if self.as_num(db) == Some(Num::ZERO) {
                        continue;
                    }
                    let mut items: Vec<(Id, Num)> = fs.to_vec();
                    items[i].1 = e.add(Num::MINUS_ONE);
                    items.push((db, Num::ONE));
                    let t = self.product(&items);
                    terms.push((t, e));
                }
                self.linear(&terms)
            }
            Node::Call(f, a) => {
                let da = self.diff(a, s);
                if self.as_num(da) == Some(Num::ZERO) {
                    self.int(0)
                } else {
                    let outer = match f {
                        Func::Sin => self.cos(a),
                        Func::Cos => {
                            let sa = self.sin(a);
                            self.neg(sa)
                        }
                        Func::Tan => {
                            let t = self.call(Func::Tan, a);
                            let t2 = self.pow(t, Num::int(2));
                            let one = self.int(1);
                            self.add(one, t2)
                        }
                        Func::Exp => id,
                        Func::Ln => self.pow(a, Num::MINUS_ONE),
                        Func::Sqrt => {
                            let r = self.pow(a, Num::rat(-1, 2));
                            self.scale(r, Num::rat(1, 2))
                        }
                    };
                    self.mul(outer, da)
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use crate::expr::Graph;
    use crate::num::Num;

    #[test]
    fn product_and_chain_rules() {
        let mut g = Graph::new();
        let (sx, x) = g.symbol("x");
        let (_, y) = g.symbol("y");
        let x2 = g.pow(x, Num::int(2));
        let e = g.mul(x2, y);
        let d = g.diff(e, sx);
        let two_xy = {
            let xy = g.mul(x, y);
            g.scale(xy, Num::int(2))
        };
        assert_eq!(d, two_xy);
        let s = g.sin(x2);
        let ds = g.diff(s, sx);
        let c = g.cos(x2);
        let expect = {
            let cx = g.mul(c, x);
            g.scale(cx, Num::int(2))
        };
        assert_eq!(ds, expect);
    }
}
