//! What a new user meets in the first hour: built-in names as scenes,
//! output directories that are never overwritten by surprise, the strain
//! origin, extension and shear stages summarised by what they do, honest
//! figures, whole-number keys, progress in a log, and messages in the
//! scene's terms. Each test pins one of these behaviours.

use crate::util::{rows, text, Sandbox};

/// A quick bonded biaxial test.
const QUICK: &str = "\
name: quick
fabric: {directions: 36}
stages:
  - {name: consolidation, type: isotropic, pressure: 1.0e5, steps: 10}
  - {name: shear, type: biaxial, lateral_stress: 1.0e5, axial_strain: 0.02, steps: 100}
";

fn summary(s: &Sandbox, dir: &str) -> serde_json::Value {
    serde_json::from_str(&s.read(&format!("{dir}/summary.json"))).unwrap()
}

#[test]
fn a_built_in_name_is_a_scene_and_a_file_of_that_name_wins() {
    let s = Sandbox::new();
    s.ok(&[
        "run",
        "proportional",
        "-o",
        "p",
        "--quiet",
        "--set",
        "fabric.directions=18",
    ]);
    assert_eq!(summary(&s, "p")["name"], "proportional");
    // `validate` without a scene checks the default.
    let out = s.ok(&["validate"]);
    assert!(text(&out.stdout).contains("name: paper-biaxial-bonded"));
    // A file called like a built-in scene takes precedence.
    s.write("proportional", &QUICK.replace("name: quick", "name: mine"));
    let out = s.ok(&["validate", "proportional"]);
    assert!(text(&out.stdout).contains("name: mine"));
    let out = s.run(&["run", "no-such-scene"]);
    assert_eq!(out.status.code(), Some(2));
    let err = text(&out.stderr);
    assert!(
        err.contains("no such file") && err.contains("built-in: paper-biaxial-bonded"),
        "{err}"
    );
}

#[test]
fn a_second_run_into_a_results_directory_refuses_without_force() {
    let s = Sandbox::new();
    s.write("quick.yaml", QUICK);
    s.ok(&["run", "quick.yaml", "-o", "out", "--quiet", "--plot"]);
    s.write("out/notes.txt", "mine");
    assert!(s.path().join("out/q_eps1.svg").exists());
    let out = s.run(&["run", "quick.yaml", "-o", "out", "--quiet"]);
    assert_eq!(out.status.code(), Some(2));
    let err = text(&out.stderr);
    assert!(
        err.contains("holds the results of another run") && err.contains("--force"),
        "{err}"
    );
    // --force clears the old results and figures, and nothing else.
    std::fs::write(s.path().join("out/cell_048deg.svg"), "stale").unwrap();
    s.ok(&["run", "quick.yaml", "-o", "out", "--quiet", "--force"]);
    assert!(!s.path().join("out/cell_048deg.svg").exists());
    assert!(!s.path().join("out/q_eps1.svg").exists());
    assert_eq!(s.read("out/notes.txt"), "mine");
    assert_eq!(summary(&s, "out")["status"], "completed");
}

#[test]
fn the_saved_scene_names_the_directory_it_was_run_into() {
    let s = Sandbox::new();
    s.write("quick.yaml", QUICK);
    s.ok(&["run", "quick.yaml", "-o", "first", "--quiet"]);
    assert!(s.read("first/scene.yaml").contains("dir: first"));
    // Running the saved scene again targets its own directory, which
    // holds results: it refuses rather than writing elsewhere.
    let out = s.run(&["run", "first/scene.yaml", "--quiet"]);
    assert_eq!(out.status.code(), Some(2), "{}", text(&out.stderr));
    assert!(!s.path().join("hbond-out").exists());
    s.ok(&["run", "first/scene.yaml", "-o", "second", "--quiet"]);
    assert_eq!(
        s.read("first/history.csv"),
        s.read("second/history.csv"),
        "the same scene gives the same history"
    );
}

