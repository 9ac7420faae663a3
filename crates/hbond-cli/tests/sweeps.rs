//! `hbond sweep`: linked keys, validation of every combination before any
//! run, and `sweep.csv` written as the runs finish.

use crate::util::{header, rows, text, Sandbox};
use std::process::{Child, Stdio};
use std::time::{Duration, Instant};

/// A small bonded biaxial test: fast, with failures in every mode.
const SMALL: &str = "\
name: small
fabric:
  directions: 90
stages:
  - {name: consolidation, type: isotropic, pressure: 1.0e5, steps: 10}
  - {name: shear, type: biaxial, lateral_stress: 1.0e5, axial_strain: 0.05, steps: 40}
";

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

fn column(h: &str, name: &str) -> usize {
    h.split(',')
        .position(|c| c == name)
        .unwrap_or_else(|| panic!("sweep.csv lacks `{name}`: {h}"))
}

#[test]
fn linked_keys_move_together_as_one_axis_of_the_product() {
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
        "--link",
        "stages[0].pressure,stages[1].lateral_stress=1e5,2e5,4e5",
    ]);
    let csv_text = s.read("sw/sweep.csv");
    let h = header(&csv_text);
    let r = rows(&csv_text);
    assert_eq!(r.len(), 6, "2 × 3 runs, not 2 × 3 × 3");
    let (sh, p, l) = (
        column(h, "material.bond.strength.shear"),
        column(h, "stages[0].pressure"),
        column(h, "stages[1].lateral_stress"),
    );
    let got: Vec<(&str, &str, &str)> = r.iter().map(|x| (&x[sh], &x[p], &x[l])).collect();
    assert_eq!(
        got,
        vec![
            ("4e5", "1e5", "1e5"),
            ("4e5", "2e5", "2e5"),
            ("4e5", "4e5", "4e5"),
            ("8e5", "1e5", "1e5"),
            ("8e5", "2e5", "2e5"),
            ("8e5", "4e5", "4e5"),
        ]
    );
    for x in &r {
        assert_eq!(&x[column(h, "status")], "completed", "{x:?}");
        // The run's own scene.yaml has both values.
        let scene = s.read(&format!("sw/{}/scene.yaml", &x[column(h, "dir")]));
        let p: f64 = x[p].parse().unwrap();
        assert!(scene.contains(&format!("pressure: {p:.1}")), "{scene}");
        assert!(
            scene.contains(&format!("lateral_stress: {p:.1}")),
            "{scene}"
        );
    }
    assert!(
        r[1][column(h, "label")].contains("pressure=2e5, lateral_stress=2e5"),
        "{:?}",
        r[1]
    );
}

