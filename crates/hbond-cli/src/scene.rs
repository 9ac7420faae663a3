//! YAML scenes: parsing, `--set` overrides and validation into a resolved scene.
//!
//! A scene is read in two stages, like ripgrep's low- and high-level
//! arguments: the YAML is deserialized (unknown keys and wrong types are
//! refused with their path, line and column, and a suggestion for a
//! misspelt key), then every value is checked against its range by the
//! core's validators. The result is a [`Scene`] with every default filled in.

use hbond_core::params::{Fabric, Material, Numerics, Stage};
use hbond_core::HbondError;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// Output settings of a scene.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Output {
    /// Output directory; default `hbond-out/<name>`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub dir: Option<PathBuf>,
    /// Write every n-th step (the last step of each stage is always written).
    pub every: usize,
    /// Orientations [deg] whose cells are written to `cells.csv`.
    pub track_orientations_deg: Vec<f64>,
}

impl Default for Output {
    fn default() -> Self {
        Output { dir: None, every: 1, track_orientations_deg: Vec::new() }
    }
}

fn default_name() -> String {
    "scene".into()
}

/// A complete scene: material, fabric, numerics, stages and output.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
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
        SceneError { path: path.into(), line: None, column: None, message: message.into() }
    }
}

impl From<HbondError> for SceneError {
    fn from(e: HbondError) -> Self {
        match e {
            HbondError::InvalidParameter { field, value, reason } => {
                SceneError::plain(field, format!("{value} is invalid: {reason}"))
            }
            other => SceneError::plain("", other.to_string()),
        }
    }
}

/// Levenshtein distance, for "did you mean" suggestions.
fn distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut prev = row[0];
        row[0] = i + 1;
        for (j, cb) in b.iter().enumerate() {
            let cur = row[j + 1];
            row[j + 1] = if ca == *cb { prev } else { 1 + prev.min(row[j]).min(row[j + 1]) };
            prev = cur;
        }
    }
    row[b.len()]
}

/// The nearest candidate to `key`, if it is near enough to be a misspelling.
pub fn suggest<'a>(key: &str, candidates: impl IntoIterator<Item = &'a str>) -> Option<&'a str> {
    candidates
        .into_iter()
        .map(|c| {
            let d = if c.starts_with(key) || key.starts_with(c) { 1 } else { distance(key, c) };
            (d, c)
        })
        .filter(|(d, c)| *d <= (c.len().max(key.len()) / 2).max(2))
        .min_by_key(|(d, _)| *d)
        .map(|(_, c)| c)
}

/// Rewrite serde's message into ours, with a suggestion for unknown keys.
fn humanize(msg: &str) -> String {
    // serde: "unknown field `x`, expected one of `a`, `b`" or "expected `a` or `b`"
    for (prefix, what) in [("unknown field `", "key"), ("unknown variant `", "value")] {
        if let Some(rest) = msg.strip_prefix(prefix) {
            let Some(end) = rest.find('`') else { break };
            let key = &rest[..end];
            let expected: Vec<&str> = rest[end + 1..].split('`').skip(1).step_by(2).collect();
            let mut out = format!("unknown {what} `{key}`");
            if let Some(s) = suggest(key, expected.iter().copied()) {
                out.push_str(&format!("; did you mean `{s}`?"));
            }
            if !expected.is_empty() {
                out.push_str(&format!(
                    " (valid: {})",
                    expected.iter().map(|e| format!("`{e}`")).collect::<Vec<_>>().join(", ")
                ));
            }
            return out;
        }
    }
    if let Some(rest) = msg.strip_prefix("missing field `") {
        if let Some(end) = rest.find('`') {
            return format!("missing required key `{}`", &rest[..end]);
        }
    }
    msg.to_string()
}

