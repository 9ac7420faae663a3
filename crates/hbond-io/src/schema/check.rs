//! A YAML value checked against the derived schema, to name the key of an
//! error that serde cannot place.
//!
//! serde reads a union tagged by one of its keys (a stage and its `type`, a
//! strength distribution) by buffering the mapping first, so an error inside
//! it has the path of the whole mapping. When serde refuses a scene, the
//! parser checks the value against the schema the types derive ([`first`]):
//! the first key whose value the schema refuses, at or under serde's path,
//! is the key to name. The errors are built with serde's constructors
//! ([`serde::de::Error`]), so they read as serde's do.

use super::tree::{one_key_union, resolve, single_key, tag_of, variants};
use crate::scene::locate::Seg;
use crate::scene::typed::{unexpected, DeError};
use serde::de::Error as _;
use serde_json::{Map, Value as J};
use serde_yaml::Value;

/// The first error of `value` (a whole scene) against the scene's schema,
/// with its path.
pub(crate) fn first(value: &Value) -> Option<(Vec<Seg>, DeError)> {
    let root = super::tree::root();
    let empty = Map::new();
    let defs = root.get("$defs").and_then(J::as_object).unwrap_or(&empty);
    let mut path = Vec::new();
    let e = Checker { defs }.check(value, &root, &mut path)?;
    Some((path, e))
}

struct Checker<'a> {
    defs: &'a Map<String, J>,
}

/// The names of the types of a JSON schema, as serde's errors name them.
fn expected(types: &[&str]) -> String {
    let names: Vec<&str> = types
        .iter()
        .filter(|t| **t != "null")
        .map(|t| match *t {
            "number" => "f64",
            "integer" => "usize",
            "boolean" => "a boolean",
            "string" => "a string",
            "object" => "a mapping",
            "array" => "a sequence",
            other => other,
        })
        .collect();
    names.join(" or ")
}

/// Whether `v` is of the JSON type `t`.
fn is_type(v: &Value, t: &str) -> bool {
    match (t, v) {
        ("null", Value::Null) => true,
        ("boolean", Value::Bool(_)) => true,
        ("number", Value::Number(_)) => true,
        ("integer", Value::Number(n)) => n.is_i64() || n.is_u64(),
        ("string", Value::String(_)) => true,
        ("array", Value::Sequence(_)) => true,
        ("object", Value::Mapping(_)) => true,
        _ => false,
    }
}

impl<'a> Checker<'a> {
    /// The first error of `v` against `s`; `path` is left at its key.
    fn check(&self, v: &Value, s: &'a J, path: &mut Vec<Seg>) -> Option<DeError> {
        let (r, _) = resolve(self.defs, s);
        if let Some(vs) = variants(r) {
            return self.union(v, vs, path);
        }
        if let Some(c) = r.get("const").and_then(J::as_str) {
            return (v.as_str() != Some(c))
                .then(|| DeError::invalid_value(unexpected(v), &format!("`{c}`").as_str()));
        }
        let types: Vec<&str> = match r.get("type") {
            Some(J::String(t)) => vec![t.as_str()],
            Some(J::Array(ts)) => ts.iter().filter_map(J::as_str).collect(),
            _ => return None,
        };
        let Some(t) = types.iter().find(|t| is_type(v, t)) else {
            return Some(DeError::invalid_type(
                unexpected(v),
                &expected(&types).as_str(),
            ));
        };
        match (*t, v) {
            ("integer", Value::Number(n)) if n.as_u64().is_none() => {
                let unsigned = r.get("minimum").and_then(J::as_f64) == Some(0.0);
                unsigned.then(|| DeError::invalid_value(unexpected(v), &"usize"))
            }
            ("object", Value::Mapping(m)) => self.object(m, r, path),
            ("array", Value::Sequence(items)) => {
                let item = r.get("items")?;
                for (i, x) in items.iter().enumerate() {
                    path.push(Seg::Index(i));
                    if let Some(e) = self.check(x, item, path) {
                        return Some(e);
                    }
                    path.pop();
                }
                None
            }
            _ => None,
        }
    }

