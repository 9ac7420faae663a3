//! Input validation through the real binary: a bad scene or an output
//! directory that cannot be written exits with status 2 and the located
//! message on stderr, before anything is run or written. The cases are
//! those of the table of the tests of hbond-io, which checks the library's
//! errors for all of them.

#[path = "../../hbond-io/tests/validation/cases.rs"]
mod cases;

use crate::util::{text, Sandbox};
use cases::{cases, with_stages};
use hbond_io::output::OutputError;
use hbond_io::run::{run_scene, RunError, RunOptions};
use hbond_io::scene;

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
    let tmp = Sandbox::new();
    let file = tmp.path().join("a-file");
    std::fs::write(&file, "not a directory").unwrap();
    let dir = file.join("out");
    let sc = scene::from_str(LONG).unwrap();
    let t = std::time::Instant::now();
    let failure = run_scene(
        &sc,
        RunOptions {
            dir: Some(dir.clone()),
            ..RunOptions::default()
        },
    )
    .expect_err("the directory cannot be created");
    assert!(failure.partial.is_none(), "nothing was computed");
    match failure.error {
        RunError::Output(e @ OutputError::Io { .. }) => {
            let msg = e.to_string();
            assert!(msg.contains(&dir.display().to_string()), "{msg}");
        }
        other => panic!("{other:?}"),
    }
    assert!(t.elapsed().as_secs_f64() < 5.0, "refused before the run");

    // Through the binary: exit status 2 and the message on stderr.
    let scene_file = tmp.write("long.yaml", LONG);
    let out = tmp.run(&[
        "run",
        scene_file.to_str().unwrap(),
        "-o",
        dir.to_str().unwrap(),
        "--quiet",
    ]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("cannot write") && err.contains(&dir.display().to_string()),
        "{err}"
    );
}

/// The exit status and stderr of the binary run in `tmp`.
fn hbond(args: &[&str], tmp: &Sandbox) -> (Option<i32>, String) {
    let out = tmp.run(args);
    (out.status.code(), text(&out.stderr))
}

/// Bad scenes through the real binary: `validate` and `run` exit with
/// status 2 and print the located message; `run` writes nothing.
#[test]
fn the_binary_exits_2_with_the_message() {
    let tmp = Sandbox::new();
    let table = cases();
    for what in [
        "unknown key",
        "NaN radius",
        "opening angle at the lower end",
    ] {
        let c = table.iter().find(|c| c.what == what).unwrap();
        tmp.write("bad.yaml", &c.yaml);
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
        assert!(
            !tmp.path().join("hbond-out").exists(),
            "{what}: nothing written"
        );
    }
    // A `--set` override is named as the source of the bad value.
    tmp.write("good.yaml", &with_stages("fabric: {directions: 36}\n"));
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
}
