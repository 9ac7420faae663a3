//! `hbond`: run H-bond loading paths from YAML scenes, plot them and sweep
//! their parameters.
//!
//! Exit codes: 0 on success, 2 on any error, 130 when interrupted (Ctrl-C).
//! A broken pipe on standard output is not an error.

use clap::{CommandFactory, Parser, Subcommand};
use hbond_cli::plot;
use hbond_cli::sweep::{self, Axis, SweepOptions, SweepRow, SweepStatus};
use hbond_core::driver::probe::{ProbeControl, ProbeStatus};
use hbond_core::FailureMode;
use hbond_io::probe::{probe_scene, write_probe, ProbeRequest};
use hbond_io::rows::Row;
use hbond_io::run::{run_scene, Progress, RunError, RunOptions};
use hbond_io::scene::{self, Scene};
use hbond_io::schema;
use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Instant;

#[derive(Parser)]
#[command(
    name = "hbond",
    version,
    about = "The H-bond model of cemented granular materials",
    long_about = "The H-bond model of cemented granular materials: run loading paths on \
                  one material point from YAML scenes, plot the results and sweep parameters.\n\n\
                  Exit codes: 0 on success, 2 on an error, 130 when interrupted.",
    after_help = "Start with `hbond run` (the paper's bonded biaxial test), then `hbond plot hbond-out/paper-biaxial-bonded`.\n\
                  `hbond example` lists the built-in scenes, `hbond schema` every scene key."
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run a scene (the built-in default, the paper's bonded biaxial test, if none is given).
    Run {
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
    },
    /// Continue an interrupted run from the checkpoint in its directory (see `run
    /// --checkpoint-every`): its files become those of a run never stopped.
    Resume {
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
    },
    /// Check a scene without running it and print the resolved scene.
    Validate {
        /// The scene file (YAML) or a built-in scene's name. Omit it for the default scene.
        scene: Option<PathBuf>,
        /// Override a scalar of the scene by its dotted path.
        #[arg(long = "set", value_name = "KEY=VALUE", value_parser = scene::parse_assignment)]
        set: Vec<(String, String)>,
    },
    /// Draw SVG figures of a run directory, or overlay the runs of a sweep directory.
    Plot {
        /// A run's output directory (with history.csv) or a sweep's (with sweep.csv);
        /// default: the default scene's, hbond-out/paper-biaxial-bonded.
        dir: Option<PathBuf>,
        /// Do not list the figures written.
        #[arg(short, long)]
        quiet: bool,
    },
    /// Run a scene for every combination of parameter values, in parallel.
    Sweep {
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
    },
    /// Probe a scene's state: run it up to a stage (and a step of it), impose small strain or
    /// stress increments in every direction of the (11, 22) plane, each from a copy of that
    /// state, and write probe.csv (one row per direction, with its second-order work w2).
    Probe {
        /// The scene file (YAML) or a built-in scene's name.
        scene: PathBuf,
        /// The stage to probe at the end of: its name, or its number from 1.
        #[arg(long, value_name = "STAGE")]
        after: String,
        /// Probe at this step of the stage (from 1) instead of its last.
        #[arg(long, value_name = "N")]
        step: Option<usize>,
        /// Number of directions ψ = 360° i / N.
        #[arg(long, value_name = "N", default_value_t = 36)]
        directions: usize,
        /// Magnitude of a probe: a strain, or a stress in Pa with --control stress [default:
        /// 1e-5 for strain probes, 1e-4 |p| Pa for stress probes, p the mean stress probed].
        #[arg(long, value_name = "SIZE", allow_hyphen_values = true)]
        size: Option<f64>,
        /// strain: dε = size (cos ψ, sin ψ, 0); stress: dσ = size (cos ψ, sin ψ) [Pa], σ12 held.
        #[arg(long, value_name = "strain|stress", default_value = "strain", value_parser = parse_probe_control)]
        control: ProbeControl,
        /// Output directory (default: the scene's `output.dir`, or hbond-out/NAME).
        #[arg(short, long, value_name = "DIR")]
        output: Option<PathBuf>,
        /// Override a scalar of the scene by its dotted path.
        #[arg(long = "set", value_name = "KEY=VALUE", value_parser = scene::parse_assignment)]
        set: Vec<(String, String)>,
        /// Print nothing but errors.
        #[arg(short, long)]
        quiet: bool,
        /// Also draw probe_envelope.svg (the response envelope) and probe_w2.svg (w2 against ψ).
        #[arg(long)]
        plot: bool,
        /// Replace an earlier probe's probe.csv and figures in the output directory.
        #[arg(long)]
        force: bool,
    },
    /// List the built-in scenes, or print one as YAML.
    Example {
        /// The scene to print.
        name: Option<String>,
    },
    /// Print every scene key with its type, default, unit and meaning.
    Schema,
    /// Print a shell completion script, e.g. `hbond completions bash > /etc/bash_completion.d/hbond`.
    Completions {
        /// The shell.
        shell: clap_complete::Shell,
    },
}

