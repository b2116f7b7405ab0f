//! The parsed description, before any symbolic processing. Every value keeps its span.

/// Byte range `start..end` into the description's source text.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct Span {
    /// Offset of the first byte.
    pub start: usize,
    /// Offset one past the last byte (equal to `start` for an empty span).
    pub end: usize,
}

/// A value with the span of the text it came from.
#[derive(Debug, Clone, PartialEq)]
pub struct Spanned<T> {
    /// The parsed value.
    pub value: T,
    /// Where its text is in the source.
    pub span: Span,
}

/// Binary operators of the expression language.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum BinOp {
    /// `a + b`.
    Add,
    /// `a - b`.
    Sub,
    /// `a * b`.
    Mul,
    /// `a / b`.
    Div,
    /// `a ^ b`, right-associative, binding tighter than unary minus on its left (`-a^2`
    /// is `-(a^2)`).
    Pow,
}

/// Functions of the expression language.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Func {
    /// `sin`, of an angle in radians.
    Sin,
    /// `cos`, of an angle in radians.
    Cos,
    /// `tan`, of an angle in radians.
    Tan,
    /// `sqrt`, the non-negative square root.
    Sqrt,
    /// `exp`.
    Exp,
    /// `ln`, the natural logarithm.
    Ln,
}

impl Func {
    /// Looks a function up by its name in the description language.
    pub fn from_name(name: &str) -> Option<Func> {
        Some(match name {
            "sin" => Func::Sin,
            "cos" => Func::Cos,
            "tan" => Func::Tan,
            "sqrt" => Func::Sqrt,
            "exp" => Func::Exp,
            "ln" => Func::Ln,
            _ => return None,
        })
    }

    /// The name in the description language.
    pub fn name(self) -> &'static str {
        match self {
            Func::Sin => "sin",
            Func::Cos => "cos",
            Func::Tan => "tan",
            Func::Sqrt => "sqrt",
            Func::Exp => "exp",
            Func::Ln => "ln",
        }
    }
}

/// An expression as written. Numbers keep their text so that decimals stay exact.
#[derive(Debug, Clone, PartialEq)]
pub enum Ast {
    /// A numeric literal such as `2`, `0.5`, `1e-3` (text as written).
    Num {
        /// The literal's text, read as an exact rational when lowered ([`crate::num::Num::parse`]).
        text: String,
        /// Where the literal is.
        span: Span,
    },
    /// An identifier: a coordinate, parameter, lumped parameter, or `pi`.
    Ident {
        /// The name as written.
        name: String,
        /// Where the name is.
        span: Span,
    },
    /// Unary minus.
    Neg {
        /// The negated expression.
        arg: Box<Ast>,
        /// Span of the whole negation.
        span: Span,
    },
    /// A binary operation.
    Binary {
        /// The operator.
        op: BinOp,
        /// Left operand.
        lhs: Box<Ast>,
        /// Right operand.
        rhs: Box<Ast>,
        /// Span of the whole operation.
        span: Span,
    },
    /// A function call with one argument.
    Call {
        /// The function called.
        func: Func,
        /// Its argument.
        arg: Box<Ast>,
        /// Span of the whole call.
        span: Span,
    },
}

impl Ast {
    /// Span of the whole expression.
    pub fn span(&self) -> Span {
        match self {
            Ast::Num { span, .. }
            | Ast::Ident { span, .. }
            | Ast::Neg { span, .. }
            | Ast::Binary { span, .. }
            | Ast::Call { span, .. } => *span,
        }
    }
}

/// A physical parameter with its default value and unit.
#[derive(Debug, Clone, PartialEq)]
pub struct Param {
    /// The name, as used in expressions (and as the field of the generated `<Type>Params`).
    pub name: Spanned<String>,
    /// The default value, in `unit`.
    pub value: Spanned<f64>,
    /// The unit as written (for example `kg m^2`): shown to the user, not checked.
    pub unit: Spanned<String>,
}

/// A lumped parameter, defined as an expression of the physical parameters.
#[derive(Debug, Clone, PartialEq)]
pub struct Lumped {
    /// The name, usable in the expressions after it.
    pub name: Spanned<String>,
    /// Its definition.
    pub expr: Ast,
}

