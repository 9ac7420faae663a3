//! `--set KEY=VALUE` overrides: splitting an assignment, the canonical
//! spelling of a path, and setting a scalar at a path of a YAML value. The
//! value is read as the schema says the key holds it: the text itself for
//! a key that holds only a string or a path (`--set output.dir=2024`), a
//! YAML scalar for the others.

use super::locate::{render_path, segments};
use super::SceneError;
use crate::schema::Alt;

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

/// Whether the schema says the key at `key` holds only text (a string or
/// a path).
fn holds_text(key: &str) -> bool {
    crate::schema::node(key).is_some_and(|n| {
        !n.alts.is_empty() && n.alts.iter().all(|a| matches!(a, Alt::String | Alt::Path))
    })
}

/// Set the scalar at a dotted path (`material.bond.strength.shear`,
/// `stages[1].steps` or `stages.1.steps`) to a YAML scalar, or to the text
/// itself for a key that holds a string or a path.
pub fn apply_override(
    root: &mut serde_yaml::Value,
    key: &str,
    value: &str,
) -> Result<(), SceneError> {
    use serde_yaml::Value;
    let parsed: Value = if holds_text(key) {
        Value::String(value.to_string())
    } else {
        serde_yaml::from_str(value)
            .map_err(|e| SceneError::plain(key, format!("`{value}` is not a YAML value: {e}")))?
    };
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

#[cfg(test)]
mod tests {
    use crate::scene::from_str_with;
    use std::path::PathBuf;

    /// A key that holds text takes the text as given, whatever YAML would
    /// make of it; the other keys read a YAML scalar.
    #[test]
    fn a_text_key_takes_the_text_as_given() {
        let text = "stages: [{type: isotropic, pressure: 1.0e5, steps: 1}]";
        let set = |k: &str, v: &str| vec![(k.to_string(), v.to_string())];
        let s = from_str_with(text, &set("name", "2024")).unwrap();
        assert_eq!(s.name, "2024");
        let s = from_str_with(text, &set("output.dir", "1e5")).unwrap();
        assert_eq!(s.output.dir, Some(PathBuf::from("1e5")));
        let s = from_str_with(text, &set("stages[0].name", "true")).unwrap();
        assert_eq!(s.stage_names(), ["true"]);
        let s = from_str_with(text, &set("material.radius", "2")).unwrap();
        assert_eq!(s.material.radius, 2.0);
        let e = from_str_with(text, &set("material.radius", "two")).unwrap_err();
        assert!(e.message.contains("expected a number"), "{e}");
    }
}
