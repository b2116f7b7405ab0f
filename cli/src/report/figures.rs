//! The figures of a run (the paper's Figs. 2 and 3, the torques) and of a comparison.

use crate::report::plot::{self as plots, Line, Panel, COLORS};
use crate::setup::Setup;
use anyhow::Result;
use controller::Run;
use dynamics_api::{System, Vector};
use std::f64::consts::PI;
use std::path::Path;

/// Figures 2, 3 and the torques over `[0, t1]`, with a stem suffix.
pub fn write_figures<const N: usize, S: System<N>>(
    dir: &Path,
    s: &S,
    st: &Setup<N>,
    run: &Run<N>,
    t1: f64,
    suffix: &str,
    what: &str,
) -> Result<()> {
    let info = s.info();
    let e_des = st.ls.e_des;
    let line = |points, c: usize| Line {
        points,
        color: COLORS[c % COLORS.len()],
        dashed: false,
        label: None,
    };
    let p = info.passive;
    let mut panels = vec![
        Panel {
            title: format!("{p} (passive)"),
            x: "t (s)".into(),
            y: format!("{p} (rad)"),
            lines: vec![line(plots::series(run, 0.0, t1, |s| s.x.q2), 0)],
            log_y: false,
        },
        Panel {
            title: "E - Edes".into(),
            x: "t (s)".into(),
            y: "E - Edes (J)".into(),
            lines: vec![line(plots::series(run, 0.0, t1, |s| s.energy - e_des), 1)],
            log_y: false,
        },
    ];
    for (i, n) in info.active.iter().enumerate() {
        panels.push(Panel {
            title: n.to_string(),
            x: "t (s)".into(),
            y: format!("{n} (rad)"),
            lines: vec![line(plots::series(run, 0.0, t1, |s| s.x.q1[i]), 0)],
            log_y: false,
        });
        panels.push(Panel {
            title: format!("{n}dot (active velocity)"),
            x: "t (s)".into(),
            y: format!("{n}dot (rad/s)"),
            lines: vec![line(plots::series(run, 0.0, t1, |s| s.x.q1dot[i]), 2)],
            log_y: false,
        });
    }
    plots::figure(
        dir,
        &format!("fig2{suffix}"),
        &format!(
            "{}: joint angles, E - Edes and active velocities ({what})",
            info.name
        ),
        2,
        &panels,
    )?;
    // Fig. 3: phase portrait with the level set dashed, and V.
    let swing_end = run.t_switch.unwrap_or(f64::INFINITY).min(t1);
    let m22 = s.terms(&st.upright.q1, 0.0, &Vector::zeros(), 0.0).m22;
    let mut upper = Vec::new();
    let mut lower = Vec::new();
    for k in 0..=720 {
        let q2 = -1.5 * PI + 2.0 * PI * k as f64 / 720.0;
        let m22 = s.terms(&st.upright.q1, q2, &Vector::zeros(), 0.0).m22;
        let f = s.potential(&st.upright.q1, q2);
        let w = (2.0 * (e_des - f) / m22).max(0.0).sqrt();
        upper.push((q2, w));
        lower.push((q2, -w));
    }
    let _ = m22;
    let green = plotters::style::RGBColor(0, 150, 0);
    let panels3 = vec![
        Panel {
            title: format!("phase portrait of {p} (until the switch)"),
            x: format!("{p} (rad)"),
            y: format!("{p}dot (rad/s)"),
            lines: vec![
                Line {
                    points: plots::phase(run, 0.0, swing_end, true),
                    color: COLORS[0],
                    dashed: false,
                    label: Some("trajectory".into()),
                },
                Line {
                    points: upper,
                    color: green,
                    dashed: true,
                    label: Some("level set E = Edes, q1 = 0, q1dot = 0".into()),
                },
                Line {
                    points: lower,
                    color: green,
                    dashed: true,
                    label: None,
                },
            ],
            log_y: false,
        },
        Panel {
            title: "Lyapunov-like function V (log scale)".into(),
            x: "t (s)".into(),
            y: "V".into(),
            lines: vec![line(plots::series(run, 0.0, t1, |s| s.v), 3)],
            log_y: true,
        },
    ];
    plots::figure(
        dir,
        &format!("fig3{suffix}"),
        &format!("{}: phase portrait and V ({what})", info.name),
        2,
        &panels3,
    )?;
    let mut tp = Vec::new();
    for (i, n) in info.active.iter().enumerate() {
        tp.push(Panel {
            title: format!("torque at {n}"),
            x: "t (s)".into(),
            y: "torque (N m)".into(),
            lines: vec![
                Line {
                    points: plots::series(run, 0.0, t1, |s| s.u[i]),
                    color: COLORS[0],
                    dashed: false,
                    label: Some("motor".into()),
                },
                Line {
                    points: plots::series(run, 0.0, t1, |s| s.brake[i]),
                    color: COLORS[1],
                    dashed: false,
                    label: Some("brake".into()),
                },
            ],
            log_y: false,
        });
    }
    tp.push(Panel {
        title: "Vdot".into(),
        x: "t (s)".into(),
        y: "Vdot (1/s)".into(),
        lines: vec![line(plots::series(run, 0.0, t1, |s| s.vdot), 3)],
        log_y: false,
    });
    plots::figure(
        dir,
        &format!("torque{suffix}"),
        &format!("{}: torques and Vdot ({what})", info.name),
        2,
        &tp,
    )?;
    Ok(())
}

/// The comparison figure of Remark 6: V (log scale) and the first motor torque of each run.
pub fn compare_figure<const N: usize, S: System<N>>(
    dir: &Path,
    s: &S,
    runs: &[(String, &Run<N>)],
    t1: f64,
) -> Result<()> {
    let mut vl = Vec::new();
    let mut ul = Vec::new();
    for (i, (label, run)) in runs.iter().enumerate() {
        vl.push(Line {
            points: plots::series(run, 0.0, t1, |s| s.v),
            color: COLORS[i % COLORS.len()],
            dashed: false,
            label: Some(label.clone()),
        });
        ul.push(Line {
            points: plots::series(run, 0.0, t1, |s| s.u[0]),
            color: COLORS[i % COLORS.len()],
            dashed: false,
            label: Some(label.clone()),
        });
    }
    let panels = vec![
        Panel {
            title: "V (log scale)".into(),
            x: "t (s)".into(),
            y: "V".into(),
            lines: vl,
            log_y: true,
        },
        Panel {
            title: format!("motor torque at {}", s.info().active[0]),
            x: "t (s)".into(),
            y: "torque (N m)".into(),
            lines: ul,
            log_y: false,
        },
    ];
    plots::figure(
        dir,
        "compare",
        &format!(
            "{}: level-set law with braking vs Fantoni-Lozano (Remark 6)",
            s.info().name
        ),
        2,
        &panels,
    )
}