/// A point mass: its mass (an expression of parameters) and its position (2 or 3 coordinates).
#[derive(Debug, Clone, PartialEq)]
pub struct PointMass {
    /// The mass, an expression of the parameters.
    pub mass: Ast,
    /// World position: 2 (planar) or 3 (spatial) expressions of the coordinates.
    pub position: Vec<Ast>,
    /// Span of the whole `[[point_mass]]` entry (for errors about it as a whole).
    pub span: Span,
}

/// An axis of an elementary rotation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Axis {
    /// `"x"`.
    X,
    /// `"y"`.
    Y,
    /// `"z"`.
    Z,
}

impl Axis {
    /// Index of the axis: x = 0, y = 1, z = 2.
    pub fn index(self) -> usize {
        match self {
            Axis::X => 0,
            Axis::Y => 1,
            Axis::Z => 2,
        }
    }
}

/// A rigid body's orientation and rotational inertia, as written in a `[[body]]` entry.
#[derive(Debug, Clone, PartialEq)]
pub enum BodyFrame {
    /// Planar body: its orientation `angle` in the plane (an expression of the coordinates)
    /// and its moment of inertia about the centre of mass (parameters only).
    Planar {
        /// Orientation in the plane (rad), an expression of the coordinates; its
        /// derivatives give the body's angular velocity.
        angle: Ast,
        /// Moment of inertia about the centre of mass.
        inertia: Ast,
    },
    /// Spatial body: the rotation body -> world as a product of elementary rotations taken
    /// left to right, and the inertia about the centre of mass in body axes, row by row
    /// (`inertia[i][j]`, a full symmetric 3 x 3 matrix; the diagonal and upper-triangle forms
    /// are completed when parsed, `inertia_full` says whether the lower triangle was written and
    /// must be checked for symmetry).
    Spatial {
        /// The elementary rotations `(axis, angle)`, applied left to right.
        rotation: Vec<(Axis, Ast)>,
        /// The 3 x 3 inertia about the centre of mass, body axes, row by row.
        inertia: Vec<Vec<Ast>>,
        /// True when all nine entries were written (symmetry is then checked).
        inertia_full: bool,
        /// Span of the `inertia` value.
        inertia_span: Span,
    },
}

/// A rigid body: mass, centre of mass in world coordinates, and orientation with inertia.
#[derive(Debug, Clone, PartialEq)]
pub struct Body {
    /// The mass, an expression of the parameters.
    pub mass: Ast,
    /// Centre of mass, world frame: 2 (planar) or 3 (spatial) expressions of the coordinates.
    pub com: Vec<Ast>,
    /// Orientation and rotational inertia.
    pub frame: BodyFrame,
    /// Span of the whole `[[body]]` entry.
    pub span: Span,
}

/// How the mass matrix is given.
#[derive(Debug, Clone, PartialEq)]
pub enum Inertia {
    /// Explicit blocks. `m11[i]` holds row `i`: either the upper triangle (row `i` has
    /// entries for columns `i..n`) or, when every row is full, the full matrix.
    Blocks {
        /// The active block `M11` (n x n), rows as described above.
        m11: Vec<Vec<Ast>>,
        /// True when `m11` was given as a full square matrix (symmetry must be checked).
        m11_full: bool,
        /// The coupling column `M12`, one entry per active coordinate.
        m12: Vec<Ast>,
        /// The passive entry `M22`.
        m22: Ast,
        /// Span of the `[mass_matrix]` header.
        span: Span,
    },
    /// Point masses and rigid bodies (either list may be empty, not both);
    /// `M = sum m Jv' Jv + Jw' I Jw`.
    Bodies {
        /// The `[[point_mass]]` entries, in file order.
        point_masses: Vec<PointMass>,
        /// The `[[body]]` entries, in file order (both lists are empty with `[urdf]`, whose
        /// links are lowered from [`Description::urdf`]).
        bodies: Vec<Body>,
    },
}

