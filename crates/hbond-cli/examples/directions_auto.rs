//! The cost and the accuracy of `fabric.directions: auto` (docs/theory.md
//! §11.1): on the paper scenes and the validation scenes, the count chosen
//! for a target of 1 %, the run's own estimate, the true error against a
//! run at four times the count (`max|q_N − q_4N| / max|q_4N|`, on the same
//! steps), and the wall time of `auto` (pilot and run) against a run at
//! the count it chose, the best of three each, on one thread.
//!
//! Writes `docs/accuracy-directions-auto.md` (a section of docs/accuracy.md).
//!
//! `cargo run --release -p hbond-cli --example directions_auto`

use hbond_io::run::{run_scene, RunOptions};
use hbond_io::scene::{self, AutoDirections, Scene};
use std::fmt::Write as _;
use std::path::Path;
use std::time::Instant;

/// Γ(1.2), for a Weibull law of modulus 5 with the given mean.
const GAMMA_1_2: f64 = 0.918_168_742_399_760_6;

fn run(s: &Scene) -> (hbond_io::output::RunResult, f64) {
    let mut best = f64::INFINITY;
    let mut out = None;
    for _ in 0..3 {
        let t = Instant::now();
        let (r, _) = run_scene(
            s,
            RunOptions {
                keep_rows: true,
                ..RunOptions::default()
            },
        );
        best = best.min(t.elapsed().as_secs_f64());
        out = r;
    }
    (out.expect("a result"), best)
}

fn scenes() -> Vec<(Scene, bool)> {
    use hbond_core::params::{Distribution, Stage};
    let dir = Path::new("examples/paper");
    let mut files: Vec<_> = std::fs::read_dir(dir)
        .expect("examples/paper")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "yaml"))
        .collect();
    files.sort();
    let mut out: Vec<(Scene, bool)> = files
        .iter()
        .map(|f| (scene::from_path(f, &[]).expect("a paper scene"), false))
        .collect();
    let base = out[0].0.clone();
    let mut aniso = base.clone();
    aniso.name = "anisotropic-fabric".into();
    aniso.fabric.anisotropy.amplitude = 0.3;
    aniso.fabric.anisotropy.direction_deg = 30.0;
    let mut drawn = base.clone();
    drawn.name = "weibull-strengths".into();
    if let Some(b) = drawn.material.bond.as_mut() {
        let w = |mean: f64| {
            Some(Distribution::Weibull {
                scale: mean / GAMMA_1_2,
                modulus: 5.0,
            })
        };
        b.strength.scatter.compression = w(5.0e5);
        b.strength.scatter.shear = w(6.0e5);
    }
    let mut confined = base.clone();
    confined.name = "biaxial-300kPa".into();
    if let Some(Stage::Biaxial { lateral_stress, .. }) = confined.stages.last_mut() {
        *lateral_stress = 3.0e5;
    }
    let general = scene::from_str(scene::builtin("general").expect("built-in")).expect("valid");
    out.extend([aniso, drawn, confined, general].into_iter().map(|s| (s, true)));
    out
}

fn main() {
    let mut md = String::new();
    writeln!(md, "## The cost of `directions: auto`\n").unwrap();
    writeln!(
        md,
        "`fabric.directions: auto` runs a pilot at {} directions and then the run at the count eq. (64a) gives (docs/theory.md §11.1, margin {}). Here, for the target `fabric.error: 0.01`: the count chosen, the run's own estimate (`directions_choice.run_estimate`), the true error `max|q_N − q_4N| / max|q_4N|` against a run at four times the count on the same steps, and the wall time of `auto` (pilot and run) against a run at the count it chose, the best of three, one thread. The margin was chosen on the seven paper scenes; the last four are validation scenes. `cargo run --release -p hbond-cli --example directions_auto` regenerates this section.\n",
        hbond_io::directions::PILOT_DIRECTIONS,
        hbond_io::directions::MARGIN
    )
    .unwrap();
    writeln!(md, "| scene | pilot estimate | N chosen | own estimate | true error (4N) | auto [s] | at N [s] | pilot overhead |").unwrap();
    writeln!(md, "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |").unwrap();
    let mut met = (0, 0);
    for (mut s, validation) in scenes() {
        s.numerics.threads = 1;
        s.output.track_orientations_deg.clear();
        s.directions_auto = Some(AutoDirections { error: Some(0.01) });
        let (auto, t_auto) = run(&s);
        let c = auto.summary.directions_choice.clone().expect("a choice");
        let mut at = s.clone();
        at.directions_auto = None;
        at.fabric.directions = c.directions;
        let (_, t_n) = run(&at);
        at.fabric.directions = 4 * c.directions;
        let (reference, _) = run(&at);
        let peak = reference.history.iter().map(|r| r.q.abs()).fold(0.0, f64::max);
        let truth = auto
            .history
            .iter()
            .zip(&reference.history)
            .map(|(a, b)| (a.q - b.q).abs())
            .fold(0.0, f64::max)
            / peak;
        met.1 += 1;
        met.0 += usize::from(truth <= 0.01);
        let name = if validation {
            format!("{} (validation)", s.name)
        } else {
            s.name.clone()
        };
        eprintln!("{name}: N = {}, true {truth:.4}", c.directions);
        writeln!(
            md,
            "| {name} | {:.2} % | {} | {:.2} % | {:.2} % | {:.3} | {:.3} | {:.0} % |",
            100.0 * c.pilot_estimate,
            c.directions,
            100.0 * c.run_estimate.unwrap_or(f64::NAN),
            100.0 * truth,
            t_auto,
            t_n,
            100.0 * (t_auto - t_n) / t_n
        )
        .unwrap();
    }
    writeln!(
        md,
        "\nThe true error meets the target on {} of {} scenes. Where it does not, the largest error lies late on the softening branch, from a few cells whose collapse moves with N, which both halves of the estimate see alike (docs/theory.md §11); the run's own estimate is then well under the target, and the mean error is small. The pilot's overhead is about N_p / N of the run, less with drawn bonds (whose count grows as the square of the error ratio); when the pilot meets the target the run is made again at its count, which doubles the cost of a run at {} directions.\n",
        met.0, met.1, hbond_io::directions::PILOT_DIRECTIONS
    )
    .unwrap();
    std::fs::write("docs/accuracy-directions-auto.md", &md).expect("docs/ is writable");
    print!("{md}");
}
