//! `check-gains SYSTEM`: the conditions of Theorem 2 and the poles of the linear law.

use crate::options::SimArgs;
use crate::setup::{run_with_progress, setup};
use anyhow::{bail, Context, Result};
use controller::conditions;
use dynamics_api::{System, Visitor};
use serde_json::json;

/// Arguments of `check-gains`.
#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub sim: SimArgs,
    /// Grid points per axis for the checks over q, from 2 to the most whose grid has at most
    /// 200 000 points (m^(N+1)); default 41, or that most when it is smaller.
    #[arg(long, allow_negative_numbers = true)]
    pub grid: Option<usize>,
}

/// Points of the grid over `q` at most.
const GRID_POINTS: usize = 200_000;

/// The grid's points per axis: `grid` checked against its range, or the default.
fn grid_points<const N: usize>(grid: Option<usize>) -> Result<usize> {
    let most = conditions::points_for::<N>(1000, GRID_POINTS);
    match grid {
        None => Ok(41.min(most)),
        Some(m) if (2..=most).contains(&m) => Ok(m),
        Some(m) => bail!(
            "--grid {m}: out of range, must be in [2, {most}] for {} coordinates (the grid has \
             m^{} points, at most {GRID_POINTS})",
            N + 1,
            N + 1
        ),
    }
}

struct CheckV(SimArgs, Option<usize>);

impl Visitor for CheckV {
    type Output = Result<()>;
    fn visit<const N: usize, S: System<N> + Clone + Send + Sync + 'static>(
        self,
        s: &S,
    ) -> Result<()> {
        let grid = grid_points::<N>(self.1)?;
        // Theorem 2 is the paper's law's: `--gains` checks them under it, also for a system
        // whose description runs Spong's law (which `--gains` does not set).
        let mut a = self.0;
        if a.gains.is_some() && a.controller.is_none() {
            a.controller = Some(crate::options::ControllerArg::LevelSet);
        }
        let st = setup(s, &a)?;
        conditions::validate_x0(&st.x0).context("--x0 for check-gains")?;
        let (traj, failure) = match run_with_progress(s, &st, "trajectory") {
            Ok(run) => {
                let sum = run.summary(Some(&st.rule));
                (Some((sum.min_cond_i, sum.t_min_cond_i)), None)
            }
            Err(e) => (None, Some(e)),
        };
        let rep = conditions::check(s, &st.ls, &st.x0, grid, traj);
        let lip = controller::certify::Lipschitz::new(s, st.ls.e_des, 24);
        // tune's 5% margin first; when that is not certified, the bound with no margin.
        let cert = [0.05, 0.0]
            .iter()
            .map(|m| controller::certify::bound_condition_i(s, &lip, &st.ls.gains, *m, 8, 400_000))
            .find(|b| b.certified)
            .unwrap_or_else(|| {
                controller::certify::bound_condition_i(s, &lip, &st.ls.gains, 0.0, 8, 400_000)
            });
        // (i) where a run from x0 can go (`certify::Sublevel`): what the proof uses.
        let sub = controller::certify::Sublevel::new(&st.ls.gains, &st.ls.q1_up, rep.v0).map(|r| {
            let b = [0.05, 0.0]
                .iter()
                .map(|m| {
                    controller::certify::bound_condition_i_on(
                        s,
                        &lip,
                        &st.ls.gains,
                        *m,
                        8,
                        400_000,
                        Some(&r),
                    )
                })
                .find(|b| b.certified);
            let b = b.unwrap_or_else(|| {
                controller::certify::bound_condition_i_on(
                    s,
                    &lip,
                    &st.ls.gains,
                    0.0,
                    8,
                    400_000,
                    Some(&r),
                )
            });
            (r, b)
        });
        if a.json {
            crate::embed::emit_json(report_json(
                s,
                &st,
                &rep,
                &cert,
                sub.as_ref(),
                failure.as_ref(),
            ));
            return Ok(());
        }
        println!(
            "{} with Kp = {:?}, Kd = {:?}, Kc = {:?}, Ke = {}, Edes = {}",
            s.info().name,
            st.ls.gains.kp.as_slice(),
            st.ls.gains.kd.as_slice(),
            st.ls.gains.kc.as_slice(),
            st.ls.gains.ke,
            st.ls.e_des
        );
        println!("{rep}");
        if let Some(e) = failure {
            println!("  (i) along the trajectory: not checked, the simulation failed: {e:#}");
        }
        println!("{}", verdict_text(&rep, &cert, sub.as_ref()));
        if let Some(c) = &st.cfg.catch {
            let p = c.law.closed_loop_poles(s);
            let ps: Vec<String> = p.iter().map(|(r, i)| format!("{r:.3}{i:+.3}i")).collect();
            println!(
                "  linear law at the top ({}): closed-loop poles {}",
                st.catch_name,
                ps.join(", ")
            );
        }
        Ok(())
    }
}

/// The verdict on (i): the interval bound `tune` certifies with (`controller::certify`), for
/// all `q`; the grid and the Sect. 4.2 bound only support it.
fn verdict_i(cert: &controller::certify::Bound) -> &'static str {
    if cert.certified {
        "holds"
    } else if cert.rho_seen > cert.target {
        "FAILS"
    } else {
        "not certified"
    }
}

