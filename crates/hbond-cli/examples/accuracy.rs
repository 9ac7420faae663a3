//! The work-precision study: error against wall time for the bonded
//! biaxial and the proportional (λ = −1) paper scenes, over steps per
//! loading stage, directions and schemes, against a reference run, to
//! choose the default scheme and resolution. The curves are compared with
//! [`hbond_figures::analysis::interpolate_xy`] and drawn in the colours of
//! [`hbond_figures::chart::palette`].
//!
//! `./scripts/accuracy` runs it; it writes `docs/accuracy.md`,
//! `docs/accuracy.csv` and `docs/figures/work-precision.svg`.
//!
//! `cargo run --release -p hbond-cli --example accuracy -- [--quick] [SCENE ...]`

use hbond_core::params::{Kinematics, Scheme};
use hbond_figures::analysis::interpolate_xy;
use hbond_figures::chart::{palette, FONT};
use hbond_io::rows::{FailureRow, HistoryRow};
use hbond_io::run::{run_scene, RunOptions};
use hbond_io::scene::{self, Scene};
use plotters::prelude::*;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

#[derive(Clone, Copy, PartialEq)]
struct Variant {
    name: &'static str,
    scheme: Scheme,
    kinematics: Kinematics,
}

const VARIANTS: [Variant; 3] = [
    Variant {
        name: "plain",
        scheme: Scheme::Plain,
        kinematics: Kinematics::Euler,
    },
    Variant {
        name: "event",
        scheme: Scheme::Event,
        kinematics: Kinematics::Euler,
    },
    Variant {
        name: "event+exp",
        scheme: Scheme::Event,
        kinematics: Kinematics::Exponential,
    },
];

struct Outcome {
    history: Vec<HistoryRow>,
    failures: Vec<FailureRow>,
    wall: f64,
    loading_stage: String,
    status: String,
}

fn configure(base: &Scene, steps: usize, directions: usize, v: Variant) -> Scene {
    let mut s = base.clone();
    let last = s.stages.len() - 1;
    set_steps(&mut s.stages[last], steps);
    s.fabric.directions = directions;
    s.numerics.scheme = v.scheme;
    s.numerics.kinematics = v.kinematics;
    s.numerics.threads = 1;
    s.output.every = 1;
    s.output.track_orientations_deg.clear();
    s
}

/// Give a stage `n` steps (a cyclic stage about `n`: whole cycles of a
/// multiple of 4 steps each).
fn set_steps(st: &mut hbond_core::params::Stage, n: usize) {
    use hbond_core::params::Stage::*;
    match st {
        Isotropic { steps, .. }
        | Biaxial { steps, .. }
        | Proportional { steps, .. }
        | General { steps, .. }
        | ConstantP { steps, .. } => *steps = n,
        Cyclic {
            cycles,
            steps_per_cycle,
            ..
        } => *steps_per_cycle = (n / (*cycles).max(1)).next_multiple_of(4).max(4),
        other => panic!("a stage type this study does not size: {other:?}"),
    }
}

fn execute(s: &Scene) -> Outcome {
    let t = Instant::now();
    let (r, status) = match run_scene(
        s,
        RunOptions {
            keep_rows: true,
            ..RunOptions::default()
        },
    ) {
        Ok(r) => (r, "ok".to_string()),
        Err(f) => {
            let status = f.error.to_string();
            (*f.partial.expect("a validated scene"), status)
        }
    };
    let wall = t.elapsed().as_secs_f64();
    Outcome {
        history: r.history,
        failures: r.failures,
        wall,
        loading_stage: s.stages[s.stages.len() - 1].display_name(s.stages.len() - 1),
        status,
    }
}

/// (ε11, q) of the loading stage.
fn curve(o: &Outcome) -> Vec<(f64, f64)> {
    o.history
        .iter()
        .filter(|h| h.stage == o.loading_stage)
        .map(|h| (h.eps11, h.q))
        .collect()
}

struct Errors {
    l1: f64,
    fail: f64,
    unmatched: usize,
    peak: f64,
}

fn peak(c: &[(f64, f64)]) -> f64 {
    c.iter().map(|p| p.1).fold(f64::NEG_INFINITY, f64::max)
}

