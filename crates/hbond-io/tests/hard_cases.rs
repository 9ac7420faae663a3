//! Hard cases of a scene's run: the scene is read from YAML or the results
//! are written to files. A stage that cannot be held stops cleanly and its
//! files keep every step up to it; infinite strengths are read from `.inf`
//! or from an omitted key; the summary of a tension test reports the
//! tensile strength. The hard cases of the model alone are in the tests of
//! hbond-core.

use crate::util::*;
use hbond_core::error::StageFailure;
use hbond_core::{FailureMode, HbondError};
use hbond_io::output::Summary;
use hbond_io::run::{run_scene, RunError, RunOptions};
use std::time::{Duration, Instant};

/// The rows of a CSV file, header first.
fn read_csv(path: &std::path::Path) -> Vec<Vec<String>> {
    let mut r = csv::ReaderBuilder::new()
        .has_headers(false)
        .from_path(path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    r.records()
        .map(|rec| {
            rec.expect("a complete CSV row")
                .iter()
                .map(str::to_string)
                .collect()
        })
        .collect()
}

/// A biaxial stage whose lateral stress is ramped into tension: the
/// traction failures collapse the cells and `σ22` cannot be held. The stage
/// stops with an error naming the stage and the strain reached; the files
/// hold every step up to it, the last row at that very strain, and the
/// summary says `failed`.
#[test]
fn lost_lateral_stress_stops_cleanly_and_keeps_the_history() {
    let text = "name: lost-lateral\n\
        fabric: {directions: 36}\n\
        stages:\n\
        \x20 - {name: consolidation, type: isotropic, pressure: 1.0e5, steps: 20}\n\
        \x20 - {name: shear, type: biaxial, lateral_stress: -5.0e4, axial_strain: 0.05, steps: 200}\n";
    let sc = scene(text);
    let sandbox = Sandbox::new();
    let dir = sandbox.join("out");
    let t = Instant::now();
    let failure = run_scene(
        &sc,
        RunOptions {
            keep_rows: true,
            dir: Some(dir.clone()),
            ..RunOptions::default()
        },
    )
    .expect_err("σ22 cannot be held");
    assert!(t.elapsed() < Duration::from_secs(20), "no hang");
    let (err, result) = (failure.error, failure.partial);
    let msg = err.to_string();
    let RunError::Model(HbondError::StageFailed {
        stage,
        step,
        strain,
        reason,
    }) = err
    else {
        panic!("not a stage failure: {msg}");
    };
    assert_eq!(stage, "shear");
    assert!(
        matches!(&reason, StageFailure::NotHeld { label, .. } if label == "sigma22"),
        "{reason}"
    );
    assert!(reason.to_string().contains("cannot be held"), "{reason}");
    assert!(
        msg.contains("stage `shear` stopped at step") && msg.contains("eps11 ="),
        "{msg}"
    );
    assert!(step > 20 && step < 220, "stopped inside the stage: {step}");

    let rows = read_csv(&dir.join("history.csv"));
    assert_eq!(rows[0][0], "stage");
    let ncol = rows[0].len();
    assert!(rows.iter().all(|r| r.len() == ncol), "complete rows");
    assert_eq!(rows.len(), step + 2, "a header and the steps 0..={step}");
    for (k, r) in rows[1..].iter().enumerate() {
        assert_eq!(r[1], k.to_string(), "steps in order");
    }
    let last = rows.last().unwrap();
    let col = |name: &str| rows[0].iter().position(|c| c == name).unwrap();
    assert_eq!(last[col("step")], step.to_string());
    for (k, name) in ["eps11", "eps22", "eps12"].iter().enumerate() {
        let v: f64 = last[col(name)].parse().unwrap();
        assert_eq!(
            v, strain[k],
            "{name}: the last row is at the strain of the message"
        );
    }
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["status"], "failed");
    assert!(summary["message"].as_str().unwrap().contains("shear"));
    let result = result.expect("the results so far are kept");
    assert_eq!(result.history.last().unwrap().step, step);
}

