//! The symbolic model: a description lowered into the DAG, and the dynamics derived from it.
//!
//! `h = C(q, qd) qd + dF/dq` from the Christoffel symbols of `M` (eq. (8)),
//! `S = M11 - M12 M12^T / M22`, `B = S^-1` and `A = B (M12 h2 / M22 - h1)` (eqs. (10)-(11)),
//! `E = 1/2 qd^T M qd + F`. `M` is never inverted symbolically; `B` is the adjugate formula
//! for one and two active coordinates (of `T = M22 S`, so that `B` and `A` take one
//! division, see `b_and_a_one_division`) and a Cholesky factorization of `S`, written out
//! entry by entry, beyond.

use crate::body::{self, Frame, RigidBody};
use crate::desc::{self, Ast, BinOp, BodyFrame, DescError, Description, ErrorKind, Inertia, Span};
use crate::expr::{Graph, Id, Sym};
use crate::num::Num;
use nalgebra::DMatrix;
use std::collections::HashMap;

mod checks;
mod evaluate;
mod lower;
mod partition;
mod rng;

use checks::{check_bodies, check_symmetric};
pub use evaluate::Evaluated;
use lower::Lowerer;
pub use lower::{load, lower, Blocks, Lowered};
pub(crate) use rng::Rng;

/// A physical parameter of the model.
#[derive(Debug, Clone, PartialEq)]
pub struct ParamDef {
    /// Its symbol in the model's graph.
    pub sym: Sym,
    /// The name in the description (and of the generated `Params` field).
    pub name: String,
    /// The default value (with `[urdf]`, the file's unless `[parameters]` overrides it).
    pub value: f64,
    /// The unit as written, not checked.
    pub unit: String,
}

/// A lumped parameter: a symbol with its definition over the physical (and earlier lumped)
/// parameters.
#[derive(Debug, Clone, PartialEq)]
pub struct LumpedDef {
    /// Its symbol in the model's graph, which the derived terms use.
    pub sym: Sym,
    /// The name in the description.
    pub name: String,
    /// The definition; [`Model::inline_lumped`] substitutes it.
    pub def: Id,
}

/// The `[control]` table, lowered. Only the upright is always there.
#[derive(Debug, Clone, PartialEq)]
pub struct ControlDef {
    /// The equilibrium to catch, `[q1.., q2]`.
    pub upright: Vec<f64>,
    /// `E_des` when given (an expression of the parameters); absent means `F(upright)`.
    pub energy_target: Option<Id>,
    /// Initial state `[q1.., q2, q1dot.., q2dot]`, when given.
    pub initial_state: Option<Vec<f64>>,
    /// `(kp, kd, kc, ke)`.
    pub gains: Option<GainsDef>,
    /// Tolerances of the scale-free switching rule: energy, angle, q1.
    pub switch: [Option<f64>; 3],
    /// Diagonal of the catch's LQR state weight `Q` (`2 (n + 1)` entries).
    pub lqr_q: Option<Vec<f64>>,
    /// Diagonal of the catch's LQR input weight `R` (`n` entries).
    pub lqr_r: Option<Vec<f64>>,
    /// The actuators' torque (N m) or force (N) limit.
    pub torque_limit: Option<f64>,
    /// The equilibrium check's relative tolerance, when the table gives one.
    pub equilibrium_tolerance: Option<f64>,
    /// The plain runs' swing-up law, when the table names one.
    pub swing_law: Option<crate::desc::SwingLawName>,
    /// Spong's gains, when given.
    pub spong: Option<SpongDef>,
    /// Where the table's checks point: the header, `upright` and `energy_target`.
    pub spans: ControlSpans,
    /// The file says why `energy_target` is not `F(upright)`.
    pub energy_target_differs: bool,
    /// The `[rig]` table in `--rig`'s words: the plain runs' rig.
    pub rig: Option<String>,
    /// The URDF's travel limits as a `--rig` item, the start of every rig of the system.
    pub travel: Option<String>,
}

/// Spong's gains of a `[control]` table: `kp`, `kd`, `ke` (one per active coordinate) and
/// the pump's bound (infinite for none).
#[derive(Debug, Clone, PartialEq)]
pub struct SpongDef {
    /// The servo's stiffness.
    pub kp: Vec<f64>,
    /// The servo's damping.
    pub kd: Vec<f64>,
    /// The pump's gains (signed).
    pub ke: Vec<f64>,
    /// The pump term's bound.
    pub sat: f64,
}

