//! What a search starts from and what it prints for the next command: its start states and
//! their description, and the options of the `simulate` line that runs the tuned controller.

use super::Args;
use anyhow::{bail, Context, Result};
use dynamics_api::System;

/// Further starts of the default region and of `--starts-over` (Latin-hypercube points):
/// enough that a set catching them all catches the region's sweep, few enough that a plain
/// `tune` stays a matter of minutes.
pub(super) const REGION_STARTS: usize = 32;

/// Further starts of `--perturbed` (seeded perturbations of x0), as before the region.
pub(super) const PERTURBED_STARTS: usize = 8;

/// The standard deviation of `--perturbed`'s perturbations (rad, rad/s).
pub(super) const SPREAD: f64 = 0.05;

/// How a search's further starts are drawn.
pub(super) enum Design {
    /// `n` seeded perturbations of x0 of standard deviation `spread`.
    Perturbed { n: usize, spread: f64 },
    /// `n` seeded Latin-hypercube points over `axes` (the text of `--starts-over`, or of the
    /// default region), the other components at x0's.
    Over {
        n: usize,
        axes: String,
        default: bool,
    },
}

/// The design the options ask for: `--perturbed` or `--spread`, `--starts-over`, else the
/// region of `sweep::spec::region_around` x0.
pub(super) fn design<const N: usize, S: System<N>>(
    s: &S,
    a: &Args,
    x0: &controller::State<N>,
) -> Result<Design> {
    if a.perturbed || a.spread.is_some() {
        return Ok(Design::Perturbed {
            n: a.starts.unwrap_or(PERTURBED_STARTS),
            spread: a.spread.unwrap_or(SPREAD),
        });
    }
    let n = a.starts.unwrap_or(REGION_STARTS);
    Ok(match &a.starts_over {
        Some(t) => Design::Over {
            n,
            axes: t.clone(),
            default: false,
        },
        None => {
            let axes = sweep::spec::region_around(s.info(), &x0.to_vec())
                .context("the region around x0")?;
            Design::Over {
                n,
                axes: sweep::spec::axes_text(&axes),
                default: true,
            }
        }
    })
}

/// The starts of a search: x0, then the further starts of [`design`], drawn by the code that
/// draws `sweep --samples` (`sweep::spec::points`).
pub(super) fn start_states<const N: usize, S: System<N>>(
    s: &S,
    a: &Args,
    x0: &controller::State<N>,
) -> Result<Vec<controller::State<N>>> {
    let (n, text) = match design(s, a, x0)? {
        Design::Perturbed { n, spread } => {
            return Ok(controller::tune::starts(x0, n, spread, a.seed))
        }
        Design::Over { n, axes, .. } => (n, axes),
    };
    let axes = sweep::spec::parse_axes(s.info(), &text, true).context("--starts-over")?;
    let mut out = vec![*x0];
    for vals in sweep::spec::points(&axes, sweep::spec::Design::LatinHypercube { n }, a.seed) {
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

/// How the starts were made, for `--json`: `{"text": ..., "over": AXES or null}`, `over`
/// the region of the Latin-hypercube points as `sweep --over` takes it (null for
/// `--perturbed`), so that a sweep of the same region can be run.
pub(super) fn starts_json<const N: usize, S: System<N>>(
    s: &S,
    a: &Args,
    x0: &controller::State<N>,
) -> serde_json::Value {
    let over = match design(s, a, x0) {
        Ok(Design::Over { axes, .. }) => Some(axes),
        _ => None,
    };
    serde_json::json!({"text": starts_text(s, a, x0), "over": over})
}

/// How the starts were made, for the reports.
pub(super) fn starts_text<const N: usize, S: System<N>>(
    s: &S,
    a: &Args,
    x0: &controller::State<N>,
) -> String {
    match design(s, a, x0) {
        Ok(Design::Perturbed { n, spread }) => format!("x0 and {n} perturbations of {spread}"),
        Ok(Design::Over {
            n,
            axes,
            default: true,
        }) => format!(
            "x0 and {n} Latin-hypercube points over the region around x0, \"{axes}\"; --perturbed: the earlier 8 perturbations"
        ),
        Ok(Design::Over { n, axes, .. }) => {
            format!("x0 and {n} Latin-hypercube points over \"{axes}\"")
        }
        Err(e) => format!("{e:#}"),
    }
}
