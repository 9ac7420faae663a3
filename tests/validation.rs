//! Input validation of issue 7, table-driven: every bad input gets an error
//! naming the field by its scene path (with the line and column where the
//! parser gives them), the value, and the valid range or the reason.
//!
//! Each case is a scene and the fragments its message must contain. The
//! library error ([`scene::from_str`]) is tested for every case, and a few
//! go through the real binary, which must exit with status 2.

use hbond_io::output::OutputError;
use hbond_io::run::{run_scene, RunError, RunOptions};
use hbond_io::scene::{self, SceneError};
use std::path::PathBuf;
use std::process::Command;

/// A valid stage list, appended to scenes that test something else.
const STAGES: &str = "stages:\n  - {type: isotropic, pressure: 1.0e5, steps: 2}\n";

/// A bonded material whose bond block a case can edit.
const BOND: &str = "  bond:\n    stiffness: {normal: 2.0e8, tangential: 1.0e8}\n";

struct Case {
    /// What the case tests, from the list.
    what: &'static str,
    /// The scene.
    yaml: String,
    /// The error's path.
    path: &'static str,
    /// The line of the offending key, when the parser gives it.
    line: Option<usize>,
    /// Fragments of the rendered message (the value, the range, the reason).
    fragments: &'static [&'static str],
}

fn case(
    what: &'static str,
    yaml: impl Into<String>,
    path: &'static str,
    line: Option<usize>,
    fragments: &'static [&'static str],
) -> Case {
    Case {
        what,
        yaml: yaml.into(),
        path,
        line,
        fragments,
    }
}

fn with_stages(head: &str) -> String {
    format!("{head}{STAGES}")
}

