//! The commands of the `hbond` binary: each test runs the real executable
//! in a fresh temporary directory ([`Sandbox`]).

use crate::util::{column, header, rows, text, Sandbox};
use std::path::{Path, PathBuf};
use std::process::Stdio;
use std::time::{Duration, Instant};

/// The header of an output file: its typed row's columns.
fn columns<R: hbond_io::rows::Row>() -> String {
    R::COLUMNS.join(",")
}

/// A small bonded biaxial test: fast, with failures in every mode.
const SMALL: &str = "\
name: small
fabric:
  directions: 90
stages:
  - {name: consolidation, type: isotropic, pressure: 1.0e5, steps: 10}
  - {name: shear, type: biaxial, lateral_stress: 1.0e5, axial_strain: 0.05, steps: 100}
output:
  track_orientations_deg: [49, 71]
";

#[test]
fn default_scene_runs_and_writes_the_four_files_with_their_columns() {
    let s = Sandbox::new();
    let out = s.ok(&["run", "-o", "out"]);
    let stdout = text(&out.stdout);
    for what in [
        "peak q",
        "failures",
        "compression",
        "traction",
        "shear",
        "active",
        "wall time",
        "results in",
    ] {
        assert!(
            stdout.contains(what),
            "the summary lacks `{what}`:\n{stdout}"
        );
    }
    assert_eq!(
        header(&s.read("out/history.csv")),
        columns::<hbond_io::rows::HistoryRow>()
    );
    assert_eq!(
        header(&s.read("out/failures.csv")),
        columns::<hbond_io::rows::FailureRow>()
    );
    assert_eq!(
        header(&s.read("out/cells.csv")),
        columns::<hbond_io::rows::CellRow>()
    );
    let summary: serde_json::Value = serde_json::from_str(&s.read("out/summary.json")).unwrap();
    assert_eq!(summary["status"], "completed");
    assert!(summary["peak"]["q"].as_f64().unwrap() > 0.0);
    // 100 + 1000 steps and the initial state.
    assert_eq!(rows(&s.read("out/history.csv")).len(), 1101);
    // Bond failures in all three modes.
    let mode = column::<hbond_io::rows::FailureRow>("mode");
    let modes: Vec<String> = rows(&s.read("out/failures.csv"))
        .iter()
        .map(|r| r[mode].to_string())
        .collect();
    for m in ["compression", "traction", "shear"] {
        assert!(modes.iter().any(|x| x == m), "no {m} failure");
    }
    assert!(s.path().join("out/scene.yaml").exists());
}

#[test]
fn set_overrides_a_nested_key() {
    let s = Sandbox::new();
    s.write("small.yaml", SMALL);
    s.ok(&["run", "small.yaml", "-o", "a", "--quiet"]);
    let out = s.ok(&[
        "run",
        "small.yaml",
        "-o",
        "b",
        "--set",
        "material.bond.strength.shear=1e9",
        "--set",
        "stages[1].steps=50",
    ]);
    // Only the warning on the coarse direction count, no error.
    let err = text(&out.stderr);
    assert!(
        err.lines()
            .all(|l| l.starts_with("hbond: warning: the estimated direction error")),
        "{err}"
    );
    let resolved = s.read("b/scene.yaml");
    assert!(resolved.contains("shear: 1000000000.0"), "{resolved}");
    let summary: serde_json::Value = serde_json::from_str(&s.read("b/summary.json")).unwrap();
    assert_eq!(
        summary["scene"]["material"]["bond"]["strength"]["shear"],
        1.0e9
    );
    assert_eq!(
        summary["failures"]["contact1"]["shear"], 0,
        "no shear failure with Rs = 1e9 N"
    );
    let base: serde_json::Value = serde_json::from_str(&s.read("a/summary.json")).unwrap();
    assert!(
        base["failures"]["contact1"]["shear"].as_u64().unwrap() > 0,
        "the base scene has shear failures"
    );
    assert_eq!(rows(&s.read("b/history.csv")).len(), 10 + 50 + 1);
    // The override is validated like the file.
    let bad = s.run(&[
        "run",
        "small.yaml",
        "--set",
        "material.bond.strength.shear=-1",
    ]);
    assert_eq!(bad.status.code(), Some(2));
    let err = text(&bad.stderr);
    assert!(
        err.contains("material.bond.strength.shear") && err.contains("--set"),
        "{err}"
    );
    let bad = s.run(&[
        "validate",
        "small.yaml",
        "--set",
        "material.bond.strenght.shear=1",
    ]);
    assert_eq!(bad.status.code(), Some(2));
    assert!(
        text(&bad.stderr).contains("did you mean `strength`?"),
        "{}",
        text(&bad.stderr)
    );
}

