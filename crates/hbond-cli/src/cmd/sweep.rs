//! `hbond sweep`: a scene run for every combination of parameter values,
//! in parallel, into one sweep directory; refused, replaced or resumed when
//! the directory holds an earlier sweep. The grid and its runs are
//! [`crate::sweep_runner`]'s; this module owns the command line, the cost
//! check, the progress and the table printed at the end.

use super::cost::{cost_detail, duration, refuse_large, run_cost, size, OUTPUT_LIMIT};
use super::{interrupt_flag, out, plot::plot_files, progress, refuse_repeats, scene_text, Fail};
use crate::sweep_runner::{self as sweep, Axis, SweepOptions, SweepRow, SweepStatus};
use clap::Args;
use hbond_io::scene;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::sync::{Arc, Mutex};
use std::time::Instant;

/// The arguments of `hbond sweep`.
#[derive(Args)]
pub struct SweepArgs {
    /// The scene file (YAML) or a built-in scene's name. Omit it for the default scene.
    scene: Option<PathBuf>,
    /// A swept key and its values, KEY=V1,V2,... (repeat for a Cartesian product;
    /// a single value is a fixed override).
    #[arg(long = "set", value_name = "KEY=V1,V2,...", value_parser = sweep::parse_set)]
    set: Vec<Axis>,
    /// Linked keys that move together, K1,K2=V1,V2,... (every key takes each value)
    /// or K1,K2=A1:B1,A2:B2,... (one value per key): one axis of the product, zipped,
    /// after the --set axes.
    #[arg(long = "link", value_name = "K1,K2=V1,V2,...", value_parser = sweep::parse_link)]
    link: Vec<Axis>,
    /// Sweep directory (default: hbond-out/NAME-sweep); each run gets a directory in it.
    #[arg(short, long, value_name = "DIR")]
    output: Option<PathBuf>,
    /// Runs at once (default: one per core).
    #[arg(short, long, value_name = "N", default_value_t = 0)]
    jobs: usize,
    /// Print nothing but errors.
    #[arg(short, long)]
    quiet: bool,
    /// Overlay the q–ε1 curves of the runs at the end.
    #[arg(long)]
    plot: bool,
    /// Run even when the output of all runs is estimated above 1 GB (without it, such a
    /// sweep is refused).
    #[arg(long)]
    yes: bool,
    /// Replace the sweep (or run) in the sweep directory: its sweep.csv, sweep.yaml,
    /// figures and run directories go first (no other file is touched).
    #[arg(long, conflicts_with = "resume")]
    force: bool,
    /// Go on with the interrupted sweep in the sweep directory: the grid and the scene must
    /// be those of its sweep.yaml; the finished runs are kept and only the others run.
    /// A new directory just starts.
    #[arg(long)]
    resume: bool,
}

