//! A description run with no generated code, behind [`dynamics_api::System`]: what the
//! command line uses for a description file given in place of a built-in system name, so that
//! a first look needs no build.
//!
//! The model's [`Tapes`] are the generated code's own statements lowered into tapes
//! ([`crate::emit::tapes`]), so every term equals the generated code's bit for bit. With the
//! `jit` feature the `terms` and `potential` tapes are compiled to machine code when the file
//! is loaded ([`crate::jit`]; the linearization's and the drawing's, called a few times a
//! run, are interpreted); without it, or when compilation fails, the tapes are interpreted,
//! and [`System::evaluation`] says which, with the cost per evaluation measured at load.

use crate::emit::{TapeError, Tapes};
use crate::expr::Sym;
use crate::model::Model;
use crate::tape::Tape;
use dynamics_api::{
    DefaultGains, Defaults, Dissipation, Drawing, Linearization, Matrix, ParamInfo, Point,
    PointInfo, PointKind, Start, System, SystemInfo, Terms, Vector, Visitor,
};
use nalgebra::{DMatrix, DVector};
use std::cell::RefCell;
use std::sync::Arc;
use std::time::Instant;

/// Most active coordinates an interpreted system may have: the command line's own bound
/// (`dynamics_api::AnySystem::MAX_ACTIVE`), each count one more copy of this thin wrapper.
pub const MAX_ACTIVE: usize = 8;

/// The tapes compiled: those before [`Which::Mh`]. The linearization's two tapes (the
/// largest: the Jacobian's repeats the first block) and the drawing's are interpreted, which
/// keeps the compile time at load to what the simulations run: `linearize` is called a few
/// times per run (the design of the catch, the basin's horizon) and the points once a frame
/// of a figure.
#[cfg_attr(not(feature = "jit"), allow(dead_code))]
const COMPILED: usize = Which::Mh as usize;

/// The tapes' indices in [`Compiled::code`], in the order compiled.
#[derive(Debug, Clone, Copy)]
enum Which {
    Terms = 0,
    Potential = 1,
    Mh = 2,
    Jac = 3,
    Points = 4,
}

thread_local! {
    /// Registers and outputs of an interpreted tape, reused by every call on the thread.
    static SCRATCH: RefCell<Vec<f64>> = const { RefCell::new(Vec::new()) };
}

/// How the tapes run.
#[derive(Debug)]
enum Engine {
    #[cfg(feature = "jit")]
    Compiled(Box<crate::jit::Code>),
    /// Interpreted, with the reason when compilation was tried and failed.
    Interpreted(Option<String>),
}

/// What every parameter set of one model shares.
#[derive(Debug)]
struct Compiled {
    tapes: Tapes,
    engine: Engine,
    /// [`terms_slots`] for the model's `N` when the `terms` tape has as many outputs (the
    /// code writes a [`Terms`] in place), else `None`.
    terms_slots: Option<Vec<u32>>,
    /// Registers plus outputs of the largest tape, for the interpreter's scratch.
    scratch: usize,
    control: Option<crate::model::ControlDef>,
    info: &'static SystemInfo,
    drawing: Option<&'static Drawing>,
    overridden: &'static [&'static str],
    /// Arithmetic operations per `terms` call, its time measured at load, and the time
    /// taken to lower (and compile) the tapes.
    ops: usize,
    seconds: f64,
    build_seconds: f64,
}

impl Compiled {
    fn tape(&self, w: Which) -> &Tape {
        match w {
            Which::Terms => &self.tapes.terms,
            Which::Potential => &self.tapes.potential,
            Which::Mh => &self.tapes.mh,
            Which::Jac => &self.tapes.jac,
            Which::Points => self.tapes.points.as_ref().expect("a drawing"),
        }
    }

    /// Runs tape `w` into `out`.
    fn run(&self, w: Which, base: &[f64], state: &[f64], out: &mut [f64]) {
        #[cfg(feature = "jit")]
        if let Engine::Compiled(code) = &self.engine {
            if (w as usize) < COMPILED {
                return code.call(w as usize, base, state, out);
            }
        }
        SCRATCH.with(|s| {
            let mut s = s.borrow_mut();
            if s.len() < self.scratch {
                s.resize(self.scratch, 0.0);
            }
            self.tape(w).run(base, state, &mut s, out);
        })
    }

