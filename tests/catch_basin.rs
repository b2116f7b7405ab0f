//! The catch's basin (controller::roa), the basin switch, the lost and diverged ends of a
//! run, and the controller about an upright with `q1* != 0`.

use controller::basin::cost_matrix;
use controller::roa::{estimate, estimate_on, Options};
use controller::switch::{default_catch, BASIN_SAFETY};
use controller::{
    simulate, Catch, Config, End, Gains, LevelSet, LinearLaw, Mode, State, SwingLaw, SwitchRule,
    Tolerances,
};
use dynamics_api::{Defaults, Linearization, System, SystemInfo, Terms, Vector};
use systems::RotaryPendulum;

const LIMIT: f64 = 0.3;

struct Fixture {
    sys: RotaryPendulum,
    ls: LevelSet<1>,
    law: LinearLaw<1>,
    rule_box: SwitchRule<1>,
    weights: controller::Weights,
}

fn fixture() -> Fixture {
    let sys = RotaryPendulum::default();
    let d = sys.defaults().expect("defaults");
    let ls = LevelSet::new(Gains::from_defaults(&d).expect("gains"), d.energy_target)
        .expect("level set");
    let rule_box = SwitchRule::for_system(
        &sys,
        d.upright_q1,
        d.upright_q2,
        d.energy_target,
        &Tolerances::default(),
    )
    .expect("rule");
    let (weights, law) = default_catch(&sys, &rule_box, Some(LIMIT)).expect("LQR");
    Fixture {
        sys,
        ls,
        law,
        rule_box,
        weights,
    }
}

fn small() -> Options {
    Options {
        boundary: 96,
        interior: 48,
        bisections: 8,
        ..Default::default()
    }
}

/// A point at `e' S e = level` along a direction the estimate did not sample.
fn at_level(law: &LinearLaw<1>, s: &nalgebra::DMatrix<f64>, dir: [f64; 4], level: f64) -> State<1> {
    let d = nalgebra::DVector::from_column_slice(&dir);
    let c = (d.transpose() * s * &d)[(0, 0)];
    let e = d * (level / c).sqrt();
    let mut v = law.x_eq.to_vec();
    for i in 0..4 {
        v[i] += e[i];
    }
    State::from_slice(&v).expect("state")
}

#[test]
fn basin_holds_inside_and_the_switch_refuses_outside() {
    let f = fixture();
    let w = (f.weights.q.as_slice(), f.weights.r.as_slice());
    let s = cost_matrix(&f.sys, &f.law, Some(w)).expect("S");
    // For the LQR, S is the Riccati solution: (A - BK)'S + S(A - BK) = -(Q + K'RK).
    let est = estimate(&f.sys, &f.ls, &f.law, &s, Some(LIMIT), &small()).expect("basin");
    let rho = est.basin.rho;
    assert!(
        rho > 0.0 && est.rho_decrease <= rho * (1.0 + 1e-12),
        "{est:?}"
    );
    assert!(est.simulations > 0 && est.samples == 144);
    // Deterministic for a seed.
    let again = estimate(&f.sys, &f.ls, &f.law, &s, Some(LIMIT), &small()).expect("basin");
    assert_eq!(again.basin.rho, rho);

    // Starts inside, off the sampled directions, are caught and held under the limit.
    let mut cfg = Config::new(SwingLaw::LevelSet(f.ls), 8.0);
    cfg.torque_limit = Some(LIMIT);
    cfg.hold = 8.0;
    cfg.record = false;
    let rule = SwitchRule::basin(&f.rule_box, est.basin.clone(), BASIN_SAFETY);
    cfg.catch = Some(Catch {
        law: f.law.clone(),
        rule: rule.clone(),
    });
    for dir in [
        [0.3, -0.7, 0.2, 0.5],
        [-0.9, 0.1, 0.4, -0.2],
        [0.05, 0.6, -0.8, 0.1],
    ] {
        let x0 = at_level(&f.law, &s, dir, 0.45 * rho);
        assert!(
            rule.holds(f64::NAN, f64::NAN, &x0),
            "inside the switching level"
        );
        let run = simulate(&f.sys, &x0, &cfg, None).expect("run");
        assert_eq!(run.t_switch, Some(0.0));
        assert_eq!(run.end, End::Completed);
        assert!(run.caught(Some(&rule)), "caught from {x0}");
        assert!(est.basin.cost(&run.stats.last.x) < 1e-3 * rho);
    }

    // Well outside (ten times the level), the rule does not switch.
    let far = at_level(&f.law, &s, [0.3, -0.7, 0.2, 0.5], 10.0 * rho);
    assert!(!rule.holds(f64::NAN, f64::NAN, &far));
    let mut swing = cfg.clone();
    swing.t_end = 0.05;
    let run = simulate(&f.sys, &far, &swing, None).expect("run");
    assert_ne!(run.t_switch, Some(0.0));
    assert_ne!(run.stats.last.mode, Mode::Caught);
}

