//! The sweep core of `hbond_io::sweep` for Python: the private functions
//! behind `hbond.sweep`, `hbond.calibrate` and `hbond.ensemble`
//! (`python/hbond/_distributed.py`), which schedule the runs on threads or
//! as Dask tasks.
//!
//! - `_sweep_plan(scene, axes)` checks the axes and validates every
//!   combination's scene before anything runs, exactly as `hbond sweep`
//!   does, and returns the combinations with their resolved scenes;
//! - `_sweep_run(scene, combination, keep)` runs one of them (GIL
//!   released) and returns its row (a `_SweepRow`: the `SweepRow` of
//!   `sweep.csv`, indexed by column name, pickled as its CSV record) and
//!   its `hbond.Result` when asked;
//! - `_sweep_out(dir, scene, axes, ...)` opens the directory of a sweep
//!   (`hbond_io::sweep_dir`: refused, replaced or resumed as `hbond sweep`
//!   does) and returns a `_SweepOut`, which appends each row to
//!   `sweep.csv` as its run finishes (with the run's directory when the
//!   results are kept) and gives back the rows of a resumed sweep.

use crate::conv;
use crate::errors::{detached, guarded, hbond_error, invalid_input};
use crate::result::PyRunResult;
use crate::scene::{scene_from, PyScene};
use hbond_io::run::RunOptions;
use hbond_io::sweep::{
    run_one, Axis, Combination, Field, Sweep, SweepCsv, SweepRow, SWEEP_COLUMNS,
};
use hbond_io::sweep_dir::{self, Existing, Hints, SweepSpec};
use pyo3::exceptions::PyKeyError;
use pyo3::prelude::*;
use pyo3::types::{PyString, PyTuple, PyType};
use serde_yaml::Value;
use std::path::PathBuf;

/// A value of a sweep as the YAML scalar the CLI would be given: a `str`
/// is YAML text, as on the command line (`"4e5"` is a number); a number, a
/// bool or `None` is written exactly (floats in a form that reads back to
/// the same bits); a list is written in flow form.
fn value_text(obj: &Bound<'_, PyAny>, key: &str) -> PyResult<String> {
    if let Ok(s) = obj.cast::<PyString>() {
        return Ok(s.to_str()?.trim().to_string());
    }
    yaml_text(&conv::to_value(obj, key)?, key)
}

fn yaml_text(v: &Value, key: &str) -> PyResult<String> {
    match v {
        Value::Sequence(items) => {
            let parts: PyResult<Vec<String>> = items.iter().map(|x| yaml_text(x, key)).collect();
            Ok(format!("[{}]", parts?.join(", ")))
        }
        Value::Mapping(_) | Value::Tagged(_) => Err(invalid_input(
            key,
            format!(
            "`{key}`: a mapping is not a sweep value; sweep a scalar or a list at its dotted path"
        ),
        )),
        _ => serde_yaml::to_string(v)
            .map(|s| s.trim_end().to_string())
            .map_err(|e| hbond_error(format!("`{key}`: cannot write the value as YAML: {e}"))),
    }
}

/// A planned run: `(run, dir, label, values, scene)`.
type Planned = (usize, String, String, Vec<String>, PyScene);

/// An axis from Python: its keys, and its points of one value per key.
type PyAxis<'py> = (Vec<String>, Vec<Vec<Bound<'py, PyAny>>>);

