//! `hbond.run` and `hbond.Result`.

use crate::conv;
use crate::errors::{detached, hbond_error, run_error};
use crate::scene::{scene_from, PyScene};
use hbond_io::output::{write_result, RunResult};
use hbond_io::run::{run_scene, Progress, RunOptions};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict, PyType};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// Everything a run produced: the tables of ``history.csv``,
/// ``failures.csv`` and ``cells.csv`` as dicts of 1-D numpy arrays, and the
/// summary of ``summary.json``.
///
/// The dicts have exactly the CSV column names as keys, in the CSV order.
/// Number columns are ``float64`` (``int64`` for ``step``, ``contact`` and
/// ``iterations``, ``bool`` for ``collapsed``); text columns (``stage``,
/// ``mode``, ``contact1``, ``contact2``) are object arrays of ``str``. Each
/// access builds new arrays. Results pickle.
#[pyclass(frozen, module = "hbond", name = "Result")]
pub struct PyRunResult {
    pub(crate) inner: RunResult,
}

#[pymethods]
impl PyRunResult {
    /// The rows of ``history.csv``: one per written step (step 0 is the
    /// initial state), as ``{column: numpy.ndarray}``.
    #[getter]
    fn history<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        conv::table(py, &self.inner.history)
    }

    /// The rows of ``failures.csv``: one per bond failure, in order, as
    /// ``{column: numpy.ndarray}``.
    #[getter]
    fn failures<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        conv::table(py, &self.inner.failures)
    }

    /// The rows of ``cells.csv``: the cells of ``output.track_orientations_deg``
    /// at every written step, as ``{column: numpy.ndarray}``.
    #[getter]
    fn cells<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        conv::table(py, &self.inner.cells)
    }

    /// The content of ``summary.json`` as a dict: ``status`` (``completed``,
    /// ``failed`` or ``interrupted``), ``peak``, ``final``, failure counts,
    /// Newton statistics, wall time and the resolved scene.
    #[getter]
    fn summary<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        conv::to_python(py, &self.inner.summary)
    }

    /// The resolved scene that was run.
    #[getter]
    fn scene(&self) -> PyScene {
        PyScene {
            inner: self.inner.scene.clone(),
        }
    }

    /// The tables as pandas DataFrames: ``{"history": ..., "failures": ...,
    /// "cells": ...}``. Raises ``ImportError`` when pandas is not installed.
    fn to_pandas<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let pandas = py.import("pandas").map_err(|e| {
            let err = pyo3::exceptions::PyImportError::new_err(
                "hbond.Result.to_pandas() needs pandas, which is not installed: `pip install pandas`",
            );
            err.set_cause(py, Some(e));
            err
        })?;
        let frame = pandas.getattr("DataFrame")?;
        let out = PyDict::new(py);
        out.set_item("history", frame.call1((self.history(py)?,))?)?;
        out.set_item("failures", frame.call1((self.failures(py)?,))?)?;
        out.set_item("cells", frame.call1((self.cells(py)?,))?)?;
        Ok(out)
    }

    /// Write the files the CLI writes (``history.csv``, ``failures.csv``,
    /// ``cells.csv``, ``summary.json``, ``scene.yaml``) into ``dir``, which
    /// is created if needed. The CSV files are byte for byte those of
    /// ``hbond run`` on the same scene; the saved scene records ``dir`` as
    /// its ``output.dir``, as ``hbond run -o dir`` does.
    ///
    /// As ``hbond run``, it refuses a directory that holds another run's
    /// results (``history.csv``, ``summary.json``, ... or figures), naming
    /// them; ``force=True`` removes those files first and touches no other.
    #[pyo3(signature = (dir, force = false))]
    fn save(&self, py: Python<'_>, dir: PathBuf, force: bool) -> PyResult<()> {
        let inner = &self.inner;
        detached(py, || {
            hbond_io::dir::prepare(&dir, force, "force=True").map_err(|e| e.to_string())?;
            let mut r = inner.clone();
            r.scene.output.dir = Some(dir.clone());
            r.summary.scene.output.dir = Some(dir.clone());
            write_result(&dir, &r).map_err(|e| e.to_string())
        })?
        .map_err(hbond_error)
    }

    fn __repr__(&self) -> String {
        let s = &self.inner.summary;
        format!(
            "hbond.Result(name={:?}, status={:?}, steps={}, failures={}, peak_q={:e})",
            s.name,
            s.status.as_str(),
            s.steps,
            s.failures.total,
            s.peak.q
        )
    }

    fn __reduce__<'py>(
        slf: &Bound<'py, Self>,
    ) -> PyResult<(Bound<'py, PyAny>, (Bound<'py, PyBytes>,))> {
        let py = slf.py();
        let inner = &slf.get().inner;
        let state = detached(py, || serde_json::to_vec(inner))?
            .map_err(|e| hbond_error(format!("cannot pickle the result: {e}")))?;
        Ok((
            slf.get_type().getattr("_from_state")?,
            (PyBytes::new(py, &state),),
        ))
    }

    /// Rebuild a pickled result (used by ``pickle``).
    #[classmethod]
    fn _from_state(cls: &Bound<'_, PyType>, state: &[u8]) -> PyResult<Self> {
        let inner: RunResult = detached(cls.py(), || serde_json::from_slice(state))?
            .map_err(|e| hbond_error(format!("cannot unpickle the result: {e}")))?;
        Ok(PyRunResult { inner })
    }
}

