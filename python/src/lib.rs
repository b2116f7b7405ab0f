//! `underactuated._native`: the extension module under the Python package `underactuated`.
//!
//! A thin layer over the command line's embedding layer (`underactuated_cli::embed`): the
//! package's keywords become the command line's words in Python, and everything here
//! converts arrays and errors. No control or dynamics logic of its own. The heavy calls
//! (terms over many states, a simulation, a sweep, a tune) run with the GIL released.

use dynamics_api::{AnySystem, Linearization, System, Terms, Vector, Visitor};
use numpy::{
    PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods,
};
use pyo3::create_exception;
use pyo3::exceptions::PyException;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use underactuated_cli::embed;

/// A named array: `(name, flat values, shape)`.
type Named = (&'static str, Vec<f64>, Vec<usize>);

/// Two arrays, as a tuple to Python.
type Pair<'py> = (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>);

create_exception!(
    _native,
    UnderactuatedError,
    PyException,
    "An error of the command line: its message (with the file, line and column of a bad description)."
);

/// The command line's message of an error, with its chain.
fn err(e: anyhow::Error) -> PyErr {
    UnderactuatedError::new_err(format!("{e:#}"))
}

fn embed_err(e: embed::EmbedError) -> PyErr {
    UnderactuatedError::new_err(e.to_string())
}

/// A linked system, or a description file loaded into the interpreted model.
#[pyclass(name = "System", module = "underactuated._native", frozen)]
struct PySystem {
    sys: AnySystem,
}

/// What a visitor needs to read of a system: names, parameters, the upright and start.
struct Facts {
    params: Vec<(&'static str, f64)>,
    upright: Option<Vec<f64>>,
    x0: Option<Vec<f64>>,
    evaluation: Option<String>,
}

struct FactsV;

impl Visitor for FactsV {
    type Output = Facts;
    fn visit<const N: usize, S: System<N> + Clone + Send + Sync + 'static>(self, s: &S) -> Facts {
        let names = s.info().params.iter().map(|p| p.name);
        let d = s.defaults();
        let x0 = d.map(|d| match d.initial_state {
            Some(x) => controller::State::from(x).to_vec(),
            None => {
                let mut h = controller_hanging(d.upright_q1, d.upright_q2);
                h.q2 += 0.1;
                h.to_vec()
            }
        });
        Facts {
            params: names.zip(s.parameters()).collect(),
            upright: d.map(|d| {
                let mut v: Vec<f64> = d.upright_q1.iter().copied().collect();
                v.push(d.upright_q2);
                v
            }),
            x0,
            evaluation: s.evaluation(),
        }
    }
}

/// Hanging below the upright at rest: the passive angle half a turn away, inside (22).
fn controller_hanging<const N: usize>(q1: Vector<N>, up: f64) -> controller::State<N> {
    let pi = std::f64::consts::PI;
    let down = if up - pi > -1.5 * pi {
        up - pi
    } else {
        up + pi
    };
    controller::State::new(q1, down, Vector::zeros(), 0.0)
}

/// Flat outputs of the terms over `n` states, row-major per state.
struct TermsOut<'a> {
    m11: &'a mut [f64],
    m12: &'a mut [f64],
    m22: &'a mut [f64],
    h1: &'a mut [f64],
    h2: &'a mut [f64],
    b: &'a mut [f64],
    a: &'a mut [f64],
    f: &'a mut [f64],
    e: &'a mut [f64],
}

impl TermsOut<'_> {
    fn put<const N: usize>(&mut self, k: usize, t: &Terms<N>) {
        for i in 0..N {
            for j in 0..N {
                self.m11[k * N * N + i * N + j] = t.m11[(i, j)];
                self.b[k * N * N + i * N + j] = t.b[(i, j)];
            }
            self.m12[k * N + i] = t.m12[i];
            self.h1[k * N + i] = t.h1[i];
            self.a[k * N + i] = t.a[i];
        }
        self.m22[k] = t.m22;
        self.h2[k] = t.h2;
        self.f[k] = t.potential;
        self.e[k] = t.energy;
    }
}

/// Evaluates the terms at the `n` states of `q`, `qdot` (`N + 1` values each per state),
/// four at a time through the system's four-state kernel.
struct TermsV<'a> {
    q: &'a [f64],
    qd: &'a [f64],
    out: TermsOut<'a>,
}

