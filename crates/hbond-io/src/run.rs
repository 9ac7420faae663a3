//! Running a scene: the model, the driver, the streaming files and the summary.

use crate::output::{Files, OutputError, RunResult, RunStatus, Tally};
use crate::rows::{CellRow, FailureRow, HistoryRow};
use crate::scene::{Scene, SceneError};
use hbond_core::driver::{Driver, Observer};
use hbond_core::record::{FailureEvent, StepRecord};
use hbond_core::{HbondError, Model};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Instant;

/// Any error of a run.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// The scene is invalid.
    #[error("invalid scene: {0}")]
    Scene(#[from] SceneError),
    /// An output file could not be written.
    #[error(transparent)]
    Output(#[from] OutputError),
    /// The model stopped (a stage could not be held, or an interruption).
    #[error(transparent)]
    Model(HbondError),
}

impl RunError {
    /// True for an interruption (Ctrl-C).
    pub fn is_interrupt(&self) -> bool {
        matches!(self, RunError::Model(HbondError::Interrupted { .. }))
    }
}

/// Progress of a run, reported after every step.
#[derive(Debug)]
pub struct Progress<'a> {
    /// Name of the stage.
    pub stage: &'a str,
    /// Global step.
    pub step: usize,
    /// Total steps of the scene.
    pub total_steps: usize,
    /// The step's record.
    pub record: &'a StepRecord,
    /// Bond failures so far.
    pub failures: usize,
}

/// How to run a scene.
#[derive(Default)]
pub struct RunOptions<'a> {
    /// Stream the files into this directory (none: no files).
    pub dir: Option<PathBuf>,
    /// Keep the written rows in memory, in the returned [`RunResult`]
    /// (the Python API does; the CLI, which has them in its files, does not,
    /// so that its memory does not grow with the length of the run).
    pub keep_rows: bool,
    /// Called after every step.
    pub progress: Option<&'a mut dyn FnMut(&Progress<'_>)>,
    /// Set to stop after the current step.
    pub interrupt: Option<Arc<AtomicBool>>,
}

struct Session<'a, 'b> {
    files: Option<Files>,
    names: Vec<String>,
    stage_end: Vec<usize>,
    tracked: Vec<usize>,
    every: usize,
    total: usize,
    keep: bool,
    /// The step of the last history row written.
    last_written: Option<usize>,
    /// The stage of the last step, and ε11 at its start.
    stage: usize,
    stage_origin: f64,
    /// ε11 of the last step.
    last_eps11: f64,
    history: Vec<HistoryRow>,
    failures: Vec<FailureRow>,
    cells: Vec<CellRow>,
    tally: Tally,
    error: Option<OutputError>,
    progress: Option<&'b mut (dyn FnMut(&Progress<'_>) + 'a)>,
    interrupt: Option<Arc<AtomicBool>>,
}

impl Session<'_, '_> {
    /// The history row of a step of the current stage.
    fn row(&self, r: &StepRecord) -> HistoryRow {
        HistoryRow::new(&self.names[r.stage], r, self.stage_origin)
    }

    /// Write (and keep, if asked) the rows of one step: its history row if
    /// `written`, its new failures, and the tracked cells with the history.
    fn emit(
        &mut self,
        model: &Model,
        row: &HistoryRow,
        new: &[FailureEvent],
        written: bool,
    ) -> Result<(), OutputError> {
        let name = &row.stage;
        let frows: Vec<FailureRow> = new
            .iter()
            .map(|f| FailureRow::new(&self.names[f.stage], f))
            .collect();
        let (h, crows) = if written {
            let crows: Vec<CellRow> = self
                .tracked
                .iter()
                .flat_map(|&i| {
                    (0..model.fabric().cells_per_direction)
                        .map(move |r| CellRow::new(name, row.step, &model.cell_replica(i, r)))
                })
                .collect();
            (Some(row), crows)
        } else {
            (None, Vec::new())
        };
        if let Some(f) = &mut self.files {
            f.write(h, &frows, &crows)?;
        }
        if let Some(h) = h {
            self.last_written = Some(h.step);
        }
        if self.keep {
            self.history.extend(h.cloned());
            self.failures.extend(frows);
            self.cells.extend(crows);
        }
        Ok(())
    }
}

