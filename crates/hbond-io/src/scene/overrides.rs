//! `--set KEY=VALUE` overrides: splitting an assignment, the canonical
//! spelling of a path, and setting a scalar at a path of a YAML value.

use super::locate::{render_path, segments};
use super::SceneError;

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