/// An error for the user, with the exit code.
struct Fail(String, u8);

impl Fail {
    fn new(msg: impl Into<String>) -> Self {
        Fail(msg.into(), 2)
    }
}

/// Write to standard output; a closed pipe (`hbond schema | head`) ends quietly.
fn out(text: &str) -> Result<(), Fail> {
    let mut o = std::io::stdout().lock();
    match o.write_all(text.as_bytes()).and_then(|_| o.flush()) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => std::process::exit(0),
        Err(e) => Err(Fail::new(format!("cannot write to standard output: {e}"))),
    }
}

/// The YAML text of a scene: a file, a built-in scene by name (a file of
/// that name takes precedence), or the built-in default.
fn scene_text(path: Option<&PathBuf>) -> Result<(String, String), Fail> {
    match path {
        Some(p) => scene::read_source(&p.to_string_lossy())
            .map(|(t, src)| (t, src.to_string()))
            .map_err(|e| Fail::new(e.message)),
        None => Ok((scene::BUILTIN[0].1.to_string(), "default scene".into())),
    }
}

fn load(path: Option<&PathBuf>, set: &[(String, String)]) -> Result<Scene, Fail> {
    let flags: Vec<(String, String)> = set
        .iter()
        .map(|(k, v)| (k.clone(), format!("--set {k}={v}")))
        .collect();
    refuse_repeats(
        &flags,
        "several values are a sweep: `hbond sweep --set KEY=V1,V2,...`",
    )?;
    let (text, origin) = scene_text(path)?;
    scene::from_str_with(&text, set).map_err(|e| Fail::new(format!("{origin}: {e}")))
}

/// Refuse two flags that set the same scene value (`stages[1].steps` and
/// `stages.1.steps` are one), which would otherwise keep the last
/// silently. `flags` holds each key and the text of its flag.
fn refuse_repeats(flags: &[(String, String)], hint: &str) -> Result<(), Fail> {
    for (i, (k, flag)) in flags.iter().enumerate() {
        let key = scene::canonical_path(k);
        if let Some((_, first)) = flags[..i]
            .iter()
            .find(|(k0, _)| scene::canonical_path(k0) == key)
        {
            return Err(Fail::new(format!(
                "`{key}` is set twice, by `{first}` and by `{flag}`; give it once ({hint})"
            )));
        }
    }
    Ok(())
}

/// The estimated output above which `hbond run` and `hbond sweep` refuse
/// to start without `--yes` [bytes]. A long run under it only says so.
const OUTPUT_LIMIT: f64 = 1e9;

/// Refuse a run or sweep (`what`) estimated to write more than
/// [`OUTPUT_LIMIT`] unless `yes`: the message gives the estimate, the
/// limit and the ways on (`--set output.every=N` with the `N` that brings
/// it under the limit, fewer steps or tracked orientations, `--yes`).
fn refuse_large(
    what: &str,
    (time, bytes): (f64, f64),
    every: usize,
    detail: &str,
    yes: bool,
) -> Result<(), Fail> {
    if yes || bytes <= OUTPUT_LIMIT {
        return Ok(());
    }
    let n = (every as f64 * bytes / OUTPUT_LIMIT).ceil() as u64;
    Err(Fail::new(format!(
        "{what} would write about {} of output ({detail}; about {} of computing), over the limit \
         of {} for a start without --yes. Write fewer history rows (--set output.every={n}: a row \
         every {n} steps), run fewer steps, or track fewer orientations \
         (output.track_orientations_deg: each adds a cells.csv row to every history row); \
         or give --yes to run it as it is",
        size(bytes),
        duration(time),
        size(OUTPUT_LIMIT),
    )))
}

