//! Output files: `history.csv`, `failures.csv`, `cells.csv`, `summary.json`
//! and the resolved `scene.yaml`.
//!
//! Rows ([`crate::rows`]) are written with the `csv` crate and flushed after
//! every step, so a killed run leaves a valid prefix. A non-finite value is
//! never written: the writer refuses it with an error naming the file,
//! column, step and cell.

use crate::rows::{CellRow, FailureRow, HistoryRow, Row};
use crate::scene::Scene;
use hbond_core::driver::RunStats;
use hbond_core::record::{FailureEvent, StepRecord};
use hbond_core::FailureMode;
use serde::{Deserialize, Serialize};
use std::fs::File;
use std::io::{self, Write};
use std::path::{Path, PathBuf};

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

/// The extreme of `q`: its largest magnitude, with its sign (negative in an
/// extension test).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Peak {
    /// The deviatoric stress of largest magnitude \[Pa\], with its sign.
    pub q: f64,
    /// The total axial strain at the peak, from the unloaded state.
    pub eps11: f64,
    /// The axial strain at the peak, from the start of its stage (for a
    /// loading stage after a consolidation: from the end of the
    /// consolidation, the strain the figures plot).
    pub eps11_stage: f64,
    /// The stage of the peak.
    pub stage: String,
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
    /// How the run ended.
    pub status: RunStatus,
    /// The error message when not completed.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub message: Option<String>,
    /// The extreme of `q` (largest magnitude, with its sign), and where.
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
    /// Per stage, the first step whose normalised second-order work is ≤ 0
    /// (a step without a change of strain or of stress is not counted);
    /// stages where it stays positive are not listed.
    #[serde(default)]
    pub second_order_work_first_nonpositive: Vec<StageStep>,
    /// The run's own estimate of its discretization error in the
    /// orientations (docs/theory.md §11).
    #[serde(default)]
    pub direction_error: DirectionError,
    /// How `fabric.directions: auto` chose the count of the run
    /// (docs/theory.md §11.1); absent for a count given.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub directions_choice: Option<crate::directions::DirectionsChoice>,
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

/// A step of a stage, with the value found there.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StageStep {
    /// The stage's name.
    pub stage: String,
    /// Global step.
    pub step: usize,
    /// The normalised second-order work of that step.
    pub second_order_work: f64,
}

/// The peak `|q|` at or below this fraction of the peak `|p|` is
/// negligible: the run's `q` is round-off, or nearly so (an isotropic path).
pub const Q_NEGLIGIBLE: f64 = 1e-3;

/// The largest estimated discretization error of `q` over the run
/// (docs/theory.md §11, eqs. (63)–(64)).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct DirectionError {
    /// The largest `q_error` of the history \[Pa\].
    pub max_q_error: f64,
    /// That over the peak `|q|`; 0 when `q` stays negligible (`q_negligible`).
    pub relative_to_peak_q: f64,
    /// `q` stays negligible: its peak `|q|` is at most [`Q_NEGLIGIBLE`] of
    /// the peak `|p|` (an isotropic path, where `q` is round-off). Its error
    /// is then given relative to `p` (`relative_to_peak_p`), as an error
    /// over a `q` of round-off means nothing.
    #[serde(default)]
    pub q_negligible: bool,
    /// The largest `q_error` over the peak `|p|` (0 when `p` stays 0).
    #[serde(default)]
    pub relative_to_peak_p: f64,
    /// The step of the largest `q_error`.
    pub step: usize,
    /// The number of directions that would bring the estimate under 0.5 %
    /// of the peak `|q|`, from the `1/N` rate (eq. (64)); at least the
    /// run's own.
    pub directions_for_half_percent: usize,
    /// Steps whose estimate is marked unreliable (`q_error_reliable`
    /// false, eq. (63a)).
    #[serde(default)]
    pub unreliable_steps: usize,
}

/// How a run ended: the `status` of `summary.json` and of `sweep.csv`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RunStatus {
    /// Every stage ran to its end.
    Completed,
    /// A stage could not be held; the results up to there are kept.
    Failed,
    /// Stopped by the user (Ctrl-C); the results up to there are kept.
    Interrupted,
}