fn cases() -> Vec<Case> {
    vec![
        // An unknown key, with a suggestion.
        case(
            "unknown key",
            with_stages("fabric:\n  opening_angle: 40\n"),
            "fabric.opening_angle",
            Some(2),
            &["unknown key `opening_angle`", "did you mean `opening_angle_deg`?"],
        ),
        case(
            "unknown key in a stage",
            "stages:\n  - {type: isotropic, pressure: 1.0e5, step: 2}\n",
            "stages[0].step",
            Some(2),
            &["unknown key `step`", "did you mean `steps`?", "(valid: `name`, `steps`, `pressure`)"],
        ),
        case(
            "unknown stage type",
            "stages:\n  - {type: isotropik, pressure: 1.0e5, steps: 2}\n",
            "stages[0].type",
            Some(2),
            &["unknown value `isotropik`", "did you mean `isotropic`?"],
        ),
        // A wrong type.
        case(
            "wrong type, integer",
            with_stages("fabric:\n  directions: many\n"),
            "fabric.directions",
            Some(2),
            &["invalid type: string \"many\"", "expected a whole number ≥ 0"],
        ),
        case(
            "wrong type, number",
            with_stages("material:\n  radius: large\n"),
            "material.radius",
            Some(2),
            &["invalid type: string \"large\"", "expected a number"],
        ),
        case(
            "negative integer",
            "stages:\n  - {type: isotropic, pressure: 1.0e5, steps: -3}\n",
            "stages[0].steps",
            Some(2),
            &["`-3`", "expected a whole number ≥ 0"],
        ),
        // A missing required key.
        case(
            "missing stages",
            "fabric: {directions: 36}\n",
            "",
            None,
            &["missing required key `stages`"],
        ),
        case(
            "missing stage key",
            "stages:\n  - {type: isotropic, steps: 2}\n",
            "stages[0]",
            Some(2),
            &["missing required key `pressure`"],
        ),
        case(
            "missing stiffness component",
            with_stages("material:\n  particle_stiffness: {normal: 2.0e8}\n"),
            "material.particle_stiffness",
            Some(2),
            &["missing required key `tangential`"],
        ),
        // A stiffness ≤ 0.
        case(
            "zero particle stiffness",
            with_stages("material:\n  particle_stiffness: {normal: 0, tangential: 1.0e8}\n"),
            "material.particle_stiffness.normal",
            Some(2),
            &["0 is invalid", "must be > 0"],
        ),
        case(
            "negative bond stiffness",
            with_stages(
                "material:\n  bond:\n    stiffness: {normal: 2.0e8, tangential: -1.0e8}\n    strength: {}\n",
            ),
            "material.bond.stiffness.tangential",
            Some(3),
            &["-100000000 is invalid", "must be > 0"],
        ),
        // A strength < 0.
        case(
            "negative strength",
            with_stages(&format!("material:\n{BOND}    strength: {{traction: -5.0e5}}\n")),
            "material.bond.strength.traction",
            Some(4),
            &["-500000 is invalid", "must be ≥ 0", ".inf or omitted"],
        ),
        // A friction angle outside (0°, 90°).
        case(
            "friction angle 90°",
            with_stages("material:\n  friction_angle_deg: 90\n"),
            "material.friction_angle_deg",
            Some(2),
            &["90 is invalid", "(0°, 90°)"],
        ),
        case(
            "friction angle 0°",
            with_stages("material:\n  friction_angle_deg: 0\n"),
            "material.friction_angle_deg",
            Some(2),
            &["0 is invalid", "(0°, 90°)"],
        ),
        // An opening angle outside the admissible range: which end, and why.
        case(
            "opening angle at the lower end",
            with_stages("fabric:\n  opening_angle_deg: 30\n"),
            "fabric.opening_angle_deg",
            Some(2),
            &["30 is invalid", "(30°, 90°)", "at or below 30° grains 2 and 6 overlap"],
        ),
        case(
            "opening angle at the upper end",
            with_stages("fabric:\n  opening_angle_deg: 95\n"),
            "fabric.opening_angle_deg",
            Some(2),
            &["95 is invalid", "(30°, 90°)", "at or above 90° grains 1 and 4 overlap"],
        ),
        // Fewer than 2 directions.
        case(
            "one direction",
            with_stages("fabric:\n  directions: 1\n"),
            "fabric.directions",
            Some(2),
            &["1 is invalid", "at least 2 orientations"],
        ),
        // An anisotropy amplitude ≥ 1.
        case(
            "anisotropy amplitude 1",
            with_stages("fabric:\n  anisotropy: {amplitude: 1.0}\n"),
            "fabric.anisotropy.amplitude",
            Some(2),
            &["1 is invalid", "[0, 1)", "must stay positive"],
        ),
        case(
            "negative anisotropy amplitude",
            with_stages("fabric:\n  anisotropy: {amplitude: -0.2}\n"),
            "fabric.anisotropy.amplitude",
            Some(2),
            &["-0.2 is invalid", "[0, 1)"],
        ),
        // `steps` of 0.
        case(
            "zero steps",
            "stages:\n  - {type: isotropic, pressure: 1.0e5, steps: 2}\n  - type: biaxial\n    \
             lateral_stress: 1.0e5\n    axial_strain: 0.1\n    steps: 0\n",
            "stages[1].steps",
            Some(6),
            &["0 is invalid", "at least 1 step"],
        ),
        // NaN or infinity anywhere.
        case(
            "NaN radius",
            with_stages("material:\n  radius: .nan\n"),
            "material.radius",
            Some(2),
            &["NaN is invalid", "finite"],
        ),
        case(
            "infinite stiffness",
            with_stages("material:\n  particle_stiffness: {normal: .inf, tangential: 1.0e8}\n"),
            "material.particle_stiffness.normal",
            Some(2),
            &["inf is invalid", "finite"],
        ),
        case(
            "NaN strength",
            with_stages(&format!("material:\n{BOND}    strength: {{shear: .nan}}\n")),
            "material.bond.strength.shear",
            Some(4),
            &["NaN is invalid", "≥ 0 (or .inf)"],
        ),
        case(
            "minus infinite strength",
            with_stages(&format!("material:\n{BOND}    strength: {{compression: -.inf}}\n")),
            "material.bond.strength.compression",
            Some(4),
            &["-inf is invalid", "≥ 0 (or .inf)"],
        ),
        case(
            "NaN friction angle",
            with_stages("material:\n  friction_angle_deg: .nan\n"),
            "material.friction_angle_deg",
            Some(2),
            &["NaN is invalid", "finite"],
        ),
        case(
            "NaN opening angle",
            with_stages("fabric:\n  opening_angle_deg: .nan\n"),
            "fabric.opening_angle_deg",
            Some(2),
            &["NaN is invalid", "finite"],
        ),
        case(
            "infinite anisotropy direction",
            with_stages("fabric:\n  anisotropy: {amplitude: 0.5, direction_deg: .inf}\n"),
            "fabric.anisotropy.direction_deg",
            Some(2),
            &["inf is invalid", "finite"],
        ),
        case(
            "NaN tolerance",
            with_stages("numerics:\n  stress_tolerance: .nan\n"),
            "numerics.stress_tolerance",
            Some(2),
            &["NaN is invalid", "finite"],
        ),
        case(
            "infinite pressure",
            "stages:\n  - {type: isotropic, pressure: .inf, steps: 2}\n",
            "stages[0].pressure",
            Some(2),
            &["inf is invalid", "finite"],
        ),
        case(
            "NaN lambda",
            "stages:\n  - {type: proportional, lambda: .nan, axial_strain: 0.01, steps: 2}\n",
            "stages[0].lambda",
            Some(2),
            &["NaN is invalid", "finite"],
        ),
        case(
            "infinite strain component",
            "stages:\n  - {type: general, steps: 2, e11: {strain: .inf}}\n",
            "stages[0].e11.strain",
            Some(2),
            &["inf is invalid", "finite"],
        ),
        case(
            "NaN stress component",
            "stages:\n  - {type: general, steps: 2, e11: {strain: 0.01}, s22: {stress: .nan}}\n",
            "stages[0].s22.stress",
            Some(2),
            &["NaN is invalid", "finite"],
        ),
        case(
            "infinite tracked orientation",
            with_stages("output:\n  track_orientations_deg: [45, .inf]\n"),
            "output.track_orientations_deg[1]",
            Some(2),
            &["inf is invalid", "finite angle"],
        ),
        // A strain beyond the small-strain range of one stage.
        case(
            "stage strain too large",
            "stages:\n  - {type: biaxial, lateral_stress: 1.0e5, axial_strain: 0.7, steps: 10}\n",
            "stages[0].axial_strain",
            Some(2),
            &["0.7 is invalid", "(−0.5, 0.5)"],
        ),
        // A general stage that controls no component...
        case(
            "general stage without components",
            "stages:\n  - {type: general, steps: 2}\n",
            "stages[0]",
            Some(2),
            &["must control at least one of e11/s11, e22/s22, e12/s12"],
        ),
        // ... or controls a stress that cannot be reached.
        case(
            "general stage pulling an unbonded specimen apart",
            "material: {bond: null}\n\
             stages:\n  - {type: general, steps: 2, s11: {stress: -1.0e5}, s22: {stress: -1.0e5}}\n",
            "stages[0]",
            Some(3),
            &["s11 + s22 = -200000", "controls a stress that cannot be reached", "σ11 + σ22 ≥ 0"],
        ),
        case(
            "isotropic tension without tensile strength",
            format!(
                "material:\n{BOND}    strength: {{traction: 0}}\n\
                 stages:\n  - {{type: isotropic, pressure: -1.0e4, steps: 2}}\n"
            ),
            "stages[0].pressure",
            Some(6),
            &["-10000 is invalid", "controls a stress that cannot be reached"],
        ),
        // An empty stage list.
        case(
            "empty stage list",
            "stages: []\n",
            "stages",
            Some(1),
            &["at least one stage is needed"],
        ),
    ]
}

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
        match driver::run(&mut model, &stages, &mut rec) {
            Err(HbondError::InvalidParameter {
                field: f,
                reason: r,
                ..
            }) => {
                assert_eq!(f, field);
                assert!(r.contains(reason), "{field}: {r}");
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

/// A fresh, empty directory under the system temp dir.
fn temp_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("hbond-validation-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A long scene: if the output directory were checked after the run, the
/// refusal would come only after all of its steps.
const LONG: &str = "name: long\n\
    fabric: {directions: 720}\n\
    stages:\n  - {type: isotropic, pressure: 1.0e5, steps: 100}\n\
    \x20 - {type: biaxial, lateral_stress: 1.0e5, axial_strain: 0.1, steps: 100000}\n";

/// An output directory that cannot be written (here: below a regular file,
/// which fails also for root) is refused before the run starts: nothing is
/// computed and the error names the directory.
#[test]
fn unwritable_output_directory_is_refused_before_the_run() {
    let tmp = temp_dir("unwritable");
    let file = tmp.join("a-file");
    std::fs::write(&file, "not a directory").unwrap();
    let dir = file.join("out");
    let sc = scene::from_str(LONG).unwrap();
    let t = std::time::Instant::now();
    let (result, outcome) = run_scene(
        &sc,
        RunOptions {
            dir: Some(dir.clone()),
            ..RunOptions::default()
        },
    );
    assert!(result.is_none(), "nothing was computed");
    match outcome {
        Err(RunError::Output(e @ OutputError::Io { .. })) => {
            let msg = e.to_string();
            assert!(msg.contains(&dir.display().to_string()), "{msg}");
        }
        other => panic!("{other:?}"),
    }
    assert!(t.elapsed().as_secs_f64() < 5.0, "refused before the run");

    // Through the binary: exit status 2 and the message on stderr.
    let scene_file = tmp.join("long.yaml");
    std::fs::write(&scene_file, LONG).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_hbond"))
        .arg("run")
        .arg(&scene_file)
        .arg("-o")
        .arg(&dir)
        .arg("--quiet")
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("cannot write") && err.contains(&dir.display().to_string()),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&tmp);
}

fn hbond(args: &[&str], cwd: &std::path::Path) -> (Option<i32>, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_hbond"))
        .args(args)
        .current_dir(cwd)
        .output()
        .unwrap();
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// Bad scenes through the real binary: `validate` and `run` exit with
/// status 2 and print the located message; `run` writes nothing.
#[test]
fn the_binary_exits_2_with_the_message() {
    let tmp = temp_dir("binary");
    let table = cases();
    for what in [
        "unknown key",
        "NaN radius",
        "opening angle at the lower end",
    ] {
        let c = table.iter().find(|c| c.what == what).unwrap();
        let f = tmp.join("bad.yaml");
        std::fs::write(&f, &c.yaml).unwrap();
        for cmd in ["validate", "run"] {
            let args: &[&str] = if cmd == "run" {
                &["run", "bad.yaml", "--quiet"]
            } else {
                &["validate", "bad.yaml"]
            };
            let (code, err) = hbond(args, &tmp);
            assert_eq!(code, Some(2), "{what}, {cmd}: {err}");
            assert!(
                err.starts_with("hbond: error: bad.yaml: "),
                "{what}, {cmd}: {err}"
            );
            assert!(
                err.contains(&format!("`{}` (line {}", c.path, c.line.unwrap())),
                "{err}"
            );
            for frag in c.fragments {
                assert!(
                    err.contains(frag),
                    "{what}, {cmd}: missing `{frag}` in {err}"
                );
            }
        }
        assert!(!tmp.join("hbond-out").exists(), "{what}: nothing written");
    }
    // A `--set` override is named as the source of the bad value.
    std::fs::write(
        tmp.join("good.yaml"),
        with_stages("fabric: {directions: 36}\n"),
    )
    .unwrap();
    let (code, err) = hbond(
        &["validate", "good.yaml", "--set", "fabric.directions=1"],
        &tmp,
    );
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains("`fabric.directions`") && err.contains("1 is invalid"),
        "{err}"
    );
    assert!(err.contains("--set fabric.directions=1"), "{err}");
    let _ = std::fs::remove_dir_all(&tmp);
}