/// A travel limit on the arm and plants unlike the model only shrink the basin, and what
/// they give holds where they say: from its boundary along unsampled directions, the runs
/// keep the arm within the travel, and on the heavier and lighter plants are caught.
#[test]
fn travel_limits_and_other_plants_shrink_the_basin_to_what_holds_on_them() {
    let f = fixture();
    let w = (f.weights.q.as_slice(), f.weights.r.as_slice());
    let s = cost_matrix(&f.sys, &f.law, Some(w)).expect("S");
    let free = estimate(&f.sys, &f.ls, &f.law, &s, Some(LIMIT), &small()).expect("basin");
    // The free basin's arm half-width, and a travel limit at 60% of it.
    let half = free.basin.half_widths()[0];
    let mut opts = small();
    opts.travel[0] = (-0.6 * half, 0.6 * half);
    let limited = estimate(&f.sys, &f.ls, &f.law, &s, Some(LIMIT), &opts).expect("basin");
    assert!(
        limited.basin.rho < free.basin.rho,
        "{} vs {}",
        limited.basin.rho,
        free.basin.rho
    );
    let mut cfg = Config::new(SwingLaw::LevelSet(f.ls), 8.0);
    cfg.torque_limit = Some(LIMIT);
    cfg.hold = 8.0;
    cfg.record = false;
    cfg.catch = Some(Catch {
        law: f.law.clone(),
        rule: SwitchRule::always(f.law.x_eq.q1, f.law.x_eq.q2),
    });
    for dir in [
        [0.3, -0.7, 0.2, 0.5],
        [-0.9, 0.1, 0.4, -0.2],
        [0.6, 0.2, -0.5, 0.3],
    ] {
        let x0 = at_level(&f.law, &s, dir, limited.basin.rho);
        let run = simulate(&f.sys, &x0, &cfg, None).expect("run");
        assert!(
            run.stats.within_travel(&opts.travel),
            "{:?}",
            run.stats.q1_range
        );
    }
    // The plants at +-20% of every lumped parameter.
    let p = f.sys.parameters();
    let plants: Vec<RotaryPendulum> = [0.8, 1.2]
        .iter()
        .map(|k| {
            let q: Vec<f64> = p.iter().map(|v| v * k).collect();
            f.sys.with_parameters(&q).expect("plant")
        })
        .collect();
    let robust =
        estimate_on(&f.sys, &plants, &f.ls, &f.law, &s, Some(LIMIT), &small()).expect("basin");
    assert!(robust.basin.rho <= free.basin.rho);
    for (k, plant) in plants.iter().enumerate() {
        let x0 = at_level(
            &f.law,
            &s,
            [0.3, -0.7, 0.2, 0.5 - k as f64],
            0.5 * robust.basin.rho,
        );
        let run = controller::simulate_plant(plant, &f.sys, &x0, &cfg, None).expect("run");
        assert_eq!(run.end, End::Completed, "plant {k}");
        assert!(
            robust.basin.cost(&run.stats.last.x) < 0.05 * robust.basin.rho,
            "plant {k}"
        );
    }
}

