//! `systems`: the generated systems with their coordinates, parameters and control choices.

use crate::setup::paper_linear_gain;
use anyhow::Result;
use controller::State;
use dynamics_api::{System, Visitor};
use std::fmt::Write as _;

/// The names of the generated systems.
pub fn names() -> &'static [&'static str] {
    crate::registry().names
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
        if !s.overridden().is_empty() {
            let _ = writeln!(
                o,
                "  overridden URDF values ([parameters]): {}",
                s.overridden().join(", ")
            );
        }
        o.push_str(&dissipation_line(s.dissipation(), i));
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
        if let Some(s) = (crate::registry().get)(n) {
            println!("{}", s.visit(ListV));
        }
    }
    Ok(())
}

/// What a system's dissipation is, one line: per coordinate with any, its damping and friction.
pub fn dissipation_line<const N: usize>(
    d: Option<dynamics_api::Dissipation<N>>,
    i: &dynamics_api::SystemInfo,
) -> String {
    let Some(d) = d else {
        return "  dissipation: none (conservative)\n".to_string();
    };
    let mut parts = Vec::new();
    let coords = i.active.iter().copied().chain([i.passive]);
    let damping = d.damping_q1.iter().copied().chain([d.damping_q2]);
    let friction = d.friction_q1.iter().copied().chain([d.friction_q2]);
    for ((c, dv), fv) in coords.zip(damping).zip(friction) {
        if dv != 0.0 || fv != 0.0 {
            parts.push(format!("{c}: damping {dv} N m s/rad, friction {fv} N m"));
        }
    }
    format!(
        "  dissipation (plant; `simulate --no-dissipation` turns it off): {}\n",
        parts.join("; ")
    )
}
