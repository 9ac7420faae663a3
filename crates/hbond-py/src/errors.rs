//! The Python exceptions of the package, and the conversions into them.
//!
//! Every error of hbond reaches Python as `hbond.HbondError`, a subclass of
//! `ValueError`, with the same message as the CLI's: the field by its scene
//! path and the reason. Two subclasses say what kind of error it is, so
//! that a caller catches by type:
//!
//! - `hbond.InvalidInput`, an invalid scene, parameter or argument, with
//!   its `field` (the scene path, `material.bond.strength.shear`, or the
//!   argument, `de[2, 1]`);
//! - `hbond.PointFailure`, a material point that could not be integrated
//!   (the MGIS error report, `hbond_core::PointFailure`), with its `point`
//!   and the proposed `step_factor`.
//!
//! A Rust panic never crosses into Python: [`catch`] turns it into an
//! `HbondError` that says it is a bug.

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

pyo3::create_exception!(
    hbond,
    InvalidInput,
    HbondError,
    "An invalid input: a scene key, a parameter or an argument that is refused.\n\n\
``field`` names it, by its scene path (``material.bond.strength.shear``, \
``stages[1].steps``) or as the argument (``n``, ``de[2, 1]``); the message says \
the value and why it is refused. A NaN or infinite increment of \
:meth:`MaterialPoints.integrate` is one (``field`` ``de[i, k]``), with the \
``point`` it belongs to: no cut of the step helps."
);

pyo3::create_exception!(
    hbond,
    PointFailure,
    HbondError,
    "A material point that could not be integrated (the MGIS error report).\n\n\
``point`` is the index of the first point that failed, ``step_factor`` the \
proposed factor (< 1) on the step: integrate again with the step cut by it. \
The committed state of every point is unchanged."
);

/// An `HbondError` with `message`.
pub(crate) fn hbond_error(message: impl Into<String>) -> PyErr {
    HbondError::new_err(message.into())
}

/// `err` with the attributes `attrs` set on its value.
fn with_attrs<'py, const N: usize>(
    py: Python<'py>,
    err: PyErr,
    attrs: [(&str, Bound<'py, PyAny>); N],
) -> PyErr {
    let v = err.value(py);
    for (k, a) in attrs {
        if let Err(e) = v.setattr(k, a) {
            return e;
        }
    }
    err
}

/// An `InvalidInput` naming `field`, with `message` (which names it too).
pub(crate) fn invalid_input(field: impl std::fmt::Display, message: impl Into<String>) -> PyErr {
    Python::attach(|py| {
        let field = field.to_string().into_pyobject(py).map(|f| f.into_any());
        match field {
            Ok(f) => with_attrs(py, InvalidInput::new_err(message.into()), [("field", f)]),
            Err(e) => e.into(),
        }
    })
}

/// The `InvalidInput` of a non-finite component `k` of the increment of
/// point `i` in the `(n, 3)` argument `name`, with that `point`: an
/// argument error, which no cut of the step helps (`step_factor` is `None`).
pub(crate) fn non_finite_increment(name: &str, i: usize, k: usize, value: f64) -> PyErr {
    let field = format!("{name}[{i}, {k}]");
    let err = invalid_input(
        &field,
        format!(
            "invalid value for `{field}`: {value}: the strain increment of material point {i} \
             must be finite (an argument error: cutting the step does not help)"
        ),
    );
    Python::attach(|py| match i.into_pyobject(py) {
        Ok(p) => with_attrs(py, err, [("point", p.into_any())]),
        Err(e) => e.into(),
    })
}

/// The `PointFailure` of a failed point, with its `point` and `step_factor`.
pub(crate) fn point_failure(f: &hbond_core::PointFailure) -> PyErr {
    Python::attach(|py| {
        let attrs = (f.point.into_pyobject(py), f.step_factor.into_pyobject(py));
        match attrs {
            (Ok(p), Ok(s)) => with_attrs(
                py,
                PointFailure::new_err(f.to_string()),
                [("point", p.into_any()), ("step_factor", s.into_any())],
            ),
            (Err(e), _) => e.into(),
            (_, Err(e)) => e.into(),
        }
    })
}

/// A scene error, rendered as the CLI renders it: an `InvalidInput` naming
/// the key (`scene` for the scene as a whole).
pub(crate) fn scene_error(e: &SceneError) -> PyErr {
    scene_input(e, e.to_string())
}

/// The `InvalidInput` of the scene error `e`, with `message`.
pub(crate) fn scene_input(e: &SceneError, message: String) -> PyErr {
    let field = match e.path.as_str() {
        "" | "." => "scene",
        p => p,
    };
    invalid_input(field, message)
}

/// An error of the core: an `InvalidInput` naming the field for an invalid
/// parameter, else an `HbondError` (a stage that cannot be held).
pub(crate) fn core_error(e: &hbond_core::HbondError) -> PyErr {
    match e {
        hbond_core::HbondError::InvalidParameter { field, .. } => {
            invalid_input(field, e.to_string())
        }
        _ => hbond_error(e.to_string()),
    }
}

/// An error of a run: an `InvalidInput` for an invalid scene or parameter,
/// else an `HbondError`.
pub(crate) fn run_error(e: &RunError) -> PyErr {
    match e {
        RunError::Scene(s) => scene_input(s, e.to_string()),
        RunError::Model(hbond_core::HbondError::InvalidParameter { field, .. }) => {
            invalid_input(field, e.to_string())
        }
        _ => hbond_error(e.to_string()),
    }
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
