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

use hbond_cli::chart::{self, curve, Chart};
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
    let (r, outcome) = run_scene(
        &s,
        RunOptions {
            keep_rows: true,
            ..RunOptions::default()
        },
    );
    if let Err(e) = outcome {
        eprintln!("{} at N = {n}: {e} (the rows up to there are used)", s.name);
    }
    let last = s.stages[s.stages.len() - 1].display_name(s.stages.len() - 1);
    r.expect("a validated scene")
        .history
        .into_iter()
        .filter(|h| h.stage == last)
        .collect()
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
    median: f64,
    p90: f64,
    l1_estimate: f64,
    l1_true: f64,
    below_half: f64,
    steps: usize,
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
            if r.q_error < 0.5 * truth {
                below += 1;
            }
        }
    }
    let n = ratios.len().max(1);
    let stats = Stats {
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
    };
    (stats, pts)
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
    let mut md = String::new();
    writeln!(md, "## The run's own error estimate (`q_error`)\n").unwrap();
    writeln!(
        md,
        "Every run estimates its discretization error in the orientations as half \
         the difference of the even and odd halves of the orientation rule \
         (docs/theory.md §11). Here the estimate `q_error` of the seven paper \
         scenes at N = {} is compared with the true error, `|q_N − q_ref|` at the \
         same axial strain against a reference at N = {reference_n}. \"ratio\" is \
         estimate over true error, over the steps of the loading stage where the \
         true error exceeds 1e-6 of the peak; \"below ½\" is the fraction of those \
         steps where the estimate falls below half the true error; L1 is the \
         integral over ε11 (Pa). `cargo run --release -p hbond-cli --example \
         direction_error` regenerates this section.\n",
        ns.iter()
            .map(|n| n.to_string())
            .collect::<Vec<_>>()
            .join(", ")
    )
    .unwrap();
    writeln!(
        md,
        "| scene | N | steps | median ratio | 90th pct ratio | L1 estimate | L1 true | below ½ |"
    )
    .unwrap();
    writeln!(
        md,
        "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |"
    )
    .unwrap();
    let mut all = Vec::new();
    let mut figure = None;
    for f in &files {
        let sc = scene::from_path(f, &[]).expect("a paper scene");
        let reference: Vec<(f64, f64)> = loading(&sc, reference_n)
            .iter()
            .map(|r| (r.eps11, r.q))
            .collect();
        for &n in ns {
            let run = loading(&sc, n);
            let (s, pts) = compare(&run, &reference);
            eprintln!(
                "{} N = {n}: median {:.2}, p90 {:.2}",
                sc.name, s.median, s.p90
            );
            writeln!(
                md,
                "| {} | {n} | {} | {:.2} | {:.2} | {:.3e} | {:.3e} | {:.0} % |",
                sc.name,
                s.steps,
                s.median,
                s.p90,
                s.l1_estimate,
                s.l1_true,
                100.0 * s.below_half
            )
            .unwrap();
            all.push((n, s));
            if sc.name == "paper-biaxial-bonded" && n == 360 {
                figure = Some(pts);
            }
        }
    }
    for &n in ns {
        let m: Vec<f64> = all
            .iter()
            .filter(|(k, s)| *k == n && s.median.is_finite())
            .map(|(_, s)| s.median)
            .collect();
        if !m.is_empty() {
            writeln!(
                md,
                "\nAt N = {n}, the median ratio of the seven scenes lies between {:.2} and {:.2}.",
                m.iter().copied().fold(f64::INFINITY, f64::min),
                m.iter().copied().fold(f64::NEG_INFINITY, f64::max)
            )
            .unwrap();
        }
    }
    writeln!(
        md,
        "\n![estimated against true error](figures/direction-error.svg)\n\n\
         **What it shows.** The estimate has the size of the true error. Its L1 \
         over the curve against the true L1 is 0.46–0.69 on the bonded and unbonded \
         biaxial tests, 0.35–0.61 for `Rn = 800 kN`, 0.93–1.12 for `Rs = 800 kN` and \
         1.5–2.3 on the three proportional paths, at every N (measured on \
         2026-12-15); the median ratio step by step lies between 0.1 and 10, mostly \
         between 0.7 and 2. On the proportional paths it is conservative (1–16 % of \
         the steps below half the true error); on the biaxial tests it is not \
         (11–67 %). It tracks the true error \
         through the first failure burst, where many orientations fail at \
         neighbouring strains, and misses it where the error comes from a few cells \
         whose collapse moves with N (the bonded biaxial test between 6 % and 7 %, \
         the figure, and the `Rn = 800 kN` scene, whose failures are few and \
         late): there both halves see the same few failures, and their difference \
         is small. Read `q_error` as the order of magnitude of the direction error, \
         not as a bound; the steps where it is unreliable are not yet marked in the \
         output.\n"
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
                "estimate q_error (even and odd halves)",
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
