//! The real-time controller and the simulator's plant, for a rig's loop written in Python.

use super::*;

/// The real-time controller object.
#[pyclass(name = "_Controller", module = "underactuated._native", frozen)]
pub(crate) struct PyController {
    pub(crate) c: Mutex<Box<dyn embed::DynController>>,
    pub(crate) n: usize,
}

pub(crate) fn mode_name(m: controller::ControlMode) -> &'static str {
    match m {
        controller::ControlMode::Swing => "swing",
        controller::ControlMode::Excite => "excite",
        controller::ControlMode::Braking => "braking",
        controller::ControlMode::Caught => "caught",
        controller::ControlMode::Fault => "fault",
    }
}

pub(crate) fn slice<'a>(a: &'a PyReadonlyArray1<'_, f64>, what: &str) -> PyResult<&'a [f64]> {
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
pub(crate) struct PyPlant {
    pub(crate) p: Mutex<Box<dyn embed::DynPlant>>,
    pub(crate) n: usize,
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
