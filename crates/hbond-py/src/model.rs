//! `hbond.Model`: the material point, for driving the model by hand.

use crate::conv;
use crate::errors::{core_error, detached, hbond_error, invalid_input, scene_error};
use hbond_core::driver::{Driver, Recorder};
use hbond_core::params::Stage;
use hbond_io::rows::HistoryRow;
use hbond_io::scene::{self, SceneError};
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict, PyMapping, PyTuple};
use serde_yaml::{Mapping, Value};
use std::sync::Mutex;

/// The H-bond material point: a statistical set of cells, one per
/// orientation, under a homogeneous strain.
///
/// ``Model(material=None, fabric=None, numerics=None)`` takes the sections
/// of a scene as dicts; a section left out (or a key left out of one) takes
/// the default scene's value. ``fabric.directions: "auto"`` needs the
/// loading path to run its pilot on (docs/theory.md §11.1): give it as
/// ``pilot=[stage, ...]``, the stage dicts the model will follow, and the
/// model is built at the count the pilot chooses; without ``pilot``,
/// ``"auto"`` is refused. :meth:`hbond.Scene.choose_directions` gives the
/// same count for a scene, with the reasons. Every orientation is simulated (no mirror
/// reduction), so any strain path, shear included, may be applied.
///
/// Components are ordered ``[11, 22, 12]`` (tensor shear component),
/// compression positive, stresses in Pa.
///
/// A model may be shared by Python threads: its calls are serialised by a
/// lock, so a call from a second thread waits until the first one is done
/// (the lock is taken with the GIL released). For parallel work, give each
/// thread its own model with :meth:`copy`.
///
/// >>> m = hbond.Model(fabric={"directions": 90})
/// >>> s = m.strain_increment([1e-4, 1e-4, 0.0])    # stress [s11, s22, s12]
/// >>> m.tangent().shape
/// (3, 3)
#[pyclass(frozen, module = "hbond", name = "Model")]
pub struct PyModel {
    state: Mutex<State>,
}

/// The model and the number of stages it ran (for default stage names).
#[derive(Clone)]
struct State {
    inner: hbond_core::Model,
    stages_run: usize,
}

impl PyModel {
    fn from_state(state: State) -> Self {
        PyModel {
            state: Mutex::new(state),
        }
    }

    /// Run `f` on the state, holding its lock, with the GIL released (so a
    /// second thread waits for the lock without blocking the first).
    fn with<T: Send>(&self, py: Python<'_>, f: impl FnOnce(&mut State) -> T + Send) -> PyResult<T> {
        detached(py, || {
            let mut g = self.state.lock().unwrap_or_else(|p| p.into_inner());
            f(&mut g)
        })
    }
}

/// Parse the three sections through the CLI's scene parser, so that errors
/// name the field as in a scene file (`material.bond.strength.shear`).
pub(crate) fn sections(
    material: Option<&Bound<'_, PyAny>>,
    fabric: Option<&Bound<'_, PyAny>>,
    numerics: Option<&Bound<'_, PyAny>>,
) -> PyResult<scene::Scene> {
    let s = parse_sections(material, fabric, numerics)?;
    s.require_count("a material point (hbond.Model, hbond.MaterialPoints)")
        .map_err(|e| scene_error(&e))?;
    Ok(s)
}

