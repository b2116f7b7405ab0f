//! `systems`: the generated systems with their coordinates, parameters and control choices.

use crate::setup::paper_linear_gain;
use anyhow::Result;
use controller::State;
use dynamics_api::{System, Visitor};
use std::fmt::Write as _;

/// The names of the generated systems.
pub fn names() -> &'static [&'static str] {
    ::systems::NAMES
}

struct ListV;

impl Visitor for ListV {
    type Output = String;
    fn visit<const N: usize, S: System<N> + Clone + Send + Sync + 'static>(self, s: &S) -> String {
        let i = s.info();
        let mut o = format!(
            "{} ({}): {}\n  source: {}\n  active: {:?}, passive: {}\n  parameters:",
            i.name, i.type_name, i.doc, i.source, i.active, i.passive
        );
        for p in i.params {
            let _ = write!(o, " {} = {} {};", p.name, p.default, p.unit);
        }
        o.push('\n');
        match s.defaults() {
            Some(d) => {
                let _ = writeln!(
                    o,
                    "  paper's choices: Edes = {:.6}, upright q1 = {:?}, q2 = {:.6}\n    x0 = {}\n    Kp = {:?}, Kd = {:?}, Kc = {:?}, Ke = {}",
                    d.energy_target,
                    d.upright_q1.as_slice(),
                    d.upright_q2,
                    State::new(d.q1, d.q2, d.q1dot, d.q2dot),
                    d.kp.as_slice(),
                    d.kd.as_slice(),
                    d.kc.as_slice(),
                    d.ke
                );
                if let Some(k) = paper_linear_gain(i.name) {
                    let _ = writeln!(o, "    linear law at the top: u = -K (x - x_eq), K = {k:?}");
                }
            }
            None => o.push_str("  no paper gains: pass --gains and --x0\n"),
        }
        o
    }
}

/// `systems`.
pub fn run() -> Result<()> {
    for n in names() {
        if let Some(t) = ::systems::visit(n, ListV) {
            println!("{t}");
        }
    }
    Ok(())
}
