//! The scene schema has one source, the types: the README's scene
//! reference is its rendering (the text `hbond schema` prints, which the
//! tests of hbond-cli compare with the binary's output), every range the
//! reference states is what the validators accept, and every type it
//! states is what deserialization and `--set` accept.

use hbond_io::scene;
use hbond_io::schema::{self, Alt, Range, NOTES};

/// The README's `## Scene reference` section.
fn readme_reference() -> String {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../README.md");
    let readme = std::fs::read_to_string(path).unwrap();
    let head = "\n## Scene reference\n";
    let start = readme.find(head).expect("README has a scene reference") + head.len();
    let end = readme[start..]
        .find("\n## ")
        .map_or(readme.len(), |e| start + e);
    readme[start..end].trim().to_string()
}

/// The README's reference is the reference rendered from the schema, and
/// it lists every key of the types that has no keys under it.
#[test]
fn the_readme_reference_is_the_derived_schema() {
    let rendered = schema::render();
    assert_eq!(
        readme_reference(),
        rendered.trim(),
        "README's scene reference differs from the schema; \
         `HBOND_UPDATE_README=1 cargo test -p hbond-cli --test tests readme` rewrites it"
    );
    for n in schema::nodes() {
        if !n.parent {
            assert!(
                rendered.contains(&format!("| `{}` |", n.path)),
                "`{}` is a key of the types missing from the reference",
                n.path
            );
        }
    }
}

/// A scene in which the key at `path` (a derived path) exists, and the
/// concrete path of that key in it.
fn probe_scene(path: &str) -> (String, String) {
    let iso = "stages: [{type: isotropic, pressure: 1.0e5, steps: 1}]\n";
    let dist = |d: &str| {
        format!("material: {{bond: {{strength: {{shear: {{distribution: {d}}}}}}}}}\n{iso}")
    };
    let mode = "material.bond.strength.<mode>.";
    if let Some(k) = path.strip_prefix(mode) {
        let (d, key) = match k {
            "scale" | "modulus" => ("weibull, scale: 5.0e5, modulus: 4", k),
            "mean" | "cov" => ("lognormal, mean: 5.0e5, cov: 0.2", k),
            "std" => ("normal, mean: 5.0e5, std: 1.0e5", k),
            _ => ("uniform, min: 1.0e5, max: 5.0e5", k),
        };
        return (dist(d), format!("material.bond.strength.shear.{key}"));
    }
    if let Some(k) = path.strip_prefix("stages[].") {
        let stage = match k {
            "axial_strain" => {
                "{type: biaxial, lateral_stress: 1.0e5, axial_strain: 0.01, steps: 1}"
            }
            "control.e11.amplitude" | "cycles" | "steps_per_cycle" | "lateral" => {
                "{type: cyclic, control: {e11: {amplitude: 1.0e-3}}, cycles: 1, steps_per_cycle: 4}"
            }
            "control.s11.amplitude" => {
                "{type: cyclic, control: {s11: {amplitude: 1.0e4}}, cycles: 1, steps_per_cycle: 4}"
            }
            _ => "{type: isotropic, pressure: 1.0e5, steps: 1}",
        };
        return (
            format!("stages:\n  - {{type: isotropic, pressure: 1.0e5, steps: 1}}\n  - {stage}\n"),
            format!("stages[1].{k}"),
        );
    }
    if path == "fabric.error" {
        return (format!("fabric: {{directions: auto}}\n{iso}"), path.into());
    }
    (iso.to_string(), path.to_string())
}

/// Values at and beside the bounds of a range, with whether each is valid.
fn probes(r: Range, integer: bool) -> Vec<(f64, bool)> {
    let d = |a: f64, b: f64| {
        if integer {
            1.0
        } else {
            (b - a).abs().min(1.0) * 0.01
        }
    };
    match r {
        Range::Above(a) => vec![(a, false), (a + 1.0, true), (a - 1.0, false)],
        Range::AtLeast(a) => vec![(a, true), (a - d(a, a + 1.0), false), (a + 1.0, true)],
        Range::Open(a, b) => vec![(a, false), (b, false), ((a + b) / 2.0, true)],
        Range::Closed(a, b) => vec![
            (a, true),
            (b, true),
            (a - d(a, b), false),
            (b + d(a, b), false),
        ],
        Range::RightOpen(a, b) => vec![(a, true), (b, false), (a - d(a, b), false)],
        Range::MultipleOf { min, of } => vec![
            (min, true),
            (min + of, true),
            (min + of / 2.0, false),
            (min - of, false),
        ],
        // `max` of a uniform distribution whose `min` is 1e5.
        Range::AtLeastKey(_) => vec![(1.0e5, true), (0.9e5, false)],
    }
}

/// Every range of the reference is the validators': a value inside is
/// accepted, a value outside is refused with the key's path.
#[test]
fn every_range_of_the_reference_is_the_validators() {
    let mut failures = Vec::new();
    let mut checked = 0;
    for note in NOTES {
        let Some(range) = note.range else { continue };
        let node = schema::node(note.path).unwrap();
        let integer = node.alts.iter().any(|a| matches!(a, Alt::Integer { .. }));
        let (text, at) = probe_scene(note.path);
        for (x, valid) in probes(range, integer) {
            let value = if integer {
                format!("{}", x as i64)
            } else {
                format!("{x:e}")
            };
            let got = scene::from_str_with(&text, &[(at.clone(), value.clone())]);
            checked += 1;
            // Refused at the key, at a key above it (a strength whose
            // distribution has a negative mean), or at the key it is
            // bounded by (`min` above `max`).
            let named = |p: &str| {
                p == at
                    || at.starts_with(&format!("{p}."))
                    || matches!(range, Range::AtLeastKey(k) if p.ends_with(&format!(".{k}")))
            };
            match (&got, valid) {
                (Ok(_), true) => {}
                (Err(e), false) if named(&e.path) => {}
                (Ok(_), false) => failures.push(format!(
                    "{at} = {value}: accepted, refused by the reference"
                )),
                (Err(e), _) => failures.push(format!("{at} = {value}: {e}")),
            }
        }
    }
    assert!(checked > 100, "{checked} probes");
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// What a message says a value must be is what the schema says, and the
/// values it names are the values the parser accepts.
#[test]
fn messages_say_what_the_schema_says() {
    let base = "stages: [{type: isotropic, pressure: 1.0e5, steps: 1}]";
    for (path, bad) in [
        ("numerics.max_iterations", "many"),
        ("fabric.directions", "lots"),
        ("material.radius", "big"),
        ("material.rotation_constraint", "3"),
    ] {
        let e = scene::from_str_with(base, &[(path.into(), bad.into())]).unwrap_err();
        let want = schema::expected(path).unwrap();
        assert!(
            e.message.contains(&format!("expected {want} (from")),
            "{path}: {e}"
        );
    }
    // The values of every closed set are the ones serde accepts, in order.
    for n in schema::nodes() {
        let words: Vec<String> = n
            .alts
            .iter()
            .filter_map(|a| match a {
                Alt::Word(w) if w != "auto" || n.path != "fabric.directions" => {
                    Some(format!("`{w}`"))
                }
                _ => None,
            })
            .collect();
        if words.len() < 2 || n.path.contains('<') {
            continue;
        }
        let (text, at) = probe_scene(&n.path);
        let e = scene::from_str_with(&text, &[(at.clone(), "zzz".into())]).unwrap_err();
        assert_eq!(e.path, at, "{e}");
        assert!(
            e.message
                .contains(&format!("(valid: {})", words.join(", "))),
            "{}: {e}",
            n.path
        );
    }
}
