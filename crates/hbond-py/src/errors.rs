//! The one Python exception of the package, and the conversions into it.
//!
//! Every error of hbond reaches Python as `hbond.HbondError`, a subclass of
//! `ValueError`, with the same message as the CLI's: the field by its scene
//! path and the reason. A Rust panic never crosses into Python: [`catch`]
//! turns it into an `HbondError` that says it is a bug.

use hbond_io::run::RunError;
use hbond_io::scene::SceneError;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use std::panic::{catch_unwind, AssertUnwindSafe};

pyo3::create_exception!(
    hbond,
    HbondError,
    PyValueError,
    "Any error of hbond: an invalid scene or parameter, a stage that cannot be held, \
an output that cannot be written.\n\n\
A subclass of ``ValueError``. The message is the CLI's: it names the field by its \
scene path (``material.bond.strength.shear``) and says why it is refused. An error \
raised by ``hbond.run`` after the run started carries the partial results as its \
``result`` attribute (``None`` otherwise)."
);

/// An `HbondError` with `message`.
pub(crate) fn hbond_error(message: impl Into<String>) -> PyErr {
    HbondError::new_err(message.into())
}

/// A scene error, rendered as the CLI renders it.
pub(crate) fn scene_error(e: &SceneError) -> PyErr {
    hbond_error(e.to_string())
}

/// An error of the core (a parameter, a stage).
pub(crate) fn core_error(e: &hbond_core::HbondError) -> PyErr {
    hbond_error(e.to_string())
}

/// An error of a run.
pub(crate) fn run_error(e: &RunError) -> PyErr {
    hbond_error(e.to_string())
}

/// A Rust panic, caught: the message of the `HbondError` that replaces it.
#[derive(Debug)]
pub(crate) struct Panic(String);

impl Panic {
    /// The `HbondError` for Python.
    pub(crate) fn into_py_err(self) -> PyErr {
        hbond_error(format!(
            "internal error in hbond (this is a bug, please report it with the scene): {}",
            self.0
        ))
    }
}

/// Run `f`, turning a panic into a [`Panic`]. Safe to call with the GIL
/// released: nothing of Python is touched.
pub(crate) fn catch<T>(f: impl FnOnce() -> T) -> Result<T, Panic> {
    catch_unwind(AssertUnwindSafe(f)).map_err(|payload| {
        let msg = if let Some(s) = payload.downcast_ref::<&str>() {
            (*s).to_string()
        } else if let Some(s) = payload.downcast_ref::<String>() {
            s.clone()
        } else {
            "a panic without a message".to_string()
        };
        Panic(msg)
    })
}

/// Release the GIL, run `f`, and turn a panic into an `HbondError`.
pub(crate) fn detached<T: Send>(py: Python<'_>, f: impl FnOnce() -> T + Send) -> PyResult<T> {
    py.detach(|| catch(f)).map_err(Panic::into_py_err)
}

/// Run `f` with the GIL held, turning a panic into an `HbondError`.
pub(crate) fn guarded<T>(f: impl FnOnce() -> PyResult<T>) -> PyResult<T> {
    catch(f).map_err(Panic::into_py_err)?
}
