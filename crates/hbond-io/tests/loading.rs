//! Loading paths in scenes: the cyclic and constant-p stages parsed,
//! validated (errors naming the field) and run, the `cycle` and
//! `second_order_work` columns of `history.csv`, the first non-positive
//! second-order work of `summary.json`, `hbond probe` (run a scene up to a
//! step, probe, write `probe.csv`) and the scenes of `examples/loading/`.

use crate::util::Sandbox;
use hbond_core::driver::probe::ProbeControl;
use hbond_io::output::RunStatus;
use hbond_io::probe::{probe_scene, write_probe, ProbeError, ProbeRequest};
use hbond_io::rows::{self, HistoryRow, ProbeRow, Row};
use hbond_io::run::{run_scene, RunOptions};
use hbond_io::scene::{self, Scene};
use std::path::{Path, PathBuf};

fn examples() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/loading")
}

/// A cyclic stage after a consolidation, at 90 directions.
fn cyclic_scene(stage: &str) -> String {
    format!(
        "name: t\nfabric: {{directions: 90}}\nstages:\n  - {{type: isotropic, pressure: 1.0e5, steps: 20}}\n  - {stage}\n"
    )
}

/// The path and message of the error of a scene text.
fn refused(text: &str) -> (String, Option<usize>, String) {
    match scene::from_str(text) {
        Ok(_) => panic!("accepted:\n{text}"),
        Err(e) => (e.path.clone(), e.line, e.to_string()),
    }
}

/// A bad cyclic or constant-p stage is refused with the path of the field,
/// its line, and what it must be.
#[test]
fn bad_loading_stages_are_refused_naming_the_field() {
    let cases: &[(&str, &str, &[&str])] = &[
        (
            "{type: cyclic, control: {e11: {amplitude: 1e-3}, s11: {amplitude: 1e5}}, cycles: 1, steps_per_cycle: 4}",
            "stages[1].control",
            &["exactly one component", "e11 and s11"],
        ),
        (
            "{type: cyclic, control: {}, cycles: 1, steps_per_cycle: 4}",
            "stages[1].control",
            &["exactly one component"],
        ),
        (
            "{type: cyclic, control: {e11: {amplitude: 1e-3}}, cycles: 2, steps_per_cycle: 10}",
            "stages[1].steps_per_cycle",
            &["10", "multiple of 4"],
        ),
        (
            "{type: cyclic, control: {s11: {amplitude: 0}}, cycles: 2, steps_per_cycle: 8}",
            "stages[1].control.s11.amplitude",
            &["0 is invalid", "> 0"],
        ),
        (
            "{type: cyclic, control: {e11: {amplitude: 0.0}}, cycles: 2, steps_per_cycle: 8}",
            "stages[1].control.e11.amplitude",
            &["> 0"],
        ),
        (
            "{type: cyclic, control: {e11: {amplitude: 1e-3}}, cycles: 0, steps_per_cycle: 8}",
            "stages[1].cycles",
            &["at least 1 cycle"],
        ),
        (
            "{type: cyclic, control: {e22: {amplitude: 1e-3}}, cycles: 1, steps_per_cycle: 8}",
            "stages[1].control.e22",
            &["unknown key `e22`", "`e11`", "`s11`"],
        ),
        (
            "{type: cyclic, control: {e11: {amplitude: 1e-3}}, lateral: drained, cycles: 1, steps_per_cycle: 8}",
            "stages[1].lateral",
            &["unknown value `drained`", "`stress`", "`isochoric`"],
        ),
        (
            "{type: cyclic, control: {e11: {amplitude: 1e-3}}, cycles: 1}",
            "stages[1]",
            &["missing required key `steps_per_cycle`"],
        ),
        (
            "{type: cyclic, control: {e11: {amplitude: 1e-3}}, cycles: 1, steps_per_cycle: 8, steps: 8}",
            "stages[1].steps",
            &["unknown key `steps`"],
        ),
        (
            "{type: constant_p, axial_strain: 0.7, steps: 10}",
            "stages[1].axial_strain",
            &["0.7", "(−0.5, 0.5)"],
        ),
        (
            "{type: constant_p, axial_strain: 0.01}",
            "stages[1]",
            &["missing required key `steps`"],
        ),
    ];
    let mut bad = Vec::new();
    for (stage, path, fragments) in cases {
        let text = cyclic_scene(stage);
        let (p, line, msg) = refused(&text);
        if p != *path || line.is_none() || !fragments.iter().all(|f| msg.contains(f)) {
            bad.push(format!("{stage}\n  got `{p}` (line {line:?}): {msg}"));
        }
    }
    assert!(bad.is_empty(), "{}", bad.join("\n"));
}

