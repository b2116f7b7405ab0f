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
mod partition;
mod rng;

use checks::{check_bodies, check_symmetric};
pub use evaluate::Evaluated;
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
    /// Where the table's checks point: the header, `upright` and `energy_target`.
    pub spans: ControlSpans,
    /// The file says why `energy_target` is not `F(upright)`.
    pub energy_target_differs: bool,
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

struct Lowerer<'a> {
    path: &'a str,
    text: &'a str,
    graph: Graph,
    names: HashMap<String, Id>,
}

impl Lowerer<'_> {
    fn err(
        &self,
        kind: ErrorKind,
        span: Span,
        msg: impl Into<String>,
        hint: impl Into<String>,
    ) -> DescError {
        DescError::new(kind, self.path, self.text, span, msg, hint)
    }

    /// Lowers `ast`; a constant that comes out infinite or NaN (`0^-1`, `1e400`) is an error.
    fn lower(&mut self, ast: &Ast) -> Result<Id, DescError> {
        let id = self.lower_unchecked(ast)?;
        match self.graph.as_num(id) {
            Some(n) if !n.to_f64().is_finite() => Err(self.err(
                ErrorKind::InvalidValue,
                ast.span(),
                format!("this constant evaluates to {}", n.to_f64()),
                "write an expression with a finite value",
            )),
            _ => Ok(id),
        }
    }

    fn lower_unchecked(&mut self, ast: &Ast) -> Result<Id, DescError> {
        Ok(match ast {
            Ast::Num { text, span } => {
                let n = Num::parse(text).ok_or_else(|| {
                    self.err(
                        ErrorKind::Syntax,
                        *span,
                        format!("`{text}` is not a number"),
                        "write a decimal such as 0.5 or 1e-3",
                    )
                })?;
                self.graph.num(n)
            }
            Ast::Ident { name, span } => {
                if name == "pi" {
                    self.graph.pi()
                } else {
                    *self.names.get(name).ok_or_else(|| {
                        self.err(
                            ErrorKind::UnknownIdentifier,
                            *span,
                            format!("unknown identifier `{name}`"),
                            "declare it under [parameters], [lumped] or [coordinates]",
                        )
                    })?
                }
            }
            Ast::Neg { arg, .. } => {
                let a = self.lower(arg)?;
                self.graph.neg(a)
            }
            Ast::Binary { op, lhs, rhs, .. } => {
                let a = self.lower(lhs)?;
                let b = self.lower(rhs)?;
                match op {
                    BinOp::Add => self.graph.add(a, b),
                    BinOp::Sub => self.graph.sub(a, b),
                    BinOp::Mul => self.graph.mul(a, b),
                    BinOp::Div => {
                        if self.graph.as_num(b) == Some(Num::ZERO) {
                            return Err(self.err(
                                ErrorKind::InvalidValue,
                                rhs.span(),
                                "division by zero",
                                "divide by a nonzero expression",
                            ));
                        }
                        self.graph.div(a, b)
                    }
                    BinOp::Pow => {
                        let e = self.graph.as_num(b).ok_or_else(|| {
                            self.err(
                                ErrorKind::InvalidValue,
                                rhs.span(),
                                "the exponent of `^` must be a constant number",
                                "write exp(b * ln(a)) for a variable exponent",
                            )
                        })?;
                        self.graph.pow(a, e)
                    }
                }
            }
            Ast::Call { func, arg, .. } => {
                let a = self.lower(arg)?;
                self.graph.call(*func, a)
            }
        })
    }
}

/// Parses and lowers a description file's text.
pub fn load(path: &str, text: &str) -> Result<Model, DescError> {
    let desc = desc::parse(path, text)?;
    Model::from_description(&desc)
}

/// The explicit blocks of `M`, lowered, with the span of each entry's source.
#[derive(Debug, Clone, PartialEq)]
pub struct Blocks {
    /// The full symmetric `M`, coordinates ordered `[q1.., q2]`, in normal form.
    pub m: Vec<Vec<Id>>,
    /// Where each entry of `m` is written (a lower-triangle entry given only by symmetry
    /// points at its upper counterpart).
    pub spans: Vec<Vec<Span>>,
}

