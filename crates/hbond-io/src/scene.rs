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

/// Levenshtein distance, for "did you mean" suggestions.
fn distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut prev = row[0];
        row[0] = i + 1;
        for (j, cb) in b.iter().enumerate() {
            let cur = row[j + 1];
            row[j + 1] = if ca == *cb {
                prev
            } else {
                1 + prev.min(row[j]).min(row[j + 1])
            };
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
            let d = if c.starts_with(key) || key.starts_with(c) {
                1
            } else {
                distance(key, c)
            };
            (d, c)
        })
        .filter(|(d, c)| *d <= (c.len().max(key.len()) / 2).max(2))
        .min_by_key(|(d, _)| *d)
        .map(|(_, c)| c)
}

/// What the value at `path` must be, in the scene's terms (`an integer in
/// [1, 1000]`), from the schema.
fn expected_at(path: &str) -> Option<String> {
    let ty = crate::schema::key(path)?.ty;
    let ty = ty
        .replace("float", "a number")
        .replace("integer", "a whole number")
        .replace("bool", "`true` or `false`")
        .replace("mapping", "a mapping")
        .replace("list of floats", "a list of numbers")
        .replace("list", "a list");
    Some(ty.replace(">=", "≥"))
}

/// Rewrite serde's message at `path` into ours: the scene's terms instead
/// of Rust's (types, `unit value`, `struct`), and a suggestion for an
/// unknown key.
fn humanize_at(msg: &str, path: &str) -> String {
    let m = humanize(msg);
    let expected = expected_at(path);
    if m.contains("invalid type: unit value") || m.contains("invalid type: null") {
        return match expected {
            Some(e) => format!("needs a value ({e})"),
            None => "needs a value".into(),
        };
    }
    if m.contains("expected struct") || m.contains("expected a mapping") {
        return "must be a mapping of keys to values".into();
    }
    if let Some(rest) = m.strip_prefix("invalid type: string \"") {
        let value = rest.split('"').next().unwrap_or("");
        let wants_number = expected.as_deref().is_some_and(|e| e.contains("number"));
        let has_unit = value.chars().any(|c| c.is_ascii_alphabetic())
            && value
                .chars()
                .next()
                .is_some_and(|c| c.is_ascii_digit() || c == '-');
        let lower = value.to_ascii_lowercase();
        let bare = lower.trim_start_matches(['+', '-']);
        if wants_number && matches!(bare, "inf" | "infinity" | "nan") {
            return format!(
                "`{value}` is not a YAML number: write `.inf` (or `-.inf`, `.nan`) for an infinite value{}",
                if bare == "nan" { "" } else { ", or null for an unlimited strength" }
            );
        }
        if wants_number && value.parse::<f64>().is_ok_and(f64::is_infinite) {
            return format!(
                "`{value}` overflows: the largest number is about 1.8e308; write `.inf` (or null) for an unlimited strength"
            );
        }
        if wants_number && has_unit {
            return format!(
                "`{value}` is not a number: values are plain numbers in SI units (Pa for stresses, N for forces, m, N/m), without a unit; write 1.0e5 for 100 kPa"
            );
        }
    }
    match (m.find(", expected "), expected) {
        (Some(i), Some(e)) if m.starts_with("invalid type") || m.starts_with("invalid value") => {
            format!("{}, expected {e}", &m[..i])
        }
        _ => m,
    }
}

/// Rewrite serde's message into ours, with a suggestion for unknown keys.
fn humanize(msg: &str) -> String {
    // serde_yaml may prefix its own path ("fabric: unknown field …") and
    // suffix a location (" at line 3 column 3"): both are ours to render.
    let mut msg = msg.to_string();
    if let Some(i) = msg.find(" at line ") {
        msg.truncate(i);
    }
    // Say what a value must be in the user's terms, not Rust's type names.
    if msg.ends_with("expected usize") {
        msg = msg.replace("expected usize", "expected a whole number ≥ 0");
    } else if msg.ends_with("expected f64") {
        msg = msg.replace("expected f64", "expected a number");
    }
    // serde: "unknown field `x`, expected one of `a`, `b`" or "expected `a` or `b`"
    for (prefix, what) in [("unknown field `", "key"), ("unknown variant `", "value")] {
        if let Some(at) = msg.find(prefix) {
            let rest = &msg[at + prefix.len()..];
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
                    expected
                        .iter()
                        .map(|e| format!("`{e}`"))
                        .collect::<Vec<_>>()
                        .join(", ")
                ));
            }
            return out;
        }
    }
    if let Some(at) = msg.find("missing field `") {
        let rest = &msg[at + "missing field `".len()..];
        if let Some(end) = rest.find('`') {
            return format!("missing required key `{}`", &rest[..end]);
        }
    }
    if msg.contains("expected map with a single key") || msg.contains("Value::Tagged enum") {
        return "expected exactly one of `{strain: …}` or `{stress: …}`".into();
    }
    // Strip serde_yaml's own path prefix ("material.radius: invalid type …").
    if let Some((head, tail)) = msg.split_once(": ") {
        if !head.contains(' ') {
            return tail.to_string();
        }
    }
    msg
}