impl Visitor for TermsV<'_> {
    type Output = ();
    fn visit<const N: usize, S: System<N> + Clone + Send + Sync + 'static>(mut self, s: &S) {
        let w = N + 1;
        let n = self.q.len() / w;
        let q1 = |src: &[f64], k: usize| Vector::<N>::from_column_slice(&src[k * w..k * w + N]);
        let mut k = 0;
        while k + 4 <= n {
            let a: [Vector<N>; 4] = std::array::from_fn(|l| q1(self.q, k + l));
            let b: [f64; 4] = std::array::from_fn(|l| self.q[(k + l) * w + N]);
            let c: [Vector<N>; 4] = std::array::from_fn(|l| q1(self.qd, k + l));
            let d: [f64; 4] = std::array::from_fn(|l| self.qd[(k + l) * w + N]);
            let t = s.terms_x4(&a, &b, &c, &d);
            for (l, t) in t.iter().enumerate() {
                self.out.put(k + l, t);
            }
            k += 4;
        }
        while k < n {
            let t = s.terms(
                &q1(self.q, k),
                self.q[k * w + N],
                &q1(self.qd, k),
                self.qd[k * w + N],
            );
            self.out.put(k, &t);
            k += 1;
        }
    }
}

/// The open-loop Jacobians at one state and input.
struct LinV<'a>(&'a [f64], &'a [f64]);

impl Visitor for LinV<'_> {
    type Output = Vec<(&'static str, Vec<f64>, Vec<usize>)>;
    fn visit<const N: usize, S: System<N> + Clone + Send + Sync + 'static>(
        self,
        s: &S,
    ) -> Self::Output {
        let x = self.0;
        let q1 = Vector::<N>::from_column_slice(&x[..N]);
        let q1d = Vector::<N>::from_column_slice(&x[N + 1..2 * N + 1]);
        let u = Vector::<N>::from_column_slice(self.1);
        let l: Linearization<N> = s.linearize(&q1, x[N], &q1d, x[2 * N + 1], &u);
        let m = |m: &dynamics_api::Matrix<N>| -> Vec<f64> {
            (0..N)
                .flat_map(|i| (0..N).map(move |j| m[(i, j)]))
                .collect()
        };
        let v = |v: &Vector<N>| -> Vec<f64> { v.iter().copied().collect() };
        vec![
            ("q1dd", v(&l.q1dd), vec![N]),
            ("q2dd", vec![l.q2dd], vec![]),
            ("dq1dd_dq1", m(&l.dq1dd_dq1), vec![N, N]),
            ("dq1dd_dq2", v(&l.dq1dd_dq2), vec![N]),
            ("dq1dd_dq1dot", m(&l.dq1dd_dq1dot), vec![N, N]),
            ("dq1dd_dq2dot", v(&l.dq1dd_dq2dot), vec![N]),
            ("dq1dd_du", m(&l.dq1dd_du), vec![N, N]),
            ("dq2dd_dq1", v(&l.dq2dd_dq1), vec![N]),
            ("dq2dd_dq2", vec![l.dq2dd_dq2], vec![]),
            ("dq2dd_dq1dot", v(&l.dq2dd_dq1dot), vec![N]),
            ("dq2dd_dq2dot", vec![l.dq2dd_dq2dot], vec![]),
            ("dq2dd_du", v(&l.dq2dd_du), vec![N]),
        ]
    }
}

/// The drawing's points at configurations: `(dim, point names, segments, points)`, the
/// points `(n, points, 3)` flat.
struct DrawV<'a>(&'a [f64]);

type Drawn = Option<(usize, Vec<&'static str>, Vec<[usize; 2]>, Vec<f64>)>;

impl Visitor for DrawV<'_> {
    type Output = Drawn;
    fn visit<const N: usize, S: System<N> + Clone + Send + Sync + 'static>(self, s: &S) -> Drawn {
        let d = s.drawing()?;
        let w = N + 1;
        let m = d.points.len();
        let mut pts = vec![dynamics_api::Point::origin(); m];
        let mut out = Vec::with_capacity(self.0.len() / w * m * 3);
        for q in self.0.chunks_exact(w) {
            let k = s.points_into(&Vector::<N>::from_column_slice(&q[..N]), q[N], &mut pts);
            for p in &pts[..k.min(m)] {
                out.extend_from_slice(&[p.x, p.y, p.z]);
            }
        }
        Some((
            d.dim,
            d.points.iter().map(|p| p.name).collect(),
            d.segments.to_vec(),
            out,
        ))
    }
}

/// The system with other parameter values, by name.
struct WithParamsV(Vec<f64>);

impl Visitor for WithParamsV {
    type Output = Option<AnySystem>;
    fn visit<const N: usize, S: System<N> + Clone + Send + Sync + 'static>(
        self,
        s: &S,
    ) -> Option<AnySystem> {
        AnySystem::new(s.with_parameters(&self.0)?)
    }
}

/// What `_bench_terms` times in Rust alone over the states, best of a number of passes.
#[derive(Clone, Copy)]
enum Bench {
    /// The four-state kernel `terms_x4` over the states packed four at a time before the
    /// clock starts, each result passed to `black_box` (as `casadi-race`'s `ours_x4` bench).
    Kernel,
    /// What `System.terms` runs: the states read from the row-major arrays, `terms_x4`,
    /// the results written into the nine flat output arrays (allocated before the clock).
    Binding,
    /// The one-state call `terms`, state after state, each result passed to `black_box`.
    One,
}

