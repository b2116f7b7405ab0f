//! A run's set-up: the controller, initial state and configuration, from the description's
//! `[control]` defaults and the command line; and the run itself, with a progress bar.

use crate::options::{BrakeArg, CatchArg, ControllerArg, SimArgs, SwitchArg};
use anyhow::{bail, Context, Result};
use controller::*;
use dynamics_api::{System, Vector};
use indicatif::{ProgressBar, ProgressStyle};
use nalgebra::DMatrix;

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
    /// The catch's basin under the basin rule, and whether it came from the cache.
    pub basin: Option<(controller::roa::Estimate<N>, bool)>,
}

/// The `name=values` items of an option's text (separated by spaces or `;`, values by
/// commas): `(name lowercased, name as given, values)`, each name at most once.
fn name_values(option: &str, text: &str) -> Result<Vec<(String, String, Vec<f64>)>> {
    let mut out: Vec<(String, String, Vec<f64>)> = Vec::new();
    for item in text.split([' ', ';']).filter(|s| !s.is_empty()) {
        let (k, v) = item
            .split_once('=')
            .with_context(|| format!("{option}: `{item}` is not name=values"))?;
        let key = k.to_ascii_lowercase();
        if out.iter().any(|(seen, _, _)| *seen == key) {
            bail!("{option}: `{k}` is given twice");
        }
        let vals: Vec<f64> = v
            .split(',')
            .map(|x| {
                x.trim()
                    .parse::<f64>()
                    .with_context(|| format!("{option} {k}: `{x}` is not a number"))
            })
            .collect::<Result<_>>()?;
        out.push((key, k.to_string(), vals));
    }
    Ok(out)
}