/// One segment of a scene path: a mapping key or a list index.
#[derive(Clone, Debug, PartialEq, Eq)]
enum Seg {
    Key(String),
    Index(usize),
}

/// Split a scene path (`stages[1].e11.strain`, `stages.1.steps`) into segments.
fn segments(path: &str) -> Vec<Seg> {
    let mut out = Vec::new();
    for part in path.replace('[', ".").replace(']', "").split('.') {
        if part.is_empty() || part == "?" {
            continue;
        }
        match part.parse::<usize>() {
            Ok(i) => out.push(Seg::Index(i)),
            Err(_) => out.push(Seg::Key(part.to_string())),
        }
    }
    out
}

/// Render segments as a scene path, `stages[1].steps`.
fn render_path(segs: &[Seg]) -> String {
    let mut s = String::new();
    for seg in segs {
        match seg {
            Seg::Key(k) => {
                if !s.is_empty() {
                    s.push('.');
                }
                s.push_str(k);
            }
            Seg::Index(i) => s.push_str(&format!("[{i}]")),
        }
    }
    s
}

/// Finding the line and column of a path in YAML text: a deserializer seed
/// that walks down the path and fails on purpose at its node, so that
/// serde_yaml attaches the node's location to the error.
mod locate {
    use super::Seg;
    use serde::de::{self, DeserializeSeed, IgnoredAny, MapAccess, SeqAccess, Visitor};
    use std::fmt;

    const FOUND: &str = "hbond-locate-found";

    /// Fails at whatever node it is given.
    struct Here;