impl RunStatus {
    /// `completed`, `failed` or `interrupted`.
    pub fn as_str(self) -> &'static str {
        match self {
            RunStatus::Completed => "completed",
            RunStatus::Failed => "failed",
            RunStatus::Interrupted => "interrupted",
        }
    }
}

impl std::fmt::Display for RunStatus {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// Everything a run produced, as written to the files.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunResult {
    /// The resolved scene.
    pub scene: Scene,
    /// The rows of `history.csv`.
    pub history: Vec<HistoryRow>,
    /// The rows of `failures.csv`.
    pub failures: Vec<FailureRow>,
    /// The rows of `cells.csv`.
    pub cells: Vec<CellRow>,
    /// The summary.
    pub summary: Summary,
}

/// One streaming CSV file.
struct Sink<R> {
    path: PathBuf,
    writer: csv::Writer<File>,
    row: std::marker::PhantomData<R>,
}

impl<R: Row> Sink<R> {
    fn create(dir: &Path) -> Result<Self, OutputError> {
        let path = dir.join(R::FILE);
        let f = File::create(&path).map_err(io_err(&path))?;
        let mut writer = csv::Writer::from_writer(f);
        writer.write_record(R::COLUMNS).map_err(csv_err(&path))?;
        writer.flush().map_err(io_err(&path))?;
        Ok(Sink {
            path,
            writer,
            row: std::marker::PhantomData,
        })
    }

    /// Reopen the file of an interrupted run, cut back to its first `len`
    /// bytes (what a checkpoint recorded), to append to it.
    fn reopen(dir: &Path, len: u64) -> Result<Self, OutputError> {
        let path = dir.join(R::FILE);
        let mut f = std::fs::OpenOptions::new()
            .write(true)
            .open(&path)
            .map_err(io_err(&path))?;
        let have = f.metadata().map_err(io_err(&path))?.len();
        if have < len {
            return Err(OutputError::Io {
                source: io::Error::other(format!(
                    "it has {have} bytes, fewer than the {len} the checkpoint recorded: \
                     it was changed after the checkpoint"
                )),
                path,
            });
        }
        f.set_len(len).map_err(io_err(&path))?;
        std::io::Seek::seek(&mut f, std::io::SeekFrom::End(0)).map_err(io_err(&path))?;
        Ok(Sink {
            writer: csv::Writer::from_writer(f),
            path,
            row: std::marker::PhantomData,
        })
    }

    /// Bytes written so far (everything is flushed after every step).
    fn len(&self) -> Result<u64, OutputError> {
        self.writer
            .get_ref()
            .metadata()
            .map(|m| m.len())
            .map_err(io_err(&self.path))
    }

    fn write(&mut self, rows: &[R]) -> Result<(), OutputError> {
        for r in rows {
            self.writer
                .write_record(r.record()?)
                .map_err(csv_err(&self.path))?;
        }
        Ok(())
    }

    fn flush(&mut self) -> Result<(), OutputError> {
        self.writer.flush().map_err(io_err(&self.path))
    }
}

/// Streaming CSV files of one run.
pub struct Files {
    dir: PathBuf,
    history: Sink<HistoryRow>,
    failures: Sink<FailureRow>,
    cells: Sink<CellRow>,
}

impl Files {
    /// Check that `dir` can be written, create it and the three CSV files
    /// with their headers, and write `scene.yaml`.
    pub fn create(dir: &Path, scene: &Scene) -> Result<Files, OutputError> {
        std::fs::create_dir_all(dir).map_err(io_err(dir))?;
        let files = Files {
            history: Sink::create(dir)?,
            failures: Sink::create(dir)?,
            cells: Sink::create(dir)?,
            dir: dir.to_path_buf(),
        };
        let p = dir.join("scene.yaml");
        std::fs::write(&p, scene.to_yaml()).map_err(io_err(&p))?;
        Ok(files)
    }

