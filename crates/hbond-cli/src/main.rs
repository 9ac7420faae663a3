//! `hbond`: run H-bond loading paths from YAML scenes, plot them and sweep
//! their parameters.
//!
//! This file only parses the command line and dispatches: each command is
//! a module of [`cmd`], with its arguments. Exit codes: 0 on success, 2 on
//! any error, 130 when interrupted (Ctrl-C). A broken pipe on standard
//! output is not an error.

mod cmd;
mod sweep_runner;

use clap::{CommandFactory, Parser, Subcommand};
use cmd::{out, plot, print, probe, run, sweep, Fail};
use std::process::ExitCode;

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
    Run(run::RunArgs),
    /// Continue an interrupted run from the checkpoint in its directory (see `run
    /// --checkpoint-every`): its files become those of a run never stopped.
    Resume(run::ResumeArgs),
    /// Check a scene without running it and print the resolved scene.
    Validate(print::ValidateArgs),
    /// Draw SVG figures of a run directory, or overlay the runs of a sweep directory.
    Plot(plot::PlotArgs),
    /// Run a scene for every combination of parameter values, in parallel.
    Sweep(sweep::SweepArgs),
    /// Probe a scene's state: run it up to a stage (and a step of it), impose small strain or
    /// stress increments in every direction of the (11, 22) plane, each from a copy of that
    /// state, and write probe.csv (one row per direction, with its second-order work w2).
    Probe(probe::ProbeArgs),
    /// List the built-in scenes, or print one as YAML.
    Example(print::ExampleArgs),
    /// Print every scene key with its type, default, unit and meaning.
    Schema,
    /// Print a shell completion script, e.g. `hbond completions bash > /etc/bash_completion.d/hbond`.
    Completions {
        /// The shell.
        shell: clap_complete::Shell,
    },
}

fn main() -> ExitCode {
    let r = match Cli::parse().command {
        Command::Run(a) => run::run(a),
        Command::Resume(a) => run::resume(a),
        Command::Validate(a) => print::validate(a),
        Command::Plot(a) => plot::plot(a),
        Command::Sweep(a) => sweep::sweep(a),
        Command::Probe(a) => probe::probe(a),
        Command::Example(a) => print::example(a),
        Command::Schema => print::schema(),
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
