//! The sweep core of `hbond_io::sweep` for Python: the private functions
//! behind `hbond.sweep`, `hbond.calibrate` and `hbond.ensemble`
//! (`python/hbond/_distributed.py`), which schedule the runs on threads or
//! as Dask tasks.
//!
//! - `_sweep_plan(scene, axes)` checks the axes and validates every
//!   combination's scene before anything runs, exactly as `hbond sweep`
//!   does, and returns the combinations with their resolved scenes;
//! - `_sweep_run(scene, combination, keep)` runs one of them (GIL
//!   released) and returns its row, with the columns of `sweep.csv`, and
//!   its `hbond.Result` when asked.

use crate::conv;
use crate::errors::{detached, guarded, hbond_error};
use crate::result::PyRunResult;
use crate::scene::{scene_from, PyScene};
use hbond_io::run::RunOptions;
use hbond_io::sweep::{run_one, Axis, Combination, Field, Sweep, SWEEP_COLUMNS};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};
use serde_yaml::Value;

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
        Value::Mapping(_) | Value::Tagged(_) => Err(hbond_error(format!(
            "`{key}`: a mapping is not a sweep value; sweep a scalar or a list at its dotted path"
        ))),
        _ => serde_yaml::to_string(v)
            .map(|s| s.trim_end().to_string())
            .map_err(|e| hbond_error(format!("`{key}`: cannot write the value as YAML: {e}"))),
    }
}

/// A planned run: `(run, dir, label, values, scene)`.
type Planned = (usize, String, String, Vec<String>, PyScene);

/// An axis from Python: its keys, and its points of one value per key.
type PyAxis<'py> = (Vec<String>, Vec<Vec<Bound<'py, PyAny>>>);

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
        let mut out = Vec::with_capacity(axes.len());
        for (keys, points) in &axes {
            let mut pts = Vec::with_capacity(points.len());
            for p in points {
                let vals: PyResult<Vec<String>> = p
                    .iter()
                    .zip(keys.iter().cycle())
                    .map(|(v, k)| value_text(v, k))
                    .collect();
                pts.push(vals?);
            }
            out.push(Axis::linked(keys.clone(), pts).map_err(|e| hbond_error(e.to_string()))?);
        }
        let sweep = Sweep::new(out).map_err(|e| hbond_error(e.to_string()))?;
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

/// Run one planned combination `(run, dir, label, values)` of `scene`
/// (the GIL released) and return its row as a dict (`run`, `label`, then
/// the columns of `sweep.csv` after the swept keys; a figure the run does
/// not have is NaN) and, when `keep`, its `hbond.Result` (else `None`).
/// A run that fails is a row with its status and message, never an error.
#[pyfunction]
#[pyo3(signature = (scene, combination, keep = false))]
pub fn _sweep_run<'py>(
    py: Python<'py>,
    scene: PyRef<'py, PyScene>,
    combination: (usize, String, String, Vec<String>),
    keep: bool,
) -> PyResult<(Bound<'py, PyDict>, Option<PyRunResult>)> {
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
    let d = PyDict::new(py);
    d.set_item("run", row.combination.run)?;
    d.set_item("label", &row.combination.label)?;
    for (name, value) in row.fields() {
        match value {
            Field::Text(s) => d.set_item(name, s)?,
            Field::Float(x) => d.set_item(name, x.unwrap_or(f64::NAN))?,
            Field::Int(n) => d.set_item(name, n)?,
        }
    }
    let result = if keep {
        result.map(|inner| PyRunResult { inner })
    } else {
        None
    };
    Ok((d, result))
}

/// The columns of a sweep's row after the swept keys, in order.
#[pyfunction]
pub fn _sweep_columns() -> Vec<&'static str> {
    SWEEP_COLUMNS.to_vec()
}