/// The rollout check: from states outside the switching level (between 1 and 60 times
/// `rho`), the rule switches at once exactly when an independent run of the linear law from
/// that state, started caught, ends inside the switching level with the passive angle within
/// `pi/4`; every run it switches is then held to the end and never counted lost; and without
/// the check the same starts do not switch at all.
#[test]
fn the_rollout_check_switches_exactly_the_states_the_law_holds() {
    let f = fixture();
    let w = (f.weights.q.as_slice(), f.weights.r.as_slice());
    let s = cost_matrix(&f.sys, &f.law, Some(w)).expect("S");
    let est = estimate(&f.sys, &f.ls, &f.law, &s, Some(LIMIT), &small()).expect("basin");
    let rollout = controller::switch::Rollout::for_horizon(est.horizon);
    let plain = SwitchRule::basin(&f.rule_box, est.basin.clone(), BASIN_SAFETY);
    let rule = plain.clone().with_rollout(rollout);
    let mut cfg = Config::new(SwingLaw::LevelSet(f.ls), 10.0);
    cfg.torque_limit = Some(LIMIT);
    cfg.hold = 10.0;
    cfg.record = false;
    // The independent check: the law alone from x, for the rollout's horizon.
    let holds_alone = |x: &State<1>| {
        let mut c = cfg.clone();
        c.t_end = rollout.horizon;
        c.hold = rollout.horizon;
        c.lost_ratio = f64::MAX;
        c.catch = Some(Catch {
            law: f.law.clone(),
            rule: SwitchRule::always(f.law.x_eq.q1, f.law.x_eq.q2),
        });
        let r = simulate(&f.sys, x, &c, None).expect("law alone");
        let e = est.basin.ratio(&r.stats.last.x);
        r.stats.max_angle_caught <= std::f64::consts::FRAC_PI_4
            && e <= BASIN_SAFETY
            && r.end == End::Completed
    };
    let (mut switched, mut refused) = (0, 0);
    for (k, level) in [1.5, 3.0, 6.0, 12.0, 25.0, 60.0].iter().enumerate() {
        for (j, dir) in [
            [0.3, -0.7, 0.2, 0.5],
            [-0.9, 0.1, 0.4, -0.2],
            [0.05, 0.6, -0.8, 0.1],
            [0.0, 1.0, 0.0, -0.4],
        ]
        .iter()
        .enumerate()
        {
            let x0 = at_level(&f.law, &s, *dir, level * est.basin.rho);
            if !(controller::state::Q2_LOW < x0.q2 && x0.q2 < controller::state::Q2_HIGH) {
                continue;
            }
            let mut with = cfg.clone();
            with.catch = Some(Catch {
                law: f.law.clone(),
                rule: rule.clone(),
            });
            let run = simulate(&f.sys, &x0, &with, None).expect("run");
            let at_once = run.t_switch.is_some_and(|t| t < 1e-9);
            assert_eq!(
                at_once,
                holds_alone(&x0),
                "level {level}, direction {j}, {k}"
            );
            if at_once {
                switched += 1;
                assert_eq!(
                    run.end,
                    End::Completed,
                    "switched by the rollout, then lost"
                );
                assert!(run.stats.max_angle_caught <= std::f64::consts::FRAC_PI_4);
                assert!(est.basin.ratio(&run.stats.last.x) <= 1.0);
                assert!(run.rollouts >= 1);
                let mut without = cfg.clone();
                without.t_end = 0.01;
                without.catch = Some(Catch {
                    law: f.law.clone(),
                    rule: plain.clone(),
                });
                let r0 = simulate(&f.sys, &x0, &without, None).expect("run");
                assert_eq!(
                    r0.t_switch, None,
                    "the ellipsoid alone does not switch there"
                );
            } else {
                refused += 1;
            }
        }
    }
    // Both kinds occur, so the test tells the two apart.
    assert!(
        switched > 0 && refused > 0,
        "{switched} switched, {refused} refused"
    );
}

/// The passive angle 1.2 rad from the upright at rest, which 0.3 N m cannot hold, with a
/// catch that switches at once: the start, and a run of `t_end` seconds that holds as long.
fn forced_catch(f: &Fixture, t_end: f64) -> (State<1>, Config<1>, f64) {
    let w = (f.weights.q.as_slice(), f.weights.r.as_slice());
    let s = cost_matrix(&f.sys, &f.law, Some(w)).expect("S");
    let est = estimate(&f.sys, &f.ls, &f.law, &s, Some(LIMIT), &small()).expect("basin");
    let mut x0 = f.law.x_eq;
    x0.q2 += 1.2;
    let ratio = est.basin.ratio(&x0);
    let mut cfg = Config::new(SwingLaw::LevelSet(f.ls), t_end);
    cfg.torque_limit = Some(LIMIT);
    cfg.hold = t_end;
    cfg.record = false;
    let rule =
        SwitchRule::always(f.law.x_eq.q1, f.law.x_eq.q2).with_basin(est.basin, f64::INFINITY);
    cfg.catch = Some(Catch {
        law: f.law.clone(),
        rule,
    });
    (x0, cfg, ratio)
}

