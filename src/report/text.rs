//! The text summary of a run.

use crate::setup::Setup;
use controller::levelset::lemma1_de;
use controller::{wrap_angle, Event, EventKind, Run, Summary};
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
        "  first V <= {}: {}",
        st.cfg.level,
        fmt_t(sum.t_level_set)
    );
    let _ = writeln!(o, "  switch to {}: {}", st.catch_name, fmt_t(sum.t_switch));
    let _ = writeln!(o, "  caught and held at the end: {}", sum.caught);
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