/// How a scene's estimate is made up: its steps, directions, row period
/// and tracked orientations.
fn estimate_detail(scene: &Scene) -> String {
    let steps: usize = scene.stages.iter().map(|s| s.steps()).sum();
    let every = match scene.output.every {
        1 => "every step".to_string(),
        n => format!("every {n} steps"),
    };
    let tracked = match scene.output.track_orientations_deg.len() {
        0 => String::new(),
        1 => ", 1 tracked orientation".to_string(),
        n => format!(", {n} tracked orientations"),
    };
    format!(
        "{steps} steps at {} directions, a history row {every}{tracked}",
        scene.fabric.directions
    )
}

/// A Ctrl-C flag: the first Ctrl-C sets it (the run stops after its current
/// step and writes what it computed); a second one exits at once.
fn interrupt_flag() -> Arc<AtomicBool> {
    let flag = Arc::new(AtomicBool::new(false));
    let f = flag.clone();
    let _ = ctrlc::set_handler(move || {
        if f.swap(true, Ordering::SeqCst) {
            std::process::exit(130);
        }
    });
    flag
}

fn plot_files(dir: &Path, quiet: bool) -> Result<(), Fail> {
    if !dir.is_dir() {
        return Err(Fail::new(format!(
            "{} does not exist: give the output directory of a run (`hbond run -o DIR`) or of a sweep",
            dir.display()
        )));
    }
    let files = plot::plot_dir(dir).map_err(|e| Fail::new(e.to_string()))?;
    if !quiet {
        let mut s = format!("  figures     {} in {}:", files.len(), dir.display());
        for f in &files {
            s.push_str(&format!(
                " {}",
                f.file_name()
                    .map(|n| n.to_string_lossy())
                    .unwrap_or_default()
            ));
        }
        s.push('\n');
        out(&s)?;
    }
    Ok(())
}

/// The files `hbond probe` writes: `probe.csv` and its figures.
const PROBE_FILES: [&str; 3] = [
    hbond_io::rows::ProbeRow::FILE,
    "probe_envelope.svg",
    "probe_w2.svg",
];

/// Make `dir` ready for a new run: refuse when it holds another run's
/// results, unless `force`, which removes them (and their figures, and a
/// probe's `probe.csv`) first. The rule is `hbond_io::dir`'s, which
/// Python's `Result.save` shares.
fn prepare_dir(dir: &Path, force: bool) -> Result<(), Fail> {
    hbond_io::dir::prepare(dir, force, "--force").map_err(|e| Fail::new(e.to_string()))
}

/// The estimated cost of a run: wall time [s] and output size [bytes].
fn estimate(scene: &Scene) -> (f64, f64) {
    // Measured on the default scene: about 75 ns per cell update on one
    // core, about 3 evaluations per stress-controlled step; a history row
    // is about 330 bytes, a cell row about 250.
    let cells = scene.fabric.directions as f64;
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get()) as f64;
    let steps: f64 = scene.stages.iter().map(|s| s.steps() as f64).sum();
    let time = steps * cells * 3.0 * 75e-9 / threads.clamp(1.0, 2.0);
    let rows = steps / scene.output.every as f64;
    let bytes = rows * (330.0 + 250.0 * scene.output.track_orientations_deg.len() as f64);
    (time, bytes)
}

/// `1.2 h`, `14 min`, `35 s`.
fn duration(s: f64) -> String {
    if s >= 5400.0 {
        format!("{:.1} h", s / 3600.0)
    } else if s >= 90.0 {
        format!("{:.0} min", s / 60.0)
    } else {
        format!("{s:.0} s")
    }
}

/// `3.1 GB`, `120 MB`.
fn size(b: f64) -> String {
    if b >= 1e9 {
        format!("{:.1} GB", b / 1e9)
    } else {
        format!("{:.0} MB", b / 1e6)
    }
}

/// One progress line, for a log (standard error not a terminal).
fn progress_line(p: &Progress<'_>, elapsed: f64) -> String {
    let frac = p.step as f64 / p.total_steps.max(1) as f64;
    let left = if frac > 0.0 {
        format!(", about {} left", duration(elapsed * (1.0 - frac) / frac))
    } else {
        String::new()
    };
    format!(
        "hbond: {}step {}/{} ({:.1} %), stage {}, ε1 = {:.3} %, q = {:.1} kPa, {} bonds broken, {} elapsed{left}",
        if p.pilot { "pilot of directions: auto, " } else { "" },
        p.step,
        p.total_steps,
        100.0 * frac,
        p.stage,
        100.0 * p.record.strain[0],
        p.record.q / 1e3,
        p.failures,
        duration(elapsed)
    )
}

