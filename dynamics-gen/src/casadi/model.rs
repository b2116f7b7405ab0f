//! The dynamics terms of a description, built and differentiated by CasADi.
//!
//! Two formulations ([`Inputs`]). The split one (as ours: parameters are fields of the
//! system): inputs `q1` (N), `q2`, `q1dot` (N), `q2dot`, and the physical parameters `p`
//! (declaration order), `h = (d(M qd)/dq) qd - d(1/2 qd' M qd)/dq + dF/dq` by CasADi's
//! jacobians. The textbook one: inputs `q = (q1, q2)` and `qd = (q1dot, q2dot)` only, the
//! parameters folded in, and the two derivatives of scalars by CasADi's `gradient`. Outputs:
//! [`OUTPUT_NAMES`], all dense and column-major.

use super::{CasadiError, Function, Sx};
use crate::desc::{Ast, Axis, BinOp, BodyFrame, Description, Func, Inertia};
use std::collections::HashMap;
use std::time::{Duration, Instant};

/// Names of the outputs, in order: `M11, M12, M22, h1, h2, B, A, F, E`.
pub const OUTPUT_NAMES: [&str; 9] = [
    "m11",
    "m12",
    "m22",
    "h1",
    "h2",
    "b",
    "a",
    "potential",
    "energy",
];

/// Numeric values of every term at one state (matrices column-major).
#[derive(Debug, Clone, PartialEq)]
pub struct CasadiTerms {
    /// `M11`, n x n, column-major (symmetric, so row-major too).
    pub m11: Vec<f64>,
    /// `M12`, n.
    pub m12: Vec<f64>,
    /// `M22`.
    pub m22: f64,
    /// `h1`, n.
    pub h1: Vec<f64>,
    /// `h2`.
    pub h2: f64,
    /// `B = (M11 - M12 M12' / M22)^-1`, n x n, column-major (symmetric).
    pub b: Vec<f64>,
    /// `A = B (M12 h2 - M22 h1) / M22`, n.
    pub a: Vec<f64>,
    /// The potential energy `F`.
    pub potential: f64,
    /// The total energy `E = 1/2 qd' M qd + F`.
    pub energy: f64,
}

impl CasadiTerms {
    /// Assembles the terms from the function's outputs, in [`OUTPUT_NAMES`] order.
    pub fn from_outputs(mut out: Vec<Vec<f64>>) -> CasadiTerms {
        let mut take = |i: usize| std::mem::take(&mut out[i]);
        CasadiTerms {
            m11: take(0),
            m12: take(1),
            m22: take(2)[0],
            h1: take(3),
            h2: take(4)[0],
            b: take(5),
            a: take(6),
            potential: take(7)[0],
            energy: take(8)[0],
        }
    }
}

/// The inputs of a model's function.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Inputs {
    /// `q1, q2, q1dot, q2dot, p`.
    Split,
    /// `q, qd` (`q = (q1, q2)`), the parameters folded in.
    Textbook,
}

/// A description's dynamics as CasADi expressions, and the CasADi function (with CSE) of them.
pub struct CasadiModel {
    /// Number of active coordinates.
    pub n: usize,
    /// Parameter names and default values, in input order.
    pub params: Vec<(String, f64)>,
    /// Which inputs the function takes.
    pub layout: Inputs,
    /// Symbolic inputs: `q1, q2, q1dot, q2dot, p` ([`Inputs::Split`]) or `q, qd`.
    pub inputs: Vec<Sx>,
    /// Outputs in [`OUTPUT_NAMES`] order.
    pub outputs: [Sx; 9],
    /// `name(inputs) -> outputs`, built with the `cse` option.
    pub function: Function,
    /// Wall-clock time to build the expressions (with CasADi's jacobians), and to make the
    /// `Function` (with `cse`) of them.
    pub timings: CasadiTimings,
}

/// Where the time of [`CasadiModel::new`] went.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct CasadiTimings {
    /// Building the expressions, with CasADi's jacobians.
    pub build: Duration,
    /// Making the `Function` of them (with `cse`).
    pub function: Duration,
}