/// Run a scene and return its :class:`Result`.
///
/// ``scene`` is a dict in the scene format of the CLI, YAML text, a path to
/// a YAML file, an :class:`hbond.Scene`, or ``None`` for the built-in
/// default scene (the paper's bonded biaxial test, as ``hbond run``).
/// Nothing is written to disk; call :meth:`Result.save` for the CLI's
/// files.
///
/// The GIL is released while the model runs, so runs in a
/// ``ThreadPoolExecutor`` use several cores; Ctrl-C interrupts the run.
///
/// With ``fabric.directions: "auto"`` a pilot run first chooses the count
/// for the target ``fabric.error`` (docs/theory.md §11.1);
/// ``summary["directions_choice"]`` says how, and a ``UserWarning`` names
/// the count to use when the run's own estimate ends above the target.
///
/// Raises ``hbond.HbondError`` for an invalid scene, naming the field. When a
/// stage cannot be held, the ``HbondError`` carries the results computed up
/// to then as its ``result`` attribute.
///
/// >>> r = hbond.run({"fabric": {"directions": 90},
/// ...                "stages": [{"type": "isotropic", "pressure": 1e5, "steps": 10}]})
/// >>> r.summary["status"], len(r.history["step"])
/// ('completed', 11)
#[pyfunction]
#[pyo3(signature = (scene = None))]
pub fn run(py: Python<'_>, scene: Option<&Bound<'_, PyAny>>) -> PyResult<PyRunResult> {
    let scene = crate::errors::guarded(|| scene_from(scene))?;
    let interrupt = Arc::new(AtomicBool::new(false));
    let signal: Mutex<Option<PyErr>> = Mutex::new(None);
    let outcome = detached(py, || {
        // Poll Python's signal handlers (Ctrl-C) a few times a second.
        let mut last = Instant::now();
        let mut on_progress = |_: &Progress<'_>| {
            if last.elapsed() < Duration::from_millis(100) {
                return;
            }
            last = Instant::now();
            if let Err(e) = Python::attach(|py| py.check_signals()) {
                if let Ok(mut slot) = signal.lock() {
                    *slot = Some(e);
                }
                interrupt.store(true, Ordering::SeqCst);
            }
        };
        let opts = RunOptions {
            dir: None,
            keep_rows: true,
            progress: Some(&mut on_progress),
            interrupt: Some(interrupt.clone()),
            checkpoint_every: 0,
        };
        run_scene(&scene, opts)
    })?;
    if let Some(e) = signal.into_inner().ok().flatten() {
        return Err(e);
    }
    // `directions: auto` whose run ended above its target: say so, and the count to use.
    let result = match &outcome {
        Ok(r) => Some(r),
        Err(f) => f.partial(),
    };
    if let Some(w) = result
        .and_then(|r| r.summary.directions_choice.as_ref())
        .and_then(|c| c.warning())
    {
        let category = py.get_type::<pyo3::exceptions::PyUserWarning>();
        PyErr::warn(
            py,
            &category,
            &std::ffi::CString::new(format!("hbond: {w}")).unwrap_or_default(),
            1,
        )?;
    }
    match outcome {
        Ok(inner) => Ok(PyRunResult { inner }),
        Err(f) => {
            let err = run_error(&f.error);
            let partial = match f.partial {
                Some(inner) => Py::new(py, PyRunResult { inner: *inner })?.into_any(),
                None => py.None(),
            };
            err.value(py).setattr("result", partial)?;
            Err(err)
        }
    }
}