/// The swing-up gains of a `[control]` table: diagonals of `Kp`, `Kd`, `Kc`, and `Ke`.
pub type GainsDef = (Vec<f64>, Vec<f64>, Vec<f64>, f64);

/// Spans of a `[control]` table's checked keys.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControlSpans {
    /// The `[control]` header.
    pub header: Span,
    /// The `upright` value.
    pub upright: Span,
    /// The `energy_target` value, when given.
    pub energy_target: Option<Span>,
}

/// A system's symbolic dynamics. All expressions live in `graph`.
#[derive(Debug, Clone)]
pub struct Model {
    /// The hash-consed expression DAG holding every term below.
    pub graph: Graph,
    /// The description file, as given.
    pub path: String,
    /// Rust type name.
    pub type_name: String,
    /// Command-line name (the file stem).
    pub cli_name: String,
    /// The description's text (errors point into it).
    pub text: String,
    /// The `[system] doc` line, for the generated type's documentation.
    pub doc: String,
    /// The `[system] source` line: where the model comes from.
    pub source: String,
    /// Active coordinates `q1`, in description order.
    pub q1: Vec<Sym>,
    /// The passive coordinate `q2`.
    pub q2: Sym,
    /// Velocities of the active coordinates (symbols named `<coordinate>_dot`).
    pub q1dot: Vec<Sym>,
    /// Velocity of the passive coordinate.
    pub q2dot: Sym,
    /// Physical parameters, in declaration order (the order of [`Model::values_for`]).
    pub params: Vec<ParamDef>,
    /// Lumped parameters, in declaration order.
    pub lumped: Vec<LumpedDef>,
    /// The full mass matrix, coordinates ordered `[q1.., q2]`, symmetric.
    pub m: Vec<Vec<Id>>,
    /// `h = [h1; h2]`.
    pub h: Vec<Id>,
    /// Potential energy.
    pub f: Id,
    /// Total energy.
    pub e: Id,
    /// Schur complement `S = M11 - M12 M12^T / M22`.
    pub s: Vec<Vec<Id>>,
    /// `r = M12 h2 / M22 - h1`, so that `A = B r`.
    pub r: Vec<Id>,
    /// `B = S^-1`: the adjugate formula for one or two active coordinates (with one
    /// division, `M22 adj(T) / det(T)`, `T = M22 S`), a Cholesky factorization written out
    /// for more.
    pub b: Vec<Vec<Id>>,
    /// `A = B r`.
    pub a: Vec<Id>,
    /// The point masses and bodies `M` was built from (empty when it was given as blocks).
    pub bodies: Vec<RigidBody>,
    /// The `[control]` table, when the description has one.
    pub control: Option<ControlDef>,
    /// How to draw the mechanism, when the description says (see [`crate::drawing`]).
    pub drawing: Option<crate::drawn::DrawingDef>,
    /// Viscous damping `D` (diagonal) per coordinate `[q1.., q2]`, expressions of the
    /// parameters (N m s/rad, or N s/m); zero where the description gives none.
    pub damping: Vec<Id>,
    /// Coulomb friction `f` per coordinate `[q1.., q2]` (N m, or N); zero where none is given.
    pub friction: Vec<Id>,
    /// The `[urdf]` parameters whose file values `[parameters]` replaces.
    pub overridden: Vec<String>,
}

/// Where the entries of `M` and the parts of `F` are given, for located errors.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Spans {
    /// Span of each entry of `M`.
    pub m: Vec<Vec<Span>>,
    /// Each part of `F` (explicit potential, gravity) and where it is given.
    pub f: Vec<(Id, Span)>,
}

/// Number of sampled states for the positive-definiteness and periodicity checks.
const SAMPLES: usize = 64;