fn errors(run: &Outcome, reference: &Outcome) -> Errors {
    let (c, r) = (curve(run), curve(reference));
    let qp = peak(&r);
    let mut integral = 0.0;
    for w in c.windows(2) {
        let e0 = (w[0].1 - interpolate_xy(&r, w[0].0)).abs();
        let e1 = (w[1].1 - interpolate_xy(&r, w[1].0)).abs();
        integral += 0.5 * (e0 + e1) * (w[1].0 - w[0].0).abs();
    }
    let span = (c.last().unwrap().0 - c[0].0).abs().max(1e-300);
    let mut worst = 0.0f64;
    let mut unmatched = 0;
    for f in &run.failures {
        let m = reference.failures.iter().find(|g| {
            (g.orientation_deg - f.orientation_deg).abs() < 1e-9 && g.contact == f.contact
        });
        match m {
            Some(g) => worst = worst.max((g.eps11 - f.eps11).abs()),
            None => unmatched += 1,
        }
    }
    Errors {
        l1: integral / span / qp,
        fail: worst,
        unmatched,
        peak: ((peak(&c) - qp) / qp).abs(),
    }
}

struct Row {
    scene: String,
    variant: &'static str,
    steps: usize,
    directions: usize,
    wall: f64,
    e: Errors,
    status: String,
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let quick = args.iter().any(|a| a == "--quick");
    let mut files: Vec<PathBuf> = args
        .iter()
        .filter(|a| !a.starts_with("--"))
        .map(PathBuf::from)
        .collect();
    if files.is_empty() {
        files = vec![
            PathBuf::from("examples/paper/biaxial-bonded.yaml"),
            PathBuf::from("examples/paper/proportional-lambda-1.0.yaml"),
        ];
    }
    let (steps, dirs, ref_steps, ref_dirs): (Vec<usize>, Vec<usize>, usize, usize) = if quick {
        (vec![50, 200, 1000], vec![90, 360], 4000, 720)
    } else {
        (
            vec![50, 100, 200, 500, 1000, 2000, 5000],
            vec![90, 180, 360, 720],
            20000,
            1440,
        )
    };
    let mut rows = Vec::new();
    let mut refs = Vec::new();
    for file in &files {
        let base =
            scene::from_path(file, &[]).unwrap_or_else(|e| panic!("{}: {e}", file.display()));
        eprintln!(
            "{}: reference ({ref_steps} steps, {ref_dirs} directions, event)",
            base.name
        );
        let reference = execute(&configure(&base, ref_steps, ref_dirs, VARIANTS[1]));
        eprintln!(
            "  reference: {:.2} s, peak q {:.6e} Pa, {} failures, {}",
            reference.wall,
            peak(&curve(&reference)),
            reference.failures.len(),
            reference.status
        );
        for &v in &VARIANTS {
            for &d in &dirs {
                for &n in &steps {
                    let o = execute(&configure(&base, n, d, v));
                    let e = errors(&o, &reference);
                    eprintln!(
                        "  {:9} {:5} dirs {:5} steps: {:8.4} s  L1 {:.3e}  fail {:.3e}  peak {:.3e}",
                        v.name, d, n, o.wall, e.l1, e.fail, e.peak
                    );
                    rows.push(Row {
                        scene: base.name.clone(),
                        variant: v.name,
                        steps: n,
                        directions: d,
                        wall: o.wall,
                        e,
                        status: o.status,
                    });
                }
            }
        }
        refs.push((base.name.clone(), reference.wall, reference.failures.len()));
    }
    std::fs::create_dir_all("docs/figures").expect("docs/figures");
    write_csv(Path::new("docs/accuracy.csv"), &rows);
    plot(Path::new("docs/figures/work-precision.svg"), &rows, &refs);
    write_markdown(
        Path::new("docs/accuracy.md"),
        &rows,
        &refs,
        ref_steps,
        ref_dirs,
        quick,
    );
    eprintln!("wrote docs/accuracy.md, docs/accuracy.csv, docs/figures/work-precision.svg");
}

fn write_csv(p: &Path, rows: &[Row]) {
    let mut w = csv::Writer::from_path(p).expect("csv");
    w.write_record([
        "scene",
        "scheme",
        "steps",
        "directions",
        "wall_s",
        "l1_q_rel",
        "max_failure_strain_err",
        "unmatched_failures",
        "peak_q_rel_err",
        "status",
    ])
    .unwrap();
    for r in rows {
        w.write_record([
            r.scene.clone(),
            r.variant.into(),
            r.steps.to_string(),
            r.directions.to_string(),
            format!("{:.6}", r.wall),
            format!("{:.6e}", r.e.l1),
            format!("{:.6e}", r.e.fail),
            r.e.unmatched.to_string(),
            format!("{:.6e}", r.e.peak),
            r.status.clone(),
        ])
        .unwrap();
    }
}

