//! # hbond-paper: the reproduction of the H-bond paper
//!
//! Research tooling on top of `hbond-figures`'s [`analysis`](hbond_figures::analysis)
//! and [`chart`](hbond_figures::chart) layers, kept out of the `hbond` binary and
//! of the Python wheel (`publish = false`). It owns one SVG per paper
//! figure, Fig. 9 to Fig. 21, drawn from the run directories of the paper
//! scenes (`examples/paper/*.yaml`), the numbers `docs/paper.md` quotes
//! (`docs/paper/numbers.md`), the statements of the paper as predicates on
//! the runs and the search of the parameter space.
//!
//! `./scripts/paper` runs the scenes, then the example `paper_figures`,
//! which calls [`reproduce`]. Each figure has its function (the
//! [`FIGURES`]) and each figure's numbers theirs, grouped by the part of
//! the paper: [`biaxial`] (Figs. 9, 10, 13–15), [`proportional`]
//! (Figs. 11–12) and [`cells`] (Figs. 16–21); [`numbers()`] writes the whole
//! Markdown file. Every measurement is the [`analysis`](hbond_figures::analysis)
//! module's, so the regression tests of this crate (`tests/paper.rs`)
//! check the same numbers.
//!
//! Every statement the paper makes about its figures is a predicate on the
//! seven runs ([`statements`]): the verdicts of `docs/paper.md`, the
//! regression tests and the search of the parameter space ([`search`],
//! `./scripts/paper-search`) are the same code. The runs are read from
//! their directories ([`Runs::load`]) or computed in memory
//! ([`Runs::simulate`]).
//!
//! Everywhere, the axial strain ε1 (and ε2, εv) is measured from the end of
//! the isotropic consolidation, as in the paper's curves, which start at
//! q = 0. The meso-strains εn, εt are measured from the unloaded cell.

#![warn(missing_docs)]

pub mod biaxial;
pub mod cells;
pub mod numbers;
pub mod proportional;
pub mod search;
pub mod statements;

pub use numbers::{numbers, Numbers};

use hbond_figures::analysis::{Loading, Point};
use hbond_figures::chart::{DrawResult, Envelope};
use hbond_io::output::{read_run, RunResult};
use hbond_io::run::{run_scene, RunOptions};
use hbond_io::scene::{self, Scene};
use std::path::Path;

/// The seven paper scenes, as named in `examples/paper/` (without
/// `.yaml`), in the order of [`Runs`].
pub const SCENES: [&str; 7] = [
    "biaxial-bonded",
    "biaxial-unbonded",
    "biaxial-rs800",
    "biaxial-rn800",
    "proportional-lambda-0.8",
    "proportional-lambda-1.0",
    "proportional-lambda-1.2",
];

/// The scene without bonds, to which no `material.bond.*` override applies.
pub const UNBONDED: &str = "biaxial-unbonded";

/// One paper run: its scene and its loading from the end of the
/// consolidation.
#[derive(Clone, Debug)]
pub struct Run {
    /// The scene, as the run wrote it.
    pub scene: Scene,
    /// The run from the end of its consolidation.
    pub loading: Loading,
}

impl Run {
    /// Read the run directory `dir` (`scene.yaml` and the CSV files).
    pub fn load(dir: &Path) -> Result<Run, String> {
        let scene = scene::from_path(&dir.join("scene.yaml"), &[]).map_err(|e| e.to_string())?;
        let files = read_run(dir).map_err(|e| e.to_string())?;
        let loading = Loading::after_consolidation(&files.history, &files.failures, &files.cells)
            .ok_or_else(|| format!("{}: empty history", dir.display()))?;
        Ok(Run { scene, loading })
    }

    /// The run of an in-memory result ([`run_scene`] with `keep_rows`).
    pub fn from_result(r: RunResult) -> Result<Run, String> {
        let loading = Loading::after_consolidation(&r.history, &r.failures, &r.cells)
            .ok_or_else(|| format!("{}: empty history", r.scene.name))?;
        Ok(Run {
            scene: r.scene,
            loading,
        })
    }

    /// Run the scene file `path` in memory, with `--set`-style overrides.
    pub fn simulate(path: &Path, set: &[(String, String)]) -> Result<Run, String> {
        let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
        let scene =
            scene::from_str_with(&text, set).map_err(|e| format!("{}: {e}", path.display()))?;
        let opts = RunOptions {
            keep_rows: true,
            ..RunOptions::default()
        };
        let result = run_scene(&scene, opts).map_err(|e| format!("{}: {e}", scene.name))?;
        Run::from_result(result)
    }

    /// The orientation of the run's fabric nearest to `theta` \[deg\], as
    /// `output.track_orientations_deg` picks it: the paper's 53.5° is 53.5°
    /// at 360 directions and 54° at 180.
    pub fn orientation(&self, theta: f64) -> f64 {
        let n = self.scene.fabric.directions as f64;
        let i = (theta.rem_euclid(180.0) / 180.0 * n).round() % n;
        i * 180.0 / n
    }

    /// The steps after the consolidation.
    pub fn points(&self) -> &[Point] {
        &self.loading.points
    }

