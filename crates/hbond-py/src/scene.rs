//! `hbond.Scene`: a validated scene, read from a dict, YAML text or a file.

use crate::conv;
use crate::errors::{hbond_error, invalid_input, scene_error, scene_input};
use hbond_io::scene::{self, Scene};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyString, PyType};
use std::path::PathBuf;

/// A validated scene: material, fabric, numerics, stages and output settings,
/// every default filled in.
///
/// ``Scene(source)`` reads ``source``, which is one of:
///
/// - a ``dict`` in the scene format of the CLI (the keys of a YAML scene);
/// - YAML text (a ``str`` with a newline or a ``key: value``);
/// - a path to a YAML file (a ``pathlib.Path``, or a ``str`` naming a file);
/// - the name of a built-in scene (``"proportional"``; a file of that name
///   takes precedence);
/// - ``None``, for the built-in default scene (the paper's bonded biaxial test).
///
/// Invalid input raises ``hbond.HbondError`` naming the field, with the
/// same message as ``hbond validate``. Scenes are immutable, compare by
/// value and pickle.
///
/// >>> s = hbond.Scene({"fabric": {"directions": 90},
/// ...                  "stages": [{"type": "isotropic", "pressure": 1e5, "steps": 10}]})
/// >>> s.to_dict()["fabric"]["directions"]
/// 90
#[pyclass(frozen, module = "hbond", name = "Scene")]
#[derive(Clone)]
pub struct PyScene {
    pub(crate) inner: Scene,
}

/// The scene `obj` denotes: a `Scene`, a dict, YAML text, a path, or `None`.
pub(crate) fn scene_from(obj: Option<&Bound<'_, PyAny>>) -> PyResult<Scene> {
    let Some(obj) = obj.filter(|o| !o.is_none()) else {
        return Ok(scene::default_scene());
    };
    if let Ok(s) = obj.cast::<PyScene>() {
        return Ok(s.get().inner.clone());
    }
    if let Ok(text) = obj.cast::<PyString>() {
        let text = text.to_str()?;
        if !std::path::Path::new(text).exists() && scene::builtin(text).is_some() {
            let (yaml, _) = scene::read_source(text).map_err(|e| scene_error(&e))?;
            return scene::from_str(&yaml).map_err(|e| scene_error(&e));
        }
        let looks_like_path = !text.contains('\n')
            && (std::path::Path::new(text).is_file()
                || text.ends_with(".yaml")
                || text.ends_with(".yml"));
        if looks_like_path {
            return from_path(PathBuf::from(text));
        }
        return scene::from_str(text).map_err(|e| {
            if text.contains('\n') || text.contains(':') {
                scene_error(&e)
            } else if std::path::Path::new(text).is_dir() {
                invalid_input(
                    "scene",
                    format!(
                        "`{text}` is a directory, not a scene file: give its scene file \
                     (a run directory holds one, `{text}/scene.yaml`)"
                    ),
                )
            } else {
                invalid_input(
                    "scene",
                    format!(
                        "`{text}` is neither a scene file (no such file) nor a YAML scene: {e}"
                    ),
                )
            }
        });
    }
    if obj.hasattr("__fspath__")? {
        let p: PathBuf = obj.extract()?;
        return from_path(p);
    }
    if obj.cast::<pyo3::types::PyMapping>().is_ok() {
        let value = conv::to_value(obj, "")?;
        return scene::from_value(value).map_err(|e| scene_error(&e));
    }
    Err(invalid_input("scene", format!(
        "scene: invalid type: a Python {} is not a scene (expected a dict, YAML text, a path, an hbond.Scene or None)",
        obj.get_type().name()?
    )))
}

fn from_path(p: PathBuf) -> PyResult<Scene> {
    if p.is_dir() {
        return Err(invalid_input(
            "scene",
            format!(
                "`{}` is a directory, not a scene file: give its scene file \
             (a run directory holds one, `{}`)",
                p.display(),
                p.join("scene.yaml").display()
            ),
        ));
    }
    scene::from_path(&p, &[]).map_err(|e| scene_input(&e, format!("{}: {e}", p.display())))
}

#[pymethods]
impl PyScene {
    #[new]
    #[pyo3(signature = (source = None))]
    fn new(source: Option<&Bound<'_, PyAny>>) -> PyResult<Self> {
        crate::errors::guarded(|| {
            Ok(PyScene {
                inner: scene_from(source)?,
            })
        })
    }

