//! The interface between generated systems and everything that consumes them.
//!
//! A system has `N` active coordinates `q1` (actuated, inputs `u`) and one passive
//! revolute coordinate `q2`, with dynamics in the partitioned form of Kant, Mukherjee &
//! Khalil (2021), eqs. (7)-(11):
//!
//! ```text
//! M11 q1dd + M12 q2dd + h1 = u
//! M12' q1dd + M22 q2dd + h2 = 0
//! q1dd = A + B u,   B = (M11 - M12 M12' / M22)^-1,   A = (1/M22) B (M12 h2 - h1 M22)
//! ```
//!
//! The generated code implements [`System`]; the controller is generic over it.
//!
//! [`trig`] holds the `sin_cos` the generated code calls once per angle:
//!
//! ```
//! let (s, c) = dynamics_api::trig::sin_cos(0.5);
//! assert!((s - 0.5f64.sin()).abs() < 1e-15 && (c - 0.5f64.cos()).abs() < 1e-15);
//! ```

#![warn(missing_docs)]
#![cfg_attr(not(feature = "std"), no_std)]

use nalgebra::{SMatrix, SVector};

#[cfg(feature = "std")]
pub mod erased;
pub mod lanes;
pub mod math;
pub mod rig;
pub mod trig;

#[cfg(feature = "std")]
pub use erased::{AnySystem, DynSystem, Erased, Registry};

/// A vector of `N` reals (active coordinates, velocities, inputs).
pub type Vector<const N: usize> = SVector<f64, N>;
/// An `N x N` real matrix.
pub type Matrix<const N: usize> = SMatrix<f64, N, N>;
/// A point of a system's drawing, in the description's world frame (metres); planar systems
/// have `z = 0`.
pub type Point = nalgebra::Point3<f64>;

/// Every dynamics term of (7)-(11) at one state, computed together.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Terms<const N: usize> {
    /// Active block of the mass matrix, `M11(q)`.
    pub m11: Matrix<N>,
    /// Coupling block of the mass matrix, `M12(q)`.
    pub m12: Vector<N>,
    /// Passive block of the mass matrix, `M22(q)`.
    pub m22: f64,
    /// Coriolis, centrifugal and gravity terms of the active equations, eq. (8a).
    pub h1: Vector<N>,
    /// Coriolis, centrifugal and gravity term of the passive equation, eq. (8b).
    pub h2: f64,
    /// Inverse Schur complement, eq. (10).
    pub b: Matrix<N>,
    /// Drift of the active accelerations, eq. (11).
    pub a: Vector<N>,
    /// Potential energy `F(q)`.
    pub potential: f64,
    /// Total mechanical energy `E = 1/2 qd' M qd + F`, eq. (2).
    pub energy: f64,
}

impl<const N: usize> Terms<N> {
    /// True when every entry is finite (no division by a singular `M22` or Schur complement).
    pub fn is_finite(&self) -> bool {
        self.m11.iter().all(|v| v.is_finite())
            && self.m12.iter().all(|v| v.is_finite())
            && self.m22.is_finite()
            && self.h1.iter().all(|v| v.is_finite())
            && self.h2.is_finite()
            && self.b.iter().all(|v| v.is_finite())
            && self.a.iter().all(|v| v.is_finite())
            && self.potential.is_finite()
            && self.energy.is_finite()
    }

    /// Accelerations `(q1dd, q2dd)` under the input `u`, eqs. (9a)-(9b).
    pub fn accelerations(&self, u: &Vector<N>) -> (Vector<N>, f64) {
        let q1dd = self.a + self.b * u;
        let q2dd = -(self.m12.dot(&q1dd) + self.h2) / self.m22;
        (q1dd, q2dd)
    }
}

