//! Validation of the run's own estimate of its discretization error in the
//! orientations (`q_error`, docs/theory.md §11): the seven paper scenes at
//! N = 90, 180, 360 and 720 directions against a reference at N = 2880,
//! each compared at the axial strain of its own steps.
//!
//! Writes `docs/accuracy-direction-error.md` (a section of
//! docs/accuracy.md, which the accuracy study includes) and
//! `docs/figures/direction-error.svg`.
//!
//! `cargo run --release -p hbond-cli --example direction_error -- [--quick]`

use hbond_figures::chart::{self, curve, Chart};
use hbond_io::rows::HistoryRow;
use hbond_io::run::{run_scene, RunOptions};
use hbond_io::scene::{self, Scene};
use std::fmt::Write as _;
use std::path::Path;

/// The loading-stage rows of a run of `scene` at `n` directions.
fn loading(scene: &Scene, n: usize) -> Vec<HistoryRow> {
    let mut s = scene.clone();
    s.fabric.directions = n;
    s.output.every = 1;
    s.output.track_orientations_deg.clear();
    let r = match run_scene(
        &s,
        RunOptions {
            keep_rows: true,
            ..RunOptions::default()
        },
    ) {
        Ok(r) => r,
        Err(f) => {
            eprintln!(
                "{} at N = {n}: {} (the rows up to there are used)",
                s.name, f.error
            );
            *f.partial.expect("a validated scene")
        }
    };
    let last = s.stages[s.stages.len() - 1].display_name(s.stages.len() - 1);
    r.history.into_iter().filter(|h| h.stage == last).collect()
}

/// `q` of the reference at `e` (ε11 of the loading stage, monotonic).
fn at(reference: &[(f64, f64)], e: f64) -> Option<f64> {
    let (lo, hi) = (reference.first()?.0, reference.last()?.0);
    if e < lo.min(hi) || e > lo.max(hi) {
        return None;
    }
    let rising = hi >= lo;
    let k = reference
        .partition_point(|p| if rising { p.0 < e } else { p.0 > e })
        .clamp(1, reference.len() - 1);
    let (a, b) = (reference[k - 1], reference[k]);
    Some(if b.0 == a.0 {
        a.1
    } else {
        a.1 + (b.1 - a.1) * (e - a.0) / (b.0 - a.0)
    })
}

struct Stats {
    /// Estimate over true error, step by step.
    ratios: Vec<f64>,
    median: f64,
    p90: f64,
    l1_estimate: f64,
    l1_true: f64,
    below_half: f64,
    steps: usize,
    /// Steps marked unreliable (`q_error_reliable` false), and below half
    /// among those and among the others.
    marked: usize,
    below_marked: usize,
    below_kept: usize,
}

/// `a` over `b` in per cent (0 when `b` is 0).
fn pct(a: usize, b: usize) -> f64 {
    if b == 0 {
        0.0
    } else {
        100.0 * a as f64 / b as f64
    }
}

fn quantile(v: &[f64], q: f64) -> f64 {
    let mut v = v.to_vec();
    v.sort_by(f64::total_cmp);
    v[((v.len() - 1) as f64 * q).round() as usize]
}

/// The estimate against the true error over the steps of `run`.
fn compare(run: &[HistoryRow], reference: &[(f64, f64)]) -> (Stats, Vec<(f64, f64, f64)>) {
    let peak = run.iter().map(|r| r.q.abs()).fold(0.0, f64::max);
    let mut ratios = Vec::new();
    let mut pts = Vec::new();
    let (mut l1e, mut l1t, mut below) = (0.0, 0.0, 0usize);
    let (mut marked, mut below_marked, mut below_kept) = (0usize, 0usize, 0usize);
    for w in run.windows(2) {
        let de = (w[1].eps11 - w[0].eps11).abs();
        let r = &w[1];
        let Some(q) = at(reference, r.eps11) else {
            continue;
        };
        let truth = (r.q - q).abs();
        l1e += r.q_error * de;
        l1t += truth * de;
        pts.push((100.0 * r.eps11_stage, r.q_error / 1e3, truth / 1e3));
        if truth > 1e-6 * peak {
            ratios.push(r.q_error / truth);
            let under = r.q_error < 0.5 * truth;
            if under {
                below += 1;
            }
            if !r.q_error_reliable {
                marked += 1;
                below_marked += usize::from(under);
            } else {
                below_kept += usize::from(under);
            }
        }
    }
    let n = ratios.len().max(1);
    let stats = Stats {
        ratios: ratios.clone(),
        median: if ratios.is_empty() {
            f64::NAN
        } else {
            quantile(&ratios, 0.5)
        },
        p90: if ratios.is_empty() {
            f64::NAN
        } else {
            quantile(&ratios, 0.9)
        },
        l1_estimate: l1e,
        l1_true: l1t,
        below_half: below as f64 / n as f64,
        steps: ratios.len(),
        marked,
        below_marked,
        below_kept,
    };
    (stats, pts)
}

