//! Lowering of sines and cosines of sums of coordinates to the angle-addition formulas, so
//! that generated code calls `sin_cos` once per coordinate and builds every other angle
//! with a few multiplications.

use crate::desc::Func;
use crate::expr::{Graph, Id, Node, Sym};
use crate::hash::{FastMap, FastSet};
use crate::num::Num;

/// A memoized rewrite of a graph's nodes; remembers readable names for the angles it builds.
pub struct TrigLowering {
    coords: FastSet<Sym>,
    memo: FastMap<Id, Id>,
    /// Names for the nodes that stand for `sin`/`cos` of a combination, e.g. `s_th1_th2`.
    pub names: FastMap<Id, String>,
}

impl TrigLowering {
    /// Lowering for angles that are integer combinations of `coords`.
    pub fn new(coords: &[Sym]) -> TrigLowering {
        TrigLowering {
            coords: coords.iter().copied().collect(),
            memo: FastMap::default(),
            names: FastMap::default(),
        }
    }

    /// `arg` as `[(coordinate, integer coefficient)]`, if it is such a combination.
    fn combination(&self, g: &Graph, arg: Id) -> Option<Vec<(Sym, i64)>> {
        match g.node(arg) {
            Node::Sym(s) if self.coords.contains(s) => Some(vec![(*s, 1)]),
            Node::Add(ts, c) if c.is_zero() => ts
                .iter()
                .map(|&(t, k)| match (g.node(t), k.as_int()) {
                    (Node::Sym(s), Some(k)) if self.coords.contains(s) => Some((*s, k)),
                    _ => None,
                })
                .collect(),
            _ => None,
        }
    }

    fn angle_name(g: &Graph, comb: &[(Sym, i64)]) -> String {
        comb.iter()
            .map(|&(s, k)| match k {
                1 => g.name(s).to_string(),
                -1 => format!("m{}", g.name(s)),
                k if k < 0 => format!("m{}{}", -k, g.name(s)),
                k => format!("{k}{}", g.name(s)),
            })
            .collect::<Vec<_>>()
            .join("_")
    }

    /// The rewritten `id`.
    pub fn lower(&mut self, g: &mut Graph, id: Id) -> Id {
        if let Some(&r) = self.memo.get(&id) {
            return r;
        }
        for n in g.topo(&[id]) {
            if self.memo.contains_key(&n) {
                continue;
            }
            let new = match g.node(n).clone() {
                Node::Num(_) | Node::Pi | Node::Sym(_) => n,
                Node::Add(ts, c) => {
                    let mut items: Vec<(Id, Num)> =
                        ts.iter().map(|&(t, k)| (self.memo[&t], k)).collect();
                    let cid = g.num(c);
                    items.push((cid, Num::ONE));
                    g.linear(&items)
                }
                Node::Mul(fs) => {
                    let items: Vec<(Id, Num)> =
                        fs.iter().map(|&(b, e)| (self.memo[&b], e)).collect();
                    g.product(&items)
                }
                Node::Call(f @ (Func::Sin | Func::Cos), a) => match self.combination(g, a) {
                    Some(comb) => self.trig(g, f, &comb),
                    None => {
                        let a = self.memo[&a];
                        g.call(f, a)
                    }
                },
                Node::Call(f, a) => {
                    let a = self.memo[&a];
                    g.call(f, a)
                }
            };
            self.memo.insert(n, new);
        }
        self.memo[&id]
    }

    /// `f(sum k_i q_i)` from the sines and cosines of the coordinates.
    fn trig(&mut self, g: &mut Graph, f: Func, comb: &[(Sym, i64)]) -> Id {
        let items: Vec<(Id, Num)> = comb.iter().map(|&(s, k)| (g.sym(s), Num::int(k))).collect();
        let arg = g.linear(&items);
        let key = g.call(f, arg);
        if comb.len() == 1 && comb[0].1 == 1 {
            return key;
        }
        if let Some(&r) = self.memo.get(&key) {
            return r;
        }
        // Peel one unit of the last coordinate: f(rest + q) or f(rest - q).
        let (q, k) = *comb.last().unwrap_or(&comb[0]);
        let unit = k.signum();
        let mut rest: Vec<(Sym, i64)> = comb.to_vec();
        let last = rest.len() - 1;
        rest[last].1 -= unit;
        rest.retain(|&(_, k)| k != 0);
        let qid = g.sym(q);
        let (sq, cq) = (g.sin(qid), g.cos(qid));
        let (sr, cr) = if rest.is_empty() {
            (g.int(0), g.int(1))
        } else {
            (
                self.trig_signed(g, Func::Sin, &rest),
                self.trig_signed(g, Func::Cos, &rest),
            )
        };
        let sq = g.scale(sq, Num::int(unit));
        let (p1, p2) = match f {
            Func::Sin => (g.mul(sr, cq), g.mul(cr, sq)),
            _ => (g.mul(cr, cq), g.mul(sr, sq)),
        };
        let r = match f {
            Func::Sin => g.add(p1, p2),
            _ => g.sub(p1, p2),
        };
        let prefix = if f == Func::Sin { "s" } else { "c" };
        self.names
            .entry(r)
            .or_insert_with(|| format!("{prefix}_{}", Self::angle_name(g, comb)));
        self.memo.insert(key, r);
        r
    }

    /// `f(sum k_i q_i)`, lowered; the constructor normalizes the sign of the combination.
    fn trig_signed(&mut self, g: &mut Graph, f: Func, comb: &[(Sym, i64)]) -> Id {
        let items: Vec<(Id, Num)> = comb.iter().map(|&(s, k)| (g.sym(s), Num::int(k))).collect();
        let arg = g.linear(&items);
        let direct = g.call(f, arg);
        self.lower(g, direct)
    }
}
