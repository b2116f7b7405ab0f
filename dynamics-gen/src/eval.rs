//! Numeric evaluation of the DAG, for checks at generation time and the `eval` command.

use crate::desc::Func;
use crate::expr::{Graph, Id, Node};

impl Graph {
    /// Evaluates every root at once; `values[s]` is the value of symbol `s` (NaN for an
    /// unset symbol, so that a missing binding cannot go unnoticed).
    pub fn eval_many(&self, roots: &[Id], values: &[f64]) -> Vec<f64> {
        let order = self.topo(roots);
        let mut v = vec![f64::NAN; self.len()];
        for id in order {
            v[id.0 as usize] = match self.node(id) {
                Node::Num(n) => n.to_f64(),
                Node::Pi => std::f64::consts::PI,
                Node::Sym(s) => values.get(s.0 as usize).copied().unwrap_or(f64::NAN),
                Node::Add(ts, c) => ts.iter().fold(c.to_f64(), |acc, &(t, k)| {
                    acc + k.to_f64() * v[t.0 as usize]
                }),
                Node::Mul(fs) => fs.iter().fold(1.0, |acc, &(b, e)| {
                    let x = v[b.0 as usize];
                    acc * match e.as_int() {
                        Some(n) if i32::try_from(n).is_ok() => x.powi(n as i32),
                        _ => x.powf(e.to_f64()),
                    }
                }),
                Node::Call(f, a) => {
                    let x = v[a.0 as usize];
                    match f {
                        Func::Sin => x.sin(),
                        Func::Cos => x.cos(),
                        Func::Tan => x.tan(),
                        Func::Sqrt => x.sqrt(),
                        Func::Exp => x.exp(),
                        Func::Ln => x.ln(),
                    }
                }
            };
        }
        roots.iter().map(|r| v[r.0 as usize]).collect()
    }

    /// Evaluates one expression.
    pub fn eval(&self, root: Id, values: &[f64]) -> f64 {
        self.eval_many(&[root], values)[0]
    }
}
