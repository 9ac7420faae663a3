//! Never NaN, never lost (issue 7): the writers refuse a non-finite value
//! with an error naming the file, column, step and cell, and never write
//! it; results stream to disk, so a run killed with SIGKILL leaves a
//! `history.csv` that parses and ends on a complete row.

use hbond_core::params::*;
use hbond_core::record::{CellView, FailureEvent, StepRecord};
use hbond_core::{ContactState, FailureMode, Model};
use hbond_io::output::{Files, OutputError};
use hbond_io::rows::{CellRow, FailureRow, HistoryRow, Row};
use hbond_io::scene;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn history_row(stage: &str, r: &StepRecord) -> Result<Vec<String>, OutputError> {
    HistoryRow::new(stage, r).record()
}

fn cell_row(stage: &str, step: usize, c: &CellView) -> Result<Vec<String>, OutputError> {
    CellRow::new(stage, step, c).record()
}

fn failure_row(stage: &str, f: &FailureEvent) -> Result<Vec<String>, OutputError> {
    FailureRow::new(stage, f).record()
}

fn temp_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("hbond-never-lost-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A real record and cell of a small model.
fn real_state() -> (StepRecord, CellView) {
    let stages = [Stage::Isotropic {
        name: None,
        steps: 2,
        pressure: 1e5,
    }];
    let fabric = Fabric {
        directions: 36,
        ..Fabric::default()
    };
    let mut model =
        Model::for_stages(Material::default(), fabric, Numerics::default(), &stages).unwrap();
    model.strain_increment([1e-4, 1e-4, 0.0]).unwrap();
    (model.record(0, 7, 1), model.cell(9))
}

/// Every float column of `history.csv`, poisoned in turn with NaN, +inf and
/// −inf, is refused with the file, that column and the step.
#[test]
fn history_writer_refuses_non_finite_values_naming_the_column_and_step() {
    let (good, _) = real_state();
    assert!(history_row("consolidation", &good).is_ok());
    type Field = fn(&mut StepRecord) -> &mut f64;
    let fields: [(&str, Field); 15] = [
        ("eps11", |r| &mut r.strain[0]),
        ("eps22", |r| &mut r.strain[1]),
        ("eps12", |r| &mut r.strain[2]),
        ("sig11", |r| &mut r.stress[0]),
        ("sig22", |r| &mut r.stress[1]),
        ("sig12", |r| &mut r.stress[2]),
        ("p", |r| &mut r.p),
        ("q", |r| &mut r.q),
        ("eps_v", |r| &mut r.eps_v),
        ("bond_failure_ratio", |r| &mut r.bond_failure_ratio),
        ("failed_compression", |r| &mut r.failed[0]),
        ("failed_traction", |r| &mut r.failed[1]),
        ("failed_shear", |r| &mut r.failed[2]),
        ("active_fraction", |r| &mut r.active_fraction),
        ("sliding_fraction", |r| &mut r.sliding_fraction),
    ];
    for (column, field) in fields {
        assert!(HistoryRow::COLUMNS.contains(&column));
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let mut r = good.clone();
            *field(&mut r) = bad;
            let e = history_row("consolidation", &r).expect_err(column);
            match &e {
                OutputError::NonFinite {
                    file,
                    column: c,
                    step,
                    cell,
                    value,
                } => {
                    assert_eq!(
                        (*file, *c, *step, *cell),
                        ("history.csv", column, 7, None::<f64>)
                    );
                    assert!(value.is_nan() == bad.is_nan() && !value.is_finite());
                }
                other => panic!("{other:?}"),
            }
            let msg = e.to_string();
            assert!(
                msg.contains("history.csv") && msg.contains(&format!("`{column}`")),
                "{msg}"
            );
            assert!(msg.contains("at step 7"), "{msg}");
        }
    }
}

/// `cells.csv` and `failures.csv` name the cell by its orientation.
#[test]
fn cell_and_failure_writers_name_the_cell() {
    let (_, cell) = real_state();
    assert!(cell_row("s", 7, &cell).is_ok());
    let mut c = cell.clone();
    c.ft1 = f64::NAN;
    let e = cell_row("s", 7, &c).unwrap_err();
    let msg = e.to_string();
    assert!(matches!(
        e,
        OutputError::NonFinite {
            file: "cells.csv",
            column: "ft1",
            step: 7,
            cell: Some(_),
            ..
        }
    ));
    assert!(CellRow::COLUMNS.contains(&"ft1"));
    assert!(
        msg.contains("`ft1`") && msg.contains(&format!("cell at {} deg", cell.orientation_deg)),
        "{msg}"
    );
    let mut c = cell;
    c.eps_t = f64::INFINITY;
    assert!(matches!(
        cell_row("s", 3, &c),
        Err(OutputError::NonFinite {
            column: "eps_t",
            step: 3,
            ..
        })
    ));
    let f = FailureEvent {
        stage: 0,
        step: 12,
        orientation_index: 9,
        orientation_deg: 45.0,
        contact: 1,
        mode: FailureMode::Shear,
        strain: [1e-3, f64::NAN, 0.0],
    };
    let msg = failure_row("s", &f).unwrap_err().to_string();
    assert!(
        msg.contains("failures.csv") && msg.contains("`eps22`") && msg.contains("step 12"),
        "{msg}"
    );
    assert!(msg.contains("cell at 45 deg"), "{msg}");
    let _ = ContactState::Open;
}

/// The streaming files never receive a refused row: after a NaN record is
/// refused, `history.csv` holds exactly the rows written before it.
#[test]
fn a_refused_row_never_reaches_the_file() {
    let dir = temp_dir("refused");
    let sc = scene::from_str("stages: [{type: isotropic, pressure: 1.0e5, steps: 2}]\n").unwrap();
    let (good, _) = real_state();
    let mut files = Files::create(&dir, &sc).unwrap();
    files
        .write(Some(&HistoryRow::new("stage1", &good)), &[], &[])
        .unwrap();
    let mut bad = good.clone();
    bad.step = 8;
    bad.q = f64::NAN;
    let refused = files.write(Some(&HistoryRow::new("stage1", &bad)), &[], &[]);
    assert!(matches!(
        refused,
        Err(OutputError::NonFinite {
            column: "q",
            step: 8,
            ..
        })
    ));
    drop(files);
    let text = std::fs::read_to_string(dir.join("history.csv")).unwrap();
    assert_eq!(
        text.lines().count(),
        2,
        "the header and the good row: {text}"
    );
    assert!(
        !text.to_lowercase().contains("nan") && !text.contains("inf"),
        "{text}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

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
    let tmp = temp_dir("sigkill");
    std::fs::write(tmp.join("long.yaml"), LONG).unwrap();
    for (attempt, rows_before_kill) in [5usize, 60, 200].into_iter().enumerate() {
        let out = tmp.join(format!("out{attempt}"));
        let mut child = Command::new(env!("CARGO_BIN_EXE_hbond"))
            .arg("run")
            .arg(tmp.join("long.yaml"))
            .arg("-o")
            .arg(&out)
            .arg("--quiet")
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
    let _ = std::fs::remove_dir_all(&tmp);
}
