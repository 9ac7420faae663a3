//! Input validation, table-driven: every bad input gets an error naming the
//! field by its scene path (with the line and column where the parser gives
//! them), the value, and the valid range or the reason.
//!
//! Each case of the table ([`cases`]) is a scene and the fragments its
//! message must contain. The library error ([`scene::from_str`]) is tested
//! for every case here; the tests of hbond-cli run a few through the real
//! binary, which must exit with status 2.

mod cases;

use cases::cases;
use hbond_io::scene::{self, SceneError};

/// Every case of the table is refused by the library with its path, line
/// and message fragments.
#[test]
fn every_bad_input_is_refused_with_path_value_and_range() {
    let mut failures = Vec::new();
    for c in cases() {
        let e: SceneError = match scene::from_str(&c.yaml) {
            Ok(_) => {
                failures.push(format!("{}: accepted\n{}", c.what, c.yaml));
                continue;
            }
            Err(e) => e,
        };
        let text = e.to_string();
        let mut bad = Vec::new();
        if e.path != c.path {
            bad.push(format!("path `{}`, expected `{}`", e.path, c.path));
        }
        if c.line.is_some() && e.line != c.line {
            bad.push(format!("line {:?}, expected {:?}", e.line, c.line));
        }
        if c.line.is_some() && e.column.is_none() {
            bad.push("no column".into());
        }
        if !c.path.is_empty() && !text.contains(&format!("`{}`", c.path)) {
            bad.push("the message does not name the path".into());
        }
        for f in c.fragments {
            if !text.contains(f) {
                bad.push(format!("missing `{f}`"));
            }
        }
        if !bad.is_empty() {
            failures.push(format!("{}: {}\n  message: {text}", c.what, bad.join("; ")));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// The same stages given to the core directly (as the Python wheel does)
/// are refused by the driver before any step, with the same field paths.
#[test]
fn the_core_refuses_the_same_stages() {
    use hbond_core::driver::{self, Recorder};
    use hbond_core::params::*;
    use hbond_core::{HbondError, Model};
    let material = Material {
        bond: None,
        ..Material::default()
    };
    let fabric = Fabric {
        directions: 36,
        ..Fabric::default()
    };
    let bad = [
        (vec![], "stages", "at least one stage"),
        (
            vec![Stage::Isotropic {
                name: None,
                steps: 0,
                pressure: 1e5,
            }],
            "stages[0].steps",
            "at least 1 step",
        ),
        (
            vec![Stage::Isotropic {
                name: None,
                steps: 3,
                pressure: -1e5,
            }],
            "stages[0].pressure",
            "cannot be reached",
        ),
        (
            vec![Stage::General {
                name: None,
                steps: 3,
                e11: Some(Component::Strain(f64::NAN)),
                e22: None,
                e12: None,
            }],
            "stages[0].e11.strain",
            "finite",
        ),
    ];
    for (stages, field, reason) in bad {
        let mut model = Model::for_stages(
            material.clone(),
            fabric.clone(),
            Numerics::default(),
            &stages,
        )
        .unwrap();
        let mut rec = Recorder::default();
        match driver::run(&mut model, &stages, &mut rec).map_err(HbondError::from) {
            Err(HbondError::InvalidParameter {
                field: f,
                reason: r,
                ..
            }) => {
                assert_eq!(f, field);
                assert!(r.to_string().contains(reason), "{field}: {r}");
            }
            other => panic!("{field}: {other:?}"),
        }
        assert!(rec.history.is_empty(), "{field}: refused before any step");
    }
    let bad_fabric = Fabric {
        directions: 1,
        ..Fabric::default()
    };
    let e = Model::new(material, bad_fabric, Numerics::default()).unwrap_err();
    assert!(e.to_string().contains("`fabric.directions`: 1"), "{e}");
}

/// `sections_from_str` (the C interface's `yaml`): empty text is the
/// default scene's sections; a key is read as in a scene file, with the
/// same defaults around it; a key other than the three sections, a
/// non-mapping and a bad value are refused with the key, line and column.
#[test]
fn sections_are_read_like_a_scene() {
    let d = scene::default_scene();
    for text in ["", "{}", "# nothing\n"] {
        let s = scene::sections_from_str(text).expect("the defaults");
        assert_eq!(
            (&s.material, &s.fabric, &s.numerics),
            (&d.material, &d.fabric, &d.numerics),
            "{text:?}"
        );
    }
    let s = scene::sections_from_str("fabric: {directions: 30}\nnumerics: {threads: 1}\n")
        .expect("two sections");
    assert_eq!(s.fabric.directions, 30);
    assert_eq!(s.fabric.opening_angle_deg, d.fabric.opening_angle_deg);
    assert_eq!(s.numerics.threads, 1);
    assert_eq!(s.material, d.material);

    let e = scene::sections_from_str("fabric: {}\nmaterail: {radius: 1.0}\n").unwrap_err();
    assert_eq!((e.line, e.column), (Some(2), Some(1)), "{e}");
    assert!(
        e.to_string()
            .contains("unknown key `materail`; did you mean `material`?"),
        "{e}"
    );
    let e = scene::sections_from_str("stages: []").unwrap_err();
    assert!(e.to_string().contains("unknown key `stages`"), "{e}");
    let e = scene::sections_from_str("[1, 2]").unwrap_err();
    assert!(e.to_string().contains("expected a mapping"), "{e}");
    let e = scene::sections_from_str("fabric:\n  directions: 0\n").unwrap_err();
    assert_eq!(e.path, "fabric.directions");
    assert_eq!(e.line, Some(2), "{e}");
    let e = scene::sections_from_str("fabric: [directions: {").unwrap_err();
    assert!(e.line.is_some(), "{e}");
}