/// The `[potential]` table: an explicit `F`, uniform gravity, or both (they add).
#[derive(Debug, Clone, PartialEq)]
pub struct Potential {
    /// `F = "..."`, for springs or a lumped potential.
    pub f: Option<Ast>,
    /// `gravity = [..]`: the acceleration of gravity in world coordinates (2 or 3 expressions
    /// of the parameters); adds `-sum m g . com` over point masses and bodies.
    pub gravity: Option<Spanned<Vec<Ast>>>,
    /// Span of the `[potential]` header.
    pub span: Span,
}

/// A whole description file, parsed and checked for names, sizes and syntax.
#[derive(Debug, Clone, PartialEq)]
pub struct Description {
    /// Path the source was read from (as given), for error messages.
    pub path: String,
    /// The source text.
    pub text: String,
    /// Rust type name, for example `RotaryPendulum`.
    pub name: Spanned<String>,
    /// One-line documentation.
    pub doc: Spanned<String>,
    /// Where the model comes from.
    pub source: Spanned<String>,
    /// Active coordinates, in order.
    pub active: Vec<Spanned<String>>,
    /// The passive coordinate.
    pub passive: Spanned<String>,
    /// The physical parameters, in file order (with `[urdf]`: the file's parameters first,
    /// each replaced in place by a `[parameters]` entry of the same name, then the table's
    /// new ones).
    pub params: Vec<Param>,
    /// The lumped parameters, in file order (each may use those before it).
    pub lumped: Vec<Lumped>,
    /// The mass matrix, as blocks or as masses and bodies.
    pub inertia: Inertia,
    /// The potential energy `F`.
    pub potential: Potential,
    /// The paper's control choices for this system, when the description gives them.
    pub control: Option<Control>,
    /// The `[urdf]` table, resolved: the coordinates and parameters above come from it, and
    /// its links become the bodies (`inertia` then lists none of its own).
    pub urdf: Option<Box<crate::urdf::Source>>,
    /// The optional `[drawing]` table.
    pub drawing: Option<DrawingDesc>,
    /// The `[urdf]` parameters whose file values `[parameters]` replaces, in file order.
    pub overridden: Vec<String>,
    /// Viscous damping and Coulomb friction per coordinate, from a URDF's `<dynamics>` and
    /// the `[dissipation]` table (which takes precedence); empty when there is none.
    pub dissipation: Vec<Dissipation>,
    /// The `[rig]` table, checked: the rig the system's plain runs are on.
    pub rig: Option<RigDesc>,
    /// The active joints' travel from a URDF's `<limit lower upper>`, as a `--rig` item
    /// (`travel=lo:hi,...`, `free` for a joint without one); `None` when no joint has one.
    pub travel: Option<String>,
}

/// A `[rig]` table: its keys and values in `--rig`'s words (`rate=1000 encoder=2048`).
#[derive(Debug, Clone, PartialEq)]
pub struct RigDesc {
    /// The words, checked by `dynamics_api::rig::Rig::parse_onto`.
    pub words: String,
    /// The table's header.
    pub span: Span,
}

/// The dissipation of one coordinate: `d qdot + f sign(qdot)` opposes its motion.
#[derive(Debug, Clone, PartialEq)]
pub struct Dissipation {
    /// Index of the coordinate in `[q1.., q2]`.
    pub coord: usize,
    /// Viscous damping `d` (N m s/rad, or N s/m), an expression of the parameters.
    pub damping: Option<Ast>,
    /// Coulomb friction `f` (N m, or N), an expression of the parameters.
    pub friction: Option<Ast>,
    /// Where it is given (the `[dissipation]` entry, or the `[urdf]` file name).
    pub span: Span,
}

/// One named point of a `[drawing]` table: its position as expressions of the coordinates.
#[derive(Debug, Clone, PartialEq)]
pub struct DrawPoint {
    /// The name that `segments`, `joints` and `masses` refer to.
    pub name: Spanned<String>,
    /// 2 (planar) or 3 (spatial) expressions.
    pub at: Vec<Ast>,
}

/// The optional `[drawing]` table: how to draw a mechanism whose description does not say
/// where its masses are (M blocks), or a replacement for the drawing derived from the masses.
#[derive(Debug, Clone, PartialEq)]
pub struct DrawingDesc {
    /// The named points, in file order.
    pub points: Vec<DrawPoint>,
    /// Pairs of indices into `points`.
    pub segments: Vec<[usize; 2]>,
    /// `(coordinate, point)`: the coordinate's index in `[q1.., q2]` and the point where its
    /// joint sits.
    pub joints: Vec<(usize, usize)>,
    /// Points drawn as masses.
    pub masses: Vec<usize>,
    /// The upward direction, when given (not necessarily of unit length).
    pub up: Option<[f64; 3]>,
    /// Span of the `[drawing]` header.
    pub span: Span,
}

