//! Running a scene: the model, the driver, the streaming files and the summary.
//!
//! # Checkpoints
//!
//! With [`RunOptions::checkpoint_every`] `= N`, the run saves
//! [`CHECKPOINT_FILE`] in its directory after every `N`-th step, and once
//! more when it is interrupted: the committed model ([`Model::to_bytes`]),
//! where the driver stands ([`ResumePoint`]), the running summary, and the
//! length of each CSV file at that step. Each is written to a temporary
//! file and renamed over the last, so a run killed at any instant leaves
//! either the previous checkpoint or the new one, whole. [`resume_run`]
//! cuts the CSV files back to the recorded lengths, restores the model
//! and the driver, and continues: the files it leaves are those of a run
//! never stopped, byte for byte, but for the `wall_time_s` of
//! `summary.json` (the sum of the computing time of both parts). A run
//! that ends, completed or failed, removes its checkpoint; an interrupted
//! run, or one that could not write its files, keeps it.

use crate::directions::DirectionsChoice;
use crate::output::{Files, OutputError, RunResult, RunStatus, Tally};
use crate::rows::{CellRow, FailureRow, HistoryRow};
use crate::scene::{Scene, SceneError};
use hbond_core::direction_error::Reliability;
use hbond_core::driver::{Driver, DriverError, Observer, ResumePoint, RunStats};
use hbond_core::record::{FailureEvent, StepRecord};
use hbond_core::{HbondError, Model};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Instant;

/// The checkpoint of a run, in its directory.
pub const CHECKPOINT_FILE: &str = "checkpoint.bin";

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
    /// A run cannot be resumed from its directory.
    #[error("cannot resume the run in {}: {reason}", dir.display())]
    Resume {
        /// The run directory.
        dir: PathBuf,
        /// Why not.
        reason: String,
    },
}

impl RunError {
    /// True for an interruption (Ctrl-C).
    pub fn is_interrupt(&self) -> bool {
        matches!(self, RunError::Model(HbondError::Interrupted { .. }))
    }
}

/// The driver's error with the run's writer as its observer: the model's
/// error, or an output file that could not be written.
impl From<DriverError<OutputError>> for RunError {
    fn from(e: DriverError<OutputError>) -> Self {
        match e {
            DriverError::Model(e) => RunError::Model(e),
            DriverError::Observer(e) => RunError::Output(e),
        }
    }
}

/// A run that did not complete: why it stopped, and what it computed
/// before. Its message is that of its [`RunError`].
#[derive(Debug)]
pub struct RunFailure {
    /// Why the run stopped.
    pub error: RunError,
    /// Everything the run computed up to the stop, as its files hold it
    /// (the rows when [`RunOptions::keep_rows`], the summary, whose status
    /// says how it ended). `None` when the run never started: an invalid
    /// scene, a directory that cannot be created, an interrupted pilot of
    /// `fabric.directions: auto`.
    pub partial: Option<Box<RunResult>>,
}

impl RunFailure {
    /// True for an interruption (Ctrl-C).
    pub fn is_interrupt(&self) -> bool {
        self.error.is_interrupt()
    }

    /// The partial results, if the run computed any.
    pub fn partial(&self) -> Option<&RunResult> {
        self.partial.as_deref()
    }
}

impl std::fmt::Display for RunFailure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        self.error.fmt(f)
    }
}

impl std::error::Error for RunFailure {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        std::error::Error::source(&self.error)
    }
}

/// A failure before the run computed anything.
impl<E: Into<RunError>> From<E> for RunFailure {
    fn from(e: E) -> Self {
        RunFailure {
            error: e.into(),
            partial: None,
        }
    }
}

/// What [`run_scene`] and [`resume_run`] give: the results of a completed
/// run, or why it stopped with what it computed until then.
pub type RunOutcome = Result<RunResult, RunFailure>;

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
    /// True for a step of the pilot run of `fabric.directions: auto`
    /// ([`crate::directions`]), which precedes the run.
    pub pilot: bool,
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
    /// Save a checkpoint into `dir` every this many steps (0: never), and
    /// when interrupted; see the module docs.
    pub checkpoint_every: usize,
}