/// Jacobians of the open-loop accelerations (9a)-(9b) with respect to the state and the
/// input, at one state and input. Blocks are named `d<output>_d<variable>`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Linearization<const N: usize> {
    /// Accelerations at the point of linearization.
    pub q1dd: Vector<N>,
    /// Passive acceleration at the point of linearization.
    pub q2dd: f64,
    /// `d q1dd / d q1`, row `i` column `j` is `d q1dd_i / d q1_j`.
    pub dq1dd_dq1: Matrix<N>,
    /// `d q1dd / d q2`.
    pub dq1dd_dq2: Vector<N>,
    /// `d q1dd / d q1dot`.
    pub dq1dd_dq1dot: Matrix<N>,
    /// `d q1dd / d q2dot`.
    pub dq1dd_dq2dot: Vector<N>,
    /// `d q1dd / d u` (equals `B`).
    pub dq1dd_du: Matrix<N>,
    /// `d q2dd / d q1` (a row, stored as a vector).
    pub dq2dd_dq1: Vector<N>,
    /// `d q2dd / d q2`.
    pub dq2dd_dq2: f64,
    /// `d q2dd / d q1dot`.
    pub dq2dd_dq1dot: Vector<N>,
    /// `d q2dd / d q2dot`.
    pub dq2dd_dq2dot: f64,
    /// `d q2dd / d u`.
    pub dq2dd_du: Vector<N>,
}

/// One physical parameter of a system, as its description declares it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ParamInfo {
    /// Identifier in the description and field name in the parameter struct.
    pub name: &'static str,
    /// Default value (the description's).
    pub default: f64,
    /// Unit, as written in the description.
    pub unit: &'static str,
}

/// Static facts about a system: names and coordinates, for reports and the command line.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SystemInfo {
    /// Command-line name, for example `rotary-pendulum`.
    pub name: &'static str,
    /// Rust type name.
    pub type_name: &'static str,
    /// One-line description.
    pub doc: &'static str,
    /// Where the model comes from (paper, equation numbers).
    pub source: &'static str,
    /// Names of the active coordinates, in order.
    pub active: &'static [&'static str],
    /// Name of the passive coordinate.
    pub passive: &'static str,
    /// Physical parameters.
    pub params: &'static [ParamInfo],
}

/// The choices of a system's `[control]` table. Only the upright is always given; the rest
/// default or come from the command line.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Defaults<const N: usize> {
    /// `E_des`, evaluated at the system's current parameters: the description's
    /// `energy_target`, or `F(upright)` when it gives none.
    pub energy_target: f64,
    /// The upright equilibrium to catch: active coordinates.
    pub upright_q1: Vector<N>,
    /// The upright equilibrium: passive coordinate (in `[-3 pi/2, pi/2]`).
    pub upright_q2: f64,
    /// The initial state, when the description gives one.
    pub initial_state: Option<Start<N>>,
    /// The swing-up gains, when the description gives them.
    pub gains: Option<DefaultGains<N>>,
    /// Tolerances of the scale-free switching rule: `|E - Edes|` relative, the passive angle
    /// and `q1` from the upright (rad or m).
    pub switch_energy: Option<f64>,
    /// The passive angle tolerance (rad).
    pub switch_angle: Option<f64>,
    /// The tolerance on each `q1` (rad or m).
    pub switch_q1: Option<f64>,
    /// Diagonals of the catch's LQR weights `Q` (`2N + 2` entries) and `R` (`N`).
    pub lqr_q: Option<&'static [f64]>,
    /// Diagonal of `R`, one weight per active coordinate.
    pub lqr_r: Option<&'static [f64]>,
    /// The actuators' torque (or force) limit.
    pub torque_limit: Option<f64>,
    /// The swing-up law a plain run uses, when the description names one.
    pub swing_law: Option<SwingLawKind>,
    /// The gains of Spong's law, when the description gives them.
    pub spong: Option<SpongGains<N>>,
    /// The description's `[rig]` table in `--rig`'s words (checked with the description):
    /// the system's plain runs are on this rig.
    pub rig: Option<&'static str>,
    /// The active joints' travel from the URDF's `<limit lower upper>`, as a `--rig` item
    /// (`travel=lo:hi,...`): every rig of the system starts from it.
    pub travel: Option<&'static str>,
}

/// The swing-up laws a description can choose for its plain runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SwingLawKind {
    /// The paper's law (23a) with braking (23b).
    LevelSet,
    /// Spong's collocated partial feedback linearization with an energy pump.
    Spong,
}