    /// A mapping against an object: its keys in order, then the required
    /// keys left out.
    fn object(&self, m: &serde_yaml::Mapping, r: &'a J, path: &mut Vec<Seg>) -> Option<DeError> {
        let empty = Map::new();
        let props = r.get("properties").and_then(J::as_object).unwrap_or(&empty);
        let closed = r.get("additionalProperties") == Some(&J::Bool(false));
        let lookup = |k: &str| {
            props.get(k).or_else(|| {
                props.values().find(|p| {
                    p.get("x-aliases")
                        .and_then(J::as_array)
                        .is_some_and(|a| a.iter().any(|x| x.as_str() == Some(k)))
                })
            })
        };
        for (k, x) in m {
            let key = k.as_str().unwrap_or_default();
            path.push(Seg::Key(key.to_string()));
            match lookup(key) {
                Some(p) => {
                    if let Some(e) = self.check(x, p, path) {
                        return Some(e);
                    }
                }
                None if closed => {
                    let mut valid: Vec<String> = Vec::new();
                    for (name, p) in props {
                        valid.push(name.clone());
                        if let Some(a) = p.get("x-aliases").and_then(J::as_array) {
                            valid.extend(a.iter().filter_map(|x| x.as_str().map(str::to_string)));
                        }
                    }
                    return Some(DeError::UnknownField {
                        field: key.to_string(),
                        expected: valid,
                    });
                }
                None => {}
            }
            path.pop();
        }
        let required = r.get("required").and_then(J::as_array)?;
        let given = |k: &str| {
            m.keys().any(|x| {
                let x = x.as_str().unwrap_or_default();
                x == k
                    || props
                        .get(k)
                        .and_then(|p| p.get("x-aliases"))
                        .and_then(J::as_array)
                        .is_some_and(|a| a.iter().any(|y| y.as_str() == Some(x)))
            })
        };
        required
            .iter()
            .filter_map(J::as_str)
            .find(|k| !given(k))
            .map(|k| DeError::MissingField(k.to_string()))
    }

    /// A value against a union: `null` of an `Option`, a tagged union, a
    /// union of one-key mappings, a set of strings, or any of several.
    fn union(&self, v: &Value, vs: &'a [J], path: &mut Vec<Seg>) -> Option<DeError> {
        let nullable = vs
            .iter()
            .any(|x| x.get("type").and_then(J::as_str) == Some("null"));
        if v.is_null() && nullable {
            return None;
        }
        let solid: Vec<&'a J> = vs
            .iter()
            .filter(|x| x.get("type").and_then(J::as_str) != Some("null"))
            .collect();
        let resolved: Vec<&'a J> = solid.iter().map(|x| resolve(self.defs, x).0).collect();
        if let Some((tag, consts)) = tag_of(&resolved) {
            let Value::Mapping(m) = v else {
                return Some(DeError::invalid_type(unexpected(v), &"a mapping"));
            };
            let Some(t) = m.get(tag.as_str()) else {
                return Some(DeError::MissingField(tag));
            };
            let Some(i) = consts.iter().position(|c| t.as_str() == Some(c)) else {
                path.push(Seg::Key(tag));
                return Some(match t.as_str() {
                    Some(s) => DeError::UnknownVariant {
                        variant: s.to_string(),
                        expected: consts,
                    },
                    None => DeError::invalid_type(unexpected(t), &"a string"),
                });
            };
            return self.check(v, resolved[i], path);
        }
        if one_key_union(&resolved) {
            let keys: Vec<String> = resolved
                .iter()
                .filter_map(|x| single_key(x).map(str::to_string))
                .collect();
            let one = match v {
                Value::Mapping(m) if m.len() == 1 => m.iter().next(),
                _ => None,
            };
            let Some((k, _)) = one else {
                return Some(DeError::invalid_value(
                    unexpected(v),
                    &"map with a single key",
                ));
            };
            let k = k.as_str().unwrap_or_default();
            let Some(i) = keys.iter().position(|c| c == k) else {
                return Some(DeError::UnknownVariant {
                    variant: k.to_string(),
                    expected: keys,
                });
            };
            return self.check(v, resolved[i], path);
        }
        let words: Option<Vec<&str>> = resolved
            .iter()
            .map(|x| x.get("const").and_then(J::as_str))
            .collect();
        if let Some(words) = words {
            return match v.as_str() {
                Some(s) if words.contains(&s) => None,
                Some(s) => Some(DeError::UnknownVariant {
                    variant: s.to_string(),
                    expected: words.iter().map(|w| w.to_string()).collect(),
                }),
                None => Some(DeError::invalid_type(unexpected(v), &"a string")),
            };
        }
        // Any of several: when none accepts it, the error that goes deepest
        // (a distribution's key rather than "not a number"), else the first.
        let mut best: Option<(Vec<Seg>, DeError)> = None;
        for x in solid {
            let mut p = path.clone();
            match self.check(v, x, &mut p) {
                None => return None,
                Some(e) => {
                    if best.as_ref().is_none_or(|(q, _)| p.len() > q.len()) {
                        best = Some((p, e));
                    }
                }
            }
        }
        let (p, e) = best?;
        *path = p;
        Some(e)
    }
}