    /// The bond strengths and the friction of the material.
    pub fn envelope(&self) -> Envelope {
        Envelope::of(&self.scene.material)
    }
}

/// The seven paper runs.
#[derive(Clone, Debug)]
pub struct Runs {
    /// `biaxial-bonded`: the cemented specimen.
    pub bonded: Run,
    /// `biaxial-unbonded`: the uncemented reference.
    pub unbonded: Run,
    /// `biaxial-rs800`: the shear strength raised to 800 kN.
    pub rs800: Run,
    /// `biaxial-rn800`: the normal strengths raised to 800 kN.
    pub rn800: Run,
    /// `proportional-lambda-0.8`, `-1.0`, `-1.2`, with their λ.
    pub lambdas: [(f64, Run); 3],
}

impl Runs {
    /// Read the run directories in `dir`, one per scene, named after the
    /// scene file.
    pub fn load(dir: &Path) -> Result<Runs, String> {
        let load = |n: &str| Run::load(&dir.join(n)).map_err(|e| format!("{n}: {e}"));
        Ok(Runs {
            bonded: load("biaxial-bonded")?,
            unbonded: load("biaxial-unbonded")?,
            rs800: load("biaxial-rs800")?,
            rn800: load("biaxial-rn800")?,
            lambdas: [
                (-0.8, load("proportional-lambda-0.8")?),
                (-1.0, load("proportional-lambda-1.0")?),
                (-1.2, load("proportional-lambda-1.2")?),
            ],
        })
    }

    /// Run the seven scenes of the directory `scenes` (`examples/paper/`)
    /// in memory, each with the overrides `set` (the `material.bond.*` ones
    /// skipped for the unbonded scene, as `./scripts/paper` does). The
    /// unbonded run is taken from `unbonded` when given: it does not depend
    /// on the bond, so a search shares it between the sets that differ
    /// only by the bond.
    pub fn simulate(
        scenes: &Path,
        set: &[(String, String)],
        unbonded: Option<&Run>,
    ) -> Result<Runs, String> {
        let run = |name: &str| {
            let set: Vec<(String, String)> = if name == UNBONDED {
                without_bond(set)
            } else {
                set.to_vec()
            };
            Run::simulate(&scenes.join(format!("{name}.yaml")), &set)
        };
        let unbonded = match unbonded {
            Some(u) => u.clone(),
            None => run(UNBONDED)?,
        };
        Ok(Runs {
            bonded: run("biaxial-bonded")?,
            unbonded,
            rs800: run("biaxial-rs800")?,
            rn800: run("biaxial-rn800")?,
            lambdas: [
                (-0.8, run("proportional-lambda-0.8")?),
                (-1.0, run("proportional-lambda-1.0")?),
                (-1.2, run("proportional-lambda-1.2")?),
            ],
        })
    }
}

/// The overrides of `set` that apply to a scene without bonds.
pub fn without_bond(set: &[(String, String)]) -> Vec<(String, String)> {
    set.iter()
        .filter(|(k, _)| !k.starts_with("material.bond."))
        .cloned()
        .collect()
}

/// A figure: its file name and the function that draws it.
pub type Figure = (&'static str, fn(&Path, &Runs) -> DrawResult);

/// Every paper figure, in order.
pub const FIGURES: [Figure; 13] = [
    ("fig09.svg", biaxial::fig09),
    ("fig10.svg", biaxial::fig10),
    ("fig11.svg", proportional::fig11),
    ("fig12.svg", proportional::fig12),
    ("fig13.svg", biaxial::fig13),
    ("fig14.svg", biaxial::fig14),
    ("fig15.svg", biaxial::fig15),
    ("fig16.svg", cells::fig16),
    ("fig17.svg", cells::fig17),
    ("fig18.svg", cells::fig18),
    ("fig19.svg", cells::fig19),
    ("fig20.svg", cells::fig20),
    ("fig21.svg", cells::fig21),
];

/// Read the runs in `runs`, draw every figure into `figures` and write the
/// numbers to `numbers`; `wrote` is told of each file written.
pub fn reproduce(
    runs: &Path,
    figures: &Path,
    numbers: &Path,
    mut wrote: impl FnMut(&Path),
) -> Result<(), String> {
    std::fs::create_dir_all(figures).map_err(|e| format!("{}: {e}", figures.display()))?;
    let r = Runs::load(runs)?;
    let text = self::numbers(&r);
    for (file, draw) in FIGURES {
        let p = figures.join(file);
        draw(&p, &r)?;
        wrote(&p);
    }
    std::fs::write(numbers, text).map_err(|e| format!("{}: {e}", numbers.display()))?;
    wrote(numbers);
    Ok(())
}

/// The axis description of ε1 in every figure.
const EPS1: &str = "axial strain ε1 [%] (from the end of consolidation)";

/// `(ε1, f)` of every step.
fn series(h: &[Point], f: impl Fn(&Point) -> f64) -> Vec<(f64, f64)> {
    h.iter().map(|p| (p.e1, f(p))).collect()
}
