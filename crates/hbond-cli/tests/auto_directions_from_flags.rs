//! `fabric.directions: auto` from the command line (docs/theory.md §11.1):
//! `--set fabric.directions=auto` runs a pilot and the run at the count it
//! chose, which the summary line, `summary.json`, `scene.yaml` and a
//! sweep's `sweep.csv` give; bad targets exit with status 2, naming the
//! field, the value and the reason.

use crate::util::{rows, text, Sandbox};

#[test]
fn auto_chooses_the_count_and_says_why() {
    let s = Sandbox::new();
    let out = s.ok(&[
        "run",
        "proportional",
        "--set",
        "fabric.directions=auto",
        "--set",
        "fabric.error=0.02",
        "-o",
        "auto",
    ]);
    let stdout = text(&out.stdout);
    let summary: serde_json::Value = serde_json::from_str(&s.read("auto/summary.json")).unwrap();
    let c = &summary["directions_choice"];
    let n = c["directions"].as_u64().unwrap() as usize;
    assert!(n % 4 == 0 && n > 90, "{c}");
    assert_eq!(c["pilot_directions"], 90);
    assert_eq!(c["target"], 0.02);
    assert!(c["pilot_estimate"].as_f64().unwrap() > 0.0);
    assert!(c["run_estimate"].as_f64().unwrap() <= 0.02, "{c}");
    assert_eq!(summary["scene"]["fabric"]["directions"], n);
    assert!(
        stdout.contains(&format!("directions  {n} chosen by `auto` for a target of 2.00 %: a pilot at 90 directions estimated")),
        "{stdout}"
    );
    // scene.yaml has the count chosen: running it again is the same run.
    assert!(s
        .read("auto/scene.yaml")
        .contains(&format!("directions: {n}")));
    s.ok(&["run", "auto/scene.yaml", "-o", "again", "--quiet"]);
    assert_eq!(s.read("auto/history.csv"), s.read("again/history.csv"));
    // A count: no choice in the summary.
    s.ok(&[
        "run",
        "proportional",
        "--set",
        "fabric.directions=90",
        "-o",
        "n90",
        "--quiet",
    ]);
    assert!(!s.read("n90/summary.json").contains("directions_choice"));
}

#[test]
fn a_sweep_records_the_count_each_run_chose() {
    let s = Sandbox::new();
    s.write(
        "scene.yaml",
        "fabric: {directions: auto}\nstages:\n  - {type: isotropic, pressure: 1.0e5, steps: 20}\n  - {type: proportional, lambda: -1.0, axial_strain: 0.02, steps: 100}\n",
    );
    s.ok(&[
        "sweep",
        "scene.yaml",
        "--set",
        "material.bond.strength.shear=3e5,9e5",
        "-o",
        "sw",
        "--quiet",
    ]);
    let csv = s.read("sw/sweep.csv");
    let head: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let col = head
        .iter()
        .position(|h| *h == "directions")
        .expect("a directions column");
    for r in rows(&csv) {
        let n: usize = r[col].parse().unwrap();
        let dir = &r[1];
        let summary: serde_json::Value =
            serde_json::from_str(&s.read(&format!("sw/{dir}/summary.json"))).unwrap();
        assert_eq!(summary["directions_choice"]["directions"], n, "{dir}");
    }
}

#[test]
fn bad_targets_exit_with_status_2_naming_field_value_and_reason() {
    let s = Sandbox::new();
    for (sets, expect) in [
        (
            vec!["fabric.directions=auto", "fabric.error=0"],
            "`fabric.error`: 0 is invalid: must be a number in (0, 1)",
        ),
        (
            vec!["fabric.directions=auto", "fabric.error=1"],
            "`fabric.error`: 1 is invalid",
        ),
        (
            vec!["fabric.directions=auto", "fabric.error=-0.5"],
            "-0.5 is invalid",
        ),
        (
            vec!["fabric.directions=auto", "fabric.error=.nan"],
            "NaN is invalid",
        ),
        (
            vec!["fabric.directions=auto", "fabric.error=tiny"],
            "`tiny` is not a number",
        ),
        (
            vec!["fabric.error=0.01"],
            "is the target error of `fabric.directions: auto`, but `fabric.directions` is 360",
        ),
    ] {
        let mut args = vec!["validate", "paper-biaxial-bonded"];
        for a in &sets {
            args.extend(["--set", a]);
        }
        let out = s.run(&args);
        let err = text(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{sets:?}: {err}");
        assert!(err.contains(expect), "{sets:?}: {err}");
    }
    // `auto` and its target in the file, a count from `--set`.
    s.write(
        "auto.yaml",
        "fabric: {directions: auto, error: 0.01}\nstages: [{type: isotropic, pressure: 1e5, steps: 1}]\n",
    );
    let out = s.run(&["validate", "auto.yaml", "--set", "fabric.directions=180"]);
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("`fabric.error` (line 1") && err.contains("`fabric.directions` is 180"),
        "{err}"
    );
    // In a file, located at its line.
    s.write(
        "bad.yaml",
        "fabric:\n  directions: 180\n  error: 0.01\nstages: [{type: isotropic, pressure: 1e5, steps: 1}]\n",
    );
    let out = s.run(&["run", "bad.yaml", "--quiet"]);
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("`fabric.error` (line 3, column 3)"), "{err}");
}

/// Ctrl-C during the pilot of `auto` stops before the run began: status
/// 130, a message that says so and that nothing was written (not that the
/// results so far were), and no files in the output directory.
#[test]
fn ctrl_c_in_the_pilot_says_nothing_was_written() {
    use std::io::{BufRead, BufReader, Read};
    use std::process::Stdio;
    use std::time::{Duration, Instant};
    let s = Sandbox::new();
    // A pilot of a few seconds at 90 directions.
    s.write(
        "long.yaml",
        "fabric: {directions: auto}\nstages:\n  - {type: isotropic, pressure: 1.0e5, steps: 20}\n  - {type: proportional, lambda: -1.0, axial_strain: 0.02, steps: 400000}\n",
    );
    let mut child = s
        .cmd(&["run", "long.yaml", "-o", "out", "--yes"])
        .env("HBOND_PROGRESS_SECONDS", "0.02")
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut err = BufReader::new(child.stderr.take().unwrap());
    let t = Instant::now();
    let mut seen = String::new();
    loop {
        let mut line = String::new();
        assert!(err.read_line(&mut line).unwrap() > 0, "ended: {seen}");
        seen.push_str(&line);
        if line.contains("pilot of directions: auto, step") {
            break;
        }
        assert!(t.elapsed() < Duration::from_secs(60), "{seen}");
    }
    let pid = child.id().to_string();
    assert!(std::process::Command::new("kill")
        .args(["-INT", &pid])
        .status()
        .unwrap()
        .success());
    err.read_to_string(&mut seen).unwrap();
    let status = child.wait().unwrap();
    assert_eq!(status.code(), Some(130), "{seen}");
    assert!(
        seen.contains("in the pilot of `fabric.directions: auto`, before the run began: nothing was written to"),
        "{seen}"
    );
    assert!(!seen.contains("computed so far"), "{seen}");
    assert!(!seen.contains("hbond: step "), "the run began: {seen}");
    let out = s.path().join("out");
    let files: Vec<_> = std::fs::read_dir(&out)
        .map(|d| d.filter_map(|e| e.ok()).map(|e| e.file_name()).collect())
        .unwrap_or_default();
    assert!(files.is_empty(), "{files:?}");
}