impl Model {
    /// Derives the dynamics of a lowered system with the checks that need no other module
    /// (masses, inertias, periodicity, positive definiteness, dissipation); returns the spans
    /// of `M`'s entries and of `F`'s parts for the checks of [`crate::pipeline`].
    pub(crate) fn derive_unchecked(
        low: Lowered,
        one_division: bool,
    ) -> Result<(Model, Spans), DescError> {
        let Lowered {
            mut graph,
            path,
            text,
            type_name,
            cli_name,
            doc,
            source,
            q1,
            q2,
            q1dot,
            q2dot,
            params,
            lumped,
            blocks,
            bodies,
            potential,
            gravity,
            potential_span,
            control,
            damping,
            friction,
            dissipation_spans,
            overridden,
        } = low;
        let n = q1.len() + 1;
        let q: Vec<Sym> = q1.iter().copied().chain([q2]).collect();
        let qd: Vec<Sym> = q1dot.iter().copied().chain([q2dot]).collect();
        let located = |kind, span, msg: String, hint: &str| {
            DescError::new(kind, &path, &text, span, msg, hint)
        };
        check_bodies(&graph, &params, &lumped, &bodies, &located)?;
        let (m, m_spans) = match &blocks {
            Some(b) => (b.m.clone(), b.spans.clone()),
            None => {
                let m = body::mass_matrix(&mut graph, &bodies, &q);
                let span = bodies.first().map_or(Span::default(), |b| b.span);
                (m, vec![vec![span; n]; n])
            }
        };
        let mut f_items = Vec::new();
        let mut f_spans = Vec::new();
        if let Some((f, span)) = potential {
            f_items.push((f, Num::ONE));
            f_spans.push((f, span));
        }
        if let Some((gv, span)) = &gravity {
            let fg = body::gravity_potential(&mut graph, &bodies, gv);
            f_items.push((fg, Num::ONE));
            f_spans.push((fg, *span));
        }
        if f_items.is_empty() {
            return Err(located(
                ErrorKind::MissingBlock,
                potential_span,
                "no potential: give `F` or `gravity` in [potential]".into(),
                "add `F = \"...\"` or `gravity = [...]`",
            ));
        }
        let f_raw = graph.linear(&f_items);
        let g = &mut graph;
        let f = g.expand(f_raw);
        let qd_ids: Vec<Id> = qd.iter().map(|&s| g.sym(s)).collect();
        let dm: Vec<Vec<Vec<Id>>> = q
            .iter()
            .map(|&qk| {
                m.iter()
                    .map(|row| {
                        row.iter()
                            .map(|&e| {
                                let d = g.diff(e, qk);
                                g.expand(d)
                            })
                            .collect()
                    })
                    .collect()
            })
            .collect();
        let mut h = Vec::with_capacity(n);
        for i in 0..n {
            let mut items = Vec::new();
            for j in 0..n {
                for k in j..n {
                    // Christoffel symbols of the first kind, summed over the symmetric pair (j, k).
                    let mut c = vec![(dm[k][i][j], Num::ONE), (dm[i][j][k], Num::rat(-1, 2))];
                    if j != k {
                        c.push((dm[j][i][k], Num::ONE));
                        c.push((dm[i][k][j], Num::rat(-1, 2)));
                    }
                    let c = g.linear(&c);
                    let c = g.expand(c);
                    if g.as_num(c) == Some(Num::ZERO) {
                        continue;
                    }
                    let t =
                        g.product(&[(c, Num::ONE), (qd_ids[j], Num::ONE), (qd_ids[k], Num::ONE)]);
                    items.push((t, Num::ONE));
                }
            }
            let df = g.diff(f, q[i]);
            let df = g.expand(df);
            items.push((df, Num::ONE));
            h.push(g.linear(&items));
        }
        let mut ke_items = Vec::new();
        for i in 0..n {
            for j in i..n {
                let k = if i == j { Num::rat(1, 2) } else { Num::ONE };
                let t = g.product(&[
                    (m[i][j], Num::ONE),
                    (qd_ids[i], Num::ONE),
                    (qd_ids[j], Num::ONE),
                ]);
                ke_items.push((t, k));
            }
        }
        ke_items.push((f, Num::ONE));
        let e = g.linear(&ke_items);

        let (s, r, b, a) = partition::schur_b_a(g, &m, &h, one_division);

        let model = Model {
            graph,
            path,
            text,
            type_name,
            cli_name,
            doc,
            source,
            q1,
            q2,
            q1dot,
            q2dot,
            params,
            lumped,
            m,
            h,
            f,
            e,
            s,
            r,
            b,
            a,
            bodies,
            control,
            drawing: None,
            damping,
            friction,
            overridden,
        };
        model.check_dissipation(&dissipation_spans)?;
        model.check_periodic(&m_spans, &f_spans)?;
        model.check_positive_definite(&m_spans)?;
        Ok((
            model,
            Spans {
                m: m_spans,
                f: f_spans,
            },
        ))
    }

