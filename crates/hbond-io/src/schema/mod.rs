//! The scene schema, derived from the types, and the scene reference built
//! from it: every key of a scene with its type, default, unit and meaning,
//! as printed by `hbond schema` and as the README's "Scene reference"
//! section (a test keeps the two identical).
//!
//! One source: the JSON Schema that schemars derives from
//! [`Scene`](crate::scene::Scene) and the core's parameter types. From it
//! come
//! - which keys exist, what each may hold and when it is required (`tree`,
//!   [`nodes`]);
//! - what a message says a value must be ([`expected`], for the errors of
//!   deserialization and of `--set`);
//! - the key of an error inside a stage or a distribution, which serde
//!   cannot place (`check`);
//! - the reference ([`render`]), whose defaults are read from the resolved
//!   default scene.
//!
//! What the types do not say, the range, unit and meaning of a key, is in
//! [`reference::NOTES`]; tests keep the notes and the types to the same
//! keys, and every range to what the core's validators accept.

pub(crate) mod check;
pub mod reference;
mod tree;

pub use reference::{Note, Range, NOTES};
pub use tree::{root, Alt, Node, Required};

use crate::scene::locate::{segments, Seg};
use std::sync::OnceLock;

/// Every key of a scene, derived from the types (parents before their
/// keys), with `fabric.directions: auto` and `fabric.error`.
pub fn nodes() -> &'static [Node] {
    static NODES: OnceLock<Vec<Node>> = OnceLock::new();
    NODES.get_or_init(tree::nodes)
}

/// Whether the derived path `generic` (`stages[].steps`,
/// `material.bond.strength.<mode>.scale`) names the scene path `segs`.
fn matches(generic: &str, segs: &[Seg]) -> bool {
    let mut want = Vec::new();
    for part in generic.split('.') {
        match part.strip_suffix("[]") {
            Some(k) => {
                want.push(Some(k));
                want.push(None);
            }
            None => want.push(Some(part)),
        }
    }
    want.len() == segs.len()
        && want.iter().zip(segs).all(|(w, s)| match (w, s) {
            (None, Seg::Index(_)) => true,
            (Some(p), Seg::Key(_)) if p.starts_with('<') => true,
            (Some(p), Seg::Key(k)) => p == k,
            _ => false,
        })
}

/// The key of the scene format at a scene path (`stages[2].steps` is the
/// key `stages[].steps`), or at a derived path itself.
pub fn node(path: &str) -> Option<&'static Node> {
    let segs = segments(path);
    let all = nodes();
    all.iter()
        .find(|n| n.path == path)
        .or_else(|| all.iter().find(|n| matches(&n.path, &segs)))
}

/// The note of a derived key.
pub fn note(path: &str) -> Option<&'static Note> {
    NOTES.iter().find(|n| n.path == path)
}

/// `a`, `a or b`, `a, b or c`.
fn list_or(items: &[String]) -> String {
    match items {
        [] => String::new(),
        [one] => one.clone(),
        [init @ .., last] => format!("{} or {last}", init.join(", ")),
    }
}

/// One alternative, in the reference's terms (`float`) or a message's (`a
/// number`).
fn alt_text(a: &Alt, message: bool) -> String {
    match (a, message) {
        (Alt::Float, false) => "float".into(),
        (Alt::Float, true) => "a number".into(),
        (Alt::Integer { .. }, false) => "integer".into(),
        (Alt::Integer { .. }, true) => "a whole number".into(),
        (Alt::Bool, false) => "bool".into(),
        (Alt::Bool, true) => "`true` or `false`".into(),
        (Alt::String, false) => "string".into(),
        (Alt::String, true) => "a string".into(),
        (Alt::Path, false) => "path".into(),
        (Alt::Path, true) => "a path".into(),
        (Alt::Mapping, false) => "mapping".into(),
        (Alt::Mapping, true) => "a mapping".into(),
        (Alt::List, false) => "list".into(),
        (Alt::List, true) => "a list".into(),
        (Alt::ListOf(x), false) => format!("list of {}s", alt_text(x, false)),
        (Alt::ListOf(x), true) if **x == Alt::Float => "a list of numbers".into(),
        (Alt::ListOf(_), true) => "a list".into(),
        (Alt::Null, _) => "null".into(),
        (Alt::Word(w), _) => w.clone(),
        (Alt::Single(k), _) => format!("{{{k}: x}}"),
        (Alt::Named(n), _) => format!("a {n}"),
    }
}