/// A cyclic scene round-trips through its resolved YAML, `lateral`
/// defaulting to `stress`.
#[test]
fn a_cyclic_scene_resolves_with_its_defaults() {
    let s = scene::from_str(&cyclic_scene(
        "{type: cyclic, control: {s11: {amplitude: 5e4}}, cycles: 2, steps_per_cycle: 8}",
    ))
    .unwrap();
    let yaml = s.to_yaml();
    assert!(yaml.contains("lateral: stress"), "{yaml}");
    assert_eq!(scene::from_str(&yaml).unwrap(), s);
    assert_eq!(s.stages[1].steps(), 16);
}

/// Run a scene into a sandbox; the result, the error and the directory.
fn run_into(
    s: &Scene,
    sandbox: &Sandbox,
) -> (hbond_io::output::RunResult, Option<String>, PathBuf) {
    let dir = sandbox.join("out");
    match run_scene(
        s,
        RunOptions {
            dir: Some(dir.clone()),
            keep_rows: true,
            ..RunOptions::default()
        },
    ) {
        Ok(result) => (result, None, dir),
        Err(f) => (
            *f.partial.expect("a result"),
            Some(f.error.to_string()),
            dir,
        ),
    }
}

/// `history.csv` numbers the cycles and gives the normalised second-order
/// work of each step; recomputed from the strains and stresses of the file
/// it agrees to 1e-12. `summary.json` lists, per stage, the first step
/// where it is ≤ 0.
#[test]
fn history_has_the_cycle_and_the_second_order_work() {
    let s = scene::from_str(&cyclic_scene(
        "{name: cycles, type: cyclic, control: {e11: {amplitude: 5e-3}}, cycles: 3, steps_per_cycle: 40}\n  \
         - {name: shear, type: biaxial, lateral_stress: 1e5, axial_strain: 0.02, steps: 80}",
    ))
    .unwrap();
    let sandbox = Sandbox::new();
    let (result, err, dir) = run_into(&s, &sandbox);
    assert_eq!(err, None);
    let h: Vec<HistoryRow> = rows::read(&dir.join("history.csv")).unwrap();
    assert_eq!(h, result.history);
    assert_eq!(h.len(), 21 + 120 + 80);
    for r in &h {
        let want = if r.stage == "cycles" {
            (r.step - 21) / 40 + 1
        } else {
            0
        };
        assert_eq!(r.cycle, want, "step {}", r.step);
    }
    let dot = |a: &[f64; 3], b: &[f64; 3]| a[0] * b[0] + a[1] * b[1] + 2.0 * a[2] * b[2];
    let mut worst = 0.0f64;
    for w in h.windows(2) {
        let d = |a: [f64; 3], b: [f64; 3]| [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
        let (ds, de) = (
            d(w[1].stress(), w[0].stress()),
            d(w[1].strain(), w[0].strain()),
        );
        let n = dot(&ds, &ds).sqrt() * dot(&de, &de).sqrt();
        let want = if n == 0.0 { 0.0 } else { dot(&ds, &de) / n };
        worst = worst.max((w[1].second_order_work - want).abs());
    }
    eprintln!("second_order_work recomputed from history.csv: worst difference {worst:e}");
    assert!(worst <= 1e-12);
    assert_eq!(h[0].second_order_work, 0.0);
    // Per stage, the first step with w2 ≤ 0 (the drained cycles unload
    // elastically at each reversal, w2 > 0; the shear softens past its peak).
    let first = &result.summary.second_order_work_first_nonpositive;
    eprintln!("second_order_work_first_nonpositive: {first:?}");
    for stage in ["stage1", "cycles", "shear"] {
        let first_here = h
            .iter()
            .filter(|r| r.stage == stage && r.step > 0 && r.second_order_work <= 0.0)
            .map(|r| r.step)
            .next();
        let listed = first.iter().find(|f| f.stage == stage).map(|f| f.step);
        assert_eq!(listed, first_here, "{stage}");
    }
    assert!(first.iter().any(|f| f.stage == "shear"), "{first:?}");
    let json = std::fs::read_to_string(dir.join("summary.json")).unwrap();
    assert!(
        json.contains("\"second_order_work_first_nonpositive\""),
        "{json}"
    );
}

/// A stress-driven cycle the specimen cannot carry stops with the "cannot
/// be held" error; `summary.json` says `failed`, and the history up to
/// the limit is written.
#[test]
fn a_stress_cycle_past_the_peak_keeps_its_results() {
    let s = scene::from_str(&cyclic_scene(
        "{name: cycles, type: cyclic, control: {s11: {amplitude: 1e6}}, cycles: 2, steps_per_cycle: 40}",
    ))
    .unwrap();
    let sandbox = Sandbox::new();
    let (result, err, dir) = run_into(&s, &sandbox);
    let err = err.expect("the stage stops");
    assert!(
        err.contains("stage `cycles` stopped") && err.contains("cannot be held"),
        "{err}"
    );
    assert_eq!(result.summary.status, RunStatus::Failed);
    let h: Vec<HistoryRow> = rows::read(&dir.join("history.csv")).unwrap();
    assert!(h.len() > 25 && h.iter().all(|r| r.cycle <= 1));
    assert!(result.summary.failures.total > 0);
}

/// The state of the default scene at the first peak of q: the first step
/// of the shear whose q exceeds both neighbours'.
fn first_peak(s: &Scene) -> (String, usize) {
    let result = run_scene(
        &Scene {
            stages: {
                // Only as far as needed to see the peak.
                let mut st = s.stages.clone();
                if let hbond_core::params::Stage::Biaxial {
                    steps,
                    axial_strain,
                    ..
                } = &mut st[1]
                {
                    *axial_strain *= 300.0 / *steps as f64;
                    *steps = 300;
                }
                st
            },
            ..s.clone()
        },
        RunOptions {
            keep_rows: true,
            ..RunOptions::default()
        },
    )
    .expect("the default scene runs");
    let h = result.history;
    let start = h.iter().position(|r| r.stage == "shear").unwrap();
    let k = (start + 1..h.len() - 1)
        .find(|&k| h[k].q > h[k - 1].q && h[k].q >= h[k + 1].q)
        .expect("a peak");
    ("shear".into(), k - start + 1)
}

/// On the default scene, at the first peak of q, the strain probes find at
/// least one direction of non-positive second-order work; `probe.csv` has
/// one row per direction and reads back. Probing stops at the state `hbond
/// run` reaches at that step.
#[test]
fn probes_at_the_first_peak_of_the_default_scene() {
    let s = scene::default_scene();
    let (stage, step) = first_peak(&s);
    let req = ProbeRequest {
        step: Some(step),
        ..ProbeRequest::after(stage.as_str())
    };
    let p = probe_scene(&s, &req).unwrap();
    assert_eq!(
        (p.stage.as_str(), p.stage_index, p.stage_step),
        ("shear", 1, step)
    );
    assert_eq!(p.record.step, 100 + step);
    assert_eq!(p.rows.len(), 36);
    let nonpositive: Vec<f64> = p
        .rows
        .iter()
        .filter(|r| r.w2 <= 0.0)
        .map(|r| r.angle_deg)
        .collect();
    eprintln!(
        "default scene, first peak of q at shear step {step} (q = {:.0} Pa): w2 ≤ 0 in the directions {nonpositive:?}",
        p.record.q
    );
    assert!(!nonpositive.is_empty());
    assert!(p.rows.iter().all(|r| r.ok));
    let sandbox = Sandbox::new();
    let path = write_probe(&sandbox.join("out"), &p.rows).unwrap();
    assert_eq!(path.file_name().unwrap(), "probe.csv");
    let back: Vec<ProbeRow> = rows::read(&path).unwrap();
    assert_eq!(back, p.rows);
    assert_eq!(
        ProbeRow::COLUMNS,
        [
            "angle_deg",
            "de11",
            "de22",
            "de12",
            "ds11",
            "ds22",
            "ds12",
            "w2",
            "ok",
            "status",
            "failures",
            "incremental"
        ]
    );
    // Stress probes of 10 kPa there: those that load past the peak cannot be held.
    let req = ProbeRequest {
        size: Some(1e4),
        control: ProbeControl::Stress,
        ..req
    };
    let p = probe_scene(&s, &req).unwrap();
    let lost = p.rows.iter().filter(|r| !r.ok).count();
    eprintln!("stress probes of 1e4 Pa there: {lost} of 36 cannot be held");
    assert!(lost > 0);
    assert!(p
        .rows
        .iter()
        .filter(|r| !r.ok)
        .all(|r| r.w2 == 0.0 && r.de11 == 0.0));
}

/// Bad arguments of `hbond probe` name the flag.
#[test]
fn bad_probe_arguments_name_the_flag() {
    let s = scene::from_str(&cyclic_scene(
        "{name: shear, type: biaxial, lateral_stress: 1e5, axial_strain: 0.01, steps: 10}",
    ))
    .unwrap();
    let flag = |req: ProbeRequest| match probe_scene(&s, &req) {
        Err(ProbeError::Argument { flag, message }) => (flag, message),
        other => panic!("{other:?}"),
    };
    let (f, m) = flag(ProbeRequest::after("sheer"));
    assert_eq!(f, "--after");
    assert!(
        m.contains("`sheer`") && m.contains("did you mean `shear`?") && m.contains("`stage1`"),
        "{m}"
    );
    assert_eq!(flag(ProbeRequest::after("3")).0, "--after");
    let e = flag(ProbeRequest {
        size: Some(-1e-5),
        ..ProbeRequest::after("shear")
    });
    assert_eq!(e.0, "--size");
    assert!(e.1.contains("-0.00001") && e.1.contains("> 0"), "{}", e.1);
    let e = flag(ProbeRequest {
        step: Some(11),
        ..ProbeRequest::after("shear")
    });
    assert_eq!(e.0, "--step");
    assert!(e.1.contains("1 to 10"), "{}", e.1);
    assert_eq!(
        flag(ProbeRequest {
            directions: 0,
            ..ProbeRequest::after("2")
        })
        .0,
        "--directions"
    );
    // A stage by number: after the consolidation, an elastic state.
    let p = probe_scene(&s, &ProbeRequest::after("1")).unwrap();
    assert_eq!((p.stage.as_str(), p.record.step), ("stage1", 20));
    assert!(p.rows.iter().all(|r| r.ok && r.w2 > 0.0));
    let err = ProbeError::Argument {
        flag: "--size",
        message: "x".into(),
    };
    assert_eq!(err.to_string(), "`--size`: x");
}

/// Every scene of `examples/loading/` validates.
#[test]
fn the_loading_examples_validate() {
    let mut names: Vec<PathBuf> = std::fs::read_dir(examples())
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "yaml"))
        .collect();
    names.sort();
    assert_eq!(names.len(), 6, "{names:?}");
    for p in names {
        let s = scene::from_path(&p, &[]).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
        assert!(s.name.starts_with("loading-"), "{}", p.display());
    }
}

