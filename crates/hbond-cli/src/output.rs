//! Output files: `history.csv`, `failures.csv`, `cells.csv`, `summary.json`
//! and the resolved `scene.yaml`.
//!
//! Rows are written with the `csv` crate and flushed after every step, so a
//! killed run leaves a valid prefix. A non-finite value is never written:
//! the writer refuses it with an error naming the file, column, step and
//! cell. Floats are written in Rust's shortest round-trip form, so a value
//! read back is bit-identical to the one computed.

use crate::scene::Scene;
use hbond_core::driver::RunStats;
use hbond_core::record::{CellView, FailureEvent, StepRecord};
use hbond_core::FailureMode;
use serde::{Deserialize, Serialize};
use std::fs::File;
use std::io::{self, Write};
use std::path::{Path, PathBuf};

/// Columns of `history.csv`.
pub const HISTORY_COLUMNS: [&str; 18] = [
    "stage",
    "step",
    "eps11",
    "eps22",
    "eps12",
    "sig11",
    "sig22",
    "sig12",
    "p",
    "q",
    "eps_v",
    "bond_failure_ratio",
    "failed_compression",
    "failed_traction",
    "failed_shear",
    "active_fraction",
    "sliding_fraction",
    "iterations",
];

/// Columns of `failures.csv`.
pub const FAILURE_COLUMNS: [&str; 8] = [
    "stage",
    "step",
    "orientation_deg",
    "contact",
    "mode",
    "eps11",
    "eps22",
    "eps12",
];

/// Columns of `cells.csv`.
pub const CELL_COLUMNS: [&str; 14] = [
    "stage",
    "step",
    "orientation_deg",
    "d1",
    "d2",
    "alpha_deg",
    "fn1",
    "ft1",
    "fn2",
    "contact1",
    "contact2",
    "eps_n",
    "eps_t",
    "collapsed",
];

/// An output error, with the file it concerns.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    /// The file system refused.
    #[error("cannot write {}: {source}", path.display())]
    Io {
        /// The file or directory.
        path: PathBuf,
        /// The cause.
        source: io::Error,
    },
    /// A value to write is NaN or infinite.
    #[error("refusing to write a non-finite value to {file}: column `{column}` = {value} at step {step}{}", cell.map(|c| format!(", cell at {c} deg")).unwrap_or_default())]
    NonFinite {
        /// The file.
        file: &'static str,
        /// The column.
        column: &'static str,
        /// The step.
        step: usize,
        /// The cell orientation, for `cells.csv`.
        cell: Option<f64>,
        /// The value.
        value: f64,
    },
}

fn io_err(path: &Path) -> impl FnOnce(io::Error) -> OutputError + '_ {
    move |source| OutputError::Io {
        path: path.to_path_buf(),
        source,
    }
}

fn csv_err(path: &Path) -> impl Fn(csv::Error) -> OutputError + '_ {
    move |e| OutputError::Io {
        path: path.to_path_buf(),
        source: io::Error::other(e),
    }
}

fn check(
    file: &'static str,
    columns: &[&'static str],
    values: &[(usize, f64)],
    step: usize,
    cell: Option<f64>,
) -> Result<(), OutputError> {
    for &(k, v) in values {
        if !v.is_finite() {
            return Err(OutputError::NonFinite {
                file,
                column: columns[k],
                step,
                cell,
                value: v,
            });
        }
    }
    Ok(())
}

/// A row of `history.csv`.
pub fn history_row(stage: &str, r: &StepRecord) -> Result<Vec<String>, OutputError> {
    let v = [
        r.strain[0],
        r.strain[1],
        r.strain[2],
        r.stress[0],
        r.stress[1],
        r.stress[2],
        r.p,
        r.q,
        r.eps_v,
        r.bond_failure_ratio,
        r.failed[0],
        r.failed[1],
        r.failed[2],
        r.active_fraction,
        r.sliding_fraction,
    ];
    let indexed: Vec<(usize, f64)> = v.iter().enumerate().map(|(i, x)| (i + 2, *x)).collect();
    check("history.csv", &HISTORY_COLUMNS, &indexed, r.step, None)?;
    let mut row = vec![stage.to_string(), r.step.to_string()];
    row.extend(v.iter().map(|x| x.to_string()));
    row.push(r.iterations.to_string());
    Ok(row)
}

/// A row of `failures.csv`.
pub fn failure_row(stage: &str, f: &FailureEvent) -> Result<Vec<String>, OutputError> {
    let v = [
        (2, f.orientation_deg),
        (5, f.strain[0]),
        (6, f.strain[1]),
        (7, f.strain[2]),
    ];
    check(
        "failures.csv",
        &FAILURE_COLUMNS,
        &v,
        f.step,
        Some(f.orientation_deg),
    )?;
    Ok(vec![
        stage.to_string(),
        f.step.to_string(),
        f.orientation_deg.to_string(),
        f.contact.to_string(),
        f.mode.as_str().to_string(),
        f.strain[0].to_string(),
        f.strain[1].to_string(),
        f.strain[2].to_string(),
    ])
}

/// A row of `cells.csv`.
pub fn cell_row(stage: &str, step: usize, c: &CellView) -> Result<Vec<String>, OutputError> {
    let v = [
        c.orientation_deg,
        c.d1,
        c.d2,
        c.alpha_deg,
        c.fn1,
        c.ft1,
        c.fn2,
    ];
    let mut idx: Vec<(usize, f64)> = v.iter().enumerate().map(|(i, x)| (i + 2, *x)).collect();
    idx.push((11, c.eps_n));
    idx.push((12, c.eps_t));
    check(
        "cells.csv",
        &CELL_COLUMNS,
        &idx,
        step,
        Some(c.orientation_deg),
    )?;
    let mut row = vec![stage.to_string(), step.to_string()];
    row.extend(v.iter().map(|x| x.to_string()));
    row.push(c.contact1.as_str().to_string());
    row.push(c.contact2.as_str().to_string());
    row.push(c.eps_n.to_string());
    row.push(c.eps_t.to_string());
    row.push(c.collapsed.to_string());
    Ok(row)
}

/// A tracked cell at one output step.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CellRow {
    /// Stage index.
    pub stage: usize,
    /// Global step.
    pub step: usize,
    /// The cell.
    pub cell: CellView,
}

