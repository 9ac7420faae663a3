//! `hbond sweep`: the combinations of a [`Sweep`] (the Cartesian product of
//! `--set KEY=V1,V2,...` axes and `--link K1,K2=V1,V2,...` groups) run in
//! parallel with rayon, each in its own directory, one row per run in
//! `sweep.csv`.
//!
//! The sweep itself (axes, links, combinations, labels, directory names,
//! the row of a run and the `sweep.csv` writer) is [`hbond_io::sweep`],
//! shared with the wheel's `hbond.sweep`; this module adds the thread pool
//! and the interruption.
//!
//! Every combination's scene is validated before any run starts: one
//! invalid combination refuses the whole sweep, listing every invalid one,
//! and nothing is written. A run that fails (a stage that cannot be held)
//! is reported in its row, with its message, and does not stop the others.
//! Rows are appended to `sweep.csv`, flushed, as the runs finish (in the
//! order they finish), so an interrupted or killed sweep keeps the rows of
//! its finished runs; at the end the file is rewritten in run order.
//! `sweep.yaml` records the axes and the base scene
//! ([`hbond_io::sweep_dir`]), which a resumed sweep must match.

pub use hbond_io::sweep::{
    parse_link, parse_set, Axis, Combination, Sweep, SweepCsv, SweepError, SweepRow, SweepStatus,
    SWEEP_COLUMNS,
};

use hbond_io::output::OutputError;
use hbond_io::run::RunOptions;
use hbond_io::scene::Scene;
use hbond_io::sweep_dir::{SweepSpec, CSV_FILE, SPEC_FILE};
use rayon::prelude::*;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};

/// Why a sweep could not run to its end.
#[derive(Debug, thiserror::Error)]
pub enum RunSweepError {
    /// The sweep is malformed, a combination is invalid, or `sweep.csv`
    /// could not be written.
    #[error(transparent)]
    Sweep(#[from] SweepError),
    /// The thread pool could not start.
    #[error("cannot start the worker threads: {0}")]
    Threads(String),
}

impl From<OutputError> for RunSweepError {
    fn from(e: OutputError) -> Self {
        RunSweepError::Sweep(e.into())
    }
}

/// How to run a sweep.
pub struct SweepOptions {
    /// The sweep directory; each run gets a directory inside it.
    pub dir: PathBuf,
    /// Runs at once (0: as many as cores).
    pub jobs: usize,
    /// Set to stop every run after its current step; runs not started yet
    /// are then skipped (they have no row).
    pub interrupt: Option<Arc<AtomicBool>>,
}

/// Run every combination of `sweep` on the scene `text` (YAML) with the
/// `fixed` overrides. Every combination is validated first; then the runs
/// go in parallel (`opts.jobs`), `on_done` is called as each ends and its
/// row is appended to `sweep.csv`. The rows, in run order, are returned
/// (those of the runs that started, when interrupted).
pub fn run_sweep(
    text: &str,
    fixed: &[(String, String)],
    sweep: &Sweep,
    opts: &SweepOptions,
    on_done: &(dyn Fn(&SweepRow) + Sync),
) -> Result<Vec<SweepRow>, RunSweepError> {
    let scenes = sweep.resolve(text, fixed)?;
    let pool = if opts.jobs == 1 {
        None
    } else {
        let p = rayon::ThreadPoolBuilder::new()
            .num_threads(opts.jobs)
            .build()
            .map_err(|e| RunSweepError::Threads(e.to_string()))?;
        Some(p)
    };
    std::fs::create_dir_all(&opts.dir).map_err(|source| OutputError::Io {
        path: opts.dir.clone(),
        source,
    })?;
    // What was swept, so that `hbond.sweep(..., resume=True)` can check it.
    let base =
        hbond_io::scene::from_str_with(text, fixed).map_err(|e| SweepError::Axis(e.to_string()))?;
    SweepSpec::new(&base, sweep).write(&opts.dir.join(SPEC_FILE))?;
    let csv = Mutex::new(SweepCsv::create(&opts.dir.join(CSV_FILE), &sweep.keys())?);
    let write_error: Mutex<Option<OutputError>> = Mutex::new(None);
    let one = |(combo, scene): (&Combination, &Scene)| -> Option<SweepRow> {
        if interrupted(&opts.interrupt) {
            return None;
        }
        let mut scene = scene.clone();
        scene.output.dir = None;
        let run_opts = RunOptions {
            dir: Some(opts.dir.join(&combo.dir)),
            interrupt: opts.interrupt.clone(),
            ..RunOptions::default()
        };
        let (row, _) = hbond_io::sweep::run_one(&scene, combo, run_opts);
        if let Ok(mut w) = csv.lock() {
            if let Err(e) = w.append(&row) {
                if let Ok(mut slot) = write_error.lock() {
                    slot.get_or_insert(e);
                }
            }
        }
        on_done(&row);
        Some(row)
    };
    let pairs: Vec<(&Combination, &Scene)> = sweep.combinations().iter().zip(&scenes).collect();
    let rows: Vec<SweepRow> = match &pool {
        None => pairs.into_iter().filter_map(one).collect(),
        Some(pool) => pool.install(|| pairs.into_par_iter().filter_map(one).collect()),
    };
    if let Some(e) = write_error.into_inner().ok().flatten() {
        return Err(e.into());
    }
    let csv = csv
        .into_inner()
        .map_err(|_| RunSweepError::Threads("a run panicked while writing sweep.csv".into()))?;
    csv.finish(&rows)?;
    Ok(rows)
}

/// True when the sweep's interrupt flag is set.
pub fn interrupted(flag: &Option<Arc<AtomicBool>>) -> bool {
    flag.as_ref().is_some_and(|f| f.load(Ordering::SeqCst))
}