/// Parse a YAML value into a validated scene.
pub fn from_value(value: serde_yaml::Value) -> Result<Scene, SceneError> {
    let scene: Scene = serde_path_to_error::deserialize(value).map_err(|e| {
        let path = e.path().to_string();
        let inner = e.into_inner();
        SceneError { path, line: None, column: None, message: humanize(&inner.to_string()) }
    })?;
    validate(&scene)?;
    Ok(scene)
}

/// Parse YAML text into a validated scene, with `--set` overrides applied.
pub fn from_str_with(text: &str, overrides: &[(String, String)]) -> Result<Scene, SceneError> {
    if overrides.is_empty() {
        // Parse straight from the text to keep line and column numbers.
        let de = serde_yaml::Deserializer::from_str(text);
        let scene: Scene = serde_path_to_error::deserialize(de).map_err(|e| {
            let path = e.path().to_string();
            let inner = e.into_inner();
            let loc = inner.location();
            let mut message = inner.to_string();
            if let Some(i) = message.find(" at line ") {
                message.truncate(i);
            }
            SceneError {
                path,
                line: loc.as_ref().map(|l| l.line()),
                column: loc.as_ref().map(|l| l.column()),
                message: humanize(&message),
            }
        })?;
        validate(&scene)?;
        return Ok(scene);
    }
    let mut value: serde_yaml::Value = serde_yaml::from_str(text).map_err(|e| SceneError {
        path: String::new(),
        line: e.location().map(|l| l.line()),
        column: e.location().map(|l| l.column()),
        message: e.to_string(),
    })?;
    for (k, v) in overrides {
        apply_override(&mut value, k, v)?;
    }
    from_value(value)
}

/// Parse YAML text into a validated scene.
pub fn from_str(text: &str) -> Result<Scene, SceneError> {
    from_str_with(text, &[])
}

/// Read and parse a scene file.
pub fn from_path(path: &Path, overrides: &[(String, String)]) -> Result<Scene, SceneError> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| SceneError::plain("", format!("cannot read {}: {e}", path.display())))?;
    from_str_with(&text, overrides)
}

/// Split `KEY=VALUE`.
pub fn parse_assignment(s: &str) -> Result<(String, String), String> {
    let (k, v) = s.split_once('=').ok_or_else(|| format!("`{s}` is not KEY=VALUE"))?;
    if k.trim().is_empty() {
        return Err(format!("`{s}` has an empty key"));
    }
    Ok((k.trim().to_string(), v.trim().to_string()))
}

/// Set the scalar at a dotted path (`material.bond.strength.shear`,
/// `stages[1].steps` or `stages.1.steps`) to a YAML scalar.
pub fn apply_override(root: &mut serde_yaml::Value, key: &str, value: &str) -> Result<(), SceneError> {
    use serde_yaml::Value;
    let parsed: Value = serde_yaml::from_str(value)
        .map_err(|e| SceneError::plain(key, format!("`{value}` is not a YAML value: {e}")))?;
    if matches!(parsed, Value::Mapping(_) | Value::Sequence(_)) && !value.starts_with('[') {
        return Err(SceneError::plain(key, format!("`{value}` is not a scalar")));
    }
    let parts: Vec<String> = key.replace('[', ".").replace(']', "").split('.').map(str::to_string).collect();
    let mut cur = root;
    for (n, part) in parts.iter().enumerate() {
        let last = n + 1 == parts.len();
        if let Ok(i) = part.parse::<usize>() {
            let Value::Sequence(seq) = cur else {
                return Err(SceneError::plain(key, format!("`{part}` indexes something that is not a list")));
            };
            let len = seq.len();
            let Some(slot) = seq.get_mut(i) else {
                return Err(SceneError::plain(key, format!("index {i} is out of range (the list has {len} items)")));
            };
            if last {
                *slot = parsed;
                return Ok(());
            }
            cur = slot;
        } else {
            if cur.is_null() {
                *cur = Value::Mapping(Default::default());
            }
            let Value::Mapping(map) = cur else {
                return Err(SceneError::plain(key, format!("`{part}` is inside a value that is not a mapping")));
            };
            let k = Value::String(part.clone());
            if last {
                map.insert(k, parsed);
                return Ok(());
            }
            cur = map.entry(k).or_insert(Value::Null);
        }
    }
    Ok(())
}

