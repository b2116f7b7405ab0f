//! The certified bound of condition (i) and the tuner's constraints, on the hand-written
//! fixtures (independent of the generator).

mod common;

use controller::certify::{bound_condition_i, bound_condition_i_on, rho_at, Lipschitz, Sublevel};
use controller::conditions;
use controller::state::{Q2_HIGH, Q2_LOW};
use controller::*;
use dynamics_api::{System, Vector};
use std::f64::consts::PI;

/// The largest `lambda_max(P)` over a dense grid that the bisection never sees as such.
fn dense_max<const N: usize, S: System<N>>(s: &S, g: &Gains<N>, e_des: f64, m: usize) -> f64 {
    let dims = N + 1;
    let mut best = f64::NEG_INFINITY;
    for idx in 0..m.pow(dims as u32) {
        let mut r = idx;
        let mut q = vec![0.0; dims];
        for (k, v) in q.iter_mut().enumerate() {
            let (lo, hi) = if k < N { (-PI, PI) } else { (Q2_LOW, Q2_HIGH) };
            // An offset so the points are not the bisection's centres.
            *v = lo + (hi - lo) * (((r % m) as f64 + 0.2718) / m as f64);
            r /= m;
        }
        best = best.max(rho_at(s, g, e_des, &q));
    }
    best
}

#[test]
fn certified_bound_is_above_every_point_and_tighter_than_sect_4_2() {
    let s = common::tiptoebot();
    let ls = common::level_set(&s);
    let lip = Lipschitz::new(&s, ls.e_des, 24);
    let b = bound_condition_i(&s, &lip, &ls.gains, 0.05, 8, 400_000);
    assert!(b.certified, "{b:?}");
    let dense = dense_max(&s, &ls.gains, ls.e_des, 41);
    assert!(
        dense <= b.rho_upper,
        "dense {dense} > bound {}",
        b.rho_upper
    );
    assert!(b.rho_seen <= dense * (1.0 + 1e-2) + 1e-9);
    // The Sect. 4.2 bound says rho <= (Edes - min F) max lambda(B^-1) Ke / min Kd.
    let rep = conditions::condition_i(&s, &ls, 41);
    let sect42 = rep.bound_rhs / rep.bound_lhs;
    assert!(
        b.rho_upper <= 0.95 && dense < sect42,
        "{} vs {sect42}",
        b.rho_upper
    );
}

#[test]
fn bisection_finds_a_violation_and_certifies_the_rotary_pendulum_where_sect_4_2_fails() {
    let s = common::rotary();
    let ls = common::level_set(&s);
    let lip = Lipschitz::new(&s, ls.e_des, 24);
    // The paper's (48): the Sect. 4.2 bound fails, condition (i) holds with about 6% to spare.
    let rep = conditions::condition_i(&s, &ls, 61);
    assert!(!rep.bound_holds());
    let ok = bound_condition_i(&s, &lip, &ls.gains, 0.05, 8, 400_000);
    assert!(ok.certified, "{ok:?}");
    assert!(dense_max(&s, &ls.gains, ls.e_des, 201) <= ok.rho_upper);
    // Kd halved: rho doubles past 1, so (i) fails and the bisection says where.
    let mut g = ls.gains;
    g.kd *= 0.5;
    let bad = bound_condition_i(&s, &lip, &g, 0.05, 8, 400_000);
    assert!(!bad.certified && bad.rho_seen > 0.95, "{bad:?}");
    let q1 = Vector::<1>::new(bad.at[0]);
    let t = s.terms(&q1, bad.at[1], &Vector::zeros(), 0.0);
    let lam =
        controller::levelset::condition_i_eig(&g, t.potential - ls.e_des, &levelset::b_inverse(&t));
    assert!(lam < 0.05 * g.kd.min(), "{lam}");
}

/// `lambda_max(P)` at `q` with the deficit a state of the sublevel set can have there.
fn rho_in_set<const N: usize, S: System<N>>(
    s: &S,
    g: &Gains<N>,
    e_des: f64,
    set: &Sublevel,
    q: &[f64],
) -> Option<f64> {
    let cap = set.deficit_at(q)?;
    let q1 = Vector::<N>::from_fn(|i, _| q[i]);
    let t = s.terms(&q1, q[N], &Vector::zeros(), 0.0);
    let deficit = (e_des - t.potential).min(cap);
    let m = levelset::b_inverse(&t);
    let d = g.kd.map(|v| 1.0 / v.sqrt());
    let p = dynamics_api::Matrix::<N>::from_fn(|i, j| g.ke * deficit * d[i] * m[(i, j)] * d[j]);
    let p = (p + p.transpose()) * 0.5;
    controller::linalg::sym_eigenvalues(&p).last().copied()
}

