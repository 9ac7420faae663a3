//! Deserialization errors in the scene's terms, built from their kinds
//! ([`DeError`]): what a value must be (from the schema), `needs a value`
//! instead of `unit value`, a hint for a number written with a unit or as
//! `inf`, and a suggestion for a misspelt key or value.

use super::typed::{DeError, Found};
use crate::schema::{self, Alt};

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

/// `unknown key `x`; did you mean `y`? (valid: `a`, `b`)`.
fn unknown(what: &str, name: &str, valid: &[String]) -> String {
    let mut out = format!("unknown {what} `{name}`");
    if let Some(s) = suggest(name, valid.iter().map(String::as_str)) {
        out.push_str(&format!("; did you mean `{s}`?"));
    }
    if !valid.is_empty() {
        let list: Vec<String> = valid.iter().map(|e| format!("`{e}`")).collect();
        out.push_str(&format!(" (valid: {})", list.join(", ")));
    }
    out
}

/// What serde expected, in the scene's terms, when the schema has no key
/// at the path: Rust's type names replaced.
fn plain_expected(expected: &str) -> String {
    match expected {
        "usize" | "u64" | "u32" => "a whole number ≥ 0".into(),
        "f64" | "f32" => "a number".into(),
        other => other.to_string(),
    }
}

/// A string given for a number: a unit, `inf` or a number too large.
fn number_as_string(value: &str) -> Option<String> {
    let has_unit = value.chars().any(|c| c.is_ascii_alphabetic())
        && value
            .chars()
            .next()
            .is_some_and(|c| c.is_ascii_digit() || c == '-');
    let lower = value.to_ascii_lowercase();
    let bare = lower.trim_start_matches(['+', '-']);
    if matches!(bare, "inf" | "infinity" | "nan") {
        return Some(format!(
            "`{value}` is not a YAML number: write `.inf` (or `-.inf`, `.nan`) for an infinite value{}",
            if bare == "nan" { "" } else { ", or null for an unlimited strength" }
        ));
    }
    if value.parse::<f64>().is_ok_and(f64::is_infinite) {
        return Some(format!(
            "`{value}` overflows: the largest number is about 1.8e308; write `.inf` (or null) for an unlimited strength"
        ));
    }
    has_unit.then(|| format!(
        "`{value}` is not a number: values are plain numbers in SI units (Pa for stresses, N for forces, m, N/m), without a unit; write 1.0e5 for 100 kPa"
    ))
}

/// The message of a deserialization error at the scene path `path`.
pub(super) fn message(e: &DeError, path: &str) -> String {
    let node = schema::node(path);
    let alts = node.map(|n| n.alts.as_slice()).unwrap_or_default();
    let expected = schema::expected(path);
    match e {
        DeError::UnknownField { field, expected } => unknown("key", field, expected),
        DeError::UnknownVariant { variant, expected } => unknown("value", variant, expected),
        DeError::MissingField(k) => format!("missing required key `{k}`"),
        DeError::DuplicateField(k) => format!("duplicate key `{k}`"),
        DeError::Custom(m) => m.clone(),
        DeError::Length { len, expected } => format!("invalid length {len}, expected {expected}"),
        DeError::Unexpected {
            found: Found::Null, ..
        } => match expected {
            Some(e) => format!("needs a value ({e})"),
            None => "needs a value".into(),
        },
        DeError::Unexpected { .. } if alts.iter().any(|a| matches!(a, Alt::Single(_))) => {
            let keys: Vec<String> = alts
                .iter()
                .filter_map(|a| match a {
                    Alt::Single(k) => Some(format!("`{{{k}: …}}`")),
                    _ => None,
                })
                .collect();
            format!("expected exactly one of {}", keys.join(" or "))
        }
        DeError::Unexpected { .. }
            if !alts.is_empty()
                && alts
                    .iter()
                    .all(|a| matches!(a, Alt::Mapping | Alt::Named(_) | Alt::Null)) =>
        {
            "must be a mapping of keys to values".into()
        }
        DeError::Unexpected {
            what,
            found,
            shown,
            expected: theirs,
        } => {
            let number = alts
                .iter()
                .any(|a| matches!(a, Alt::Float | Alt::Integer { .. }));
            if let (Found::Str(value), true) = (found, number) {
                if let Some(m) = number_as_string(value) {
                    return m;
                }
            }
            let e = expected.unwrap_or_else(|| plain_expected(theirs));
            format!("{what}: {shown}, expected {e}")
        }
    }
}

/// The message of a YAML syntax error: serde_yaml's, without the location
/// of the error (rendered from [`serde_yaml::Error::location`], which the
/// scene error shows as its line and column); the location of a context
/// (`while parsing a flow sequence at line 1 column 9`) stays.
pub(super) fn syntax(e: &serde_yaml::Error) -> String {
    let text = e.to_string();
    match e.location() {
        Some(l) => text.replacen(
            &format!(" at line {} column {}", l.line(), l.column()),
            "",
            1,
        ),
        None => text,
    }
}

#[cfg(test)]
mod tests {
    use crate::scene::from_str;

    /// A syntax error names its line and column once, with its context.
    #[test]
    fn a_syntax_error_is_located_once() {
        let e = from_str("fabric: [1\nstages: []\n").unwrap_err();
        assert_eq!((e.line, e.column), (Some(2), Some(7)));
        assert!(!e.message.contains("line 2 column 7"), "{e}");
        assert!(
            e.message.contains("did not find expected ',' or ']'"),
            "{e}"
        );
    }
}