/// The loading examples do what their comments say (at 90 directions and
/// fewer steps, to keep the test short: the full scenes are run for the
/// figures quoted in their comments).
#[test]
fn the_loading_examples_behave_as_described() {
    let load = |name: &str, cycles: Option<usize>| {
        let mut s = scene::from_path(&examples().join(name), &[]).unwrap();
        s.fabric.directions = 90;
        if let (Some(n), hbond_core::params::Stage::Cyclic { cycles: c, .. }) =
            (cycles, &mut s.stages[1])
        {
            *c = n;
        }
        run_scene(
            &s,
            RunOptions {
                keep_rows: true,
                ..RunOptions::default()
            },
        )
        .unwrap_or_else(|e| panic!("{name}: {e}"))
    };
    let per_cycle = |r: &hbond_io::output::RunResult, n: usize| {
        let mut per = vec![0usize; n + 1];
        for f in &r.failures {
            let c = r.history.iter().find(|h| h.step == f.step).unwrap().cycle;
            per[c] += 1;
        }
        per
    };
    let elastic = load("drained-cyclic-elastic.yaml", Some(3));
    assert_eq!(elastic.summary.failures.total, 0);
    let failing = load("drained-cyclic-failing.yaml", Some(3));
    let per = per_cycle(&failing, 3);
    eprintln!(
        "drained-cyclic-failing at 90 directions, failures per cycle: {:?}",
        &per[1..]
    );
    assert!(per[1] > 0 && per[3] < per[1]);
    for name in [
        "undrained-cyclic-bonded.yaml",
        "undrained-cyclic-unbonded.yaml",
    ] {
        let r = load(name, Some(2));
        let ev0 = r.history[100].eps_v;
        assert!(
            r.history[100..]
                .iter()
                .all(|h| (h.eps_v - ev0).abs() <= 1e-12),
            "{name}"
        );
    }
    let p = load("constant-p.yaml", None);
    let p0 = p.history[100].p;
    let worst = p.history[100..]
        .iter()
        .map(|h| (h.p - p0).abs() / p0)
        .fold(0.0, f64::max);
    eprintln!("constant-p.yaml at 90 directions: worst |p − p0|/p0 = {worst:e}");
    assert!(worst <= 1e-8);
}