#[test]
fn condition_i_where_a_run_can_go_is_certified_where_the_literal_one_fails_and_holds_at_every_state_there(
) {
    // The rotary pendulum with Kd halved fails (i) for all q (the test above). From a start
    // near the level set, V(x0) is small: the runs stay where |q1| and Edes - E are small,
    // and (i) holds there.
    let s = common::rotary();
    let ls = common::level_set(&s);
    let lip = Lipschitz::new(&s, ls.e_des, 24);
    let mut g = ls.gains;
    g.kd *= 0.5;
    let everywhere = bound_condition_i(&s, &lip, &g, 0.05, 8, 400_000);
    assert!(!everywhere.certified);
    let ls_half = LevelSet::new(g, ls.e_des).unwrap();
    let x0 = State::<1>::new(Vector::<1>::new(0.05), 1.2, Vector::<1>::new(0.0), 0.3);
    let v0 = ls_half.v(&x0.terms(&s), &x0);
    let set = Sublevel::new(&g, &ls.q1_up, v0).unwrap();
    assert!(set.half[0] < PI && set.deficit < ls.e_des - common_min_potential(&s));
    let there = bound_condition_i_on(&s, &lip, &g, 0.05, 8, 400_000, Some(&set));
    assert!(there.certified, "{there:?}");
    // Every state of the set on a dense offset grid is below the certified bound.
    let m = 61;
    let mut seen = 0;
    for a in 0..m {
        for b in 0..m {
            let q1 = set.centre[0] - set.half[0] + 2.0 * set.half[0] * (a as f64 + 0.37) / m as f64;
            let q2 = Q2_LOW + (Q2_HIGH - Q2_LOW) * (b as f64 + 0.61) / m as f64;
            if let Some(r) = rho_in_set(&s, &g, ls.e_des, &set, &[q1, q2]) {
                seen += 1;
                assert!(
                    r <= there.rho_upper,
                    "{r} > {} at {q1}, {q2}",
                    there.rho_upper
                );
            }
        }
    }
    assert!(seen > m * m / 2, "{seen}");
    // A set as large as the box finds the literal condition's violation.
    let all = Sublevel::new(&g, &ls.q1_up, 1e3).unwrap();
    let wide = bound_condition_i_on(&s, &lip, &g, 0.05, 8, 400_000, Some(&all));
    assert!(!wide.certified && wide.rho_seen > 0.95, "{wide:?}");
}

fn common_min_potential<S: System<1>>(s: &S) -> f64 {
    (0..400)
        .map(|k| {
            let q2 = Q2_LOW + (Q2_HIGH - Q2_LOW) * k as f64 / 399.0;
            s.potential(&Vector::<1>::new(0.0), q2)
        })
        .fold(f64::INFINITY, f64::min)
}

#[test]
fn a_run_of_the_law_stays_in_the_sublevel_set_of_its_start() {
    // The premise of `Sublevel`: V does not increase along a run of the paper's law (with
    // braking), so every state has |q1 - q1*| and Edes - E within the set's bounds.
    let s = common::rotary();
    let ls = common::level_set(&s);
    let x0 = common::x0(&s);
    let v0 = ls.v(&x0.terms(&s), &x0);
    let set = Sublevel::new(&ls.gains, &ls.q1_up, v0).unwrap();
    let mut cfg = sim::Config::new(SwingLaw::LevelSet(ls), 30.0);
    cfg.record = true;
    let run = sim::simulate(&s, &x0, &cfg, None).unwrap();
    assert!(run.samples.len() > 100);
    for smp in &run.samples {
        let t = smp.x.terms(&s);
        let v = ls.v(&t, &smp.x);
        assert!(
            v <= v0 * (1.0 + 1e-6) + 1e-12,
            "V {v} > V(x0) {v0} at t = {}",
            smp.t
        );
        let dq = smp.x.q1[0] - ls.q1_up[0];
        assert!(
            dq.abs() <= set.half[0] * (1.0 + 1e-6),
            "{dq} at t = {}",
            smp.t
        );
        let cap = set.deficit_at(&[smp.x.q1[0]]).unwrap_or(0.0);
        assert!(
            ls.e_des - t.energy <= cap * (1.0 + 1e-6) + 1e-9,
            "at t = {}",
            smp.t
        );
    }
}