/// Infinite strengths, written `.inf` or `null` in YAML, never break, even
/// at 10 % axial strain; both spellings give the same run. (A strength left
/// out takes its default, the paper's.)
#[test]
fn infinite_strengths_never_break() {
    let scene_with = |strength: &str| {
        let text = format!(
            "fabric: {{directions: 36}}\n\
             material:\n\
             \x20 bond: {{stiffness: {{normal: 2.0e8, tangential: 1.0e8}}, strength: {strength}}}\n\
             stages:\n\
             \x20 - {{type: isotropic, pressure: 1.0e5, steps: 20}}\n\
             \x20 - {{type: biaxial, lateral_stress: 1.0e5, axial_strain: 0.1, steps: 100}}\n"
        );
        scene(&text)
    };
    let spelled = scene_with("{compression: .inf, traction: .inf, shear: .inf}");
    let omitted = scene_with("{compression: null, traction: null, shear: null}");
    let defaulted = scene_with("{}").material.bond.unwrap().strength;
    assert_eq!(defaulted, hbond_core::params::Strength::default());
    let b = spelled.material.bond.unwrap();
    assert!(b.strength.compression == f64::INFINITY && b.strength.shear == f64::INFINITY);
    assert_eq!(spelled.material, omitted.material);
    let a = run_ok(
        spelled.material.clone(),
        spelled.fabric.clone(),
        &spelled.stages,
    );
    let b = run_ok(
        omitted.material.clone(),
        omitted.fabric.clone(),
        &omitted.stages,
    );
    assert!(a.obs.failures.is_empty());
    let last = a.obs.history.last().unwrap();
    assert_eq!(last.bond_failure_ratio, 0.0);
    assert_eq!(last.active_fraction, 1.0);
    assert!(last.q > 1e5);
    assert_eq!(a.obs.history, b.obs.history);
}

/// A direct tension test: `ε11` decreases (extension) at `σ22 = 0`
/// from the unloaded bonded specimen, through the peak tensile stress and
/// the traction failures, until every cell has collapsed. The summary
/// reports the tensile strength, the peak of `−σ11`.
#[test]
fn direct_tension_reports_the_tensile_strength() {
    let text = "name: tension\n\
        fabric: {directions: 90, opening_angle_deg: 40.0}\n\
        material: {particle_stiffness: {normal: 2.0e8, tangential: 1.0e8}, bond: {stiffness: {normal: 2.0e8, tangential: 1.0e8}}}\n\
        stages:\n\
        \x20 - {name: pull, type: general, steps: 300, e11: {strain: -0.03}, s22: {stress: 0.0}}\n";
    let sc = scene(text);
    let sandbox = Sandbox::new();
    let dir = sandbox.join("out");
    let result = run_scene(
        &sc,
        RunOptions {
            keep_rows: true,
            dir: Some(dir.clone()),
            ..RunOptions::default()
        },
    )
    .expect("the tension test completes");
    let peak = result
        .history
        .iter()
        .map(|h| -h.stress()[0])
        .fold(f64::NEG_INFINITY, f64::max);
    let s = &result.summary;
    assert_eq!(s.tensile_strength, Some(peak));
    assert!(peak > 1e5, "tensile strength {peak}");
    assert!(s.failures.by_mode(FailureMode::Traction) > 0);
    let last = result.history.last().unwrap();
    assert!(
        -last.stress()[0] < 0.5 * peak,
        "past the peak: {:?}",
        last.stress()
    );
    // Once every cell has collapsed nothing resists σ22, and ε22 is held
    // (it used to run away at the last increment, to ε22 = −13).
    let h = &result.history;
    let gone = h
        .iter()
        .position(|r| r.active_fraction == 0.0)
        .expect("the specimen comes apart");
    assert!(h[gone..]
        .iter()
        .all(|r| r.strain()[1] == h[gone].strain()[1]));
    assert!(h[gone].strain()[1].abs() < 0.1, "{:?}", h[gone].strain());
    assert!(result
        .history
        .iter()
        .all(|h| h.stress()[1].abs() < 1e-7 * peak));
    let on_disk: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(on_disk["tensile_strength"].as_f64(), Some(peak));
    let _: &Summary = s;
}