/// Γ(1.2), for a Weibull law of modulus 5 with the given mean.
const GAMMA_1_2: f64 = 0.918_168_742_399_760_6;

/// Scenes the estimate's window (eq. (63b)) was not chosen on: an
/// anisotropic fabric, drawn strengths, a higher confining pressure, and
/// the built-in general stress path (shear included).
fn validation_scenes(dir: &Path) -> Vec<Scene> {
    use hbond_core::params::{Distribution, Stage};
    let base = scene::from_path(&dir.join("biaxial-bonded.yaml"), &[]).expect("a paper scene");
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
    vec![aniso, drawn, confined, general]
}

/// The share of `ratios` at least ½ and their median, in per cent and as is.
fn pooled<'a>(stats: impl Iterator<Item = &'a Stats>) -> (f64, f64, usize) {
    let r: Vec<f64> = stats.flat_map(|s| s.ratios.iter().copied()).collect();
    if r.is_empty() {
        return (f64::NAN, f64::NAN, 0);
    }
    let covered = r.iter().filter(|&&x| x >= 0.5).count();
    (pct(covered, r.len()), quantile(&r, 0.5), r.len())
}

fn main() {
    let quick = std::env::args().any(|a| a == "--quick");
    let (ns, reference_n): (&[usize], usize) = if quick {
        (&[90, 180], 720)
    } else {
        (&[90, 180, 360, 720], 2880)
    };
    let dir = Path::new("examples/paper");
    let mut files: Vec<_> = std::fs::read_dir(dir)
        .expect("examples/paper")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "yaml"))
        .collect();
    files.sort();
    let mut scenes: Vec<(Scene, bool)> = files
        .iter()
        .map(|f| (scene::from_path(f, &[]).expect("a paper scene"), false))
        .collect();
    scenes.extend(validation_scenes(dir).into_iter().map(|s| (s, true)));
    let mut md = String::new();
    writeln!(md, "## The run's own error estimate (`q_error`)\n").unwrap();
    writeln!(
        md,
        "Every run estimates its discretization error in the orientations from the \
         even and odd halves of the orientation rule: half their difference, and, as \
         the run's `q_error`, the largest of those over the last {:.1} % of strain path \
         (docs/theory.md §11, eqs. (63)–(63b)). Here `q_error` of the seven paper \
         scenes, and of four scenes the window was not chosen on (an anisotropic \
         fabric, Weibull strengths, a confining pressure of 300 kPa and the built-in \
         general stress path), at N = {} is compared with the true error, \
         `|q_N − q_ref|` at the same axial strain against a reference at N = \
         {reference_n}. \"ratio\" is estimate over true error, over the steps of the \
         loading stage where the true error exceeds 1e-6 of the peak; \"below ½\" is \
         the fraction of those steps where the estimate falls below half the true \
         error; \"marked\" is the fraction of those steps where the raw half-difference \
         has dipped (`q_error_reliable` false, eq. (63a)), and the last two columns \
         give \"below ½\" among the marked steps and among the others; L1 is the \
         integral over ε11 (Pa). `cargo run --release -p hbond-cli --example \
         direction_error` regenerates this section.\n",
        100.0 * hbond_core::direction_error::ENVELOPE,
        ns.iter()
            .map(|n| n.to_string())
            .collect::<Vec<_>>()
            .join(", ")
    )
    .unwrap();
    writeln!(
        md,
        "| scene | N | steps | median ratio | 90th pct ratio | L1 estimate | L1 true | below ½ | marked | below ½, marked | below ½, others |"
    )
    .unwrap();
    writeln!(
        md,
        "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |"
    )
    .unwrap();
    let mut all = Vec::new();
    let mut figure = None;
    for (sc, validation) in &scenes {
        let reference: Vec<(f64, f64)> = loading(sc, reference_n)
            .iter()
            .map(|r| (r.eps11, r.q))
            .collect();
        for &n in ns {
            let run = loading(sc, n);
            let (s, pts) = compare(&run, &reference);
            eprintln!(
                "{} N = {n}: median {:.2}, p90 {:.2}",
                sc.name, s.median, s.p90
            );
            writeln!(
                md,
                "| {}{} | {n} | {} | {:.2} | {:.2} | {:.3e} | {:.3e} | {:.0} % | {:.0} % | {:.0} % | {:.0} % |",
                sc.name,
                if *validation { " (validation)" } else { "" },
                s.steps,
                s.median,
                s.p90,
                s.l1_estimate,
                s.l1_true,
                100.0 * s.below_half,
                pct(s.marked, s.steps),
                pct(s.below_marked, s.marked),
                pct(s.below_kept, s.steps - s.marked)
            )
            .unwrap();
            if sc.name == "paper-biaxial-bonded" && n == 360 {
                figure = Some(pts);
            }
            all.push((sc.name.clone(), *validation, n, s));
        }
    }
    let (cov, med, steps) = pooled(all.iter().filter(|a| !a.1).map(|a| &a.3));
    writeln!(
        md,
        "\n**The seven paper scenes** at every N: the estimate is at least half the true \
         error at {cov:.1} % of {steps} steps, with a median ratio of {med:.2}."
    )
    .unwrap();
    let (cov, med, steps) = pooled(all.iter().filter(|a| a.1).map(|a| &a.3));
    writeln!(
        md,
        "\n**The four validation scenes**: at {cov:.1} % of {steps} steps, median ratio \
         {med:.2}. By scene:\n"
    )
    .unwrap();
    let mut names: Vec<&String> = Vec::new();
    for a in &all {
        if a.1 && !names.contains(&&a.0) {
            names.push(&a.0);
        }
    }
    for name in names {
        let (cov, med, steps) = pooled(all.iter().filter(|a| &a.0 == name).map(|a| &a.3));
        writeln!(
            md,
            "- {name}: at least half the true error at {cov:.1} % of {steps} steps, median \
             ratio {med:.2}."
        )
        .unwrap();
    }
    for &n in ns {
        let m: Vec<f64> = all
            .iter()
            .filter(|a| !a.1 && a.2 == n && a.3.median.is_finite())
            .map(|a| a.3.median)
            .collect();
        if !m.is_empty() {
            writeln!(
                md,
                "\nAt N = {n}, the median ratio of the seven paper scenes lies between {:.2} and {:.2}.",
                m.iter().copied().fold(f64::INFINITY, f64::min),
                m.iter().copied().fold(f64::NEG_INFINITY, f64::max)
            )
            .unwrap();
        }
    }
    // The cost, from criterion (this example does not time): the estimate
    // against a step of the default scene.
    writeln!(
        md,
        "\n**The cost.** The estimate is one pass over the committed cells' \
         meso-stresses per step, and no cell update: 1.8 µs on the default scene \
         at 360 directions (`cargo bench -p hbond-core --bench model -- \
         direction_error/stress_error_360`), against 36 µs per step of that scene \
         on one thread (`default_scene/1_thread_mirror`, 39.6 ms for 1100 steps), \
         5 % of a step."
    )
    .unwrap();
    // The longest stretch of the figure's run where the estimate stays
    // under half the true error.
    let stretch = figure.as_ref().map_or((0.0, 0.0), |pts| {
        let (mut best, mut start) = ((0.0f64, 0.0f64), None);
        for p in pts {
            let under = p.2 > 0.0 && p.1 < 0.5 * p.2;
            match (under, start) {
                (true, None) => start = Some(p.0),
                (false, Some(a)) => {
                    if p.0 - a > best.1 - best.0 {
                        best = (a, p.0);
                    }
                    start = None;
                }
                _ => {}
            }
        }
        best
    });
    writeln!(
        md,
        "\n![estimated against true error](figures/direction-error.svg)\n"
    )
    .unwrap();
    let (steps, marked, bm, bk) = all.iter().filter(|a| !a.1).fold((0, 0, 0, 0), |a, b| {
        let s = &b.3;
        (
            a.0 + s.steps,
            a.1 + s.marked,
            a.2 + s.below_marked,
            a.3 + s.below_kept,
        )
    });
    writeln!(
        md,
        "**What it shows** (every figure is computed by this example). The difference of \
         the halves is signed and changes sign along the path; near a crossing half of it \
         falls far below the error it estimates. The envelope of eq. (63b) carries the \
         largest recent value across those crossings. On the paper scenes the raw \
         half-difference dips at {:.0} % of the steps; there the estimate is below half \
         the true error at {:.0} % of them, against {:.0} % of the others. Where it still \
         fails: where the error comes from a few cells whose collapse moves with N, both \
         halves see the same few events and their difference stays small over a stretch \
         of the curve (the bonded biaxial test at N = 360 from {:.2} % to {:.2} % of \
         strain is the longest stretch of the figure under half the true error), and \
         that is the rule on the biaxial test at 300 kPa above: a bias of the whole \
         rule, which no subset of the same orientations sees. Read `q_error` there as \
         the order of magnitude of the direction error.\n",
        pct(marked, steps),
        pct(bm, marked),
        pct(bk, steps - marked),
        stretch.0,
        stretch.1
    )
    .unwrap();
    std::fs::write("docs/accuracy-direction-error.md", &md).expect("docs/");
    if let Some(pts) = figure {
        let x = chart::span0(pts.iter().map(|p| p.0), 0.02);
        let mut c = Chart::new(
            "Bonded biaxial test, N = 360: the estimate q_error against the true error",
            "axial strain ε1 from the end of consolidation [%]",
            "error of q [kPa]",
            x,
        );
        c.curves = vec![
            curve(
                "estimate q_error (envelope of the halves, eq. (63b))",
                chart::BLUE,
                pts.iter().map(|p| (p.0, p.1)).collect(),
            ),
            curve(
                format!("true error |q(360) − q({reference_n})|"),
                chart::RED,
                pts.iter().map(|p| (p.0, p.2)).collect(),
            ),
        ];
        chart::svg(
            Path::new("docs/figures/direction-error.svg"),
            (1000, 600),
            |a| c.draw(a),
        )
        .expect("the figure");
    }
    print!("{md}");
}