/// What a checkpoint holds besides the model: the session's running state,
/// and how `directions: auto` chose the count.
///
/// The sealed format (postcard) is a sequence, not a map: a field added at
/// the end is not optional to the decoder, whatever serde says. A
/// checkpoint of a build before `directions: auto` is the [`State`] alone,
/// and [`read_checkpoint`] reads it as a checkpoint without a choice.
#[derive(Serialize, Deserialize)]
struct Checkpoint {
    /// The session's running state.
    state: State,
    /// How `directions: auto` chose the count (docs/theory.md §11.1); `None`
    /// for a count, and in a checkpoint of a build before `auto`.
    choice: Option<DirectionsChoice>,
}

/// The session's running state in a [`Checkpoint`]: everything a
/// checkpoint held before `directions: auto`, in that order.
#[derive(Serialize, Deserialize)]
struct State {
    /// `scene.yaml` as the run wrote it: a resume refuses a changed scene.
    scene: String,
    /// [`Model::to_bytes`] of the committed state.
    model: Vec<u8>,
    /// Where the driver stands.
    at: ResumePoint,
    /// The lengths of history.csv, failures.csv and cells.csv.
    lengths: [u64; 3],
    /// Computing time so far \[s\].
    wall: f64,
    /// The run's `checkpoint_every`, kept by a resume that gives none.
    every: usize,
    last_written: Option<usize>,
    stage: usize,
    stage_origin: f64,
    last_eps11: f64,
    reliability: Reliability,
    last_reliable: bool,
    tally: Tally,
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
    /// Marks the dips of `q_error` (eq. (63a)), and its verdict on the last step.
    reliability: Reliability,
    last_reliable: bool,
    history: Vec<HistoryRow>,
    failures: Vec<FailureRow>,
    cells: Vec<CellRow>,
    tally: Tally,
    progress: Option<&'b mut (dyn FnMut(&Progress<'_>) + 'a)>,
    interrupt: Option<Arc<AtomicBool>>,
    checkpoint_every: usize,
    /// `scene.yaml` as written.
    scene_yaml: String,
    t0: Instant,
    /// Computing time before this process (a resumed run's first part).
    wall_before: f64,
    /// How `directions: auto` chose the count, for the summary.
    choice: Option<DirectionsChoice>,
}

impl<'a, 'b> Session<'a, 'b> {
    /// A session for a fresh run of `scene` on `model`.
    fn new(scene: &Scene, model: &Model, files: Option<Files>, opts: RunOptions<'a>) -> Self
    where
        'a: 'b,
    {
        let names = scene.stage_names();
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
        Session {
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
            reliability: Reliability::default(),
            last_reliable: true,
            history: Vec::new(),
            failures: Vec::new(),
            cells: Vec::new(),
            tally: Tally::default(),
            progress: opts.progress,
            interrupt: opts.interrupt,
            checkpoint_every: opts.checkpoint_every,
            scene_yaml: scene.to_yaml(),
            t0: Instant::now(),
            wall_before: 0.0,
            choice: None,
        }
    }
}

impl Session<'_, '_> {
    /// Save the checkpoint of the state after the step of `at`.
    fn save_checkpoint(&self, model: &Model, at: &ResumePoint) -> Result<(), OutputError> {
        let Some(files) = &self.files else {
            return Ok(());
        };
        let state = State {
            scene: self.scene_yaml.clone(),
            model: model.to_bytes(),
            at: at.clone(),
            lengths: files.lengths()?,
            wall: self.wall_before + self.t0.elapsed().as_secs_f64(),
            every: self.checkpoint_every,
            last_written: self.last_written,
            stage: self.stage,
            stage_origin: self.stage_origin,
            last_eps11: self.last_eps11,
            reliability: self.reliability.clone(),
            last_reliable: self.last_reliable,
            tally: self.tally.clone(),
        };
        let cp = Checkpoint {
            state,
            choice: self.choice.clone(),
        };
        let bytes = hbond_core::snapshot::seal_checkpoint(&cp);
        let path = files.dir().join(CHECKPOINT_FILE);
        let tmp = files.dir().join(format!("{CHECKPOINT_FILE}.tmp"));
        let io = |p: &Path| {
            let p = p.to_path_buf();
            move |source| OutputError::Io { path: p, source }
        };
        std::fs::write(&tmp, &bytes).map_err(io(&tmp))?;
        std::fs::rename(&tmp, &path).map_err(io(&path))
    }

