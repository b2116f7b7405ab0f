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

mod bench;
mod rig;
mod run;
mod system;

use bench::*;
use rig::*;
use run::*;
use system::*;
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
