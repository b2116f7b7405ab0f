//! A description run with no generated code: the symbolic model compiled once into a tape
//! (the DAG in topological order, each node reading earlier slots) and interpreted at every
//! call, behind [`dynamics_api::System`]. What the command line uses for a description file
//! given in place of a built-in system name, so that a first look needs no build.
//!
//! Several times slower than the generated code (no common-subexpression elimination across
//! terms beyond the DAG's sharing, no hoisting, one allocation per call); the cost is measured
//! when the file is loaded and said by [`System::evaluation`].

use crate::desc::Func;
use crate::expr::{Graph, Id, Node, Sym};
use crate::model::Model;
use dynamics_api::{
    DefaultGains, Defaults, Dissipation, Drawing, Linearization, Matrix, ParamInfo, Point,
    PointInfo, PointKind, Start, System, SystemInfo, Terms, Vector, Visitor,
};
use nalgebra::{DMatrix, DVector};
use std::collections::HashMap;
use std::sync::Arc;
use std::time::Instant;

/// Most active coordinates an interpreted system may have (each count is one more copy of
/// the interpreter in the binary; the command line, which erases it, is compiled per count up
/// to `dynamics_api::AnySystem::MAX_ACTIVE` anyway).
pub const MAX_ACTIVE: usize = 3;

/// One instruction of a tape: the value of one node from earlier slots.
#[derive(Debug, Clone)]
enum Op {
    Const(f64),
    /// A symbol's value, by symbol index.
    Sym(usize),
    Add(Box<[(usize, f64)]>, f64),
    /// Bases with integer (`Ok`) or real (`Err`) exponents.
    Mul(Box<[(usize, Result<i32, f64>)]>),
    Call(Func, usize),
}

/// A compiled list of roots.
#[derive(Debug, Clone)]
struct Tape {
    ops: Vec<Op>,
    roots: Vec<usize>,
}

impl Tape {
    fn new(g: &Graph, roots: &[Id]) -> Tape {
        let order = g.topo(roots);
        let mut slot: HashMap<Id, usize> = HashMap::with_capacity(order.len());
        let mut ops = Vec::with_capacity(order.len());
        for id in order {
            let op = match g.node(id) {
                Node::Num(n) => Op::Const(n.to_f64()),
                Node::Pi => Op::Const(std::f64::consts::PI),
                Node::Sym(s) => Op::Sym(s.0 as usize),
                Node::Add(ts, c) => Op::Add(
                    ts.iter().map(|&(t, k)| (slot[&t], k.to_f64())).collect(),
                    c.to_f64(),
                ),
                Node::Mul(fs) => Op::Mul(
                    fs.iter()
                        .map(|&(b, e)| {
                            let exp = match e.as_int().and_then(|n| i32::try_from(n).ok()) {
                                Some(n) => Ok(n),
                                None => Err(e.to_f64()),
                            };
                            (slot[&b], exp)
                        })
                        .collect(),
                ),
                Node::Call(f, a) => Op::Call(*f, slot[a]),
            };
            slot.insert(id, ops.len());
            ops.push(op);
        }
        let roots = roots.iter().map(|r| slot[r]).collect();
        Tape { ops, roots }
    }

    /// The roots' values for the symbol values `values`.
    fn run(&self, values: &[f64]) -> Vec<f64> {
        let mut v: Vec<f64> = Vec::with_capacity(self.ops.len());
        for op in &self.ops {
            let x = match op {
                Op::Const(c) => *c,
                Op::Sym(s) => values.get(*s).copied().unwrap_or(f64::NAN),
                Op::Add(ts, c) => ts.iter().fold(*c, |acc, &(t, k)| acc + k * v[t]),
                Op::Mul(fs) => fs.iter().fold(1.0, |acc, &(b, e)| {
                    acc * match e {
                        Ok(n) => v[b].powi(n),
                        Err(r) => v[b].powf(r),
                    }
                }),
                Op::Call(f, a) => {
                    let x = v[*a];
                    match f {
                        Func::Sin => x.sin(),
                        Func::Cos => x.cos(),
                        Func::Tan => x.tan(),
                        Func::Sqrt => x.sqrt(),
                        Func::Exp => x.exp(),
                        Func::Ln => x.ln(),
                    }
                }
            };
            v.push(x);
        }
        self.roots.iter().map(|&r| v[r]).collect()
    }
}

