//! Lowering a description into the graph: parameters, blocks of `M`, bodies, the potential
//! and the `[control]` table, before the dynamics are derived ([`super::Model::derive`]).

use super::*;

pub(super) struct Lowerer<'a> {
    pub(super) path: &'a str,
    pub(super) text: &'a str,
    pub(super) graph: Graph,
    pub(super) names: HashMap<String, Id>,
}

impl Lowerer<'_> {
    pub(super) fn err(
        &self,
        kind: ErrorKind,
        span: Span,
        msg: impl Into<String>,
        hint: impl Into<String>,
    ) -> DescError {
        DescError::new(kind, self.path, self.text, span, msg, hint)
    }

    /// Lowers `ast`; a constant that comes out infinite or NaN (`0^-1`, `1e400`) is an error.
    pub(super) fn lower(&mut self, ast: &Ast) -> Result<Id, DescError> {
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

    pub(super) fn lower_unchecked(&mut self, ast: &Ast) -> Result<Id, DescError> {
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
            swing_law: c.swing_law.as_ref().map(|x| x.value),
            spong: c.spong.as_ref().map(|s| SpongDef {
                kp: s.kp.value.clone(),
                kd: s.kd.value.clone(),
                ke: s.ke.value.clone(),
                sat: s.sat.as_ref().map_or(f64::INFINITY, |x| x.value),
            }),
            spans: ControlSpans {
                header: c.span,
                upright: c.upright.span,
                energy_target: c.energy_target.as_ref().map(|e| e.span()),
            },
            energy_target_differs: c.energy_target_differs.is_some(),
            rig: desc.rig.as_ref().map(|r| r.words.clone()),
            travel: desc.travel.clone(),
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