    impl<'de> Visitor<'de> for Here {
        type Value = ();
        fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
            f.write_str("any node")
        }
        fn visit_bool<E: de::Error>(self, _: bool) -> Result<(), E> {
            Err(E::custom(FOUND))
        }
        fn visit_i64<E: de::Error>(self, _: i64) -> Result<(), E> {
            Err(E::custom(FOUND))
        }
        fn visit_u64<E: de::Error>(self, _: u64) -> Result<(), E> {
            Err(E::custom(FOUND))
        }
        fn visit_f64<E: de::Error>(self, _: f64) -> Result<(), E> {
            Err(E::custom(FOUND))
        }
        fn visit_str<E: de::Error>(self, _: &str) -> Result<(), E> {
            Err(E::custom(FOUND))
        }
        fn visit_unit<E: de::Error>(self) -> Result<(), E> {
            Err(E::custom(FOUND))
        }
        fn visit_none<E: de::Error>(self) -> Result<(), E> {
            Err(E::custom(FOUND))
        }
        fn visit_some<D: de::Deserializer<'de>>(self, _: D) -> Result<(), D::Error> {
            Err(de::Error::custom(FOUND))
        }
        fn visit_seq<A: SeqAccess<'de>>(self, _: A) -> Result<(), A::Error> {
            Err(de::Error::custom(FOUND))
        }
        fn visit_map<A: MapAccess<'de>>(self, _: A) -> Result<(), A::Error> {
            Err(de::Error::custom(FOUND))
        }
        fn visit_enum<A: de::EnumAccess<'de>>(self, _: A) -> Result<(), A::Error> {
            Err(de::Error::custom(FOUND))
        }
    }

    /// Walks down `.0`; at its end, fails at the node.
    struct Walk<'a>(&'a [Seg]);

    impl<'de> DeserializeSeed<'de> for Walk<'_> {
        type Value = ();
        fn deserialize<D: de::Deserializer<'de>>(self, d: D) -> Result<(), D::Error> {
            if self.0.is_empty() {
                d.deserialize_any(Here)
            } else {
                d.deserialize_any(self)
            }
        }
    }

    /// A mapping key: fails at the key itself when it is the last segment.
    struct Key<'a> {
        want: &'a str,
        last: bool,
    }

    impl<'de> DeserializeSeed<'de> for Key<'_> {
        type Value = bool;
        fn deserialize<D: de::Deserializer<'de>>(self, d: D) -> Result<bool, D::Error> {
            d.deserialize_any(self)
        }
    }

    impl<'de> Visitor<'de> for Key<'_> {
        type Value = bool;
        fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
            f.write_str("a key")
        }
        fn visit_str<E: de::Error>(self, k: &str) -> Result<bool, E> {
            let hit = k == self.want;
            if hit && self.last {
                // Fail inside the key's own deserializer, so the key's location is attached.
                return Err(E::custom(FOUND));
            }
            Ok(hit)
        }
        fn visit_bool<E: de::Error>(self, _: bool) -> Result<bool, E> {
            Ok(false)
        }
        fn visit_i64<E: de::Error>(self, _: i64) -> Result<bool, E> {
            Ok(false)
        }
        fn visit_u64<E: de::Error>(self, _: u64) -> Result<bool, E> {
            Ok(false)
        }
        fn visit_f64<E: de::Error>(self, _: f64) -> Result<bool, E> {
            Ok(false)
        }
        fn visit_unit<E: de::Error>(self) -> Result<bool, E> {
            Ok(false)
        }
        fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<bool, A::Error> {
            while seq.next_element::<IgnoredAny>()?.is_some() {}
            Ok(false)
        }
        fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<bool, A::Error> {
            while map.next_entry::<IgnoredAny, IgnoredAny>()?.is_some() {}
            Ok(false)
        }
    }

    impl<'de> Visitor<'de> for Walk<'_> {
        type Value = ();
        fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
            f.write_str("a mapping or a list")
        }
        fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<(), A::Error> {
            let Some(Seg::Key(want)) = self.0.first() else {
                while map.next_entry::<IgnoredAny, IgnoredAny>()?.is_some() {}
                return Ok(());
            };
            let last = self.0.len() == 1;
            while let Some(hit) = map.next_key_seed(Key { want, last })? {
                if hit {
                    map.next_value_seed(Walk(&self.0[1..]))?;
                } else {
                    map.next_value::<IgnoredAny>()?;
                }
            }
            Ok(())
        }
        fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<(), A::Error> {
            let Some(Seg::Index(want)) = self.0.first() else {
                while seq.next_element::<IgnoredAny>()?.is_some() {}
                return Ok(());
            };
            let mut i = 0;
            loop {
                let found = if i == *want {
                    seq.next_element_seed(Walk(&self.0[1..]))?
                } else {
                    seq.next_element::<IgnoredAny>()?.map(|_| ())
                };
                if found.is_none() {
                    return Ok(());
                }
                i += 1;
            }
        }
        fn visit_bool<E: de::Error>(self, _: bool) -> Result<(), E> {
            Ok(())
        }
        fn visit_i64<E: de::Error>(self, _: i64) -> Result<(), E> {
            Ok(())
        }
        fn visit_u64<E: de::Error>(self, _: u64) -> Result<(), E> {
            Ok(())
        }
        fn visit_f64<E: de::Error>(self, _: f64) -> Result<(), E> {
            Ok(())
        }
        fn visit_str<E: de::Error>(self, _: &str) -> Result<(), E> {
            Ok(())
        }
        fn visit_unit<E: de::Error>(self) -> Result<(), E> {
            Ok(())
        }
    }

    /// The 1-based line and column of the node at `path` in `text`; the
    /// node's key when the path ends in a key.
    pub(super) fn find(text: &str, path: &[Seg]) -> Option<(usize, usize)> {
        if path.is_empty() {
            return None;
        }
        let de = serde_yaml::Deserializer::from_str(text);
        match Walk(path).deserialize(de) {
            Err(e) if e.to_string().contains(FOUND) => e.location().map(|l| (l.line(), l.column())),
            _ => None,
        }
    }
}

/// The stages as an externally tagged enum: serde loses the path inside an
/// internally tagged enum, so a stage that fails to parse is parsed again
/// through this mirror of [`Stage`] to name the offending key.
mod stage_check {
    use hbond_core::params::{Component, CyclicControl, Lateral};
    use serde::Deserialize;