/// A system lowered into the graph, before its dynamics are derived: what [`Model::derive`]
/// takes. [`lower`] makes it from a description; other sources (URDF) may add bodies and
/// parameters to it directly, creating their symbols in `graph`.
#[derive(Debug, Clone)]
pub struct Lowered {
    /// The graph holding every expression below; new bodies add theirs to it.
    pub graph: Graph,
    /// The description file, as given (errors name it).
    pub path: String,
    /// The description's text (errors point into it).
    pub text: String,
    /// See [`Model::type_name`].
    pub type_name: String,
    /// See [`Model::cli_name`].
    pub cli_name: String,
    /// See [`Model::doc`].
    pub doc: String,
    /// See [`Model::source`].
    pub source: String,
    /// See [`Model::q1`].
    pub q1: Vec<Sym>,
    /// See [`Model::q2`].
    pub q2: Sym,
    /// See [`Model::q1dot`].
    pub q1dot: Vec<Sym>,
    /// See [`Model::q2dot`].
    pub q2dot: Sym,
    /// See [`Model::params`].
    pub params: Vec<ParamDef>,
    /// See [`Model::lumped`].
    pub lumped: Vec<LumpedDef>,
    /// `M` given as blocks; exclusive with `bodies`.
    pub blocks: Option<Blocks>,
    /// Point masses and rigid bodies, all planar or all spatial.
    pub bodies: Vec<RigidBody>,
    /// An explicit potential `F` and its span.
    pub potential: Option<(Id, Span)>,
    /// Uniform gravity (world frame) and its span: adds `-sum m g . com` over `bodies`.
    pub gravity: Option<(Vec<Id>, Span)>,
    /// Span of the `[potential]` header.
    pub potential_span: Span,
    /// See [`Model::control`].
    pub control: Option<ControlDef>,
    /// Damping per coordinate (see [`Model::damping`]).
    pub damping: Vec<Id>,
    /// Friction per coordinate (see [`Model::friction`]).
    pub friction: Vec<Id>,
    /// Where each coordinate's damping and friction are given (the default span when
    /// neither is).
    pub dissipation_spans: Vec<Span>,
    /// See [`Model::overridden`].
    pub overridden: Vec<String>,
}