/// `hbond sweep`.
pub fn sweep(a: SweepArgs) -> Result<(), Fail> {
    let existing = match (a.force, a.resume) {
        (true, _) => sweep::Existing::Replace,
        (_, true) => sweep::Existing::Resume,
        _ => sweep::Existing::Refuse,
    };
    let (text, origin) = scene_text(a.scene.as_ref())?;
    let (fixed, axes) = fixed_and_swept(a.set, a.link)?;
    let base =
        scene::from_str_with(&text, &fixed).map_err(|e| Fail::new(format!("{origin}: {e}")))?;
    let plan = sweep::Sweep::new(axes).map_err(|e| Fail::new(e.to_string()))?;
    let dir = a
        .output
        .unwrap_or_else(|| PathBuf::from("hbond-out").join(format!("{}-sweep", base.name)));
    let runs = plan.len();
    // The cost of every run together, before any starts.
    let scenes = plan
        .resolve(&text, &fixed)
        .map_err(|e| Fail::new(format!("{origin}: {e}")))?;
    let cost = scenes
        .iter()
        .map(run_cost)
        .fold((0.0, 0.0), |a, b| (a.0 + b.0, a.1 + b.1));
    refuse_large(
        "this sweep",
        cost,
        base.output.every,
        &format!(
            "{runs} runs; the scene before its swept keys: {}",
            cost_detail(&base)
        ),
        a.yes,
    )?;
    let interrupt = interrupt_flag();
    let opts = SweepOptions {
        dir: dir.clone(),
        jobs: a.jobs,
        interrupt: Some(interrupt.clone()),
        existing,
    };
    let resuming =
        existing == sweep::Existing::Resume && dir.join(hbond_io::sweep_dir::CSV_FILE).exists();
    // An earlier sweep or run in `dir` is refused here, before anything is
    // written, unless --force or --resume.
    let open = sweep::open_sweep(&text, &fixed, &plan, &opts).map_err(|e| match e {
        sweep::RunSweepError::Sweep(
            e @ (sweep::SweepError::Dir(_) | sweep::SweepError::Mismatch { .. }),
        ) => Fail::new(e.to_string()),
        e => Fail::new(format!("{origin}: {e}")),
    })?;
    let kept = open.done().len();
    if !a.quiet && resuming {
        eprintln!(
            "hbond: resuming the sweep in {}: {kept} of {runs} runs finished before, {} to run",
            dir.display(),
            open.to_run()
        );
    }
    if !a.quiet && (cost.0 > 600.0 || cost.1 > OUTPUT_LIMIT) {
        eprintln!(
            "hbond: this sweep is large: about {} of computing and {} of output in all ({runs} runs); \
             Ctrl-C stops it and keeps the rows of the runs finished",
            duration(cost.0),
            size(cost.1)
        );
    }
    let kept_bad = open
        .done()
        .iter()
        .filter(|r| r.status != SweepStatus::Completed)
        .count();
    let tally = Tally::new(a.quiet, runs, kept, kept_bad);
    let rows = open
        .run(&opts, &|r: &SweepRow| tally.done(r))
        .map_err(|e| Fail::new(format!("{origin}: {e}")))?;
    if let Some(b) = &tally.bar {
        b.finish_and_clear();
    }
    if !a.quiet {
        out(&table(
            &base.name,
            &rows,
            kept,
            tally.t0.elapsed().as_secs_f64(),
            &dir,
        ))?;
    }
    if a.plot {
        plot_files(&dir, a.quiet)?;
    }
    status(&rows, runs, &dir, &interrupt)
}

/// `--set`-style overrides: a value per key.
type Overrides = Vec<(String, String)>;

/// The `--set` and `--link` axes, each key given once, parted into the
/// fixed overrides (an axis of a single point, a pair per key) and the
/// swept axes, of which there must be one at least.
fn fixed_and_swept(set: Vec<Axis>, link: Vec<Axis>) -> Result<(Overrides, Vec<Axis>), Fail> {
    // Each key once, whether fixed or swept, by --set or by --link.
    let flags: Vec<(String, String)> = set
        .iter()
        .map(|a| ("--set", a))
        .chain(link.iter().map(|a| ("--link", a)))
        .flat_map(|(flag, a)| {
            let values: Vec<String> = a.points.iter().map(|p| p.join(":")).collect();
            let text = format!("{flag} {}={}", a.keys.join(","), values.join(","));
            a.keys.iter().map(move |k| (k.clone(), text.clone()))
        })
        .collect();
    refuse_repeats(&flags, "its values as one `--set KEY=V1,V2,...`")?;
    // An axis of a single point is a fixed override of each of its keys.
    let (fixed, axes): (Vec<Axis>, Vec<Axis>) =
        set.into_iter().chain(link).partition(|a| a.len() == 1);
    if axes.is_empty() {
        let given = if fixed.is_empty() {
            "no --set or --link was given".to_string()
        } else {
            "every --set and --link given has one value, a fixed override".to_string()
        };
        return Err(Fail::new(format!(
            "a sweep needs a swept key: give at least one `--set KEY=V1,V2,...` (or `--link \
             K1,K2=V1,V2,...`) with two values or more; {given}. A single run is `hbond run`, \
             which takes the same `--set KEY=VALUE`"
        )));
    }
    let fixed: Vec<(String, String)> = fixed
        .into_iter()
        .flat_map(|a| a.keys.into_iter().zip(a.points[0].clone()))
        .collect();
    Ok((fixed, axes))
}

/// The progress of a sweep: its bar, or a line every
/// [`progress::log_every`] seconds in a log.
struct Tally {
    quiet: bool,
    runs: usize,
    kept: usize,
    bar: Option<indicatif::ProgressBar>,
    t0: Instant,
    log_every: f64,
    /// (runs done, runs not completed, seconds at the last log line)
    counts: Mutex<(usize, usize, f64)>,
}

