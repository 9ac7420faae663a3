//! Conversions between Python objects and the Rust types of hbond.
//!
//! - Python → scene values: dicts, lists, strings, numbers, booleans and
//!   `None` become a `serde_yaml::Value`, which the CLI's scene parser then
//!   reads, so a dict is checked exactly like a YAML file and its errors
//!   carry the same messages.
//! - Rust → Python: serde types become dicts through `pythonize`; the rows of
//!   a run become dicts of 1-D numpy arrays whose keys are the CSV columns.

use crate::errors::{hbond_error, invalid_input};
use hbond_core::record::CellView;
use hbond_core::FailureMode;
use hbond_io::rows::{Kind, Row, Value as RowValue};
use numpy::{PyArray1, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyMapping, PySequence, PyString};
use serde_yaml::{Mapping, Value};

/// The field of the scene path `path` (`scene` for the whole scene).
fn field(path: &str) -> &str {
    if path.is_empty() {
        "scene"
    } else {
        path
    }
}

/// A Python object as a scene value; `path` names it in errors (`fabric.directions`).
pub(crate) fn to_value(obj: &Bound<'_, PyAny>, path: &str) -> PyResult<Value> {
    let at = |p: &str| {
        if p.is_empty() {
            "scene".to_string()
        } else {
            format!("`{p}`")
        }
    };
    if obj.is_none() {
        return Ok(Value::Null);
    }
    if obj.is_instance_of::<PyBool>() {
        return Ok(Value::Bool(obj.extract::<bool>()?));
    }
    if obj.is_instance_of::<PyInt>() {
        return int_value(obj, path);
    }
    if obj.is_instance_of::<PyFloat>() {
        return Ok(Value::Number(obj.extract::<f64>()?.into()));
    }
    if let Ok(s) = obj.cast::<PyString>() {
        return Ok(Value::String(s.to_str()?.to_string()));
    }
    if let Ok(map) = obj.cast::<PyMapping>() {
        let mut out = Mapping::new();
        for item in map.items()?.iter() {
            let (k, v): (Bound<'_, PyAny>, Bound<'_, PyAny>) = item.extract()?;
            let Ok(key) = k.cast::<PyString>() else {
                return Err(invalid_input(
                    field(path),
                    format!(
                        "{}: the key {} is a {}; keys must be strings",
                        at(path),
                        k.repr()?,
                        k.get_type().name()?
                    ),
                ));
            };
            let key = key.to_str()?.to_string();
            let sub = if path.is_empty() {
                key.clone()
            } else {
                format!("{path}.{key}")
            };
            out.insert(Value::String(key), to_value(&v, &sub)?);
        }
        return Ok(Value::Mapping(out));
    }
    // numpy arrays and scalars, through their plain Python form.
    if obj.hasattr("tolist")? {
        let plain = obj.call_method0("tolist")?;
        if !plain.get_type().is(obj.get_type()) {
            return to_value(&plain, path);
        }
    }
    if let Ok(seq) = obj.cast::<PySequence>() {
        let mut out = Vec::new();
        for (i, v) in seq.try_iter()?.enumerate() {
            out.push(to_value(&v?, &format!("{path}[{i}]"))?);
        }
        return Ok(Value::Sequence(out));
    }
    if obj.hasattr("__index__")? {
        return int_value(obj, path);
    }
    if obj.hasattr("__float__")? {
        return Ok(Value::Number(obj.extract::<f64>()?.into()));
    }
    Err(invalid_input(field(path), format!(
        "{}: invalid type: a Python {} is not a scene value (expected a dict, a list, a string, a number, a bool or None)",
        at(path),
        obj.get_type().name()?
    )))
}

fn int_value(obj: &Bound<'_, PyAny>, path: &str) -> PyResult<Value> {
    if let Ok(i) = obj.extract::<i64>() {
        return Ok(Value::Number(i.into()));
    }
    if let Ok(u) = obj.extract::<u64>() {
        return Ok(Value::Number(u.into()));
    }
    Err(invalid_input(
        field(path),
        format!("`{path}`: the integer {obj} is out of range"),
    ))
}

/// A serde value (a scene, a summary) as plain Python objects.
pub(crate) fn to_python<'py, T: serde::Serialize + ?Sized>(
    py: Python<'py>,
    v: &T,
) -> PyResult<Bound<'py, PyAny>> {
    pythonize::pythonize(py, v).map_err(|e| hbond_error(format!("cannot convert to Python: {e}")))
}

fn floats<'py>(py: Python<'py>, v: impl Iterator<Item = f64>) -> Bound<'py, PyAny> {
    PyArray1::from_vec(py, v.collect()).into_any()
}

fn ints<'py>(py: Python<'py>, v: impl Iterator<Item = usize>) -> Bound<'py, PyAny> {
    PyArray1::from_vec(py, v.map(|x| x as i64).collect()).into_any()
}

fn bools<'py>(py: Python<'py>, v: impl Iterator<Item = bool>) -> Bound<'py, PyAny> {
    PyArray1::from_vec(py, v.collect()).into_any()
}

/// An object array of Python strings (`None` for `None`).
fn strings<'py, S: AsRef<str>>(
    py: Python<'py>,
    v: impl Iterator<Item = Option<S>>,
) -> PyResult<Bound<'py, PyAny>> {
    let objs: Vec<Py<PyAny>> = v
        .map(|s| match s {
            Some(s) => PyString::new(py, s.as_ref()).into_any().unbind(),
            None => py.None(),
        })
        .collect();
    Ok(PyArray1::from_vec(py, objs).into_any())
}

