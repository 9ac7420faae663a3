//! `fabric.directions: auto` (docs/theory.md §11.1): the estimate it rests
//! on covers the true error on a second and a third scene, replayed along
//! the same strain path; `auto` meets its target on a scene it was not
//! tuned on against a run at four times its count; and every bad target is
//! refused with its field, value and reason.

use hbond_core::params::Stage;
use hbond_io::directions::{self, PILOT_DIRECTIONS};
use hbond_io::rows::HistoryRow;
use hbond_io::run::{run_scene, RunOptions};
use hbond_io::scene::{self, Scene};
use hbond_io::sweep::{run_one, Axis, Sweep};

fn builtin(name: &str) -> Scene {
    scene::from_str(scene::builtin(name).unwrap()).unwrap()
}

/// The rows and summary of a run of `s` kept in memory.
fn run(s: &Scene) -> hbond_io::output::RunResult {
    let mut s = s.clone();
    s.output.track_orientations_deg.clear();
    run_scene(
        &s,
        RunOptions {
            keep_rows: true,
            ..RunOptions::default()
        },
    )
    .expect("the scene runs")
}

fn at(s: &Scene, n: usize) -> Scene {
    let mut s = s.clone();
    s.directions_auto = None;
    s.fabric.directions = n;
    s
}

/// `q` along the strain path of `h`, replayed at `n` directions: a model
/// of the scene's material and fabric at `n`, given the strain increments
/// of `h` step by step under full strain control.
fn replayed(s: &Scene, h: &[HistoryRow], n: usize) -> Vec<f64> {
    let mut f = s.fabric.clone();
    f.directions = n;
    let mut m = hbond_core::Model::for_stages(s.material.clone(), f, s.numerics.clone(), &s.stages)
        .unwrap();
    let mut q = vec![h[0].q];
    for w in h.windows(2) {
        let (a, b) = (w[0].strain(), w[1].strain());
        let st = m
            .strain_increment([b[0] - a[0], b[1] - a[1], b[2] - a[2]])
            .unwrap();
        q.push(st[0] - st[1]);
    }
    q
}

/// The share of the steps where the true error exceeds 1e-6 of the peak
/// at which `q_error` is at least half of it, and the number of those steps.
fn coverage(h: &[HistoryRow], reference: &[f64]) -> (f64, usize) {
    let peak = h.iter().map(|r| r.q.abs()).fold(0.0, f64::max);
    let (mut n, mut covered) = (0usize, 0usize);
    for (r, q) in h.iter().zip(reference) {
        let truth = (r.q - q).abs();
        if truth > 1e-6 * peak {
            n += 1;
            covered += usize::from(r.q_error >= 0.5 * truth);
        }
    }
    (covered as f64 / n.max(1) as f64, n)
}

/// The estimate's coverage on a second scene besides the default one (see
/// `reliability.rs`): the proportional path λ = −1 at N = 90 against
/// N = 720 replayed along the strain path of the N = 90 run, step by step
/// under strain control: 0.916 of 478 steps when written. (The replay of a stress-controlled path, such as
/// the unbonded biaxial test, does not give back the run's own `q` at
/// N = 90: a step of the driver is not one strain increment there.)
#[test]
fn the_estimate_covers_the_true_error_on_the_proportional_path_replayed() {
    let (name, floor) = ("proportional", 0.9);
    let s = at(&builtin(name), 90);
    let h = run(&s).history;
    let reference = replayed(&s, &h, 720);
    assert_eq!(reference.len(), h.len());
    // The replay is the same path: at N = 90 it gives the run's own q.
    let same = replayed(&s, &h, 90);
    let peak = h.iter().map(|r| r.q.abs()).fold(0.0, f64::max);
    let drift = h
        .iter()
        .zip(&same)
        .map(|(r, q)| (r.q - q).abs())
        .fold(0.0, f64::max);
    assert!(
        drift < 1e-6 * peak,
        "{name}: the replay drifts by {drift} Pa"
    );
    let (c, n) = coverage(&h, &reference);
    println!("{name}: q_error at least half the true error at {c:.3} of {n} steps");
    assert!(n > 300, "{name}: {n} steps");
    assert!(c >= floor, "{name}: coverage {c:.3} < {floor}");
}

