//! `hbond`: run H-bond loading paths from YAML scenes, plot them and sweep
//! their parameters.
//!
//! Exit codes: 0 on success, 2 on any error, 130 when interrupted (Ctrl-C).
//! A broken pipe on standard output is not an error.

use clap::{CommandFactory, Parser, Subcommand};
use hbond_cli::plot;
use hbond_cli::sweep::{self, Axis, SweepOptions, SweepRow, SweepStatus};
use hbond_core::FailureMode;
use hbond_io::run::{run_scene, Progress, RunOptions};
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
        /// The scene file (YAML). Omit it for the default scene.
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
    },
    /// Check a scene without running it and print the resolved scene.
    Validate {
        /// The scene file (YAML).
        scene: PathBuf,
        /// Override a scalar of the scene by its dotted path.
        #[arg(long = "set", value_name = "KEY=VALUE", value_parser = scene::parse_assignment)]
        set: Vec<(String, String)>,
    },
    /// Draw SVG figures of a run directory, or overlay the runs of a sweep directory.
    Plot {
        /// A run's output directory (with history.csv) or a sweep's (with sweep.csv).
        dir: PathBuf,
        /// Do not list the figures written.
        #[arg(short, long)]
        quiet: bool,
    },
    /// Run a scene for every combination of parameter values, in parallel.
    Sweep {
        /// The scene file (YAML). Omit it for the default scene.
        scene: Option<PathBuf>,
        /// A swept key and its values, KEY=V1,V2,... (repeat for a Cartesian product;
        /// a single value is a fixed override).
        #[arg(long = "set", value_name = "KEY=V1,V2,...", value_parser = sweep::parse_axis)]
        set: Vec<Axis>,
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

/// The YAML text of a scene: the file, or the built-in default.
fn scene_text(path: Option<&PathBuf>) -> Result<(String, String), Fail> {
    match path {
        Some(p) => std::fs::read_to_string(p)
            .map(|t| (t, p.display().to_string()))
            .map_err(|e| Fail::new(format!("cannot read {}: {e}", p.display()))),
        None => Ok((scene::BUILTIN[0].1.to_string(), "default scene".into())),
    }
}

fn load(path: Option<&PathBuf>, set: &[(String, String)]) -> Result<Scene, Fail> {
    let (text, origin) = scene_text(path)?;
    scene::from_str_with(&text, set).map_err(|e| Fail::new(format!("{origin}: {e}")))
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

fn cmd_run(
    path: Option<PathBuf>,
    output: Option<PathBuf>,
    set: Vec<(String, String)>,
    quiet: bool,
    with_plot: bool,
) -> Result<(), Fail> {
    let scene = load(path.as_ref(), &set)?;
    let dir = output.unwrap_or_else(|| scene.output_dir());
    let interrupt = interrupt_flag();
    let show_bar = !quiet && std::io::stderr().is_terminal();
    let bar = show_bar.then(|| {
        let total: usize = scene.stages.iter().map(|s| s.steps()).sum();
        let b = indicatif::ProgressBar::new(total as u64);
        b.set_style(
            indicatif::ProgressStyle::with_template(
                "[{elapsed_precise}] {bar:30.cyan/blue} {pos}/{len} {msg}",
            )
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
            .progress_chars("=> "),
        );
        b
    });
    let mut on_progress = |p: &Progress<'_>| {
        if let Some(b) = &bar {
            b.set_position(p.step as u64);
            b.set_message(format!(
                "{}  ε1 = {:.3} %  q = {:.1} kPa  broken = {}",
                p.stage,
                100.0 * p.record.strain[0],
                p.record.q / 1e3,
                p.failures
            ));
        }
    };
    let opts = RunOptions {
        dir: Some(dir.clone()),
        progress: Some(&mut on_progress),
        interrupt: Some(interrupt),
        ..RunOptions::default()
    };
    let (result, outcome) = run_scene(&scene, opts);
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    if !quiet {
        if let Some(r) = &result {
            let s = &r.summary;
            let f = &s.failures;
            let mut t = format!("{}: {}\n", s.name, s.status);
            t.push_str(&format!(
                "  peak q      {:.1} kPa at ε1 = {:.4} % (step {})\n",
                s.peak.q / 1e3,
                100.0 * s.peak.eps11,
                s.peak.step
            ));
            t.push_str(&format!(
                "  failures    {} bonds: compression {}, traction {}, shear {} (bond 1: {}/{}/{}, bond 2: {}/{}/{})\n",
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
                    "  final       q = {:.1} kPa, ε1 = {:.4} %, failure ratio {:.2} %\n",
                    last.q / 1e3,
                    100.0 * last.strain[0],
                    100.0 * last.bond_failure_ratio
                ));
                t.push_str(&format!(
                    "  active      {:.2} % of the cells\n",
                    100.0 * last.active_fraction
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
            out(&t)?;
        }
    }
    if with_plot && result.is_some() {
        plot_files(&dir, quiet)?;
    }
    match outcome {
        Ok(()) => Ok(()),
        Err(e) if e.is_interrupt() => Err(Fail(
            format!(
                "{e}: stopped, and wrote the results computed so far to {}",
                dir.display()
            ),
            130,
        )),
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

fn cmd_sweep(
    path: Option<PathBuf>,
    set: Vec<Axis>,
    output: Option<PathBuf>,
    jobs: usize,
    quiet: bool,
    with_plot: bool,
) -> Result<(), Fail> {
    let (text, origin) = scene_text(path.as_ref())?;
    let (fixed, axes): (Vec<Axis>, Vec<Axis>) = set.into_iter().partition(|a| a.values.len() == 1);
    let fixed: Vec<(String, String)> = fixed
        .into_iter()
        .map(|a| (a.key, a.values[0].clone()))
        .collect();
    let base =
        scene::from_str_with(&text, &fixed).map_err(|e| Fail::new(format!("{origin}: {e}")))?;
    let dir =
        output.unwrap_or_else(|| PathBuf::from("hbond-out").join(format!("{}-sweep", base.name)));
    let runs: usize = axes.iter().map(|a| a.values.len()).product();
    let interrupt = interrupt_flag();
    let bar = (!quiet && std::io::stderr().is_terminal()).then(|| {
        let b = indicatif::ProgressBar::new(runs as u64);
        b.set_style(
            indicatif::ProgressStyle::with_template(
                "[{elapsed_precise}] {bar:30.cyan/blue} {pos}/{len} runs {msg}",
            )
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
            .progress_chars("=> "),
        );
        b
    });
    let on_done = |r: &SweepRow| {
        if let Some(b) = &bar {
            b.inc(1);
            b.set_message(format!("last: {} {}", r.label, r.status.as_str()));
        }
    };
    let t0 = Instant::now();
    let opts = SweepOptions {
        dir: dir.clone(),
        jobs,
        interrupt: Some(interrupt.clone()),
    };
    let rows = sweep::run_sweep(&text, &fixed, &axes, &opts, &on_done)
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
            "sweep {}: {} runs, {} completed, in {:.2} s\n",
            base.name,
            rows.len(),
            done,
            t0.elapsed().as_secs_f64()
        );
        t.push_str("  run   status       peak q [kPa]  at ε1 [%]  failures c/t/s  parameters\n");
        for r in &rows {
            let (pq, pe) = match r.peak {
                Some((q, e)) => (format!("{:.1}", q / 1e3), format!("{:.3}", 100.0 * e)),
                None => ("-".into(), "-".into()),
            };
            t.push_str(&format!(
                "  {:<5} {:<12} {:>12}  {:>9}  {:>14}  {}\n",
                r.run,
                r.status.as_str(),
                pq,
                pe,
                format!("{}/{}/{}", r.failures[0], r.failures[1], r.failures[2]),
                r.label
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
                "sweep interrupted; the results so far are in {}",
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
            msg.push_str(&format!("\n  run {} ({}): {}", r.run, r.label, r.message));
        }
        return Err(Fail::new(msg));
    }
    Ok(())
}

fn cmd_example(name: Option<String>) -> Result<(), Fail> {
    match name {
        None => {
            let mut t = String::new();
            for (n, text) in scene::BUILTIN {
                let about = text
                    .lines()
                    .next()
                    .unwrap_or("")
                    .trim_start_matches('#')
                    .trim();
                t.push_str(&format!("{n:24} {about}\n"));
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
        } => cmd_run(scene, output, set, quiet, plot),
        Command::Validate { scene, set } => {
            load(Some(&scene), &set).and_then(|s| out(&s.to_yaml()))
        }
        Command::Plot { dir, quiet } => plot_files(&dir, quiet),
        Command::Sweep {
            scene,
            set,
            output,
            jobs,
            quiet,
            plot,
        } => cmd_sweep(scene, set, output, jobs, quiet, plot),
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