/// The summary printed at the end of a run.
fn summary_text(s: &hbond_io::output::Summary, dir: &Path) -> String {
    let f = &s.failures;
    let mut t = format!("{}: {}\n", s.name, s.status);
    let de = &s.direction_error;
    let what = if s.peak.q < 0.0 {
        "extreme q"
    } else {
        "peak q    "
    };
    if de.q_negligible {
        t.push_str(&format!(
            "  peak q      none: |q| stays under {} % of the peak |p| (at most {:.1e} Pa)\n",
            num(100.0 * hbond_io::output::Q_NEGLIGIBLE, 1),
            s.peak.q.abs()
        ));
    } else {
        t.push_str(&format!(
            "  {what}  {} kPa at ε1 = {} % from the start of stage `{}` ({} % total, step {})\n",
            num(s.peak.q / 1e3, 1),
            num(100.0 * s.peak.eps11_stage, 4),
            s.peak.stage,
            num(100.0 * s.peak.eps11, 4),
            s.peak.step
        ));
    }
    t.push_str(&format!(
        "  failures    {} bond failure events: compression {}, traction {}, shear {} \
         (bond 1, the 4 inclined contacts of a cell: {}/{}/{}; bond 2, its 2 axial contacts: {}/{}/{})\n",
        f.total,
        f.by_mode(FailureMode::Compression),
        f.by_mode(FailureMode::Traction),
        f.by_mode(FailureMode::Shear),
        f.contact1.compression,
        f.contact1.traction,
        f.contact1.shear,
        f.contact2.compression,
        f.contact2.traction,
        f.contact2.shear,
    ));
    if let Some(last) = &s.final_state {
        t.push_str(&format!(
            "  final       q = {} kPa, ε1 = {} % total; bond failure ratio {} % \
             (of all contacts, weighted: a cell counts its 4 inclined and 2 axial contacts)\n",
            num(last.q / 1e3, 1),
            num(100.0 * last.strain[0], 4),
            num(100.0 * last.bond_failure_ratio, 2)
        ));
        t.push_str(&format!(
            "  active      {} % of the cells (weighted)\n",
            num(100.0 * last.active_fraction, 2)
        ));
    }
    let marked = if de.unreliable_steps > 0 {
        format!(
            "; {} of {} steps marked unreliable, column q_error_reliable",
            de.unreliable_steps, s.steps
        )
    } else {
        String::new()
    };
    let (relative, of) = if de.q_negligible {
        (de.relative_to_peak_p, "peak |p|, q being negligible")
    } else {
        (de.relative_to_peak_q, "peak q")
    };
    t.push_str(&format!(
        "  direction error ≈ {} % of {of} (the run's estimate of its error in the orientations, column q_error{marked})\n",
        num(100.0 * relative, 2)
    ));
    if let Some(c) = &s.directions_choice {
        t.push_str(&format!(
            "  directions  {} chosen by `auto` for a target of {} %: {}\n",
            c.directions,
            num(100.0 * c.target, 2),
            c.reason
        ));
    }
    t.push_str(&format!(
        "  wall time   {:.3} s ({} steps)\n",
        s.wall_time_s, s.steps
    ));
    t.push_str(&format!(
        "  results in  {} (history.csv, failures.csv, cells.csv, summary.json, scene.yaml)\n",
        dir.display()
    ));
    t
}

/// A number with `digits` decimals, `0` for zero, and no sign when it
/// rounds to zero (round-off of −1e-14 is `0.0`, not `-0.0`).
fn num(x: f64, digits: usize) -> String {
    if x == 0.0 {
        return "0".into();
    }
    let t = format!("{x:.digits$}");
    match t.strip_prefix('-') {
        Some(abs) if abs.chars().all(|c| c == '0' || c == '.') => abs.to_string(),
        _ => t,
    }
}

/// How `hbond run` and `hbond resume` report and end a run.
struct Report {
    quiet: bool,
    plot: bool,
    checkpoint_every: usize,
}

