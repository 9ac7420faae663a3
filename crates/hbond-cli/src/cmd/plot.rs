//! `hbond plot`: the SVG figures of a run directory, or the overlay of the
//! runs of a sweep directory ([`plot_files`], which `--plot` of the other
//! commands calls too).

use super::{out, Fail};
use clap::Args;
use hbond_figures::plot;
use hbond_io::scene;
use std::path::{Path, PathBuf};

/// The arguments of `hbond plot`.
#[derive(Args)]
pub struct PlotArgs {
    /// A run's output directory (with history.csv) or a sweep's (with sweep.csv);
    /// default: the default scene's, hbond-out/paper-biaxial-bonded.
    dir: Option<PathBuf>,
    /// Do not list the figures written.
    #[arg(short, long)]
    quiet: bool,
}

/// `hbond plot`.
pub fn plot(a: PlotArgs) -> Result<(), Fail> {
    let dir = a.dir.unwrap_or_else(|| scene::default_scene().output_dir());
    plot_files(&dir, a.quiet)
}

/// Draw the figures of the run or sweep directory `dir` and, unless
/// `quiet`, list them.
pub fn plot_files(dir: &Path, quiet: bool) -> Result<(), Fail> {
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
