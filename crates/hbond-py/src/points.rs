//! `hbond.MaterialPoints`: batched material points for a finite-element
//! code (`hbond_core::Points`), the MGIS contract from Python.

use crate::conv;
use crate::errors::{
    core_error, detached, hbond_error, invalid_input, non_finite_increment, point_failure,
};
use crate::model::sections;
use hbond_core::{JumpEdge, Model, Points};
use numpy::{PyArray1, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyTuple};
use std::sync::Mutex;

/// ``n`` independent H-bond material points for a finite-element code: one
/// material, fabric and numerics, each point with its own cells and state.
///
/// ``MaterialPoints(n, material=None, fabric=None, numerics=None,
/// pressure=0.0, steps=100)`` takes the sections of a scene as dicts, as
/// :class:`Model` does. With ``pressure > 0`` every point is first
/// consolidated isotropically to that pressure [Pa] in ``steps`` steps, as
/// an ``isotropic`` stage does. Every orientation is simulated, so any strain,
/// shear included, may be applied.
///
/// The MGIS contract: :meth:`integrate` computes the trial state ``s1`` of
/// every point from its committed state ``s0``; :meth:`update` makes ``s1``
/// the new ``s0`` after a converged global iteration, :meth:`revert`
/// discards it. A Newton iteration calls :meth:`integrate` repeatedly from
/// the same ``s0``. A point's failure raises :class:`PointFailure` with the
/// attributes ``point`` (its index) and ``step_factor`` (a proposed factor
/// below 1 on the step); nothing is corrupted. A NaN or infinite increment
/// is the caller's error, not the point's: it raises :class:`InvalidInput`
/// naming ``de[i, k]``, with ``point`` and ``step_factor = None``.
///
/// Components are ordered ``[11, 22, 12]`` (tensor shear component),
/// compression positive, stresses in Pa. Picklable (through
/// :meth:`to_bytes`).
///
/// >>> mp = hbond.MaterialPoints(4, fabric={"directions": 30}, pressure=1e5, steps=10)
/// >>> stress, D = mp.integrate(np.tile([1e-4, -2e-5, 0.0], (4, 1)))
/// >>> stress.shape, D.shape
/// ((4, 3), (4, 3, 3))
/// >>> mp.update()
#[pyclass(frozen, module = "hbond", name = "MaterialPoints")]
pub struct PyMaterialPoints {
    inner: Mutex<Points>,
}

impl PyMaterialPoints {
    fn new_from(p: Points) -> Self {
        PyMaterialPoints {
            inner: Mutex::new(p),
        }
    }

    /// Run `f` on the points, holding their lock, with the GIL released.
    fn with<T: Send>(
        &self,
        py: Python<'_>,
        f: impl FnOnce(&mut Points) -> T + Send,
    ) -> PyResult<T> {
        detached(py, || {
            let mut g = self.inner.lock().unwrap_or_else(|p| p.into_inner());
            f(&mut g)
        })
    }

    /// An `(n, 3)` read-only array of `f(points, i)`.
    fn rows<'py>(
        &self,
        py: Python<'py>,
        f: impl Fn(&Points, usize) -> [f64; 3] + Send + Sync,
    ) -> PyResult<Bound<'py, PyAny>> {
        let (flat, n) = self.with(py, |p| {
            let n = p.len();
            ((0..n).flat_map(|i| f(p, i)).collect::<Vec<f64>>(), n)
        })?;
        read_only(PyArray1::from_vec(py, flat).reshape([n, 3])?.into_any())
    }

    /// An `(n,)` read-only array of `f(points, i)`.
    fn column<'py>(
        &self,
        py: Python<'py>,
        f: impl Fn(&Points, usize) -> f64 + Send + Sync,
    ) -> PyResult<Bound<'py, PyAny>> {
        let v = self.with(py, |p| (0..p.len()).map(|i| f(p, i)).collect::<Vec<f64>>())?;
        read_only(PyArray1::from_vec(py, v).into_any())
    }
}