/// The peak of `q`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Peak {
    /// Peak deviatoric stress \[Pa\].
    pub q: f64,
    /// Axial strain at the peak.
    pub eps11: f64,
    /// Global step of the peak.
    pub step: usize,
}

/// Failure counts by contact and mode.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct FailureCounts {
    /// Bond 1 (the four inclined contacts), by mode.
    pub contact1: ModeCounts,
    /// Bond 2 (the two axial contacts), by mode.
    pub contact2: ModeCounts,
    /// All failure events.
    pub total: usize,
}

/// Counts by failure mode.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ModeCounts {
    /// Compression failures.
    pub compression: usize,
    /// Traction failures.
    pub traction: usize,
    /// Shear failures.
    pub shear: usize,
}

impl FailureCounts {
    fn add(&mut self, f: &FailureEvent) {
        let m = if f.contact == 1 {
            &mut self.contact1
        } else {
            &mut self.contact2
        };
        match f.mode {
            FailureMode::Compression => m.compression += 1,
            FailureMode::Traction => m.traction += 1,
            FailureMode::Shear => m.shear += 1,
        }
        self.total += 1;
    }

    /// Failures of both contacts in `mode`.
    pub fn by_mode(&self, mode: FailureMode) -> usize {
        let f = |m: &ModeCounts| match mode {
            FailureMode::Compression => m.compression,
            FailureMode::Traction => m.traction,
            FailureMode::Shear => m.shear,
        };
        f(&self.contact1) + f(&self.contact2)
    }
}

/// Newton statistics of a run.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct NewtonSummary {
    /// Mean evaluations per stress-controlled step.
    pub mean_iterations: f64,
    /// Most evaluations in one step.
    pub max_iterations: usize,
    /// Step halvings.
    pub cuts: usize,
    /// Relaxation increments after a failure jump.
    pub relaxations: usize,
}

/// `summary.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// Scene name.
    pub name: String,
    /// `completed`, `failed` or `interrupted`.
    pub status: String,
    /// The error message when not completed.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub message: Option<String>,
    /// Peak `q`.
    pub peak: Peak,
    /// Largest tensile axial stress reached, `max(−σ11)` \[Pa\], when positive:
    /// the tensile strength of the specimen in a tension test.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub tensile_strength: Option<f64>,
    /// The last state.
    #[serde(rename = "final")]
    pub final_state: Option<StepRecord>,
    /// Failures by contact and mode.
    pub failures: FailureCounts,
    /// Steps computed.
    pub steps: usize,
    /// Newton statistics.
    pub newton: NewtonSummary,
    /// Wall time of the computation \[s\].
    pub wall_time_s: f64,
    /// Mirror symmetry used (half the cells simulated).
    pub mirrored: bool,
    /// hbond version.
    pub version: String,
    /// The resolved scene.
    pub scene: Scene,
}

/// Everything a run produced, as written to the files.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunResult {
    /// The resolved scene.
    pub scene: Scene,
    /// Stage names, by index.
    pub stage_names: Vec<String>,
    /// Written history rows.
    pub history: Vec<StepRecord>,
    /// Every failure.
    pub failures: Vec<FailureEvent>,
    /// Tracked cells at the written steps.
    pub cells: Vec<CellRow>,
    /// The summary.
    pub summary: Summary,
}

/// Streaming CSV files of one run.
pub struct Files {
    dir: PathBuf,
    history: csv::Writer<File>,
    failures: csv::Writer<File>,
    cells: csv::Writer<File>,
}