/// `auto` on the anisotropic fabric of the validation scenes (a = 0.3,
/// θa = 30°, which the margin was not chosen on): the true relative error
/// `max|q_N − q_4N| / max|q_4N|` of the count chosen is under the target
/// of 1 % (0.84 % when written), and the run's own estimate too. The run is
/// a run at the count chosen, bit for bit, and the choice is eq. (64a) on
/// the estimate of a run at the pilot's count.
#[test]
fn auto_meets_its_target_on_an_anisotropic_fabric_against_four_times_its_count() {
    let mut s = builtin("paper-biaxial-bonded");
    s.fabric.anisotropy.amplitude = 0.3;
    s.fabric.anisotropy.direction_deg = 30.0;
    let s =
        scene::from_str_with(&s.to_yaml(), &[("fabric.directions".into(), "auto".into())]).unwrap();
    assert_eq!(s.directions_auto.unwrap().target(), 0.01);
    let r = run(&s);
    let c = r.summary.directions_choice.clone().expect("a choice");
    let n = c.directions;
    assert_eq!(r.scene.fabric.directions, n);
    assert!(r.scene.directions_auto.is_none());
    assert_eq!(
        (c.pilot_directions, c.target, c.rate_exponent),
        (PILOT_DIRECTIONS, 0.01, 1)
    );
    // The choice is the rule on the estimate of a plain run at 90.
    let pilot = run(&at(&s, PILOT_DIRECTIONS));
    assert_eq!(
        c.pilot_estimate.to_bits(),
        pilot.summary.direction_error.relative_to_peak_q.to_bits()
    );
    assert_eq!(n, directions::rule(90, c.pilot_estimate, 0.01, 1, 1).0);
    assert!(n % 4 == 0 && n > PILOT_DIRECTIONS, "{n}");
    assert!(c.reason.contains("pilot at 90 directions"), "{}", c.reason);
    // The run is the run at n.
    let plain = run(&at(&s, n));
    assert_eq!(r.history, plain.history);
    // Its own estimate meets the target: no warning.
    let own = c.run_estimate.unwrap();
    assert_eq!(own, plain.summary.direction_error.relative_to_peak_q);
    assert!(own <= 0.01 && c.warning().is_none(), "{own}");
    // The true error, against 4n.
    let reference = run(&at(&s, 4 * n)).history;
    let peak = reference.iter().map(|r| r.q.abs()).fold(0.0, f64::max);
    let truth = r
        .history
        .iter()
        .zip(&reference)
        .map(|(a, b)| (a.q - b.q).abs())
        .fold(0.0, f64::max)
        / peak;
    println!(
        "anisotropic fabric: N = {n}, own estimate {own:.4}, true error {truth:.4} of the peak"
    );
    assert!(
        truth <= 0.01,
        "true error {truth} above the target 0.01 at N = {n}"
    );
}

/// The mirror reduction and `cells_per_direction` apply to the run `auto`
/// chose: the proportional path with two cells per orientation, mirrored,
/// is the run at the count chosen; a target met by the pilot keeps its count.
#[test]
fn auto_keeps_the_mirror_and_the_replicas_and_a_loose_target_keeps_the_pilot() {
    let s = scene::from_str_with(
        scene::builtin("proportional").unwrap(),
        &[
            ("fabric.directions".into(), "auto".into()),
            ("fabric.error".into(), "0.02".into()),
            ("fabric.cells_per_direction".into(), "2".into()),
        ],
    )
    .unwrap();
    let r = run(&s);
    let c = r.summary.directions_choice.clone().unwrap();
    assert!(r.summary.mirrored);
    assert_eq!(r.scene.fabric.cells_per_direction, 2);
    assert_eq!(r.history, run(&at(&s, c.directions)).history);
    // A target the pilot meets: the pilot's count.
    let loose = scene::from_str_with(
        scene::builtin("proportional").unwrap(),
        &[
            ("fabric.directions".into(), "auto".into()),
            ("fabric.error".into(), "0.5".into()),
        ],
    )
    .unwrap();
    let c = run(&loose).summary.directions_choice.unwrap();
    assert_eq!(c.directions, PILOT_DIRECTIONS);
    assert!(c.reason.contains("the pilot's own count"), "{}", c.reason);
}

