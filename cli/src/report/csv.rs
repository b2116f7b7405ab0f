//! The time series, the event list and the summary of a run, as files.

use anyhow::{Context, Result};
use controller::levelset::lemma1_de;
use controller::{EventKind, Run};
use dynamics_api::System;
use serde_json::Value;
use std::fmt::Write as _;
use std::path::Path;

fn csv_state_header(names: &[&str], passive: &str, suffix: &str) -> String {
    let mut h: Vec<String> = names.iter().map(|n| format!("{n}{suffix}")).collect();
    h.push(format!("{passive}{suffix}"));
    h.extend(names.iter().map(|n| format!("{n}dot{suffix}")));
    h.push(format!("{passive}dot{suffix}"));
    h.join(",")
}

fn join(v: &[f64]) -> String {
    v.iter()
        .map(|x| format!("{x:.12e}"))
        .collect::<Vec<_>>()
        .join(",")
}

/// A test for "a sample at one of these event times": within the simulator's window for
/// simultaneous events, `1e-12 max(1, |t|)`, of the nearest one (not equal bits, which a
/// time recomputed on the way would miss).
fn event_matcher(mut times: Vec<f64>) -> impl Fn(f64) -> bool {
    times.sort_by(f64::total_cmp);
    move |t: f64| {
        let i = times.partition_point(|&e| e < t);
        let tol = 1e-12 * t.abs().max(1.0);
        [i.checked_sub(1), Some(i)]
            .into_iter()
            .flatten()
            .filter_map(|j| times.get(j))
            .any(|&e| (e - t).abs() <= tol)
    }
}

/// Writes `timeseries.csv`, `events.csv`, `summary.json`.
pub fn write_csv<const N: usize, S: System<N>>(
    dir: &Path,
    s: &S,
    run: &Run<N>,
    summary: &Value,
) -> Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let info = s.info();
    let mut ts = String::new();
    let us: Vec<String> = info.active.iter().map(|n| format!("u_{n}")).collect();
    let bs: Vec<String> = info.active.iter().map(|n| format!("brake_{n}")).collect();
    let _ = writeln!(
        ts,
        "t,{},{},{},E,V,Vdot,cond_i_min_eig,mode",
        csv_state_header(info.active, info.passive, ""),
        us.join(","),
        bs.join(",")
    );
    // Every sample in the first 10 s and at every event; after that one row per 0.1 s.
    let at_event = event_matcher(run.events.iter().map(|e| e.t).collect());
    let mut last_t = f64::NEG_INFINITY;
    for smp in &run.samples {
        if smp.t > 10.0 && smp.t - last_t < 0.1 && !at_event(smp.t) {
            continue;
        }
        last_t = smp.t;
        let _ = writeln!(
            ts,
            "{:.12e},{},{},{},{:.12e},{:.12e},{:.12e},{:.6e},{:?}",
            smp.t,
            join(&smp.x.to_vec()),
            join(smp.u.as_slice()),
            join(smp.brake.as_slice()),
            smp.energy,
            smp.v,
            smp.vdot,
            smp.cond_i,
            smp.mode
        );
    }
    safe_io::write(&dir.join("timeseries.csv"), ts.as_bytes())?;
    let mut ev = String::new();
    let _ = writeln!(
        ev,
        "t,kind,{},{},E_before,E_after,dE,dE_lemma1,V_before,V_after,dV",
        csv_state_header(info.active, info.passive, "_before"),
        csv_state_header(info.active, info.passive, "_after")
    );
    for e in &run.events {
        let l1 = if e.kind == EventKind::Braking {
            format!("{:.12e}", lemma1_de(&e.before.terms(s), &e.before))
        } else {
            String::new()
        };
        let _ = writeln!(
            ev,
            "{:.15e},{},{},{},{:.15e},{:.15e},{:.6e},{},{:.15e},{:.15e},{:.6e}",
            e.t,
            e.kind.name(),
            join(&e.before.to_vec()),
            join(&e.after.to_vec()),
            e.e_before,
            e.e_after,
            e.e_after - e.e_before,
            l1,
            e.v_before,
            e.v_after,
            e.v_after - e.v_before
        );
    }
    safe_io::write(&dir.join("events.csv"), ev.as_bytes())?;
    safe_io::write(
        &dir.join("summary.json"),
        (serde_json::to_string_pretty(summary)? + "\n").as_bytes(),
    )?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::event_matcher;

    #[test]
    fn samples_match_events_within_the_simultaneity_window_only() {
        let t = 12.345_678_9_f64;
        let next = f64::from_bits(t.to_bits() + 1);
        let m = event_matcher(vec![30.0, t, 11.0]);
        assert!(m(t) && m(next) && m(t + 1e-12) && m(30.0) && m(11.0));
        assert!(!m(t + 1e-9) && !m(t - 1e-9) && !m(20.0) && !m(0.0));
        let none = event_matcher(vec![]);
        assert!(!none(t));
    }
}