/// Check the ranges of every value of a deserialized scene.
pub fn validate(s: &Scene) -> Result<(), SceneError> {
    if s.name.trim().is_empty() {
        return Err(SceneError::plain("name", "must not be empty"));
    }
    s.material.validate()?;
    s.fabric.validate()?;
    s.numerics.validate()?;
    hbond_core::params::validate_stages(&s.stages)?;
    if s.output.every == 0 {
        return Err(SceneError::plain("output.every", "0 is invalid: write every n-th step, n ≥ 1"));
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
    /// The output directory: `output.dir`, or `hbond-out/<name>`.
    pub fn output_dir(&self) -> PathBuf {
        self.output.dir.clone().unwrap_or_else(|| PathBuf::from("hbond-out").join(&self.name))
    }

    /// The resolved scene as YAML, every default filled in.
    pub fn to_yaml(&self) -> String {
        serde_yaml::to_string(self).unwrap_or_else(|e| format!("# cannot serialize the scene: {e}\n"))
    }
}

/// The built-in scenes: `(name, YAML text)`. The first is the default.
pub const BUILTIN: &[(&str, &str)] = &[
    ("paper-biaxial-bonded", include_str!("../scenes/paper-biaxial-bonded.yaml")),
    ("paper-biaxial-unbonded", include_str!("../scenes/paper-biaxial-unbonded.yaml")),
    ("proportional", include_str!("../scenes/proportional.yaml")),
    ("general", include_str!("../scenes/general.yaml")),
];

/// The built-in scene called `name`.
pub fn builtin(name: &str) -> Option<&'static str> {
    BUILTIN.iter().find(|(n, _)| *n == name).map(|(_, t)| *t)
}

/// The default scene: the paper's bonded biaxial test.
pub fn default_scene() -> Scene {
    from_str(BUILTIN[0].1).expect("the built-in default scene is valid")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn builtins_parse() {
        for (name, text) in BUILTIN {
            let s = from_str(text).unwrap_or_else(|e| panic!("{name}: {e}"));
            assert_eq!(&s.name, name);
        }
    }

    #[test]
    fn unknown_key_suggests_the_nearest() {
        let e = from_str("fabric: {opening_angle: 40}\nstages: []\n").unwrap_err();
        assert!(e.message.contains("did you mean `opening_angle_deg`?"), "{e}");
        assert_eq!(e.path, "fabric");
        assert!(e.line.is_some());
    }

    #[test]
    fn omitted_bond_is_unbonded_and_omitted_strength_infinite() {
        let s = from_str("material: {radius: 1.0}\nstages: [{type: isotropic, pressure: 1e5, steps: 1}]\n").unwrap();
        assert!(s.material.bond.is_none());
        let s = from_str(
            "material: {bond: {stiffness: {normal: 1e8, tangential: 1e8}, strength: {shear: 1e5}}}\n\
             stages: [{type: isotropic, pressure: 1e5, steps: 1}]\n",
        )
        .unwrap();
        let b = s.material.bond.unwrap();
        assert!(b.strength.compression.is_infinite() && b.strength.shear == 1e5);
    }

    #[test]
    fn override_nested_and_indexed() {
        let s = from_str_with(
            BUILTIN[0].1,
            &[
                ("material.bond.strength.shear".into(), "8e5".into()),
                ("stages[1].steps".into(), "10".into()),
            ],
        )
        .unwrap();
        assert_eq!(s.material.bond.unwrap().strength.shear, 8e5);
        assert_eq!(s.stages[1].steps(), 10);
    }

    #[test]
    fn resolved_scene_round_trips() {
        let s = default_scene();
        let again = from_str(&s.to_yaml()).unwrap();
        assert_eq!(s, again);
    }
}