#[test]
fn the_history_and_the_summary_give_the_strain_of_the_stage() {
    let s = Sandbox::new();
    s.write("quick.yaml", QUICK);
    let out = s.ok(&["run", "quick.yaml", "-o", "out"]);
    let h = rows(&s.read("out/history.csv"));
    let hdr = csv::Reader::from_reader(s.read("out/history.csv").as_bytes())
        .headers()
        .unwrap()
        .clone();
    let col = |name: &str| hdr.iter().position(|c| c == name).unwrap();
    let (e, es, st) = (col("eps11"), col("eps11_stage"), col("stage"));
    let end_of_consolidation: f64 = h.iter().rfind(|r| &r[st] == "consolidation").unwrap()[e]
        .parse()
        .unwrap();
    for r in h.iter().filter(|r| &r[st] == "shear") {
        let total: f64 = r[e].parse().unwrap();
        let stage: f64 = r[es].parse().unwrap();
        assert!((total - end_of_consolidation - stage).abs() < 1e-15);
    }
    let sm = summary(&s, "out");
    let peak = &sm["peak"];
    assert_eq!(peak["stage"], "shear");
    let (total, stage) = (
        peak["eps11"].as_f64().unwrap(),
        peak["eps11_stage"].as_f64().unwrap(),
    );
    assert!((total - end_of_consolidation - stage).abs() < 1e-15);
    let stdout = text(&out.stdout);
    assert!(
        stdout.contains("from the start of stage `shear`") && stdout.contains("% total"),
        "{stdout}"
    );
    // The figures plot the strain from the end of the consolidation.
    s.ok(&["plot", "out", "--quiet"]);
    let svg = s.read("out/q_eps1.svg");
    assert!(
        svg.contains("from the end of consolidation"),
        "x axis label"
    );
}

#[test]
fn an_extension_test_reports_its_extreme_q_with_its_sign() {
    let s = Sandbox::new();
    s.write(
        "ext.yaml",
        "name: ext\nfabric: {directions: 36}\nstages:\n  - {type: isotropic, pressure: 1.0e5, steps: 10}\n  - {type: biaxial, lateral_stress: 1.0e5, axial_strain: -0.03, steps: 100}\n",
    );
    let out = s.ok(&["run", "ext.yaml", "-o", "out"]);
    let q = summary(&s, "out")["peak"]["q"].as_f64().unwrap();
    assert!(q < -1e4, "the extreme of q is negative: {q}");
    let stdout = text(&out.stdout);
    assert!(
        stdout.contains("extreme q") && stdout.contains(" -"),
        "{stdout}"
    );
}

#[test]
fn a_shear_stage_gets_a_shear_figure_and_no_noise_axis() {
    let s = Sandbox::new();
    s.write(
        "shear.yaml",
        "name: shear\nfabric: {directions: 36}\nstages:\n  - {type: isotropic, pressure: 1.0e5, steps: 10}\n  - {type: general, steps: 100, e11: {strain: 0.0}, e22: {strain: 0.0}, e12: {strain: 0.01}}\n",
    );
    s.ok(&["run", "shear.yaml", "-o", "out", "--quiet", "--plot"]);
    let fig = s.read("out/sigma12_eps12.svg");
    assert!(fig.contains("Shear stress against shear strain"));
    // q stays at rounding level: the axis is not a scale of noise, every
    // tick is not labelled "0".
    let q = s.read("out/q_eps1.svg");
    let zeros = q.matches(">0<").count();
    assert!(zeros <= 1, "{zeros} tick labels read 0");
}

