//! Never NaN, never lost: the writers refuse a non-finite value with an
//! error naming the file, column, step and cell, and never write it. (That
//! the results stream to disk, so that a run killed with SIGKILL leaves a
//! `history.csv` that parses and ends on a complete row, is tested through
//! the binary, in the tests of hbond-cli.)

use crate::util::{fabric, iso, scene, Sandbox};
use hbond_core::params::*;
use hbond_core::record::{CellView, FailureEvent, StepRecord};
use hbond_core::{ContactState, FailureMode, Model};
use hbond_io::output::{Files, OutputError};
use hbond_io::rows::{CellRow, FailureRow, HistoryRow, Row};

fn history_row(stage: &str, r: &StepRecord) -> Result<Vec<String>, OutputError> {
    HistoryRow::new(stage, r, 0.0).record()
}

fn cell_row(stage: &str, step: usize, c: &CellView) -> Result<Vec<String>, OutputError> {
    CellRow::new(stage, step, c).record()
}

fn failure_row(stage: &str, f: &FailureEvent) -> Result<Vec<String>, OutputError> {
    FailureRow::new(stage, f).record()
}

/// A real record and cell of a small model.
fn real_state() -> (StepRecord, CellView) {
    let stages = [iso(1e5, 2)];
    let mut model = Model::for_stages(
        Material::default(),
        fabric(36),
        Numerics::default(),
        &stages,
    )
    .unwrap();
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
        replica: 0,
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
    let sandbox = Sandbox::new();
    let dir = sandbox.path();
    let sc = scene("stages: [{type: isotropic, pressure: 1.0e5, steps: 2}]\n");
    let (good, _) = real_state();
    let mut files = Files::create(dir, &sc).unwrap();
    files
        .write(Some(&HistoryRow::new("stage1", &good, 0.0)), &[], &[])
        .unwrap();
    let mut bad = good.clone();
    bad.step = 8;
    bad.q = f64::NAN;
    let refused = files.write(Some(&HistoryRow::new("stage1", &bad, 0.0)), &[], &[]);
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
}
