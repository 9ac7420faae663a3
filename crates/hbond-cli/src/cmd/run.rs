//! `hbond run` and `hbond resume`: a new run of a scene, or the rest of an
//! interrupted one from its checkpoint, executed the same way
//! ([`execute`]): the progress, the summary, the figures and the exit
//! status.

use super::cost::{cost_detail, duration, refuse_large, run_cost, size, OUTPUT_LIMIT};
use super::summary::{resume_line, summary_text};
use super::{interrupt_flag, load, out, plot::plot_files, progress, Fail};
use clap::Args;
use hbond_io::output::RunResult;
use hbond_io::run::{run_scene, Progress, RunError, RunOptions};
use hbond_io::scene::{self, Scene};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The arguments of `hbond run`.
#[derive(Args)]
pub struct RunArgs {
    /// The scene file (YAML) or a built-in scene's name. Omit it for the default scene.
    scene: Option<PathBuf>,
    /// Output directory (default: the scene's `output.dir`, or hbond-out/NAME).
    #[arg(short, long, value_name = "DIR")]
    output: Option<PathBuf>,
    /// Override a scalar of the scene by its dotted path, e.g. material.bond.strength.shear=8e5.
    #[arg(long = "set", value_name = "KEY=VALUE", value_parser = scene::parse_assignment)]
    set: Vec<(String, String)>,
    /// Print nothing but errors (no progress bar, no summary).
    #[arg(short, long)]
    quiet: bool,
    /// Draw the figures (as `hbond plot`) at the end of the run.
    #[arg(long)]
    plot: bool,
    /// Replace the results of an earlier run in the output directory
    /// (its CSV, JSON and YAML files, its checkpoint and its figures; no other file is touched).
    #[arg(long)]
    force: bool,
    /// Save a checkpoint (checkpoint.bin) in the output directory every N steps, and on
    /// Ctrl-C, so that `hbond resume DIR` can continue the run if it is stopped.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..))]
    checkpoint_every: Option<u64>,
    /// Run even when the output is estimated above 1 GB (without it, such a run is refused).
    #[arg(long)]
    yes: bool,
}

/// The arguments of `hbond resume`.
#[derive(Args)]
pub struct ResumeArgs {
    /// The run's output directory (with checkpoint.bin).
    dir: PathBuf,
    /// Print nothing but errors (no progress bar, no summary).
    #[arg(short, long)]
    quiet: bool,
    /// Draw the figures (as `hbond plot`) at the end of the run.
    #[arg(long)]
    plot: bool,
    /// Save checkpoints every N steps (default: as the interrupted run did).
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..))]
    checkpoint_every: Option<u64>,
}

/// How `hbond run` and `hbond resume` report and end a run.
struct Report {
    quiet: bool,
    plot: bool,
    checkpoint_every: usize,
}

/// Make `dir` ready for a new run: refuse when it holds another run's
/// results, unless `force`, which removes them (and their figures, and a
/// probe's `probe.csv`) first. The rule is `hbond_io::dir`'s, which
/// Python's `Result.save` shares.
fn prepare_dir(dir: &Path, force: bool) -> Result<(), Fail> {
    hbond_io::dir::prepare(dir, force, "--force").map_err(|e| Fail::new(e.to_string()))
}

/// `hbond run`.
pub fn run(a: RunArgs) -> Result<(), Fail> {
    let mut scene = load(a.scene.as_ref(), &a.set)?;
    refuse_large(
        "this run",
        run_cost(&scene),
        scene.output.every,
        &cost_detail(&scene),
        a.yes,
    )?;
    let dir = a.output.unwrap_or_else(|| scene.output_dir());
    // The saved scene.yaml names the directory its results are in.
    scene.output.dir = Some(dir.clone());
    prepare_dir(&dir, a.force)?;
    let report = Report {
        quiet: a.quiet,
        plot: a.plot,
        checkpoint_every: a.checkpoint_every.map_or(0, |n| n as usize),
    };
    execute(&scene, &dir, &report, |opts| run_scene(&scene, opts))
}

/// `hbond resume`.
pub fn resume(a: ResumeArgs) -> Result<(), Fail> {
    let dir = a.dir;
    let text = std::fs::read_to_string(dir.join("scene.yaml")).map_err(|e| {
        Fail::new(format!(
            "cannot resume the run in {}: cannot read its scene.yaml: {e}",
            dir.display()
        ))
    })?;
    let scene = scene::from_str(&text)
        .map_err(|e| Fail::new(format!("{}: {e}", dir.join("scene.yaml").display())))?;
    // Where it goes on from (a missing or damaged checkpoint is reported
    // by the resume itself).
    if let (false, Ok(at)) = (a.quiet, hbond_io::run::resume_from(&dir)) {
        out(&resume_line(&at, &dir))?;
    }
    let report = Report {
        quiet: a.quiet,
        plot: a.plot,
        checkpoint_every: a.checkpoint_every.map_or(0, |n| n as usize),
    };
    execute(&scene, &dir, &report, |opts| {
        hbond_io::run::resume_run(&dir, opts)
    })
}

