//! The cost and the accuracy of `fabric.directions: auto` (docs/theory.md
//! §11.1): on the paper scenes and the validation scenes, the count chosen
//! for a target of 1 %, the run's own estimate, the true error against a
//! run at four times the count (`max|q_N − q_4N| / max|q_4N|`, on the same
//! steps), and the wall time of `auto` (pilot and run) against a run at
//! the count it chose, the best of seven each, on one thread.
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

/// Repeats of each timed run: the best is taken, runs of a few milliseconds
/// being noisy on a shared machine.
const REPEATS: usize = 9;

/// The loose target of the second table, which some pilots meet.
const LOOSE: f64 = 0.02;

/// The result of `s`.
fn run(s: &Scene) -> hbond_io::output::RunResult {
    match run_scene(
        s,
        RunOptions {
            keep_rows: true,
            ..RunOptions::default()
        },
    ) {
        Ok(r) => r,
        Err(f) => *f.partial.expect("a result"),
    }
}

/// The results of `scenes`, the best wall time of each over [`REPEATS`]
/// rounds, and the best wall time of its pilot when it has one (the
/// `pilot_wall_time_s` of its choice), the scenes taking turns within a
/// round so that a change of the machine's load falls on all of them alike.
fn timed(scenes: &[&Scene]) -> Vec<(hbond_io::output::RunResult, f64, f64)> {
    let mut out: Vec<(Option<hbond_io::output::RunResult>, f64, f64)> = scenes
        .iter()
        .map(|_| (None, f64::INFINITY, f64::INFINITY))
        .collect();
    for _ in 0..REPEATS {
        for (s, o) in scenes.iter().zip(&mut out) {
            let t = Instant::now();
            let r = run(s);
            o.1 = o.1.min(t.elapsed().as_secs_f64());
            if let Some(c) = &r.summary.directions_choice {
                o.2 = o.2.min(c.pilot_wall_time_s);
            }
            o.0 = Some(r);
        }
    }
    out.into_iter()
        .map(|(r, t, p)| (r.unwrap(), t, p))
        .collect()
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
    out.extend(
        [aniso, drawn, confined, general]
            .into_iter()
            .map(|s| (s, true)),
    );
    out
}