#[allow(clippy::too_many_arguments)]
fn cmd_run(
    path: Option<PathBuf>,
    output: Option<PathBuf>,
    set: Vec<(String, String)>,
    quiet: bool,
    with_plot: bool,
    force: bool,
    checkpoint_every: Option<u64>,
    yes: bool,
) -> Result<(), Fail> {
    let mut scene = load(path.as_ref(), &set)?;
    refuse_large(
        "this run",
        estimate(&scene),
        scene.output.every,
        &estimate_detail(&scene),
        yes,
    )?;
    let dir = output.unwrap_or_else(|| scene.output_dir());
    // The saved scene.yaml names the directory its results are in.
    scene.output.dir = Some(dir.clone());
    prepare_dir(&dir, force)?;
    let report = Report {
        quiet,
        plot: with_plot,
        checkpoint_every: checkpoint_every.map_or(0, |n| n as usize),
    };
    execute(&scene, &dir, &report, |opts| run_scene(&scene, opts))
}

fn cmd_resume(dir: PathBuf, quiet: bool, with_plot: bool, every: Option<u64>) -> Result<(), Fail> {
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
    if let (false, Ok(at)) = (quiet, hbond_io::run::resume_from(&dir)) {
        out(&resume_line(&at, &dir))?;
    }
    let report = Report {
        quiet,
        plot: with_plot,
        checkpoint_every: every.map_or(0, |n| n as usize),
    };
    execute(&scene, &dir, &report, |opts| {
        hbond_io::run::resume_run(&dir, opts)
    })
}

