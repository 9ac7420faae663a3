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
         steps where the estimate falls below half the true error; \"marked\" is \
         the fraction of those steps the run marks unreliable (`q_error_reliable` \
         false, eq. (63a)), and the last two columns give \"below ½\" among the \
         marked steps and among the others; L1 is the \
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
                "| {} | {n} | {} | {:.2} | {:.2} | {:.3e} | {:.3e} | {:.0} % | {:.0} % | {:.0} % | {:.0} % |",
                sc.name,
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
            all.push((sc.name.clone(), n, s));
            if sc.name == "paper-biaxial-bonded" && n == 360 {
                figure = Some(pts);
            }
        }
    }
    for &n in ns {
        let m: Vec<f64> = all
            .iter()
            .filter(|(_, k, s)| *k == n && s.median.is_finite())
            .map(|(_, _, s)| s.median)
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
    // The figures of the conclusions, by family of scenes.
    let family = |name: &str| {
        if name.contains("proportional") {
            "the three proportional paths"
        } else {
            "the four biaxial tests"
        }
    };
    let mut families: Vec<(&str, Vec<&Stats>)> = Vec::new();
    for (name, _, s) in &all {
        let f = family(name);
        match families.iter_mut().find(|(k, _)| *k == f) {
            Some((_, v)) => v.push(s),
            None => families.push((f, vec![s])),
        }
    }
    let span = |v: &[f64]| {
        (
            v.iter().copied().fold(f64::INFINITY, f64::min),
            v.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        )
    };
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
    writeln!(
        md,
        "**What it shows** (every figure below is computed from the table by this \
         example):\n"
    )
    .unwrap();
    for (f, v) in &families {
        let l1: Vec<f64> = v.iter().map(|s| s.l1_estimate / s.l1_true).collect();
        let below: Vec<f64> = v.iter().map(|s| 100.0 * s.below_half).collect();
        let (steps, marked, bm, bk) = v.iter().fold((0, 0, 0, 0), |a, s| {
            (
                a.0 + s.steps,
                a.1 + s.marked,
                a.2 + s.below_marked,
                a.3 + s.below_kept,
            )
        });
        let (l1a, l1b) = span(&l1);
        let (ba, bb) = span(&below);
        writeln!(
            md,
            "- On {f}, the L1 of the estimate over the true L1 is {l1a:.2}–{l1b:.2}; \
             the estimate falls below half the true error at {ba:.0}–{bb:.0} % of the \
             steps. The run marks {:.0} % of the steps unreliable; the estimate is below \
             half the true error at {:.0} % of the marked steps and at {:.0} % of the \
             others.",
            pct(marked, steps),
            pct(bm, marked),
            pct(bk, steps - marked)
        )
        .unwrap();
    }
    let (steps, marked, bm, bk) = all.iter().fold((0, 0, 0, 0), |a, (_, _, s)| {
        (
            a.0 + s.steps,
            a.1 + s.marked,
            a.2 + s.below_marked,
            a.3 + s.below_kept,
        )
    });
    writeln!(
        md,
        "\nOver every scene and N, {:.0} % of the steps are marked; the estimate is below \
         half the true error at {:.0} % of them, against {:.0} % of the steps not marked, \
         and {:.0} % of all. The estimate has the size of the true error, but it is not a \
         bound. It fails in two ways. The difference of the halves is signed and \
         changes sign along the path: near a crossing it falls far below the error it \
         estimates, and those are the steps the run marks (a dip below 0.3 of the \
         largest estimate of the last 20 steps, eq. (63a)). And where the error comes \
         from a few cells whose collapse moves with N, both halves see the same few \
         events and their difference stays small over a stretch of the curve (the \
         bonded biaxial test at N = 360 from {:.2} % to {:.2} % of strain, the longest \
         such stretch of the figure): no dip marks that. Read `q_error` as the order of magnitude of the direction error, \
         and distrust it where `q_error_reliable` is false.\n",
        pct(marked, steps),
        pct(bm, marked),
        pct(bk, steps - marked),
        pct(bm + bk, steps),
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