/// This thread's CPU time (user and system), in seconds: the clock of `_bench_terms` and of
/// `python/bench/timing.py`'s `time.thread_time`, steady under the machine's other load.
fn thread_cpu() -> f64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `ts` is a valid out-pointer; the clock id is a constant the target supports.
    let rc = unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut ts) };
    if rc != 0 {
        return f64::NAN;
    }
    ts.tv_sec as f64 + ts.tv_nsec as f64 * 1e-9
}

/// Times `Bench` over the states `q`, `qdot` (`N + 1` values each per state): the best of
/// `repeat` passes, in seconds of this thread's CPU time.
struct BenchV<'a>(&'a [f64], &'a [f64], usize, Bench);

impl Visitor for BenchV<'_> {
    type Output = f64;
    fn visit<const N: usize, S: System<N> + Clone + Send + Sync + 'static>(self, s: &S) -> f64 {
        use std::hint::black_box;
        let (q, qd) = (self.0, self.1);
        let w = N + 1;
        let n = q.len() / w;
        let q1 = |src: &[f64], k: usize| Vector::<N>::from_column_slice(&src[k * w..k * w + N]);
        let quads: Vec<_> = (0..n / 4)
            .map(|j| {
                let k = 4 * j;
                let a: [Vector<N>; 4] = std::array::from_fn(|l| q1(q, k + l));
                let b: [f64; 4] = std::array::from_fn(|l| q[(k + l) * w + N]);
                let c: [Vector<N>; 4] = std::array::from_fn(|l| q1(qd, k + l));
                let d: [f64; 4] = std::array::from_fn(|l| qd[(k + l) * w + N]);
                (a, b, c, d)
            })
            .collect();
        let mut bufs: Vec<Vec<f64>> = [N * N, N, 1, N, 1, N * N, N, 1, 1]
            .iter()
            .map(|w| vec![0.0; w * n])
            .collect();
        let mut best = f64::INFINITY;
        for _ in 0..self.2.max(1) {
            let t0 = thread_cpu();
            match self.3 {
                Bench::Kernel => {
                    for (a, b, c, d) in &quads {
                        black_box(s.terms_x4(a, b, c, d));
                    }
                }
                Bench::One => {
                    for k in 0..n {
                        black_box(s.terms(&q1(q, k), q[k * w + N], &q1(qd, k), qd[k * w + N]));
                    }
                }
                Bench::Binding => {
                    let [m11, m12, m22, h1, h2, b, a, f, e] = &mut bufs[..] else {
                        unreachable!()
                    };
                    TermsV {
                        q,
                        qd,
                        out: TermsOut {
                            m11,
                            m12,
                            m22,
                            h1,
                            h2,
                            b,
                            a,
                            f,
                            e,
                        },
                    }
                    .visit::<N, S>(s);
                    black_box(&bufs);
                }
            }
            best = best.min(thread_cpu() - t0);
        }
        best
    }
}

fn new_array<'py>(py: Python<'py>, len: usize) -> Bound<'py, PyArray1<f64>> {
    // Every entry is written before the array is handed out.
    unsafe { PyArray1::<f64>::new(py, [len], false) }
}

#[pymethods]
impl PySystem {
    /// A linked system by name (`underactuated.names()`), or a description file's path.
    #[new]
    fn new(py: Python<'_>, name_or_path: &str) -> PyResult<Self> {
        let name = name_or_path.to_string();
        let sys = py
            .detach(|| embed::resolve(&systems::REGISTRY, &name))
            .map_err(err)?;
        Ok(Self { sys })
    }