#[test]
fn validate_rejects_a_misspelt_key_with_the_suggestion() {
    let s = Sandbox::new();
    s.write("bad.yaml", "name: bad\nfabric:\n  opening_angle: 40\nstages: [{type: isotropic, pressure: 1e5, steps: 2}]\n");
    let out = s.run(&["validate", "bad.yaml"]);
    assert_eq!(out.status.code(), Some(2));
    let err = text(&out.stderr);
    assert!(
        err.contains("unknown key `opening_angle`; did you mean `opening_angle_deg`?"),
        "{err}"
    );
    assert!(
        err.contains("`fabric.opening_angle`"),
        "the YAML path: {err}"
    );
    assert!(
        err.contains("line 3, column 3"),
        "the line and column: {err}"
    );
    assert!(out.stdout.is_empty());

    // A value out of range, inside a stage, is located too.
    s.write(
        "range.yaml",
        "name: r\nstages:\n  - {type: isotropic, pressure: 1e5, steps: 2}\n  - type: biaxial\n    lateral_stress: 1e5\n    axial_strain: 0.9\n    steps: 3\n",
    );
    let err = text(&s.run(&["validate", "range.yaml"]).stderr);
    assert!(
        err.contains("`stages[1].axial_strain` (line 6, column 5)"),
        "{err}"
    );

    // A wrong type inside a stage names the key, not only the stage.
    s.write(
        "type.yaml",
        "name: t\nstages:\n  - {type: isotropic, pressure: high, steps: 2}\n",
    );
    let err = text(&s.run(&["validate", "type.yaml"]).stderr);
    assert!(
        err.contains("`stages[0].pressure`") && err.contains("line 3"),
        "{err}"
    );

    // A valid scene prints the resolved scene, which is valid in turn.
    s.write("small.yaml", SMALL);
    let out = s.ok(&["validate", "small.yaml"]);
    let resolved = text(&out.stdout);
    assert!(
        resolved.contains("stress_tolerance"),
        "defaults filled in: {resolved}"
    );
    s.write("resolved.yaml", &resolved);
    s.ok(&["validate", "resolved.yaml"]);
}