fn main() {
    let mut md = String::new();
    writeln!(md, "## The cost of `directions: auto`\n").unwrap();
    writeln!(
        md,
        "`fabric.directions: auto` runs a pilot at {} directions and then the run at the count eq. (64a) gives (docs/theory.md §11.1, margin {}). Here, for the target `fabric.error: 0.01`: the count chosen, the run's own estimate (`directions_choice.run_estimate`), the true error `max|q_N − q_4N| / max|q_4N|` against a run at four times the count on the same steps, its mean over the steps, the axial strain where it is largest and that of the peak `|q|`, and the wall time of `auto` (pilot and run) against a run at the count it chose, of the pilot within `auto` (`directions_choice.pilot_wall_time_s`) and of a run at {} directions, each the best of {REPEATS}, one thread; the pilot's overhead is its time over that of the run at N. The margin was chosen on the seven paper scenes; the last four are validation scenes. `cargo run --release -p hbond-cli --example directions_auto` regenerates this section.\n",
        hbond_io::directions::PILOT_DIRECTIONS,
        hbond_io::directions::MARGIN,
        hbond_io::directions::PILOT_DIRECTIONS
    )
    .unwrap();
    writeln!(md, "| scene | pilot estimate | N chosen | own estimate | true error (4N) | mean error (4N) | ε1 of the largest error | ε1 of peak q | auto [s] | at N [s] | pilot [s] | at 90 [s] | pilot overhead | pilot is the run |").unwrap();
    writeln!(
        md,
        "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | :---: |"
    )
    .unwrap();
    let mut met = (0, 0);
    // (pilot overhead, N_p / N at 90 over at N) of the runs not reused,
    // and the scenes whose pilot would meet the loose target.
    let mut overheads = Vec::new();
    let mut loose = Vec::new();
    // (scene, true error, ε1 of it, ε1 of the peak) where the target is missed.
    let mut misses: Vec<(String, f64, f64, f64)> = Vec::new();
    let (mut max_own, mut max_mean) = (0.0f64, 0.0f64);
    for (mut s, validation) in scenes() {
        s.numerics.threads = 1;
        s.output.track_orientations_deg.clear();
        s.directions_auto = Some(AutoDirections { error: Some(0.01) });
        let c = run(&s).summary.directions_choice.expect("a choice");
        let mut at = s.clone();
        at.directions_auto = None;
        at.fabric.directions = c.directions;
        let mut pilot = at.clone();
        pilot.fabric.directions = hbond_io::directions::PILOT_DIRECTIONS;
        let mut t = timed(&[&s, &at, &pilot]).into_iter();
        let ((auto, t_auto, t_pilot), (fixed, t_n, _), (_, t_p, _)) =
            (t.next().unwrap(), t.next().unwrap(), t.next().unwrap());
        let c = auto.summary.directions_choice.clone().expect("a choice");
        assert!(
            auto.history == fixed.history && auto.cells == fixed.cells,
            "{}: auto differs from the run at its count",
            s.name
        );
        let reused = c.reason.contains("is the run");
        at.fabric.directions = 4 * c.directions;
        let reference = run(&at);
        let peak = reference
            .history
            .iter()
            .map(|r| r.q.abs())
            .fold(0.0, f64::max);
        let errors: Vec<(f64, f64)> = auto
            .history
            .iter()
            .zip(&reference.history)
            .map(|(a, b)| ((a.q - b.q).abs() / peak, b.strain()[0]))
            .collect();
        let (truth, eps_truth) =
            errors
                .iter()
                .cloned()
                .fold((0.0, 0.0), |m, e| if e.0 > m.0 { e } else { m });
        let mean = errors.iter().map(|e| e.0).sum::<f64>() / errors.len().max(1) as f64;
        let eps_peak = reference
            .history
            .iter()
            .fold((0.0, 0.0), |m, r| {
                if r.q.abs() > m.0 {
                    (r.q.abs(), r.strain()[0])
                } else {
                    m
                }
            })
            .1;
        met.1 += 1;
        met.0 += usize::from(truth <= 0.01);
        let label = s.name.clone();
        max_own = max_own.max(c.run_estimate.unwrap_or(f64::NAN));
        max_mean = max_mean.max(mean);
        if truth > 0.01 {
            misses.push((label, truth, eps_truth, eps_peak));
        }
        let name = if validation {
            format!("{} (validation)", s.name)
        } else {
            s.name.clone()
        };
        eprintln!("{name}: N = {}, true {truth:.4}", c.directions);
        writeln!(
            md,
            "| {name} | {:.2} % | {} | {:.2} % | {:.2} % | {:.3} % | {:.2} % | {:.2} % | {:.4} | {:.4} | {:.4} | {:.4} | {:.1} % | {} |",
            100.0 * c.pilot_estimate,
            c.directions,
            100.0 * c.run_estimate.unwrap_or(f64::NAN),
            100.0 * truth,
            100.0 * mean,
            100.0 * eps_truth,
            100.0 * eps_peak,
            t_auto,
            t_n,
            t_pilot,
            t_p,
            100.0 * t_pilot / t_n,
            if reused { "yes" } else { "no" }
        )
        .unwrap();
        if !reused {
            overheads.push((t_pilot / t_n, (t_auto - t_n) / t_n));
        }
        if c.pilot_estimate * hbond_io::directions::MARGIN <= LOOSE {
            loose.push((s, name));
        }
    }
    let range = |f: &dyn Fn(&(f64, f64)) -> f64| {
        let v: Vec<f64> = overheads.iter().map(f).collect();
        (
            100.0 * v.iter().cloned().fold(f64::INFINITY, f64::min),
            100.0 * v.iter().cloned().fold(f64::NEG_INFINITY, f64::max),
        )
    };
    let (o_lo, o_hi) = range(&|o| o.0);
    let load = std::fs::read_to_string("/proc/loadavg")
        .ok()
        .and_then(|t| t.split_whitespace().next().map(str::to_string))
        .map_or(String::new(), |l| {
            format!(
                " (load average {l} on {} cores when written)",
                std::thread::available_parallelism().map_or(1, |n| n.get())
            )
        });
    let (d_lo, d_hi) = range(&|o| o.1);
    let missed: Vec<String> = misses
        .iter()
        .map(|(name, truth, eps, peak)| {
            format!(
                "{name}, {:.2} % at ε1 = {:.2} %, {} the peak at {:.2} %",
                100.0 * truth,
                100.0 * eps,
                if eps > peak { "past" } else { "before" },
                100.0 * peak
            )
        })
        .collect();
    writeln!(
        md,
        "\nThe true error meets the target on {} of {} scenes. Where it does not ({}), an error past the peak comes from a few cells whose collapse moves with N, which both halves of the estimate see alike (docs/theory.md §11); one before the peak is not explained so. The run's own estimate is at most {:.2} % and the mean error at most {:.3} % on these scenes.\n",
        met.0,
        met.1,
        missed.join("; "),
        100.0 * max_own,
        100.0 * max_mean
    )
    .unwrap();
    writeln!(
        md,
        "**The cost.** The pilot is a run at {np} directions: its time within `auto` is {o_lo:.1}–{o_hi:.0} % of the run at the count chosen, about {np} / N, less with drawn bonds (whose count grows as the square of the error ratio), and most where N is close to {np}. The difference of the columns \"auto\" and \"at N\", from {d_lo:.0} to {d_hi:.0} % of \"at N\", is that and the noise of the machine. The timings are the best of {REPEATS} rounds in which the runs of a scene take turns, on one thread of a shared machine{load}.\n",
        np = hbond_io::directions::PILOT_DIRECTIONS
    )
    .unwrap();
    writeln!(
        md,
        "**A pilot that meets the target is the run.** When the count chosen is the pilot's own, and the pilot ran the whole scene, its result is the run: its rows are those of a run at {np} directions bit for bit (which this generator checks on every scene, as `crates/hbond-io/tests/directions_auto.rs` does for the files), and `auto` costs one run at {np}. With the target {:.0} %, the scenes whose pilot meets it:\n",
        100.0 * LOOSE,
        np = hbond_io::directions::PILOT_DIRECTIONS
    )
    .unwrap();
    writeln!(md, "| scene | pilot estimate | N chosen | pilot is the run | auto [s] | at 90 [s] | auto − at 90 [ms] |").unwrap();
    writeln!(md, "| --- | ---: | ---: | :---: | ---: | ---: | ---: |").unwrap();
    for (mut s, name) in loose {
        s.directions_auto = Some(AutoDirections { error: Some(LOOSE) });
        let mut pilot = s.clone();
        pilot.directions_auto = None;
        pilot.fabric.directions = hbond_io::directions::PILOT_DIRECTIONS;
        let mut t = timed(&[&s, &pilot]).into_iter();
        let ((auto, t_auto, _), (fixed, t_p, _)) = (t.next().unwrap(), t.next().unwrap());
        assert!(auto.history == fixed.history, "{name}: auto differs");
        let c = auto.summary.directions_choice.clone().expect("a choice");
        writeln!(
            md,
            "| {name} | {:.2} % | {} | {} | {t_auto:.4} | {t_p:.4} | {:.2} |",
            100.0 * c.pilot_estimate,
            c.directions,
            if c.reason.contains("is the run") {
                "yes"
            } else {
                "no"
            },
            1e3 * (t_auto - t_p)
        )
        .unwrap();
    }
    std::fs::write("docs/accuracy-directions-auto.md", &md).expect("docs/ is writable");
    print!("{md}");
}