impl Files {
    /// Check that `dir` can be written, create it and the three CSV files
    /// with their headers, and write `scene.yaml`.
    pub fn create(dir: &Path, scene: &Scene) -> Result<Files, OutputError> {
        std::fs::create_dir_all(dir).map_err(io_err(dir))?;
        let open = |name: &str, header: &[&str]| -> Result<csv::Writer<File>, OutputError> {
            let p = dir.join(name);
            let f = File::create(&p).map_err(io_err(&p))?;
            let mut w = csv::Writer::from_writer(f);
            w.write_record(header).map_err(csv_err(&p))?;
            w.flush().map_err(io_err(&p))?;
            Ok(w)
        };
        let files = Files {
            history: open("history.csv", &HISTORY_COLUMNS)?,
            failures: open("failures.csv", &FAILURE_COLUMNS)?,
            cells: open("cells.csv", &CELL_COLUMNS)?,
            dir: dir.to_path_buf(),
        };
        let p = dir.join("scene.yaml");
        std::fs::write(&p, scene.to_yaml()).map_err(io_err(&p))?;
        Ok(files)
    }

    /// The output directory.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Append rows and flush.
    pub fn write(
        &mut self,
        history: Option<&[String]>,
        failures: &[Vec<String>],
        cells: &[Vec<String>],
    ) -> Result<(), OutputError> {
        let d = self.dir.clone();
        for row in failures {
            self.failures
                .write_record(row)
                .map_err(csv_err(&d.join("failures.csv")))?;
        }
        for row in cells {
            self.cells
                .write_record(row)
                .map_err(csv_err(&d.join("cells.csv")))?;
        }
        if let Some(h) = history {
            self.history
                .write_record(h)
                .map_err(csv_err(&d.join("history.csv")))?;
        }
        self.failures
            .flush()
            .map_err(io_err(&d.join("failures.csv")))?;
        self.cells.flush().map_err(io_err(&d.join("cells.csv")))?;
        self.history
            .flush()
            .map_err(io_err(&d.join("history.csv")))?;
        Ok(())
    }

    /// Write `summary.json`.
    pub fn write_summary(&self, s: &Summary) -> Result<(), OutputError> {
        write_summary(&self.dir, s)
    }
}

/// Write `summary.json` into `dir`.
pub fn write_summary(dir: &Path, s: &Summary) -> Result<(), OutputError> {
    let p = dir.join("summary.json");
    let text = serde_json::to_string_pretty(s).map_err(|e| OutputError::Io {
        path: p.clone(),
        source: io::Error::other(e),
    })?;
    let mut f = File::create(&p).map_err(io_err(&p))?;
    f.write_all(text.as_bytes()).map_err(io_err(&p))?;
    f.write_all(b"\n").map_err(io_err(&p))?;
    Ok(())
}

/// Write every file of a finished run into `dir`: the same bytes as the
/// streaming writer.
pub fn write_result(dir: &Path, r: &RunResult) -> Result<(), OutputError> {
    let mut files = Files::create(dir, &r.scene)?;
    let name = |i: usize| r.stage_names.get(i).map(String::as_str).unwrap_or("?");
    let (mut fi, mut ci) = (0, 0);
    for h in &r.history {
        let mut frows = Vec::new();
        while fi < r.failures.len() && r.failures[fi].step <= h.step {
            frows.push(failure_row(name(r.failures[fi].stage), &r.failures[fi])?);
            fi += 1;
        }
        let mut crows = Vec::new();
        while ci < r.cells.len() && r.cells[ci].step <= h.step {
            crows.push(cell_row(
                name(r.cells[ci].stage),
                r.cells[ci].step,
                &r.cells[ci].cell,
            )?);
            ci += 1;
        }
        files.write(Some(&history_row(name(h.stage), h)?), &frows, &crows)?;
    }
    let frows: Vec<Vec<String>> = r.failures[fi..]
        .iter()
        .map(|f| failure_row(name(f.stage), f))
        .collect::<Result<_, _>>()?;
    files.write(None, &frows, &[])?;
    files.write_summary(&r.summary)
}

/// The summary of a run from its rows.
pub fn summarize(
    scene: &Scene,
    history: &[StepRecord],
    failures: &[FailureEvent],
    stats: &RunStats,
    wall: f64,
    mirrored: bool,
) -> Summary {
    let mut peak = Peak {
        q: f64::NEG_INFINITY,
        ..Peak::default()
    };
    let mut tension = 0.0f64;
    for h in history {
        if h.q > peak.q {
            peak = Peak {
                q: h.q,
                eps11: h.strain[0],
                step: h.step,
            };
        }
        tension = tension.max(-h.stress[0]);
    }
    if history.is_empty() {
        peak.q = 0.0;
    }
    let mut counts = FailureCounts::default();
    for f in failures {
        counts.add(f);
    }
    Summary {
        name: scene.name.clone(),
        status: "completed".into(),
        message: None,
        peak,
        tensile_strength: (tension > 0.0).then_some(tension),
        final_state: history.last().cloned(),
        failures: counts,
        steps: stats.steps,
        newton: NewtonSummary {
            mean_iterations: stats.mean_iterations(),
            max_iterations: stats.max_iterations,
            cuts: stats.cuts,
            relaxations: stats.relaxations,
        },
        wall_time_s: wall,
        mirrored,
        version: env!("CARGO_PKG_VERSION").into(),
        scene: scene.clone(),
    }
}