struct Lowering<'a> {
    desc: &'a Description,
    names: HashMap<String, Sx>,
    lumped: HashMap<&'a str, &'a Ast>,
    in_progress: Vec<String>,
}

impl<'a> Lowering<'a> {
    fn ident(&mut self, name: &str) -> Result<Sx, CasadiError> {
        if let Some(x) = self.names.get(name) {
            return Ok(x.clone());
        }
        if let Some(ast) = self.lumped.get(name).copied() {
            if self.in_progress.iter().any(|n| n == name) {
                return Err(CasadiError::Model(format!(
                    "{}: lumped parameter `{name}` is defined in terms of itself",
                    self.desc.path
                )));
            }
            self.in_progress.push(name.to_string());
            let x = self.lower(ast)?;
            self.in_progress.pop();
            self.names.insert(name.to_string(), x.clone());
            return Ok(x);
        }
        if name == "pi" {
            return Sx::constant(std::f64::consts::PI);
        }
        Err(CasadiError::Model(format!(
            "{}: unknown identifier `{name}`",
            self.desc.path
        )))
    }

    /// A column vector of expressions.
    fn column(&mut self, asts: &[Ast]) -> Result<Sx, CasadiError> {
        let v = asts
            .iter()
            .map(|a| self.lower(a))
            .collect::<Result<Vec<_>, _>>()?;
        Sx::vertcat(&v.iter().collect::<Vec<_>>())
    }

    fn lower(&mut self, ast: &Ast) -> Result<Sx, CasadiError> {
        match ast {
            Ast::Num { text, .. } => {
                let v: f64 = text.parse().map_err(|_| {
                    CasadiError::Model(format!("{}: `{text}` is not a number", self.desc.path))
                })?;
                Sx::constant(v)
            }
            Ast::Ident { name, .. } => self.ident(name),
            Ast::Neg { arg, .. } => self.lower(arg)?.neg(),
            Ast::Binary { op, lhs, rhs, .. } => {
                let (a, b) = (self.lower(lhs)?, self.lower(rhs)?);
                match op {
                    BinOp::Add => a.add(&b),
                    BinOp::Sub => a.sub(&b),
                    BinOp::Mul => a.mul(&b),
                    BinOp::Div => a.div(&b),
                    BinOp::Pow => a.pow(&b),
                }
            }
            Ast::Call { func, arg, .. } => {
                let x = self.lower(arg)?;
                match func {
                    Func::Sin => x.sin(),
                    Func::Cos => x.cos(),
                    Func::Tan => x.tan(),
                    Func::Sqrt => x.sqrt(),
                    Func::Exp => x.exp(),
                    Func::Ln => x.ln(),
                }
            }
        }
    }
}

/// The rows `rows` and columns `cols` of `x`, as a new matrix.
fn block(
    x: &Sx,
    rows: std::ops::Range<usize>,
    cols: std::ops::Range<usize>,
) -> Result<Sx, CasadiError> {
    let mut row_parts = Vec::new();
    for i in rows {
        let elems = cols
            .clone()
            .map(|j| x.get(i, j))
            .collect::<Result<Vec<_>, _>>()?;
        row_parts.push(Sx::horzcat(&elems.iter().collect::<Vec<_>>())?);
    }
    Sx::vertcat(&row_parts.iter().collect::<Vec<_>>())
}

impl CasadiModel {
    /// Builds every term of `desc`, with the parameters as the input `p`; `name` names the
    /// CasADi function (and its generated C).
    pub fn new(desc: &Description, name: &str) -> Result<CasadiModel, CasadiError> {
        CasadiModel::build(desc, name, None, Inputs::Split)
    }

    /// The textbook formulation: a function of `(q, qd)` alone with the parameters fixed to
    /// `values` (declaration order), `h` with CasADi's `gradient` (see the module docs).
    pub fn textbook(
        desc: &Description,
        name: &str,
        values: &[f64],
    ) -> Result<CasadiModel, CasadiError> {
        check_values(desc, values)?;
        CasadiModel::build(desc, name, Some(values), Inputs::Textbook)
    }

