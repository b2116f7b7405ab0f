//! From a set of roots to straight-line code: which nodes get a named `let`, in which
//! order, and what each costs.
//!
//! The DAG is hash-consed, so common subexpressions are already shared nodes; this pass
//! only decides naming. A node used more than once in a block (or a trigonometric call) is
//! bound to a name; a node used once is written inline into its user. Operation counts are
//! reported for the expression trees as written (every use recomputed, "before CSE") and for
//! the emitted code (each shared node once, "after CSE").

use crate::desc::Func;
use crate::expr::{Graph, Id, Node};
use crate::hash::FastMap;

/// Arithmetic operations a node costs by itself: additions, multiplications, divisions,
/// function calls (a `sin_cos` pair counts as two calls).
pub fn node_ops(g: &Graph, id: Id) -> u64 {
    match g.node(id) {
        Node::Num(_) | Node::Pi | Node::Sym(_) => 0,
        Node::Add(ts, c) => {
            let adds = ts.len() as u64 - 1 + u64::from(!c.is_zero());
            let muls = ts
                .iter()
                .filter(|(_, k)| !(k.is_one() || k.neg().is_one()))
                .count() as u64;
            adds + muls
        }
        Node::Mul(fs) => {
            let mut ops = fs.len() as u64 - 1;
            for (_, e) in fs.iter() {
                ops += match e.as_int() {
                    Some(n) => {
                        (n.unsigned_abs()).saturating_sub(1) + u64::from(n < 0 && fs.len() == 1)
                    }
                    None => 1,
                };
            }
            ops
        }
        Node::Call(..) => 1,
    }
}

/// Operations to evaluate `roots` as trees, every shared node recomputed at each use.
pub fn tree_ops(g: &Graph, roots: &[Id]) -> f64 {
    let mut memo: FastMap<Id, f64> = FastMap::default();
    for id in g.topo(roots) {
        let own = node_ops(g, id) as f64;
        let kids: f64 = g.children(id).iter().map(|c| memo[c]).sum();
        memo.insert(id, own + kids);
    }
    roots.iter().map(|r| memo[r]).sum()
}

/// Deepest nesting of nodes written inline into one expression; a deeper node gets a `let`,
/// so the emitted expressions (and the passes of `syn` and `prettyplease` over them) stay
/// shallow whatever the depth of the graph.
pub const MAX_INLINE_DEPTH: usize = 48;

/// The straight-line schedule of a block.
#[derive(Debug, Clone, Default)]
pub struct Schedule {
    /// Nodes to bind with `let`, in evaluation order.
    pub bound: Vec<Id>,
    /// Every computed (non-leaf) node, in evaluation order.
    pub order: Vec<Id>,
    /// Operations in the block, each node once.
    pub ops: u64,
}

/// Plans a block that computes `roots`; nodes for which `is_leaf` holds are inputs.
pub fn schedule(g: &Graph, roots: &[Id], is_leaf: &dyn Fn(Id) -> bool) -> Schedule {
    let mut uses: FastMap<Id, usize> = FastMap::default();
    let mut order = Vec::new();
    let mut seen: FastMap<Id, bool> = FastMap::default();
    let mut stack: Vec<(Id, bool)> = roots.iter().rev().map(|&r| (r, false)).collect();
    for &r in roots {
        *uses.entry(r).or_insert(0) += 1;
    }
    while let Some((id, done)) = stack.pop() {
        if done {
            order.push(id);
            continue;
        }
        if seen.insert(id, true).is_some() {
            continue;
        }
        if is_leaf(id) {
            continue;
        }
        stack.push((id, true));
        for c in g.children(id).into_iter().rev() {
            *uses.entry(c).or_insert(0) += 1;
            if !seen.contains_key(&c) {
                stack.push((c, false));
            }
        }
    }
    let mut ops = 0;
    let mut bound = Vec::new();
    // Depth of each node written inline; bound nodes and leaves count 0.
    let mut depth: FastMap<Id, usize> = FastMap::default();
    for &id in &order {
        ops += node_ops(g, id);
        let shared = uses.get(&id).copied().unwrap_or(0) > 1;
        let trig = matches!(g.node(id), Node::Call(Func::Sin | Func::Cos, _));
        let atomic = matches!(g.node(id), Node::Num(_) | Node::Pi | Node::Sym(_));
        let d = 1 + g
            .children(id)
            .iter()
            .map(|c| depth.get(c).copied().unwrap_or(0))
            .max()
            .unwrap_or(0);
        if (shared || trig || d > MAX_INLINE_DEPTH) && !atomic {
            bound.push(id);
            depth.insert(id, 0);
        } else {
            depth.insert(id, d);
        }
    }
    Schedule { bound, order, ops }
}