/// When the count chosen is the pilot's own and the pilot ran the whole
/// scene, the pilot is the run: the scene is run once (the progress calls of
/// one run), and its files, rows and tracked cells are those of a run at that
/// count, byte for byte (`summary.json` but for its wall time and the
/// choice).
#[test]
fn a_pilot_at_the_count_chosen_is_the_run() {
    let loose = scene::from_str_with(
        scene::builtin("proportional").unwrap(),
        &[
            ("fabric.directions".into(), "auto".into()),
            ("fabric.error".into(), "0.5".into()),
            ("output.track_orientations_deg".into(), "[45, 90]".into()),
        ],
    )
    .unwrap();
    let tmp = tempfile::tempdir().unwrap();
    let run_in = |s: &Scene, name: &str, keep_rows: bool| {
        let mut calls = 0usize;
        let mut count = |_: &hbond_io::run::Progress<'_>| calls += 1;
        let r = run_scene(
            s,
            RunOptions {
                dir: Some(tmp.path().join(name)),
                keep_rows,
                progress: Some(&mut count),
                ..RunOptions::default()
            },
        )
        .expect("the scene runs");
        (r, calls)
    };
    let (auto, calls) = run_in(&loose, "auto", true);
    let c = auto.summary.directions_choice.clone().unwrap();
    assert_eq!(c.directions, PILOT_DIRECTIONS);
    assert!(c.reason.contains("is the run"), "{}", c.reason);
    assert_eq!(c.run_estimate, Some(c.pilot_estimate));
    let (fixed, once) = run_in(&at(&loose, PILOT_DIRECTIONS), "fixed", true);
    assert_eq!(calls, once, "the scene was run more than once");
    assert!(!auto.cells.is_empty());
    assert_eq!(auto.history, fixed.history);
    assert_eq!(auto.failures, fixed.failures);
    assert_eq!(auto.cells, fixed.cells);
    assert_eq!(auto.scene, fixed.scene);
    for f in ["history.csv", "failures.csv", "cells.csv", "scene.yaml"] {
        let read = |d: &str| std::fs::read(tmp.path().join(d).join(f)).unwrap();
        assert!(read("auto") == read("fixed"), "{f} differs");
    }
    let summary = |d: &str| -> serde_json::Value {
        let t = std::fs::read_to_string(tmp.path().join(d).join("summary.json")).unwrap();
        let mut v: serde_json::Value = serde_json::from_str(&t).unwrap();
        let o = v.as_object_mut().unwrap();
        o.remove("wall_time_s");
        o.remove("directions_choice");
        v
    };
    assert_eq!(summary("auto"), summary("fixed"));
    // Without keep_rows the files are written all the same, and no rows kept.
    let (bare, _) = run_in(&loose, "bare", false);
    assert!(bare.history.is_empty() && bare.cells.is_empty());
    let read = |d: &str| std::fs::read(tmp.path().join(d).join("history.csv")).unwrap();
    assert!(read("bare") == read("fixed"));
}

/// In a sweep each run chooses its own count, and the row records it.
#[test]
fn each_run_of_a_sweep_chooses_its_own_count() {
    let text = "fabric: {directions: auto}\nstages:\n  - {type: isotropic, pressure: 1.0e5, steps: 20}\n  - {type: proportional, lambda: -1.0, axial_strain: 0.02, steps: 100}\n";
    let sweep = Sweep::new(vec![Axis::single(
        "material.bond.strength.shear",
        vec!["3e5".into(), "9e5".into()],
    )])
    .unwrap();
    let scenes = sweep.resolve(text, &[]).unwrap();
    for (c, sc) in sweep.combinations().iter().zip(&scenes) {
        assert!(sc.directions_auto.is_some());
        let (row, result) = run_one(sc, c, RunOptions::default());
        let alone = run(sc).summary.directions_choice.unwrap().directions;
        assert_eq!(row.directions, alone, "{}", c.label);
        assert_eq!(result.unwrap().scene.fabric.directions, alone);
        let fields = row.fields();
        let d = fields.iter().find(|(k, _)| *k == "directions").unwrap();
        assert_eq!(d.1.text(), alone.to_string());
    }
}

/// An interrupted pilot stops the run before it starts: no result.
#[test]
fn an_interrupted_pilot_gives_no_result() {
    use std::sync::atomic::AtomicBool;
    use std::sync::Arc;
    let s = scene::from_str_with(
        scene::builtin("proportional").unwrap(),
        &[("fabric.directions".into(), "auto".into())],
    )
    .unwrap();
    let failure = run_scene(
        &s,
        RunOptions {
            interrupt: Some(Arc::new(AtomicBool::new(true))),
            ..RunOptions::default()
        },
    )
    .unwrap_err();
    assert!(failure.partial.is_none());
    assert!(failure.is_interrupt());
}