    #[allow(dead_code)]
    #[derive(Deserialize)]
    #[serde(rename_all = "snake_case", deny_unknown_fields)]
    pub(super) enum StageCheck {
        Isotropic {
            #[serde(default)]
            name: Option<String>,
            steps: usize,
            pressure: f64,
        },
        Biaxial {
            #[serde(default)]
            name: Option<String>,
            steps: usize,
            lateral_stress: f64,
            axial_strain: f64,
        },
        Proportional {
            #[serde(default)]
            name: Option<String>,
            steps: usize,
            lambda: f64,
            axial_strain: f64,
        },
        General {
            #[serde(default)]
            name: Option<String>,
            steps: usize,
            #[serde(default, alias = "s11")]
            e11: Option<Component>,
            #[serde(default, alias = "s22")]
            e22: Option<Component>,
            #[serde(default, alias = "s12")]
            e12: Option<Component>,
        },
        Cyclic {
            #[serde(default)]
            name: Option<String>,
            control: CyclicControl,
            #[serde(default)]
            lateral: Lateral,
            cycles: usize,
            steps_per_cycle: usize,
        },
        ConstantP {
            #[serde(default)]
            name: Option<String>,
            steps: usize,
            axial_strain: f64,
        },
    }
}

/// A better path and message for an error inside the stage `stage`.
fn refine_stage_error(stage: &serde_yaml::Value) -> Option<(Vec<Seg>, String)> {
    use serde_yaml::Value;
    let Value::Mapping(m) = stage else {
        return None;
    };
    let ty = m.get("type")?.as_str()?.to_string();
    let mut rest = m.clone();
    rest.remove("type");
    // A component `{strain: x}` is read by the mirror as the tag `!strain x`.
    for (k, v) in rest.iter_mut() {
        let is_component = k
            .as_str()
            .is_some_and(|k| matches!(k, "e11" | "e22" | "e12" | "s11" | "s22" | "s12"));
        if let (true, Value::Mapping(c)) = (is_component, &*v) {
            if let (1, Some((Value::String(tag), x))) = (c.len(), c.iter().next()) {
                *v = Value::Tagged(Box::new(serde_yaml::value::TaggedValue {
                    tag: serde_yaml::value::Tag::new(tag.clone()),
                    value: x.clone(),
                }));
            }
        }
    }
    let tagged = Value::Tagged(Box::new(serde_yaml::value::TaggedValue {
        tag: serde_yaml::value::Tag::new(ty),
        value: Value::Mapping(rest),
    }));
    let r: Result<stage_check::StageCheck, _> = serde_path_to_error::deserialize(tagged);
    let e = r.err()?;
    let segs: Vec<Seg> = segments(&e.path().to_string())
        .into_iter()
        .skip(1)
        .collect();
    let path =
        render_path(&[vec![Seg::Key("stages".into()), Seg::Index(0)], segs.clone()].concat());
    Some((segs, humanize_at(&e.into_inner().to_string(), &path)))
}

/// A float with no fraction becomes an integer (`steps: 1e3`, `directions:
/// 90.0`), so that whole-number keys accept it; a number key reads an
/// integer as well, so nothing else changes.
fn whole_numbers(v: &mut serde_yaml::Value) {
    use serde_yaml::{Number, Value};
    match v {
        Value::Number(n) if n.is_f64() => {
            let x = n.as_f64().unwrap_or(f64::NAN);
            if x.is_finite() && x.fract() == 0.0 && x.abs() < 9.0e15 && x != 0.0 {
                *v = Value::Number(if x >= 0.0 {
                    Number::from(x as u64)
                } else {
                    Number::from(x as i64)
                });
            } else if x == 0.0 && x.is_sign_positive() {
                *v = Value::Number(Number::from(0u64));
            }
        }
        Value::Sequence(s) => s.iter_mut().for_each(whole_numbers),
        Value::Mapping(m) => m.iter_mut().for_each(|(_, x)| whole_numbers(x)),
        Value::Tagged(t) => whole_numbers(&mut t.value),
        _ => {}
    }
}

/// Deserialize a scene from a YAML value; the error has a path but no location.
fn deserialize_scene(value: &serde_yaml::Value) -> Result<Scene, (Vec<Seg>, String)> {
    let mut value = value.clone();
    whole_numbers(&mut value);
    let auto = take_auto(&mut value)?;
    let value = &value;
    let scene = serde_path_to_error::deserialize::<_, Scene>(value.clone()).map_err(|e| {
        let mut segs = segments(&e.path().to_string());
        let mut message = humanize_at(&e.into_inner().to_string(), &render_path(&segs));
        if let [Seg::Key(k), Seg::Index(i)] = segs.as_slice() {
            if k == "stages" {
                if let Some((sub, msg)) = value
                    .get("stages")
                    .and_then(|s| s.get(*i))
                    .and_then(refine_stage_error)
                {
                    segs.extend(sub);
                    message = msg;
                }
            }
        }
        (segs, message)
    })?;
    Ok(Scene {
        directions_auto: auto,
        ..scene
    })
}