#[test]
fn the_first_failure_line_is_the_first_in_the_loading() {
    // Shear back and forth: the first failures happen on the way out, at a
    // positive ε11, and later ones at a smaller ε11.
    let s = Sandbox::new();
    s.write(
        "cycle.yaml",
        "name: cycle\nfabric: {directions: 36}\nstages:\n  - {type: isotropic, pressure: 1.0e5, steps: 10}\n  - {name: out, type: biaxial, lateral_stress: 1.0e5, axial_strain: 0.012, steps: 60}\n  - {name: back, type: biaxial, lateral_stress: 1.0e5, axial_strain: -0.03, steps: 150}\n",
    );
    s.ok(&["run", "cycle.yaml", "-o", "out", "--quiet", "--plot"]);
    let f = rows(&s.read("out/failures.csv"));
    let eps11 = crate::util::column::<hbond_io::rows::FailureRow>("eps11");
    let first_step = f
        .iter()
        .map(|r| r[1].parse::<usize>().unwrap())
        .min()
        .unwrap();
    let min_e: f64 = f
        .iter()
        .map(|r| r[eps11].parse::<f64>().unwrap())
        .fold(f64::INFINITY, f64::min);
    let first_e: f64 = f
        .iter()
        .filter(|r| r[1].parse::<usize>().unwrap() == first_step)
        .map(|r| r[eps11].parse::<f64>().unwrap())
        .fold(f64::INFINITY, f64::min);
    assert!(
        min_e < first_e,
        "the test needs a later failure at a smaller ε11"
    );
    let svg = s.read("out/failure_map.svg");
    let history = s.read("out/history.csv");
    let e11 = crate::util::header(&history)
        .split(',')
        .position(|c| c == "eps11")
        .unwrap();
    let origin: f64 = rows(&history).iter().rfind(|r| r[0] == *"stage1").unwrap()[e11]
        .parse()
        .unwrap();
    let label = format!("{:.2} %)", 100.0 * (first_e - origin));
    assert!(svg.contains(&label), "a first-failure line at {label}");
}

#[test]
fn the_failure_figure_has_one_unit_in_both_panels() {
    let s = Sandbox::new();
    s.write("quick.yaml", QUICK);
    s.ok(&["run", "quick.yaml", "-o", "out", "--quiet", "--plot"]);
    let svg = s.read("out/bond_failure.svg");
    assert!(
        svg.contains("% of all bonds per % of ε1"),
        "the rate is in % per %"
    );
}

#[test]
fn whole_numbers_written_as_floats_are_accepted_and_ranges_are_named() {
    let s = Sandbox::new();
    s.write(
        "quick.yaml",
        &QUICK.replace("directions: 36", "directions: 36.0"),
    );
    let out = s.ok(&["validate", "quick.yaml", "--set", "stages[1].steps=1e3"]);
    let t = text(&out.stdout);
    assert!(
        t.contains("directions: 36") && t.contains("steps: 1000"),
        "{t}"
    );
    let out = s.run(&["validate", "quick.yaml", "--set", "fabric.directions=1"]);
    let err = text(&out.stderr);
    assert!(err.contains("(from `--set fabric.directions=1`)"), "{err}");
    let out = s.run(&["validate", "quick.yaml", "--set", "stages[1].steps=0"]);
    assert!(text(&out.stderr).contains("at least 1 step"));
    let out = s.run(&["validate", "quick.yaml", "--set", "stages[1].steps=2.5"]);
    let err = text(&out.stderr);
    assert!(
        err.contains("expected a whole number in [1, 100000000]"),
        "{err}"
    );
    s.write("bad.yaml", "name:\nmaterial: 3\nstages: []\n");
    let err = text(&s.run(&["validate", "bad.yaml"]).stderr);
    assert!(
        err.contains("`name`") && err.contains("needs a value"),
        "{err}"
    );
    assert!(
        !err.contains("unit value") && !err.contains("struct"),
        "{err}"
    );
    s.write(
        "kpa.yaml",
        "stages: [{type: isotropic, pressure: 100 kPa, steps: 10}]\n",
    );
    let err = text(&s.run(&["validate", "kpa.yaml"]).stderr);
    assert!(err.contains("plain numbers in SI units"), "{err}");
}