    /// The system's name.
    #[getter]
    fn name(&self) -> &'static str {
        self.sys.info().name
    }

    /// Number of active coordinates `N`.
    #[getter]
    fn n_active(&self) -> usize {
        self.sys.n_active()
    }

    /// The coordinates' names, active then passive.
    #[getter]
    fn coordinates(&self) -> Vec<&'static str> {
        let i = self.sys.info();
        i.active
            .iter()
            .copied()
            .chain(std::iter::once(i.passive))
            .collect()
    }

    /// `(name, value)` of each physical parameter, in the description's order.
    fn _parameters(&self) -> Vec<(&'static str, f64)> {
        self.sys.visit(FactsV).params
    }

    /// The upright `q1.., q2`, when the description has a `[control]` table.
    fn _upright(&self) -> Option<Vec<f64>> {
        self.sys.visit(FactsV).upright
    }

    /// The description's initial state, else the hanging start the command line uses.
    fn _x0(&self) -> Option<Vec<f64>> {
        self.sys.visit(FactsV).x0
    }

    /// How the system is computed when not by generated code.
    #[getter]
    fn evaluation(&self) -> Option<String> {
        self.sys.visit(FactsV).evaluation
    }

    /// The same system with parameter values in the order of its parameters.
    fn _with_parameters(&self, values: Vec<f64>) -> PyResult<PySystem> {
        let n = self.sys.visit(FactsV).params.len();
        if values.len() != n {
            return Err(UnderactuatedError::new_err(format!(
                "{}: expected {n} parameter values, got {}",
                self.name(),
                values.len()
            )));
        }
        if let Some(v) = values.iter().find(|v| !v.is_finite()) {
            return Err(UnderactuatedError::new_err(format!(
                "{}: parameter value {v} is not finite",
                self.name()
            )));
        }
        let sys = self.sys.visit(WithParamsV(values)).ok_or_else(|| {
            UnderactuatedError::new_err(format!(
                "{} cannot be rebuilt with other parameters",
                self.name()
            ))
        })?;
        Ok(PySystem { sys })
    }

    /// The terms at `n` states: `q`, `qdot` C-contiguous float64 arrays of shape
    /// `(n, N + 1)`; a dict of flat arrays, reshaped by the Python layer.
    fn _terms<'py>(
        &self,
        py: Python<'py>,
        q: PyReadonlyArray2<'py, f64>,
        qdot: PyReadonlyArray2<'py, f64>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let w = self.sys.n_active() + 1;
        let n_act = w - 1;
        for (name, a) in [("q", &q), ("qdot", &qdot)] {
            if a.shape()[1] != w {
                return Err(UnderactuatedError::new_err(format!(
                    "{name}: expected {w} values per state ({}), got {}",
                    self.coordinates().join(", "),
                    a.shape()[1]
                )));
            }
        }
        if q.shape()[0] != qdot.shape()[0] {
            return Err(UnderactuatedError::new_err(format!(
                "q has {} states and qdot {}",
                q.shape()[0],
                qdot.shape()[0]
            )));
        }
        let n = q.shape()[0];
        let qs = q
            .as_slice()
            .map_err(|e| UnderactuatedError::new_err(e.to_string()))?;
        let qds = qdot
            .as_slice()
            .map_err(|e| UnderactuatedError::new_err(e.to_string()))?;
        let names = ["M11", "M12", "M22", "h1", "h2", "B", "A", "F", "E"];
        let widths = [
            n_act * n_act,
            n_act,
            1,
            n_act,
            1,
            n_act * n_act,
            n_act,
            1,
            1,
        ];
        let arrays: Vec<Bound<'py, PyArray1<f64>>> =
            widths.iter().map(|wd| new_array(py, wd * n)).collect();
        {
            // SAFETY: the arrays were created here and are not shared until returned.
            let mut slices: Vec<&mut [f64]> = arrays
                .iter()
                .map(|a| unsafe { a.as_slice_mut() }.expect("a new contiguous array"))
                .collect();
            let [m11, m12, m22, h1, h2, b, a, f, e] = &mut slices[..] else {
                unreachable!()
            };
            let v = TermsV {
                q: qs,
                qd: qds,
                out: TermsOut {
                    m11,
                    m12,
                    m22,
                    h1,
                    h2,
                    b,
                    a,
                    f,
                    e,
                },
            };
            let sys = &self.sys;
            if n >= 64 {
                py.detach(|| sys.visit(v));
            } else {
                sys.visit(v);
            }
        }
        let d = PyDict::new(py);
        for (k, a) in names.iter().zip(arrays) {
            d.set_item(k, a)?;
        }
        Ok(d)
    }

    /// The terms at one state (`q`, `qdot`: `N + 1` values each) as `System.terms` returns
    /// them: `M11` and `B` `(N, N)` arrays, `M12`, `h1`, `A` `(N,)`, floats for the scalars.
    /// The one-state call `terms` of the system, with the GIL held (a call of microseconds).
    fn _terms1<'py>(
        &self,
        py: Python<'py>,
        q: PyReadonlyArray1<'py, f64>,
        qdot: PyReadonlyArray1<'py, f64>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let n = self.sys.n_active();
        let (qs, qds) = (slice(&q, "q")?, slice(&qdot, "qdot")?);
        if qs.len() != n + 1 || qds.len() != n + 1 {
            return Err(UnderactuatedError::new_err(format!(
                "q, qdot: expected {} values each ({}), got {} and {}",
                n + 1,
                self.coordinates().join(", "),
                qs.len(),
                qds.len()
            )));
        }
        // SAFETY (the three blocks): every entry is written before the arrays are returned,
        // and they are not shared before.
        let square = || unsafe { PyArray2::<f64>::new(py, [n, n], false) };
        let (m11, b) = (square(), square());
        let (m12, h1, a) = (new_array(py, n), new_array(py, n), new_array(py, n));
        let mut scalars = [[0.0; 1]; 4];
        {
            let [m22, h2, f, e] = &mut scalars;
            let out = unsafe {
                TermsOut {
                    m11: m11.as_slice_mut().expect("a new contiguous array"),
                    m12: m12.as_slice_mut().expect("a new contiguous array"),
                    m22,
                    h1: h1.as_slice_mut().expect("a new contiguous array"),
                    h2,
                    b: b.as_slice_mut().expect("a new contiguous array"),
                    a: a.as_slice_mut().expect("a new contiguous array"),
                    f,
                    e,
                }
            };
            self.sys.visit(TermsV {
                q: qs,
                qd: qds,
                out,
            });
        }
        let [[m22], [h2], [f], [e]] = scalars;
        let d = PyDict::new(py);
        d.set_item("M11", m11)?;
        d.set_item("M12", m12)?;
        d.set_item("M22", m22)?;
        d.set_item("h1", h1)?;
        d.set_item("h2", h2)?;
        d.set_item("B", b)?;
        d.set_item("A", a)?;
        d.set_item("F", f)?;
        d.set_item("E", e)?;
        Ok(d)
    }

    /// CPU seconds of the best of `repeat` passes over the states `q`, `qdot` in Rust alone, no
    /// Python in the loop: `what` is `"kernel"` (`terms_x4` over the states packed four at a
    /// time, the Rust bench's measure), `"binding"` (what `terms` runs, into output buffers
    /// allocated once) or `"one"` (the one-state `terms`, state after state).
    #[pyo3(signature = (q, qdot, repeat, what="kernel"))]
    fn _bench_terms(
        &self,
        py: Python<'_>,
        q: PyReadonlyArray2<'_, f64>,
        qdot: PyReadonlyArray2<'_, f64>,
        repeat: usize,
        what: &str,
    ) -> PyResult<f64> {
        let what = match what {
            "kernel" => Bench::Kernel,
            "binding" => Bench::Binding,
            "one" => Bench::One,
            _ => {
                return Err(UnderactuatedError::new_err(format!(
                    "what: expected kernel, binding or one, got {what:?}"
                )))
            }
        };
        let qs = q
            .as_slice()
            .map_err(|e| UnderactuatedError::new_err(e.to_string()))?;
        let qds = qdot
            .as_slice()
            .map_err(|e| UnderactuatedError::new_err(e.to_string()))?;
        if qs.len() != qds.len() || q.shape()[1] != self.sys.n_active() + 1 {
            return Err(UnderactuatedError::new_err(format!(
                "q and qdot: expected the same shape (n, {}), got {:?} and {:?}",
                self.sys.n_active() + 1,
                q.shape(),
                qdot.shape()
            )));
        }
        let sys = &self.sys;
        Ok(py.detach(|| sys.visit(BenchV(qs, qds, repeat, what))))
    }

    /// The Jacobians of the open-loop accelerations at the state `x` (`2N + 2`) and input
    /// `u` (`N`): `(name, flat values, shape)` triples.
    fn _linearize(
        &self,
        x: PyReadonlyArray1<'_, f64>,
        u: PyReadonlyArray1<'_, f64>,
    ) -> PyResult<Vec<Named>> {
        let n = self.sys.n_active();
        let xs = x
            .as_slice()
            .map_err(|e| UnderactuatedError::new_err(e.to_string()))?;
        let us = u
            .as_slice()
            .map_err(|e| UnderactuatedError::new_err(e.to_string()))?;
        if xs.len() != 2 * n + 2 {
            return Err(UnderactuatedError::new_err(format!(
                "x: expected {} values (q1.., q2, q1dot.., q2dot), got {}",
                2 * n + 2,
                xs.len()
            )));
        }
        if us.len() != n {
            return Err(UnderactuatedError::new_err(format!(
                "u: expected {n} values (one per active joint), got {}",
                us.len()
            )));
        }
        Ok(self.sys.visit(LinV(xs, us)))
    }

    /// The drawing at the configurations `q` (`(n, N + 1)`): `(dim, names, segments, flat
    /// points)`, or `None` when the system has no drawing.
    fn _draw(&self, q: PyReadonlyArray2<'_, f64>) -> PyResult<Drawn> {
        let w = self.sys.n_active() + 1;
        if q.shape()[1] != w {
            return Err(UnderactuatedError::new_err(format!(
                "q: expected {w} values per configuration, got {}",
                q.shape()[1]
            )));
        }
        let qs = q
            .as_slice()
            .map_err(|e| UnderactuatedError::new_err(e.to_string()))?;
        Ok(self.sys.visit(DrawV(qs)))
    }

    fn __repr__(&self) -> String {
        format!("System({:?})", self.name())
    }
}