    /// Like [`CasadiModel::new`], but with the parameters fixed to `values` (declaration
    /// order) as constants, so CasADi folds them; the input `p` is still there, unused.
    pub fn with_fixed_params(
        desc: &Description,
        name: &str,
        values: &[f64],
    ) -> Result<CasadiModel, CasadiError> {
        check_values(desc, values)?;
        CasadiModel::build(desc, name, Some(values), Inputs::Split)
    }

    fn build(
        desc: &Description,
        name: &str,
        fixed: Option<&[f64]>,
        layout: Inputs,
    ) -> Result<CasadiModel, CasadiError> {
        if let Some(u) = &desc.urdf {
            // CasADi takes a URDF through its equivalent [[body]] description.
            let text = u.equivalent(desc);
            let equivalent = crate::desc::parse(&desc.path, &text)
                .map_err(|e| CasadiError::Model(format!("{}: {e}", desc.path)))?;
            return CasadiModel::build(&equivalent, name, fixed, layout);
        }
        let n = desc.active.len();
        let t0 = Instant::now();
        let p = Sx::sym("p", desc.params.len(), 1)?;
        let (inputs, q, qd) = match layout {
            Inputs::Split => {
                let q1 = Sx::sym("q1", n, 1)?;
                let q2 = Sx::sym(&desc.passive.value, 1, 1)?;
                let q1dot = Sx::sym("q1dot", n, 1)?;
                let q2dot = Sx::sym("q2dot", 1, 1)?;
                let q = Sx::vertcat(&[&q1, &q2])?;
                let qd = Sx::vertcat(&[&q1dot, &q2dot])?;
                (vec![q1, q2, q1dot, q2dot, p.clone()], q, qd)
            }
            Inputs::Textbook => {
                let q = Sx::sym("q", n + 1, 1)?;
                let qd = Sx::sym("qd", n + 1, 1)?;
                (vec![q.clone(), qd.clone()], q, qd)
            }
        };

        let mut names = HashMap::new();
        for (i, c) in desc.active.iter().enumerate() {
            names.insert(c.value.clone(), q.get(i, 0)?);
        }
        names.insert(desc.passive.value.clone(), q.get(n, 0)?);
        for (k, param) in desc.params.iter().enumerate() {
            let x = match fixed {
                Some(values) => Sx::constant(values[k])?,
                None => p.get(k, 0)?,
            };
            names.insert(param.name.value.clone(), x);
        }
        let mut low = Lowering {
            desc,
            names,
            lumped: desc
                .lumped
                .iter()
                .map(|l| (l.name.value.as_str(), &l.expr))
                .collect(),
            in_progress: Vec::new(),
        };

        let mut gravity = Vec::new();
        let m = match &desc.inertia {
            Inertia::Blocks {
                m11,
                m11_full,
                m12,
                m22,
                ..
            } => {
                // Upper triangle (i <= j) as written; the lower one mirrors it.
                let upper = |i: usize, j: usize| -> &Ast {
                    if *m11_full {
                        &m11[i][j]
                    } else {
                        &m11[i][j - i]
                    }
                };
                let mut rows = Vec::with_capacity(n + 1);
                for i in 0..=n {
                    let mut row = Vec::with_capacity(n + 1);
                    for j in 0..=n {
                        let ast = match (i.min(j), i.max(j)) {
                            (a, b) if b < n => upper(a, b),
                            (a, _) if a < n => &m12[a],
                            _ => m22,
                        };
                        row.push(low.lower(ast)?);
                    }
                    rows.push(Sx::horzcat(&row.iter().collect::<Vec<_>>())?);
                }
                Sx::vertcat(&rows.iter().collect::<Vec<_>>())?
            }
            Inertia::Bodies {
                point_masses,
                bodies,
            } => {
                let mut m = Sx::zeros(n + 1, n + 1)?;
                let mut gravity_terms = Vec::new();
                for pm in point_masses {
                    let mass = low.lower(&pm.mass)?;
                    let pos = low.column(&pm.position)?;
                    let j = pos.jacobian(&q)?;
                    m = m.add(&mass.mul(&j.t()?.mtimes(&j)?)?)?;
                    gravity_terms.push((mass, pos));
                }
                for b in bodies {
                    let mass = low.lower(&b.mass)?;
                    let com = low.column(&b.com)?;
                    let j = com.jacobian(&q)?;
                    m = m.add(&mass.mul(&j.t()?.mtimes(&j)?)?)?;
                    m = m.add(&rotational(&mut low, &b.frame, &q, &qd)?)?;
                    gravity_terms.push((mass, com));
                }
                gravity = gravity_terms;
                m
            }
        };
        let mut f = match &desc.potential.f {
            Some(f) => low.lower(f)?,
            None => Sx::constant(0.0)?,
        };
        if let Some(gv) = &desc.potential.gravity {
            let gv = low.column(&gv.value)?;
            for (mass, pos) in &gravity {
                f = f.sub(&mass.mul(&gv.t()?.mtimes(pos)?)?)?;
            }
        }

        let mqd = m.mtimes(&qd)?;
        let kinetic = Sx::constant(0.5)?.mul(&qd.t()?.mtimes(&mqd)?)?;
        let grad = |x: &Sx| match layout {
            Inputs::Split => x.jacobian(&q)?.t(),
            Inputs::Textbook => x.gradient(&q),
        };
        let h = mqd
            .jacobian(&q)?
            .mtimes(&qd)?
            .sub(&grad(&kinetic)?)?
            .add(&grad(&f)?)?;

        let m11 = block(&m, 0..n, 0..n)?;
        let m12 = block(&m, 0..n, n..n + 1)?;
        let m22 = m.get(n, n)?;
        let h1 = block(&h, 0..n, 0..1)?;
        let h2 = h.get(n, 0)?;
        let schur = m11.sub(&m12.mtimes(&m12.t()?)?.div(&m22)?)?;
        let b = schur.inv()?;
        let a = b.mtimes(&m12.mul(&h2)?.sub(&h1.mul(&m22)?)?)?.div(&m22)?;
        let energy = kinetic.add(&f)?;

        let outputs = [m11, m12, m22, h1, h2, b, a, f, energy].map(|x| x.densify());
        let [m11, m12, m22, h1, h2, b, a, f, energy] = outputs;
        let outputs = [m11?, m12?, m22?, h1?, h2?, b?, a?, f?, energy?];
        let t1 = Instant::now();
        let function = Function::new(
            name,
            &inputs.iter().collect::<Vec<_>>(),
            &outputs.iter().collect::<Vec<_>>(),
            true,
        )?;
        let timings = CasadiTimings {
            build: t1 - t0,
            function: t1.elapsed(),
        };
        Ok(CasadiModel {
            timings,
            n,
            layout,
            params: desc
                .params
                .iter()
                .map(|p| (p.name.value.clone(), p.value.value))
                .collect(),
            inputs,
            outputs,
            function,
        })
    }

