//! # hbond-py: the Python wheel `hbond`
//!
//! A thin pyo3 layer over `hbond-core` (the model) and `hbond-cli` (scenes,
//! runs and output files); no model logic lives here. The native module is
//! `hbond._hbond`; the package `hbond` (`python/hbond/`) re-exports it and
//! ships the stubs and `py.typed`.
//!
//! - [`scene`]: `hbond.Scene`, scenes from dicts, YAML text or files;
//! - [`sweep`]: the sweep core behind `hbond.sweep`, `hbond.calibrate`
//!   and `hbond.ensemble` (threads or Dask, in `python/hbond/_distributed.py`);
//! - [`result`]: `hbond.run` and `hbond.Result`;
//! - [`model`]: `hbond.Model`, the material point;
//! - [`points`]: `hbond.MaterialPoints`, batched material points for a
//!   finite-element code;
//! - [`conv`]: conversions between Python objects, numpy arrays and Rust;
//! - [`errors`]: `hbond.HbondError`, its subclasses `hbond.InvalidInput`
//!   and `hbond.PointFailure`, and the panic guard.
//!
//! Long calls release the GIL; no Rust panic reaches Python.

#![warn(missing_docs)]

pub mod conv;
pub mod errors;
pub mod model;
pub mod points;
pub mod result;
pub mod scene;
pub mod sweep;

use pyo3::prelude::*;

/// The default scene, the paper's bonded biaxial test, as an
/// :class:`hbond.Scene` (what ``hbond run`` runs with no scene file).
#[pyfunction]
fn default_scene() -> scene::PyScene {
    scene::PyScene {
        inner: hbond_io::scene::default_scene(),
    }
}

/// The native module `hbond._hbond`.
#[pymodule]
fn _hbond(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    let err = py.get_type::<errors::HbondError>();
    err.setattr("result", py.None())?;
    err.setattr("point", py.None())?;
    err.setattr("step_factor", py.None())?;
    m.add("HbondError", err)?;
    m.add("InvalidInput", py.get_type::<errors::InvalidInput>())?;
    m.add("PointFailure", py.get_type::<errors::PointFailure>())?;
    m.add_class::<scene::PyScene>()?;
    m.add_class::<result::PyRunResult>()?;
    m.add_class::<model::PyModel>()?;
    m.add_class::<points::PyMaterialPoints>()?;
    m.add_function(wrap_pyfunction!(result::run, m)?)?;
    m.add_function(wrap_pyfunction!(default_scene, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::_sweep_plan, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::_sweep_run, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::_sweep_columns, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::_sweep_out, m)?)?;
    m.add_class::<sweep::PySweepRow>()?;
    m.add_class::<sweep::PySweepOut>()?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
