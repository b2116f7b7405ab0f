//! What a search starts from and what it prints for the next command: its start states and
//! their description, and the options of the `simulate` line that runs the tuned controller.

use super::Args;
use anyhow::{bail, Context, Result};
use dynamics_api::System;

/// The starts of a search: x0, then `--starts` seeded perturbations of it or, with
/// `--starts-over`, a seeded Latin hypercube over the named state components.
pub(super) fn start_states<const N: usize, S: System<N>>(
    s: &S,
    a: &Args,
    x0: &controller::State<N>,
) -> Result<Vec<controller::State<N>>> {
    let Some(text) = &a.starts_over else {
        return Ok(controller::tune::starts(x0, a.starts, a.spread, a.seed));
    };
    let axes = sweep::spec::parse_axes(s.info(), text, true).context("--starts-over")?;
    let mut out = vec![*x0];
    for vals in sweep::spec::points(
        &axes,
        sweep::spec::Design::LatinHypercube { n: a.starts },
        a.seed,
    ) {
        let mut x = x0.to_vec();
        for (axis, v) in axes.iter().zip(vals) {
            match axis.target {
                sweep::spec::Target::State(k) => x[k] = v,
                sweep::spec::Target::Param(_) => bail!(
                    "--starts-over: `{}` is a parameter; the starts vary the state only (sweep --over varies the plant)",
                    axis.name
                ),
            }
        }
        let start = controller::State::<N>::from_slice(&x).context("--starts-over")?;
        controller::conditions::validate_x0(&start)
            .with_context(|| format!("--starts-over: the start {x:?}"))?;
        out.push(start);
    }
    Ok(out)
}

/// The options after the gains in the printed `simulate` line, so that it runs the tuned
/// controller whatever the description says: the chosen LQR weights and the torque limit.
pub(super) fn simulate_tail(w: &controller::Weights, limit: Option<f64>) -> String {
    let list = |v: &[f64]| {
        v.iter()
            .map(|x| format!("{x}"))
            .collect::<Vec<_>>()
            .join(",")
    };
    let mut t = format!(" --lqr-q {} --lqr-r {}", list(&w.q), list(&w.r));
    if let Some(l) = limit {
        t += &format!(" --torque-limit {l}");
    }
    t
}

/// How the starts were made, for the reports.
pub(super) fn starts_text(a: &Args) -> String {
    match &a.starts_over {
        Some(t) => format!("x0 and {} Latin-hypercube points over \"{t}\"", a.starts),
        None => format!("x0 and {} perturbations of {}", a.starts, a.spread),
    }
}