/// Lowers a parsed description into the graph (no derivation yet).
pub fn lower(desc: &Description) -> Result<Lowered, DescError> {
    let mut lw = Lowerer {
        path: &desc.path,
        text: &desc.text,
        graph: Graph::new(),
        names: HashMap::new(),
    };
    let mut params = Vec::new();
    for p in &desc.params {
        let (sym, id) = lw.graph.symbol(&p.name.value);
        lw.names.insert(p.name.value.clone(), id);
        params.push(ParamDef {
            sym,
            name: p.name.value.clone(),
            value: p.value.value,
            unit: p.unit.value.clone(),
        });
    }
    let mut lumped = Vec::new();
    for l in &desc.lumped {
        let def = lw.lower(&l.expr)?;
        let (sym, id) = lw.graph.symbol(&l.name.value);
        lw.names.insert(l.name.value.clone(), id);
        lumped.push(LumpedDef {
            sym,
            name: l.name.value.clone(),
            def,
        });
    }
    let coord = |lw: &mut Lowerer, name: &str| {
        let (s, id) = lw.graph.symbol(name);
        lw.names.insert(name.to_string(), id);
        s
    };
    let q1: Vec<Sym> = desc
        .active
        .iter()
        .map(|a| coord(&mut lw, &a.value))
        .collect();
    let q2 = coord(&mut lw, &desc.passive.value);
    let q1dot: Vec<Sym> = desc
        .active
        .iter()
        .map(|a| lw.graph.symbol(&format!("{}_dot", a.value)).0)
        .collect();
    let q2dot = lw.graph.symbol(&format!("{}_dot", desc.passive.value)).0;
    let q: Vec<Sym> = q1.iter().copied().chain([q2]).collect();

    let (blocks, mut bodies) = match &desc.inertia {
        Inertia::Blocks { .. } => (Some(lower_blocks(&mut lw, desc, &q)?), Vec::new()),
        Inertia::Bodies {
            point_masses,
            bodies,
        } => (None, lower_bodies(&mut lw, point_masses, bodies)?),
    };
    // A URDF's links, through its symbolic forward kinematics (crate::urdf).
    let urdf_gravity = desc.urdf.as_ref().map(|u| {
        let q_ids: Vec<Id> = q.iter().map(|&s| lw.graph.sym(s)).collect();
        bodies.extend(u.bodies(&mut lw.graph, &q_ids, &lw.names));
        (u.gravity(&mut lw.graph), u.span)
    });
    let potential = match &desc.potential.f {
        Some(f) => Some((lw.lower(f)?, f.span())),
        None => None,
    };
    let gravity = match &desc.potential.gravity {
        None if urdf_gravity.is_some() => urdf_gravity,
        Some(g) => Some((
            g.value
                .iter()
                .map(|a| lw.lower(a))
                .collect::<Result<_, _>>()?,
            g.span,
        )),
        None => None,
    };
    let control = match &desc.control {
        Some(c) => Some(ControlDef {
            upright: c.upright.value.clone(),
            energy_target: c.energy_target.as_ref().map(|e| lw.lower(e)).transpose()?,
            initial_state: c.initial_state.as_ref().map(|x| x.value.clone()),
            gains: c.gains.as_ref().map(|g| {
                (
                    g.kp.value.clone(),
                    g.kd.value.clone(),
                    g.kc.value.clone(),
                    g.ke.value,
                )
            }),
            switch: [&c.switch_energy, &c.switch_angle, &c.switch_q1]
                .map(|x| x.as_ref().map(|x| x.value)),
            lqr_q: c.lqr_q.as_ref().map(|x| x.value.clone()),
            lqr_r: c.lqr_r.as_ref().map(|x| x.value.clone()),
            torque_limit: c.torque_limit.as_ref().map(|x| x.value),
            equilibrium_tolerance: c.equilibrium_tolerance.as_ref().map(|x| x.value),
            spans: ControlSpans {
                header: c.span,
                upright: c.upright.span,
                energy_target: c.energy_target.as_ref().map(|e| e.span()),
            },
            energy_target_differs: c.energy_target_differs.is_some(),
        }),
        None => None,
    };
    let n = q.len();
    let zero = lw.graph.num(Num::ZERO);
    let (mut damping, mut friction) = (vec![zero; n], vec![zero; n]);
    let mut dissipation_spans = vec![Span::default(); n];
    for d in &desc.dissipation {
        if let Some(e) = &d.damping {
            damping[d.coord] = lw.lower(e)?;
        }
        if let Some(e) = &d.friction {
            friction[d.coord] = lw.lower(e)?;
        }
        dissipation_spans[d.coord] = d.span;
    }
    Ok(Lowered {
        damping,
        friction,
        dissipation_spans,
        overridden: desc.overridden.clone(),
        graph: lw.graph,
        path: desc.path.clone(),
        text: desc.text.clone(),
        type_name: desc.name.value.clone(),
        cli_name: cli_name(&desc.path),
        doc: desc.doc.value.clone(),
        source: desc.source.value.clone(),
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
        potential_span: desc.potential.span,
        control,
    })
}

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
        let n = self.m.len();
        let flat: Vec<Id> = self.m.iter().flatten().copied().collect();
        let vals = self.graph.eval_many(&flat, v);
        DMatrix::from_row_slice(n, n, &vals)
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
        for _ in 0..SAMPLES {
            let q = self.random_state(&mut rng, &mut v);
            let m = self.eval_m(&v);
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
        for _ in 0..SAMPLES / 4 {
            self.random_state(&mut rng, &mut v);
            for &(id, span) in &exprs {
                let a = self.graph.eval(id, &v);
                v[q2] += 2.0 * std::f64::consts::PI;
                let b = self.graph.eval(id, &v);
                v[q2] -= 2.0 * std::f64::consts::PI;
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

/// Builds the full, symmetric `M` from its blocks, in normal form, and the span of each
/// entry's source.
fn lower_blocks(lw: &mut Lowerer, desc: &Description, q: &[Sym]) -> Result<Blocks, DescError> {
    let n = q.len();
    let na = n - 1;
    let Inertia::Blocks {
        m11,
        m11_full,
        m12,
        m22,
        span,
    } = &desc.inertia
    else {
        unreachable!("lower_blocks is called for blocks only")
    };
    let mut m = vec![vec![Id(0); n]; n];
    let mut spans = vec![vec![*span; n]; n];
    for (i, row) in m11.iter().enumerate() {
        let start = if *m11_full { 0 } else { i };
        for (k, ast) in row.iter().enumerate() {
            let j = start + k;
            let id = lw.lower(ast)?;
            let id = lw.graph.expand(id);
            if *m11_full && j < i {
                check_symmetric(lw, m[j][i], id, ast.span(), "M11", i, j)?;
                continue;
            }
            m[i][j] = id;
            m[j][i] = id;
            spans[i][j] = ast.span();
            spans[j][i] = ast.span();
        }
    }
    for (i, ast) in m12.iter().enumerate() {
        let id = lw.lower(ast)?;
        let id = lw.graph.expand(id);
        m[i][na] = id;
        m[na][i] = id;
        spans[i][na] = ast.span();
        spans[na][i] = ast.span();
    }
    let id = lw.lower(m22)?;
    m[na][na] = lw.graph.expand(id);
    spans[na][na] = m22.span();
    Ok(Blocks { m, spans })
}

/// Point masses and bodies as [`RigidBody`]s (point masses first, each list in file order).
fn lower_bodies(
    lw: &mut Lowerer,
    point_masses: &[desc::PointMass],
    bodies: &[desc::Body],
) -> Result<Vec<RigidBody>, DescError> {
    let mut out = Vec::new();
    for (k, pm) in point_masses.iter().enumerate() {
        out.push(RigidBody {
            name: format!("point mass {}", k + 1),
            mass: lw.lower(&pm.mass)?,
            com: pm
                .position
                .iter()
                .map(|p| lw.lower(p))
                .collect::<Result<_, _>>()?,
            frame: Frame::Point,
            span: pm.span,
        });
    }
    for (k, b) in bodies.iter().enumerate() {
        let frame = match &b.frame {
            BodyFrame::Planar { angle, inertia } => Frame::Planar {
                angle: lw.lower(angle)?,
                inertia: lw.lower(inertia)?,
            },
            BodyFrame::Spatial {
                rotation,
                inertia,
                inertia_full,
                ..
            } => {
                let mut r = body::identity(&mut lw.graph);
                for (axis, angle) in rotation {
                    let a = lw.lower(angle)?;
                    let e = body::rotation_about(&mut lw.graph, *axis, a);
                    r = body::mat_mul(&mut lw.graph, &r, &e);
                }
                let mut i3 = [[Id(0); 3]; 3];
                for i in 0..3 {
                    for j in 0..3 {
                        let id = lw.lower(&inertia[i][j])?;
                        i3[i][j] = lw.graph.expand(id);
                    }
                }
                if *inertia_full {
                    for i in 0..3 {
                        for j in 0..i {
                            check_symmetric(
                                lw,
                                i3[j][i],
                                i3[i][j],
                                inertia[i][j].span(),
                                "the inertia",
                                i,
                                j,
                            )?;
                        }
                    }
                }
                Frame::Spatial {
                    rotation: r,
                    inertia: i3,
                }
            }
        };
        out.push(RigidBody {
            name: format!("body {}", k + 1),
            mass: lw.lower(&b.mass)?,
            com: b
                .com
                .iter()
                .map(|p| lw.lower(p))
                .collect::<Result<_, _>>()?,
            frame,
            span: b.span,
        });
    }
    Ok(out)
}