    /// Reopen the three CSV files of an interrupted run in `dir`, each cut
    /// back to the length a checkpoint recorded (history, failures, cells),
    /// to go on appending.
    pub fn reopen(dir: &Path, lengths: [u64; 3]) -> Result<Files, OutputError> {
        Ok(Files {
            history: Sink::reopen(dir, lengths[0])?,
            failures: Sink::reopen(dir, lengths[1])?,
            cells: Sink::reopen(dir, lengths[2])?,
            dir: dir.to_path_buf(),
        })
    }

    /// The lengths of the three CSV files (history, failures, cells).
    pub fn lengths(&self) -> Result<[u64; 3], OutputError> {
        Ok([self.history.len()?, self.failures.len()?, self.cells.len()?])
    }

    /// The output directory.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Append rows and flush. Every row is checked before any is written,
    /// so a refused value leaves the files as they were.
    pub fn write(
        &mut self,
        history: Option<&HistoryRow>,
        failures: &[FailureRow],
        cells: &[CellRow],
    ) -> Result<(), OutputError> {
        if let Some(h) = history {
            h.record()?;
        }
        for r in failures {
            r.record()?;
        }
        for r in cells {
            r.record()?;
        }
        self.failures.write(failures)?;
        self.cells.write(cells)?;
        if let Some(h) = history {
            self.history.write(std::slice::from_ref(h))?;
        }
        self.failures.flush()?;
        self.cells.flush()?;
        self.history.flush()
    }

    /// Write `summary.json`.
    pub fn write_summary(&self, s: &Summary) -> Result<(), OutputError> {
        write_summary(&self.dir, s)
    }
}

/// Write the rows of one file (`R::FILE`) into `dir`, created if need be,
/// every row checked before any is written; returns the file's path.
pub fn write_rows<R: Row>(dir: &Path, rows: &[R]) -> Result<PathBuf, OutputError> {
    for r in rows {
        r.record()?;
    }
    std::fs::create_dir_all(dir).map_err(io_err(dir))?;
    let mut sink = Sink::<R>::create(dir)?;
    sink.write(rows)?;
    sink.flush()?;
    Ok(sink.path)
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
    let (mut fi, mut ci) = (0, 0);
    for h in &r.history {
        let f0 = fi;
        while fi < r.failures.len() && r.failures[fi].step <= h.step {
            fi += 1;
        }
        let c0 = ci;
        while ci < r.cells.len() && r.cells[ci].step <= h.step {
            ci += 1;
        }
        files.write(Some(h), &r.failures[f0..fi], &r.cells[c0..ci])?;
    }
    files.write(None, &r.failures[fi..], &[])?;
    files.write_summary(&r.summary)
}

/// The files a run writes into its directory.
pub const RESULT_FILES: [&str; 6] = [
    "history.csv",
    "failures.csv",
    "cells.csv",
    "summary.json",
    "scene.yaml",
    crate::run::CHECKPOINT_FILE,
];

/// The result files of a run that `dir` already holds.
pub fn existing_results(dir: &Path) -> Vec<&'static str> {
    RESULT_FILES
        .iter()
        .copied()
        .filter(|f| dir.join(f).exists())
        .collect()
}

/// Remove the files of `names` from `dir` (those that exist); nothing else
/// is touched.
pub fn remove_files<'a>(
    dir: &Path,
    names: impl IntoIterator<Item = &'a str>,
) -> Result<(), OutputError> {
    for n in names {
        let p = dir.join(n);
        match std::fs::remove_file(&p) {
            Ok(()) => {}
            Err(e) if e.kind() == io::ErrorKind::NotFound => {}
            Err(e) => return Err(io_err(&p)(e)),
        }
    }
    Ok(())
}

/// The files of a run directory, read back.
#[derive(Clone, Debug, PartialEq)]
pub struct RunFiles {
    /// `history.csv`.
    pub history: Vec<HistoryRow>,
    /// `failures.csv`.
    pub failures: Vec<FailureRow>,
    /// `cells.csv` (empty when the file is missing: no tracked cell).
    pub cells: Vec<CellRow>,
}

/// Read the CSV files of a run directory.
pub fn read_run(dir: &Path) -> Result<RunFiles, crate::rows::ReadError> {
    let cells = dir.join(CellRow::FILE);
    Ok(RunFiles {
        history: crate::rows::read(&dir.join(HistoryRow::FILE))?,
        failures: crate::rows::read(&dir.join(FailureRow::FILE))?,
        cells: if cells.exists() {
            crate::rows::read(&cells)?
        } else {
            Vec::new()
        },
    })
}

