//! `System`: a linked system or an interpreted description file, its facts, terms over
//! many states or one, linearization, drawing and parameters, through the erased visitors.

use super::*;

/// A linked system, or a description file loaded into the interpreted model.
#[pyclass(name = "System", module = "underactuated._native", frozen)]
pub(crate) struct PySystem {
    pub(crate) sys: AnySystem,
}

/// What a visitor needs to read of a system: names, parameters, the upright and start.
pub(crate) struct Facts {
    pub(crate) params: Vec<(&'static str, f64)>,
    pub(crate) upright: Option<Vec<f64>>,
    pub(crate) x0: Option<Vec<f64>>,
    pub(crate) evaluation: Option<String>,
}

pub(crate) struct FactsV;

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
pub(crate) fn controller_hanging<const N: usize>(q1: Vector<N>, up: f64) -> controller::State<N> {
    let pi = std::f64::consts::PI;
    let down = if up - pi > -1.5 * pi {
        up - pi
    } else {
        up + pi
    };
    controller::State::new(q1, down, Vector::zeros(), 0.0)
}

/// Flat outputs of the terms over `n` states, row-major per state.
pub(crate) struct TermsOut<'a> {
    pub(crate) m11: &'a mut [f64],
    pub(crate) m12: &'a mut [f64],
    pub(crate) m22: &'a mut [f64],
    pub(crate) h1: &'a mut [f64],
    pub(crate) h2: &'a mut [f64],
    pub(crate) b: &'a mut [f64],
    pub(crate) a: &'a mut [f64],
    pub(crate) f: &'a mut [f64],
    pub(crate) e: &'a mut [f64],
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
pub(crate) struct TermsV<'a> {
    pub(crate) q: &'a [f64],
    pub(crate) qd: &'a [f64],
    pub(crate) out: TermsOut<'a>,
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
pub(crate) struct LinV<'a>(&'a [f64], &'a [f64]);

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
pub(crate) struct DrawV<'a>(&'a [f64]);

pub(crate) type Drawn = Option<(usize, Vec<&'static str>, Vec<[usize; 2]>, Vec<f64>)>;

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
pub(crate) struct WithParamsV(Vec<f64>);

impl Visitor for WithParamsV {
    type Output = Option<AnySystem>;
    fn visit<const N: usize, S: System<N> + Clone + Send + Sync + 'static>(
        self,
        s: &S,
    ) -> Option<AnySystem> {
        AnySystem::new(s.with_parameters(&self.0)?)
    }
}
pub(crate) fn new_array<'py>(py: Python<'py>, len: usize) -> Bound<'py, PyArray1<f64>> {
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
