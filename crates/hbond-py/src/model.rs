//! `hbond.Model`: the material point, for driving the model by hand.

use crate::conv;
use crate::errors::{core_error, detached, hbond_error, scene_error};
use hbond_core::driver::{Driver, Recorder};
use hbond_core::params::Stage;
use hbond_io::rows::HistoryRow;
use hbond_io::scene::{self, SceneError};
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyMapping};
use serde_yaml::{Mapping, Value};

/// The H-bond material point: a statistical set of cells, one per
/// orientation, under a homogeneous strain.
///
/// ``Model(material=None, fabric=None, numerics=None)`` takes the sections
/// of a scene as dicts; a section left out (or a key left out of one) takes
/// the default scene's value. Every orientation is simulated (no mirror
/// reduction), so any strain path, shear included, may be applied.
///
/// Components are ordered ``[11, 22, 12]`` (tensor shear component),
/// compression positive, stresses in Pa.
///
/// A model is used from one thread at a time (a call from a second thread
/// while one runs raises ``RuntimeError``); :meth:`copy` gives independent
/// models for parallel probes.
///
/// >>> m = hbond.Model(fabric={"directions": 90})
/// >>> s = m.strain_increment([1e-4, 1e-4, 0.0])    # stress [s11, s22, s12]
/// >>> m.tangent().shape
/// (3, 3)
#[pyclass(module = "hbond", name = "Model")]
pub struct PyModel {
    inner: hbond_core::Model,
    stages_run: usize,
}

/// Parse the three sections through the CLI's scene parser, so that errors
/// name the field as in a scene file (`material.bond.strength.shear`).
fn sections(
    material: Option<&Bound<'_, PyAny>>,
    fabric: Option<&Bound<'_, PyAny>>,
    numerics: Option<&Bound<'_, PyAny>>,
) -> PyResult<scene::Scene> {
    let defaults = scene::default_scene();
    let mut root = Mapping::new();
    for (key, obj) in [
        ("material", material),
        ("fabric", fabric),
        ("numerics", numerics),
    ] {
        let value = match obj.filter(|o| !o.is_none()) {
            Some(o) => {
                if o.cast::<PyMapping>().is_err() {
                    return Err(hbond_error(format!(
                        "`{key}`: invalid type: a Python {}, expected a dict",
                        o.get_type().name()?
                    )));
                }
                conv::to_value(o, key)?
            }
            None => {
                let v = match key {
                    "material" => serde_yaml::to_value(&defaults.material),
                    "fabric" => serde_yaml::to_value(&defaults.fabric),
                    _ => serde_yaml::to_value(&defaults.numerics),
                };
                v.map_err(|e| hbond_error(e.to_string()))?
            }
        };
        root.insert(Value::String(key.into()), value);
    }
    root.insert(
        "stages".into(),
        serde_yaml::from_str("[{type: isotropic, pressure: 0.0, steps: 1}]").unwrap_or_default(),
    );
    scene::from_value(Value::Mapping(root)).map_err(|e| scene_error(&e))
}

/// Parse one stage dict; errors name its fields as `stage.…`.
fn parse_stage(obj: &Bound<'_, PyAny>) -> PyResult<Stage> {
    if obj.cast::<PyMapping>().is_err() {
        return Err(hbond_error(format!(
            "`stage`: invalid type: a Python {}, expected a dict such as {{\"type\": \"biaxial\", ...}}",
            obj.get_type().name()?
        )));
    }
    let value = conv::to_value(obj, "stage")?;
    let mut root = Mapping::new();
    root.insert("stages".into(), Value::Sequence(vec![value]));
    match scene::from_value(Value::Mapping(root)) {
        Ok(mut s) => Ok(s.stages.remove(0)),
        Err(e) => {
            let path = match e.path.strip_prefix("stages[0]") {
                Some(rest) => format!("stage{rest}"),
                None => e.path.clone(),
            };
            Err(scene_error(&SceneError { path, ..e }))
        }
    }
}

#[pymethods]
impl PyModel {
    #[new]
    #[pyo3(signature = (material = None, fabric = None, numerics = None))]
    fn new(
        py: Python<'_>,
        material: Option<&Bound<'_, PyAny>>,
        fabric: Option<&Bound<'_, PyAny>>,
        numerics: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let s = crate::errors::guarded(|| sections(material, fabric, numerics))?;
        let model = detached(py, || {
            hbond_core::Model::new(s.material, s.fabric, s.numerics)
        })?
        .map_err(|e| core_error(&e))?;
        Ok(PyModel {
            inner: model,
            stages_run: 0,
        })
    }