    /// Lowers an expression of `desc` (already checked by the parser) into this model's
    /// graph, with errors located in the description.
    pub(crate) fn lower_in(&mut self, desc: &Description, ast: &Ast) -> Result<Id, DescError> {
        let names: HashMap<String, Id> = (0..self.graph.n_symbols() as u32)
            .map(|i| {
                let s = Sym(i);
                (self.graph.name(s).to_string(), self.graph.sym(s))
            })
            .collect();
        let mut lw = Lowerer {
            path: &desc.path,
            text: &desc.text,
            graph: std::mem::take(&mut self.graph),
            names,
        };
        let r = lw.lower(ast);
        self.graph = lw.graph;
        r
    }

    /// Parses `text` in the description language and lowers it into this model's graph,
    /// resolving names against its coordinates, velocities (`<coordinate>_dot`) and parameters.
    pub fn expr(&mut self, text: &str) -> Result<Id, DescError> {
        let ast = desc::parse_expr("<expression>", text, 0, text)?;
        let names: HashMap<String, Id> = (0..self.graph.n_symbols() as u32)
            .map(|i| {
                let s = Sym(i);
                (self.graph.name(s).to_string(), self.graph.sym(s))
            })
            .collect();
        let graph = std::mem::take(&mut self.graph);
        let mut lw = Lowerer {
            path: "<expression>",
            text,
            graph,
            names,
        };
        let r = lw.lower(&ast);
        self.graph = lw.graph;
        r
    }

    /// `id` with every lumped parameter replaced by its definition, in normal form.
    pub fn inline_lumped(&mut self, id: Id) -> Id {
        let mut cur = id;
        for l in self.lumped.iter().rev() {
            let map = HashMap::from([(l.sym, l.def)]);
            cur = self.graph.substitute(cur, &map);
        }
        self.graph.expand(cur)
    }

    /// Number of active coordinates.
    pub fn n_active(&self) -> usize {
        self.q1.len()
    }

    /// All coordinates `[q1.., q2]`.
    pub fn coords(&self) -> Vec<Sym> {
        self.q1.iter().copied().chain([self.q2]).collect()
    }

    /// All velocities `[q1dot.., q2dot]`.
    pub fn velocities(&self) -> Vec<Sym> {
        self.q1dot.iter().copied().chain([self.q2dot]).collect()
    }

    /// Symbol values for the default parameters (lumped ones computed), other symbols NaN.
    pub fn default_values(&self) -> Vec<f64> {
        let defaults: Vec<f64> = self.params.iter().map(|p| p.value).collect();
        self.values_for(&defaults)
    }

    /// Symbol values for the physical parameters `params` (in declaration order), with the
    /// lumped parameters computed from them; other symbols NaN.
    pub fn values_for(&self, params: &[f64]) -> Vec<f64> {
        let mut v = vec![f64::NAN; self.graph.n_symbols()];
        for (p, x) in self.params.iter().zip(params) {
            v[p.sym.0 as usize] = *x;
        }
        for l in &self.lumped {
            v[l.sym.0 as usize] = self.graph.eval(l.def, &v);
        }
        v
    }

    /// Sets coordinates and velocities in a value table.
    pub fn set_state(&self, v: &mut [f64], q: &[f64], qd: &[f64]) {
        for (s, x) in self.coords().iter().zip(q) {
            v[s.0 as usize] = *x;
        }
        for (s, x) in self.velocities().iter().zip(qd) {
            v[s.0 as usize] = *x;
        }
    }

    /// Evaluates the full mass matrix numerically.
    pub fn eval_m(&self, v: &[f64]) -> DMatrix<f64> {
        self.eval_m_with(&self.m_tape(), v)
    }

    /// The tape of the mass matrix's entries (row-major), for [`Model::eval_m_with`].
    fn m_tape(&self) -> crate::tape::Tape {
        let flat: Vec<Id> = self.m.iter().flatten().copied().collect();
        crate::tape::Tape::from_graph(&self.graph, &flat)
    }

    /// [`Model::eval_m`] with the tape of [`Model::m_tape`].
    fn eval_m_with(&self, tape: &crate::tape::Tape, v: &[f64]) -> DMatrix<f64> {
        let n = self.m.len();
        DMatrix::from_row_slice(n, n, &crate::eval::eval_tape(tape, v))
    }

    fn random_state(&self, rng: &mut Rng, values: &mut [f64]) -> Vec<f64> {
        let n = self.m.len();
        let q: Vec<f64> = (0..n)
            .map(|_| rng.uniform(-std::f64::consts::PI, std::f64::consts::PI))
            .collect();
        let qd: Vec<f64> = (0..n).map(|_| rng.uniform(-2.0, 2.0)).collect();
        self.set_state(values, &q, &qd);
        q
    }

