//! The figures of the H-bond paper: one SVG per paper figure, from Fig. 9
//! to Fig. 21, drawn from the run directories of the paper scenes
//! (`examples/paper/*.yaml`), and the numbers `docs/paper.md` quotes. The
//! work is done by [`hbond_paper`].
//!
//! `./scripts/paper` runs the scenes and then this example:
//!
//! ```text
//! cargo run --release -p hbond-paper --example paper_figures -- RUNS FIGURES NUMBERS
//! ```
//!
//! - `RUNS`: a directory holding one run directory per scene, named after
//!   the scene file (`biaxial-bonded`, `biaxial-unbonded`, `biaxial-rs800`,
//!   `biaxial-rn800`, `proportional-lambda-0.8`, `-1.0`, `-1.2`);
//! - `FIGURES`: where `fig09.svg` … `fig21.svg` go;
//! - `NUMBERS`: a Markdown file with every number measured on the runs.

use std::path::Path;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [runs, figures, numbers] = args.as_slice() else {
        eprintln!("paper_figures: usage: paper_figures RUNS FIGURES NUMBERS");
        std::process::exit(2);
    };
    let wrote = |p: &Path| println!("wrote {}", p.display());
    if let Err(e) = hbond_paper::reproduce(
        Path::new(runs),
        Path::new(figures),
        Path::new(numbers),
        wrote,
    ) {
        eprintln!("paper_figures: {e}");
        std::process::exit(2);
    }
}
