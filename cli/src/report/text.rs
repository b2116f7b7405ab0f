//! The text summary of a run.

use crate::setup::Setup;
use controller::levelset::lemma1_de;
use controller::{wrap_angle, Event, EventKind, Outcome, Run, Summary, SwitchRule};
use dynamics_api::System;
use std::fmt::Write as _;

/// The text summary of a run.
pub fn summary_text<const N: usize, S: System<N>>(
    s: &S,
    st: &Setup<N>,
    run: &Run<N>,
    sum: &Summary,
) -> String {
    let mut o = String::new();
    let info = s.info();
    let _ = writeln!(o, "{} ({}), x0 = {}", info.name, info.doc, st.x0);
    let _ = writeln!(o, "  brakings: {}   resets: {}", sum.brakings, sum.resets);
    let fmt_t = |t: Option<f64>| t.map_or("never".to_string(), |t| format!("{t:.4} s"));
    let _ = writeln!(
        o,
        "  first V <= {:.4e}: {}",
        st.cfg.level,
        fmt_t(sum.t_level_set)
    );
    let out = Outcome::of(s, run, &st.rule, st.cfg.hold);
    if st.rule.energy.is_some() {
        let _ = writeln!(
            o,
            "  near the level set (|E - Edes|, 1/2 q1dot' B^-1 q1dot <= {:.4e} J, |q1| <= {}): {}",
            st.rule.energy_tol().unwrap_or(f64::NAN),
            st.rule.q1_tol,
            fmt_t(out.t_level_set)
        );
    }
    let _ = writeln!(o, "  switch to {}: {}", st.catch_name, fmt_t(sum.t_switch));
    let _ = writeln!(o, "  switching rule: {}", rule_text(&st.rule));
    if let Some(line) = basin_text(st) {
        let _ = writeln!(o, "  {line}");
    }
    if let Some(c) = &st.cfg.catch {
        if let Some(w) = &st.weights {
            let f = |v: &[f64]| {
                v.iter()
                    .map(|x| format!("{x:.4e}"))
                    .collect::<Vec<_>>()
                    .join(", ")
            };
            let _ = writeln!(
                o,
                "  LQR weights: Q = diag({}), R = diag({})",
                f(&w.q),
                f(&w.r)
            );
        }
        let poles: Vec<String> = c
            .law
            .closed_loop_poles(s)
            .iter()
            .map(|(re, im)| {
                if *im == 0.0 {
                    format!("{re:.4}")
                } else {
                    format!("{re:.4}{im:+.4}i")
                }
            })
            .collect();
        let _ = writeln!(
            o,
            "  closed-loop poles of the linear law: {}",
            poles.join(", ")
        );
    }
    let _ = writeln!(o, "  caught and held at the end: {}", sum.caught);
    if sum.end != controller::End::Completed {
        let _ = writeln!(
            o,
            "  the run ended early: {} at t = {:.3} s",
            sum.end.name(),
            sum.t_final
        );
    }
    if let Some(f) = &sum.fault {
        let _ = writeln!(o, "  the controller's fault: {f}");
    }
    let _ = writeln!(
        o,
        "  caught and held {} s (passive angle within pi/4 throughout): {}",
        st.cfg.hold,
        fmt_t(out.t_caught)
    );
    if out.t_switch.is_some() {
        let _ = writeln!(
            o,
            "  peak |u| of the catch (N m): {:.4?}; largest passive-angle error after the switch {:.4} rad",
            out.peak_catch, out.max_angle_caught
        );
    }
    let names = info.active;
    let peaks: Vec<String> = sum
        .peak_torque
        .iter()
        .enumerate()
        .map(|(i, p)| format!("{} {p:.4}", names.get(i).unwrap_or(&"?")))
        .collect();
    let _ = writeln!(o, "  peak |u| (N m): {}", peaks.join(", "));
    if sum.peak_brake_torque.iter().any(|p| *p > 0.0) {
        let _ = writeln!(
            o,
            "  peak |brake torque| (N m): {:?}",
            sum.peak_brake_torque
        );
    }
    let mut err = sum.final_state.clone();
    let up = st.upright.to_vec();
    for (e, u) in err.iter_mut().zip(&up) {
        *e -= u;
    }
    err[N] = wrap_angle(err[N]);
    let _ = writeln!(
        o,
        "  final t = {:.3} s, V = {:.3e}, error from upright (q2 wrapped) = {:?}",
        sum.t_final,
        sum.v_final,
        err.iter().map(|v| format!("{v:.2e}")).collect::<Vec<_>>()
    );
    let _ = writeln!(
        o,
        "  largest rise of V between samples before the switch: {:.2e}",
        sum.max_v_increase
    );
    let brakings: Vec<&Event<N>> = run
        .events
        .iter()
        .filter(|e| e.kind == EventKind::Braking)
        .collect();
    if !brakings.is_empty() {
        let _ = writeln!(
            o,
            "  brakings (t, dE, Lemma 1 dE, dV), first 10 of {}:",
            brakings.len()
        );
        for e in brakings.iter().take(10) {
            let l1 = lemma1_de(&e.before.terms(s), &e.before);
            let _ = writeln!(
                o,
                "    t = {:9.4} s  dE = {:+.6e}  Lemma 1 {:+.6e}  dV = {:+.6e}",
                e.t,
                e.e_after - e.e_before,
                l1,
                e.v_after - e.v_before
            );
        }
        let big = brakings
            .iter()
            .filter(|e| e.e_after - e.e_before < -0.01 * st.ls.e_des.abs().max(1e-3))
            .count();
        let _ = writeln!(o, "  brakings with |dE| > 1% of |Edes|: {big}");
    }
    let _ = writeln!(
        o,
        "  {} steps, {} right-hand-side evaluations",
        run.steps, run.rhs_evals
    );
    o
}