    /// True when some coordinate has damping or friction.
    pub fn has_dissipation(&self) -> bool {
        let zero = Some(Num::ZERO);
        self.damping
            .iter()
            .chain(&self.friction)
            .any(|&e| self.graph.as_num(e) != zero)
    }

    /// Damping and friction are finite and nonnegative at the default parameters.
    fn check_dissipation(&self, spans: &[Span]) -> Result<(), DescError> {
        let v = self.default_values();
        let names = self.coords();
        for (i, span) in spans.iter().enumerate() {
            for (what, e) in [("damping", self.damping[i]), ("friction", self.friction[i])] {
                let x = self.graph.eval(e, &v);
                if !(x.is_finite() && x >= 0.0) {
                    return Err(DescError::new(
                        ErrorKind::InvalidValue,
                        &self.path,
                        &self.text,
                        *span,
                        format!(
                            "the {what} of `{}` is {x} with the default parameters",
                            self.graph.name(names[i])
                        ),
                        "dissipation opposes motion: give a finite, nonnegative value",
                    ));
                }
            }
        }
        Ok(())
    }

    fn check_positive_definite(&self, spans: &[Vec<Span>]) -> Result<(), DescError> {
        let mut rng = Rng::new(0x5EED);
        let mut v = self.default_values();
        let tape = self.m_tape();
        for _ in 0..SAMPLES {
            let q = self.random_state(&mut rng, &mut v);
            let m = self.eval_m_with(&tape, &v);
            if m.iter().all(|x| x.is_finite()) && m.clone().cholesky().is_some() {
                continue;
            }
            let state: Vec<String> = self
                .coords()
                .iter()
                .zip(&q)
                .map(|(s, x)| format!("{} = {x:.4}", self.graph.name(*s)))
                .collect();
            let eig = m.symmetric_eigen().eigenvalues.min();
            return Err(DescError::new(
                ErrorKind::NotPositiveDefinite,
                &self.path,
                &self.text,
                spans[0][0],
                format!(
                    "the mass matrix is not positive definite at {} with the default parameters (smallest eigenvalue {eig:.3e})",
                    state.join(", ")
                ),
                "check the signs and the masses; M must be symmetric positive definite at every configuration",
            ));
        }
        Ok(())
    }

    fn check_periodic(&self, spans: &[Vec<Span>], f: &[(Id, Span)]) -> Result<(), DescError> {
        let mut rng = Rng::new(0xF00D);
        let mut v = self.default_values();
        let q2 = self.q2.0 as usize;
        let n = self.m.len();
        let mut exprs: Vec<(Id, Span)> = Vec::new();
        for i in 0..n {
            for j in i..n {
                exprs.push((self.m[i][j], spans[i][j]));
            }
        }
        exprs.extend_from_slice(f);
        // Every expression's value at a state and a turn later, the tape lowered once.
        let roots: Vec<Id> = exprs.iter().map(|e| e.0).collect();
        let tape = crate::tape::Tape::from_graph(&self.graph, &roots);
        for _ in 0..SAMPLES / 4 {
            self.random_state(&mut rng, &mut v);
            let x = v[q2];
            let at = crate::eval::eval_tape(&tape, &v);
            v[q2] = x + 2.0 * std::f64::consts::PI;
            let turned = crate::eval::eval_tape(&tape, &v);
            v[q2] = x;
            for (k, &(_, span)) in exprs.iter().enumerate() {
                let (a, b) = (at[k], turned[k]);
                if (a - b).abs() > 1e-9 * (1.0 + a.abs()) || a.is_finite() != b.is_finite() {
                    return Err(DescError::new(
                        ErrorKind::NotPeriodic,
                        &self.path,
                        &self.text,
                        span,
                        format!(
                            "this expression is not 2*pi-periodic in the passive coordinate `{}` ({a:.6} at {} = {:.4}, {b:.6} at {} + 2*pi)",
                            self.graph.name(self.q2),
                            self.graph.name(self.q2),
                            v[q2],
                            self.graph.name(self.q2)
                        ),
                        "Assumption 1: the passive joint must be revolute, so M and F may depend on it only through sin and cos",
                    ));
                }
            }
        }
        Ok(())
    }
}

/// The command-line name of a description: its file stem.
pub fn cli_name(path: &str) -> String {
    std::path::Path::new(path)
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or(path)
        .to_string()
}