    /// A built-in scene by name (``hbond example`` lists them):
    /// ``paper-biaxial-bonded`` (the default), ``paper-biaxial-unbonded``,
    /// ``proportional``, ``general``.
    #[staticmethod]
    fn builtin(name: &str) -> PyResult<Self> {
        let Some(text) = scene::builtin(name) else {
            let names: Vec<&str> = scene::BUILTIN.iter().map(|(n, _)| *n).collect();
            let hint = scene::suggest(name, names.iter().copied())
                .map(|s| format!("; did you mean `{s}`?"))
                .unwrap_or_default();
            return Err(invalid_input(
                "name",
                format!(
                    "no built-in scene `{name}`{hint} (available: {})",
                    names.join(", ")
                ),
            ));
        };
        Ok(PyScene {
            inner: scene::from_str(text).map_err(|e| scene_error(&e))?,
        })
    }

    /// The names of the built-in scenes, the default first.
    #[staticmethod]
    fn builtins() -> Vec<&'static str> {
        scene::BUILTIN.iter().map(|(n, _)| *n).collect()
    }

    /// The scene's name (also the name of its default output directory).
    #[getter]
    fn name(&self) -> &str {
        &self.inner.name
    }

    /// The scene as a dict of plain Python values, every default filled in.
    /// Infinite bond strengths are ``None``. ``Scene(scene.to_dict())``
    /// gives the same scene back. With ``fabric.directions: auto`` the
    /// fabric has ``"directions": "auto"`` (and ``"error"`` when given).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let d = conv::to_python(py, &self.inner)?;
        if let Some(a) = &self.inner.directions_auto {
            let fabric = d.get_item("fabric")?;
            fabric.set_item("directions", "auto")?;
            if let Some(e) = a.error {
                fabric.set_item("error", e)?;
            }
        }
        Ok(d)
    }

    /// ``fabric.directions: auto``: run the pilot and return how the count
    /// is chosen, the ``directions_choice`` of ``summary.json`` as a dict
    /// (``directions``, the count; ``target``; ``pilot_directions``;
    /// ``pilot_estimate``; ``reason``; ...), without the run itself
    /// (docs/theory.md §11.1). A scene with a count gives ``None``. This is
    /// the way to give an :class:`hbond.Model`, which has no loading path to
    /// pilot on, the count a scene's path needs:
    /// ``hbond.Model(fabric={"directions": scene.choose_directions()["directions"]})``.
    fn choose_directions<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let inner = &self.inner;
        let chosen = crate::errors::detached(py, || {
            hbond_io::directions::resolve(inner, None, None).map(|(_, c)| c)
        })?
        .map_err(|e| crate::errors::run_error(&e))?;
        match chosen {
            Some(c) => conv::to_python(py, &c),
            None => Ok(py.None().into_bound(py)),
        }
    }

    /// The resolved scene as YAML text, as ``hbond validate`` prints it.
    fn to_yaml(&self) -> String {
        self.inner.to_yaml()
    }

    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        other
            .cast::<PyScene>()
            .is_ok_and(|o| o.get().inner == self.inner)
    }

    fn __repr__(&self) -> String {
        let steps: usize = self.inner.stages.iter().map(|s| s.steps()).sum();
        let directions = match &self.inner.directions_auto {
            Some(a) => format!("'auto', error={}", a.target()),
            None => self.inner.fabric.directions.to_string(),
        };
        format!(
            "hbond.Scene(name={:?}, directions={}, stages={}, steps={})",
            self.inner.name,
            directions,
            self.inner.stages.len(),
            steps
        )
    }

    fn __reduce__<'py>(
        slf: &Bound<'py, Self>,
    ) -> PyResult<(Bound<'py, PyAny>, (Bound<'py, PyBytes>,))> {
        let py = slf.py();
        let inner = &slf.get().inner;
        let state = serde_json::to_vec(&(inner, &inner.directions_auto))
            .map_err(|e| hbond_error(format!("cannot pickle the scene: {e}")))?;
        Ok((
            slf.get_type().getattr("_from_state")?,
            (PyBytes::new(py, &state),),
        ))
    }

    /// Rebuild a pickled scene (used by ``pickle``).
    #[classmethod]
    fn _from_state(_cls: &Bound<'_, PyType>, state: &[u8]) -> PyResult<Self> {
        let (mut inner, auto): (Scene, Option<scene::AutoDirections>) =
            serde_json::from_slice(state)
                .map_err(|e| hbond_error(format!("cannot unpickle the scene: {e}")))?;
        inner.directions_auto = auto;
        scene::validate(&inner).map_err(|e| scene_error(&e))?;
        Ok(PyScene { inner })
    }
}