/// Take `fabric.directions: auto` and `fabric.error` out of a scene value,
/// leaving the pilot's count in `fabric.directions` for the rest of the
/// parse. `error` is refused without `directions: auto`, and when it is not
/// a number; its range is checked by [`AutoDirections::validate`].
fn take_auto(value: &mut serde_yaml::Value) -> Result<Option<AutoDirections>, (Vec<Seg>, String)> {
    use serde_yaml::Value;
    let Some(Value::Mapping(fabric)) = value.get_mut("fabric") else {
        return Ok(None);
    };
    let at = |k: &str| vec![Seg::Key("fabric".into()), Seg::Key(k.into())];
    let auto = matches!(fabric.get("directions"), Some(Value::String(s)) if s == "auto");
    let Some(error) = fabric.remove("error") else {
        if auto {
            fabric.insert(
                "directions".into(),
                crate::directions::PILOT_DIRECTIONS.into(),
            );
            return Ok(Some(AutoDirections { error: None }));
        }
        return Ok(None);
    };
    let shown = |v: &Value| {
        serde_yaml::to_string(v)
            .map(|t| t.trim().to_string())
            .unwrap_or_default()
    };
    if !auto {
        let n = match fabric.get("directions") {
            Some(d) => format!("`fabric.directions` is {}", shown(d)),
            None => format!(
                "`fabric.directions` is left out (so {})",
                Fabric::default().directions
            ),
        };
        return Err((
            at("error"),
            format!(
                "{} is the target error of `fabric.directions: auto`, but {n}: \
                 write `directions: auto` to have the run choose N for this target, \
                 or remove `error` to run at the count given",
                shown(&error)
            ),
        ));
    }
    let error = match &error {
        Value::Number(n) => n.as_f64().unwrap_or(f64::NAN),
        Value::Null => {
            return Err((
                at("error"),
                "needs a value (a number in (0, 1), the target error relative to the peak |q|)"
                    .into(),
            ))
        }
        other => {
            let what = match other {
                Value::Sequence(_) => "a list".to_string(),
                Value::Mapping(_) => "a mapping".to_string(),
                v => format!("`{}`", shown(v)),
            };
            return Err((
                at("error"),
                format!(
                    "{what} is not a number: the target of `directions: auto` is a number \
                     in (0, 1), a fraction of the peak |q| such as 0.01 for 1 %"
                ),
            ));
        }
    };
    fabric.insert(
        "directions".into(),
        crate::directions::PILOT_DIRECTIONS.into(),
    );
    Ok(Some(AutoDirections { error: Some(error) }))
}

/// Locate an error at `segs`: in `--set` when an override set that path
/// (or a key under or above it), else in the text.
fn located(
    segs: &[Seg],
    message: String,
    text: Option<&str>,
    overrides: &[(String, String)],
) -> SceneError {
    let path = render_path(segs);
    for (k, v) in overrides {
        let ks = segments(k);
        let n = ks.len().min(segs.len());
        if n > 0 && ks[..n] == segs[..n] {
            return SceneError {
                path,
                line: None,
                column: None,
                message: format!("{message} (from `--set {k}={v}`)"),
            };
        }
    }
    // A `type` set by `--set` changes which keys its mapping may have: an
    // error at one of them comes from that override, not from a line of
    // the file (which, for a built-in scene, the user has never seen).
    for (k, v) in overrides {
        let ks = segments(k);
        let Some((Seg::Key(last), parent)) = ks.split_last() else {
            continue;
        };
        if last == "type" && segs.len() > parent.len() && segs[..parent.len()] == *parent {
            let at = render_path(parent);
            return SceneError {
                path,
                line: None,
                column: None,
                message: format!(
                    "{message} (from `--set {k}={v}`: it makes `{at}` of type `{v}` with the keys \
                     it had, and a `--set` cannot remove a key; change a type in a scene file, \
                     e.g. one written by `hbond example NAME > scene.yaml`)"
                ),
            };
        }
    }
    let loc = text.and_then(|t| locate::find(t, segs));
    SceneError {
        path,
        line: loc.map(|l| l.0),
        column: loc.map(|l| l.1),
        message,
    }
}