/// What a key may hold, with its range: `float in (0, 90)`, `integer >= 2
/// or auto` (the reference), `a whole number ≥ 2 or auto` (a message).
pub fn type_text(node: &Node, range: Option<Range>, message: bool) -> String {
    let ge = if message { "≥" } else { ">=" };
    let mut ranged = false;
    let items: Vec<String> = node
        .alts
        .iter()
        .map(|a| {
            let t = alt_text(a, message);
            match (a, range) {
                (Alt::Float | Alt::Integer { .. }, Some(r)) if !ranged => {
                    ranged = true;
                    format!("{t} {}", r.render(ge))
                }
                (Alt::Integer { unsigned: true }, None) if message => format!("{t} {ge} 0"),
                (Alt::Integer { unsigned: true }, None) => format!("unsigned {t}"),
                _ => t,
            }
        })
        .collect();
    list_or(&items)
}

/// What the value at a scene path must be, in a message's terms (`a whole
/// number in [1, 1000]`), from the schema.
pub fn expected(path: &str) -> Option<String> {
    let n = node(path)?;
    Some(type_text(n, note(&n.path).and_then(|x| x.range), true))
}

/// When a key is required, as the reference writes it: `required`,
/// `required (isotropic)`, `required (not cyclic)`.
fn required_text(r: &Required) -> Option<String> {
    match r {
        Required::No => None,
        Required::Yes => Some("required".into()),
        Required::In { of, all } if of.len() + 1 == all.len() => {
            let not = all.iter().find(|a| !of.contains(a))?;
            Some(format!("required (not {not})"))
        }
        Required::In { of, .. } => Some(format!("required ({})", of.join(", "))),
    }
}

/// The resolved scene of a file that gives nothing but a stage: every default.
fn defaults() -> serde_yaml::Value {
    crate::scene::from_str("stages: [{type: isotropic, pressure: 1.0e5, steps: 1}]")
        .map(|s| s.to_plain_value())
        .unwrap_or(serde_yaml::Value::Null)
}

/// The default value at a dotted path, when it is a scalar or an empty list.
fn default_value(defaults: &serde_yaml::Value, path: &str) -> Option<String> {
    use serde_yaml::Value;
    let mut v = defaults;
    for part in path.split('.') {
        v = v.get(part)?;
    }
    Some(match v {
        Value::Bool(b) => b.to_string(),
        Value::String(s) => s.clone(),
        Value::Number(n) if n.is_f64() => {
            let x = n.as_f64()?;
            if x != 0.0 && !(1e-3..1e4).contains(&x.abs()) {
                format!("{x:e}")
            } else {
                format!("{x:?}")
            }
        }
        Value::Number(n) => n.to_string(),
        Value::Sequence(s) if s.is_empty() => "[]".into(),
        _ => return None,
    })
}

/// A default as Markdown: the value as code, a remark after it as text; a
/// required key says when it is required.
fn default_cell(key: &Note, node: &Node, defaults: &serde_yaml::Value) -> String {
    if let Some(v) = default_value(defaults, key.path) {
        return if key.default.is_empty() {
            format!("`{v}`")
        } else {
            format!("`{v}` {}", key.default)
        };
    }
    let d = key.default;
    if d.is_empty() {
        return required_text(&node.required).unwrap_or_default();
    }
    if d.starts_with('(') || d.starts_with("required") {
        return d.to_string();
    }
    for sep in [" (", " when "] {
        if let Some(i) = d.find(sep) {
            return format!("`{}`{}", &d[..i], &d[i..]);
        }
    }
    format!("`{d}`")
}