/// What every parameter set of one model shares.
#[derive(Debug)]
struct Compiled {
    /// Symbol slots: coordinates, velocities, the accelerations of the Jacobian.
    q: Vec<Sym>,
    qd: Vec<Sym>,
    qdd: Vec<Sym>,
    n_symbols: usize,
    /// `m11, m12, m22, h1, h2, F, E, B, A` in the order of [`Terms`] (row-major matrices).
    terms: Tape,
    potential: Tape,
    /// `M` (full, row-major) and `h`.
    mh: Tape,
    /// `d(M qdd + h)_i / d(q, qd)_k`, row-major `(n, 2n)`.
    jac: Tape,
    /// Damping then friction per coordinate, of the parameters only.
    dissipation: Option<Tape>,
    points: Option<Tape>,
    /// Physical parameters and lumped definitions, to rebuild the symbol values.
    params: Vec<Sym>,
    lumped: Vec<(Sym, Tape)>,
    control: Option<crate::model::ControlDef>,
    energy_target: Option<Tape>,
    info: &'static SystemInfo,
    drawing: Option<&'static Drawing>,
    overridden: &'static [&'static str],
    /// Tape operations per `terms` call, and its time measured at load.
    ops: usize,
    seconds: f64,
}

/// A description's model behind [`System`], interpreted (see the module docs).
#[derive(Debug, Clone)]
pub struct Interpreted<const N: usize> {
    c: Arc<Compiled>,
    /// The physical parameters' values.
    params: Vec<f64>,
    /// Symbol values with the parameters and lumped parameters set.
    base: Vec<f64>,
    dissipation: Option<Dissipation<N>>,
}

fn leak_str(s: &str) -> &'static str {
    Box::leak(s.to_string().into_boxed_str())
}

fn leak<T>(v: Vec<T>) -> &'static [T] {
    Box::leak(v.into_boxed_slice())
}