fn read_only(a: Bound<'_, PyAny>) -> PyResult<Bound<'_, PyAny>> {
    a.call_method1("setflags", (false,))?;
    Ok(a)
}

/// The argument error of the first non-finite component of `incs`, if
/// any: an `InvalidInput` with its `point` and no `step_factor`, since
/// cutting the step cannot make a NaN or an infinity finite.
fn non_finite(name: &str, incs: &[[f64; 3]]) -> Option<PyErr> {
    let (i, k) = incs
        .iter()
        .enumerate()
        .find_map(|(i, d)| (0..3).find(|&k| !d[k].is_finite()).map(|k| (i, k)))?;
    Some(non_finite_increment(name, i, k, incs[i][k]))
}

/// The `(n, 3)` float array `name`, its rows as increments, refused by
/// name when its shape is not `(n, 3)` or a component is not finite.
fn read_increments(
    py: Python<'_>,
    de: &Bound<'_, PyAny>,
    name: &str,
    n: usize,
) -> PyResult<Vec<[f64; 3]>> {
    let np = py.import("numpy")?;
    let arr = np.call_method1("asarray", (de, "float64")).map_err(|e| {
        invalid_input(
            name,
            format!("`{name}`: expected an ({n}, 3) float array: {e}"),
        )
    })?;
    let shape = arr
        .getattr("shape")
        .map(|s| s.to_string())
        .unwrap_or_default();
    let arr: PyReadonlyArray2<'_, f64> = arr.extract().map_err(|_| {
        invalid_input(
            name,
            format!("`{name}`: expected an ({n}, 3) float array, got shape {shape}"),
        )
    })?;
    if arr.shape() != [n, 3] {
        return Err(invalid_input(
            name,
            format!("`{name}`: expected an ({n}, 3) float array, got shape {shape}"),
        ));
    }
    let incs: Vec<[f64; 3]> = arr
        .as_array()
        .rows()
        .into_iter()
        .map(|r| [r[0], r[1], r[2]])
        .collect();
    if let Some(err) = non_finite(name, &incs) {
        return Err(err);
    }
    Ok(incs)
}

fn snapshot_error(e: &hbond_core::SnapshotError) -> PyErr {
    hbond_error(e.to_string())
}

#[pymethods]
impl PyMaterialPoints {
    #[new]
    #[pyo3(signature = (n, material = None, fabric = None, numerics = None, pressure = 0.0, steps = 100))]
    fn new(
        py: Python<'_>,
        n: usize,
        material: Option<&Bound<'_, PyAny>>,
        fabric: Option<&Bound<'_, PyAny>>,
        numerics: Option<&Bound<'_, PyAny>>,
        pressure: f64,
        steps: usize,
    ) -> PyResult<Self> {
        if n == 0 {
            return Err(invalid_input(
                "n",
                "invalid value for `n`: 0: at least one material point",
            ));
        }
        if !(pressure.is_finite() && pressure >= 0.0) {
            return Err(invalid_input(
                "pressure",
                format!(
                    "invalid value for `pressure`: {pressure}: a finite consolidation pressure ≥ 0 [Pa]"
                ),
            ));
        }
        let s = crate::errors::guarded(|| sections(material, fabric, numerics))?;
        let points = detached(py, move || -> hbond_core::Result<Points> {
            let mut m = Model::new(s.material, s.fabric, s.numerics)?;
            m.consolidate(pressure, steps)?;
            hbond_io::points::points_of_model(&m, n)
        })?
        .map_err(|e| core_error(&e))?;
        Ok(PyMaterialPoints::new_from(points))
    }