#[test]
fn sweep_of_two_by_two_gives_four_runs_and_four_rows() {
    let s = Sandbox::new();
    s.write("small.yaml", SMALL);
    let out = s.ok(&[
        "sweep",
        "small.yaml",
        "-o",
        "sw",
        "--set",
        "material.bond.strength.shear=4e5,8e5",
        "--set",
        "material.bond.strength.traction=3e5,6e5",
        "--set",
        "stages[1].steps=40",
    ]);
    let dirs: Vec<PathBuf> = std::fs::read_dir(s.path().join("sw"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.is_dir())
        .collect();
    assert_eq!(dirs.len(), 4, "{dirs:?}");
    for d in &dirs {
        assert!(
            d.join("history.csv").exists() && d.join("summary.json").exists(),
            "{}",
            d.display()
        );
    }
    let csv_text = s.read("sw/sweep.csv");
    let h = header(&csv_text);
    for col in [
        "material.bond.strength.shear",
        "material.bond.strength.traction",
        "peak_q",
        "peak_eps11",
        "final_q",
        "failed_compression",
        "failed_traction",
        "failed_shear",
        "wall_time_s",
        "status",
    ] {
        assert!(
            h.split(',').any(|c| c == col),
            "sweep.csv lacks `{col}`: {h}"
        );
    }
    let r = rows(&csv_text);
    assert_eq!(r.len(), 4);
    let col = |name: &str| h.split(',').position(|c| c == name).unwrap();
    let mut pairs: Vec<(String, String)> = r
        .iter()
        .map(|x| {
            (
                x[col("material.bond.strength.shear")].to_string(),
                x[col("material.bond.strength.traction")].to_string(),
            )
        })
        .collect();
    pairs.sort();
    assert_eq!(
        pairs,
        vec![
            ("4e5".into(), "3e5".into()),
            ("4e5".into(), "6e5".into()),
            ("8e5".into(), "3e5".into()),
            ("8e5".into(), "6e5".into())
        ]
    );
    for x in &r {
        assert_eq!(&x[col("status")], "completed");
        assert!(x[col("peak_q")].parse::<f64>().unwrap() > 0.0);
        let dir = s.path().join("sw").join(&x[col("dir")]);
        // 10 + 40 steps: the fixed override applies to every run.
        assert_eq!(
            rows(&std::fs::read_to_string(dir.join("history.csv")).unwrap()).len(),
            51
        );
    }
    assert!(
        text(&out.stdout).contains("4 runs, 4 completed"),
        "{}",
        text(&out.stdout)
    );
}

#[test]
fn a_failing_run_is_reported_in_its_row_and_the_others_go_on() {
    let s = Sandbox::new();
    s.write("small.yaml", SMALL);
    let out = s.run(&[
        "sweep",
        "small.yaml",
        "-o",
        "sw",
        "--set",
        "stages[1].lateral_stress=1e5,-5e4",
        "--set",
        "stages[1].steps=20",
    ]);
    assert_eq!(out.status.code(), Some(2), "{}", text(&out.stderr));
    assert!(
        text(&out.stderr).contains("1 of 2 runs did not complete"),
        "{}",
        text(&out.stderr)
    );
    let csv_text = s.read("sw/sweep.csv");
    let r = rows(&csv_text);
    assert_eq!(r.len(), 2);
    let h: Vec<&str> = header(&csv_text).split(',').collect();
    let status = h.iter().position(|c| *c == "status").unwrap();
    let message = h.iter().position(|c| *c == "message").unwrap();
    assert_eq!(&r[0][status], "completed");
    // A lateral stress in tension cannot be held once the bonds break.
    assert_eq!(&r[1][status], "failed");
    assert!(r[1][message].contains("cannot be held"), "{:?}", &r[1]);
}

fn svg_text(p: &Path) -> String {
    let t = std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    assert!(
        t.len() > 1000 && t.contains("<svg") && t.trim_end().ends_with("</svg>"),
        "{} is not a whole SVG",
        p.display()
    );
    t
}

#[test]
fn plot_writes_svg_figures_with_their_titles() {
    let s = Sandbox::new();
    s.write("small.yaml", SMALL);
    s.ok(&["run", "small.yaml", "-o", "out", "--quiet"]);
    let out = s.ok(&["plot", "out"]);
    assert!(
        text(&out.stdout).contains("figures"),
        "{}",
        text(&out.stdout)
    );
    let d = s.path().join("out");
    let expect = [
        (
            "q_eps1.svg",
            vec![
                "Deviatoric stress q against axial strain",
                "axial strain ε1 from the end of consolidation [%]",
                "q = σ11 − σ22 [kPa]",
            ],
        ),
        (
            "epsv_eps1.svg",
            vec![
                "Volumetric strain against axial strain",
                "εv = ε11 + ε22 [%]",
            ],
        ),
        (
            "bond_failure.svg",
            vec![
                "Bond failure ratio by mode",
                "Bond failure rate dR/dε1 by mode",
                "traction",
                "shear",
            ],
        ),
        (
            "failure_map.svg",
            vec![
                "Failure maps",
                "Bond 1",
                "Bond 2",
                "cell orientation θ [deg]",
                "compression",
            ],
        ),
    ];
    for (file, titles) in expect {
        let t = svg_text(&d.join(file));
        for title in titles {
            assert!(t.contains(title), "{file} lacks `{title}`");
        }
    }
    // One figure per tracked cell, with the strength box and the Coulomb lines.
    let cells: Vec<String> = std::fs::read_dir(&d)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with("cell_") && n.ends_with(".svg"))
        .collect();
    assert_eq!(cells.len(), 2, "{cells:?}");
    for c in &cells {
        let t = svg_text(&d.join(c));
        for title in [
            "Contact forces of the cell",
            "in the (Fn, Ft) plane",
            "bond strength",
            "Coulomb: Ft = ±μ Fn",
            "Fn2",
        ] {
            assert!(t.contains(title), "{c} lacks `{title}`");
        }
    }
    // `run --plot` draws the same figures.
    s.ok(&["run", "small.yaml", "-o", "again", "--plot", "--quiet"]);
    assert!(svg_text(&s.path().join("again/failure_map.svg")).contains("Failure maps"));
    // A directory without results is an error.
    let bad = s.run(&["plot", "."]);
    assert_eq!(bad.status.code(), Some(2));
    assert!(
        text(&bad.stderr).contains("neither"),
        "{}",
        text(&bad.stderr)
    );
}