#[test]
fn a_catch_forced_outside_its_basin_is_lost_at_once() {
    let f = fixture();
    let (x0, cfg, ratio) = forced_catch(&f, 30.0);
    assert!(ratio > 2.0);
    let run = simulate(&f.sys, &x0, &cfg, None).expect("run");
    assert_eq!(run.end, End::Lost);
    assert!(run.stats.last.t < 5.0, "ended at {}", run.stats.last.t);
    assert!(!run.caught(cfg.catch.as_ref().map(|c| &c.rule)));
}

#[test]
fn a_caught_run_past_the_lost_angle_ends_lost() {
    let f = fixture();
    // The pendulum falls past 1.3 rad; the basin's own bound is set out of reach, so only the
    // angle can end the run.
    let (x0, mut cfg, _) = forced_catch(&f, 10.0);
    cfg.lost_ratio = 1e300;
    let free = simulate(&f.sys, &x0, &cfg, None).expect("run");
    assert_eq!(free.end, End::Completed);
    assert!(free.stats.max_angle_caught > 1.3);
    cfg.lost_angle = 1.3;
    let run = simulate(&f.sys, &x0, &cfg, None).expect("run");
    assert_eq!(run.end, End::Lost);
    assert!(run.stats.last.t < free.stats.last.t);
    let off = controller::state::wrap_angle(run.stats.last.x.q2 - f.law.x_eq.q2).abs();
    assert!(off > 1.3 && off < 1.5, "ended {off} rad from the upright");
    cfg.lost_angle = f64::NAN;
    assert!(simulate(&f.sys, &x0, &cfg, None).is_err());
}

#[test]
fn a_runaway_ends_diverged() {
    let f = fixture();
    // The LQR gain with its sign flipped, no torque limit: the upright is driven away and the
    // energy grows without bound.
    let bad =
        LinearLaw::from_gain(&f.sys, f.law.x_eq.q1, f.law.x_eq.q2, -f.law.k.clone()).expect("law");
    let mut x0 = f.law.x_eq;
    x0.q2 += 0.01;
    let e_swing = f.rule_box.energy.expect("window").e_swing;
    let mut cfg = Config::new(SwingLaw::LevelSet(f.ls), 60.0);
    cfg.hold = 60.0;
    cfg.record = false;
    cfg.lost_ratio = f64::MAX;
    cfg.energy_bound = Some(controller::sim::energy_bound(e_swing, 0.0));
    // A basin that never counts the run as lost (ratio cap f64::MAX), so only the energy
    // bound can end it.
    let w = (f.weights.q.as_slice(), f.weights.r.as_slice());
    let s = cost_matrix(&f.sys, &f.law, Some(w)).expect("S");
    let basin = controller::Basin::new(f.law.x_eq, &s, 1.0).expect("basin");
    cfg.catch = Some(Catch {
        law: bad,
        rule: SwitchRule::always(f.law.x_eq.q1, f.law.x_eq.q2).with_basin(basin, f64::INFINITY),
    });
    let run = simulate(&f.sys, &x0, &cfg, None).expect("run");
    assert_eq!(run.end, End::Diverged);
    let e = run.stats.last.energy;
    assert!((e - f.ls.e_des).abs() > 100.0 * e_swing, "E = {e}");
    assert!(run.stats.last.t < 60.0);
}

/// The rotary pendulum with its arm angle measured from `phi = c`: `phi' = phi + c`.
#[derive(Clone)]
struct Shifted(RotaryPendulum, f64);

impl System<1> for Shifted {
    fn info(&self) -> &'static SystemInfo {
        self.0.info()
    }
    fn terms(&self, q1: &Vector<1>, q2: f64, q1dot: &Vector<1>, q2dot: f64) -> Terms<1> {
        self.0.terms(&q1.add_scalar(-self.1), q2, q1dot, q2dot)
    }
    fn potential(&self, q1: &Vector<1>, q2: f64) -> f64 {
        self.0.potential(&q1.add_scalar(-self.1), q2)
    }
    fn defaults(&self) -> Option<Defaults<1>> {
        let mut d = self.0.defaults()?;
        d.upright_q1 = d.upright_q1.add_scalar(self.1);
        if let Some(x) = &mut d.initial_state {
            x.q1 = x.q1.add_scalar(self.1);
        }
        Some(d)
    }
    fn linearize(
        &self,
        q1: &Vector<1>,
        q2: f64,
        q1dot: &Vector<1>,
        q2dot: f64,
        u: &Vector<1>,
    ) -> Linearization<1> {
        self.0
            .linearize(&q1.add_scalar(-self.1), q2, q1dot, q2dot, u)
    }
}

