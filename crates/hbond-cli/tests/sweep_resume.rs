//! `hbond sweep -o DIR` on a directory that holds an earlier sweep: refused
//! before anything is written, replaced with `--force` (that sweep's files
//! and run directories only), or resumed with `--resume`, which checks the
//! grid and the scene against `sweep.yaml`, runs only the runs without a
//! finished row and leaves the `sweep.csv` of a sweep never stopped (but
//! for `wall_time_s`).

use crate::util::{header, rows, text, Sandbox};
use std::path::Path;
use std::process::{Child, Stdio};
use std::time::{Duration, Instant};

/// A small bonded biaxial test: three runs of a few milliseconds.
const SMALL: &str = "\
name: small
fabric:
  directions: 90
stages:
  - {name: consolidation, type: isotropic, pressure: 1.0e5, steps: 10}
  - {name: shear, type: biaxial, lateral_stress: 1.0e5, axial_strain: 0.05, steps: 40}
";

/// The grid of the small sweep.
const GRID: &str = "fabric.opening_angle_deg=45,47,50";

/// Runs of about half a second each in release builds.
const SLOW: &str = "\
name: slow
fabric:
  directions: 720
numerics: {symmetry: off}
stages:
  - {name: consolidation, type: isotropic, pressure: 1.0e5, steps: 10}
  - {name: shear, type: biaxial, lateral_stress: 1.0e5, axial_strain: 0.05, steps: 3000}
output: {every: 100}
";

/// The grid of the slow sweep: four runs.
const SLOW_GRID: &str = "material.bond.strength.shear=4e5,6e5,8e5,1e6";

fn column(h: &str, name: &str) -> usize {
    h.split(',')
        .position(|c| c == name)
        .unwrap_or_else(|| panic!("sweep.csv lacks `{name}`: {h}"))
}

/// The rows of a `sweep.csv` text, each without its `wall_time_s`.
fn without_wall_time(csv_text: &str) -> Vec<Vec<String>> {
    let wall = column(header(csv_text), "wall_time_s");
    rows(csv_text)
        .iter()
        .map(|r| {
            r.iter()
                .enumerate()
                .filter(|(i, _)| *i != wall)
                .map(|(_, f)| f.to_string())
                .collect()
        })
        .collect()
}

/// The `wall_time_s` of each row, by run number.
fn wall_times(csv_text: &str) -> Vec<(usize, String)> {
    let h = header(csv_text);
    let (run, wall) = (column(h, "run"), column(h, "wall_time_s"));
    rows(csv_text)
        .iter()
        .map(|r| (r[run].parse().unwrap(), r[wall].to_string()))
        .collect()
}

/// The `dir` column of every row.
fn run_dirs(csv_text: &str) -> Vec<String> {
    let d = column(header(csv_text), "dir");
    rows(csv_text).iter().map(|r| r[d].to_string()).collect()
}

fn small_sweep(s: &Sandbox, extra: &[&str]) -> std::process::Output {
    let mut args = vec!["sweep", "small.yaml", "-o", "sw", "-q", "--set", GRID];
    args.extend(extra);
    s.run(&args)
}

/// The bytes of every file of `dir` (not recursive), by name.
fn files(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut v: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir)
        .unwrap()
        .flatten()
        .filter(|e| e.path().is_file())
        .map(|e| {
            (
                e.file_name().to_string_lossy().into_owned(),
                std::fs::read(e.path()).unwrap(),
            )
        })
        .collect();
    v.sort();
    v
}

#[test]
fn an_earlier_sweep_in_the_directory_is_refused_and_left_alone() {
    let s = Sandbox::new();
    s.write("small.yaml", SMALL);
    let first = small_sweep(&s, &[]);
    assert!(first.status.success(), "{}", text(&first.stderr));
    let before = files(&s.path().join("sw"));
    let run0 = files(&s.path().join("sw/000_opening_angle_deg=45"));
    // The same sweep again, and another one: both refused.
    for grid in [GRID, "fabric.opening_angle_deg=40,60"] {
        let out = s.run(&["sweep", "small.yaml", "-o", "sw", "-q", "--set", grid]);
        assert_eq!(out.status.code(), Some(2), "{grid}");
        let err = text(&out.stderr);
        assert!(
            err.contains("sw holds a sweep (sweep.csv, sweep.yaml, 000_opening_angle_deg=45/"),
            "{err}"
        );
        assert!(
            err.contains("--resume to go on with the sweep, or --force to replace it"),
            "{err}"
        );
        assert!(text(&out.stdout).is_empty());
        assert_eq!(
            files(&s.path().join("sw")),
            before,
            "sweep.csv is untouched"
        );
        assert_eq!(
            files(&s.path().join("sw/000_opening_angle_deg=45")),
            run0,
            "the run directory is untouched"
        );
        assert!(!s.path().join("sw/000_opening_angle_deg=40").exists());
    }
    // A run's output directory is refused as well.
    s.ok(&["run", "small.yaml", "-o", "one", "-q"]);
    let out = s.run(&["sweep", "small.yaml", "-o", "one", "-q", "--set", GRID]);
    assert_eq!(out.status.code(), Some(2));
    let err = text(&out.stderr);
    assert!(
        err.contains("one holds the results of another run (history.csv"),
        "{err}"
    );
    assert!(!s.path().join("one/sweep.csv").exists());
}