    /// Advance by the strain increment ``[d11, d22, d12]`` under full
    /// strain control, commit it, and return the new stress ``[s11, s22,
    /// s12]`` [Pa].
    fn strain_increment<'py>(
        &mut self,
        py: Python<'py>,
        increment: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let de = conv::three(increment, "strain_increment")?;
        let model = &mut self.inner;
        let s = detached(py, || model.strain_increment(de))?.map_err(|e| core_error(&e))?;
        Ok(conv::vector3(py, s))
    }

    /// The current (committed) stress ``[s11, s22, s12]`` [Pa].
    #[getter]
    fn stress<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        conv::vector3(py, self.inner.stress())
    }

    /// The current (committed) strain ``[e11, e22, e12]``.
    #[getter]
    fn strain<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        conv::vector3(py, self.inner.strain())
    }

    /// The current volume ``V0 det(I - strain)``.
    #[getter]
    fn volume(&self) -> f64 {
        self.inner.volume()
    }

    /// The 3×3 macro tangent ``dσ/dε`` of the current state (rows s11, s22,
    /// s12; columns e11, e22, e12), the operator the mixed-control Newton
    /// of the driver uses.
    fn tangent<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let model = &mut self.inner;
        let t = detached(py, || model.tangent())?;
        conv::matrix3(py, t)
    }

    /// Run one loading stage, a dict in the scene format, e.g.
    /// ``{"type": "biaxial", "lateral_stress": 1e5, "axial_strain": 0.01,
    /// "steps": 100}``, with the driver of ``hbond run`` (mixed control,
    /// Newton, step cuts).
    ///
    /// Returns the stage's rows of ``history.csv`` as ``{column:
    /// numpy.ndarray}``, steps counted from 1. Raises ``hbond.HbondError``
    /// when the stage is invalid or cannot be held; the model then stays at
    /// the last step reached.
    fn run_stage<'py>(
        &mut self,
        py: Python<'py>,
        stage: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let stage = crate::errors::guarded(|| parse_stage(stage))?;
        let index = self.stages_run;
        self.stages_run += 1;
        let model = &mut self.inner;
        let mut rec = Recorder::default();
        let outcome = detached(py, || Driver::new(model).run_stage(index, &stage, &mut rec))?;
        outcome.map_err(|e| core_error(&e))?;
        let name = stage.display_name(index);
        let rows: Vec<HistoryRow> = rec
            .history
            .iter()
            .map(|r| HistoryRow::new(&name, r))
            .collect();
        conv::table(py, &rows)
    }

    /// An independent deep copy, for branching probes (finite differences,
    /// trial increments).
    fn copy(&self, py: Python<'_>) -> PyResult<Self> {
        let model = &self.inner;
        let inner = detached(py, || model.clone())?;
        Ok(PyModel {
            inner,
            stages_run: self.stages_run,
        })
    }

    fn __copy__(&self, py: Python<'_>) -> PyResult<Self> {
        self.copy(py)
    }

    fn __deepcopy__(&self, py: Python<'_>, _memo: &Bound<'_, PyAny>) -> PyResult<Self> {
        self.copy(py)
    }

    /// The state of every orientation as ``{column: numpy.ndarray}``:
    /// ``orientation_index``, ``orientation_deg``, ``d1``, ``d2``,
    /// ``alpha_deg``, the forces ``fn1``, ``ft1``, ``fn2``, the contact states
    /// ``contact1``, ``contact2`` (``bonded``, ``broken``, ``sliding``,
    /// ``open``), the meso-strains ``eps_n``, ``eps_t``, ``collapsed``, and
    /// the failure modes ``failed1``, ``failed2`` (``None`` while intact).
    fn cells<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let model = &self.inner;
        let cells = detached(py, || model.cells())?;
        conv::cell_views(py, &cells)
    }

    /// The material, as a dict of the scene format.
    #[getter]
    fn material<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        conv::to_python(py, self.inner.material())
    }

    /// The fabric, as a dict of the scene format.
    #[getter]
    fn fabric<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        conv::to_python(py, self.inner.fabric())
    }

    /// The numerics, as a dict of the scene format.
    #[getter]
    fn numerics<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        conv::to_python(py, self.inner.numerics())
    }

    fn __repr__(&self) -> String {
        let s = self.inner.stress();
        let e = self.inner.strain();
        format!(
            "hbond.Model(directions={}, strain=[{:e}, {:e}, {:e}], stress=[{:e}, {:e}, {:e}])",
            self.inner.fabric().directions,
            e[0],
            e[1],
            e[2],
            s[0],
            s[1],
            s[2]
        )
    }
}
