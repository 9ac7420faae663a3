//! YAML scenes: parsing, `--set` overrides and validation into a resolved scene.
//!
//! A scene is read in two stages, like ripgrep's low- and high-level
//! arguments: the YAML is deserialized (unknown keys and wrong types are
//! refused with their path, line and column, and a suggestion for a
//! misspelt key), then every value is checked against its range by the
//! core's validators. The result is a [`Scene`] with every default filled in.

//!
//! The module owns the scene types ([`Scene`], [`Output`],
//! [`AutoDirections`], [`SceneError`]) and the range check of a
//! deserialized scene ([`validate`]); its submodules own the rest:
//!
//! - `parse`: YAML text or value to a validated scene ([`from_str`],
//!   [`from_str_with`], [`from_path`], [`from_value`], [`sections_from_str`]);
//! - `typed`: deserialization whose errors are kinds with their data (an
//!   unknown key and the valid ones, a missing key, a value of the wrong
//!   type), not message texts;
//! - `messages`: those errors in the scene's terms, what a value must be
//!   taken from the schema ([`crate::schema`]), with a suggestion for a
//!   misspelt key ([`suggest`]);
//! - `locate`: scene paths, and the line and column of a path in the text
//!   or the `--set` that put a value there;
//! - `overrides`: `--set KEY=VALUE` ([`parse_assignment`],
//!   [`apply_override`], [`canonical_path`]);
//! - `builtin`: the built-in scenes ([`BUILTIN`], [`builtin`],
//!   [`read_source`], [`default_scene`]).

mod builtin;
pub(crate) mod locate;
mod messages;
mod overrides;
mod parse;
pub(crate) mod typed;

pub use builtin::{builtin, default_scene, read_source, Source, BUILTIN};
pub use messages::suggest;
pub use overrides::{apply_override, canonical_path, parse_assignment};
pub use parse::{
    from_path, from_str, from_str_with, from_value, sections_from_str, Sections, SECTION_KEYS,
};

use hbond_core::params::{Fabric, Material, Numerics, Stage};
use hbond_core::HbondError;
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

/// Output settings of a scene.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct Output {
    /// Output directory; default `hbond-out/<name>`.
    #[serde(skip_serializing_if = "Option::is_none")]
    #[schemars(extend("format" = "path"))]
    pub dir: Option<PathBuf>,
    /// Write every n-th step (the last step of each stage is always written).
    pub every: usize,
    /// Orientations \[deg\] whose cells are written to `cells.csv`.
    pub track_orientations_deg: Vec<f64>,
}

impl Default for Output {
    fn default() -> Self {
        Output {
            dir: None,
            every: 1,
            track_orientations_deg: Vec::new(),
        }
    }
}

fn default_name() -> String {
    "scene".into()
}

/// A complete scene: material, fabric, numerics, stages and output.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// Name of the scene (and of its default output directory).
    #[serde(default = "default_name")]
    pub name: String,
    /// Grain and bond material.
    #[serde(default)]
    pub material: Material,
    /// Cell set.
    #[serde(default)]
    pub fabric: Fabric,
    /// Numerical settings.
    #[serde(default)]
    pub numerics: Numerics,
    /// Loading stages, run in order.
    pub stages: Vec<Stage>,
    /// Output settings.
    #[serde(default)]
    pub output: Output,
    /// `fabric.directions: auto`: the run chooses `N` for the target
    /// `fabric.error` from a pilot run (docs/theory.md §11.1,
    /// [`crate::directions`]); `None` for a count. While it is set,
    /// `fabric.directions` holds the pilot's count
    /// ([`crate::directions::PILOT_DIRECTIONS`]); a run replaces both by the
    /// count it chose. It is not a serde field: [`Scene::to_plain_value`]
    /// writes it back as `directions: auto` (and `error`) in the fabric.
    #[serde(skip)]
    pub directions_auto: Option<AutoDirections>,
}

/// `fabric.directions: auto` and its target `fabric.error` (docs/theory.md
/// §11.1).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct AutoDirections {
    /// `fabric.error` as given: the target of the run's direction error,
    /// relative to the peak `|q|`; `None` when left out
    /// ([`crate::directions::DEFAULT_ERROR`]).
    pub error: Option<f64>,
}

impl AutoDirections {
    /// The target: `fabric.error`, or its default.
    pub fn target(&self) -> f64 {
        self.error.unwrap_or(crate::directions::DEFAULT_ERROR)
    }

    /// Check the target: a number in (0, 1).
    pub fn validate(&self) -> Result<(), SceneError> {
        let Some(e) = self.error else { return Ok(()) };
        let why = "must be a number in (0, 1): the target of `directions: auto`, a fraction of the peak |q| (0.01 is 1 %)";
        if !e.is_finite() || e <= 0.0 || e >= 1.0 {
            return Err(SceneError::plain(
                "fabric.error",
                format!("{e} is invalid: {why}"),
            ));
        }
        Ok(())
    }
}