impl Tally {
    /// The progress of `runs` runs, `kept` of them finished before
    /// (`kept_bad` of which did not complete).
    fn new(quiet: bool, runs: usize, kept: usize, kept_bad: usize) -> Tally {
        Tally {
            quiet,
            runs,
            kept,
            bar: progress::bar(quiet, runs as u64, kept as u64, progress::SWEEP_TEMPLATE),
            t0: Instant::now(),
            log_every: progress::log_every(),
            counts: Mutex::new((kept, kept_bad, 0.0)),
        }
    }

    /// Count the run `r`, done.
    fn done(&self, r: &SweepRow) {
        let Ok(mut t) = self.counts.lock() else {
            return;
        };
        t.0 += 1;
        t.1 += usize::from(r.status != SweepStatus::Completed);
        if let Some(b) = &self.bar {
            b.inc(1);
            b.set_message(format!(
                "last: {} {}",
                r.combination.label,
                r.status.as_str()
            ));
        } else if !self.quiet {
            let el = self.t0.elapsed().as_secs_f64();
            if el - t.2 >= self.log_every && t.0 < self.runs {
                t.2 = el;
                let left = el * (self.runs - t.0) as f64 / (t.0 - self.kept) as f64;
                eprintln!(
                    "hbond: sweep: {}/{} runs done ({} did not complete), {} elapsed, about {} left",
                    t.0,
                    self.runs,
                    t.1,
                    duration(el),
                    duration(left)
                );
            }
        }
    }
}

/// The table printed at the end of the sweep `name`: a row per run, with
/// its status, its peak and its failures; `kept` runs were finished
/// before, the others took `wall_s`.
fn table(name: &str, rows: &[SweepRow], kept: usize, wall_s: f64, dir: &Path) -> String {
    let done = rows
        .iter()
        .filter(|r| r.status == SweepStatus::Completed)
        .count();
    let mut t = format!(
        "sweep {}: {} runs, {} completed, in {:.2} s{}\n",
        name,
        rows.len(),
        done,
        wall_s,
        if kept > 0 {
            format!(
                " ({kept} runs kept from before, {} run now)",
                rows.len() - kept
            )
        } else {
            String::new()
        }
    );
    // ε1 at the peak as `hbond run` gives it: from the start of the
    // peak's stage first, then the total.
    t.push_str(
        "  run   status       peak q [kPa]  at ε1 [%] of its stage (total)  failures c/t/s  parameters\n",
    );
    for r in rows {
        let (pq, pe) = match (r.peak_q, r.peak_eps11_stage, r.peak_eps11) {
            (Some(q), Some(e), Some(total)) => (
                format!("{:.1}", q / 1e3),
                format!("{:.3} ({:.3})", 100.0 * e, 100.0 * total),
            ),
            _ => ("-".into(), "-".into()),
        };
        t.push_str(&format!(
            "  {:<5} {:<12} {:>12}  {:>30}  {:>14}  {}\n",
            r.combination.run,
            r.status.as_str(),
            pq,
            pe,
            format!("{}/{}/{}", r.failures[0], r.failures[1], r.failures[2]),
            r.combination.label
        ));
    }
    t.push_str(&format!(
        "  results in  {} (sweep.csv, one directory per run)\n",
        dir.display()
    ));
    t
}

/// The exit status of a sweep of `runs` runs that wrote `rows` to `dir`:
/// 130 when interrupted, 2 when a run did not complete (each named).
fn status(
    rows: &[SweepRow],
    runs: usize,
    dir: &Path,
    interrupt: &Arc<AtomicBool>,
) -> Result<(), Fail> {
    if sweep::interrupted(&Some(interrupt.clone())) {
        return Err(Fail(
            format!(
                "sweep interrupted after {} of {} runs; their results are in {}",
                rows.len(),
                runs,
                dir.display()
            ),
            130,
        ));
    }
    let bad: Vec<&SweepRow> = rows
        .iter()
        .filter(|r| r.status != SweepStatus::Completed)
        .collect();
    if !bad.is_empty() {
        let mut msg = format!(
            "{} of {} runs did not complete (see {}):",
            bad.len(),
            rows.len(),
            dir.join("sweep.csv").display()
        );
        for r in bad {
            msg.push_str(&format!(
                "\n  run {} ({}): {}",
                r.combination.run, r.combination.label, r.message
            ));
        }
        return Err(Fail::new(msg));
    }
    Ok(())
}
