//! `hbond`: run H-bond loading paths from YAML scenes and write CSV.

use clap::{Parser, Subcommand};
use hbond_cli::run::{run_scene, Progress, RunOptions};
use hbond_cli::scene::{self, Scene};
use std::io::{IsTerminal, Write};
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

#[derive(Parser)]
#[command(name = "hbond", version, about = "The H-bond model of cemented granular materials", long_about = None)]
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
        /// Output directory (default: the scene's `output.dir`, or hbond-out/<name>).
        #[arg(short, long)]
        output: Option<PathBuf>,
        /// Override a scalar of the scene by its dotted path, e.g. material.bond.strength.shear=8e5.
        #[arg(long = "set", value_name = "KEY=VALUE", value_parser = scene::parse_assignment)]
        set: Vec<(String, String)>,
        /// Print nothing but errors.
        #[arg(short, long)]
        quiet: bool,
    },
    /// Check a scene without running it and print the resolved scene.
    Validate {
        /// The scene file (YAML).
        scene: PathBuf,
        /// Override a scalar of the scene by its dotted path.
        #[arg(long = "set", value_name = "KEY=VALUE", value_parser = scene::parse_assignment)]
        set: Vec<(String, String)>,
    },
    /// List the built-in scenes, or print one as YAML.
    Example {
        /// The scene to print.
        name: Option<String>,
    },
}

/// An error for the user, with the exit code.
struct Fail(String, u8);

fn load(path: Option<&PathBuf>, set: &[(String, String)]) -> Result<Scene, Fail> {
    let r = match path {
        Some(p) => scene::from_path(p, set).map_err(|e| format!("{}: {e}", p.display())),
        None => scene::from_str_with(scene::BUILTIN[0].1, set).map_err(|e| format!("default scene: {e}")),
    };
    r.map_err(|m| Fail(m, 2))
}

fn cmd_run(path: Option<PathBuf>, output: Option<PathBuf>, set: Vec<(String, String)>, quiet: bool) -> Result<(), Fail> {
    let scene = load(path.as_ref(), &set)?;
    let dir = output.unwrap_or_else(|| scene.output_dir());
    let interrupt = Arc::new(AtomicBool::new(false));
    {
        let flag = interrupt.clone();
        let _ = ctrlc::set_handler(move || flag.store(true, Ordering::SeqCst));
    }
    let show_bar = !quiet && std::io::stderr().is_terminal();
    let bar = show_bar.then(|| {
        let total: usize = scene.stages.iter().map(|s| s.steps()).sum();
        let b = indicatif::ProgressBar::new(total as u64);
        b.set_style(
            indicatif::ProgressStyle::with_template("{bar:30} {pos}/{len} {msg}")
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        b
    });
    let mut on_progress = |p: &Progress<'_>| {
        if let Some(b) = &bar {
            b.set_position(p.step as u64);
            b.set_message(format!(
                "{} eps11={:.3}% q={:.3e} Pa broken={}",
                p.stage,
                100.0 * p.record.strain[0],
                p.record.q,
                p.failures
            ));
        }
    };
    let opts = RunOptions {
        dir: Some(dir.clone()),
        progress: Some(&mut on_progress),
        interrupt: Some(interrupt.clone()),
    };
    let (result, outcome) = run_scene(&scene, opts);
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    if !quiet {
        if let Some(r) = &result {
            let s = &r.summary;
            let mut out = std::io::stdout().lock();
            let _ = writeln!(out, "{}: {}", s.name, s.status);
            let _ = writeln!(out, "  peak q      {:.6e} Pa at eps11 = {:.4}%", s.peak.q, 100.0 * s.peak.eps11);
            let _ = writeln!(
                out,
                "  failures    {} (compression {}, traction {}, shear {})",
                s.failures.total,
                s.failures.by_mode(hbond_core::FailureMode::Compression),
                s.failures.by_mode(hbond_core::FailureMode::Traction),
                s.failures.by_mode(hbond_core::FailureMode::Shear)
            );
            if let Some(f) = &s.final_state {
                let _ = writeln!(out, "  active      {:.2}% of the cells", 100.0 * f.active_fraction);
            }
            let _ = writeln!(out, "  wall time   {:.3} s ({} steps)", s.wall_time_s, s.steps);
            let _ = writeln!(out, "  results in  {}", dir.display());
        }
    }
    match outcome {
        Ok(()) => Ok(()),
        Err(e) if e.is_interrupt() => Err(Fail(format!("{e}; the results so far are in {}", dir.display()), 130)),
        Err(e) => {
            let kept = if result.is_some() { format!("; the results so far are in {}", dir.display()) } else { String::new() };
            Err(Fail(format!("{e}{kept}"), 2))
        }
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let r = match cli.command {
        Command::Run { scene, output, set, quiet } => cmd_run(scene, output, set, quiet),
        Command::Validate { scene, set } => load(Some(&scene), &set).map(|s| {
            print!("{}", s.to_yaml());
        }),
        Command::Example { name } => match name {
            None => {
                for (n, text) in scene::BUILTIN {
                    let about = text.lines().next().unwrap_or("").trim_start_matches('#').trim();
                    println!("{n:24} {about}");
                }
                Ok(())
            }
            Some(n) => match scene::builtin(&n) {
                Some(t) => {
                    print!("{t}");
                    Ok(())
                }
                None => {
                    let names: Vec<&str> = scene::BUILTIN.iter().map(|(n, _)| *n).collect();
                    let hint = scene::suggest(&n, names.iter().copied())
                        .map(|s| format!("; did you mean `{s}`?"))
                        .unwrap_or_default();
                    Err(Fail(format!("no built-in scene `{n}`{hint} (available: {})", names.join(", ")), 2))
                }
            },
        },
    };
    match r {
        Ok(()) => ExitCode::SUCCESS,
        Err(Fail(msg, code)) => {
            eprintln!("hbond: error: {msg}");
            ExitCode::from(code)
        }
    }
}