    /// The parameters' default values, in input order.
    pub fn default_params(&self) -> Vec<f64> {
        self.params.iter().map(|(_, v)| *v).collect()
    }

    /// Every term at one state, with the parameters `params` (CasADi's own evaluation; the
    /// textbook formulation ignores them, its parameters are folded in).
    pub fn terms_with(
        &self,
        params: &[f64],
        q1: &[f64],
        q2: f64,
        q1dot: &[f64],
        q2dot: f64,
    ) -> Result<CasadiTerms, CasadiError> {
        let out = match self.layout {
            Inputs::Split => self.function.eval(&[q1, &[q2], q1dot, &[q2dot], params])?,
            Inputs::Textbook => {
                let q: Vec<f64> = q1.iter().copied().chain([q2]).collect();
                let qd: Vec<f64> = q1dot.iter().copied().chain([q2dot]).collect();
                self.function.eval(&[&q, &qd])?
            }
        };
        Ok(CasadiTerms::from_outputs(out))
    }

    /// Every term at one state, with the default parameters.
    pub fn terms(
        &self,
        q1: &[f64],
        q2: f64,
        q1dot: &[f64],
        q2dot: f64,
    ) -> Result<CasadiTerms, CasadiError> {
        self.terms_with(&self.default_params(), q1, q2, q1dot, q2dot)
    }
}