/// Optional `[control]` table. Only the upright is required; everything else has a default
/// or comes from the command line.
#[derive(Debug, Clone, PartialEq)]
pub struct Control {
    /// The equilibrium to catch, `[q1.., q2]`.
    pub upright: Spanned<Vec<f64>>,
    /// `E_des`, an expression of the parameters; by default `F(upright)`.
    pub energy_target: Option<Ast>,
    /// Why `energy_target` differs from `F(upright)`, when it does on purpose.
    pub energy_target_differs: Option<Spanned<String>>,
    /// Initial state `[q1.., q2, q1dot.., q2dot]`.
    pub initial_state: Option<Spanned<Vec<f64>>>,
    /// The swing-up gains, when all four are given.
    pub gains: Option<ControlGains>,
    /// Scale-free switching rule: largest `|E - Edes|` as a fraction of `Edes - min F`.
    pub switch_energy: Option<Spanned<f64>>,
    /// Scale-free switching rule: largest wrapped passive-angle error (rad).
    pub switch_angle: Option<Spanned<f64>>,
    /// Scale-free switching rule: largest `|q1_i - q1_up,i|` (in each active coordinate's unit).
    pub switch_q1: Option<Spanned<f64>>,
    /// Diagonal of the catch's LQR state weight `Q`: `2 (n + 1)` entries, `q1.., q2, q1dot.., q2dot`.
    pub lqr_q: Option<Spanned<Vec<f64>>>,
    /// Diagonal of the catch's LQR input weight `R`: `n` entries.
    pub lqr_r: Option<Spanned<Vec<f64>>>,
    /// The actuators' torque (or force) limit.
    pub torque_limit: Option<Spanned<f64>>,
    /// The equilibrium check's tolerance on `|dF/dq|`, relative to its scale over the
    /// configurations (default [`crate::conventions::EQUILIBRIUM_TOLERANCE`]).
    pub equilibrium_tolerance: Option<Spanned<f64>>,
    /// The swing-up law of the plain runs, when named.
    pub swing_law: Option<Spanned<SwingLawName>>,
    /// Spong's gains, when given.
    pub spong: Option<SpongDesc>,
    /// Span of the `[control]` header.
    pub span: Span,
}

/// The swing-up laws `[control] swing_law` can name.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SwingLawName {
    /// `"level-set"`: the paper's law.
    LevelSet,
    /// `"spong"`: Spong's partial feedback linearization with an energy pump.
    Spong,
}

/// `[control] spong`: the gains of Spong's law, one entry per active coordinate.
#[derive(Debug, Clone, PartialEq)]
pub struct SpongDesc {
    /// The servo's stiffness.
    pub kp: Spanned<Vec<f64>>,
    /// The servo's damping.
    pub kd: Spanned<Vec<f64>>,
    /// The pump's gains (signed, not zero).
    pub ke: Spanned<Vec<f64>>,
    /// The pump term's bound.
    pub sat: Option<Spanned<f64>>,
}

/// The swing-up gains of a `[control]` table: diagonals of `Kp`, `Kd`, `Kc` (length
/// `n_active` each) and `Ke`.
#[derive(Debug, Clone, PartialEq)]
pub struct ControlGains {
    /// Diagonal of `Kp`, the weight of `q1 - q1*` in `V` (15).
    pub kp: Spanned<Vec<f64>>,
    /// Diagonal of `Kd`, the weight of `q1dot` in `V` (15).
    pub kd: Spanned<Vec<f64>>,
    /// Diagonal of `Kc`, the rate of `V`'s decrease, `Vdot = -q1ddot' Kc q1dot` (27).
    pub kc: Spanned<Vec<f64>>,
    /// `Ke`, the weight of `(E - E_des)^2` in `V` (15); positive, as Theorem 2 needs.
    pub ke: Spanned<f64>,
}
