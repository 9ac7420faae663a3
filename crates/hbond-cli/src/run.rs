//! Running a scene: the model, the driver, the streaming files and the summary.

use crate::output::{
    self, cell_row, failure_row, history_row, CellRow, Files, OutputError, RunResult,
};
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
    /// Stream the files into this directory (none: in memory only).
    pub dir: Option<PathBuf>,
    /// Called after every step.
    pub progress: Option<&'a mut dyn FnMut(&Progress<'_>)>,
    /// Set to stop after the current step.
    pub interrupt: Option<Arc<AtomicBool>>,
}

/// The rows of one step: history (if written), failures and cells.
type StepRows = (Option<Vec<String>>, Vec<Vec<String>>, Vec<Vec<String>>);

struct Session<'a, 'b> {
    files: Option<Files>,
    names: Vec<String>,
    stage_end: Vec<usize>,
    tracked: Vec<usize>,
    every: usize,
    total: usize,
    history: Vec<StepRecord>,
    all_history: Vec<StepRecord>,
    failures: Vec<FailureEvent>,
    cells: Vec<CellRow>,
    error: Option<OutputError>,
    progress: Option<&'b mut (dyn FnMut(&Progress<'_>) + 'a)>,
    interrupt: Option<Arc<AtomicBool>>,
}

impl Observer for Session<'_, '_> {
    fn on_step(
        &mut self,
        model: &Model,
        r: &StepRecord,
        new: &[FailureEvent],
    ) -> hbond_core::Result<()> {
        let written = r.step == 0 || r.step % self.every == 0 || self.stage_end.contains(&r.step);
        let name = self.names[r.stage].clone();
        let mut rows = || -> Result<StepRows, OutputError> {
            let frows = new
                .iter()
                .map(|f| failure_row(&self.names[f.stage], f))
                .collect::<Result<Vec<_>, _>>()?;
            let mut crows = Vec::new();
            let mut h = None;
            if written {
                h = Some(history_row(&name, r)?);
                for &i in &self.tracked {
                    let cell = model.cell(i);
                    crows.push(cell_row(&name, r.step, &cell)?);
                    self.cells.push(CellRow {
                        stage: r.stage,
                        step: r.step,
                        cell,
                    });
                }
            }
            Ok((h, frows, crows))
        };
        let result = rows().and_then(|(h, frows, crows)| match &mut self.files {
            Some(f) => f.write(h.as_deref(), &frows, &crows),
            None => Ok(()),
        });
        if let Err(e) = result {
            let msg = e.to_string();
            self.error = Some(e);
            return Err(HbondError::Observer(msg));
        }
        if written {
            self.history.push(r.clone());
        }
        self.all_history.push(r.clone());
        self.failures.extend_from_slice(new);
        if let Some(p) = self.progress.as_mut() {
            p(&Progress {
                stage: &name,
                step: r.step,
                total_steps: self.total,
                record: r,
                failures: self.failures.len(),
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
        names: names.clone(),
        stage_end,
        tracked,
        every: scene.output.every,
        total: acc,
        history: Vec::new(),
        all_history: Vec::new(),
        failures: Vec::new(),
        cells: Vec::new(),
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
    if let Some(last) = session.all_history.last() {
        if session.history.last().map(|h| h.step) != Some(last.step) {
            let last = last.clone();
            let name = names[last.stage].clone();
            let tracked = session.tracked.clone();
            let mut crows = Vec::new();
            let mut rows_ok = history_row(&name, &last).map(Some);
            for &i in &tracked {
                let cell = model.cell(i);
                match cell_row(&name, last.step, &cell) {
                    Ok(r) => crows.push(r),
                    Err(e) => rows_ok = Err(e),
                }
                session.cells.push(CellRow {
                    stage: last.stage,
                    step: last.step,
                    cell,
                });
            }
            if let (Ok(h), Some(f)) = (&rows_ok, session.files.as_mut()) {
                if let Err(e) = f.write(h.as_deref(), &[], &crows) {
                    session.error.get_or_insert(e);
                }
            }
            session.history.push(last);
        }
    }
    let wall = t0.elapsed().as_secs_f64();
    let mut summary = output::summarize(
        scene,
        &session.all_history,
        &session.failures,
        &stats,
        wall,
        model.orientations().mirrored,
    );
    let err: Result<(), RunError> = match (outcome, session.error.take()) {
        (_, Some(e)) => Err(RunError::Output(e)),
        (Ok(_), None) => Ok(()),
        (Err(e), None) => Err(RunError::Model(e)),
    };
    if let Err(e) = &err {
        summary.status = if e.is_interrupt() {
            "interrupted"
        } else {
            "failed"
        }
        .into();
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
        stage_names: names,
        history: session.history,
        failures: session.failures,
        cells: session.cells,
        summary,
    };
    (Some(result), err)
}