    /// Runs the `terms` tape into `out`, output `k` to `out[slots[k]]`.
    ///
    /// # Safety
    /// `out` is valid for writes of `slots.len()` values, `slots` is the one the code was
    /// compiled with (`self.terms_slots`) and is a permutation of `0..slots.len()`.
    unsafe fn run_terms(&self, slots: &[u32], base: &[f64], state: &[f64], out: *mut f64) {
        #[cfg(feature = "jit")]
        if let Engine::Compiled(code) = &self.engine {
            // SAFETY: the caller's contract is `call_ptr`'s.
            return unsafe { code.call_ptr(Which::Terms as usize, base, state, out) };
        }
        SCRATCH.with(|s| {
            let mut s = s.borrow_mut();
            if s.len() < self.scratch {
                s.resize(self.scratch, 0.0);
            }
            self.tapes.terms.run_with(base, state, &mut s, |k, v| {
                // SAFETY: `k` is below the tape's outputs, `slots.len()`; the caller
                // guarantees `out` holds `slots.len()` values.
                unsafe { *out.add(slots[k] as usize) = v };
            });
        })
    }
}

/// Where each output of the `terms` tape (`m11` row-major, `m12`, `m22`, `h1`, `h2`,
/// `potential`, `energy`, `b` row-major, `a`) lies in a [`Terms<N>`], in `f64`s from its
/// start, found from the addresses of a value's fields; `None` unless the fields fill the
/// struct exactly, each output a different `f64`.
fn terms_slots<const N: usize>() -> Option<Vec<u32>> {
    let t = Terms::<N> {
        m11: Matrix::<N>::zeros(),
        m12: Vector::<N>::zeros(),
        m22: 0.0,
        h1: Vector::<N>::zeros(),
        h2: 0.0,
        b: Matrix::<N>::zeros(),
        a: Vector::<N>::zeros(),
        potential: 0.0,
        energy: 0.0,
    };
    let start = &t as *const Terms<N> as usize;
    let at = |x: &f64| (x as *const f64 as usize - start) / std::mem::size_of::<f64>();
    let mut v = Vec::with_capacity(2 * N * N + 3 * N + 4);
    let matrix = |v: &mut Vec<usize>, m: &Matrix<N>| {
        for i in 0..N {
            for j in 0..N {
                v.push(at(&m[(i, j)]));
            }
        }
    };
    matrix(&mut v, &t.m11);
    v.extend(t.m12.iter().map(at));
    v.push(at(&t.m22));
    v.extend(t.h1.iter().map(at));
    v.push(at(&t.h2));
    v.push(at(&t.potential));
    v.push(at(&t.energy));
    matrix(&mut v, &t.b);
    v.extend(t.a.iter().map(at));
    let n = v.len();
    let mut seen = vec![false; n];
    for &k in &v {
        if k >= n || std::mem::replace(&mut seen[k], true) {
            return None;
        }
    }
    (std::mem::size_of::<Terms<N>>() == n * std::mem::size_of::<f64>())
        .then(|| v.into_iter().map(|k| k as u32).collect())
}

/// A description's model behind [`System`], compiled or interpreted (see the module docs).
#[derive(Debug, Clone)]
pub struct Interpreted<const N: usize> {
    c: Arc<Compiled>,
    /// The physical parameters' values.
    params: Vec<f64>,
    /// The base frame of the tapes for these parameters.
    base: Arc<[f64]>,
    dissipation: Option<Dissipation<N>>,
}

fn leak_str(s: &str) -> &'static str {
    Box::leak(s.to_string().into_boxed_str())
}

fn leak<T>(v: Vec<T>) -> &'static [T] {
    Box::leak(v.into_boxed_slice())
}

/// Whether a model's tapes are compiled to machine code or interpreted.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Mode {
    /// Compiled with the `jit` feature (the tapes interpreted where compilation fails);
    /// interpreted without it.
    #[default]
    Compile,
    /// Interpreted.
    Interpret,
}

/// Why a model could not be made into an [`Interpreted`] system.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum Error {
    /// The model has another number of active coordinates than the type.
    #[error("the model has {got} active coordinates, not {want}")]
    Active {
        /// The model's.
        got: usize,
        /// The type's.
        want: usize,
    },
    /// The emitted statements could not be lowered (a bug of this crate).
    #[error(transparent)]
    Tape(#[from] TapeError),
}

/// Most state-frame values (`3 (N + 1)` for [`MAX_ACTIVE`]).
const MAX_STATE: usize = 3 * (MAX_ACTIVE + 1);