impl<const N: usize> Interpreted<N> {
    /// Compiles `model` (which must have `N` active coordinates). Leaks the model's names
    /// for the `'static` [`SystemInfo`]: meant for one model per process (the command line).
    pub fn new(model: &Model) -> Option<Self> {
        if model.n_active() != N {
            return None;
        }
        let mut m = model.clone();
        let n = N + 1;
        let q = m.coords();
        let qd = m.velocities();
        let qdd: Vec<Sym> = (0..n)
            .map(|i| m.graph.symbol(&format!("__qdd_{i}")).0)
            .collect();
        let g = &mut m.graph;
        let mut jac = Vec::with_capacity(n * 2 * n);
        for i in 0..n {
            for &qk in &q {
                let mut items = Vec::new();
                for (j, &s) in qdd.iter().enumerate() {
                    let d = g.diff(model.m[i][j], qk);
                    let qj = g.sym(s);
                    items.push(g.mul(d, qj));
                }
                items.push(g.diff(model.h[i], qk));
                jac.push(g.sum(&items));
            }
            for &vk in &qd {
                jac.push(g.diff(model.h[i], vk));
            }
        }
        let na = N;
        let mut terms: Vec<Id> = Vec::new();
        terms.extend(
            (0..na)
                .flat_map(|i| (0..na).map(move |j| (i, j)))
                .map(|(i, j)| model.m[i][j]),
        );
        terms.extend((0..na).map(|i| model.m[i][na]));
        terms.push(model.m[na][na]);
        terms.extend_from_slice(&model.h);
        terms.push(model.f);
        terms.push(model.e);
        terms.extend(model.b.iter().flatten().copied());
        terms.extend_from_slice(&model.a);
        let mh: Vec<Id> = model.m.iter().flatten().chain(&model.h).copied().collect();
        let g = &m.graph;
        let points = model.drawing.as_ref().map(|d| {
            let roots: Vec<Id> = d
                .points
                .iter()
                .flat_map(|p| p.pos.iter().copied())
                .collect();
            Tape::new(g, &roots)
        });
        let dissipation = model.has_dissipation().then(|| {
            let roots: Vec<Id> = model
                .damping
                .iter()
                .chain(&model.friction)
                .copied()
                .collect();
            Tape::new(g, &roots)
        });
        let params_info: Vec<ParamInfo> = model
            .params
            .iter()
            .map(|p| ParamInfo {
                name: leak_str(&p.name),
                default: p.value,
                unit: leak_str(&p.unit),
            })
            .collect();
        let names = |s: &[Sym]| leak(s.iter().map(|&s| leak_str(g.name(s))).collect());
        let info: &'static SystemInfo = Box::leak(Box::new(SystemInfo {
            name: leak_str(&model.cli_name),
            type_name: leak_str(&model.type_name),
            doc: leak_str(&model.doc),
            source: leak_str(&model.source),
            active: names(&model.q1),
            passive: leak_str(g.name(model.q2)),
            params: leak(params_info),
        }));
        let drawing = model.drawing.as_ref().map(|d| {
            let d: &'static Drawing = Box::leak(Box::new(Drawing {
                dim: d.dim,
                points: leak(
                    d.points
                        .iter()
                        .map(|p| PointInfo {
                            name: leak_str(&p.name),
                            kind: match p.kind {
                                crate::drawn::PointKind::Base => PointKind::Base,
                                crate::drawn::PointKind::Joint => PointKind::Joint,
                                crate::drawn::PointKind::Mass => PointKind::Mass,
                                crate::drawn::PointKind::Marker => PointKind::Marker,
                            },
                        })
                        .collect(),
                ),
                segments: leak(d.segments.clone()),
                joints: leak(d.joints.clone()),
                up: d.up,
                origin: leak_str(&d.origin),
            }));
            d
        });
        let compiled = Compiled {
            q,
            qd,
            qdd,
            n_symbols: g.n_symbols(),
            terms: Tape::new(g, &terms),
            potential: Tape::new(g, &[model.f]),
            mh: Tape::new(g, &mh),
            jac: Tape::new(g, &jac),
            dissipation,
            points,
            params: model.params.iter().map(|p| p.sym).collect(),
            lumped: model
                .lumped
                .iter()
                .map(|l| (l.sym, Tape::new(g, &[l.def])))
                .collect(),
            energy_target: model
                .control
                .as_ref()
                .and_then(|c| c.energy_target)
                .map(|e| Tape::new(g, &[e])),
            control: model.control.clone(),
            info,
            drawing,
            overridden: leak(model.overridden.iter().map(|s| leak_str(s)).collect()),
            ops: 0,
            seconds: f64::NAN,
        };
        let ops = compiled.terms.ops.len();
        let defaults: Vec<f64> = model.params.iter().map(|p| p.value).collect();
        let mut s = Self::with(Arc::new(compiled), defaults);
        // The cost per evaluation, measured here: 200 calls of `terms`.
        let x = Vector::<N>::from_element(0.3);
        let t0 = Instant::now();
        let mut sink = 0.0;
        for k in 0..200 {
            sink += s.terms(&x, 0.1 * k as f64, &x, 0.2).energy;
        }
        let seconds = t0.elapsed().as_secs_f64() / 200.0;
        std::hint::black_box(sink);
        if let Some(c) = Arc::get_mut(&mut s.c) {
            c.ops = ops;
            c.seconds = seconds;
        }
        Some(s)
    }

    fn with(c: Arc<Compiled>, params: Vec<f64>) -> Self {
        let mut base = vec![f64::NAN; c.n_symbols];
        for (s, x) in c.params.iter().zip(&params) {
            base[s.0 as usize] = *x;
        }
        for (s, t) in &c.lumped {
            base[s.0 as usize] = t.run(&base)[0];
        }
        let dissipation = c.dissipation.as_ref().map(|t| {
            let v = t.run(&base);
            let n = N + 1;
            Dissipation {
                damping_q1: Vector::<N>::from_fn(|i, _| v[i]),
                damping_q2: v[N],
                friction_q1: Vector::<N>::from_fn(|i, _| v[n + i]),
                friction_q2: v[n + N],
            }
        });
        Self {
            c,
            params,
            base,
            dissipation,
        }
    }

    fn values(&self, q1: &Vector<N>, q2: f64, q1dot: &Vector<N>, q2dot: f64) -> Vec<f64> {
        let mut v = self.base.clone();
        for i in 0..N {
            v[self.c.q[i].0 as usize] = q1[i];
            v[self.c.qd[i].0 as usize] = q1dot[i];
        }
        v[self.c.q[N].0 as usize] = q2;
        v[self.c.qd[N].0 as usize] = q2dot;
        v
    }
}

