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
//! `sweep.yaml` records the axes and the base scene.
//!
//! The directory follows [`hbond_io::sweep_dir::open`], as the wheel's
//! `hbond.sweep(out=DIR)` does: one that holds a sweep (or a run) is
//! refused, naming what it holds, before anything is written, unless it
//! is replaced (`--force`: that sweep's files and its runs' directories
//! go, no other file) or resumed (`--resume`: the grid and the base scene
//! must be those of its `sweep.yaml`; the rows of the finished runs are
//! kept, only the other runs run, and `sweep.csv` ends as that of a sweep
//! never stopped, but for `wall_time_s`).

pub use hbond_io::sweep::{
    parse_link, parse_set, Axis, Combination, Sweep, SweepCsv, SweepError, SweepRow, SweepStatus,
};

use hbond_io::output::OutputError;
use hbond_io::run::RunOptions;
use hbond_io::scene::Scene;
pub use hbond_io::sweep_dir::Existing;

use hbond_io::sweep_dir::{self, Hints, SweepSpec};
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
    /// What to do when `dir` already holds a sweep or a run: refuse it
    /// (`--force` and `--resume` named), replace it or resume it.
    pub existing: Existing,
}

/// The options' flags, for the messages of [`sweep_dir::open`].
const HINTS: Hints<'static> = Hints {
    force: "--force",
    resume: "--resume",
};

/// A sweep whose combinations are validated and whose directory is ready
/// ([`open_sweep`]); [`OpenSweep::run`] runs what is left of it.
pub struct OpenSweep<'a> {
    sweep: &'a Sweep,
    scenes: Vec<Scene>,
    csv: SweepCsv,
    done: Vec<SweepRow>,
}

impl OpenSweep<'_> {
    /// The rows of the runs that finished before (a resumed sweep), in run
    /// order; they are not run again.
    pub fn done(&self) -> &[SweepRow] {
        &self.done
    }

    /// The number of runs still to run.
    pub fn to_run(&self) -> usize {
        self.sweep.len() - self.done.len()
    }
}

/// Validate every combination of `sweep` on the scene `text` (YAML) with
/// the `fixed` overrides, then make `opts.dir` ready for it
/// ([`sweep_dir::open`] with `opts.existing`): an existing sweep or run is
/// refused (nothing written), replaced or resumed. `sweep.yaml` is written
/// and `sweep.csv` opened (with the rows kept, when resumed).
pub fn open_sweep<'a>(
    text: &str,
    fixed: &[(String, String)],
    sweep: &'a Sweep,
    opts: &SweepOptions,
) -> Result<OpenSweep<'a>, RunSweepError> {
    let scenes = sweep.resolve(text, fixed)?;
    // What was swept, which a resumed sweep must match.
    let base =
        hbond_io::scene::from_str_with(text, fixed).map_err(|e| SweepError::Axis(e.to_string()))?;
    let spec = SweepSpec::new(&base, sweep);
    let opened = sweep_dir::open(&opts.dir, &spec, sweep, opts.existing, true, HINTS)?;
    Ok(OpenSweep {
        sweep,
        scenes,
        csv: opened.csv,
        done: opened.done,
    })
}

impl OpenSweep<'_> {
    /// Run the combinations without a row yet in parallel (`opts.jobs`),
    /// each in its own directory; `on_done` is called as each ends and its
    /// row is appended to `sweep.csv`. At the end `sweep.csv` is rewritten
    /// in run order. The rows, in run order, are returned: those kept from
    /// before and those of the runs that started (all of them unless
    /// interrupted).
    pub fn run(
        self,
        opts: &SweepOptions,
        on_done: &(dyn Fn(&SweepRow) + Sync),
    ) -> Result<Vec<SweepRow>, RunSweepError> {
        let OpenSweep {
            sweep,
            scenes,
            csv,
            done,
        } = self;
        let pool = if opts.jobs == 1 {
            None
        } else {
            let p = rayon::ThreadPoolBuilder::new()
                .num_threads(opts.jobs)
                .build()
                .map_err(|e| RunSweepError::Threads(e.to_string()))?;
            Some(p)
        };
        let csv = Mutex::new(csv);
        let write_error: Mutex<Option<OutputError>> = Mutex::new(None);
        let one = |(combo, scene): (&Combination, &Scene)| -> Option<SweepRow> {
            if interrupted(&opts.interrupt) {
                return None;
            }
            let mut scene = scene.clone();
            scene.output.dir = None;
            let run_opts = RunOptions {
                dir: Some(sweep_dir::run_dir(&opts.dir, combo)),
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
        let pairs: Vec<(&Combination, &Scene)> = sweep
            .combinations()
            .iter()
            .zip(&scenes)
            .filter(|(c, _)| !done.iter().any(|r| r.combination.run == c.run))
            .collect();
        let ran: Vec<SweepRow> = match &pool {
            None => pairs.into_iter().filter_map(one).collect(),
            Some(pool) => pool.install(|| pairs.into_par_iter().filter_map(one).collect()),
        };
        if let Some(e) = write_error.into_inner().ok().flatten() {
            return Err(e.into());
        }
        let csv = csv
            .into_inner()
            .map_err(|_| RunSweepError::Threads("a run panicked while writing sweep.csv".into()))?;
        let mut rows = done;
        rows.extend(ran);
        rows.sort_by_key(|r| r.combination.run);
        csv.finish(&rows)?;
        Ok(rows)
    }
}

/// True when the sweep's interrupt flag is set.
pub fn interrupted(flag: &Option<Arc<AtomicBool>>) -> bool {
    flag.as_ref().is_some_and(|f| f.load(Ordering::SeqCst))
}