/// Gains of Spong's law: `v = -Kp (q1 - q1*) - Kd q1dot + sat(ke (E_des - E) q2dot)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpongGains<const N: usize> {
    /// Diagonal of the servo's stiffness `Kp`.
    pub kp: Vector<N>,
    /// Diagonal of the servo's damping `Kd`.
    pub kd: Vector<N>,
    /// The pump's gain per active coordinate (signed).
    pub ke: Vector<N>,
    /// The pump term's bound (infinite for none).
    pub sat: f64,
}

impl<const N: usize> Defaults<N> {
    /// The upright and its level set alone: every other choice absent.
    pub fn upright(energy_target: f64, upright_q1: Vector<N>, upright_q2: f64) -> Self {
        Self {
            energy_target,
            upright_q1,
            upright_q2,
            initial_state: None,
            gains: None,
            switch_energy: None,
            switch_angle: None,
            switch_q1: None,
            lqr_q: None,
            lqr_r: None,
            torque_limit: None,
            swing_law: None,
            spong: None,
            rig: None,
            travel: None,
        }
    }
}

/// An initial state `(q1, q2, q1dot, q2dot)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Start<const N: usize> {
    /// Active positions.
    pub q1: Vector<N>,
    /// Passive angle (rad).
    pub q2: f64,
    /// Active velocities.
    pub q1dot: Vector<N>,
    /// Passive velocity (rad/s).
    pub q2dot: f64,
}

/// Diagonals of the gain matrices `Kp`, `Kd`, `Kc`, and the gain `Ke`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DefaultGains<const N: usize> {
    /// Diagonal of `Kp`.
    pub kp: Vector<N>,
    /// Diagonal of `Kd`.
    pub kd: Vector<N>,
    /// Diagonal of `Kc`.
    pub kc: Vector<N>,
    /// `Ke`.
    pub ke: f64,
}

/// What a point of a drawing stands for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PointKind {
    /// The fixed base (the world origin for point masses and bodies).
    Base,
    /// A joint: where a coordinate turns the links after it.
    Joint,
    /// A point mass, or a body's centre of mass.
    Mass,
    /// Any other point of a `[drawing]` table.
    Marker,
}

/// One named point of a drawing.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PointInfo {
    /// Name, from the description (`base`, the mass parameter, or the `[drawing]` name).
    pub name: &'static str,
    /// What the point stands for.
    pub kind: PointKind,
}

/// How to draw a mechanism: named points that are functions of `q` (computed by
/// [`System::points_into`]) and straight segments between them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Drawing {
    /// 2 for a planar mechanism (x, y; `z = 0`), 3 for a spatial one.
    pub dim: usize,
    /// The named points, in the order of [`System::points_into`].
    pub points: &'static [PointInfo],
    /// Pairs of indices into `points`.
    pub segments: &'static [[usize; 2]],
    /// For each coordinate, in the order `q1.., q2`, the index of the point where its joint
    /// sits (`None` when the drawing does not say).
    pub joints: &'static [Option<usize>],
    /// The upward direction of the world frame (unit vector), for the view.
    pub up: [f64; 3],
    /// Where the drawing comes from, and the rule that found its segments and joints.
    pub origin: &'static str,
}

/// Viscous damping and Coulomb friction of every coordinate: the plant's equations become
/// `M qdd + h + D qd + f sgn(qd) = [u; 0]` with `D = diag(damping)` and `f = diag(friction)`.
///
/// Friction is smoothed: `sgn(v) = tanh(v / v_s)` with [`Dissipation::SMOOTHING`], so that
/// the right-hand side stays continuous for the adaptive integrator; a joint at rest under a
/// torque below `f` creeps at a speed of order `v_s` instead of sticking (see
/// docs/guide/your-robot.md).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dissipation<const N: usize> {
    /// Viscous damping of the active coordinates (N m s/rad, or N s/m).
    pub damping_q1: Vector<N>,
    /// Viscous damping of the passive coordinate (N m s/rad).
    pub damping_q2: f64,
    /// Coulomb friction of the active coordinates (N m, or N).
    pub friction_q1: Vector<N>,
    /// Coulomb friction of the passive coordinate (N m).
    pub friction_q2: f64,
}

