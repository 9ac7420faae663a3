//! Never lost: the results stream to disk, so a run of the binary killed
//! with SIGKILL leaves a `history.csv` (and the other streams) that parses
//! and ends on a complete row. (The writers' refusal of non-finite values
//! is tested in the tests of hbond-io.)

use crate::util::Sandbox;
use std::path::Path;
use std::process::Stdio;
use std::time::{Duration, Instant};

/// A scene that runs for minutes, writing a row per step.
const LONG: &str = "name: long\n\
    fabric: {directions: 360}\n\
    output: {track_orientations_deg: [45, 90]}\n\
    stages:\n  - {name: consolidation, type: isotropic, pressure: 1.0e5, steps: 50}\n\
    \x20 - {name: shear, type: biaxial, lateral_stress: 1.0e5, axial_strain: 0.2, steps: 2000000}\n";

/// Check that a CSV file parses, every row has the header's width and every
/// numeric column parses, and that it ends on a complete row (a newline).
fn check_complete(path: &Path, numeric_from: usize) -> usize {
    let text = std::fs::read_to_string(path).unwrap();
    assert!(text.ends_with('\n'), "{}: ends mid-row", path.display());
    let mut r = csv::ReaderBuilder::new().from_path(path).unwrap();
    let width = r.headers().unwrap().len();
    let mut n = 0;
    for rec in r.records() {
        let rec = rec.unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        assert_eq!(
            rec.len(),
            width,
            "{}: row {n} is incomplete",
            path.display()
        );
        for (k, v) in rec.iter().enumerate().skip(numeric_from) {
            if v != "true" && v != "false" && !v.chars().all(char::is_alphabetic) {
                let x: f64 = v
                    .parse()
                    .unwrap_or_else(|_| panic!("{}: row {n}, column {k}: `{v}`", path.display()));
                assert!(x.is_finite());
            }
        }
        n += 1;
    }
    n
}

/// SIGKILL in the middle of a run: `history.csv` (and the other streams)
/// parse, and end on a complete row, whatever the instant of the kill.
#[test]
fn sigkill_mid_run_leaves_complete_rows() {
    let tmp = Sandbox::new();
    tmp.write("long.yaml", LONG);
    for (attempt, rows_before_kill) in [5usize, 60, 200].into_iter().enumerate() {
        let name = format!("out{attempt}");
        let out = tmp.path().join(&name);
        let mut child = tmp
            // --yes: were it to finish, its output would be over the 1 GB
            // that a run without it is refused above.
            .cmd(&["run", "long.yaml", "-o", &name, "--quiet", "--yes"])
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        let history = out.join("history.csv");
        let t = Instant::now();
        loop {
            let lines = std::fs::read_to_string(&history)
                .map(|t| t.lines().count())
                .unwrap_or(0);
            if lines > rows_before_kill {
                break;
            }
            assert!(
                child.try_wait().unwrap().is_none(),
                "the run ended before the kill"
            );
            assert!(t.elapsed() < Duration::from_secs(60), "no progress");
            std::thread::sleep(Duration::from_millis(2));
        }
        child.kill().unwrap(); // SIGKILL on Unix
        let status = child.wait().unwrap();
        assert!(!status.success());
        let rows = check_complete(&history, 1);
        assert!(rows >= rows_before_kill, "{rows} rows");
        check_complete(&out.join("failures.csv"), 1);
        check_complete(&out.join("cells.csv"), 1);
        assert!(
            !out.join("summary.json").exists(),
            "a killed run writes no summary"
        );
    }
}