fn plot(p: &Path, rows: &[Row], refs: &[(String, f64, usize)]) {
    let root = SVGBackend::new(p, (1400, 620)).into_drawing_area();
    root.fill(&WHITE).unwrap();
    let panels = root.split_evenly((1, refs.len().max(1)));
    for (panel, (scene, _, _)) in panels.iter().zip(refs) {
        let rs: Vec<&Row> = rows
            .iter()
            .filter(|r| &r.scene == scene && r.e.l1 > 0.0)
            .collect();
        if rs.is_empty() {
            continue;
        }
        let (tmin, tmax) = rs.iter().fold((f64::MAX, 0.0f64), |(a, b), r| {
            (a.min(r.wall), b.max(r.wall))
        });
        let (emin, emax) = rs.iter().fold((f64::MAX, 0.0f64), |(a, b), r| {
            (a.min(r.e.l1), b.max(r.e.l1))
        });
        let mut chart = ChartBuilder::on(panel)
            .caption(format!("Work-precision: {scene}"), (FONT, 22))
            .margin(15)
            .x_label_area_size(45)
            .y_label_area_size(80)
            .build_cartesian_2d(
                (tmin * 0.8..tmax * 1.25).log_scale(),
                (emin * 0.5..emax * 2.0).log_scale(),
            )
            .unwrap();
        chart
            .configure_mesh()
            .x_desc("wall time, one core [s]")
            .y_desc("L1 error of q(ε1) / peak q")
            .label_style((FONT, 14))
            .x_labels(6)
            .y_labels(8)
            .x_label_formatter(&|v| format!("{v:.0e}"))
            .y_label_formatter(&|v| format!("{v:.0e}"))
            .light_line_style(TRANSPARENT)
            .draw()
            .unwrap();
        let dirs: Vec<usize> = {
            let mut d: Vec<usize> = rs.iter().map(|r| r.directions).collect();
            d.sort();
            d.dedup();
            d
        };
        for v in VARIANTS {
            for (k, &d) in dirs.iter().enumerate() {
                // Joined in order of steps (wall times are noisy).
                let mut sel: Vec<&&Row> = rs
                    .iter()
                    .filter(|r| r.variant == v.name && r.directions == d)
                    .collect();
                sel.sort_by_key(|r| r.steps);
                let pts: Vec<(f64, f64)> = sel.iter().map(|r| (r.wall, r.e.l1)).collect();
                let c = palette(k);
                let style = match v.name {
                    "plain" => ShapeStyle::from(c.mix(0.5)).stroke_width(1),
                    "event" => ShapeStyle::from(c).stroke_width(2),
                    _ => ShapeStyle::from(c).stroke_width(3),
                };
                let label = format!("{} {d} dirs", v.name);
                let series = chart
                    .draw_series(LineSeries::new(pts.clone(), style))
                    .unwrap();
                series
                    .label(label)
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], style));
                match v.name {
                    "plain" => {
                        chart
                            .draw_series(
                                pts.iter()
                                    .map(|&q| TriangleMarker::new(q, 5, c.mix(0.5).filled())),
                            )
                            .unwrap();
                    }
                    "event" => {
                        chart
                            .draw_series(pts.iter().map(|&q| Circle::new(q, 4, c.filled())))
                            .unwrap();
                    }
                    _ => {
                        chart
                            .draw_series(pts.iter().map(|&q| Cross::new(q, 5, c.stroke_width(2))))
                            .unwrap();
                    }
                }
            }
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font((FONT, 12))
            .draw()
            .unwrap();
    }
    root.present().unwrap();
}

fn sci(x: f64) -> String {
    format!("{x:.2e}")
}