/// A simulation's results.
#[pyclass(name = "_Run", module = "underactuated._native", frozen)]
struct PyRun {
    run: Box<dyn embed::DynRun>,
}

#[pymethods]
impl PyRun {
    /// The summary as the JSON text `simulate --json` prints.
    fn summary_json(&self) -> String {
        self.run.summary().to_string()
    }

    /// The samples: a dict of flat arrays (`t`, `x`, `u`, `brake`, `energy`, `v`, `mode`).
    fn samples<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let s = self.run.samples();
        let d = PyDict::new(py);
        d.set_item("t", PyArray1::from_vec(py, s.t))?;
        d.set_item("x", PyArray1::from_vec(py, s.x))?;
        d.set_item("u", PyArray1::from_vec(py, s.u))?;
        d.set_item("brake", PyArray1::from_vec(py, s.brake))?;
        d.set_item("energy", PyArray1::from_vec(py, s.energy))?;
        d.set_item("v", PyArray1::from_vec(py, s.v))?;
        d.set_item("mode", PyArray1::from_vec(py, s.mode))?;
        Ok(d)
    }

    /// The events: a dict (`t`, `kind` a list of names, `before`, `after` flat arrays).
    fn events<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let e = self.run.events();
        let d = PyDict::new(py);
        d.set_item("t", PyArray1::from_vec(py, e.t))?;
        d.set_item("kind", PyList::new(py, e.kind)?)?;
        d.set_item("before", PyArray1::from_vec(py, e.before))?;
        d.set_item("after", PyArray1::from_vec(py, e.after))?;
        Ok(d)
    }

    #[getter]
    fn n_active(&self) -> usize {
        self.run.n_active()
    }

    #[getter]
    fn caught(&self) -> bool {
        self.run.caught()
    }

    #[getter]
    fn t_switch(&self) -> Option<f64> {
        self.run.t_switch()
    }

    fn write_html(&self, py: Python<'_>, path: std::path::PathBuf) -> PyResult<usize> {
        let run = &self.run;
        py.detach(|| run.write_html(&path)).map_err(err)
    }

    fn write_gif(&self, py: Python<'_>, path: std::path::PathBuf) -> PyResult<usize> {
        let run = &self.run;
        py.detach(|| run.write_gif(&path)).map_err(err)
    }

    fn write_out(&self, py: Python<'_>, dir: std::path::PathBuf) -> PyResult<()> {
        let run = &self.run;
        py.detach(|| run.write_out(&dir)).map_err(err)
    }
}

