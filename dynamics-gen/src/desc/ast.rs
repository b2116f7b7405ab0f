//! The parsed description, before any symbolic processing. Every value keeps its span.

/// Byte range `start..end` into the description's source text.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct Span {
    pub start: usize,
    pub end: usize,
}

/// A value with the span of the text it came from.
#[derive(Debug, Clone, PartialEq)]
pub struct Spanned<T> {
    pub value: T,
    pub span: Span,
}

/// Binary operators of the expression language.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum BinOp {
    Add,
    Sub,
    Mul,
    Div,
    Pow,
}

/// Functions of the expression language.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Func {
    Sin,
    Cos,
    Tan,
    Sqrt,
    Exp,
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
    Num { text: String, span: Span },
    /// An identifier: a coordinate, parameter, lumped parameter, or `pi`.
    Ident { name: String, span: Span },
    /// Unary minus.
    Neg { arg: Box<Ast>, span: Span },
    /// A binary operation.
    Binary {
        op: BinOp,
        lhs: Box<Ast>,
        rhs: Box<Ast>,
        span: Span,
    },
    /// A function call with one argument.
    Call {
        func: Func,
        arg: Box<Ast>,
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
    pub name: Spanned<String>,
    pub value: Spanned<f64>,
    pub unit: Spanned<String>,
}

/// A lumped parameter, defined as an expression of the physical parameters.
#[derive(Debug, Clone, PartialEq)]
pub struct Lumped {
    pub name: Spanned<String>,
    pub expr: Ast,
}

/// A point mass: its mass (an expression of parameters) and its position (2 or 3 coordinates).
#[derive(Debug, Clone, PartialEq)]
pub struct PointMass {
    pub mass: Ast,
    pub position: Vec<Ast>,
    /// Span of the whole `[[point_mass]]` entry (for errors about it as a whole).
    pub span: Span,
}

/// An axis of an elementary rotation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Axis {
    X,
    Y,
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
    Planar { angle: Ast, inertia: Ast },
    /// Spatial body: the rotation body -> world as a product of elementary rotations taken
    /// left to right, and the inertia about the centre of mass in body axes, row by row
    /// (`inertia[i][j]`, a full symmetric 3 x 3 matrix; the diagonal and upper-triangle forms
    /// are completed when parsed, `inertia_full` says whether the lower triangle was written and
    /// must be checked for symmetry).
    Spatial {
        rotation: Vec<(Axis, Ast)>,
        inertia: Vec<Vec<Ast>>,
        inertia_full: bool,
        /// Span of the `inertia` value.
        inertia_span: Span,
    },
}

/// A rigid body: mass, centre of mass in world coordinates, and orientation with inertia.
#[derive(Debug, Clone, PartialEq)]
pub struct Body {
    pub mass: Ast,
    /// Centre of mass, world frame: 2 (planar) or 3 (spatial) expressions of the coordinates.
    pub com: Vec<Ast>,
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
        m11: Vec<Vec<Ast>>,
        /// True when `m11` was given as a full square matrix (symmetry must be checked).
        m11_full: bool,
        m12: Vec<Ast>,
        m22: Ast,
        span: Span,
    },
    /// Point masses and rigid bodies (either list may be empty, not both);
    /// `M = sum m Jv' Jv + Jw' I Jw`.
    Bodies {
        point_masses: Vec<PointMass>,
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
    pub params: Vec<Param>,
    pub lumped: Vec<Lumped>,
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
    pub name: Spanned<String>,
    /// 2 (planar) or 3 (spatial) expressions.
    pub at: Vec<Ast>,
}

/// The optional `[drawing]` table: how to draw a mechanism whose description does not say
/// where its masses are (M blocks), or a replacement for the drawing derived from the masses.
#[derive(Debug, Clone, PartialEq)]
pub struct DrawingDesc {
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
    pub gains: Option<ControlGains>,
    /// Tolerances of the scale-free switching rule.
    pub switch_energy: Option<Spanned<f64>>,
    pub switch_angle: Option<Spanned<f64>>,
    pub switch_q1: Option<Spanned<f64>>,
    /// Diagonals of the catch's LQR weights `Q` (`2 (n + 1)`) and `R` (`n`).
    pub lqr_q: Option<Spanned<Vec<f64>>>,
    pub lqr_r: Option<Spanned<Vec<f64>>>,
    /// The actuators' torque (or force) limit.
    pub torque_limit: Option<Spanned<f64>>,
    /// The equilibrium check's tolerance on `|dF/dq|`, relative to its scale over the
    /// configurations (default [`crate::conventions::EQUILIBRIUM_TOLERANCE`]).
    pub equilibrium_tolerance: Option<Spanned<f64>>,
    /// Span of the `[control]` header.
    pub span: Span,
}

/// The swing-up gains of a `[control]` table: diagonals of `Kp`, `Kd`, `Kc` (length
/// `n_active` each) and `Ke`.
#[derive(Debug, Clone, PartialEq)]
pub struct ControlGains {
    pub kp: Spanned<Vec<f64>>,
    pub kd: Spanned<Vec<f64>>,
    pub kc: Spanned<Vec<f64>>,
    pub ke: Spanned<f64>,
}