/// `fabric.directions: auto` and `fabric.error` survive the resolved
/// scene's YAML and `--set`; the pilot's count holds the place.
#[test]
fn auto_and_its_target_round_trip_and_take_set() {
    let stage = "stages: [{type: isotropic, pressure: 1e5, steps: 1}]\n";
    let s = scene::from_str(&format!(
        "fabric: {{directions: auto, error: 0.02}}\n{stage}"
    ))
    .unwrap();
    assert_eq!(s.directions_auto.unwrap().error, Some(0.02));
    assert_eq!(s.fabric.directions, PILOT_DIRECTIONS);
    let yaml = s.to_yaml();
    assert!(
        yaml.contains("directions: auto") && yaml.contains("error: 0.02"),
        "{yaml}"
    );
    assert_eq!(scene::from_str(&yaml).unwrap(), s);
    // `--set` to auto, and back to a count.
    let text = format!("fabric: {{directions: 180}}\n{stage}");
    let s = scene::from_str_with(&text, &[("fabric.directions".into(), "auto".into())]).unwrap();
    assert_eq!(s.directions_auto.unwrap().error, None);
    let s = scene::from_str_with(
        &format!("fabric: {{directions: auto}}\n{stage}"),
        &[("fabric.directions".into(), "120".into())],
    )
    .unwrap();
    assert!(s.directions_auto.is_none() && s.fabric.directions == 120);
    // A stage of the right kind is still needed to run, not to parse.
    assert!(matches!(s.stages[0], Stage::Isotropic { .. }));
}

/// Bad targets, each refused naming `fabric.error` (or `fabric.directions`),
/// the value and the reason, located in the text or in `--set`.
#[test]
fn bad_targets_are_refused_with_field_value_and_reason() {
    let stage = "stages: [{type: isotropic, pressure: 1e5, steps: 1}]\n";
    let bad =
        |fabric: &str| scene::from_str(&format!("name: x\nfabric: {fabric}\n{stage}")).unwrap_err();
    for (value, shown, why) in [
        ("0", "0 is invalid", "(0, 1)"),
        ("-0.01", "-0.01 is invalid", "(0, 1)"),
        ("1", "1 is invalid", "(0, 1)"),
        ("1.5", "1.5 is invalid", "(0, 1)"),
        (".nan", "NaN is invalid", "(0, 1)"),
        (".inf", "inf is invalid", "(0, 1)"),
        ("abc", "`abc` is not a number", "(0, 1)"),
        ("'0.01'", "`'0.01'` is not a number", "(0, 1)"),
        ("null", "needs a value", "(0, 1)"),
        ("[0.01]", "a list is not a number", "(0, 1)"),
    ] {
        let e = bad(&format!("{{directions: auto, error: {value}}}"));
        assert_eq!(e.path, "fabric.error", "{value}: {e}");
        assert_eq!(e.line, Some(2), "{value}: {e}");
        assert!(
            e.message.contains(shown) && e.message.contains(why),
            "{value}: {e}"
        );
    }
    // `error` with a count of directions: given, left out, or set.
    let e = bad("{directions: 180, error: 0.02}");
    assert_eq!(e.path, "fabric.error");
    assert!(
        e.message
            .contains("0.02 is the target error of `fabric.directions: auto`")
            && e.message.contains("`fabric.directions` is 180"),
        "{e}"
    );
    let e = bad("{error: 0.02}");
    assert!(e.message.contains("left out (so 360)"), "{e}");
    let e = scene::from_str_with(
        &format!("fabric: {{directions: auto, error: 0.02}}\n{stage}"),
        &[("fabric.directions".into(), "360".into())],
    )
    .unwrap_err();
    assert_eq!(e.path, "fabric.error");
    assert!(e.message.contains("`fabric.directions` is 360"), "{e}");
    let e = scene::from_str_with(
        &format!("fabric: {{directions: 90}}\n{stage}"),
        &[("fabric.error".into(), "0.05".into())],
    )
    .unwrap_err();
    assert!(
        e.message.contains("(from `--set fabric.error=0.05`)"),
        "{e}"
    );
    // In a sweep grid, every combination that gives a count with `error`.
    let sweep = Sweep::new(vec![Axis::single(
        "fabric.directions",
        vec!["auto".into(), "180".into()],
    )])
    .unwrap();
    let e = sweep
        .resolve(
            &format!("fabric: {{directions: auto, error: 0.02}}\n{stage}"),
            &[],
        )
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("1 of 2 combinations")
            && e.contains("run 1 (directions=180)")
            && e.contains("fabric.error"),
        "{e}"
    );
    // Not `auto`: the count's own message, which names `auto`.
    let e = bad("{directions: Auto}");
    assert_eq!(e.path, "fabric.directions");
    assert!(e.message.contains("or auto"), "{e}");
    // Twice in one mapping: YAML refuses it.
    assert!(scene::from_str(&format!(
        "fabric:\n  directions: auto\n  directions: 90\n{stage}"
    ))
    .is_err());
    // A material point has no path to pilot on.
    let e = scene::sections_from_str("fabric: {directions: auto}").unwrap_err();
    assert_eq!(e.path, "fabric.directions");
    assert!(e.message.contains("no loading path"), "{e}");
}