/// What the bound says, in a phrase.
fn bound_text(cert: &controller::certify::Bound) -> String {
    if cert.certified {
        format!(
            "certified for all q by the interval bound `tune` uses ({} cells): the largest eigenvalue ratio is at most {:.4}, a relative margin of at least {:.0}%",
            cert.cells,
            cert.rho_upper,
            100.0 * (1.0 - cert.target)
        )
    } else if cert.rho_seen > cert.target {
        format!(
            "violated at q = {:?} (largest eigenvalue ratio {:.4} > 1)",
            cert.at, cert.rho_seen
        )
    } else {
        format!(
            "the interval bound is inconclusive within {} cells (worst seen {:.4} <= 1, bound {:.4})",
            cert.cells, cert.rho_seen, cert.rho_upper
        )
    }
}

/// One verdict per condition, and what each rests on; `sub` is (i) on the sublevel set of
/// `x0`.
fn verdict_text(
    rep: &conditions::Report,
    cert: &controller::certify::Bound,
    sub: Option<&(controller::certify::Sublevel, controller::certify::Bound)>,
) -> String {
    let i = bound_text(cert);
    let yes = |b: bool| if b { "holds" } else { "FAILS" };
    let on = match sub {
        Some((r, b)) => format!(
            "\n  (i) where a run from x0 can go, V <= V(x0) = {:.6} (|q1 - q1*| <= {:?} rad, Edes - E <= {:.4}; what the proof uses, V not increasing along the law's runs): {}: {}",
            r.v0,
            r.half.iter().map(|h| (h * 1e4).round() / 1e4).collect::<Vec<_>>(),
            r.deficit,
            verdict_i(b),
            bound_text(b).replacen("for all q ", "there ", 1)
        ),
        None => String::new(),
    };
    format!(
        "verdict\n  (i) {}: {i}{on}\n  (ii) {}\n  (iii) {}",
        verdict_i(cert),
        yes(rep.ii.holds()),
        yes(rep.iii_holds())
    )
}

/// The report as one JSON object, with the margin of every condition: absolute (the
/// difference of the two sides) and relative (as `tune` states them).
fn report_json<const N: usize, S: System<N>>(
    s: &S,
    st: &crate::setup::Setup<N>,
    rep: &conditions::Report,
    cert: &controller::certify::Bound,
    sub: Option<&(controller::certify::Sublevel, controller::certify::Bound)>,
    failure: Option<&anyhow::Error>,
) -> serde_json::Value {
    let g = &st.ls.gains;
    let i = &rep.i;
    let kd_min = g.kd.min();
    let equilibria = |v: &[conditions::Equilibrium]| -> Vec<serde_json::Value> {
        v.iter()
            .map(|e| json!({"q1": e.q1, "q2": e.q2, "energy": e.energy, "v": e.v}))
            .collect()
    };
    let v_star = if rep.v_spurious_min.is_finite() {
        json!(rep.v_spurious_min)
    } else {
        serde_json::Value::Null
    };
    json!({
        "system": s.info().name,
        "gains": {"kp": g.kp.as_slice(), "kd": g.kd.as_slice(), "kc": g.kc.as_slice(), "ke": g.ke},
        "e_des": st.ls.e_des,
        "x0": st.x0.to_vec(),
        "grid": {"points_per_axis": i.points_per_axis, "points": i.points},
        "verdict": {"i": verdict_i(cert), "ii": rep.ii.holds(), "iii": rep.iii_holds()},
        "i": {
            "certified": {
                "holds": cert.certified,
                "relative_margin": cert.margin(),
                "rho_upper": cert.rho_upper,
                "rho_seen": cert.rho_seen,
                "at_q": cert.at,
                "cells": cert.cells,
            },
            "sublevel": sub.map(|(r, b)| json!({
                "v0": r.v0,
                "q1_half_width": r.half,
                "energy_deficit": r.deficit,
                "verdict": verdict_i(b),
                "holds": b.certified,
                "relative_margin": b.margin(),
                "rho_upper": b.rho_upper,
                "rho_seen": b.rho_seen,
                "at_q": b.at,
                "cells": b.cells,
            })),
            "pointwise": {
                "holds": i.pointwise_holds(),
                "min_eigenvalue": i.pointwise_min,
                "at_q": i.pointwise_at,
                "relative_margin": i.pointwise_min / kd_min,
            },
            "bound_4_2": {
                "holds": i.bound_holds(),
                "lhs": i.bound_lhs,
                "rhs": i.bound_rhs,
                "margin": i.bound_lhs - i.bound_rhs,
                "relative_margin": 1.0 - i.bound_rhs / i.bound_lhs,
            },
            "trajectory": rep.trajectory.map(|(m, t)| json!({"min_eigenvalue": m, "t": t})),
            "trajectory_error": failure.map(|e| format!("{e:#}")),
        },
        "ii": {
            "holds": rep.ii.holds(),
            "seeds": rep.ii.seeds,
            "q1_box": rep.ii.q1_box,
            "spurious": equilibria(&rep.ii.spurious),
            "on_level_set": equilibria(&rep.ii.on_level_set),
        },
        "iii": {
            "holds": rep.iii_holds(),
            "v0": rep.v0,
            "v_spurious_min": v_star,
            "margin": rep.v_spurious_min - rep.v0,
            "relative_margin": 1.0 - rep.v0 / rep.v_spurious_min,
        },
        "linear_law": st.cfg.catch.as_ref().map(|c| json!({
            "name": st.catch_name,
            "poles": c.law.closed_loop_poles(s).iter().map(|p| [p.0, p.1]).collect::<Vec<_>>(),
        })),
    })
}

/// `check-gains SYSTEM ...`.
pub fn run(a: Args) -> Result<()> {
    let name = a.sim.system.clone();
    super::visit(&name, CheckV(a.sim, a.grid))?
}

/// `check-gains` on a system already resolved (the embedding layer's).
pub fn run_on(system: &dynamics_api::AnySystem, a: Args) -> Result<()> {
    system.visit(CheckV(a.sim, a.grid))
}
