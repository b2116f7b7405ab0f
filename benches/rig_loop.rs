//! A rig's loop without a rig, shared by `tests/rig.rs` and `benches/realtime.rs`: every
//! linked system's controller (its description's gains, an LQR on Bryson's rule, a basin of
//! that LQR's cost at `rho = 1`) on a 2048-count, 1 kHz rig with one sample of delay, closed
//! around the plant by a fixed-step RK4 between samples (the brake's jump applied when asked).

use controller::realtime::Model;
use controller::*;
use dynamics_api::{System, Vector};

/// One system's controller configuration for the loop, from its description (`None` when
/// it has no `[control]` table or no upright to catch).
pub fn config<const N: usize, S: System<N>>(s: &S) -> Option<Config<N>> {
    let d = s.defaults()?;
    let gains =
        Gains::from_defaults(&d).unwrap_or(Gains::new(&[1.0; N], &[1.0; N], &[1.0; N], 1.0).ok()?);
    let ls = LevelSet::new(gains, d.energy_target)
        .ok()?
        .about(d.upright_q1);
    let mut cfg = Config::new(SwingLaw::LevelSet(ls), 1e9);
    cfg.torque_limit = d.torque_limit;
    let tol = switch::Tolerances::default();
    let rule = SwitchRule::for_system(s, d.upright_q1, d.upright_q2, d.energy_target, &tol).ok()?;
    let (w, law) = switch::default_catch(s, &rule, cfg.torque_limit).ok()?;
    let cost = basin::cost_matrix(s, &law, Some((w.q.as_slice(), w.r.as_slice()))).ok()?;
    let b = Basin::new(law.x_eq, &cost, 1.0).ok()?;
    let rule = SwitchRule::basin(&rule, b, switch::BASIN_SAFETY);
    cfg.catch = Some(Catch { law, rule });
    let e_swing = switch::energy_swing(s, d.energy_target);
    cfg.energy_bound = Some(sim::energy_bound(e_swing, e_swing));
    let rig = Rig::parse("rate=1000 encoder=2048 delay=1", N).ok()?;
    cfg.rate = Some(rig.rate);
    cfg.rig = Some(rig);
    Some(cfg)
}

/// Hanging at rest below the configuration's upright.
pub fn hanging<const N: usize>(cfg: &Config<N>) -> State<N> {
    let c = cfg.catch.as_ref().expect("a catch");
    let down = controller::conventions::hanging_q2(c.rule.upright_q2);
    State::new(c.rule.upright_q1, down, Vector::zeros(), 0.0)
}

fn rk4<const N: usize, S: System<N>>(s: &S, x: &State<N>, u: &Vector<N>, h: f64) -> State<N> {
    let f = |x: &State<N>| {
        let t = x.terms(s);
        let (q1dd, q2dd) = t.accelerations(u);
        State::new(x.q1dot, x.q2dot, q1dd, q2dd)
    };
    let k1 = f(x);
    let k2 = f(&x.add_scaled(0.5 * h, &k1));
    let k3 = f(&x.add_scaled(0.5 * h, &k2));
    let k4 = f(&x.add_scaled(h, &k3));
    x.add_scaled(
        h / 6.0,
        &k1.add_scaled(2.0, &k2)
            .add_scaled(2.0, &k3)
            .add_scaled(1.0, &k4),
    )
}

fn quantize(q: f64) -> f64 {
    let step = 2.0 * std::f64::consts::PI / 2048.0;
    (q / step).round() * step
}

/// Runs `samples` updates from hanging at rest, calling `each(t, controller, reading)` to
/// make each update (so the caller can time or count it) and returning how many updates
/// ended in each mode (by [`ControlMode::code`]).
pub fn run<const N: usize, S: System<N>>(
    s: &S,
    cfg: &Config<N>,
    samples: usize,
    mut each: impl FnMut(f64, &mut Controller<'_, N, S>, &Reading<N>) -> Command<N>,
) -> [usize; 5] {
    let mut c = Controller::new(Model::Borrowed(s), cfg, cfg.rig).expect("a controller");
    let mut x = hanging(cfg);
    let read = |x: &State<N>| Reading {
        q1: x.q1.map(quantize),
        q2: quantize(x.q2),
        qdot: None,
    };
    c.reset(0.0, &read(&x));
    let mut modes = [0usize; 5];
    let mut held = Vector::<N>::zeros();
    let dt = 1e-3;
    for k in 0..samples {
        let r = read(&x);
        let cmd = each(k as f64 * dt, &mut c, &r);
        modes[cmd.mode.code() as usize] += 1;
        if cmd.mode == ControlMode::Fault {
            c.reset((k + 1) as f64 * dt, &read(&x));
        }
        if cmd.impulse {
            x = levelset::brake_jump(&x.terms(s), &x);
        }
        let u = held;
        held = cmd.u;
        for _ in 0..4 {
            x = rk4(s, &x, &u, dt / 4.0);
        }
        if !x.is_finite()
            || x.q2 > std::f64::consts::FRAC_PI_2
            || x.q2 < -1.5 * std::f64::consts::PI
        {
            x.q2 = controller::wrap_angle(x.q2 + std::f64::consts::FRAC_PI_2)
                - std::f64::consts::FRAC_PI_2;
            if !x.is_finite() {
                x = hanging(cfg);
            }
        }
    }
    modes
}