impl<const N: usize> Dissipation<N> {
    /// The speed `v_s` (rad/s or m/s) of the smoothed sign, `tanh(v / v_s)`.
    pub const SMOOTHING: f64 = 1e-3;

    /// No dissipation.
    pub fn none() -> Self {
        Self {
            damping_q1: Vector::zeros(),
            damping_q2: 0.0,
            friction_q1: Vector::zeros(),
            friction_q2: 0.0,
        }
    }

    /// True when every coefficient is zero.
    pub fn is_none(&self) -> bool {
        *self == Self::none()
    }

    /// The generalized dissipative forces `(D qd + f sgn(qd))`, active and passive parts.
    pub fn forces(&self, q1dot: &Vector<N>, q2dot: f64) -> (Vector<N>, f64) {
        let sgn = |v: f64| math::tanh(v / Self::SMOOTHING);
        let active = self.damping_q1.component_mul(q1dot)
            + Vector::<N>::from_fn(|i, _| self.friction_q1[i] * sgn(q1dot[i]));
        let passive = self.damping_q2 * q2dot + self.friction_q2 * sgn(q2dot);
        (active, passive)
    }

    /// The power dissipated, `qd' (D qd + f sgn(qd)) >= 0`: the rate at which the
    /// mechanical energy decays with `u = 0`.
    pub fn power(&self, q1dot: &Vector<N>, q2dot: f64) -> f64 {
        let (a, p) = self.forces(q1dot, q2dot);
        a.dot(q1dot) + p * q2dot
    }

    /// Adds the dissipation to the open-loop dynamics: the accelerations of
    /// `M qdd + h + D qd + f sgn(qd) = [u; 0]`, from the terms of `M qdd + h = [u; 0]`
    /// (its `h1`, `h2` shifted by the forces; `B` unchanged).
    pub fn accelerations(
        &self,
        t: &Terms<N>,
        q1dot: &Vector<N>,
        q2dot: f64,
        u: &Vector<N>,
    ) -> (Vector<N>, f64) {
        let (f1, f2) = self.forces(q1dot, q2dot);
        // A = B (M12 h2 / M22 - h1): shifting h1 by f1 and h2 by f2 shifts A by
        // B (M12 f2 / M22 - f1).
        let a = t.a + t.b * (t.m12 * (f2 / t.m22) - f1);
        let q1dd = a + t.b * u;
        let q2dd = -(t.m12.dot(&q1dd) + t.h2 + f2) / t.m22;
        (q1dd, q2dd)
    }
}

/// A mechanical system with `N` active coordinates and one passive revolute coordinate.
///
/// Implemented by the generated code; all methods are allocation-free.
pub trait System<const N: usize> {
    /// Static description of the system.
    fn info(&self) -> &'static SystemInfo;

    /// Every term at once, sharing subexpressions.
    fn terms(&self, q1: &Vector<N>, q2: f64, q1dot: &Vector<N>, q2dot: f64) -> Terms<N>;

    /// [`System::terms`] at four states (`q1[l]`, `q2[l]`, `q1dot[l]`, `q2dot[l]`) at once.
    /// Generated systems evaluate the four in SIMD lanes ([`lanes::X4`]), each result equal
    /// to `terms` of its state bit for bit; by default `terms` is called four times.
    fn terms_x4(
        &self,
        q1: &[Vector<N>; 4],
        q2: &[f64; 4],
        q1dot: &[Vector<N>; 4],
        q2dot: &[f64; 4],
    ) -> [Terms<N>; 4] {
        core::array::from_fn(|l| self.terms(&q1[l], q2[l], &q1dot[l], q2dot[l]))
    }

    /// Potential energy `F(q)`.
    fn potential(&self, q1: &Vector<N>, q2: f64) -> f64;

    /// The paper's control choices, if the description has them.
    fn defaults(&self) -> Option<Defaults<N>>;

