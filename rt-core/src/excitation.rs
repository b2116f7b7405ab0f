//! The excitation that leaves a resting equilibrium (rig key `excite`): its design from the
//! model at hanging, done once when the controller is built (off the real-time path, but
//! without `std`, so that a microcontroller can design it too).

use core::f64::consts::PI;
use dynamics_api::{math, rig, System, Vector};

/// The passive joint's amplitude about hanging (rad) below which the excitation drives it
/// open loop at its own frequency.
pub const EXCITE_AMPLITUDE: f64 = 0.05;

/// The excitation's pump, as the active joints' amplitude it asks for (rad, or m): an
/// acceleration of `EXCITE_ARM omega^2`.
pub const EXCITE_ARM: f64 = 0.5;

/// The excitation's design: the passive joint's frequency with the active joints held at
/// hanging, and the pump's size.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Excitation {
    /// The passive angle at hanging.
    pub hang: f64,
    /// Passive small-oscillation frequency at hanging (rad/s).
    pub omega: f64,
    /// The pump's acceleration per active joint (joint unit per s^2).
    pub accel: [f64; rig::MAX_JOINTS],
    /// Velocities at most this are "at rest" (rad/s).
    pub v_tol: f64,
    /// Accelerations under the law at most this are "an equilibrium" (rad/s^2).
    pub a_tol: f64,
    /// Hand over at `V <= (1 - margin) V(rest)`.
    pub margin: f64,
    /// Longest excitation (s); after it, the law alone.
    pub max_time: f64,
}

/// The excitation in progress: `V` where it began, and when.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Exciting {
    /// `V` when it began.
    pub v_start: f64,
    /// When it began (s).
    pub t_start: f64,
}

/// The excitation on `model`: the passive joint's frequency at hanging (the active joints at
/// the upright's `q1_up`, the passive angle at `hang`, half a turn from the upright), with
/// the active joints held, from the potential's curvature and `M22`; a pump of [`EXCITE_ARM`] `omega^2`; rest below `2 resolution` (at least
/// `1e-6`) and `0.5` rad/s^2; hand-over at 10% below `V(rest)` (a swing the estimate cannot
/// fake: the active joints' own kinetic energy lowers `V` by less), after 30 s at most.
pub fn design_excitation<const N: usize, S: System<N>>(
    model: &S,
    q1_up: &Vector<N>,
    hang: f64,
    resolution: f64,
) -> Excitation {
    let h = 1e-4;
    let f = |q2: f64| model.potential(q1_up, q2);
    let curvature = (f(hang + h) - 2.0 * f(hang) + f(hang - h)) / (h * h);
    let at_hang = model.terms(q1_up, hang, &Vector::zeros(), 0.0);
    let omega = math::sqrt((curvature / at_hang.m22).abs());
    let omega = if omega.is_finite() && omega > 1e-3 {
        omega
    } else {
        2.0 * PI
    };
    // The force each joint's pump puts on the passive joint, `|M12_j| a_j`, is at least half
    // the gravity torque `M22 omega^2 A` at the open-loop amplitude `A`, spread over the
    // joints that couple (so a light reaction wheel spins fast), and the joint's amplitude
    // at least `EXCITE_ARM`.
    let coupled = (0..N)
        .filter(|&j| at_hang.m12[j].abs() > 1e-9)
        .count()
        .max(1) as f64;
    let mut accel = [0.0; rig::MAX_JOINTS];
    for (j, a) in accel.iter_mut().enumerate().take(N) {
        let m12 = at_hang.m12[j].abs();
        if m12 > 1e-9 {
            let want = 0.5 * at_hang.m22 * omega * omega * EXCITE_AMPLITUDE / (m12 * coupled);
            *a = want.clamp(
                EXCITE_ARM * omega * omega,
                100.0 * EXCITE_ARM * omega * omega,
            );
        }
    }
    Excitation {
        hang,
        omega,
        accel,
        v_tol: (2.0 * resolution).max(1e-6),
        a_tol: 0.5,
        margin: 0.1,
        max_time: 30.0,
    }
}