/// The sweep of `axes` from Python, each `(keys, points)`, checked.
fn sweep_of(axes: &[PyAxis<'_>]) -> PyResult<Sweep> {
    let mut out = Vec::with_capacity(axes.len());
    for (keys, points) in axes {
        let mut pts = Vec::with_capacity(points.len());
        for p in points {
            let vals: PyResult<Vec<String>> = p
                .iter()
                .zip(keys.iter().cycle())
                .map(|(v, k)| value_text(v, k))
                .collect();
            pts.push(vals?);
        }
        out.push(
            Axis::linked(keys.clone(), pts).map_err(|e| invalid_input("axes", e.to_string()))?,
        );
    }
    Sweep::new(out).map_err(|e| invalid_input("axes", e.to_string()))
}

/// Plan a sweep of `scene` over `axes`, each `(keys, points)` with one
/// value per key in every point. Returns the swept keys and every
/// combination with its resolved scene; raises `HbondError` when an axis
/// is malformed or when a combination is invalid (listing every invalid
/// one, naming the key, the value and the reason).
#[pyfunction]
#[pyo3(signature = (scene, axes))]
pub fn _sweep_plan(
    scene: Option<&Bound<'_, PyAny>>,
    axes: Vec<PyAxis<'_>>,
) -> PyResult<(Vec<String>, Vec<Planned>)> {
    guarded(|| {
        let base = scene_from(scene)?;
        let sweep = sweep_of(&axes)?;
        let text = base.to_yaml();
        // The CLI says which `--set` put a value there; here it is the grid's.
        let scenes = sweep
            .resolve(&text, &[])
            .map_err(|e| hbond_error(e.to_string().replace("(from `--set ", "(from `")))?;
        let planned = sweep
            .combinations()
            .iter()
            .zip(scenes)
            .map(|(c, inner)| {
                (
                    c.run,
                    c.dir.clone(),
                    c.label.clone(),
                    c.values.clone(),
                    PyScene { inner },
                )
            })
            .collect();
        Ok((sweep.keys(), planned))
    })
}

/// The row of one run of a sweep: a row of `sweep.csv`.
///
/// ``row[name]`` gives ``run``, ``dir``, ``label`` or a column of
/// ``sweep.csv`` after the swept keys (a figure the run does not have is
/// NaN). It pickles as its CSV record, read back by the reader of
/// ``sweep.csv``, so a row from a Dask worker is the row it wrote.
#[pyclass(frozen, module = "hbond._hbond", name = "_SweepRow")]
pub struct PySweepRow {
    pub(crate) inner: SweepRow,
}

#[pymethods]
impl PySweepRow {
    fn __getitem__<'py>(&self, py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyAny>> {
        let c = &self.inner.combination;
        match name {
            "run" => return Ok(c.run.into_pyobject(py)?.into_any()),
            "dir" => return Ok(PyString::new(py, &c.dir).into_any()),
            "label" => return Ok(PyString::new(py, &c.label).into_any()),
            _ => {}
        }
        for (n, value) in self.inner.fields() {
            if n == name {
                return Ok(match value {
                    Field::Text(s) => PyString::new(py, s).into_any(),
                    Field::Float(x) => x.unwrap_or(f64::NAN).into_pyobject(py)?.into_any(),
                    Field::Int(n) => n.into_pyobject(py)?.into_any(),
                });
            }
        }
        Err(PyKeyError::new_err(name.to_string()))
    }

    fn __repr__(&self) -> String {
        let r = &self.inner;
        format!(
            "_SweepRow(run={}, label={:?}, status={:?})",
            r.combination.run,
            r.combination.label,
            r.status.as_str()
        )
    }

    fn __reduce__<'py>(
        slf: &Bound<'py, Self>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyTuple>)> {
        let record = slf.get().inner.record();
        Ok((
            slf.get_type().getattr("_from_record")?,
            PyTuple::new(slf.py(), [record])?,
        ))
    }

    /// The row of a CSV record of `sweep.csv` (used by ``pickle``).
    #[classmethod]
    fn _from_record(_cls: &Bound<'_, PyType>, record: Vec<String>) -> PyResult<Self> {
        SweepRow::from_record(&record)
            .map(|inner| PySweepRow { inner })
            .map_err(|e| hbond_error(format!("not a row of sweep.csv: {e}")))
    }
}

/// Run one planned combination `(run, dir, label, values)` of `scene`
/// (the GIL released) and return its row (a `_SweepRow`) and, when
/// `keep`, its `hbond.Result` (else `None`). A run that fails is a row
/// with its status and message, never an error.
#[pyfunction]
#[pyo3(signature = (scene, combination, keep = false))]
pub fn _sweep_run(
    py: Python<'_>,
    scene: PyRef<'_, PyScene>,
    combination: (usize, String, String, Vec<String>),
    keep: bool,
) -> PyResult<(PySweepRow, Option<PyRunResult>)> {
    let (run, dir, label, values) = combination;
    let combo = Combination {
        run,
        dir,
        label,
        values,
    };
    let inner = &scene.inner;
    let (row, result) = detached(py, || {
        let opts = RunOptions {
            keep_rows: keep,
            ..RunOptions::default()
        };
        run_one(inner, &combo, opts)
    })?;
    let result = if keep {
        result.map(|inner| PyRunResult { inner })
    } else {
        None
    };
    Ok((PySweepRow { inner: row }, result))
}

/// The output directory of a sweep, open: `sweep.csv` gets each row as
/// its run finishes, and each kept result its run's directory.
#[pyclass(module = "hbond._hbond", name = "_SweepOut")]
pub struct PySweepOut {
    dir: PathBuf,
    with_runs: bool,
    csv: Option<SweepCsv>,
    /// The rows of the runs finished before (a resumed sweep), in run order.
    done: Vec<SweepRow>,
    /// Every row: those done before, then those appended.
    rows: Vec<SweepRow>,
}