impl<const N: usize> System<N> for Interpreted<N> {
    fn info(&self) -> &'static SystemInfo {
        self.c.info
    }

    fn terms(&self, q1: &Vector<N>, q2: f64, q1dot: &Vector<N>, q2dot: f64) -> Terms<N> {
        let x = self.c.terms.run(&self.values(q1, q2, q1dot, q2dot));
        let mut at = 0;
        let mut take = |k: usize| {
            let s = &x[at..at + k];
            at += k;
            s
        };
        let m11 = Matrix::<N>::from_row_slice(take(N * N));
        let m12 = Vector::<N>::from_row_slice(take(N));
        let m22 = take(1)[0];
        let h1 = Vector::<N>::from_row_slice(take(N));
        let h2 = take(1)[0];
        let potential = take(1)[0];
        let energy = take(1)[0];
        let b = Matrix::<N>::from_row_slice(take(N * N));
        let a = Vector::<N>::from_row_slice(take(N));
        Terms {
            m11,
            m12,
            m22,
            h1,
            h2,
            b,
            a,
            potential,
            energy,
        }
    }

    fn potential(&self, q1: &Vector<N>, q2: f64) -> f64 {
        let z = Vector::<N>::zeros();
        self.c.potential.run(&self.values(q1, q2, &z, 0.0))[0]
    }

    fn defaults(&self) -> Option<Defaults<N>> {
        let c = self.c.control.as_ref()?;
        let up_q1 = Vector::<N>::from_row_slice(&c.upright[..N]);
        let up_q2 = c.upright[N];
        let energy_target = match &self.c.energy_target {
            Some(t) => t.run(&self.base)[0],
            None => self.potential(&up_q1, up_q2),
        };
        let mut d = Defaults::upright(energy_target, up_q1, up_q2);
        d.initial_state = c.initial_state.as_ref().map(|x| Start {
            q1: Vector::<N>::from_row_slice(&x[..N]),
            q2: x[N],
            q1dot: Vector::<N>::from_row_slice(&x[N + 1..2 * N + 1]),
            q2dot: x[2 * N + 1],
        });
        d.gains = c.gains.as_ref().map(|(kp, kd, kc, ke)| DefaultGains {
            kp: Vector::<N>::from_row_slice(kp),
            kd: Vector::<N>::from_row_slice(kd),
            kc: Vector::<N>::from_row_slice(kc),
            ke: *ke,
        });
        [d.switch_energy, d.switch_angle, d.switch_q1] = c.switch;
        // The command line reads these once per run; leaking them keeps `Defaults` plain.
        d.lqr_q = c.lqr_q.clone().map(leak);
        d.lqr_r = c.lqr_r.clone().map(leak);
        d.torque_limit = c.torque_limit;
        d.swing_law = c.swing_law.map(|l| match l {
            crate::desc::SwingLawName::LevelSet => dynamics_api::SwingLawKind::LevelSet,
            crate::desc::SwingLawName::Spong => dynamics_api::SwingLawKind::Spong,
        });
        d.spong = c.spong.as_ref().map(|g| dynamics_api::SpongGains {
            kp: Vector::<N>::from_row_slice(&g.kp),
            kd: Vector::<N>::from_row_slice(&g.kd),
            ke: Vector::<N>::from_row_slice(&g.ke),
            sat: g.sat,
        });
        Some(d)
    }

    fn parameters(&self) -> Vec<f64> {
        self.params.clone()
    }

    fn with_parameters(&self, values: &[f64]) -> Option<Self> {
        (values.len() == self.params.len()).then(|| Self::with(self.c.clone(), values.to_vec()))
    }

    fn drawing(&self) -> Option<&'static Drawing> {
        self.c.drawing
    }

    fn points_into(&self, q1: &Vector<N>, q2: f64, out: &mut [Point]) -> usize {
        let (Some(d), Some(t)) = (self.c.drawing, &self.c.points) else {
            return 0;
        };
        let z = Vector::<N>::zeros();
        let x = t.run(&self.values(q1, q2, &z, 0.0));
        for (k, o) in out.iter_mut().enumerate().take(d.points.len()) {
            let p = &x[k * d.dim..(k + 1) * d.dim];
            *o = Point::new(p[0], p[1], if d.dim == 3 { p[2] } else { 0.0 });
        }
        d.points.len()
    }

    fn dissipation(&self) -> Option<Dissipation<N>> {
        self.dissipation
    }

    fn overridden(&self) -> &'static [&'static str] {
        self.c.overridden
    }

    fn evaluation(&self) -> Option<String> {
        Some(format!(
            "interpreted from the description (no generated code): {} operations per evaluation of every term, {:.1} us each (measured at load)",
            self.c.ops,
            self.c.seconds * 1e6
        ))
    }

    fn linearize(
        &self,
        q1: &Vector<N>,
        q2: f64,
        q1dot: &Vector<N>,
        q2dot: f64,
        u: &Vector<N>,
    ) -> Linearization<N> {
        let n = N + 1;
        let mut v = self.values(q1, q2, q1dot, q2dot);
        let mh = self.c.mh.run(&v);
        let m = DMatrix::from_row_slice(n, n, &mh[..n * n]);
        let Some(chol) = m.cholesky() else {
            return Linearization::nan();
        };
        let rhs = DVector::from_fn(n, |i, _| if i < N { u[i] } else { 0.0 } - mh[n * n + i]);
        let qdd = chol.solve(&rhs);
        for (s, a) in self.c.qdd.iter().zip(qdd.iter()) {
            v[s.0 as usize] = *a;
        }
        let jx = -chol.solve(&DMatrix::from_row_slice(n, 2 * n, &self.c.jac.run(&v)));
        let ju = chol.solve(&DMatrix::from_fn(n, N, |i, j| f64::from(u8::from(i == j))));
        Linearization {
            q1dd: Vector::<N>::from_fn(|i, _| qdd[i]),
            q2dd: qdd[N],
            dq1dd_dq1: Matrix::<N>::from_fn(|i, j| jx[(i, j)]),
            dq1dd_dq2: Vector::<N>::from_fn(|i, _| jx[(i, N)]),
            dq1dd_dq1dot: Matrix::<N>::from_fn(|i, j| jx[(i, n + j)]),
            dq1dd_dq2dot: Vector::<N>::from_fn(|i, _| jx[(i, n + N)]),
            dq1dd_du: Matrix::<N>::from_fn(|i, j| ju[(i, j)]),
            dq2dd_dq1: Vector::<N>::from_fn(|j, _| jx[(N, j)]),
            dq2dd_dq2: jx[(N, N)],
            dq2dd_dq1dot: Vector::<N>::from_fn(|j, _| jx[(N, n + j)]),
            dq2dd_dq2dot: jx[(N, n + N)],
            dq2dd_du: Vector::<N>::from_fn(|j, _| ju[(N, j)]),
        }
    }
}

/// Calls `visitor` with the interpreted system of `model`, or says why it cannot.
pub fn visit<V: Visitor>(model: &Model, visitor: V) -> Result<V::Output, String> {
    fn go<const N: usize, V: Visitor>(model: &Model, visitor: V) -> Result<V::Output, String> {
        let s = Interpreted::<N>::new(model).ok_or("the number of active coordinates changed")?;
        Ok(visitor.visit::<N, _>(&s))
    }
    match model.n_active() {
        1 => go::<1, V>(model, visitor),
        2 => go::<2, V>(model, visitor),
        3 => go::<3, V>(model, visitor),
        k => Err(format!(
            "{}: {k} active coordinates; the interpreter takes up to {MAX_ACTIVE}: add the description to systems/descriptions/ and build it",
            model.path
        )),
    }
}