/// Run `go` (a new run or a resumed one) of `scene` into `dir`, with the
/// progress bar or lines, the summary, the figures and the exit status.
fn execute(
    scene: &Scene,
    dir: &Path,
    report: &Report,
    go: impl FnOnce(RunOptions<'_>) -> hbond_io::run::RunOutcome,
) -> Result<(), Fail> {
    let (quiet, with_plot, dir) = (report.quiet, report.plot, dir.to_path_buf());
    let (time, bytes) = run_cost(scene);
    let total: usize = scene.stages.iter().map(|s| s.steps()).sum();
    if !quiet && (time > 600.0 || bytes > OUTPUT_LIMIT) {
        eprintln!(
            "hbond: this run is large: about {} of computing and {} of output \
             ({} steps at {} directions, a history row every {} steps); Ctrl-C stops it and keeps the results",
            duration(time),
            size(bytes),
            total,
            scene.fabric.directions,
            scene.output.every
        );
    }
    let interrupt = interrupt_flag();
    let bar = progress::bar(quiet, total as u64, 0, progress::RUN_TEMPLATE);
    let t0 = Instant::now();
    let mut last_line = 0.0f64;
    let log_every = progress::log_every();
    let mut on_progress = |p: &Progress<'_>| {
        if let Some(b) = &bar {
            b.set_position(p.step as u64);
            b.set_message(progress::run_message(p));
        } else if !quiet {
            let el = t0.elapsed().as_secs_f64();
            if el - last_line >= log_every {
                last_line = el;
                eprintln!("{}", progress::run_line(p, el));
            }
        }
    };
    let opts = RunOptions {
        dir: Some(dir.clone()),
        progress: Some(&mut on_progress),
        interrupt: Some(interrupt),
        checkpoint_every: report.checkpoint_every,
        ..RunOptions::default()
    };
    // The results computed, also when the run stopped, and why it stopped.
    let (result, outcome): (_, Result<(), RunError>) = match go(opts) {
        Ok(r) => (Some(r), Ok(())),
        Err(f) => (f.partial.map(|r| *r), Err(f.error)),
    };
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    if let (false, Some(r)) = (quiet, &result) {
        out(&summary_text(&r.summary, &dir))?;
        warn_direction_error(r);
    }
    if with_plot && result.is_some() {
        plot_files(&dir, quiet)?;
    }
    status(outcome, result.is_some(), &dir)
}

/// Warn, after the summary, of the choice of `directions: auto` or of a
/// direction error over 2 % of the peak q.
fn warn_direction_error(r: &RunResult) {
    let de = &r.summary.direction_error;
    let choice = r.summary.directions_choice.as_ref();
    if let Some(w) = choice.and_then(|c| c.warning()) {
        eprintln!("hbond: warning: {w}");
    } else if choice.is_none() && de.relative_to_peak_q > 0.02 {
        eprintln!(
            "hbond: warning: the estimated direction error is {:.1} % of peak q; \
             about {} directions would bring it under 0.5 % (--set fabric.directions={})",
            100.0 * de.relative_to_peak_q,
            de.directions_for_half_percent,
            de.directions_for_half_percent
        );
    }
}

/// The exit status of a run that ended with `outcome`, with a result
/// (`kept`) or none, in `dir`: 130 when interrupted, 2 on an error.
fn status(outcome: Result<(), RunError>, kept: bool, dir: &Path) -> Result<(), Fail> {
    match outcome {
        Ok(()) => Ok(()),
        Err(e) if e.is_interrupt() && !kept => Err(Fail(
            // Only the pilot of `directions: auto` stops with no result.
            format!(
                "{e} in the pilot of `fabric.directions: auto`, before the run began: \
                 nothing was written to {}",
                dir.display()
            ),
            130,
        )),
        Err(e) if e.is_interrupt() => {
            let resume = if dir.join(hbond_io::run::CHECKPOINT_FILE).exists() {
                format!("; `hbond resume {}` continues it", dir.display())
            } else {
                String::new()
            };
            Err(Fail(
                format!(
                    "{e}: stopped, and wrote the results computed so far to {}{resume}",
                    dir.display()
                ),
                130,
            ))
        }
        Err(e) => {
            let kept = if kept {
                format!("; the results so far are in {}", dir.display())
            } else {
                String::new()
            };
            Err(Fail::new(format!("{e}{kept}")))
        }
    }
}