#[test]
fn absurd_run_sizes_are_refused_or_announced() {
    let s = Sandbox::new();
    s.write(
        "huge.yaml",
        "stages: [{type: isotropic, pressure: 1.0e5, steps: 1000000000000}]\n",
    );
    let out = s.run(&["validate", "huge.yaml"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(text(&out.stderr).contains("at most 100000000 steps per stage"));
    // A run whose output is estimated above 1 GB is refused without
    // --yes; with it, it says so before it starts (interrupted at once here).
    s.write(
        "large.yaml",
        "fabric: {directions: 3600}\nstages: [{type: isotropic, pressure: 1.0e5, steps: 50000000}]\n",
    );
    let refused = s.run(&["run", "large.yaml", "-o", "out"]);
    assert_eq!(refused.status.code(), Some(2));
    assert!(
        text(&refused.stderr).contains("or give --yes"),
        "{}",
        text(&refused.stderr)
    );
    let mut child = s
        .cmd(&["run", "large.yaml", "-o", "out", "--yes"])
        .stderr(std::process::Stdio::piped())
        .stdout(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let mut err = String::new();
    let mut stderr = child.stderr.take().unwrap();
    let t0 = std::time::Instant::now();
    let mut buf = [0u8; 512];
    while !err.contains('\n') && t0.elapsed() < std::time::Duration::from_secs(30) {
        use std::io::Read;
        match stderr.read(&mut buf) {
            Ok(0) | Err(_) => break,
            Ok(n) => err.push_str(&String::from_utf8_lossy(&buf[..n])),
        }
    }
    let _ = child.kill();
    let _ = child.wait();
    assert!(err.contains("this run is large"), "{err}");
}

#[test]
fn without_a_terminal_progress_goes_to_the_log_in_lines() {
    let s = Sandbox::new();
    s.write("quick.yaml", QUICK);
    let out = s
        .cmd(&["run", "quick.yaml", "-o", "out"])
        .env("HBOND_PROGRESS_SECONDS", "0")
        .output()
        .unwrap();
    assert!(out.status.success());
    let err = text(&out.stderr);
    assert!(
        err.lines()
            .any(|l| l.starts_with("hbond: step ") && l.contains('%')),
        "{err}"
    );
    let quiet = s.ok(&["run", "quick.yaml", "-o", "quiet", "--quiet"]);
    assert!(text(&quiet.stderr).is_empty());
}

#[test]
fn plot_names_a_missing_directory_and_defaults_to_the_default_run() {
    let s = Sandbox::new();
    let out = s.run(&["plot", "nowhere"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(text(&out.stderr).contains("nowhere does not exist"));
    let out = s.run(&["plot"]);
    assert!(
        text(&out.stderr).contains("hbond-out/paper-biaxial-bonded does not exist"),
        "{}",
        text(&out.stderr)
    );
}

#[test]
fn example_lists_each_description_whole() {
    let s = Sandbox::new();
    let out = text(&s.ok(&["example"]).stdout);
    let line = out
        .lines()
        .find(|l| l.starts_with("paper-biaxial-bonded"))
        .unwrap();
    assert!(
        line.contains("lateral stress") && !line.ends_with("Fig. 9):"),
        "{line}"
    );
}

#[test]
fn a_stage_that_cannot_be_held_prints_zeros_as_zero() {
    let s = Sandbox::new();
    s.write(
        "lost.yaml",
        "name: lost\nfabric: {directions: 36, opening_angle_deg: 40}\nmaterial: {particle_stiffness: {normal: 2.0e8, tangential: 1.0e8}, bond: {stiffness: {normal: 2.0e8, tangential: 1.0e8}}}\nstages:\n  - {type: isotropic, pressure: 1.0e5, steps: 20}\n  - {type: biaxial, lateral_stress: -5.0e4, axial_strain: 0.05, steps: 200}\n",
    );
    let out = s.run(&["run", "lost.yaml", "-o", "out", "--quiet"]);
    assert_eq!(out.status.code(), Some(2));
    let err = text(&out.stderr);
    assert!(err.contains("eps12 = 0)"), "{err}");
    assert!(!err.contains("0.000000e0"), "{err}");
}