/// The sections as [`sections`] parses them, `fabric.directions: auto`
/// allowed.
fn parse_sections(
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
                    return Err(invalid_input(
                        key,
                        format!(
                            "`{key}`: invalid type: a Python {}, expected a dict",
                            o.get_type().name()?
                        ),
                    ));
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

/// The sections of a model whose `fabric.directions` may be `auto`: the
/// count is chosen by the pilot of docs/theory.md §11.1 along the stages
/// `pilot` (a sequence of stage dicts), as `hbond run` chooses it for a
/// scene with those stages.
fn piloted(
    py: Python<'_>,
    material: Option<&Bound<'_, PyAny>>,
    fabric: Option<&Bound<'_, PyAny>>,
    numerics: Option<&Bound<'_, PyAny>>,
    pilot: &Bound<'_, PyAny>,
) -> PyResult<scene::Scene> {
    let mut s = parse_sections(material, fabric, numerics)?;
    if s.directions_auto.is_none() {
        return Err(invalid_input(
            "pilot",
            "`pilot`: only with `fabric.directions: auto`; a model given a count of \
             directions has nothing to choose (docs/theory.md §11.1)",
        ));
    }
    if pilot.is_instance_of::<pyo3::types::PyString>() || pilot.cast::<PyMapping>().is_ok() {
        return Err(invalid_input(
            "pilot",
            "`pilot`: expected a list of stage dicts, e.g. [{\"type\": \"biaxial\", ...}]",
        ));
    }
    let stages = pilot
        .try_iter()
        .map_err(|_| invalid_input("pilot", "`pilot`: expected a list of stage dicts"))?
        .map(|o| parse_stage(&o?))
        .collect::<PyResult<Vec<Stage>>>()?;
    if stages.is_empty() {
        return Err(invalid_input(
            "pilot",
            "`pilot`: the list is empty; give the stages the model will follow",
        ));
    }
    s.stages = stages;
    let (chosen, _) = detached(py, || hbond_io::directions::resolve(&s, None, None))?
        .map_err(|e| crate::errors::run_error(&e))?;
    Ok(chosen)
}

/// Parse one stage dict; errors name its fields as `stage.…`.
fn parse_stage(obj: &Bound<'_, PyAny>) -> PyResult<Stage> {
    if obj.cast::<PyMapping>().is_err() {
        return Err(invalid_input("stage", format!(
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
    #[pyo3(signature = (material = None, fabric = None, numerics = None, pilot = None))]
    fn new(
        py: Python<'_>,
        material: Option<&Bound<'_, PyAny>>,
        fabric: Option<&Bound<'_, PyAny>>,
        numerics: Option<&Bound<'_, PyAny>>,
        pilot: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let s = match pilot.filter(|p| !p.is_none()) {
            Some(p) => crate::errors::guarded(|| piloted(py, material, fabric, numerics, p))?,
            None => crate::errors::guarded(|| {
                let s = parse_sections(material, fabric, numerics)?;
                s.require_count("hbond.Model without `pilot=[stage, ...]`")
                    .map_err(|e| scene_error(&e))?;
                Ok(s)
            })?,
        };
        let model = detached(py, || {
            hbond_core::Model::new(s.material, s.fabric, s.numerics)
        })?
        .map_err(|e| core_error(&e))?;
        Ok(PyModel::from_state(State {
            inner: model,
            stages_run: 0,
        }))
    }

    /// Advance by the strain increment ``[d11, d22, d12]`` under full
    /// strain control, commit it, and return the new stress ``[s11, s22,
    /// s12]`` [Pa].
    fn strain_increment<'py>(
        &self,
        py: Python<'py>,
        increment: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let de = conv::three(increment, "strain_increment")?;
        let s = self
            .with(py, |st| st.inner.strain_increment(de))?
            .map_err(|e| core_error(&e))?;
        Ok(conv::vector3(py, s))
    }

    /// The current (committed) stress ``[s11, s22, s12]`` [Pa].
    #[getter]
    fn stress<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        Ok(conv::vector3(py, self.with(py, |st| st.inner.stress())?))
    }

    /// The current (committed) strain ``[e11, e22, e12]``.
    #[getter]
    fn strain<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        Ok(conv::vector3(py, self.with(py, |st| st.inner.strain())?))
    }

    /// The run's own estimate of the discretization error of the current
    /// stress in the orientations, ``(q_error, p_error)`` [Pa]: half the
    /// difference of the even and odd halves of the orientation rule
    /// (docs/theory.md §11), the ``q_error`` and ``p_error`` columns of
    /// ``history.csv``.
    fn stress_error(&self, py: Python<'_>) -> PyResult<(f64, f64)> {
        self.with(py, |st| st.inner.stress_error())
    }

    /// The standard error of the current ``(q, p)`` [Pa] over the replica
    /// sets of ``fabric.cells_per_direction`` (docs/theory.md eq. (72a)),
    /// the ``q_replica_se`` and ``p_replica_se`` columns of ``history.csv``;
    /// ``(0, 0)`` without replicas.
    fn replica_error(&self, py: Python<'_>) -> PyResult<(f64, f64)> {
        self.with(py, |st| st.inner.replica_error())
    }

    /// The current volume ``V0 det(I - strain)``.
    #[getter]
    fn volume(&self, py: Python<'_>) -> PyResult<f64> {
        self.with(py, |st| st.inner.volume())
    }

    /// The 3×3 macro tangent ``dσ/dε`` of the current state (rows s11, s22,
    /// s12; columns e11, e22, e12), the operator the mixed-control Newton
    /// of the driver uses.
    fn tangent<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let t = self.with(py, |st| st.inner.tangent())?;
        conv::matrix3(py, t)
    }

    /// Probe the response of the current state in ``directions``
    /// directions ``psi = 360° i / directions`` of the (11, 22) plane, each
    /// from a copy of the state: the model itself is unchanged.
    ///
    /// ``control="strain"`` imposes ``dε = size (cos psi, sin psi, 0)``
    /// (``e12`` held); ``control="stress"`` imposes ``dσ = size (cos psi,
    /// sin psi)`` [Pa] on ``(s11, s22)`` with ``s12`` held, solved in the
    /// directions of the incremental response (docs/theory.md §12).
    /// ``size=None`` takes the default: 1e-5 for strain probes, 1e-4 of the
    /// mean stress ``|p|`` [Pa] for stress probes. Returns ``{column:
    /// numpy.ndarray}`` with ``angle_deg``, the increments ``de11``,
    /// ``de22``, ``de12``, ``ds11``, ``ds22``, ``ds12``, the normalised
    /// second-order work ``w2 = dσ:dε / (|dσ| |dε|)`` (``<= 0``: a direction
    /// of possible instability), ``ok``, false for a stress probe that
    /// cannot be held (its values are then 0), ``status`` (``held``, or
    /// why not: ``unreachable``, a loss of controllability; ``jump``, the
    /// stress direction lies in a jump of the response; ``unsolved``),
    /// ``failures`` (bonds the probe broke) and ``incremental`` (false when
    /// the probe broke bonds or collapsed cells: take a smaller size).
    ///
    /// >>> p = hbond.Model(fabric={"directions": 90}).probe(directions=8)
    /// >>> sorted(p) == sorted(["angle_deg", "de11", "de22", "de12", "ds11", "ds22", "ds12", "w2", "ok", "status", "failures", "incremental"])
    /// True
    #[pyo3(signature = (directions = 36, size = None, control = "strain"))]
    fn probe<'py>(
        &self,
        py: Python<'py>,
        directions: usize,
        size: Option<f64>,
        control: &str,
    ) -> PyResult<Bound<'py, PyDict>> {
        let control: hbond_core::driver::probe::ProbeControl =
            control.parse().map_err(|e| core_error(&e))?;
        let probes = self
            .with(py, |st| {
                let size = size
                    .unwrap_or_else(|| hbond_core::driver::probe::default_size(&st.inner, control));
                st.inner.probe(directions, size, control)
            })?
            .map_err(|e| core_error(&e))?;
        let rows: Vec<hbond_io::rows::ProbeRow> =
            probes.iter().map(hbond_io::rows::ProbeRow::new).collect();
        conv::table(py, &rows)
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
        &self,
        py: Python<'py>,
        stage: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let stage = crate::errors::guarded(|| parse_stage(stage))?;
        let (index, origin, rec, outcome) = self.with(py, |st| {
            let index = st.stages_run;
            st.stages_run += 1;
            let origin = st.inner.strain()[0];
            let mut rec = Recorder::default();
            let outcome = Driver::new(&mut st.inner).run_stage(index, &stage, &mut rec);
            (index, origin, rec, outcome)
        })?;
        outcome.map_err(|e| core_error(&e.into()))?;
        let name = stage.display_name(index);
        let rows: Vec<HistoryRow> = rec
            .history
            .iter()
            .map(|r| HistoryRow::new(&name, r, origin))
            .collect();
        conv::table(py, &rows)
    }

    /// An independent deep copy, for branching probes (finite differences,
    /// trial increments).
    fn copy(&self, py: Python<'_>) -> PyResult<Self> {
        Ok(PyModel::from_state(self.with(py, |st| st.clone())?))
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
    /// the failure modes ``failed1``, ``failed2`` (``None`` while intact),
    /// and the drawn bonds: ``replica`` (0 … ``cells_per_direction − 1``;
    /// every replica is listed), ``bonded1``, ``bonded2`` and the strengths
    /// ``rnc1``, ``rnt1``, ``rs1``, ``rnc2``, ``rnt2``, ``rs2`` (0 for a
    /// missing bond, ``inf`` for an unbreakable one).
    fn cells<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let cells = self.with(py, |st| st.inner.cells())?;
        conv::cell_views(py, &cells)
    }

    /// The material, as a dict of the scene format.
    #[getter]
    fn material<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let v = self.with(py, |st| st.inner.material().clone())?;
        conv::to_python(py, &v)
    }

    /// The fabric, as a dict of the scene format.
    #[getter]
    fn fabric<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let v = self.with(py, |st| st.inner.fabric().clone())?;
        conv::to_python(py, &v)
    }

    /// The numerics, as a dict of the scene format.
    #[getter]
    fn numerics<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let v = self.with(py, |st| st.inner.numerics().clone())?;
        conv::to_python(py, &v)
    }

    /// The committed state as bytes (a snapshot with a magic, a format
    /// version and a checksum); :meth:`from_bytes` restores it.
    fn to_bytes<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyBytes>> {
        let b = self.with(py, |st| st.inner.to_bytes())?;
        Ok(PyBytes::new(py, &b))
    }

    /// A model from :meth:`to_bytes`. Raises :class:`HbondError` for
    /// truncated, garbled or wrong-version bytes.
    #[staticmethod]
    fn from_bytes(py: Python<'_>, data: &[u8]) -> PyResult<Self> {
        Self::_from_pickle(py, data, 0)
    }

    /// Pickle support: the bytes and the number of stages run.
    #[staticmethod]
    fn _from_pickle(py: Python<'_>, data: &[u8], stages_run: usize) -> PyResult<Self> {
        let data = data.to_vec();
        let inner = detached(py, move || hbond_core::Model::from_bytes(&data))?
            .map_err(|e| hbond_error(e.to_string()))?;
        Ok(PyModel::from_state(State { inner, stages_run }))
    }

    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let f = py.get_type::<PyModel>().getattr("_from_pickle")?;
        let (b, n) = self.with(py, |st| (st.inner.to_bytes(), st.stages_run))?;
        let args = (PyBytes::new(py, &b), n).into_pyobject(py)?;
        PyTuple::new(py, [f, args.into_any()])
    }

    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        let (s, e, n) = self.with(py, |st| {
            (
                st.inner.stress(),
                st.inner.strain(),
                st.inner.fabric().directions,
            )
        })?;
        Ok(format!(
            "hbond.Model(directions={}, strain=[{:e}, {:e}, {:e}], stress=[{:e}, {:e}, {:e}])",
            n, e[0], e[1], e[2], s[0], s[1], s[2]
        ))
    }
}