/// `f` on the system and the command line's words, with the GIL released; its error as the
/// command line's message.
fn with_words<T: Send>(
    py: Python<'_>,
    system: &PySystem,
    words: &[String],
    f: impl FnOnce(&AnySystem, &[&str]) -> anyhow::Result<T> + Send,
) -> PyResult<T> {
    let sys = &system.sys;
    let w: Vec<&str> = words.iter().map(String::as_str).collect();
    py.detach(|| f(sys, &w)).map_err(err)
}

/// The object behind a mutex, also after a panic in another call poisoned it.
fn relock<T: ?Sized>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|p| p.into_inner())
}

/// `simulate` with the command line's words.
#[pyfunction]
fn _simulate(py: Python<'_>, system: &PySystem, words: Vec<String>) -> PyResult<PyRun> {
    let run = with_words(py, system, &words, embed::simulate)?;
    Ok(PyRun { run })
}

/// `check-gains --json` with the command line's words: its JSON text.
#[pyfunction]
fn _check_gains(py: Python<'_>, system: &PySystem, words: Vec<String>) -> PyResult<String> {
    let js = with_words(py, system, &words, embed::check_gains)?;
    Ok(js.to_string())
}

/// `tune --json` with the command line's words: its JSON text and the verdict's message
/// (`None` when every start is caught and the gains are certified).
#[pyfunction]
fn _tune(
    py: Python<'_>,
    system: &PySystem,
    words: Vec<String>,
) -> PyResult<(String, Option<String>)> {
    let (js, verdict) = with_words(py, system, &words, embed::tune)?;
    Ok((js.to_string(), verdict.err().map(|e| format!("{e:#}"))))
}

