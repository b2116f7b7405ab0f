//! What goes in and out of the controller at a sample: the reading, the command, the modes.

use crate::state::State;
use dynamics_api::Vector;

/// Discrete mode of the hybrid system.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    /// Swing-up law active.
    Swing,
    /// Non-ideal brake engaged, motor torque zero.
    Braking,
    /// Linear law at the top.
    Caught,
}

/// The controller's mode, as a rig logs it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ControlMode {
    /// The swing-up law.
    Swing,
    /// The excitation that leaves a resting equilibrium.
    Excite,
    /// A non-ideal brake engaged, motor torque zero.
    Braking,
    /// The linear law at the top.
    Caught,
    /// A fault latched: the safe command.
    Fault,
}

impl ControlMode {
    /// The code a C caller receives (`0` swing, `1` excite, `2` braking, `3` caught, `4` fault).
    pub fn code(&self) -> i32 {
        match self {
            ControlMode::Swing => 0,
            ControlMode::Excite => 1,
            ControlMode::Braking => 2,
            ControlMode::Caught => 3,
            ControlMode::Fault => 4,
        }
    }
}

/// What the controller reads at a sample: the joint angles (rad, m), and the velocities when
/// the rig measures them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reading<const N: usize> {
    /// Active coordinates.
    pub q1: Vector<N>,
    /// Passive coordinate.
    pub q2: f64,
    /// `(q1dot, q2dot)`, when measured (ignored unless the rig's velocities are exact).
    pub qdot: Option<(Vector<N>, f64)>,
}

impl<const N: usize> Reading<N> {
    /// The exact state as a reading (angles and velocities).
    pub fn exact(x: &State<N>) -> Self {
        Self {
            q1: x.q1,
            q2: x.q2,
            qdot: Some((x.q1dot, x.q2dot)),
        }
    }
}

/// What the controller asks of the actuators until the next sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Command<const N: usize> {
    /// Motor torque (force) per active joint.
    pub u: Vector<N>,
    /// The brake is engaged (a non-ideal brake, held while true).
    pub brake: bool,
    /// The brake is asked for now: the ideal brake's jump (17), or a non-ideal brake's
    /// engagement (each after the brake's delay).
    pub impulse: bool,
    /// The mode after this update.
    pub mode: ControlMode,
    /// `V` (15) at the estimated state.
    pub v: f64,
    /// The model's energy at the estimated state (J).
    pub energy: f64,
    /// `e' S e / rho`, the basin's cost ratio, when the catch has a basin.
    pub cost_ratio: Option<f64>,
    /// The state the controller worked with (the estimate).
    pub estimate: State<N>,
}
