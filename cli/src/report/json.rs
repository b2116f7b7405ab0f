//! The JSON summary of a run.

use crate::setup::Setup;
use controller::{Outcome, Run, Summary, SwingLaw};
use dynamics_api::System;
use serde_json::{json, Value};

/// A JSON number, or null when the value is absent.
pub fn opt(v: Option<f64>) -> Value {
    v.map_or(Value::Null, |x| json!(x))
}

/// The JSON summary of a run.
pub fn summary_json<const N: usize, S: System<N>>(
    s: &S,
    name: &str,
    st: &Setup<N>,
    run: &Run<N>,
    sum: &Summary,
) -> Value {
    let ctrl = match st.cfg.swing {
        SwingLaw::LevelSet(_) => "level-set",
        SwingLaw::FantoniLozano(_) => "fantoni-lozano",
        SwingLaw::Spong(_) => "spong",
    };
    let out = Outcome::of(s, run, &st.rule, st.cfg.hold);
    let poles: Vec<[f64; 2]> = st
        .cfg
        .catch
        .as_ref()
        .map(|c| {
            c.law
                .closed_loop_poles(s)
                .iter()
                .map(|p| [p.0, p.1])
                .collect()
        })
        .unwrap_or_default();
    let mut js = json!({
        "system": name,
        "t_near_level_set": opt(out.t_level_set),
        "t_caught": opt(out.t_caught),
        "peak_torque_swing": out.peak_swing,
        "peak_torque_catch": out.peak_catch,
        "max_angle_after_switch": out.max_angle_caught,
        "closed_loop_poles": poles,
        "lqr_weights": st.weights.as_ref().map(|w| json!({"q": w.q, "r": w.r})),
        "basin": basin_json(st),
        "end": sum.end.name(),
        "fault": sum.fault.map(|f| f.to_string()),
        "switch_rule": {
            "kind": if st.rule.is_basin() { "basin" } else if st.rule.v_max.is_some() { "paper" } else { "box" },
            "angle_tol": if st.rule.angle_tol.is_finite() { json!(st.rule.angle_tol) } else { Value::Null },
            "q1_tol": if st.rule.q1_tol.is_finite() { json!(st.rule.q1_tol) } else { Value::Null },
            "energy_tol": opt(st.rule.energy_tol()),
            "v_max": opt(st.rule.v_max),
        },
        "controller": ctrl,
        "brake": format!("{:?}", st.cfg.brake),
        "catch": st.catch_name,
        "brakings": sum.brakings,
        "resets": sum.resets,
        "t_level_set": opt(sum.t_level_set),
        "t_switch": opt(sum.t_switch),
        "caught": sum.caught,
        "peak_torque": sum.peak_torque,
        "peak_brake_torque": sum.peak_brake_torque,
        "final_state": sum.final_state,
        "t_final": sum.t_final,
        "v_final": sum.v_final,
        "max_v_increase": sum.max_v_increase,
        "min_condition_i": sum.min_cond_i,
        "braking_dE": sum.braking_de,
        "rhs_evals": run.rhs_evals,
        "steps": run.steps,
    });
    if let (Some((e, swings)), Some(o)) = (run.energy_target, js.as_object_mut()) {
        o.insert(
            "energy_target".into(),
            json!({"nominal": st.cfg.swing.level_set().e_des, "final": e, "swings": swings}),
        );
    }
    js
}

/// The basin estimate of a set-up, or null.
pub fn basin_json<const N: usize>(st: &Setup<N>) -> Value {
    match &st.basin {
        None => Value::Null,
        Some((e, hit)) => json!({
            "rho": e.basin.rho,
            "rho_decrease": e.rho_decrease,
            "switch_level": controller::switch::BASIN_SAFETY,
            "samples": e.samples,
            "levels": e.levels,
            "simulations": e.simulations,
            "horizon": e.horizon,
            "seconds": e.seconds,
            "cached": hit,
            "limited_by": e.limited_by,
            "half_widths": e.basin.half_widths(),
        }),
    }
}