/// The table of a comparison (Remark 6): one row per law.
pub fn compare_table(rows: &[(String, &Summary)]) -> String {
    let mut o = String::new();
    let _ = writeln!(
        o,
        "{:<16} {:>9} {:>14} {:>12} {:>7} {:>22} {:>10}",
        "controller", "brakings", "t(V<=0.05) s", "switch s", "caught", "peak |u| (N m)", "final V"
    );
    for (label, sum) in rows {
        let f = |t: Option<f64>| t.map_or("never".into(), |t| format!("{t:.3}"));
        let _ = writeln!(
            o,
            "{:<16} {:>9} {:>14} {:>12} {:>7} {:>22} {:>10.3e}",
            label,
            sum.brakings,
            f(sum.t_level_set),
            f(sum.t_switch),
            sum.caught,
            format!("{:.4?}", sum.peak_torque),
            sum.v_final
        );
    }
    o
}

/// One line describing a switching rule.
pub fn rule_text<const N: usize>(r: &SwitchRule<N>) -> String {
    if let Some(b) = r.basin.as_ref().filter(|b| b.level.is_finite()) {
        return format!(
            "inside the catch's basin, e' S e <= {} rho = {:.4e} (from any mode)",
            b.level,
            b.level * b.basin.rho
        );
    }
    let mut parts = vec![format!("|q2 - q2_up| <= {}", r.angle_tol)];
    if r.q1_tol.is_finite() {
        parts.push(format!("|q1 - q1_up| <= {}", r.q1_tol));
    }
    if let Some(w) = r.energy {
        parts.push(format!(
            "|E - Edes| <= {:.4e} J ({:.3}% of Edes - min F = {:.4} J)",
            w.tol,
            100.0 * w.tol / w.e_swing,
            w.e_swing
        ));
    }
    if let Some(v) = r.v_max {
        parts.push(format!("V <= {v}"));
    }
    parts.join(", ")
}

/// One line on the basin estimate: `rho`, how it was checked and what it took.
pub fn basin_text<const N: usize>(st: &Setup<N>) -> Option<String> {
    let (e, hit) = st.basin.as_ref()?;
    let w = e.basin.half_widths();
    Some(format!(
        "basin: rho = {:.4e}, every sampled run held ({} sampled points, {} levels, {} simulations of {:.2} s, {:.2} s{}; limited by {}); passive-angle half-width {:.3} rad; cost falls at every sample up to {:.4e}",
        e.basin.rho,
        e.samples,
        e.levels,
        e.simulations,
        e.horizon,
        e.seconds,
        if *hit { ", from the cache" } else { "" },
        e.limited_by,
        w[N],
        e.rho_decrease
    ))
}