/// Deserialize and validate a YAML value; errors are located in `text`
/// (the value's source, if any) or in the overrides. A key left out takes
/// the core's default (the paper's calibrated material and fabric), at
/// every level: `bond: null` is the way to say "unbonded".
fn resolve(
    value: &serde_yaml::Value,
    text: Option<&str>,
    overrides: &[(String, String)],
) -> Result<Scene, SceneError> {
    let scene =
        deserialize_scene(value).map_err(|(segs, msg)| located(&segs, msg, text, overrides))?;
    validate(&scene).map_err(|e| {
        if e.path.is_empty() {
            e
        } else {
            located(&segments(&e.path), e.message, text, overrides)
        }
    })?;
    Ok(scene)
}

/// Parse a YAML value into a validated scene.
pub fn from_value(value: serde_yaml::Value) -> Result<Scene, SceneError> {
    resolve(&value, None, &[])
}

/// Parse YAML text into a validated scene, with `--set` overrides applied.
///
/// An error names the scene path of the offending key, its line and column
/// in `text` (or the `--set` that put it there), and the reason.
pub fn from_str_with(text: &str, overrides: &[(String, String)]) -> Result<Scene, SceneError> {
    let mut value: serde_yaml::Value = serde_yaml::from_str(text).map_err(|e| SceneError {
        path: String::new(),
        line: e.location().map(|l| l.line()),
        column: e.location().map(|l| l.column()),
        message: humanize(&e.to_string()),
    })?;
    if overrides.is_empty() {
        return resolve(&value, Some(text), overrides);
    }
    // An override lands on the file's scene with every default filled in,
    // so `--set material.bond.strength.shear=8e5` keeps the default
    // stiffness of a bond the file does not spell out.
    let base =
        deserialize_scene(&value).map_err(|(segs, msg)| located(&segs, msg, Some(text), &[]))?;
    value = base.to_plain_value();
    for (k, v) in overrides {
        apply_override(&mut value, k, v)?;
    }
    resolve(&value, Some(text), overrides)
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

/// The canonical spelling of a scene path, `stages[1].steps` for
/// `stages.1.steps` too: two `--set` keys name the same value when their
/// canonical paths are equal.
pub fn canonical_path(key: &str) -> String {
    render_path(&segments(key))
}

/// Split `KEY=VALUE`.
pub fn parse_assignment(s: &str) -> Result<(String, String), String> {
    let (k, v) = s
        .split_once('=')
        .ok_or_else(|| format!("`{s}` is not KEY=VALUE"))?;
    if k.trim().is_empty() {
        return Err(format!("`{s}` has an empty key"));
    }
    Ok((k.trim().to_string(), v.trim().to_string()))
}

/// Set the scalar at a dotted path (`material.bond.strength.shear`,
/// `stages[1].steps` or `stages.1.steps`) to a YAML scalar.
pub fn apply_override(
    root: &mut serde_yaml::Value,
    key: &str,
    value: &str,
) -> Result<(), SceneError> {
    use serde_yaml::Value;
    let parsed: Value = serde_yaml::from_str(value)
        .map_err(|e| SceneError::plain(key, format!("`{value}` is not a YAML value: {e}")))?;
    if matches!(parsed, Value::Mapping(_) | Value::Sequence(_)) && !value.starts_with('[') {
        return Err(SceneError::plain(key, format!("`{value}` is not a scalar")));
    }
    let parts: Vec<String> = key
        .replace('[', ".")
        .replace(']', "")
        .split('.')
        .map(str::to_string)
        .collect();
    let mut cur = root;
    for (n, part) in parts.iter().enumerate() {
        let last = n + 1 == parts.len();
        if let Ok(i) = part.parse::<usize>() {
            let Value::Sequence(seq) = cur else {
                return Err(SceneError::plain(
                    key,
                    format!("`{part}` indexes something that is not a list"),
                ));
            };
            let len = seq.len();
            let Some(slot) = seq.get_mut(i) else {
                return Err(SceneError::plain(
                    key,
                    format!("index {i} is out of range (the list has {len} items)"),
                ));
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
                return Err(SceneError::plain(
                    key,
                    format!("`{part}` is inside a value that is not a mapping"),
                ));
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

/// The three scene keys that describe a material point.
pub const SECTION_KEYS: [&str; 3] = ["material", "fabric", "numerics"];

/// The `material`, `fabric` and `numerics` of a scene, without stages: what
/// a material point needs (the C interface's `yaml` argument).
#[derive(Clone, Debug, PartialEq)]
pub struct Sections {
    /// Grain and bond material.
    pub material: Material,
    /// Cell set.
    pub fabric: Fabric,
    /// Numerical settings.
    pub numerics: Numerics,
}

/// Parse YAML text holding a mapping with the keys [`SECTION_KEYS`], each
/// optional, into validated sections with every default filled in (empty
/// text or `{}` gives the defaults).
///
/// The text is read like a scene file (the same types, ranges, defaults and
/// messages, located at their line and column), and a key other than the
/// three is refused with a suggestion.
pub fn sections_from_str(text: &str) -> Result<Sections, SceneError> {
    use serde_yaml::Value;
    let value: Value = serde_yaml::from_str(text).map_err(|e| SceneError {
        path: String::new(),
        line: e.location().map(|l| l.line()),
        column: e.location().map(|l| l.column()),
        message: humanize(&e.to_string()),
    })?;
    let mut map = match value {
        Value::Null => serde_yaml::Mapping::new(),
        Value::Mapping(m) => m,
        other => {
            let what = match other {
                Value::Bool(_) => "a boolean",
                Value::Number(_) => "a number",
                Value::String(_) => "a string",
                Value::Sequence(_) => "a list",
                _ => "a tagged value",
            };
            return Err(SceneError::plain(
                "",
                format!(
                    "expected a mapping with the keys `material`, `fabric` and `numerics` (each optional), found {what}"
                ),
            ));
        }
    };
    let valid = SECTION_KEYS
        .iter()
        .map(|k| format!("`{k}`"))
        .collect::<Vec<_>>()
        .join(", ");
    for key in map.keys() {
        let name = match key {
            Value::String(k) => k.clone(),
            other => serde_yaml::to_string(other)
                .unwrap_or_default()
                .trim()
                .to_string(),
        };
        if !SECTION_KEYS.contains(&name.as_str()) {
            let hint = suggest(&name, SECTION_KEYS)
                .map(|s| format!("; did you mean `{s}`?"))
                .unwrap_or_default();
            let loc = locate::find(text, &[Seg::Key(name.clone())]);
            return Err(SceneError {
                path: String::new(),
                line: loc.map(|l| l.0),
                column: loc.map(|l| l.1),
                message: format!("unknown key `{name}`{hint} (valid: {valid})"),
            });
        }
    }
    let stages: Value = serde_yaml::from_str("[{type: isotropic, pressure: 0.0, steps: 1}]")
        .map_err(|e| SceneError::plain("stages", e.to_string()))?;
    map.insert(Value::String("stages".into()), stages);
    let scene = resolve(&Value::Mapping(map), Some(text), &[])?;
    scene.require_count("a material point")?;
    Ok(Sections {
        material: scene.material,
        fabric: scene.fabric,
        numerics: scene.numerics,
    })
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

/// The built-in scenes: `(name, YAML text)`. The first is the default.
pub const BUILTIN: &[(&str, &str)] = &[
    (
        "paper-biaxial-bonded",
        include_str!("../scenes/paper-biaxial-bonded.yaml"),
    ),
    (
        "paper-biaxial-unbonded",
        include_str!("../scenes/paper-biaxial-unbonded.yaml"),
    ),
    ("proportional", include_str!("../scenes/proportional.yaml")),
    ("general", include_str!("../scenes/general.yaml")),
];

/// Where a scene's text came from, for error messages.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Source {
    /// A file.
    File(PathBuf),
    /// A built-in scene, by name.
    Builtin(&'static str),
}

impl std::fmt::Display for Source {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Source::File(p) => write!(f, "{}", p.display()),
            Source::Builtin(n) => write!(f, "built-in scene `{n}`"),
        }
    }
}

/// The text of the scene named by `arg`: a file of that name, or else the
/// built-in scene of that name (a file takes precedence).
pub fn read_source(arg: &str) -> Result<(String, Source), SceneError> {
    let path = Path::new(arg);
    if path.exists() {
        let text = std::fs::read_to_string(path)
            .map_err(|e| SceneError::plain("", format!("cannot read {arg}: {e}")))?;
        return Ok((text, Source::File(path.to_path_buf())));
    }
    if let Some((name, text)) = BUILTIN.iter().find(|(n, _)| *n == arg) {
        return Ok((text.to_string(), Source::Builtin(name)));
    }
    let names: Vec<&str> = BUILTIN.iter().map(|(n, _)| *n).collect();
    let hint = suggest(arg, names.iter().copied())
        .map(|s| format!("; did you mean `{s}`?"))
        .unwrap_or_default();
    Err(SceneError::plain(
        "",
        format!(
            "cannot read {arg}: no such file, and no built-in scene of that name{hint} (built-in: {})",
            names.join(", ")
        ),
    ))
}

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

    /// The built-in paper scenes and their copies in `examples/paper/` are
    /// one scene: they resolve to the same material, fabric, numerics and
    /// stages (their names and output settings may differ).
    #[test]
    fn builtin_paper_scenes_equal_their_examples() {
        for (builtin_name, file) in [
            ("paper-biaxial-bonded", "biaxial-bonded.yaml"),
            ("paper-biaxial-unbonded", "biaxial-unbonded.yaml"),
        ] {
            let path = Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("../../examples/paper")
                .join(file);
            let a = from_str(builtin(builtin_name).unwrap()).unwrap();
            let b = from_path(&path, &[]).unwrap();
            assert_eq!(
                (&a.material, &a.fabric, &a.numerics, &a.stages),
                (&b.material, &b.fabric, &b.numerics, &b.stages),
                "{builtin_name} differs from examples/paper/{file}"
            );
        }
    }

    #[test]
    fn unknown_key_suggests_the_nearest() {
        let e = from_str("fabric: {opening_angle: 40}\nstages: []\n").unwrap_err();
        assert!(
            e.message.contains("did you mean `opening_angle_deg`?"),
            "{e}"
        );
        assert_eq!(e.path, "fabric.opening_angle");
        assert!(e.line.is_some());
    }

    #[test]
    fn a_key_left_out_takes_the_paper_default_at_every_level() {
        let stage = "stages: [{type: isotropic, pressure: 1e5, steps: 1}]\n";
        let s = from_str(&format!("material: {{radius: 1.0}}\n{stage}")).unwrap();
        assert_eq!(s.material, Material::default());
        assert_eq!(s.fabric.opening_angle_deg, 45.0);
        assert_eq!(s.material.particle_stiffness.tangential, 2.4e8);
        let s = from_str(&format!("material: {{bond: null}}\n{stage}")).unwrap();
        assert!(s.material.bond.is_none());
        let s = from_str(&format!(
            "material: {{bond: {{strength: {{shear: 1e5, traction: .inf, compression: null}}}}}}\n{stage}"
        ))
        .unwrap();
        let b = s.material.bond.unwrap();
        assert_eq!(b.stiffness, hbond_core::params::Bond::default().stiffness);
        assert!(b.strength.compression.is_infinite() && b.strength.traction.is_infinite());
        assert_eq!(b.strength.shear, 1e5);
        // The default scene, a scene without material and the core agree.
        assert_eq!(default_scene().material, Material::default());
        assert_eq!(default_scene().fabric, Fabric::default());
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
    fn override_lands_on_the_defaults() {
        let text = "stages: [{type: isotropic, pressure: 1e5, steps: 1}]\n";
        let s = from_str_with(
            text,
            &[("material.bond.strength.shear".into(), "8e5".into())],
        )
        .unwrap();
        let b = s.material.bond.unwrap();
        assert_eq!(b.strength.shear, 8e5);
        assert_eq!(
            b.stiffness,
            hbond_core::params::Material::default()
                .bond
                .unwrap()
                .stiffness
        );
        // A general stage's components survive the round trip through a value.
        let s = from_str_with(
            builtin("general").unwrap(),
            &[("stages[1].e11.strain".into(), "0.02".into())],
        )
        .unwrap();
        assert_eq!(
            s.stages[1],
            from_str(builtin("general").unwrap())
                .map(|g| {
                    let mut st = g.stages[1].clone();
                    if let Stage::General { e11, .. } = &mut st {
                        *e11 = Some(hbond_core::params::Component::Strain(0.02));
                    }
                    st
                })
                .unwrap()
        );
    }

    #[test]
    fn errors_are_located_in_the_text_or_in_the_override() {
        let text = "name: x\nfabric:\n  directions: 1\nstages: [{type: isotropic, pressure: 1e5, steps: 1}]\n";
        let e = from_str(text).unwrap_err();
        assert_eq!(
            (e.path.as_str(), e.line, e.column),
            ("fabric.directions", Some(3), Some(3))
        );
        let e = from_str_with(text, &[("fabric.directions".into(), "0".into())]).unwrap_err();
        assert!(e.message.contains("--set fabric.directions=0"), "{e}");
        assert!(from_str_with(text, &[("fabric.directions".into(), "90".into())]).is_ok());
    }

    #[test]
    fn resolved_scene_round_trips() {
        let s = default_scene();
        let again = from_str(&s.to_yaml()).unwrap();
        assert_eq!(s, again);
    }
}
