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
                    "  [control]: upright q1 = {:?}, q2 = {:.6}; Edes = {:.6}",
                    d.upright_q1.as_slice(),
                    d.upright_q2,
                    d.energy_target,
                );
                match d.initial_state {
                    Some(x) => {
                        let _ = writeln!(o, "    x0 = {}", State::from(x));
                    }
                    None => {
                        let x = crate::setup::hanging_start(d.upright_q1, d.upright_q2);
                        let _ = writeln!(
                            o,
                            "    x0 = {x} (the default hanging start: q2 half a turn from the upright, 0.1 rad off, at rest; --x0 overrides)"
                        );
                    }
                }
                match d.gains {
                    Some(g) => {
                        let _ = writeln!(
                            o,
                            "    Kp = {:?}, Kd = {:?}, Kc = {:?}, Ke = {}",
                            g.kp.as_slice(),
                            g.kd.as_slice(),
                            g.kc.as_slice(),
                            g.ke
                        );
                    }
                    None => o.push_str(
                        "    no gains: pass --gains, or find some with `underactuated tune`\n",
                    ),
                }
                if let Some(k) = paper_linear_gain(i.name) {
                    let _ = writeln!(o, "    linear law at the top: u = -K (x - x_eq), K = {k:?}");
                }
            }
            None => o.push_str("  no [control] table: pass --upright, --gains and --x0\n"),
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