/// `sweep` with the command line's words (with `--out`), in a worker thread: `progress(done,
/// total)` is called every tenth of a second from this thread, and a signal (Ctrl-C) stops
/// the sweep after the chunk under way and raises it. Returns the JSON text of
/// `summary.json` and the text of `runs.csv`.
#[pyfunction]
#[pyo3(signature = (system, words, progress=None))]
fn _sweep(
    py: Python<'_>,
    system: &PySystem,
    words: Vec<String>,
    progress: Option<Py<PyAny>>,
) -> PyResult<(String, String)> {
    let cancel = Arc::new(AtomicBool::new(false));
    let done = Arc::new(AtomicUsize::new(0));
    let total = Arc::new(AtomicUsize::new(0));
    let hook: embed::Progress = {
        let (done, total) = (done.clone(), total.clone());
        Arc::new(move |d, t| {
            total.store(t, Ordering::Relaxed);
            done.store(d, Ordering::Relaxed);
        })
    };
    let sys = system.sys.clone();
    let w = words.clone();
    let c = cancel.clone();
    let worker = std::thread::spawn(move || {
        let w: Vec<&str> = w.iter().map(String::as_str).collect();
        embed::sweep(&sys, &w, Some(hook), Some(c))
    });
    let mut interrupted: Option<PyErr> = None;
    let mut last = (usize::MAX, usize::MAX);
    while !worker.is_finished() {
        py.detach(|| std::thread::sleep(std::time::Duration::from_millis(100)));
        if interrupted.is_none() {
            if let Err(e) = py.check_signals() {
                cancel.store(true, Ordering::Relaxed);
                interrupted = Some(e);
            }
        }
        let now = (done.load(Ordering::Relaxed), total.load(Ordering::Relaxed));
        if let (Some(cb), None) = (&progress, &interrupted) {
            if now != last && now.1 > 0 {
                last = now;
                if let Err(e) = cb.call1(py, now) {
                    // The callback's exception (KeyboardInterrupt raised in it, too) stops
                    // the sweep as a signal does, once the worker has written its chunk.
                    cancel.store(true, Ordering::Relaxed);
                    interrupted = Some(e);
                }
            }
        }
    }
    let result = worker
        .join()
        .map_err(|_| UnderactuatedError::new_err("internal: the sweep's thread panicked"))?;
    if let Some(e) = interrupted {
        return Err(e);
    }
    let files = result.map_err(err)?;
    if let Some(cb) = &progress {
        let now = (done.load(Ordering::Relaxed), total.load(Ordering::Relaxed));
        cb.call1(py, now)?;
    }
    Ok((files.summary.to_string(), files.runs_csv))
}

/// The real-time controller object.
#[pyclass(name = "_Controller", module = "underactuated._native", frozen)]
struct PyController {
    c: Mutex<Box<dyn embed::DynController>>,
    n: usize,
}

fn mode_name(m: controller::ControlMode) -> &'static str {
    match m {
        controller::ControlMode::Swing => "swing",
        controller::ControlMode::Excite => "excite",
        controller::ControlMode::Braking => "braking",
        controller::ControlMode::Caught => "caught",
        controller::ControlMode::Fault => "fault",
    }
}

fn slice<'a>(a: &'a PyReadonlyArray1<'_, f64>, what: &str) -> PyResult<&'a [f64]> {
    a.as_slice()
        .map_err(|e| UnderactuatedError::new_err(format!("{what}: {e}")))
}

#[pymethods]
impl PyController {
    #[new]
    fn new(py: Python<'_>, system: &PySystem, words: Vec<String>) -> PyResult<Self> {
        let c = with_words(py, system, &words, embed::controller)?;
        Ok(Self {
            n: c.n_active(),
            c: Mutex::new(c),
        })
    }

    #[getter]
    fn n_active(&self) -> usize {
        self.n
    }

    #[getter]
    fn estimates_velocities(&self) -> bool {
        self.lock().estimates_velocities()
    }

    #[getter]
    fn period(&self) -> Option<f64> {
        self.lock().period()
    }

    #[pyo3(signature = (t0, q, qdot=None))]
    fn reset(
        &self,
        t0: f64,
        q: PyReadonlyArray1<'_, f64>,
        qdot: Option<PyReadonlyArray1<'_, f64>>,
    ) -> PyResult<()> {
        let qd = match &qdot {
            Some(v) => Some(slice(v, "qdot")?),
            None => None,
        };
        self.lock()
            .reset(t0, slice(&q, "q")?, qd)
            .map_err(embed_err)
    }