/// `resuming DIR after step 600 of 1100: stage 2 `shear`, its step 500 of
/// 1000, at ε1 = 0.0500 % from the start of the stage (0.1234 % total)`.
fn resume_line(at: &hbond_io::run::ResumeFrom, dir: &Path) -> String {
    let stage = if at.stage_done == 0 {
        format!(
            "at the start of stage {} `{}` ({} steps), at ε1 = {} % total",
            at.stage_number,
            at.stage,
            at.stage_steps,
            num(100.0 * at.eps11, 4)
        )
    } else {
        format!(
            "stage {} `{}`, its step {} of {}, at ε1 = {} % from the start of the stage ({} % total)",
            at.stage_number,
            at.stage,
            at.stage_done,
            at.stage_steps,
            num(100.0 * at.eps11_stage, 4),
            num(100.0 * at.eps11, 4)
        )
    };
    format!(
        "resuming {} after step {} of {}: {stage}\n",
        dir.display(),
        at.step,
        at.total_steps
    )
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
    let (time, bytes) = estimate(scene);
    if !quiet && (time > 600.0 || bytes > OUTPUT_LIMIT) {
        eprintln!(
            "hbond: this run is large: about {} of computing and {} of output \
             ({} steps at {} directions, a history row every {} steps); Ctrl-C stops it and keeps the results",
            duration(time),
            size(bytes),
            scene.stages.iter().map(|s| s.steps()).sum::<usize>(),
            scene.fabric.directions,
            scene.output.every
        );
    }
    let interrupt = interrupt_flag();
    let terminal = std::io::stderr().is_terminal();
    let bar = (!quiet && terminal).then(|| {
        let total: usize = scene.stages.iter().map(|s| s.steps()).sum();
        let b = indicatif::ProgressBar::new(total as u64);
        b.set_style(
            indicatif::ProgressStyle::with_template(
                "[{elapsed_precise}] {bar:30.cyan/blue} {percent:>3}% {pos}/{len}, {eta} left  {msg}",
            )
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
            .progress_chars("=> "),
        );
        b
    });
    let t0 = Instant::now();
    let mut last_line = 0.0f64;
    let log_every = std::env::var("HBOND_PROGRESS_SECONDS")
        .ok()
        .and_then(|v| v.parse::<f64>().ok())
        .unwrap_or(5.0);
    let mut on_progress = |p: &Progress<'_>| {
        if let Some(b) = &bar {
            b.set_position(p.step as u64);
            b.set_message(format!(
                "{}{}  ε1 = {:.3} %  q = {:.1} kPa  broken = {}",
                if p.pilot {
                    "pilot of directions: auto, "
                } else {
                    ""
                },
                p.stage,
                100.0 * p.record.strain[0],
                p.record.q / 1e3,
                p.failures
            ));
        } else if !quiet {
            let el = t0.elapsed().as_secs_f64();
            if el - last_line >= log_every {
                last_line = el;
                eprintln!("{}", progress_line(p, el));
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
    if !quiet {
        if let Some(r) = &result {
            out(&summary_text(&r.summary, &dir))?;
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
    }
    if with_plot && result.is_some() {
        plot_files(&dir, quiet)?;
    }
    match outcome {
        Ok(()) => Ok(()),
        Err(e) if e.is_interrupt() && result.is_none() => Err(Fail(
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
            let kept = if result.is_some() {
                format!("; the results so far are in {}", dir.display())
            } else {
                String::new()
            };
            Err(Fail::new(format!("{e}{kept}")))
        }
    }
}

#[allow(clippy::too_many_arguments)]
fn cmd_sweep(
    path: Option<PathBuf>,
    set: Vec<Axis>,
    link: Vec<Axis>,
    output: Option<PathBuf>,
    jobs: usize,
    quiet: bool,
    with_plot: bool,
    yes: bool,
    existing: sweep::Existing,
) -> Result<(), Fail> {
    let (text, origin) = scene_text(path.as_ref())?;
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
    let base =
        scene::from_str_with(&text, &fixed).map_err(|e| Fail::new(format!("{origin}: {e}")))?;
    let plan = sweep::Sweep::new(axes).map_err(|e| Fail::new(e.to_string()))?;
    let dir =
        output.unwrap_or_else(|| PathBuf::from("hbond-out").join(format!("{}-sweep", base.name)));
    let runs = plan.len();
    // The cost of every run together, before any starts.
    let scenes = plan
        .resolve(&text, &fixed)
        .map_err(|e| Fail::new(format!("{origin}: {e}")))?;
    let cost = scenes
        .iter()
        .map(estimate)
        .fold((0.0, 0.0), |a, b| (a.0 + b.0, a.1 + b.1));
    refuse_large(
        "this sweep",
        cost,
        base.output.every,
        &format!(
            "{runs} runs; the scene before its swept keys: {}",
            estimate_detail(&base)
        ),
        yes,
    )?;
    let interrupt = interrupt_flag();
    let opts = SweepOptions {
        dir: dir.clone(),
        jobs,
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
    if !quiet && resuming {
        eprintln!(
            "hbond: resuming the sweep in {}: {kept} of {runs} runs finished before, {} to run",
            dir.display(),
            open.to_run()
        );
    }
    if !quiet && (cost.0 > 600.0 || cost.1 > OUTPUT_LIMIT) {
        eprintln!(
            "hbond: this sweep is large: about {} of computing and {} of output in all ({runs} runs); \
             Ctrl-C stops it and keeps the rows of the runs finished",
            duration(cost.0),
            size(cost.1)
        );
    }
    let bar = (!quiet && std::io::stderr().is_terminal()).then(|| {
        let b = indicatif::ProgressBar::new(runs as u64);
        b.set_position(kept as u64);
        b.set_style(
            indicatif::ProgressStyle::with_template(
                "[{elapsed_precise}] {bar:30.cyan/blue} {pos}/{len} runs, {eta} left {msg}",
            )
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
            .progress_chars("=> "),
        );
        b
    });
    let t0 = Instant::now();
    let log_every = std::env::var("HBOND_PROGRESS_SECONDS")
        .ok()
        .and_then(|v| v.parse::<f64>().ok())
        .unwrap_or(5.0);
    // (runs done, runs not completed, seconds at the last log line)
    let kept_bad = open
        .done()
        .iter()
        .filter(|r| r.status != SweepStatus::Completed)
        .count();
    let tally = std::sync::Mutex::new((kept, kept_bad, 0.0f64));
    let on_done = |r: &SweepRow| {
        let Ok(mut t) = tally.lock() else { return };
        t.0 += 1;
        t.1 += usize::from(r.status != SweepStatus::Completed);
        if let Some(b) = &bar {
            b.inc(1);
            b.set_message(format!(
                "last: {} {}",
                r.combination.label,
                r.status.as_str()
            ));
        } else if !quiet {
            let el = t0.elapsed().as_secs_f64();
            if el - t.2 >= log_every && t.0 < runs {
                t.2 = el;
                let left = el * (runs - t.0) as f64 / (t.0 - kept) as f64;
                eprintln!(
                    "hbond: sweep: {}/{} runs done ({} did not complete), {} elapsed, about {} left",
                    t.0,
                    runs,
                    t.1,
                    duration(el),
                    duration(left)
                );
            }
        }
    };
    let rows = open
        .run(&opts, &on_done)
        .map_err(|e| Fail::new(format!("{origin}: {e}")))?;
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    let done = rows
        .iter()
        .filter(|r| r.status == SweepStatus::Completed)
        .count();
    if !quiet {
        let mut t = format!(
            "sweep {}: {} runs, {} completed, in {:.2} s{}\n",
            base.name,
            rows.len(),
            done,
            t0.elapsed().as_secs_f64(),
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
        for r in &rows {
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
        out(&t)?;
    }
    if with_plot {
        plot_files(&dir, quiet)?;
    }
    if sweep::interrupted(&Some(interrupt)) {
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

fn parse_probe_control(s: &str) -> Result<ProbeControl, String> {
    s.parse().map_err(|e: hbond_core::HbondError| e.to_string())
}

fn cmd_probe(
    scene: &PathBuf,
    req: ProbeRequest,
    output: Option<PathBuf>,
    set: &[(String, String)],
    quiet: bool,
    draw: bool,
    force: bool,
) -> Result<(), Fail> {
    let s = load(Some(scene), set)?;
    let dir = output.unwrap_or_else(|| s.output_dir());
    // An earlier probe's files: refused, or removed with --force (its
    // figures too, which a probe without --plot would leave stale).
    let earlier: Vec<&str> = PROBE_FILES
        .iter()
        .copied()
        .filter(|f| dir.join(f).exists())
        .collect();
    if !earlier.is_empty() && !force {
        return Err(Fail::new(format!(
            "{} holds an earlier probe ({}); give another directory with -o DIR, \
             or --force to replace it",
            dir.display(),
            earlier.join(", ")
        )));
    }
    let p = probe_scene(&s, &req).map_err(|e| Fail::new(e.to_string()))?;
    hbond_io::output::remove_files(&dir, earlier).map_err(|e| Fail::new(e.to_string()))?;
    let path = write_probe(&dir, &p.rows).map_err(|e| Fail::new(e.to_string()))?;
    let figures = if draw {
        let state = format!(
            "{}, stage `{}` step {}, q = {:.1} kPa",
            s.name,
            p.stage,
            p.stage_step,
            p.record.q / 1e3
        );
        plot::plot_probe(&dir, &p.rows, req.control, &state)
            .map_err(|e| Fail::new(e.to_string()))?
    } else {
        Vec::new()
    };
    if !quiet {
        let list = |keep: &dyn Fn(&hbond_io::rows::ProbeRow) -> bool| -> Vec<String> {
            p.rows
                .iter()
                .filter(|r| keep(r))
                .map(|r| format!("{}°", r.angle_deg))
                .collect()
        };
        let none_or = |v: Vec<String>| {
            if v.is_empty() {
                "none".to_string()
            } else {
                v.join(", ")
            }
        };
        let neg = list(&|r| r.ok && r.w2 <= 0.0);
        let all_lost = list(&|r| !r.ok);
        let mut lost = if all_lost.is_empty() {
            "none".to_string()
        } else {
            format!(
                "{} ({} of {})",
                all_lost.join(", "),
                all_lost.len(),
                p.rows.len()
            )
        };
        for (status, why) in [
            (
                ProbeStatus::Unreachable,
                "no strain increment gives that stress direction: the state cannot be \
                 controlled in it (a loss of controllability, not a numerical failure)",
            ),
            (
                ProbeStatus::Jump,
                "the stress direction lies in a jump of the response, at a strain direction \
                 where a cell switches between sliding and sticking",
            ),
            (ProbeStatus::Unsolved, "not solved"),
        ] {
            let dirs = list(&|r| r.status == status);
            if !dirs.is_empty() {
                lost.push_str(&format!("\n  {}: {why}", dirs.join(", ")));
            }
        }
        let beyond: Vec<String> = p
            .rows
            .iter()
            .filter(|r| r.ok && !r.incremental)
            .map(|r| {
                let de = (r.de11 * r.de11 + r.de22 * r.de22 + 2.0 * r.de12 * r.de12).sqrt();
                format!(
                    "{}° (|dε| = {:.2e}, {} bond failures)",
                    r.angle_deg, de, r.failures
                )
            })
            .collect();
        let beyond = if beyond.is_empty() {
            "none".to_string()
        } else {
            format!(
                "{}\n  (the probe crossed a bond failure or a cell collapse: its response is not the \
                 incremental one and grows faster than the probe; take a smaller --size)",
                beyond.join(", ")
            )
        };
        let unit = match req.control {
            ProbeControl::Strain => "",
            ProbeControl::Stress => " Pa",
        };
        let default = match (p.default_size, req.control) {
            (false, _) => String::new(),
            (true, ProbeControl::Strain) => " (the default)".into(),
            (true, ProbeControl::Stress) => format!(
                " (the default: 1e-4 of the mean stress p = {:.4e} Pa)",
                0.5 * (p.record.stress[0] + p.record.stress[1])
            ),
        };
        out(&format!(
            "probed stage `{}` at its step {} (global step {}, q = {:.4e} Pa): {} {} probes of {}{unit}{default}\n\
             w2 <= 0 in: {}\ncannot be held in: {lost}\nnot incremental in: {beyond}\nwrote {}\n",
            p.stage,
            p.stage_step,
            p.record.step,
            p.record.q,
            p.rows.len(),
            req.control.as_str(),
            if (0.01..1e6).contains(&p.size) {
                format!("{}", (p.size * 1e3).round() / 1e3)
            } else {
                format!("{:e}", p.size)
            },
            none_or(neg),
            path.display()
        ))?;
        for f in &figures {
            out(&format!("wrote {}\n", f.display()))?;
        }
    }
    Ok(())
}

fn cmd_example(name: Option<String>) -> Result<(), Fail> {
    match name {
        None => {
            let mut t = String::new();
            for (n, text) in scene::BUILTIN {
                // The scene's opening comment, whole.
                let about: Vec<&str> = text
                    .lines()
                    .take_while(|l| l.starts_with('#'))
                    .map(|l| l.trim_start_matches('#').trim())
                    .collect();
                t.push_str(&format!("{n:24} {}\n", about.join(" ")));
            }
            out(&t)
        }
        Some(n) => match scene::builtin(&n) {
            Some(t) => out(t),
            None => {
                let names: Vec<&str> = scene::BUILTIN.iter().map(|(n, _)| *n).collect();
                let hint = scene::suggest(&n, names.iter().copied())
                    .map(|s| format!("; did you mean `{s}`?"))
                    .unwrap_or_default();
                Err(Fail::new(format!(
                    "no built-in scene `{n}`{hint} (available: {})",
                    names.join(", ")
                )))
            }
        },
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let r = match cli.command {
        Command::Run {
            scene,
            output,
            set,
            quiet,
            plot,
            force,
            checkpoint_every,
            yes,
        } => cmd_run(
            scene,
            output,
            set,
            quiet,
            plot,
            force,
            checkpoint_every,
            yes,
        ),
        Command::Resume {
            dir,
            quiet,
            plot,
            checkpoint_every,
        } => cmd_resume(dir, quiet, plot, checkpoint_every),
        Command::Validate { scene, set } => {
            load(scene.as_ref(), &set).and_then(|s| out(&s.to_yaml()))
        }
        Command::Plot { dir, quiet } => {
            let dir = dir.unwrap_or_else(|| scene::default_scene().output_dir());
            plot_files(&dir, quiet)
        }
        Command::Sweep {
            scene,
            set,
            link,
            output,
            jobs,
            quiet,
            plot,
            yes,
            force,
            resume,
        } => {
            let existing = match (force, resume) {
                (true, _) => sweep::Existing::Replace,
                (_, true) => sweep::Existing::Resume,
                _ => sweep::Existing::Refuse,
            };
            cmd_sweep(scene, set, link, output, jobs, quiet, plot, yes, existing)
        }
        Command::Probe {
            scene,
            after,
            step,
            directions,
            size,
            control,
            output,
            set,
            quiet,
            plot,
            force,
        } => cmd_probe(
            &scene,
            ProbeRequest {
                after,
                step,
                directions,
                size,
                control,
            },
            output,
            &set,
            quiet,
            plot,
            force,
        ),
        Command::Example { name } => cmd_example(name),
        Command::Schema => out(&schema::render()),
        Command::Completions { shell } => {
            let mut buf = Vec::new();
            clap_complete::generate(shell, &mut Cli::command(), "hbond", &mut buf);
            out(&String::from_utf8_lossy(&buf))
        }
    };
    match r {
        Ok(()) => ExitCode::SUCCESS,
        Err(Fail(msg, 130)) => {
            eprintln!("hbond: {msg}");
            ExitCode::from(130)
        }
        Err(Fail(msg, code)) => {
            eprintln!("hbond: error: {msg}");
            ExitCode::from(code)
        }
    }
}