#[test]
fn force_replaces_the_earlier_sweep_and_its_runs_only() {
    let s = Sandbox::new();
    s.write("small.yaml", SMALL);
    assert!(small_sweep(&s, &["--plot"]).status.success());
    assert!(s.path().join("sw/sweep_q_eps1.svg").exists());
    s.write("sw/notes.txt", "mine");
    s.write("sw/002_opening_angle_deg=50/notes.txt", "mine too");
    let out = s.run(&[
        "sweep",
        "small.yaml",
        "-o",
        "sw",
        "-q",
        "--force",
        "--set",
        "fabric.opening_angle_deg=40,60",
    ]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let t = s.read("sw/sweep.csv");
    assert_eq!(
        run_dirs(&t),
        ["000_opening_angle_deg=40", "001_opening_angle_deg=60"]
    );
    for gone in [
        "000_opening_angle_deg=45",
        "001_opening_angle_deg=47",
        "sweep_q_eps1.svg",
    ] {
        assert!(!s.path().join("sw").join(gone).exists(), "{gone} is left");
    }
    // The files that were not the sweep's stay, and so does their directory,
    // emptied of the run's files.
    assert_eq!(s.read("sw/notes.txt"), "mine");
    assert_eq!(
        files(&s.path().join("sw/002_opening_angle_deg=50")),
        vec![("notes.txt".to_string(), b"mine too".to_vec())]
    );
    // --force and --resume together are refused by the parser.
    let out = small_sweep(&s, &["--force", "--resume"]);
    assert_eq!(out.status.code(), Some(2));
    let err = text(&out.stderr);
    assert!(
        err.contains("'--force' cannot be used with '--resume'"),
        "{err}"
    );
    assert_eq!(run_dirs(&s.read("sw/sweep.csv")).len(), 2, "nothing ran");
}

#[test]
fn a_truncated_sweep_resumes_running_only_its_missing_runs() {
    let s = Sandbox::new();
    s.write("small.yaml", SMALL);
    // --resume on a new directory starts the sweep.
    let out = small_sweep(&s, &["--resume"]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let full = s.read("sw/sweep.csv");
    assert_eq!(rows(&full).len(), 3);
    let run0 = files(&s.path().join("sw/000_opening_angle_deg=45"));
    // As a sweep killed while writing: two rows in the order they finished
    // (run 2 before run 0), then half of run 1's.
    let lines: Vec<&str> = full.lines().collect();
    let half = &lines[2][..lines[2].len() / 2];
    std::fs::write(
        s.path().join("sw/sweep.csv"),
        format!("{}\n{}\n{}\n{half}", lines[0], lines[3], lines[1]),
    )
    .unwrap();
    let out = s.run(&["sweep", "small.yaml", "-o", "sw", "--resume", "--set", GRID]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    assert!(
        text(&out.stderr)
            .contains("resuming the sweep in sw: 2 of 3 runs finished before, 1 to run"),
        "{}",
        text(&out.stderr)
    );
    assert!(
        text(&out.stdout).contains("(2 runs kept from before, 1 run now)"),
        "{}",
        text(&out.stdout)
    );
    let resumed = s.read("sw/sweep.csv");
    assert_eq!(header(&resumed), header(&full));
    assert_eq!(without_wall_time(&resumed), without_wall_time(&full));
    // Runs 0 and 2 were not run again: their rows are those written, to the
    // wall time, and run 0's files are those of the first sweep.
    let (w0, w1) = (wall_times(&full), wall_times(&resumed));
    assert_eq!(w1[0], w0[0]);
    assert_eq!(w1[2], w0[2]);
    assert_eq!(files(&s.path().join("sw/000_opening_angle_deg=45")), run0);
    // A finished sweep resumed again runs nothing and keeps its rows.
    let out = small_sweep(&s, &["--resume"]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    assert_eq!(s.read("sw/sweep.csv"), resumed);
    // A row whose run directory is not whole (as a sweep of `hbond.sweep`
    // without its runs' files) is run again.
    std::fs::remove_file(s.path().join("sw/001_opening_angle_deg=47/summary.json")).unwrap();
    let out = s.run(&["sweep", "small.yaml", "-o", "sw", "--resume", "--set", GRID]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    assert!(
        text(&out.stderr)
            .contains("resuming the sweep in sw: 2 of 3 runs finished before, 1 to run"),
        "{}",
        text(&out.stderr)
    );
    assert!(s
        .path()
        .join("sw/001_opening_angle_deg=47/summary.json")
        .is_file());
    let again = s.read("sw/sweep.csv");
    assert_eq!(without_wall_time(&again), without_wall_time(&full));
    assert_eq!(wall_times(&again)[0], w0[0]);
    assert_ne!(wall_times(&again)[1], w1[1], "run 1 ran again");
}

#[test]
fn a_resumed_sweep_with_another_grid_or_scene_is_refused_naming_it() {
    let s = Sandbox::new();
    s.write("small.yaml", SMALL);
    assert!(small_sweep(&s, &[]).status.success());
    let before = files(&s.path().join("sw"));
    for (args, expected) in [
        (
            vec!["--set", "fabric.opening_angle_deg=45,47,51"],
            "cannot resume the sweep in sw: `fabric.opening_angle_deg`: the values are 45, 47, 50 \
             there, 45, 47, 51 now",
        ),
        (
            vec!["--set", "material.bond.strength.shear=4e5,8e5"],
            "cannot resume the sweep in sw: the swept keys are `fabric.opening_angle_deg` there, \
             `material.bond.strength.shear` now",
        ),
        (
            vec!["--set", GRID, "--set", "fabric.directions=60"],
            "cannot resume the sweep in sw: the scene differs at `fabric.directions`: 90 there, \
             60 now",
        ),
    ] {
        let mut a = vec!["sweep", "small.yaml", "-o", "sw", "-q", "--resume"];
        a.extend(&args);
        let out = s.run(&a);
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let err = text(&out.stderr);
        assert!(err.contains(expected), "{args:?}: {err}");
        assert_eq!(files(&s.path().join("sw")), before, "{args:?} wrote");
    }
}

/// Waits until `sweep.csv` in `dir` has `n` rows while the sweep still runs.
fn rows_while_running(dir: &Path, child: &mut Child, n: usize) {
    let path = dir.join("sweep.csv");
    let t0 = Instant::now();
    loop {
        let t = std::fs::read_to_string(&path).unwrap_or_default();
        if t.lines().count() > n {
            return;
        }
        assert!(
            child.try_wait().unwrap().is_none(),
            "the sweep ended before {n} rows were seen in sweep.csv"
        );
        assert!(t0.elapsed() < Duration::from_secs(120), "no row written");
        std::thread::sleep(Duration::from_millis(5));
    }
}

#[test]
fn a_killed_sweep_resumed_equals_one_never_stopped() {
    let s = Sandbox::new();
    s.write("slow.yaml", SLOW);
    let args = |dir: &'static str| {
        vec![
            "sweep",
            "slow.yaml",
            "-o",
            dir,
            "-j",
            "1",
            "-q",
            "--set",
            SLOW_GRID,
        ]
    };
    s.ok(&args("whole"));
    let whole = s.read("whole/sweep.csv");
    assert_eq!(rows(&whole).len(), 4);

    let mut child = s
        .cmd(&args("sw"))
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    rows_while_running(&s.path().join("sw"), &mut child, 1);
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    // Its whole lines: a last one without its newline was being written.
    let killed = s.read("sw/sweep.csv");
    let killed = &killed[..killed.rfind('\n').unwrap() + 1];
    let kept = wall_times(killed);
    assert!(!kept.is_empty() && kept.len() < 4, "{killed}");

    let mut a = args("sw");
    a.retain(|x| *x != "-q");
    a.push("--resume");
    let out = s.run(&a);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let expected = format!(
        "resuming the sweep in sw: {} of 4 runs finished before, {} to run",
        kept.len(),
        4 - kept.len()
    );
    assert!(
        text(&out.stderr).contains(&expected),
        "{}",
        text(&out.stderr)
    );
    let resumed = s.read("sw/sweep.csv");
    assert_eq!(header(&resumed), header(&whole));
    assert_eq!(without_wall_time(&resumed), without_wall_time(&whole));
    // The finished runs were not run again.
    let now = wall_times(&resumed);
    for k in &kept {
        assert_eq!(&now[k.0], k, "run {} ran again", k.0);
    }
    // Every run's files are those of the sweep never stopped (the one the
    // kill cut short was run again from its start).
    for d in run_dirs(&whole) {
        for f in ["history.csv", "failures.csv", "scene.yaml"] {
            let (x, y) = (
                std::fs::read(s.path().join("whole").join(&d).join(f)).unwrap(),
                std::fs::read(s.path().join("sw").join(&d).join(f)).unwrap(),
            );
            assert!(x == y, "{d}/{f} differs");
        }
    }
}