impl<const N: usize> Interpreted<N> {
    /// The system of `model` (which must have `N` active coordinates), compiled where the
    /// `jit` feature allows. `None` for another number of coordinates; see
    /// [`Interpreted::with_mode`] for the reasons. Leaks the model's names for the
    /// `'static` [`SystemInfo`]: meant for one model per process (the command line).
    pub fn new(model: &Model) -> Option<Self> {
        Self::with_mode(model, Mode::default()).ok()
    }

    /// [`Interpreted::new`], compiled or interpreted as `mode` says.
    pub fn with_mode(model: &Model, mode: Mode) -> Result<Self, Error> {
        if model.n_active() != N || N > MAX_ACTIVE {
            return Err(Error::Active {
                got: model.n_active(),
                want: N,
            });
        }
        let t0 = Instant::now();
        let tapes = crate::emit::tapes(model)?;
        let g = &model.graph;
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
        let terms_slots = terms_slots::<N>().filter(|v| v.len() == tapes.terms.outputs().len());
        let engine = match mode {
            Mode::Interpret => Engine::Interpreted(None),
            Mode::Compile => compile(&tapes, terms_slots.as_deref()),
        };
        let build_seconds = t0.elapsed().as_secs_f64();
        let scratch = tapes
            .all()
            .iter()
            .map(|(_, t)| t.scratch_len())
            .max()
            .unwrap_or(0);
        let compiled = Compiled {
            ops: tapes.terms.arithmetic(),
            tapes,
            engine,
            terms_slots,
            scratch,
            control: model.control.clone(),
            info,
            drawing,
            overridden: leak(model.overridden.iter().map(|s| leak_str(s)).collect()),
            seconds: f64::NAN,
            build_seconds,
        };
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
            c.seconds = seconds;
        }
        Ok(s)
    }

    /// Whether the tapes run as machine code.
    pub fn is_compiled(&self) -> bool {
        match &self.c.engine {
            #[cfg(feature = "jit")]
            Engine::Compiled(_) => true,
            Engine::Interpreted(_) => false,
        }
    }

    /// The model's tapes.
    pub fn tapes(&self) -> &Tapes {
        &self.c.tapes
    }

    /// Seconds taken to lower the tapes and compile them, at load.
    pub fn build_seconds(&self) -> f64 {
        self.c.build_seconds
    }

    fn with(c: Arc<Compiled>, params: Vec<f64>) -> Self {
        let base: Arc<[f64]> = c.tapes.base(&params).into();
        let dissipation = c.tapes.dissipation.as_ref().map(|t| {
            let v = t.eval(&base, &[]);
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

    /// The state frame: `[q1.., q2, q1dot.., q2dot, qdd..]`, accelerations zero.
    fn state(q1: &Vector<N>, q2: f64, q1dot: &Vector<N>, q2dot: f64) -> [f64; MAX_STATE] {
        let mut v = [0.0; MAX_STATE];
        let n = N + 1;
        v[..N].copy_from_slice(q1.as_slice());
        v[N] = q2;
        v[n..n + N].copy_from_slice(q1dot.as_slice());
        v[n + N] = q2dot;
        v
    }
}

/// The tapes compiled (the `terms` tape's outputs stored at `slots`, when given), or
/// interpreted with the reason.
fn compile(tapes: &Tapes, slots: Option<&[u32]>) -> Engine {
    #[cfg(feature = "jit")]
    {
        let all: [(&Tape, Option<&[u32]>); COMPILED] =
            [(&tapes.terms, slots), (&tapes.potential, None)];
        // A failure is a note, never a crash: Cranelift's own panics included.
        match std::panic::catch_unwind(|| crate::jit::compile_with(&all)) {
            Ok(Ok(code)) => Engine::Compiled(Box::new(code)),
            Ok(Err(e)) => Engine::Interpreted(Some(e.to_string())),
            Err(_) => Engine::Interpreted(Some("Cranelift panicked".into())),
        }
    }
    #[cfg(not(feature = "jit"))]
    {
        let _ = (tapes, slots);
        Engine::Interpreted(Some("built without the `jit` feature".into()))
    }
}

impl<const N: usize> System<N> for Interpreted<N> {
    fn info(&self) -> &'static SystemInfo {
        self.c.info
    }

    fn terms(&self, q1: &Vector<N>, q2: f64, q1dot: &Vector<N>, q2dot: f64) -> Terms<N> {
        let st = Self::state(q1, q2, q1dot, q2dot);
        if let Some(slots) = &self.c.terms_slots {
            let mut t = std::mem::MaybeUninit::<Terms<N>>::uninit();
            // SAFETY: `terms_slots` checked that the slots are a permutation of the `f64`s
            // that make up a `Terms<N>` exactly, as many as the tape's outputs; the run
            // writes every output, so every field is initialized.
            unsafe {
                self.c
                    .run_terms(slots, &self.base, &st, t.as_mut_ptr().cast::<f64>());
                return t.assume_init();
            }
        }
        // At most 2 N^2 + 3 N + 4 outputs.
        let mut x = [0.0; 2 * MAX_ACTIVE * MAX_ACTIVE + 3 * MAX_ACTIVE + 4];
        self.c.run(Which::Terms, &self.base, &st, &mut x);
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
        let mut x = [0.0];
        self.c.run(
            Which::Potential,
            &self.base,
            &Self::state(q1, q2, &z, 0.0),
            &mut x,
        );
        x[0]
    }

    fn defaults(&self) -> Option<Defaults<N>> {
        let c = self.c.control.as_ref()?;
        let up_q1 = Vector::<N>::from_row_slice(&c.upright[..N]);
        let up_q2 = c.upright[N];
        let energy_target = match &self.c.tapes.energy_target {
            Some(t) => t.eval(&self.base, &[])[0],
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
        d.rig = c.rig.as_deref().map(leak_str);
        d.travel = c.travel.as_deref().map(leak_str);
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
        let (Some(d), Some(t)) = (self.c.drawing, &self.c.tapes.points) else {
            return 0;
        };
        let z = Vector::<N>::zeros();
        let mut x = vec![0.0; t.outputs().len()];
        self.c.run(
            Which::Points,
            &self.base,
            &Self::state(q1, q2, &z, 0.0),
            &mut x,
        );
        for (k, o) in out.iter_mut().enumerate().take(d.points.len()) {
            let p = &x[3 * k..3 * k + 3];
            *o = Point::new(p[0], p[1], p[2]);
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
        let how = match &self.c.engine {
            #[cfg(feature = "jit")]
            Engine::Compiled(_) => "compiled from the description at load (no build)".to_string(),
            Engine::Interpreted(None) => "interpreted from the description (no build)".to_string(),
            Engine::Interpreted(Some(why)) => {
                format!("interpreted from the description (no build; not compiled: {why})")
            }
        };
        Some(format!(
            "{how}: {} operations per evaluation of every term, {:.2} us each, {:.1} ms to load (measured at load)",
            self.c.ops,
            self.c.seconds * 1e6,
            self.c.build_seconds * 1e3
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
        let mut st = Self::state(q1, q2, q1dot, q2dot);
        let mut mh = vec![0.0; n * n + n];
        self.c.run(Which::Mh, &self.base, &st, &mut mh);
        let m = DMatrix::from_row_slice(n, n, &mh[..n * n]);
        let Some(chol) = m.cholesky() else {
            return Linearization::nan();
        };
        let rhs = DVector::from_fn(n, |i, _| {
            if i < N {
                u[i] - mh[n * n + i]
            } else {
                -mh[n * n + i]
            }
        });
        let qdd = chol.solve(&rhs);
        st[2 * n..3 * n].copy_from_slice(qdd.as_slice());
        let mut j = vec![0.0; n * 2 * n];
        self.c.run(Which::Jac, &self.base, &st, &mut j);
        let jx = -chol.solve(&DMatrix::from_row_slice(n, 2 * n, &j));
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

/// Calls `visitor` with the system of `model`, or says why it cannot.
pub fn visit<V: Visitor>(model: &Model, visitor: V) -> Result<V::Output, String> {
    fn go<const N: usize, V: Visitor>(model: &Model, visitor: V) -> Result<V::Output, String> {
        let s = Interpreted::<N>::with_mode(model, Mode::default())
            .map_err(|e| format!("{}: {e}", model.path))?;
        Ok(visitor.visit::<N, _>(&s))
    }
    match model.n_active() {
        1 => go::<1, V>(model, visitor),
        2 => go::<2, V>(model, visitor),
        3 => go::<3, V>(model, visitor),
        4 => go::<4, V>(model, visitor),
        5 => go::<5, V>(model, visitor),
        6 => go::<6, V>(model, visitor),
        7 => go::<7, V>(model, visitor),
        8 => go::<8, V>(model, visitor),
        k => Err(format!(
            "{}: {k} active coordinates; the command line takes up to {MAX_ACTIVE}",
            model.path
        )),
    }
}
