//! A run's set-up: the controller, initial state and configuration, from the description's
//! `[control]` defaults and the command line; and the run itself, with a progress bar.

use crate::options::{BrakeArg, CatchArg, ControllerArg, SimArgs, SwitchArg};
use anyhow::{bail, Context, Result};
use controller::*;
use dynamics_api::{System, Vector};
use indicatif::{ProgressBar, ProgressStyle};
use nalgebra::DMatrix;
use std::f64::consts::PI;

/// The paper's own linear law at the top, `u = -K (x - x_eq)`, where it prints one.
pub fn paper_linear_gain(name: &str) -> Option<Vec<f64>> {
    match name {
        // Sect. 6.3: tau_s = 1.4 phi - 20.23 (theta + 3pi/2) + 1.14 phidot - 1.98 thetadot.
        "rotary-pendulum" => Some(vec![-1.4, 20.23, -1.14, 1.98]),
        _ => None,
    }
}

/// Everything a run needs, from the defaults and the arguments.
pub struct Setup<const N: usize> {
    pub ls: LevelSet<N>,
    pub x0: State<N>,
    pub cfg: Config<N>,
    pub rule: SwitchRule<N>,
    pub catch_name: String,
    /// The LQR weights, when the linear law is an LQR.
    pub weights: Option<Weights>,
    pub upright: State<N>,
}

fn parse_gains<const N: usize>(text: &str, base: &mut [Vec<f64>; 3], ke: &mut f64) -> Result<()> {
    for item in text.split([' ', ';']).filter(|s| !s.is_empty()) {
        let (k, v) = item
            .split_once('=')
            .with_context(|| format!("--gains: `{item}` is not name=values"))?;
        let vals: Vec<f64> = v
            .split(',')
            .map(|x| {
                x.trim()
                    .parse::<f64>()
                    .with_context(|| format!("--gains {k}: `{x}` is not a number"))
            })
            .collect::<Result<_>>()?;
        match k.to_ascii_lowercase().as_str() {
            "kp" => base[0] = vals,
            "kd" => base[1] = vals,
            "kc" => base[2] = vals,
            "ke" => {
                if vals.len() != 1 {
                    bail!("--gains ke: expected one value, got {}", vals.len());
                }
                *ke = vals[0];
            }
            other => bail!("--gains: unknown gain `{other}` (use kp, kd, kc, ke)"),
        }
    }
    let _ = N;
    Ok(())
}