/// A dict `column -> array`, keys in the order of `columns`.
fn dict<'py>(
    py: Python<'py>,
    columns: &[&str],
    arrays: Vec<Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    debug_assert_eq!(columns.len(), arrays.len());
    let d = PyDict::new(py);
    for (c, a) in columns.iter().zip(arrays) {
        d.set_item(*c, a)?;
    }
    Ok(d)
}

/// The rows of an output file as `{column: 1-D array}`, with the file's
/// columns in order: `float64` for floats, `int64` for whole numbers,
/// `bool`, and object arrays of `str` for text.
pub(crate) fn table<'py, R: Row>(py: Python<'py>, rows: &[R]) -> PyResult<Bound<'py, PyDict>> {
    let values: Vec<Vec<RowValue<'_>>> = rows.iter().map(Row::values).collect();
    let mut arrays = Vec::with_capacity(R::COLUMNS.len());
    for (k, kind) in R::KINDS.iter().enumerate() {
        let col = values.iter().map(|v| v[k]);
        arrays.push(match kind {
            Kind::Float => floats(
                py,
                col.map(|v| match v {
                    RowValue::Float(x) => x,
                    _ => f64::NAN,
                }),
            ),
            Kind::Int => ints(
                py,
                col.map(|v| match v {
                    RowValue::Int(i) => i as usize,
                    _ => 0,
                }),
            ),
            Kind::Bool => bools(py, col.map(|v| matches!(v, RowValue::Bool(true)))),
            Kind::Text => strings(
                py,
                col.map(|v| match v {
                    RowValue::Text(s) => Some(s),
                    _ => None,
                }),
            )?,
        });
    }
    dict(py, R::COLUMNS, arrays)
}

/// Columns of [`cell_views`].
pub(crate) const CELL_VIEW_COLUMNS: [&str; 24] = [
    "orientation_index",
    "replica",
    "orientation_deg",
    "d1",
    "d2",
    "alpha_deg",
    "fn1",
    "ft1",
    "fn2",
    "contact1",
    "contact2",
    "eps_n",
    "eps_t",
    "collapsed",
    "failed1",
    "failed2",
    "bonded1",
    "bonded2",
    "rnc1",
    "rnt1",
    "rs1",
    "rnc2",
    "rnt2",
    "rs2",
];

/// Every cell of a model (each orientation, each replica), one entry per
/// column of [`CELL_VIEW_COLUMNS`].
pub(crate) fn cell_views<'py>(py: Python<'py>, cells: &[CellView]) -> PyResult<Bound<'py, PyDict>> {
    let f = |g: &dyn Fn(&CellView) -> f64| floats(py, cells.iter().map(g));
    let mode = |m: &Option<FailureMode>| m.map(FailureMode::as_str);
    let arrays = vec![
        ints(py, cells.iter().map(|c| c.orientation_index)),
        ints(py, cells.iter().map(|c| c.replica)),
        f(&|c| c.orientation_deg),
        f(&|c| c.d1),
        f(&|c| c.d2),
        f(&|c| c.alpha_deg),
        f(&|c| c.fn1),
        f(&|c| c.ft1),
        f(&|c| c.fn2),
        strings(py, cells.iter().map(|c| Some(c.contact1.as_str())))?,
        strings(py, cells.iter().map(|c| Some(c.contact2.as_str())))?,
        f(&|c| c.eps_n),
        f(&|c| c.eps_t),
        bools(py, cells.iter().map(|c| c.collapsed)),
        strings(py, cells.iter().map(|c| mode(&c.failed1)))?,
        strings(py, cells.iter().map(|c| mode(&c.failed2)))?,
        bools(py, cells.iter().map(|c| c.bonded1)),
        bools(py, cells.iter().map(|c| c.bonded2)),
        f(&|c| c.rnc1),
        f(&|c| c.rnt1),
        f(&|c| c.rs1),
        f(&|c| c.rnc2),
        f(&|c| c.rnt2),
        f(&|c| c.rs2),
    ];
    dict(py, &CELL_VIEW_COLUMNS, arrays)
}

/// A 3-vector as a numpy array.
pub(crate) fn vector3<'py>(py: Python<'py>, v: [f64; 3]) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_slice(py, &v)
}

/// A 3×3 matrix as a numpy array.
pub(crate) fn matrix3<'py>(py: Python<'py>, m: [[f64; 3]; 3]) -> PyResult<Bound<'py, PyAny>> {
    let flat: Vec<f64> = m.iter().flatten().copied().collect();
    Ok(PyArray1::from_vec(py, flat).reshape([3, 3])?.into_any())
}

/// Three numbers `[d11, d22, d12]` from any sequence (a list, a tuple, a numpy array).
pub(crate) fn three(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<[f64; 3]> {
    let bad = || {
        invalid_input(
            what,
            format!(
                "invalid value for `{what}`: {}: expected three numbers [d11, d22, d12]",
                obj.repr()
                    .map(|r| r.to_string())
                    .unwrap_or_else(|_| "?".into())
            ),
        )
    };
    if obj.is_instance_of::<PyString>() {
        return Err(bad());
    }
    let v: Vec<f64> = if obj.hasattr("tolist").unwrap_or(false) {
        obj.call_method0("tolist")
            .and_then(|l| l.extract())
            .map_err(|_| bad())?
    } else {
        obj.extract().map_err(|_| bad())?
    };
    v.try_into().map_err(|_| bad())
}
