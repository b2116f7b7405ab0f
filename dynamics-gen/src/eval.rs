//! Numeric evaluation of the DAG, for checks at generation time and the `eval` command: the
//! roots lowered into a [`Tape`] and run by its evaluator, the one every numeric path shares.

use crate::expr::{Graph, Id};
use crate::tape::Tape;

impl Graph {
    /// Evaluates every root at once; `values[s]` is the value of symbol `s` (NaN for an
    /// unset symbol, so that a missing binding cannot go unnoticed).
    pub fn eval_many(&self, roots: &[Id], values: &[f64]) -> Vec<f64> {
        eval_tape(&Tape::from_graph(self, roots), values)
    }

    /// Evaluates one expression.
    pub fn eval(&self, root: Id, values: &[f64]) -> f64 {
        self.eval_many(&[root], values)[0]
    }
}

/// Runs a tape of [`Tape::from_graph`] with `values[s]` for symbol `s` (NaN for the symbols
/// past `values`): [`Graph::eval_many`] with the tape lowered once for many points.
pub fn eval_tape(tape: &Tape, values: &[f64]) -> Vec<f64> {
    let mut base = vec![f64::NAN; tape.n_base().max(values.len())];
    base[..values.len()].copy_from_slice(values);
    tape.eval(&base, &[])
}