/// Open `dir` for the sweep of `scene` over `axes` (as `_sweep_plan`
/// takes them): created when missing; an existing sweep (or a run's
/// files) refused unless `force` (its files removed first, no other) or
/// `resume` (the same grid and scene, or an error naming what differs).
/// `keep`: each run's files go into its own directory, as `hbond sweep`
/// writes them.
#[pyfunction]
#[pyo3(signature = (dir, scene, axes, keep, force, resume))]
pub fn _sweep_out(
    py: Python<'_>,
    dir: PathBuf,
    scene: Option<&Bound<'_, PyAny>>,
    axes: Vec<PyAxis<'_>>,
    keep: bool,
    force: bool,
    resume: bool,
) -> PyResult<PySweepOut> {
    if force && resume {
        return Err(hbond_error(
            "force=True and resume=True: give one; force replaces the sweep in `out`, resume goes on with it",
        ));
    }
    let base = guarded(|| scene_from(scene))?;
    let sweep = guarded(|| sweep_of(&axes))?;
    let spec = SweepSpec::new(&base, &sweep);
    let existing = if force {
        Existing::Replace
    } else if resume {
        Existing::Resume
    } else {
        Existing::Refuse
    };
    let hints = Hints {
        force: "force=True",
        resume: "resume=True",
    };
    let opened = detached(py, || {
        sweep_dir::open(&dir, &spec, &sweep, existing, keep, hints)
    })?
    .map_err(|e| match e {
        hbond_io::sweep::SweepError::Dir(m) => hbond_error(format!("out: {m}")),
        e => hbond_error(e.to_string()),
    })?;
    Ok(PySweepOut {
        dir,
        with_runs: keep,
        csv: Some(opened.csv),
        rows: opened.done.clone(),
        done: opened.done,
    })
}

#[pymethods]
impl PySweepOut {
    /// The rows of the runs that finished before (a resumed sweep), in run
    /// order, each with its `hbond.Result` read back from its directory
    /// when the results are kept (else `None`). `scenes` are the planned
    /// scenes, in run order: a result records its run's scene.
    fn done(
        &self,
        py: Python<'_>,
        scenes: Vec<PyRef<'_, PyScene>>,
    ) -> PyResult<Vec<(PySweepRow, Option<PyRunResult>)>> {
        let mut out = Vec::with_capacity(self.done.len());
        for row in &self.done {
            let c = &row.combination;
            let scene = scenes
                .get(c.run)
                .ok_or_else(|| hbond_error(format!("run {} is not planned", c.run)))?;
            let has_result = matches!(
                row.status,
                hbond_io::sweep::SweepStatus::Completed | hbond_io::sweep::SweepStatus::Failed
            );
            let result = if self.with_runs && has_result {
                let (dir, inner) = (&self.dir, &scene.inner);
                let r = detached(py, || sweep_dir::read_run_result(dir, c, inner))?
                    .map_err(|e| hbond_error(e.to_string()))?;
                Some(PyRunResult { inner: r })
            } else {
                None
            };
            out.push((PySweepRow { inner: row.clone() }, result));
        }
        Ok(out)
    }

    /// Write a finished run: its directory (when the results are kept and
    /// it has a result), then its row, appended to `sweep.csv` and flushed.
    #[pyo3(signature = (row, result = None))]
    fn append(
        &mut self,
        py: Python<'_>,
        row: PyRef<'_, PySweepRow>,
        result: Option<PyRef<'_, PyRunResult>>,
    ) -> PyResult<()> {
        let Some(csv) = self.csv.as_mut() else {
            return Err(hbond_error("the sweep's output is finished"));
        };
        let (dir, with_runs, r) = (&self.dir, self.with_runs, &row.inner);
        let res = result.as_ref().map(|x| &x.inner);
        detached(py, || -> Result<(), String> {
            if let (true, Some(res)) = (with_runs, res) {
                sweep_dir::write_run(dir, &r.combination, res).map_err(|e| e.to_string())?;
            }
            csv.append(r).map_err(|e| e.to_string())
        })?
        .map_err(hbond_error)?;
        self.rows.push(row.inner.clone());
        Ok(())
    }

    /// Rewrite `sweep.csv` in run order (whole at every moment: written
    /// beside it and renamed), as `hbond sweep` does at its end.
    fn finish(&mut self, py: Python<'_>) -> PyResult<()> {
        let Some(csv) = self.csv.take() else {
            return Ok(());
        };
        let rows = &self.rows;
        detached(py, || csv.finish(rows))?.map_err(|e| hbond_error(e.to_string()))
    }
}

/// The columns of a sweep's row after the swept keys, in order.
#[pyfunction]
pub fn _sweep_columns() -> Vec<&'static str> {
    SWEEP_COLUMNS.to_vec()
}