fn run_about<S: System<1>>(sys: &S) -> (controller::Run<1>, LevelSet<1>) {
    let d = sys.defaults().expect("defaults");
    let ls = LevelSet::new(Gains::from_defaults(&d).expect("gains"), d.energy_target)
        .expect("ls")
        .about(d.upright_q1);
    let rule = SwitchRule::for_system(
        sys,
        d.upright_q1,
        d.upright_q2,
        d.energy_target,
        &Tolerances::default(),
    )
    .expect("rule");
    let (_, law) = default_catch(sys, &rule, Some(LIMIT)).expect("LQR");
    let mut cfg = Config::new(SwingLaw::LevelSet(ls), 40.0);
    cfg.torque_limit = Some(LIMIT);
    cfg.catch = Some(Catch {
        law,
        rule: rule.clone(),
    });
    let x0 = State::from(d.initial_state.expect("x0"));
    (simulate(sys, &x0, &cfg, None).expect("run"), ls)
}

#[test]
fn an_upright_with_q1_away_from_zero_gives_the_same_runs() {
    let base = RotaryPendulum::default();
    let c = 1.3;
    let (a, _) = run_about(&base);
    let (b, ls) = run_about(&Shifted(base.clone(), c));
    assert_eq!(ls.q1_up[0], c);
    assert!(a.stats.brakings > 0 && a.t_switch.is_some());
    assert_eq!(a.stats.brakings, b.stats.brakings);
    let (ta, tb) = (a.t_switch.expect("switch"), b.t_switch.expect("switch"));
    // The same runs to rounding: the shifted coordinate differs in its last bits, which 40 s
    // of a swing-up with brakings amplify to about 1e-5 s.
    assert!((ta - tb).abs() < 1e-4, "{ta} vs {tb}");
    let (xa, xb) = (a.stats.last.x, b.stats.last.x);
    assert!((xa.q1[0] + c - xb.q1[0]).abs() < 1e-4, "{xa} vs {xb}");
    assert!((xa.q2 - xb.q2).abs() < 1e-4 && (xa.q2dot - xb.q2dot).abs() < 1e-4);
    // And V itself: the same at corresponding states.
    let mut y = xa;
    y.q1[0] += c;
    let unshifted = ls.about(Vector::zeros());
    let va = unshifted.v(&xa.terms(&base), &xa);
    let vb = ls.v(&y.terms(&Shifted(base.clone(), c)), &y);
    assert!((va - vb).abs() < 1e-12, "{va} vs {vb}");
}

#[test]
fn the_estimate_stops_at_its_budget_of_simulated_time() {
    // controller::roa::MAX_SIMULATED bounds an estimate's simulated time (the command line's
    // default); a smaller budget here shows what it does without simulating that long.
    assert_eq!(Options::default().budget, controller::roa::MAX_SIMULATED);
    let f = fixture();
    let w = (f.weights.q.as_slice(), f.weights.r.as_slice());
    let s = cost_matrix(&f.sys, &f.law, Some(w)).expect("S");
    let full = estimate(&f.sys, &f.ls, &f.law, &s, Some(LIMIT), &small()).expect("basin");
    assert_eq!(full.limited_by, "simulation", "{full:?}");
    let per_level = full.samples as f64 * full.horizon;
    // Room for one level only: the angle cap, which fails here, so no basin, and the error
    // says what the budget is and what to change.
    let one = Options {
        budget: 1.5 * per_level,
        ..small()
    };
    let err = estimate(&f.sys, &f.ls, &f.law, &s, Some(LIMIT), &one).unwrap_err();
    let msg = err.to_string();
    assert!(
        msg.contains("budget") && msg.contains("MAX_SIMULATED") && msg.contains("--basin-samples"),
        "{msg}"
    );
    // With room for a few levels more than the decades need, the bisection stops early: a
    // verified level no larger than the full estimate's, within the budget's simulations.
    let cut = (2..12)
        .find_map(|k| {
            let opts = Options {
                budget: (k as f64 + 0.5) * per_level,
                ..small()
            };
            estimate(&f.sys, &f.ls, &f.law, &s, Some(LIMIT), &opts)
                .ok()
                .map(|e| (k, e))
        })
        .expect("a budget that fits the decades");
    let (k, est) = cut;
    assert_eq!(est.limited_by, "budget", "{est:?}");
    assert!(
        est.basin.rho <= full.basin.rho,
        "{} > {}",
        est.basin.rho,
        full.basin.rho
    );
    assert!(est.simulations <= k * full.samples, "{est:?}");
}