    /// The physical parameters' values, in the order of `info().params` (by default the
    /// declared defaults). With the `std` feature only (it allocates).
    #[cfg(feature = "std")]
    fn parameters(&self) -> Vec<f64> {
        self.info().params.iter().map(|p| p.default).collect()
    }

    /// The same system with other parameter values, in the order of `info().params`
    /// (a plant that differs from the controller's model); `None` when the count is wrong or
    /// the system cannot be rebuilt (hand-written test systems).
    fn with_parameters(&self, values: &[f64]) -> Option<Self>
    where
        Self: Sized,
    {
        let _ = values;
        None
    }

    /// How to draw the mechanism, if the description says (see [`Drawing`]).
    fn drawing(&self) -> Option<&'static Drawing> {
        None
    }

    /// Writes the drawing's points at the configuration `(q1, q2)` into `out`, in the order of
    /// [`Drawing::points`], and returns how many the drawing has (0 without a drawing). Writes
    /// no more than `out.len()`. Generated systems also have a fixed-size inherent `points`.
    fn points_into(&self, q1: &Vector<N>, q2: f64, out: &mut [Point]) -> usize {
        let _ = (q1, q2, out);
        0
    }

    /// Viscous damping and Coulomb friction per coordinate, when the description has them
    /// (a URDF's `<dynamics>`, a `[dissipation]` table); `None`: the conservative model.
    fn dissipation(&self) -> Option<Dissipation<N>> {
        None
    }

    /// The `[urdf]` parameters whose file values the description's `[parameters]` replace.
    fn overridden(&self) -> &'static [&'static str] {
        &[]
    }

    /// How the system is computed, when not by generated code (the interpreted model says
    /// so, with its cost): for the command line's output. With the `std` feature only.
    #[cfg(feature = "std")]
    fn evaluation(&self) -> Option<String> {
        None
    }

    /// Jacobians of the open-loop accelerations with respect to state and input.
    fn linearize(
        &self,
        q1: &Vector<N>,
        q2: f64,
        q1dot: &Vector<N>,
        q2dot: f64,
        u: &Vector<N>,
    ) -> Linearization<N>;
}

/// Calls generic code with a system whose number of active coordinates is known only at run
/// time (the command line picks systems by name). `systems` implements the dispatch.
pub trait Visitor {
    /// What the visit returns.
    type Output;
    /// Called with the concrete system.
    fn visit<const N: usize, S: System<N> + Clone + Send + Sync + 'static>(
        self,
        system: &S,
    ) -> Self::Output;
}

impl<const N: usize> Linearization<N> {
    /// Every entry NaN: what a system returns when its mass matrix is singular at the state.
    pub fn nan() -> Self {
        let v = Vector::<N>::from_element(f64::NAN);
        let m = Matrix::<N>::from_element(f64::NAN);
        Linearization {
            q1dd: v,
            q2dd: f64::NAN,
            dq1dd_dq1: m,
            dq1dd_dq2: v,
            dq1dd_dq1dot: m,
            dq1dd_dq2dot: v,
            dq1dd_du: m,
            dq2dd_dq1: v,
            dq2dd_dq2: f64::NAN,
            dq2dd_dq1dot: v,
            dq2dd_dq2dot: f64::NAN,
            dq2dd_du: v,
        }
    }

    /// True when every entry is finite.
    pub fn is_finite(&self) -> bool {
        let vs = [
            self.q1dd,
            self.dq1dd_dq2,
            self.dq1dd_dq2dot,
            self.dq2dd_dq1,
            self.dq2dd_dq1dot,
            self.dq2dd_du,
        ];
        let ms = [self.dq1dd_dq1, self.dq1dd_dq1dot, self.dq1dd_du];
        vs.iter().all(|v| v.iter().all(|x| x.is_finite()))
            && ms.iter().all(|m| m.iter().all(|x| x.is_finite()))
            && [self.q2dd, self.dq2dd_dq2, self.dq2dd_dq2dot]
                .iter()
                .all(|x| x.is_finite())
    }
}