fn write_markdown(
    p: &Path,
    rows: &[Row],
    refs: &[(String, f64, usize)],
    ref_steps: usize,
    ref_dirs: usize,
    quick: bool,
) {
    let mut s = String::new();
    writeln!(s, "# Speed against error: the work-precision study\n").unwrap();
    writeln!(s, "Generated by `./scripts/accuracy`{} (the example `crates/hbond-cli/examples/accuracy.rs`); the raw data are in `accuracy.csv`.\n", if quick { " --quick" } else { "" }).unwrap();
    writeln!(s, "Each scene's loading stage (the last stage) is run with a given number of steps, directions and scheme, on one thread; the consolidation stage is the scene's. The reference is the event scheme with {ref_steps} steps and {ref_dirs} directions. Errors:\n").unwrap();
    writeln!(s, "- **L1**: ∫|q − q_ref| dε1 over the loading stage, divided by its strain range and by the reference peak q;").unwrap();
    writeln!(s, "- **fail**: the largest error in the axial strain at failure, over the bonds matched by orientation and contact (bonds failing in one run only are counted as *unmatched*);").unwrap();
    writeln!(s, "- **peak**: the relative error of the peak q.\n").unwrap();
    writeln!(s, "Schemes: `plain` applies each increment and then tests the limits; `event` locates every event inside the increment (docs/theory.md §9.1, the default); `event+exp` adds the exact exponential update of the cell lengths, `l ← l·exp(−n·δε·n)`, in place of forward Euler (option `numerics.kinematics: exponential`).\n").unwrap();
    writeln!(s, "![work-precision](figures/work-precision.svg)\n").unwrap();
    for (scene, wall, nf) in refs {
        writeln!(s, "## {scene}\n").unwrap();
        writeln!(s, "Reference: {wall:.2} s, {nf} failures.\n").unwrap();
        writeln!(
            s,
            "| scheme | directions | steps | wall [s] | L1 | fail | unmatched | peak | status |"
        )
        .unwrap();
        writeln!(
            s,
            "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | --- |"
        )
        .unwrap();
        for r in rows.iter().filter(|r| &r.scene == scene) {
            writeln!(
                s,
                "| {} | {} | {} | {:.4} | {} | {} | {} | {} | {} |",
                r.variant,
                r.directions,
                r.steps,
                r.wall,
                sci(r.e.l1),
                sci(r.e.fail),
                r.e.unmatched,
                sci(r.e.peak),
                if r.status == "ok" {
                    "ok".to_string()
                } else {
                    r.status.replace('|', "/")
                }
            )
            .unwrap();
        }
        writeln!(s).unwrap();
        // Data-driven statements.
        let find = |v: &str, d: usize, n: usize| {
            rows.iter()
                .find(|r| &r.scene == scene && r.variant == v && r.directions == d && r.steps == n)
        };
        let dmax = rows
            .iter()
            .filter(|r| &r.scene == scene)
            .map(|r| r.directions)
            .max()
            .unwrap_or(0);
        let steps: Vec<usize> = {
            let mut v: Vec<usize> = rows
                .iter()
                .filter(|r| &r.scene == scene)
                .map(|r| r.steps)
                .collect();
            v.sort();
            v.dedup();
            v
        };
        writeln!(s, "Measured here:\n").unwrap();
        for &n in &steps {
            if let (Some(p), Some(e)) = (find("plain", dmax, n), find("event", dmax, n)) {
                writeln!(
                    s,
                    "- {n} steps, {dmax} directions: event location changes the L1 error from {} to {} (×{:.1}) and the failure-strain error from {} to {}, for {:.2}× the time.",
                    sci(p.e.l1), sci(e.e.l1), p.e.l1 / e.e.l1.max(1e-300), sci(p.e.fail), sci(e.e.fail), e.wall / p.wall.max(1e-300)
                )
                .unwrap();
            }
        }
        let fine = *steps.last().unwrap_or(&0);
        let dirs: Vec<usize> = {
            let mut v: Vec<usize> = rows
                .iter()
                .filter(|r| &r.scene == scene)
                .map(|r| r.directions)
                .collect();
            v.sort();
            v.dedup();
            v
        };
        let by_dirs: Vec<String> = dirs
            .iter()
            .filter_map(|&d| find("event", d, fine).map(|r| format!("{d}: {}", sci(r.e.l1))))
            .collect();
        writeln!(
            s,
            "- With {fine} steps (event), the L1 error by direction count is {}.",
            by_dirs.join(", ")
        )
        .unwrap();
        let by_steps: Vec<String> = steps
            .iter()
            .filter_map(|&n| find("event", dmax, n).map(|r| format!("{n}: {}", sci(r.e.l1))))
            .collect();
        writeln!(
            s,
            "- With {dmax} directions (event), the L1 error by steps is {}.\n",
            by_steps.join(", ")
        )
        .unwrap();
    }
    writeln!(s, "<!-- conclusions -->").unwrap();
    let conclusions = Path::new("docs/accuracy-conclusions.md");
    if let Ok(text) = std::fs::read_to_string(conclusions) {
        s.push_str(&text);
    }
    // The validation of the run's own error estimate, written by the
    // `direction_error` example.
    let estimate = Path::new("docs/accuracy-direction-error.md");
    if let Ok(text) = std::fs::read_to_string(estimate) {
        s.push('\n');
        s.push_str(&text);
    }
    // The cost and accuracy of `fabric.directions: auto`, written by the
    // `directions_auto` example.
    let auto = Path::new("docs/accuracy-directions-auto.md");
    if let Ok(text) = std::fs::read_to_string(auto) {
        s.push('\n');
        s.push_str(&text);
    }
    std::fs::write(p, s).expect("docs/accuracy.md");
}