/// An error in a scene, located as precisely as the parser allows.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{}", self.render())]
pub struct SceneError {
    /// The YAML path of the offending key, e.g. `fabric.opening_angle_deg`.
    pub path: String,
    /// 1-based line, when known.
    pub line: Option<usize>,
    /// 1-based column, when known.
    pub column: Option<usize>,
    /// What is wrong.
    pub message: String,
}

impl SceneError {
    fn render(&self) -> String {
        let at = match (self.line, self.column) {
            (Some(l), Some(c)) => format!(" (line {l}, column {c})"),
            _ => String::new(),
        };
        if self.path.is_empty() || self.path == "." {
            format!("scene{at}: {}", self.message)
        } else {
            format!("`{}`{at}: {}", self.path, self.message)
        }
    }

    fn plain(path: impl Into<String>, message: impl Into<String>) -> Self {
        SceneError {
            path: path.into(),
            line: None,
            column: None,
            message: message.into(),
        }
    }
}

impl From<HbondError> for SceneError {
    fn from(e: HbondError) -> Self {
        match e {
            HbondError::InvalidParameter {
                field,
                value,
                reason,
            } => SceneError::plain(field, format!("{value} is invalid: {reason}")),
            other => SceneError::plain("", other.to_string()),
        }
    }
}

/// Check the ranges of every value of a deserialized scene.
pub fn validate(s: &Scene) -> Result<(), SceneError> {
    if s.name.trim().is_empty() {
        return Err(SceneError::plain("name", "must not be empty"));
    }
    s.material.validate()?;
    s.fabric.validate()?;
    if let Some(a) = &s.directions_auto {
        a.validate()?;
    }
    s.numerics.validate()?;
    hbond_core::params::validate_stages(&s.stages)?;
    hbond_core::params::validate_reachable(&s.material, &s.stages)?;
    if s.output.every == 0 {
        return Err(SceneError::plain(
            "output.every",
            "0 is invalid: write every n-th step, n ≥ 1",
        ));
    }
    for (i, t) in s.output.track_orientations_deg.iter().enumerate() {
        if !t.is_finite() {
            return Err(SceneError::plain(
                format!("output.track_orientations_deg[{i}]"),
                format!("{t} is invalid: must be a finite angle in degrees"),
            ));
        }
    }
    Ok(())
}

impl Scene {
    /// The name of every stage, as the outputs label it (its `name`, or
    /// `stage1`, `stage2`, …).
    pub fn stage_names(&self) -> Vec<String> {
        self.stages
            .iter()
            .enumerate()
            .map(|(i, s)| s.display_name(i))
            .collect()
    }

    /// The output directory: `output.dir`, or `hbond-out/<name>`.
    pub fn output_dir(&self) -> PathBuf {
        self.output
            .dir
            .clone()
            .unwrap_or_else(|| PathBuf::from("hbond-out").join(&self.name))
    }

    /// The resolved scene as YAML, every default filled in.
    ///
    /// A `general` stage's components are written in the flow form of the
    /// scene format, `e11: {strain: 0.01}`, rather than as YAML tags.
    pub fn to_yaml(&self) -> String {
        serde_yaml::to_string(&self.to_plain_value())
            .unwrap_or_else(|e| format!("# cannot serialize the scene: {e}\n"))
    }

    /// The resolved scene as a YAML value in the form of the scene format:
    /// a component of a `general` stage is `{strain: x}`, not a YAML tag.
    pub fn to_plain_value(&self) -> serde_yaml::Value {
        fn untag(v: &mut serde_yaml::Value) {
            use serde_yaml::Value;
            match v {
                Value::Tagged(t) => {
                    let mut inner = std::mem::replace(&mut t.value, Value::Null);
                    untag(&mut inner);
                    let tag = t.tag.to_string();
                    let mut m = serde_yaml::Mapping::new();
                    m.insert(
                        Value::String(tag.trim_start_matches('!').to_string()),
                        inner,
                    );
                    *v = Value::Mapping(m);
                }
                Value::Mapping(m) => m.iter_mut().for_each(|(_, x)| untag(x)),
                Value::Sequence(s) => s.iter_mut().for_each(untag),
                _ => {}
            }
        }
        let mut v = serde_yaml::to_value(self).unwrap_or(serde_yaml::Value::Null);
        untag(&mut v);
        if let (Some(a), Some(serde_yaml::Value::Mapping(f))) =
            (&self.directions_auto, v.get_mut("fabric"))
        {
            f.insert("directions".into(), "auto".into());
            if let Some(e) = a.error {
                f.insert("error".into(), e.into());
            }
        }
        v
    }

    /// Refuse `fabric.directions: auto` where there is no loading path to
    /// pilot on: `what` (a material point) must be given a count.
    pub fn require_count(&self, what: &str) -> Result<(), SceneError> {
        if self.directions_auto.is_none() {
            return Ok(());
        }
        Err(SceneError::plain(
            "fabric.directions",
            format!(
                "`auto` is invalid here: {what} has no loading path to run the pilot on \
                 (docs/theory.md §11.1); give a count, e.g. the one `auto` chooses for a \
                 scene with its stages (`hbond run`, `hbond.Scene(...).choose_directions()`)"
            ),
        ))
    }
}
