//! The rule of a run's output directory, shared by `hbond run` and
//! Python's `Result.save`: a directory that holds another run's results
//! (its files or its figures) is refused, naming them, unless the caller
//! forces it, which removes those files first and touches no other.

use crate::output::{existing_results, remove_files, OutputError};
use std::path::Path;

/// The figures that `hbond plot` writes into a run or sweep directory,
/// besides the `cell_<θ>deg.svg` of each tracked orientation.
pub const FIGURES: [&str; 11] = [
    "q_eps1.svg",
    "epsv_eps1.svg",
    "bond_failure.svg",
    "failure_map.svg",
    "sigma12_eps12.svg",
    "cycles.svg",
    "p_q.svg",
    "second_order_work.svg",
    "sweep_q_eps1.svg",
    "probe_envelope.svg",
    "probe_w2.svg",
];

/// The file of `hbond probe`, which belongs to the run it probed.
pub const PROBE_FILE: &str = "probe.csv";

/// True for the name of a figure that `hbond plot` writes
/// (`q_eps1.svg`, `cell_45deg.svg`, ...).
pub fn is_figure_name(name: &str) -> bool {
    FIGURES.contains(&name) || (name.starts_with("cell_") && name.ends_with("deg.svg"))
}

/// The files of a run that `dir` holds: its results
/// ([`crate::output::RESULT_FILES`]), `probe.csv` and its figures, in that
/// order (the figures sorted by name).
pub fn run_files(dir: &Path) -> Vec<String> {
    let mut found: Vec<String> = existing_results(dir)
        .into_iter()
        .map(String::from)
        .collect();
    if dir.join(PROBE_FILE).exists() {
        found.push(PROBE_FILE.to_string());
    }
    let mut figures: Vec<String> = std::fs::read_dir(dir)
        .into_iter()
        .flatten()
        .flatten()
        .filter_map(|e| e.file_name().into_string().ok())
        .filter(|n| is_figure_name(n))
        .collect();
    figures.sort();
    found.extend(figures);
    found
}

/// Why a directory was not made ready for a run.
#[derive(Debug, thiserror::Error)]
pub enum DirError {
    /// The directory holds another run's files, listed (at most 6, then
    /// `...`), and `force` was not given. `hint` says how to force it.
    #[error(
        "{dir} holds the results of another run ({files}); give another directory, or {hint} to replace them"
    )]
    Occupied {
        /// The directory.
        dir: String,
        /// The files found, comma-separated.
        files: String,
        /// How the caller forces it (`--force`, `force=True`).
        hint: String,
    },
    /// The files could not be removed.
    #[error(transparent)]
    Output(#[from] OutputError),
}

/// Make `dir` ready for a run: refuse when it holds another run's files
/// ([`run_files`]), unless `force`, which removes them first. `hint` names
/// the caller's way of forcing (`--force`, `force=True`).
pub fn prepare(dir: &Path, force: bool, hint: &str) -> Result<(), DirError> {
    let found = run_files(dir);
    if found.is_empty() {
        return Ok(());
    }
    if !force {
        let mut files = found.iter().take(6).cloned().collect::<Vec<_>>().join(", ");
        if found.len() > 6 {
            files.push_str(", ...");
        }
        return Err(DirError::Occupied {
            dir: dir.display().to_string(),
            files,
            hint: hint.to_string(),
        });
    }
    remove_files(dir, found.iter().map(String::as_str))?;
    Ok(())
}
