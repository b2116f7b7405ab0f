//! `simulate`, `check_gains`, `tune` and `sweep` with the command line's words, the GIL
//! released, and the `_Run` a simulation returns.

use super::*;

/// A simulation's results.
#[pyclass(name = "_Run", module = "underactuated._native", frozen)]
pub(crate) struct PyRun {
    pub(crate) run: Box<dyn embed::DynRun>,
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
pub(crate) fn with_words<T: Send>(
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
pub(crate) fn relock<T: ?Sized>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|p| p.into_inner())
}

/// `simulate` with the command line's words.
#[pyfunction]
pub(crate) fn _simulate(py: Python<'_>, system: &PySystem, words: Vec<String>) -> PyResult<PyRun> {
    let run = with_words(py, system, &words, embed::simulate)?;
    Ok(PyRun { run })
}

/// `check-gains --json` with the command line's words: its JSON text.
#[pyfunction]
pub(crate) fn _check_gains(
    py: Python<'_>,
    system: &PySystem,
    words: Vec<String>,
) -> PyResult<String> {
    let js = with_words(py, system, &words, embed::check_gains)?;
    Ok(js.to_string())
}

/// `tune --json` with the command line's words: its JSON text and the verdict's message
/// (`None` when every start is caught and the gains are certified).
#[pyfunction]
pub(crate) fn _tune(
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
pub(crate) fn _sweep(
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