/// Builds the controller, initial state and configuration for a system.
pub fn setup<const N: usize, S: System<N>>(s: &S, a: &SimArgs) -> Result<Setup<N>> {
    let name = s.info().name;
    let d = s.defaults();
    let (e_des, up_q1, up_q2) = match &d {
        Some(d) => (d.energy_target, d.upright_q1, d.upright_q2),
        None => (
            s.potential(&Vector::zeros(), PI / 2.0),
            Vector::zeros(),
            PI / 2.0,
        ),
    };
    let mut g: [Vec<f64>; 3] = match &d {
        Some(d) => [
            d.kp.as_slice().to_vec(),
            d.kd.as_slice().to_vec(),
            d.kc.as_slice().to_vec(),
        ],
        None => [vec![], vec![], vec![]],
    };
    let mut ke = d.as_ref().map_or(f64::NAN, |d| d.ke);
    if let Some(t) = &a.gains {
        parse_gains::<N>(t, &mut g, &mut ke)?;
    } else if d.is_none() {
        bail!("{name} has no [control] table with the paper's gains: pass --gains and --x0");
    }
    let gains =
        Gains::<N>::new(&g[0], &g[1], &g[2], ke).with_context(|| format!("gains for {name}"))?;
    let ls = LevelSet::new(gains, e_des)?;
    let x0 = match (&a.x0, &d) {
        (Some(v), _) => State::from_slice(v).with_context(|| {
            format!(
                "--x0 for {name}: expected {} values (q1.., q2, q1dot.., q2dot), got {}",
                2 * N + 2,
                v.len()
            )
        })?,
        (None, Some(d)) => State::new(d.q1, d.q2, d.q1dot, d.q2dot),
        (None, None) => bail!("{name} has no default initial state: pass --x0"),
    };
    let swing = match a.controller {
        ControllerArg::LevelSet => SwingLaw::LevelSet(ls),
        ControllerArg::FantoniLozano => {
            let kdelta = a
                .kdelta
                .clone()
                .unwrap_or_else(|| ls.gains.kc.iter().copied().collect::<Vec<f64>>());
            SwingLaw::FantoniLozano(FantoniLozano::new(ls, &kdelta).context("--kdelta")?)
        }
    };
    let mut cfg = Config::new(swing, a.t_end.unwrap_or(20_000.0));
    cfg.hold = a.hold;
    cfg.brake = match a.brake {
        BrakeArg::Ideal => Brake::Ideal,
        BrakeArg::HighGain => Brake::HighGain {
            time_constant: 0.01,
            mu: a.mu,
        },
        BrakeArg::Friction => Brake::Friction {
            time_constant: 0.001,
            limit: a.brake_limit,
            mu: a.mu,
        },
    };
    cfg.rate = a.rate;
    cfg.torque_limit = a.torque_limit;
    let rule = match a.switch {
        SwitchArg::Paper => SwitchRule::paper(up_q2),
        SwitchArg::ScaleFree => {
            let tol = Tolerances {
                energy: a.switch_energy,
                angle: a.switch_angle,
                q1: a.switch_q1,
            };
            SwitchRule::for_system(s, up_q1, up_q2, e_des, &tol).context(
                "the scale-free switching rule (--switch-energy, --switch-angle, --switch-q1)",
            )?
        }
    };
    cfg.level = rule.v_level(&ls);
    let given = |w: &Weights| -> Result<LinearLaw<N>> {
        LinearLaw::lqr(s, up_q1, up_q2, &w.q_matrix(), &w.r_matrix())
            .context("LQR about the upright")
    };
    let lqr = || -> Result<(Weights, LinearLaw<N>)> {
        match (&a.lqr_q, &a.lqr_r) {
            (None, None) => {
                let r = if rule.energy.is_some() {
                    rule
                } else {
                    let tol = Tolerances {
                        energy: a.switch_energy,
                        angle: a.switch_angle,
                        q1: a.switch_q1,
                    };
                    SwitchRule::for_system(s, up_q1, up_q2, e_des, &tol)?
                };
                Ok(controller::switch::default_catch(s, &r, a.torque_limit)
                    .context("the default LQR weights (Bryson's rule)")?)
            }
            (q, r) => {
                let qd = q.clone().unwrap_or_else(|| vec![1.0; 2 * N + 2]);
                let rd = r.clone().unwrap_or_else(|| vec![2.0; N]);
                let w = Weights::new::<N>(&qd, &rd).context("--lqr-q / --lqr-r")?;
                let law = given(&w)?;
                Ok((w, law))
            }
        }
    };
    let (law, catch_name, weights) = match (a.catch, paper_linear_gain(name)) {
        (CatchArg::None, _) => (None, "none".to_string(), None),
        (CatchArg::Paper, Some(k)) => {
            let k = DMatrix::from_row_slice(N, 2 * N + 2, &k);
            (
                Some(LinearLaw::from_gain(s, up_q1, up_q2, k)?),
                "paper's linear law".to_string(),
                None,
            )
        }
        (CatchArg::Paper, None) => {
            let w = Weights::paper::<N>();
            (Some(given(&w)?), "LQR, Q = I, R = 2I".to_string(), Some(w))
        }
        (CatchArg::Lqr, _) => {
            let (w, law) = lqr()?;
            let how = if a.lqr_q.is_none() && a.lqr_r.is_none() {
                "Bryson's rule"
            } else {
                "given"
            };
            (Some(law), format!("LQR ({how} weights)"), Some(w))
        }
    };
    cfg.catch = law.map(|law| Catch { law, rule });
    let upright = State::new(up_q1, up_q2, Vector::zeros(), 0.0);
    Ok(Setup {
        ls,
        x0,
        cfg,
        rule,
        catch_name,
        weights,
        upright,
    })
}

/// Runs with a progress bar on stderr (hidden when stderr is not a terminal).
pub fn run_with_progress<const N: usize, S: System<N>>(
    s: &S,
    st: &Setup<N>,
    label: &str,
) -> Result<Run<N>> {
    let bar = ProgressBar::new(1000);
    bar.set_style(
        ProgressStyle::with_template("{spinner} {prefix} [{elapsed_precise}] {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_spinner()),
    );
    bar.set_prefix(label.to_string());
    let mut last = -1.0;
    let mut cb = |t: f64| {
        if t - last >= 0.5 {
            last = t;
            bar.set_message(format!("t = {t:.1} s simulated"));
            bar.tick();
        }
    };
    let r = simulate(s, &st.x0, &st.cfg, Some(&mut cb));
    bar.finish_and_clear();
    Ok(r?)
}
