//! YAML text or value to a validated scene: deserialization (with the
//! errors located in the text or in `--set`), `fabric.directions: auto`,
//! whole-number floats, overrides landing on the defaults, and the
//! `material`/`fabric`/`numerics` sections of a material point.

use super::locate::{self, located, render_path, segments, Seg};
use super::messages::{message, suggest, syntax};
use super::overrides::apply_override;
use super::typed::{self, DeError};
use super::{validate, AutoDirections, Scene, SceneError};
use hbond_core::params::{Fabric, Material, Numerics};
use std::path::Path;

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
pub(super) fn deserialize_scene(value: &serde_yaml::Value) -> Result<Scene, (Vec<Seg>, String)> {
    let mut value = value.clone();
    whole_numbers(&mut value);
    let auto = take_auto(&mut value)?;
    let value = &value;
    let scene = typed::from_value::<Scene>(value).map_err(|e| {
        let mut segs = segments(&e.path().to_string());
        let mut error = e.into_inner();
        // serde places an error inside a union tagged by a key (a stage, a
        // distribution) at the union; the schema check names the key.
        if let Some((deeper, e)) = crate::schema::check::first(value) {
            if deeper.len() > segs.len() && deeper[..segs.len()] == segs[..] {
                segs = deeper;
                // serde's own list of the valid keys is in their order.
                let same_key = matches!(
                    (&error, &e),
                    (DeError::UnknownField { field: a, .. }, DeError::UnknownField { field: b, .. })
                        if a == b
                );
                if !same_key {
                    error = e;
                }
            }
        }
        let message = message(&error, &render_path(&segs));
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

/// Deserialize and validate a YAML value; errors are located in `text`
/// (the value's source, if any) or in the overrides. A key left out takes
/// the core's default (the paper's calibrated material and fabric), at
/// every level: `bond: null` is the way to say "unbonded".
pub(super) fn resolve(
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
        message: syntax(&e),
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
        message: syntax(&e),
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::{builtin, default_scene, BUILTIN};
    use hbond_core::params::Stage;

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