/// The scene reference as Markdown, the text of `hbond schema`.
pub fn render() -> String {
    let defaults = defaults();
    let mut s = String::new();
    s.push_str(
        "Every key of a scene file (YAML, SI units, compression positive). A key\n\
         that is not listed is an error; a key left out takes its default. Any\n\
         scalar can be overridden from the command line with\n\
         `--set path=value`, such as `--set material.bond.strength.shear=8e5` or\n\
         `--set stages[1].steps=200`. `hbond validate SCENE` prints a scene\n\
         with every default filled in.\n\n",
    );
    s.push_str("| key | type | default | unit | meaning |\n");
    s.push_str("| --- | --- | --- | --- | --- |\n");
    for key in NOTES {
        let Some(node) = nodes().iter().find(|n| n.path == key.path) else {
            continue;
        };
        s.push_str(&format!(
            "| `{}` | {} | {} | {} | {} |\n",
            key.path,
            type_text(node, key.range, false),
            default_cell(key, node, &defaults),
            key.unit,
            key.meaning
        ));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_yaml::Value;

    fn leaves(prefix: &str, v: &Value, out: &mut Vec<(String, Value)>) {
        match v {
            Value::Mapping(m) if !m.is_empty() => {
                for (k, x) in m {
                    let k = k.as_str().unwrap();
                    let p = if prefix.is_empty() {
                        k.to_string()
                    } else {
                        format!("{prefix}.{k}")
                    };
                    leaves(&p, x, out);
                }
            }
            _ => out.push((prefix.to_string(), v.clone())),
        }
    }

    /// The note of the key at a scene path.
    fn key(path: &str) -> &'static Note {
        node(path)
            .and_then(|n| note(&n.path))
            .unwrap_or_else(|| panic!("`{path}` is not in the scene reference"))
    }

    /// The values a key with a closed set of values may take, from the types.
    fn words(path: &str) -> Vec<String> {
        node(path)
            .unwrap()
            .alts
            .iter()
            .filter_map(|a| match a {
                Alt::Word(w) => Some(format!("`{w}`")),
                _ => None,
            })
            .collect()
    }

    /// Every key of a resolved scene is documented, and its default is
    /// read from the code, not written by hand.
    #[test]
    fn every_resolved_key_is_documented_with_its_default() {
        let v = defaults();
        let mut out = Vec::new();
        leaves("", &v, &mut out);
        assert!(out.len() > 20);
        for (path, _) in out {
            if path == "stages" {
                continue;
            }
            let k = key(&path);
            assert!(
                default_value(&v, &path).is_some(),
                "`{path}` has no printable default"
            );
            assert!(
                k.default.is_empty() || k.default.starts_with('('),
                "`{path}`: write only a remark in parentheses, the value comes from the code"
            );
        }
        let text = render();
        assert!(
            text.contains("| `fabric.directions` | integer >= 2 or auto | `360` |"),
            "{text}"
        );
        assert!(text.contains(
            "| `material.bond.strength.shear` | float >= 0, null or a distribution | `6e5` |"
        ));
    }

    /// Every stage key of every stage type is documented.
    #[test]
    fn every_stage_key_is_documented() {
        let text = "stages:\n\
            - {name: a, type: isotropic, pressure: 1.0e5, steps: 1}\n\
            - {name: b, type: biaxial, lateral_stress: 1.0e5, axial_strain: 0.01, steps: 1}\n\
            - {name: c, type: proportional, lambda: -1, axial_strain: 0.01, steps: 1}\n\
            - {name: d, type: general, steps: 1, e11: {strain: 0.01}, e22: {stress: 1.0e5}, e12: {strain: 0}}\n\
            - {name: e, type: cyclic, control: {e11: {amplitude: 1.0e-3}}, lateral: isochoric, cycles: 2, steps_per_cycle: 8}\n\
            - {name: f, type: constant_p, axial_strain: 0.01, steps: 1}\n";
        let s = crate::scene::from_str(text).unwrap();
        let v = serde_yaml::to_value(&s.stages).unwrap();
        for stage in v.as_sequence().unwrap() {
            for (k, _) in stage.as_mapping().unwrap() {
                key(&format!("stages[].{}", k.as_str().unwrap()));
            }
        }
        key("stages[].type");
        key("stages[].control.e11.amplitude");
        key("stages[].control.s11.amplitude");
    }

    /// The stage types listed are the types the parser accepts, and the
    /// lateral conditions of a cyclic stage too.
    #[test]
    fn documented_stage_types_are_the_accepted_ones() {
        for (path, text) in [
            ("stages[].type", "stages: [{type: zzz, steps: 1}]"),
            (
                "stages[].lateral",
                "stages: [{type: cyclic, control: {e11: {amplitude: 1e-3}}, lateral: zzz, cycles: 1, steps_per_cycle: 4}]",
            ),
        ] {
            let documented = words(path);
            let e = crate::scene::from_str(text).unwrap_err();
            let valid = e.message.split("(valid: ").nth(1).unwrap_or_default();
            let valid = valid.split(')').next().unwrap_or_default();
            let accepted: Vec<String> = valid.split(", ").map(str::to_string).collect();
            assert_eq!(documented, accepted, "`{path}`: {e}");
        }
    }

    /// The values listed for a key with a closed set of values are exactly
    /// the values the parser accepts.
    #[test]
    fn documented_choices_are_the_accepted_values() {
        let base = "stages: [{type: isotropic, pressure: 1.0e5, steps: 1}]";
        for path in [
            "fabric.cell_volume",
            "numerics.scheme",
            "numerics.kinematics",
            "numerics.symmetry",
            "material.bond.correlation",
            "material.bond.envelope",
        ] {
            let documented = words(path);
            let e = crate::scene::from_str_with(base, &[(path.into(), "zzz".into())]).unwrap_err();
            let valid = e.message.split("(valid: ").nth(1).unwrap_or_default();
            let valid = valid.split(')').next().unwrap_or_default();
            let accepted: Vec<String> = valid.split(", ").map(str::to_string).collect();
            assert_eq!(documented, accepted, "`{path}`: {e}");
        }
    }

    /// The default of `fabric.error` in the reference is the code's.
    #[test]
    fn the_default_target_of_auto_is_documented() {
        let d = crate::directions::DEFAULT_ERROR;
        assert!(render().contains(&format!("| `fabric.error` | float in (0, 1) | `{d}` (with")));
        let s = crate::scene::from_str(
            "fabric: {directions: auto}\nstages: [{type: isotropic, pressure: 1e5, steps: 1}]",
        )
        .unwrap();
        assert_eq!(s.directions_auto.unwrap().target(), d);
        // The rule as the reference states it is the code's.
        use crate::directions::{MARGIN, MULTIPLE, PILOT_DIRECTIONS};
        let rule = format!(
            "`N = {PILOT_DIRECTIONS} ({MARGIN} e / error)^r`, `r = 1` (`r = 2` with drawn bonds), \
             rounded up to a multiple of {MULTIPLE}, at least {PILOT_DIRECTIONS}"
        );
        assert!(render().contains(&rule), "{rule}");
    }

    /// The notes and the types name the same keys: every note is a key of
    /// the types, and every key without keys under it has a note.
    #[test]
    fn the_notes_and_the_types_name_the_same_keys() {
        for n in NOTES {
            assert!(
                nodes().iter().any(|k| k.path == n.path),
                "`{}` is noted but is no key of the types",
                n.path
            );
        }
        for k in nodes() {
            assert!(
                k.parent || note(&k.path).is_some(),
                "`{}` is a key of the types without a note",
                k.path
            );
        }
    }

    /// What the types say of a few keys.
    #[test]
    fn keys_are_derived_from_the_types() {
        let ty = |p: &str| type_text(node(p).unwrap(), note(p).and_then(|n| n.range), false);
        assert_eq!(ty("material.bond"), "mapping or null");
        assert_eq!(
            ty("material.bond.strength.shear"),
            "float >= 0, null or a distribution"
        );
        assert_eq!(ty("fabric.directions"), "integer >= 2 or auto");
        assert_eq!(ty("stages[].e12"), "{strain: x} or {stress: x}");
        assert_eq!(ty("output.track_orientations_deg"), "list of floats");
        assert_eq!(ty("material.bond.seed"), "unsigned integer");
        assert_eq!(node("stages[3].steps").unwrap().path, "stages[].steps");
        assert_eq!(
            node("material.bond.strength.traction.cov").unwrap().path,
            "material.bond.strength.<mode>.cov"
        );
        assert_eq!(
            required_text(&node("stages[0].axial_strain").unwrap().required).unwrap(),
            "required (biaxial, proportional, constant_p)"
        );
        assert_eq!(node("stages[].e22").unwrap().aliases, ["s22"]);
        assert_eq!(
            expected("numerics.max_iterations").unwrap(),
            "a whole number in [1, 1000]"
        );
        assert_eq!(
            expected("fabric.directions").unwrap(),
            "a whole number ≥ 2 or auto"
        );
    }

    #[test]
    fn documented_paths_are_unique() {
        for (i, a) in NOTES.iter().enumerate() {
            assert!(
                NOTES[i + 1..].iter().all(|b| b.path != a.path),
                "{} twice",
                a.path
            );
        }
    }
}
