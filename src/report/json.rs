//! The JSON summary of a run.

use crate::setup::Setup;
use controller::{Run, Summary, SwingLaw};
use serde_json::{json, Value};

/// A JSON number, or null when the value is absent.
pub fn opt(v: Option<f64>) -> Value {
    v.map_or(Value::Null, |x| json!(x))
}

/// The JSON summary of a run.
pub fn summary_json<const N: usize>(
    name: &str,
    st: &Setup<N>,
    run: &Run<N>,
    sum: &Summary,
) -> Value {
    let ctrl = match st.cfg.swing {
        SwingLaw::LevelSet(_) => "level-set",
        SwingLaw::FantoniLozano(_) => "fantoni-lozano",
    };
    json!({
        "system": name,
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
    })
}