fn parse_gains<const N: usize>(text: &str, base: &mut [Vec<f64>; 3], ke: &mut f64) -> Result<()> {
    for (key, k, vals) in name_values("--gains", text)? {
        // A value <= 0 or not finite gets the gain's own error (which names its index).
        for x in vals.iter().filter(|x| x.is_finite() && **x > 0.0) {
            crate::ranges::within(&format!("--gains {k} ="), *x, crate::ranges::GAIN)?;
        }
        match key.as_str() {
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

/// The gains of `--controller spong` from "kp=.. kd=.. ke=.. sat=..", each one value (for
/// every active joint) or one per active joint; missing ones default to the description's
/// (`base`), else to Drake's acrobot gains (kp 50, kd 5), ke to -250 / `bring` (Spong
/// 1996's sign, Drake's |ke| = 5 times its acrobot's 49 J swing-up over the energy this
/// system must gain from hanging), and the pump's bound `sat` to none.
fn parse_spong<const N: usize>(
    text: &str,
    base: Option<dynamics_api::SpongGains<N>>,
    bring: f64,
) -> Result<([Vec<f64>; 3], f64)> {
    let (mut out, mut sat) = match base {
        Some(b) => (
            [b.kp, b.kd, b.ke].map(|v| v.iter().copied().collect::<Vec<f64>>()),
            b.sat,
        ),
        None => ([vec![50.0; N], vec![5.0; N], vec![]], f64::INFINITY),
    };
    for (key, k, mut vals) in name_values("--spong-gains", text)? {
        // Zero or not finite gets the law's own error.
        for x in vals.iter().filter(|x| x.is_finite() && **x != 0.0) {
            let what = format!("--spong-gains |{k}| =");
            crate::ranges::within(&what, x.abs(), crate::ranges::GAIN)?;
        }
        if vals.len() == 1 {
            vals = vec![vals[0]; N];
        }
        if vals.len() != N {
            bail!(
                "--spong-gains {k}: expected 1 or {N} values (one per active joint), got {}",
                vals.len()
            );
        }
        match key.as_str() {
            "kp" => out[0] = vals,
            "kd" => out[1] = vals,
            "ke" => out[2] = vals,
            // Bitwise, so that NaN reaches the law's own error rather than "one value".
            "sat" if vals.iter().all(|v| v.to_bits() == vals[0].to_bits()) => sat = vals[0],
            "sat" => bail!("--spong-gains sat: one value (the pump's bound for every joint)"),
            other => bail!("--spong-gains: unknown gain `{other}` (use kp, kd, ke, sat)"),
        }
    }
    if out[2].is_empty() {
        if !(bring.is_finite() && bring > 0.0) {
            bail!(
                "--controller spong: the energy target is not above the hanging state's (by {bring}), so ke has no default; give it in --spong-gains"
            );
        }
        out[2] = vec![-250.0 / bring; N];
    }
    Ok((out, sat))
}

/// The hanging start used when neither the description nor `--x0` gives one: the upright's
/// active coordinates, the passive angle half a turn from the upright (inside the domain
/// (22)) plus 0.1 rad, at rest.
pub fn hanging_start<const N: usize>(up_q1: Vector<N>, up_q2: f64) -> State<N> {
    State::new(
        up_q1,
        controller::conventions::hanging_q2(up_q2) + 0.1,
        Vector::zeros(),
        0.0,
    )
}

/// The upright `(q1, q2)` from `--upright`, else the description's.
pub fn upright<const N: usize, S: System<N>>(s: &S, a: &SimArgs) -> Result<(Vector<N>, f64)> {
    let name = s.info().name;
    match (&a.upright, s.defaults()) {
        (Some(v), _) => {
            if v.len() != N + 1 || v.iter().any(|x| !x.is_finite()) {
                bail!(
                    "--upright for {name}: expected {} finite values (q1.., q2), got {v:?}",
                    N + 1
                );
            }
            Ok((Vector::from_row_slice(&v[..N]), v[N]))
        }
        (None, Some(d)) => Ok((d.upright_q1, d.upright_q2)),
        (None, None) => bail!(
            "{name} has no [control] table, so no upright: pass --upright q1..,q2 (or add `[control] upright = [...]` to its description)"
        ),
    }
}

/// The run's rig: `--rig` on top of the description's (its `[rig]` table, which puts the
/// plain runs on it, and its URDF's travel limits, which every rig of the system starts
/// from); `--rig off` runs without one.
pub fn rig<const N: usize, S: System<N>>(s: &S, a: &SimArgs) -> Result<Option<controller::Rig>> {
    let d = s.defaults();
    let table = d.and_then(|d| d.rig);
    let mut base = controller::Rig::default();
    if let Some(t) = d.and_then(|d| d.travel) {
        base = base.parse_onto(t, N, "the URDF's <limit>")?;
    }
    if let Some(t) = table {
        base = base.parse_onto(t, N, "the description's [rig]")?;
    }
    Ok(match a.rig.as_deref().map(str::trim) {
        Some("off" | "none") => None,
        Some(text) => Some(base.parse_onto(text, N, "--rig")?),
        None => table.map(|_| base),
    })
}

/// `E_des`: `--energy-target`, else the description's for its own upright, else `F(upright)`.
pub fn energy_target<const N: usize, S: System<N>>(
    s: &S,
    a: &SimArgs,
    up_q1: &Vector<N>,
    up_q2: f64,
) -> Result<f64> {
    Ok(match (a.energy_target, s.defaults()) {
        (Some(e), _) if !e.is_finite() => bail!("--energy-target {e}: must be finite"),
        (Some(e), _) => e,
        (None, Some(d)) if a.upright.is_none() => d.energy_target,
        (None, _) => s.potential(up_q1, up_q2),
    })
}

/// Builds the controller, initial state and configuration for a system.
pub fn setup<const N: usize, S: System<N> + Sync>(s: &S, a: &SimArgs) -> Result<Setup<N>> {
    let name = s.info().name;
    crate::ranges::check(a)?;
    let d = s.defaults();
    let (up_q1, up_q2) = upright(s, a)?;
    let e_des = energy_target(s, a, &up_q1, up_q2)?;
    // A description's upright is checked when it is generated; one from the command line here.
    if a.upright.is_some() {
        controller::check_upright(s, &up_q1, up_q2).with_context(|| {
            format!(
                "the upright of {name} (q1 = {:?}, q2 = {up_q2})",
                up_q1.as_slice()
            )
        })?;
    }
    let dg = d.and_then(|d| d.gains);
    let mut g: [Vec<f64>; 3] = match &dg {
        Some(g) => [
            g.kp.as_slice().to_vec(),
            g.kd.as_slice().to_vec(),
            g.kc.as_slice().to_vec(),
        ],
        None => [vec![], vec![], vec![]],
    };
    let mut ke = dg.map_or(f64::NAN, |g| g.ke);
    let law = a.controller.unwrap_or(match d.and_then(|d| d.swing_law) {
        Some(dynamics_api::SwingLawKind::Spong) => ControllerArg::Spong,
        _ => ControllerArg::LevelSet,
    });
    let spong = law == ControllerArg::Spong;
    // Issue 31, item 15: `--gains` with Spong's law was silently ignored.
    if spong && a.gains.is_some() {
        bail!(
            "--gains sets the paper's law's gains, which {name} runs under Spong's law ({}) does not use: give Spong's with --spong-gains, or pass --controller level-set to run the paper's law",
            if a.controller.is_some() { "--controller spong" } else { "its description's `swing_law`" }
        );
    }
    match &a.gains {
        Some(t) => parse_gains::<N>(t, &mut g, &mut ke)?,
        // Spong's law does not use them: V is then reported with unit gains.
        None if dg.is_none() && spong => {
            g = [vec![1.0; N], vec![1.0; N], vec![1.0; N]];
            ke = 1.0;
        }
        None if dg.is_none() => bail!(
            "{name}'s description gives no gains: pass --gains \"kp=.. kd=.. kc=.. ke=..\", or find some with `underactuated tune {name}`"
        ),
        None => {}
    }
    if dg.is_none() && (g.iter().any(|v| v.is_empty()) || ke.is_nan()) {
        bail!("{name}'s description gives no gains, so --gains must give all of kp, kd, kc and ke");
    }
    let gains =
        Gains::<N>::new(&g[0], &g[1], &g[2], ke).with_context(|| format!("gains for {name}"))?;
    let ls = LevelSet::new(gains, e_des)?.about(up_q1);
    let x0 = match (&a.x0, d.and_then(|d| d.initial_state)) {
        _ if a.from_rest => {
            let mut x = hanging_start(up_q1, up_q2);
            x.q2 -= 0.1;
            x
        }
        (Some(v), _) => State::from_slice(v).with_context(|| {
            format!(
                "--x0 for {name}: expected {} values (q1.., q2, q1dot.., q2dot), got {}",
                2 * N + 2,
                v.len()
            )
        })?,
        (None, Some(x)) => State::from(x),
        (None, None) => hanging_start(up_q1, up_q2),
    };
    let swing = match law {
        ControllerArg::LevelSet => SwingLaw::LevelSet(ls),
        ControllerArg::FantoniLozano => {
            let kdelta = a
                .kdelta
                .clone()
                .unwrap_or_else(|| ls.gains.kc.iter().copied().collect::<Vec<f64>>());
            SwingLaw::FantoniLozano(FantoniLozano::new(ls, &kdelta).context("--kdelta")?)
        }
        ControllerArg::Spong => {
            let hanging = hanging_start(up_q1, up_q2);
            let bring = e_des - hanging.terms(s).energy;
            let base = d.and_then(|d| d.spong);
            let text = a.spong_gains.as_deref().unwrap_or("");
            let ([kp, kd, ke], sat) = parse_spong::<N>(text, base, bring)?;
            SwingLaw::Spong(Spong::new(ls, &kp, &kd, &ke, sat).context("--spong-gains")?)
        }
    };
    let mut cfg = Config::new(swing, a.t_end.unwrap_or(20_000.0));
    cfg.hold = a.hold;
    let time = |default: f64| -> Result<f64> {
        match a.brake_time {
            Some(tc) => {
                crate::ranges::within("--brake-time", tc, crate::ranges::BRAKE_TIME)?;
                Ok(tc)
            }
            None => Ok(default),
        }
    };
    cfg.brake = match a.brake {
        BrakeArg::Ideal => {
            if a.brake_time.is_some() {
                bail!("--brake-time needs --brake high-gain or friction");
            }
            Brake::Ideal
        }
        BrakeArg::HighGain => Brake::HighGain {
            time_constant: time(0.001)?,
            mu: a.mu,
        },
        BrakeArg::Friction => Brake::Friction {
            time_constant: time(0.001)?,
            limit: a.brake_limit,
            mu: a.mu,
        },
    };
    crate::ranges::within("--brake-dwell", a.brake_dwell, crate::ranges::BRAKE_DELAY)?;
    cfg.brake_dwell = a.brake_dwell;
    cfg.rate = a.rate;
    if let Some(rig) = rig(s, a)? {
        if let Some(r) = a.rate.filter(|r| *r != rig.rate) {
            bail!(
                "--rate {r} and --rig rate={}: give the rate once, in --rig",
                rig.rate
            );
        }
        cfg.rate = Some(rig.rate);
        cfg.rig = Some(rig);
    }
    cfg.dissipation = !a.no_dissipation;
    cfg.compensate_damping = a.compensate_damping;
    if let Some(speed) = a.damped_law {
        if spong {
            bail!("--damped-law is for the paper's law: Spong's law (--controller spong) already linearizes the model with its damping and friction");
        }
        crate::ranges::within("--damped-law", speed, crate::ranges::DAMPED_SPEED)?;
        cfg.damped_law = Some(controller::damped::DampedLaw { speed });
    }
    cfg.solver.max_steps = a.max_steps;
    cfg.torque_limit = a.torque_limit.or(d.and_then(|d| d.torque_limit));
    let tol = Tolerances {
        energy: a
            .tolerances
            .switch_energy
            .or(d.and_then(|d| d.switch_energy))
            .unwrap_or(0.02),
        angle: a
            .tolerances
            .switch_angle
            .or(d.and_then(|d| d.switch_angle))
            .unwrap_or(0.05),
        q1: a
            .tolerances
            .switch_q1
            .or(d.and_then(|d| d.switch_q1))
            .unwrap_or(0.05),
    };
    let lqr_q = a
        .lqr_q
        .clone()
        .or(d.and_then(|d| d.lqr_q.map(|w| w.to_vec())));
    let lqr_r = a
        .lqr_r
        .clone()
        .or(d.and_then(|d| d.lqr_r.map(|w| w.to_vec())));
    let rule = match a.switch {
        SwitchArg::Paper => SwitchRule::paper(up_q2),
        SwitchArg::Box | SwitchArg::Basin => SwitchRule::for_system(s, up_q1, up_q2, e_des, &tol)
            .context(
            "the scale-free switching rule (--switch-energy, --switch-angle, --switch-q1)",
        )?,
    };
    cfg.level = rule.v_level(&ls);
    let given = |w: &Weights| -> Result<LinearLaw<N>> {
        LinearLaw::lqr(s, up_q1, up_q2, &w.q_matrix(), &w.r_matrix())
            .context("LQR about the upright")
    };
    let lqr = || -> Result<(Weights, LinearLaw<N>)> {
        match (&lqr_q, &lqr_r) {
            (None, None) => {
                let r = if rule.energy.is_some() {
                    rule.clone()
                } else {
                    SwitchRule::for_system(s, up_q1, up_q2, e_des, &tol)?
                };
                Ok(controller::switch::default_catch(s, &r, cfg.torque_limit)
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
            let how = if lqr_q.is_none() && lqr_r.is_none() {
                "Bryson's rule"
            } else {
                "given"
            };
            (Some(law), format!("LQR ({how} weights)"), Some(w))
        }
    };
    let e_swing = match rule.energy {
        Some(w) => w.e_swing,
        None => controller::switch::energy_swing(s, e_des),
    };
    let e0 = x0.terms(s).energy;
    if e0.is_finite() {
        cfg.energy_bound = Some(controller::sim::energy_bound(e_swing, e0 - e_des));
    }
    let mut rule = rule;
    let mut basin = None;
    if let (SwitchArg::Basin, Some(law)) = (a.switch, &law) {
        let w = weights.as_ref().map(|w| (w.q.as_slice(), w.r.as_slice()));
        let cost = controller::basin::cost_matrix(s, law, w)
            .context("the catch's cost-to-go (--switch basin; --switch box does without)")?;
        let mut opts = controller::roa::Options {
            boundary: a.basin_samples,
            interior: a.basin_samples / 2,
            dissipation: cfg.dissipation,
            ..Default::default()
        };
        if let Some(r) = &cfg.rig {
            opts.travel = r.travel;
        }
        let plants = match &a.robust {
            Some(text) => crate::robust::corners(s, &crate::robust::parse(s, text)?)?,
            None => Vec::new(),
        };
        let (est, hit) = crate::cache::basin(s, &plants, &ls, law, &cost, cfg.torque_limit, &opts)
            .context("the catch's basin (--switch basin; --switch box does without)")?;
        rule = SwitchRule::basin(&rule, est.basin.clone(), controller::switch::BASIN_SAFETY);
        if !a.no_rollout {
            rule = rule.with_rollout(controller::switch::Rollout::for_horizon(est.horizon));
        }
        basin = Some((est, hit));
    }
    cfg.catch = law.map(|law| Catch {
        law,
        rule: rule.clone(),
    });
    let upright = State::new(up_q1, up_q2, Vector::zeros(), 0.0);
    Ok(Setup {
        ls,
        x0,
        cfg,
        rule,
        catch_name,
        weights,
        upright,
        basin,
    })
}

/// Runs with a progress bar on stderr (hidden when stderr is not a terminal).
pub fn run_with_progress<const N: usize, S: System<N>>(
    s: &S,
    st: &Setup<N>,
    label: &str,
) -> Result<Run<N>> {
    run_on_with_progress(s, s, st, label)
}

/// [`run_with_progress`] with the controller's model `s` on the plant `plant` (its parameters
/// unlike the model's: `simulate --mismatch`).
pub fn run_on_with_progress<const N: usize, S: System<N>>(
    plant: &S,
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
    let r = simulate_plant(plant, s, &st.x0, &st.cfg, Some(&mut cb));
    bar.finish_and_clear();
    Ok(r?)
}