fn check_values(desc: &Description, values: &[f64]) -> Result<(), CasadiError> {
    if values.len() != desc.params.len() {
        return Err(CasadiError::Model(format!(
            "{}: {} parameter values given, the description declares {}",
            desc.path,
            values.len(),
            desc.params.len()
        )));
    }
    Ok(())
}

/// A body's rotational part of `M`, derived differently from the symbolic core: the
/// world-frame angular velocity `sum_k (R_1 .. R_{k-1} e_k) dtheta_k/dt` of the elementary
/// rotations, `Jw` its jacobian in `qd`, and `Jw' R I R' Jw`.
fn rotational(low: &mut Lowering, frame: &BodyFrame, q: &Sx, qd: &Sx) -> Result<Sx, CasadiError> {
    match frame {
        BodyFrame::Planar { angle, inertia } => {
            let jw = low.lower(angle)?.jacobian(q)?;
            low.lower(inertia)?.mul(&jw.t()?.mtimes(&jw)?)
        }
        BodyFrame::Spatial {
            rotation, inertia, ..
        } => {
            let (zero, one) = (Sx::constant(0.0)?, Sx::constant(1.0)?);
            let mat = |rows: [[&Sx; 3]; 3]| -> Result<Sx, CasadiError> {
                let r = rows
                    .iter()
                    .map(|r| Sx::horzcat(r))
                    .collect::<Result<Vec<_>, _>>()?;
                Sx::vertcat(&r.iter().collect::<Vec<_>>())
            };
            let mut r = mat([
                [&one, &zero, &zero],
                [&zero, &one, &zero],
                [&zero, &zero, &one],
            ])?;
            let mut omega = Sx::zeros(3, 1)?;
            for (axis, angle) in rotation {
                let th = low.lower(angle)?;
                let rate = th.jacobian(q)?.mtimes(qd)?;
                let e = match axis {
                    Axis::X => Sx::vertcat(&[&one, &zero, &zero])?,
                    Axis::Y => Sx::vertcat(&[&zero, &one, &zero])?,
                    Axis::Z => Sx::vertcat(&[&zero, &zero, &one])?,
                };
                omega = omega.add(&r.mtimes(&e)?.mul(&rate)?)?;
                let (c, s) = (th.cos()?, th.sin()?);
                let ns = s.neg()?;
                let step = match axis {
                    Axis::X => mat([[&one, &zero, &zero], [&zero, &c, &ns], [&zero, &s, &c]])?,
                    Axis::Y => mat([[&c, &zero, &s], [&zero, &one, &zero], [&ns, &zero, &c]])?,
                    Axis::Z => mat([[&c, &ns, &zero], [&s, &c, &zero], [&zero, &zero, &one]])?,
                };
                r = r.mtimes(&step)?;
            }
            let rows = inertia
                .iter()
                .map(|row| {
                    let row = row
                        .iter()
                        .map(|a| low.lower(a))
                        .collect::<Result<Vec<_>, _>>()?;
                    Sx::horzcat(&row.iter().collect::<Vec<_>>())
                })
                .collect::<Result<Vec<_>, CasadiError>>()?;
            let i_body = Sx::vertcat(&rows.iter().collect::<Vec<_>>())?;
            let i_world = r.mtimes(&i_body)?.mtimes(&r.t()?)?;
            let jw = omega.jacobian(qd)?;
            jw.t()?.mtimes(&i_world)?.mtimes(&jw)
        }
    }
}