    /// One sample: `(u, mode, brake, impulse, v, energy, cost_ratio, estimate)`.
    #[allow(clippy::type_complexity)]
    #[pyo3(signature = (t, q, qdot=None))]
    fn update<'py>(
        &self,
        py: Python<'py>,
        t: f64,
        q: PyReadonlyArray1<'py, f64>,
        qdot: Option<PyReadonlyArray1<'py, f64>>,
    ) -> PyResult<(
        Bound<'py, PyArray1<f64>>,
        &'static str,
        bool,
        bool,
        f64,
        f64,
        Option<f64>,
        Bound<'py, PyArray1<f64>>,
    )> {
        let qd = match &qdot {
            Some(v) => Some(slice(v, "qdot")?),
            None => None,
        };
        let u = new_array(py, self.n);
        let est = new_array(py, 2 * self.n + 2);
        let out = {
            // SAFETY: the arrays were created here and are not shared until returned.
            let (us, es) = unsafe { (u.as_slice_mut(), est.as_slice_mut()) };
            let (us, es) = (us.expect("contiguous"), es.expect("contiguous"));
            self.lock()
                .step(t, slice(&q, "q")?, qd, us, Some(es))
                .map_err(embed_err)?
        };
        Ok((
            u,
            mode_name(out.mode),
            out.brake,
            out.impulse,
            out.v,
            out.energy,
            out.cost_ratio,
            est,
        ))
    }

    #[getter]
    fn fault(&self) -> Option<String> {
        self.lock().fault().map(|f| f.to_string())
    }

    #[getter]
    fn fault_kind(&self) -> Option<&'static str> {
        self.lock().fault().map(|f| f.kind.name())
    }

    #[getter]
    fn t_switch(&self) -> Option<f64> {
        self.lock().t_switch()
    }
}

impl PyController {
    fn lock(&self) -> std::sync::MutexGuard<'_, Box<dyn embed::DynController>> {
        relock(&self.c)
    }
}

/// The simulator's plant, stepped by the caller.
#[pyclass(name = "_Plant", module = "underactuated._native", frozen)]
struct PyPlant {
    p: Mutex<Box<dyn embed::DynPlant>>,
    n: usize,
}

impl PyPlant {
    fn lock(&self) -> std::sync::MutexGuard<'_, Box<dyn embed::DynPlant>> {
        relock(&self.p)
    }
}

#[pymethods]
impl PyPlant {
    #[new]
    fn new(py: Python<'_>, system: &PySystem, words: Vec<String>) -> PyResult<Self> {
        let p = with_words(py, system, &words, embed::plant)?;
        Ok(Self {
            n: p.n_active(),
            p: Mutex::new(p),
        })
    }

    #[getter]
    fn t(&self) -> f64 {
        self.lock().time()
    }

    #[getter]
    fn state<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let x = new_array(py, 2 * self.n + 2);
        // SAFETY: created here, not shared until returned.
        let xs = unsafe { x.as_slice_mut() }.expect("contiguous");
        self.lock().state(xs).map_err(embed_err)?;
        Ok(x)
    }

    fn set_state(&self, t: f64, x: PyReadonlyArray1<'_, f64>) -> PyResult<()> {
        self.lock().set_state(t, slice(&x, "x")?).map_err(embed_err)
    }

    /// `dt` seconds under the torques `u`: the angles and the velocities after.
    fn step<'py>(
        &self,
        py: Python<'py>,
        dt: f64,
        u: PyReadonlyArray1<'py, f64>,
    ) -> PyResult<Pair<'py>> {
        let q = new_array(py, self.n + 1);
        let qd = new_array(py, self.n + 1);
        {
            // SAFETY: created here, not shared until returned.
            let (qs, qds) = unsafe { (q.as_slice_mut(), qd.as_slice_mut()) };
            self.lock()
                .step(
                    dt,
                    slice(&u, "u")?,
                    qs.expect("contiguous"),
                    qds.expect("contiguous"),
                )
                .map_err(embed_err)?;
        }
        Ok((q, qd))
    }

    fn set_brake(&self, on: bool) {
        self.lock().set_brake(on)
    }

    #[getter]
    fn energy(&self) -> f64 {
        self.lock().energy()
    }
}

/// The options of a command: `(long, help, default, choices, flag)` per option.
#[pyfunction]
#[allow(clippy::type_complexity)]
fn _options(command: &str) -> PyResult<Vec<(String, String, Option<String>, Vec<String>, bool)>> {
    let o = embed::options(command)
        .ok_or_else(|| UnderactuatedError::new_err(format!("no command `{command}`")))?;
    Ok(o.into_iter()
        .map(|o| (o.long, o.help, o.default, o.choices, o.flag))
        .collect())
}

/// The linked systems' names.
#[pyfunction]
fn names() -> Vec<&'static str> {
    embed::names(&systems::REGISTRY).to_vec()
}

/// The extension module.
#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add(
        "UnderactuatedError",
        m.py().get_type::<UnderactuatedError>(),
    )?;
    m.add_class::<PySystem>()?;
    m.add_class::<PyRun>()?;
    m.add_class::<PyController>()?;
    m.add_class::<PyPlant>()?;
    m.add_function(wrap_pyfunction!(_simulate, m)?)?;
    m.add_function(wrap_pyfunction!(_check_gains, m)?)?;
    m.add_function(wrap_pyfunction!(_tune, m)?)?;
    m.add_function(wrap_pyfunction!(_sweep, m)?)?;
    m.add_function(wrap_pyfunction!(_options, m)?)?;
    m.add_function(wrap_pyfunction!(names, m)?)?;
    Ok(())
}
