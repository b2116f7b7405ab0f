//! Unit tests of the simulator on hand-written systems.
use super::*;
use crate::levelset::Gains;
use dynamics_api::{Defaults, Linearization, Matrix, SystemInfo};

/// Constant `M = [[1, c], [c, 1]]`, no forces.
struct Coupled(f64);

static INFO: SystemInfo = SystemInfo {
    name: "coupled",
    type_name: "Coupled",
    doc: "",
    source: "",
    active: &["a"],
    passive: "p",
    params: &[],
};

impl System<1> for Coupled {
    fn info(&self) -> &'static SystemInfo {
        &INFO
    }
    fn terms(&self, _q1: &Vector<1>, _q2: f64, q1dot: &Vector<1>, q2dot: f64) -> Terms<1> {
        let c = self.0;
        let schur = 1.0 - c * c;
        let e = 0.5 * (q1dot[0] * q1dot[0] + 2.0 * c * q1dot[0] * q2dot + q2dot * q2dot);
        Terms {
            m11: Matrix::<1>::new(1.0),
            m12: Vector::<1>::new(c),
            m22: 1.0,
            h1: Vector::<1>::zeros(),
            h2: 0.0,
            b: Matrix::<1>::new(1.0 / schur),
            a: Vector::<1>::zeros(),
            potential: 0.0,
            energy: e,
        }
    }
    fn potential(&self, _q1: &Vector<1>, _q2: f64) -> f64 {
        0.0
    }
    fn defaults(&self) -> Option<Defaults<1>> {
        None
    }
    fn linearize(
        &self,
        _: &Vector<1>,
        _: f64,
        _: &Vector<1>,
        _: f64,
        _: &Vector<1>,
    ) -> Linearization<1> {
        Linearization::nan()
    }
}

fn sim(sys: &Coupled, cfg: &Config<1>) -> Vec<Event<1>> {
    let ls = *cfg.swing.level_set();
    let mut s = Sim {
        plant: sys,
        model: sys,
        mismatch: false,
        cfg,
        consts: Constants {
            kp: ls.gains.kp,
            kd: ls.gains.kd,
            kc: ls.gains.kc,
            ke: ls.gains.ke,
            e_des: ls.e_des,
            q1_up: ls.q1_up,
            mu: None,
            unsaturated: true,
            rule: None,
        },
        mode: Mode::Swing,
        ctl: None,
        queue: std::collections::VecDeque::new(),
        held: None,
        lag_from: None,
        pending_brake: None,
        release_after: None,
        rollouts: crate::realtime::Rollouts::new(0.0, cfg.lost_ratio),
        instant: 0,
        run: Run::start(State::zeros()),
        jumps: VecDeque::new(),
        aux: Cell::new(None),
        last_pt: None,
    };
    let x = State::new(Vector::<1>::new(0.0), Q2_HIGH, Vector::<1>::new(1.0), 0.3);
    let after = s
        .apply(2.0, x, &[EventFn::ResetDown, EventFn::Brake], None)
        .unwrap();
    let mut ev = s.run.events.clone();
    ev.push(Event {
        t: f64::NAN,
        kind: EventKind::Switch,
        before: after,
        after,
        e_before: 0.0,
        e_after: 0.0,
        v_before: 0.0,
        v_after: 0.0,
    });
    ev
}

#[test]
fn braking_and_reset_at_the_same_instant() {
    let ls = LevelSet::new(Gains::new(&[1.0], &[1.0], &[1.0], 1.0).unwrap(), 1.0).unwrap();
    let cfg = Config::new(SwingLaw::LevelSet(ls), 1.0);
    // c = 0.5: after braking q2dot = 0.3 + 0.5 = 0.8 > 0, so the reset follows.
    let ev = sim(&Coupled(0.5), &cfg);
    let kinds: Vec<EventKind> = ev.iter().map(|e| e.kind).collect();
    assert_eq!(
        kinds,
        [EventKind::Braking, EventKind::ResetDown, EventKind::Switch]
    );
    let end = ev[2].after;
    assert_eq!(end.q1dot[0], 0.0);
    assert!((end.q2dot - 0.8).abs() < 1e-15);
    assert!((end.q2 - (Q2_HIGH - 2.0 * PI)).abs() < 1e-15);
    assert!(ev[0].e_after < ev[0].e_before);
    // c = -0.5: braking turns q2dot to 0.3 - 0.5 < 0 (inward), so no reset.
    let ev = sim(&Coupled(-0.5), &cfg);
    let kinds: Vec<EventKind> = ev.iter().map(|e| e.kind).collect();
    assert_eq!(kinds, [EventKind::Braking, EventKind::Switch]);
    assert!((ev[1].after.q2 - Q2_HIGH).abs() < 1e-15 && ev[1].after.q2dot < 0.0);
}