#[test]
fn a_link_takes_one_value_per_key_with_colons() {
    let s = Sandbox::new();
    s.write("small.yaml", SMALL);
    s.ok(&[
        "sweep",
        "small.yaml",
        "-o",
        "sw",
        "--quiet",
        "--link",
        "stages[0].pressure,stages[1].lateral_stress=1e5:1.5e5,2e5:2.5e5",
    ]);
    let csv_text = s.read("sw/sweep.csv");
    let h = header(&csv_text);
    let r = rows(&csv_text);
    let pairs: Vec<(&str, &str)> = r
        .iter()
        .map(|x| {
            (
                &x[column(h, "stages[0].pressure")],
                &x[column(h, "stages[1].lateral_stress")],
            )
        })
        .collect();
    assert_eq!(pairs, vec![("1e5", "1.5e5"), ("2e5", "2.5e5")]);
    let out = s.run(&["sweep", "small.yaml", "-o", "x", "--link", "a,b=1:2:3"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        text(&out.stderr).contains("3 parts for 2 keys"),
        "{}",
        text(&out.stderr)
    );
}

#[test]
fn every_combination_is_validated_before_any_run() {
    let s = Sandbox::new();
    s.write("small.yaml", SMALL);
    let out = s.run(&[
        "sweep",
        "small.yaml",
        "-o",
        "sw",
        "--set",
        "material.bond.strength.shear=4e5,8e5",
        "--set",
        "fabric.opening_angle_deg=40,95",
    ]);
    assert_eq!(out.status.code(), Some(2), "{}", text(&out.stderr));
    let err = text(&out.stderr);
    assert!(
        err.contains("2 of 4 combinations make an invalid scene; nothing was run"),
        "{err}"
    );
    for run in [
        "run 1 (shear=4e5, opening_angle_deg=95)",
        "run 3 (shear=8e5, opening_angle_deg=95)",
    ] {
        assert!(err.contains(run), "{err}");
    }
    assert!(
        err.contains("`fabric.opening_angle_deg`: 95 is invalid"),
        "{err}"
    );
    assert!(
        !s.path().join("sw").exists(),
        "no run directory, no sweep.csv"
    );
    // A key that is not in the scene is named, with its suggestion.
    let out = s.run(&[
        "sweep",
        "small.yaml",
        "-o",
        "sw",
        "--set",
        "material.bond.strength.shaer=4e5,8e5",
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(text(&out.stderr).contains("shaer"), "{}", text(&out.stderr));
    assert!(!s.path().join("sw").exists());
}

/// Waits until `sweep.csv` has a row while the sweep still runs.
fn first_row_while_running(s: &Sandbox, child: &mut Child) -> String {
    let path = s.path().join("sw/sweep.csv");
    let t0 = Instant::now();
    loop {
        let t = std::fs::read_to_string(&path).unwrap_or_default();
        if t.lines().count() >= 2 {
            return t;
        }
        assert!(
            child.try_wait().unwrap().is_none(),
            "the sweep ended before a row was seen in sweep.csv"
        );
        assert!(t0.elapsed() < Duration::from_secs(120), "no row written");
        std::thread::sleep(Duration::from_millis(10));
    }
}

fn slow_sweep(s: &Sandbox) -> Child {
    s.write("slow.yaml", SLOW);
    s.cmd(&[
        "sweep",
        "slow.yaml",
        "-o",
        "sw",
        "-j",
        "1",
        "--set",
        "material.bond.strength.shear=4e5,5e5,6e5,7e5,8e5,9e5,1e6,1.1e6",
    ])
    .stdout(Stdio::null())
    .stderr(Stdio::piped())
    .spawn()
    .unwrap()
}

#[test]
fn rows_are_in_sweep_csv_as_runs_finish_and_survive_a_kill() {
    let s = Sandbox::new();
    let mut child = slow_sweep(&s);
    let seen = first_row_while_running(&s, &mut child);
    child.kill().unwrap();
    child.wait().unwrap();
    let seen_rows = rows(&seen);
    assert!(!seen_rows.is_empty() && seen_rows.len() < 8);
    assert_eq!(&seen_rows[0][column(header(&seen), "status")], "completed");
    // After SIGKILL, sweep.csv still holds whole rows of finished runs.
    let after = s.read("sw/sweep.csv");
    let kept = rows(&after);
    assert!(kept.len() >= seen_rows.len() && kept.len() < 8, "{after}");
    for r in &kept {
        let dir = &r[column(header(&after), "dir")];
        assert!(s.path().join("sw").join(dir).join("summary.json").exists());
    }
}

#[test]
fn ctrl_c_stops_the_sweep_and_keeps_its_rows_in_run_order() {
    let s = Sandbox::new();
    let mut child = slow_sweep(&s);
    first_row_while_running(&s, &mut child);
    let pid = child.id() as libc::pid_t;
    // SAFETY: `pid` is our own child, which has not been waited for.
    assert_eq!(unsafe { libc::kill(pid, libc::SIGINT) }, 0);
    let out = child.wait_with_output().unwrap();
    assert_eq!(out.status.code(), Some(130), "{}", text(&out.stderr));
    assert!(
        text(&out.stderr).contains("sweep interrupted after"),
        "{}",
        text(&out.stderr)
    );
    let t = s.read("sw/sweep.csv");
    let r = rows(&t);
    assert!(!r.is_empty() && r.len() < 8, "{t}");
    let runs: Vec<usize> = r
        .iter()
        .map(|x| x[column(header(&t), "run")].parse().unwrap())
        .collect();
    assert_eq!(runs, (0..r.len()).collect::<Vec<_>>(), "run order");
    let status = column(header(&t), "status");
    assert!(r[..r.len() - 1].iter().all(|x| &x[status] == "completed"));
    assert!(["completed", "interrupted"].contains(&&r[r.len() - 1][status]));
}