    /// Integrate every point from its committed state by its own strain
    /// increment: ``de`` is an ``(n, 3)`` float array of ``[d11, d22, d12]``.
    ///
    /// Returns ``(stress, D)``: the trial stresses ``(n, 3)`` [Pa] and, with
    /// ``tangent``, the consistent tangents ``dσ1/dΔε`` at fixed ``s0``
    /// ``(n, 3, 3)`` (rows s11, s22, s12; columns d11, d22, d12), else
    /// ``None``. The GIL is released. Raises :class:`PointFailure` with
    /// ``point`` and ``step_factor`` when a point fails, and
    /// :class:`InvalidInput` with ``point`` and ``step_factor = None`` for a
    /// NaN or infinite increment (no step factor helps); the committed state
    /// is then unchanged.
    #[pyo3(signature = (de, tangent = true))]
    fn integrate<'py>(
        &self,
        py: Python<'py>,
        de: &Bound<'py, PyAny>,
        tangent: bool,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
        let n = self.with(py, |p| p.len())?;
        let np = py.import("numpy")?;
        let arr = np.call_method1("asarray", (de, "float64")).map_err(|e| {
            invalid_input("de", format!("`de`: expected an (n, 3) float array: {e}"))
        })?;
        let arr: PyReadonlyArray2<'_, f64> = arr.extract().map_err(|_| {
            invalid_input(
                "de",
                format!(
                    "`de`: expected an ({n}, 3) float array, got shape {}",
                    arr.getattr("shape")
                        .map(|s| s.to_string())
                        .unwrap_or_default()
                ),
            )
        })?;
        let shape = arr.shape();
        if shape != [n, 3] {
            return Err(invalid_input(
                "de",
                format!(
                    "`de`: expected an ({n}, 3) float array, got shape ({}, {})",
                    shape[0], shape[1]
                ),
            ));
        }
        let view = arr.as_array();
        let incs: Vec<[f64; 3]> = view
            .rows()
            .into_iter()
            .map(|r| [r[0], r[1], r[2]])
            .collect();
        if let Some(e) = non_finite("de", &incs) {
            return Err(e);
        }
        let out = self.with(py, move |p| {
            p.integrate(&incs, tangent).map(|r| {
                let s: Vec<f64> = r.stress.iter().flatten().copied().collect();
                let t: Option<Vec<f64>> = r
                    .tangent
                    .map(|t| t.iter().flatten().flatten().copied().collect());
                (s, t)
            })
        })?;
        match out {
            Ok((s, t)) => {
                let s = PyArray1::from_vec(py, s).reshape([n, 3])?.into_any();
                let t = match t {
                    Some(t) => PyArray1::from_vec(py, t).reshape([n, 3, 3])?.into_any(),
                    None => py.None().into_bound(py),
                };
                Ok((s, t))
            }
            Err(f) => Err(point_failure(&f)),
        }
    }

    /// Make the trial state of the last successful :meth:`integrate` the
    /// committed state of every point (``s0 ← s1``). Raises
    /// :class:`HbondError` when there is none (not integrated yet, failed,
    /// reverted or already updated).
    fn update(&self, py: Python<'_>) -> PyResult<()> {
        if self.with(py, |p| p.update())? {
            Ok(())
        } else {
            Err(hbond_error(
                "nothing to update: no successful integrate() since the last update() or revert()",
            ))
        }
    }

    /// Discard the trial state (``s1``); the committed state is unchanged.
    fn revert(&self, py: Python<'_>) -> PyResult<()> {
        self.with(py, |p| p.revert())
    }

    /// Locate the brittle jump of each point along a path of increments
    /// (docs/theory.md §9.5): ``de(s) = start + s (to - start)``, ``s`` from 0
    /// to 1, each integrated from the committed state as :meth:`integrate`
    /// does (``start=None``: ``de(s) = s to``). ``to`` and ``start`` are
    /// ``(n, 3)`` float arrays.
    ///
    /// Returns an ``(n,)`` float array: for each point, the fraction
    /// ``s`` in ``(0, 1]`` just past its jump's ``edge``, or NaN when
    /// ``de(1)`` sets off no more events than ``de(0)``. ``edge="first"``:
    /// its first new event (``de(s)`` sets off more bond failures and
    /// collapses than ``de(0)``); ``edge="last"``: its whole jump (``de(s)``
    /// sets off at least the events of ``de(1)``). ``de(s - w)`` does not,
    /// to a bracket width ``w <= 2**-bisections``. Without ``start``
    /// the cells' own failure fractions give the first bracket, so that a
    /// few integrations locate it. The trial state is discarded (as by
    /// :meth:`revert`); :attr:`trial_events` keeps the counts of the last
    /// :meth:`integrate`. The GIL is released. A point that cannot be
    /// integrated raises :class:`PointFailure` with ``point`` and
    /// ``step_factor``, as :meth:`integrate` does.
    #[pyo3(signature = (to, start = None, bisections = 30, edge = "first"))]
    fn locate_jump<'py>(
        &self,
        py: Python<'py>,
        to: &Bound<'py, PyAny>,
        start: Option<&Bound<'py, PyAny>>,
        bisections: i64,
        edge: &str,
    ) -> PyResult<Bound<'py, PyAny>> {
        let edge = match edge {
            "first" => JumpEdge::First,
            "last" => JumpEdge::Last,
            other => {
                return Err(invalid_input(
                    "edge",
                    format!("invalid value for `edge`: {other:?}: expected \"first\" or \"last\""),
                ))
            }
        };
        if !(0..=64).contains(&bisections) {
            return Err(invalid_input(
                "bisections",
                format!(
                    "invalid value for `bisections`: {bisections}: must lie between 0 and 64 \
                     (64 halvings already narrow the bracket below the resolution of a float)"
                ),
            ));
        }
        let n = self.with(py, |p| p.len())?;
        let to = read_increments(py, to, "to", n)?;
        let start = start
            .map(|a| read_increments(py, a, "start", n))
            .transpose()?;
        let found = self.with(py, move |p| {
            p.locate_jump(&to, start.as_deref(), bisections as u32, edge)
        })?;
        match found {
            Ok(s) => {
                let v: Vec<f64> = s.into_iter().map(|s| s.unwrap_or(f64::NAN)).collect();
                Ok(PyArray1::from_vec(py, v).into_any())
            }
            Err(f) => Err(point_failure(&f)),
        }
    }

    /// Number of points.
    fn __len__(&self, py: Python<'_>) -> PyResult<usize> {
        self.with(py, |p| p.len())
    }

    /// The committed stresses ``(n, 3)`` [Pa], read-only.
    #[getter]
    fn stress<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.rows(py, |p, i| p.stress(i))
    }

    /// The committed strains ``(n, 3)``, read-only.
    #[getter]
    fn strain<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.rows(py, |p, i| p.strain(i))
    }

    /// The committed volumes ``V0 det(I - strain)`` ``(n,)``, read-only.
    #[getter]
    fn volume<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.column(py, |p, i| p.volume(i))
    }

    /// The bond failure ratio of each point ``(n,)``, read-only: the
    /// weighted fraction of failed bonds (``bond_failure_ratio`` of
    /// ``history.csv``).
    #[getter]
    fn failure_ratio<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.column(py, |p, i| p.bond_failure_ratio(i))
    }

    /// The weight fraction of cells that carry stress, per point ``(n,)``,
    /// read-only.
    #[getter]
    fn active_fraction<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.column(py, |p, i| p.active_fraction(i))
    }

    /// The number of cells of each point ``(n,)`` whose bonds failed or
    /// that collapsed in the last successful :meth:`integrate`: the events
    /// that make the response jump (0 before any). A driver compares them on
    /// the two sides of a brittle jump.
    #[getter]
    fn trial_events<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let v = self.with(py, |p| {
            (0..p.len())
                .map(|i| p.trial_events(i) as i64)
                .collect::<Vec<i64>>()
        })?;
        read_only(PyArray1::from_vec(py, v).into_any())
    }

    /// The factor on the three bond strengths of each point ``(n,)`` (1 by
    /// default): how a finite-element model places an imperfection. Set it
    /// with an ``(n,)`` array of finite positive numbers; it takes effect at
    /// the next :meth:`integrate` and discards the trial.
    #[getter]
    fn strength_factor<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.column(py, |p, i| p.strength_factor(i))
    }

    #[setter]
    fn set_strength_factor(&self, py: Python<'_>, value: &Bound<'_, PyAny>) -> PyResult<()> {
        let np = py.import("numpy")?;
        let arr = np.call_method1("asarray", (value, "float64"))?;
        let arr: PyReadonlyArray1<'_, f64> = arr.extract().map_err(|_| {
            invalid_input(
                "strength_factor",
                "`strength_factor`: expected an (n,) float array",
            )
        })?;
        let v: Vec<f64> = arr.as_array().iter().copied().collect();
        self.with(py, move |p| p.set_strength_factors(&v))?
            .map_err(|e| core_error(&e))
    }

    /// The committed state as bytes (a snapshot with a magic, a format
    /// version and a checksum); :meth:`from_bytes` restores it.
    fn to_bytes<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyBytes>> {
        let b = self.with(py, |p| p.to_bytes())?;
        Ok(PyBytes::new(py, &b))
    }

    /// Points from :meth:`to_bytes`. Raises :class:`HbondError` for
    /// truncated, garbled or wrong-version bytes.
    #[staticmethod]
    fn from_bytes(py: Python<'_>, data: &[u8]) -> PyResult<Self> {
        let data = data.to_vec();
        let p = detached(py, move || Points::from_bytes(&data))?.map_err(|e| snapshot_error(&e))?;
        Ok(PyMaterialPoints::new_from(p))
    }

    fn __reduce__<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyTuple>)> {
        let f = py.get_type::<PyMaterialPoints>().getattr("from_bytes")?;
        let b = self.to_bytes(py)?;
        Ok((f, PyTuple::new(py, [b])?))
    }

    /// An independent deep copy.
    fn copy(&self, py: Python<'_>) -> PyResult<Self> {
        Ok(PyMaterialPoints::new_from(self.with(py, |p| p.clone())?))
    }

    fn __copy__(&self, py: Python<'_>) -> PyResult<Self> {
        self.copy(py)
    }

    fn __deepcopy__(&self, py: Python<'_>, _memo: &Bound<'_, PyAny>) -> PyResult<Self> {
        self.copy(py)
    }

    /// The material, as a dict of the scene format (strengths before the
    /// points' factors).
    #[getter]
    fn material<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let v = self.with(py, |p| p.material().clone())?;
        conv::to_python(py, &v)
    }

    /// The fabric, as a dict of the scene format.
    #[getter]
    fn fabric<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let v = self.with(py, |p| p.fabric().clone())?;
        conv::to_python(py, &v)
    }

    /// The numerics, as a dict of the scene format.
    #[getter]
    fn numerics<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let v = self.with(py, |p| p.numerics().clone())?;
        conv::to_python(py, &v)
    }

    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        let (n, d) = self.with(py, |p| (p.len(), p.fabric().directions))?;
        Ok(format!("hbond.MaterialPoints(n={n}, directions={d})"))
    }
}