    /// The history row of a step of the current stage.
    fn row(&self, r: &StepRecord) -> HistoryRow {
        let mut row = HistoryRow::new(&self.names[r.stage], r, self.stage_origin);
        row.q_error_reliable = self.last_reliable;
        row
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

/// The session writes the rows as the driver reports them; a file that
/// cannot be written stops the run with its [`OutputError`].
impl Observer for Session<'_, '_> {
    type Error = OutputError;

    fn on_step(
        &mut self,
        model: &Model,
        r: &StepRecord,
        new: &[FailureEvent],
    ) -> Result<(), OutputError> {
        let written = r.step == 0 || r.step % self.every == 0 || self.stage_end.contains(&r.step);
        if r.stage != self.stage {
            self.stage = r.stage;
            self.stage_origin = self.last_eps11;
            self.reliability.reset();
        }
        self.last_eps11 = r.strain[0];
        let scale = r.stress.iter().fold(0.0f64, |a, x| a.max(x.abs()));
        self.last_reliable = self.reliability.push(r.q_error, scale);
        let mut row = self.row(r);
        // The run's estimate: the envelope of the halves (eq. (63b)).
        (row.q_error, row.p_error) = self.reliability.envelope(r.q_error, r.p_error, r.strain);
        self.emit(model, &row, new, written)?;
        self.tally.add(r, &row, new);
        if let Some(p) = self.progress.as_mut() {
            p(&Progress {
                stage: &self.names[r.stage],
                step: r.step,
                total_steps: self.total,
                record: r,
                failures: self.tally.failures(),
                pilot: false,
            });
        }
        Ok(())
    }

    fn interrupted(&self) -> bool {
        self.interrupt
            .as_ref()
            .is_some_and(|f| f.load(Ordering::SeqCst))
    }

    fn checkpoint(
        &mut self,
        model: &Model,
        at: &ResumePoint,
        stopping: bool,
    ) -> Result<(), OutputError> {
        let every = self.checkpoint_every;
        if every == 0 || !(stopping || at.step % every == 0) {
            return Ok(());
        }
        self.save_checkpoint(model, at)
    }
}

/// Run a validated scene. The result holds everything computed, also when
/// the run stopped early; the error says why it stopped.
///
/// With `fabric.directions: auto` a pilot run first chooses the count
/// ([`crate::directions::resolve`]); the result's scene, `scene.yaml` and
/// the summary's scene have that count, and `summary.json` says how it was
/// chosen (`directions_choice`). When the count chosen is the pilot's own
/// and the pilot ran the whole scene, the pilot is the run: it is not run
/// again. An interrupted pilot gives no result.
pub fn run_scene(scene: &Scene, mut opts: RunOptions<'_>) -> RunOutcome {
    crate::scene::validate(scene)?;
    if scene.directions_auto.is_none() {
        return run_count(scene, opts, None);
    }
    let progress = opts
        .progress
        .as_mut()
        .map(|p| &mut **p as &mut dyn FnMut(&Progress<'_>));
    let r = crate::directions::resolve_reusing(scene, opts.interrupt.clone(), progress)?;
    match r.pilot {
        Some(pilot) => pilot_as_run(pilot, r.choice, &opts),
        None => run_count(&r.scene, opts, r.choice),
    }
}

/// The pilot of `directions: auto` as the run, when the count chosen is the
/// pilot's and the pilot completed: its summary takes the choice, and its
/// rows are written into `opts.dir` ([`crate::output::write_result`], the
/// bytes of the streaming writer) and kept when `opts.keep_rows`.
fn pilot_as_run(
    mut pilot: RunResult,
    choice: Option<DirectionsChoice>,
    opts: &RunOptions<'_>,
) -> RunOutcome {
    if let Some(mut c) = choice {
        c.finish(
            &pilot.summary.direction_error,
            pilot.scene.fabric.cells_per_direction,
        );
        pilot.summary.directions_choice = Some(c);
    }
    let written = match &opts.dir {
        Some(dir) => crate::output::write_result(dir, &pilot).map_err(RunError::from),
        None => Ok(()),
    };
    if !opts.keep_rows {
        pilot.history = Vec::new();
        pilot.failures = Vec::new();
        pilot.cells = Vec::new();
    }
    match written {
        Ok(()) => Ok(pilot),
        Err(error) => Err(RunFailure {
            error,
            partial: Some(Box::new(pilot)),
        }),
    }
}

/// Run a validated scene with a count of directions.
fn run_count(scene: &Scene, opts: RunOptions<'_>, choice: Option<DirectionsChoice>) -> RunOutcome {
    let mut model = Model::for_stages(
        scene.material.clone(),
        scene.fabric.clone(),
        scene.numerics.clone(),
        &scene.stages,
    )
    .map_err(|e| RunError::Scene(e.into()))?;
    let files = match &opts.dir {
        Some(d) => Some(Files::create(d, scene)?),
        None => None,
    };
    let mut session = Session::new(scene, &model, files, opts);
    session.choice = choice;
    let mut driver = Driver::new(&mut model);
    let outcome = driver.run(&scene.stages, &mut session);
    let stats = match &outcome {
        Ok(s) => s.clone(),
        Err(_) => driver.stats().clone(),
    };
    finish(scene, &model, session, stats, outcome)
}

/// Continue the interrupted run in `dir` from its checkpoint (module docs).
/// `opts.dir` is ignored (the run stays in `dir`); checkpoints go on every
/// `opts.checkpoint_every` steps, or as the run had them when that is 0.
pub fn resume_run(dir: &Path, opts: RunOptions<'_>) -> RunOutcome {
    let fail = |reason: String| {
        Err(RunFailure::from(RunError::Resume {
            dir: dir.to_path_buf(),
            reason,
        }))
    };
    let (cp, choice) = match read_checkpoint(dir) {
        Ok(c) => (c.state, c.choice),
        Err(reason) => return fail(reason),
    };
    match std::fs::read_to_string(dir.join("scene.yaml")) {
        Ok(t) if t == cp.scene => {}
        Ok(_) => {
            return fail(
                "scene.yaml differs from the scene the checkpoint was taken with; \
                 a resumed run must go on with its own scene"
                    .into(),
            )
        }
        Err(e) => return fail(format!("cannot read scene.yaml: {e}")),
    }
    let scene = crate::scene::from_str(&cp.scene)?;
    let mut model = match Model::from_bytes(&cp.model) {
        Ok(m) => m,
        Err(e) => return fail(format!("{CHECKPOINT_FILE}: {e}")),
    };
    let files = Files::reopen(dir, cp.lengths)?;
    let mut session = Session::new(&scene, &model, Some(files), opts);
    if session.checkpoint_every == 0 {
        session.checkpoint_every = cp.every;
    }
    session.scene_yaml = cp.scene;
    session.wall_before = cp.wall;
    session.last_written = cp.last_written;
    session.stage = cp.stage;
    session.stage_origin = cp.stage_origin;
    session.last_eps11 = cp.last_eps11;
    session.reliability = cp.reliability;
    session.last_reliable = cp.last_reliable;
    session.tally = cp.tally;
    session.choice = choice;
    let mut driver = Driver::new(&mut model);
    let outcome = driver.resume(&scene.stages, &cp.at, &mut session);
    let stats = match &outcome {
        Ok(s) => s.clone(),
        Err(_) => driver.stats().clone(),
    };
    finish(&scene, &model, session, stats, outcome)
}

/// The checkpoint of the run in `dir`, or why it cannot be read.
fn read_checkpoint(dir: &Path) -> Result<Checkpoint, String> {
    let path = dir.join(CHECKPOINT_FILE);
    let bytes = match std::fs::read(&path) {
        Ok(b) => b,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            return Err(format!(
                "it has no {CHECKPOINT_FILE}: the run was started without --checkpoint-every, \
                 or it ended (a completed or failed run removes its checkpoint)"
            ))
        }
        Err(e) => return Err(format!("cannot read {}: {e}", path.display())),
    };
    use hbond_core::snapshot::open_checkpoint;
    open_checkpoint::<Checkpoint>(&bytes)
        .or_else(|e| {
            // A build before `directions: auto` wrote the state alone.
            open_checkpoint::<State>(&bytes)
                .map(|state| Checkpoint {
                    state,
                    choice: None,
                })
                .map_err(|_| e)
        })
        .map_err(|e| format!("{CHECKPOINT_FILE}: {e}"))
}

/// Where [`resume_run`] continues a run: the last step its checkpoint holds.
#[derive(Clone, Debug, PartialEq)]
pub struct ResumeFrom {
    /// The stage being run, by its name (or `stage N`).
    pub stage: String,
    /// Its number, from 1.
    pub stage_number: usize,
    /// Steps of that stage done (0: the stage has not started).
    pub stage_done: usize,
    /// Steps of that stage.
    pub stage_steps: usize,
    /// Steps of the run done.
    pub step: usize,
    /// Steps of the run in all.
    pub total_steps: usize,
    /// Axial strain `ε11` of the last step done, from the unloaded state.
    pub eps11: f64,
    /// The same from the start of that step's stage (`eps11_stage` of `history.csv`).
    pub eps11_stage: f64,
}

/// Where the interrupted run in `dir` would resume, read from its
/// checkpoint without running anything; the error is that of
/// [`resume_run`] for a missing or damaged checkpoint.
pub fn resume_from(dir: &Path) -> Result<ResumeFrom, RunError> {
    let fail = |reason: String| RunError::Resume {
        dir: dir.to_path_buf(),
        reason,
    };
    let cp = read_checkpoint(dir).map_err(fail)?.state;
    let scene = crate::scene::from_str(&cp.scene)?;
    let names = scene.stage_names();
    let i = cp.at.stage.min(scene.stages.len().saturating_sub(1));
    Ok(ResumeFrom {
        stage: names.get(i).cloned().unwrap_or_default(),
        stage_number: i + 1,
        stage_done: cp.at.done,
        stage_steps: scene.stages.get(i).map_or(0, |s| s.steps()),
        step: cp.at.step,
        total_steps: scene.stages.iter().map(|s| s.steps()).sum(),
        eps11: cp.last_eps11,
        eps11_stage: cp.last_eps11 - cp.stage_origin,
    })
}

/// The end of a run: its last row, the summary, and its checkpoint removed
/// if it ended.
fn finish(
    scene: &Scene,
    model: &Model,
    mut session: Session<'_, '_>,
    stats: RunStats,
    outcome: Result<RunStats, DriverError<OutputError>>,
) -> RunOutcome {
    let mut err: Result<(), RunError> = outcome.map(|_| ()).map_err(RunError::from);
    // The last computed step is always in the history, also when the run
    // stopped (but not after a file could not be written).
    if let Some(last) = session.tally.last().cloned() {
        let writing = !matches!(err, Err(RunError::Output(_)));
        if session.last_written != Some(last.step) && writing {
            let row = session.row(&last);
            if let Err(e) = session.emit(model, &row, &[], true) {
                err = Err(e.into());
            }
        }
    }
    let wall = session.wall_before + session.t0.elapsed().as_secs_f64();
    let mut summary = session
        .tally
        .summary(scene, &stats, wall, model.orientations().mirrored);
    if let Some(mut c) = session.choice.take() {
        c.finish(&summary.direction_error, scene.fabric.cells_per_direction);
        summary.directions_choice = Some(c);
    }
    if let Err(e) = &err {
        summary.status = if e.is_interrupt() {
            RunStatus::Interrupted
        } else {
            RunStatus::Failed
        };
        summary.message = Some(e.to_string());
    }
    if let Some(f) = &session.files {
        if let Err(e) = f.write_summary(&summary) {
            if err.is_ok() {
                err = Err(e.into());
            }
        }
        let ended = match &err {
            Ok(()) => true,
            Err(e) => matches!(e, RunError::Model(_)) && !e.is_interrupt(),
        };
        if ended {
            let cp = f.dir().join(CHECKPOINT_FILE);
            if let Err(e) = std::fs::remove_file(&cp) {
                if e.kind() != std::io::ErrorKind::NotFound && err.is_ok() {
                    err = Err(OutputError::Io {
                        path: cp,
                        source: e,
                    }
                    .into());
                }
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
    match err {
        Ok(()) => Ok(result),
        Err(error) => Err(RunFailure {
            error,
            partial: Some(Box::new(result)),
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const SCENE: &str = "name: short\n\
        fabric: {directions: 12}\n\
        stages:\n\
        \x20 - {name: consolidation, type: isotropic, pressure: 1.0e5, steps: 4}\n\
        \x20 - {name: shear, type: biaxial, lateral_stress: 1.0e5, axial_strain: 0.01, steps: 20}\n";

    /// A file that cannot be written in the middle of a run (here the
    /// checkpoint, once the directory is gone) reaches the caller through
    /// the observer as the run's output error, untouched, with the results
    /// computed up to that step.
    #[test]
    fn an_output_error_passes_through_the_observer_with_the_partial_results() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path().join("run");
        let scene = crate::scene::from_str(SCENE).unwrap();
        let gone = dir.clone();
        let mut remove = |p: &Progress<'_>| {
            if p.step == 3 {
                std::fs::remove_dir_all(&gone).unwrap();
            }
        };
        let failure = run_scene(
            &scene,
            RunOptions {
                dir: Some(dir.clone()),
                keep_rows: true,
                progress: Some(&mut remove),
                checkpoint_every: 5,
                ..RunOptions::default()
            },
        )
        .expect_err("the checkpoint cannot be written");
        let RunError::Output(OutputError::Io { path, .. }) = &failure.error else {
            panic!("not an output error: {:?}", failure.error);
        };
        assert_eq!(path, &dir.join(format!("{CHECKPOINT_FILE}.tmp")));
        assert!(!failure.is_interrupt());
        assert_eq!(failure.to_string(), failure.error.to_string());
        let partial = failure.partial().expect("the steps before are kept");
        assert_eq!(partial.history.last().map(|h| h.step), Some(5));
        assert_eq!(partial.summary.status, RunStatus::Failed);
        assert_eq!(
            partial.summary.message.as_deref(),
            Some(failure.error.to_string().as_str())
        );
    }

    /// A scene refused before the run gives no results, and its error.
    #[test]
    fn an_invalid_scene_gives_no_partial_results() {
        let mut scene = crate::scene::from_str(SCENE).unwrap();
        scene.fabric.directions = 1;
        let failure = run_scene(&scene, RunOptions::default()).expect_err("refused");
        assert!(failure.partial.is_none());
        assert!(
            matches!(&failure.error, RunError::Scene(e) if e.path == "fabric.directions"),
            "{failure}"
        );
    }
}