/// The figures of `summary.json` that accumulate over the steps: the peak,
/// the tensile strength, the last state and the failure counts. It keeps
/// no history, so its memory does not grow with the number of steps.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct Tally {
    peak: Option<Peak>,
    tension: f64,
    last: Option<StepRecord>,
    counts: FailureCounts,
    nonpositive: Vec<StageStep>,
    /// The stage index of the last entry of `nonpositive`.
    nonpositive_stage: Option<usize>,
    /// The largest `q_error` and its step.
    max_q_error: (f64, usize),
    /// Steps whose `q_error` is marked unreliable.
    unreliable: usize,
    /// The peak `|p|` \[Pa\], the stress level that says whether `q` is negligible.
    #[serde(default)]
    max_p: f64,
}

impl Tally {
    /// Count one step and its failures; `row` is its history row.
    pub fn add(&mut self, r: &StepRecord, row: &HistoryRow, failures: &[FailureEvent]) {
        if self.peak.as_ref().is_none_or(|p| r.q.abs() > p.q.abs()) {
            self.peak = Some(Peak {
                q: r.q,
                eps11: r.strain[0],
                eps11_stage: row.eps11_stage,
                stage: row.stage.clone(),
                step: r.step,
            });
        }
        self.tension = self.tension.max(-r.stress[0]);
        self.max_p = self.max_p.max(r.p.abs());
        if r.q_error > self.max_q_error.0 {
            self.max_q_error = (r.q_error, r.step);
        }
        if !row.q_error_reliable {
            self.unreliable += 1;
        }
        if let Some(prev) = &self.last {
            let moved = |a: &[f64; 3], b: &[f64; 3]| a != b;
            let first_in_stage = self.nonpositive_stage != Some(r.stage);
            if r.second_order_work <= 0.0
                && moved(&r.stress, &prev.stress)
                && moved(&r.strain, &prev.strain)
                && first_in_stage
            {
                self.nonpositive.push(StageStep {
                    stage: row.stage.clone(),
                    step: r.step,
                    second_order_work: r.second_order_work,
                });
                self.nonpositive_stage = Some(r.stage);
            }
        }
        self.last = Some(r.clone());
        for f in failures {
            self.counts.add(f);
        }
    }

    /// The direction error of the run counted, with `n` directions.
    fn direction_error(&self, n: usize) -> DirectionError {
        let (max, step) = self.max_q_error;
        let peak = self.peak.as_ref().map_or(0.0, |p| p.q.abs());
        let q_negligible = peak <= Q_NEGLIGIBLE * self.max_p;
        let relative = if peak > 0.0 && !q_negligible {
            max / peak
        } else {
            0.0
        };
        DirectionError {
            max_q_error: max,
            relative_to_peak_q: relative,
            q_negligible,
            relative_to_peak_p: if self.max_p > 0.0 {
                max / self.max_p
            } else {
                0.0
            },
            step,
            directions_for_half_percent: ((n as f64 * relative / 0.005).ceil() as usize).max(n),
            unreliable_steps: self.unreliable,
        }
    }

    /// Failures counted so far.
    pub fn failures(&self) -> usize {
        self.counts.total
    }

    /// The last step counted.
    pub fn last(&self) -> Option<&StepRecord> {
        self.last.as_ref()
    }

    /// The summary of the run counted.
    pub fn summary(&self, scene: &Scene, stats: &RunStats, wall: f64, mirrored: bool) -> Summary {
        Summary {
            name: scene.name.clone(),
            status: RunStatus::Completed,
            message: None,
            peak: self.peak.clone().unwrap_or_default(),
            tensile_strength: (self.tension > 0.0).then_some(self.tension),
            final_state: self.last.clone(),
            failures: self.counts.clone(),
            second_order_work_first_nonpositive: self.nonpositive.clone(),
            direction_error: self.direction_error(scene.fabric.directions),
            directions_choice: None,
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
}