impl Observer for Session<'_, '_> {
    fn on_step(
        &mut self,
        model: &Model,
        r: &StepRecord,
        new: &[FailureEvent],
    ) -> hbond_core::Result<()> {
        let written = r.step == 0 || r.step % self.every == 0 || self.stage_end.contains(&r.step);
        if r.stage != self.stage {
            self.stage = r.stage;
            self.stage_origin = self.last_eps11;
        }
        self.last_eps11 = r.strain[0];
        let row = self.row(r);
        if let Err(e) = self.emit(model, &row, new, written) {
            let msg = e.to_string();
            self.error = Some(e);
            return Err(HbondError::Observer(msg));
        }
        self.tally.add(r, &row, new);
        if let Some(p) = self.progress.as_mut() {
            p(&Progress {
                stage: &self.names[r.stage],
                step: r.step,
                total_steps: self.total,
                record: r,
                failures: self.tally.failures(),
            });
        }
        Ok(())
    }

    fn interrupted(&self) -> bool {
        self.interrupt
            .as_ref()
            .is_some_and(|f| f.load(Ordering::SeqCst))
    }
}

/// Run a validated scene. The result holds everything computed, also when
/// the run stopped early; the error says why it stopped.
pub fn run_scene(scene: &Scene, opts: RunOptions<'_>) -> (Option<RunResult>, Result<(), RunError>) {
    let t0 = Instant::now();
    if let Err(e) = crate::scene::validate(scene) {
        return (None, Err(e.into()));
    }
    let mut model = match Model::for_stages(
        scene.material.clone(),
        scene.fabric.clone(),
        scene.numerics.clone(),
        &scene.stages,
    ) {
        Ok(m) => m,
        Err(e) => return (None, Err(RunError::Scene(e.into()))),
    };
    let files = match &opts.dir {
        Some(d) => match Files::create(d, scene) {
            Ok(f) => Some(f),
            Err(e) => return (None, Err(e.into())),
        },
        None => None,
    };
    let names: Vec<String> = scene
        .stages
        .iter()
        .enumerate()
        .map(|(i, s)| s.display_name(i))
        .collect();
    let mut stage_end = Vec::new();
    let mut acc = 0;
    for s in &scene.stages {
        acc += s.steps();
        stage_end.push(acc);
    }
    let mut tracked: Vec<usize> = scene
        .output
        .track_orientations_deg
        .iter()
        .map(|&d| model.nearest_orientation(d))
        .collect();
    tracked.dedup();
    let mut session = Session {
        files,
        names,
        stage_end,
        tracked,
        every: scene.output.every,
        total: acc,
        keep: opts.keep_rows,
        last_written: None,
        stage: 0,
        stage_origin: 0.0,
        last_eps11: 0.0,
        history: Vec::new(),
        failures: Vec::new(),
        cells: Vec::new(),
        tally: Tally::default(),
        error: None,
        progress: opts.progress,
        interrupt: opts.interrupt,
    };
    let mut driver = Driver::new(&mut model);
    let outcome = driver.run(&scene.stages, &mut session);
    let stats = match &outcome {
        Ok(s) => s.clone(),
        Err(_) => driver.stats().clone(),
    };
    // The last computed step is always in the history, also when the run stopped.
    if let Some(last) = session.tally.last().cloned() {
        if session.last_written != Some(last.step) && session.error.is_none() {
            let row = session.row(&last);
            if let Err(e) = session.emit(&model, &row, &[], true) {
                session.error = Some(e);
            }
        }
    }
    let wall = t0.elapsed().as_secs_f64();
    let mut summary = session
        .tally
        .summary(scene, &stats, wall, model.orientations().mirrored);
    let err: Result<(), RunError> = match (outcome, session.error.take()) {
        (_, Some(e)) => Err(RunError::Output(e)),
        (Ok(_), None) => Ok(()),
        (Err(e), None) => Err(RunError::Model(e)),
    };
    if let Err(e) = &err {
        summary.status = if e.is_interrupt() {
            RunStatus::Interrupted
        } else {
            RunStatus::Failed
        };
        summary.message = Some(e.to_string());
    }
    let mut err = err;
    if let Some(f) = &session.files {
        if let Err(e) = f.write_summary(&summary) {
            if err.is_ok() {
                err = Err(e.into());
            }
        }
    }
    let result = RunResult {
        scene: scene.clone(),
        history: session.history,
        failures: session.failures,
        cells: session.cells,
        summary,
    };
    (Some(result), err)
}