#[test]
fn plot_on_a_sweep_overlays_the_runs() {
    let s = Sandbox::new();
    s.write("small.yaml", SMALL);
    s.ok(&[
        "sweep",
        "small.yaml",
        "-o",
        "sw",
        "--quiet",
        "--set",
        "material.bond.strength.shear=4e5,8e5",
        "--set",
        "stages[1].steps=30",
    ]);
    s.ok(&["plot", "sw", "--quiet"]);
    let t = svg_text(&s.path().join("sw/sweep_q_eps1.svg"));
    assert!(t.contains("Deviatoric stress q against axial strain, sweep sw"));
    assert!(
        t.contains("shear=4e5") && t.contains("shear=8e5"),
        "a legend entry per run"
    );
}

#[test]
fn ctrl_c_stops_after_the_step_and_leaves_a_valid_history() {
    let s = Sandbox::new();
    // Long enough to be still running when interrupted (minutes if not).
    s.write(
        "long.yaml",
        "name: long\nfabric: {directions: 3600}\nstages:\n  - {type: isotropic, pressure: 1.0e5, steps: 10}\n  - {type: biaxial, lateral_stress: 1.0e5, axial_strain: 0.1, steps: 200000}\n",
    );
    let mut child = s
        .cmd(&["run", "long.yaml", "-o", "out"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let hist = s.path().join("out/history.csv");
    let t0 = Instant::now();
    while std::fs::read_to_string(&hist)
        .map(|t| t.lines().count())
        .unwrap_or(0)
        < 20
    {
        assert!(
            t0.elapsed() < Duration::from_secs(60),
            "the run wrote no history"
        );
        assert!(
            child.try_wait().unwrap().is_none(),
            "the run ended before it was interrupted"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    let pid = child.id() as libc::pid_t;
    // SAFETY: `pid` is our own child, which has not been waited for.
    assert_eq!(unsafe { libc::kill(pid, libc::SIGINT) }, 0);
    let t1 = Instant::now();
    let status = loop {
        if let Some(st) = child.try_wait().unwrap() {
            break st;
        }
        assert!(
            t1.elapsed() < Duration::from_secs(30),
            "the run did not stop after Ctrl-C"
        );
        std::thread::sleep(Duration::from_millis(20));
    };
    let out = child.wait_with_output().unwrap();
    assert_eq!(status.code(), Some(130), "stderr: {}", text(&out.stderr));
    let err = text(&out.stderr);
    assert!(
        err.contains("interrupted") && err.contains("out"),
        "it says so: {err}"
    );
    let h = std::fs::read_to_string(&hist).unwrap();
    assert_eq!(header(&h), columns::<hbond_io::rows::HistoryRow>());
    let r = rows(&h);
    assert!(r.len() >= 19);
    assert!(h.ends_with('\n'), "the last row is complete");
    use hbond_io::rows::{Kind, Row};
    for row in &r {
        for (k, kind) in hbond_io::rows::HistoryRow::KINDS.iter().enumerate() {
            if matches!(kind, Kind::Float | Kind::Int) {
                assert!(row[k].parse::<f64>().unwrap().is_finite(), "{row:?}");
            }
        }
    }
    let steps: Vec<usize> = r.iter().map(|x| x[1].parse().unwrap()).collect();
    assert!(
        steps.windows(2).all(|w| w[1] == w[0] + 1),
        "consecutive steps"
    );
    assert!(*steps.last().unwrap() < 200_010, "stopped early");
    let summary: serde_json::Value = serde_json::from_str(&s.read("out/summary.json")).unwrap();
    assert_eq!(summary["status"], "interrupted");
    assert_eq!(
        summary["final"]["step"].as_u64().unwrap() as usize,
        *steps.last().unwrap()
    );
}

/// The README's scene reference is the text of `hbond schema`. After a
/// change of the scene format, `HBOND_UPDATE_README=1 cargo test
/// -p hbond-cli --test tests readme` rewrites the section.
#[test]
fn readme_scene_reference_is_hbond_schema() {
    let s = Sandbox::new();
    let schema = text(&s.ok(&["schema"]).stdout);
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../README.md");
    let readme = std::fs::read_to_string(path).unwrap();
    let head = "\n## Scene reference\n";
    let start = readme
        .find(head)
        .expect("README has a `## Scene reference` section")
        + head.len();
    let end = readme[start..]
        .find("\n## ")
        .map_or(readme.len(), |e| start + e);
    if std::env::var_os("HBOND_UPDATE_README").is_some() {
        let new = format!(
            "{}\n{}\n{}",
            &readme[..start],
            schema.trim(),
            &readme[end..]
        );
        std::fs::write(path, new).unwrap();
        return;
    }
    assert_eq!(
        readme[start..end].trim(),
        schema.trim(),
        "README's scene reference differs from `hbond schema`; \
         `HBOND_UPDATE_README=1 cargo test -p hbond-cli --test tests readme` rewrites it"
    );
    for key in [
        "material.bond.strength.shear",
        "fabric.opening_angle_deg",
        "stages[].lateral_stress",
        "output.every",
    ] {
        assert!(schema.contains(&format!("`{key}`")), "{key}");
    }
}

#[test]
fn example_lists_and_prints_scenes_that_validate() {
    let s = Sandbox::new();
    let list = text(&s.ok(&["example"]).stdout);
    let names: Vec<&str> = list
        .lines()
        .filter_map(|l| l.split_whitespace().next())
        .collect();
    assert!(names.contains(&"paper-biaxial-bonded"), "{list}");
    for n in names {
        let yaml = text(&s.ok(&["example", n]).stdout);
        let p = s.write(&format!("{n}.yaml"), &yaml);
        s.ok(&["validate", p.to_str().unwrap()]);
    }
    let bad = s.run(&["example", "paper-biaxial-bonde"]);
    assert_eq!(bad.status.code(), Some(2));
    assert!(text(&bad.stderr).contains("did you mean `paper-biaxial-bonded`?"));
}

#[test]
fn completions_are_printed_for_each_shell() {
    let s = Sandbox::new();
    for shell in ["bash", "zsh", "fish", "elvish", "powershell"] {
        let t = text(&s.ok(&["completions", shell]).stdout);
        assert!(
            t.contains("hbond") && t.contains("sweep") && t.contains("schema"),
            "{shell}"
        );
    }
    assert_eq!(s.run(&["completions", "tcsh"]).status.code(), Some(2));
}

#[test]
fn errors_exit_with_2_and_name_the_problem() {
    let s = Sandbox::new();
    let out = s.run(&["run", "missing.yaml"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(text(&out.stderr).contains("missing.yaml"));
    let out = s.run(&["run", "--set", "novalue"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(text(&out.stderr).contains("KEY=VALUE"));
    let out = s.run(&["frobnicate"]);
    assert_eq!(out.status.code(), Some(2));
}
