//! serde's deserialization errors in the scene's terms: what a value must
//! be (from the schema), `needs a value` instead of `unit value`, and a
//! suggestion for a misspelt key or value.

use super::locate::{render_path, segments, Seg};

/// The nearest candidate to `key`, if it is near enough to be a misspelling.
pub fn suggest<'a>(key: &str, candidates: impl IntoIterator<Item = &'a str>) -> Option<&'a str> {
    candidates
        .into_iter()
        .map(|c| {
            let d = if c.starts_with(key) || key.starts_with(c) {
                1
            } else {
                strsim::levenshtein(key, c)
            };
            (d, c)
        })
        .filter(|(d, c)| *d <= (c.len().max(key.len()) / 2).max(2))
        .min_by_key(|(d, _)| *d)
        .map(|(_, c)| c)
}

/// What the value at `path` must be, in the scene's terms (`an integer in
/// [1, 1000]`), from the schema.
pub(super) fn expected_at(path: &str) -> Option<String> {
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
pub(super) fn humanize_at(msg: &str, path: &str) -> String {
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
pub(super) fn humanize(msg: &str) -> String {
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
pub(super) fn refine_stage_error(stage: &serde_yaml::Value) -> Option<(Vec<Seg>, String)> {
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
