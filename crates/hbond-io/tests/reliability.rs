//! `q_error_reliable` (docs/theory.md eq. (63a)): the history marks the
//! steps where the run's error estimate dips, on the default scene.

use hbond_io::rows::HistoryRow;
use hbond_io::run::{run_scene, RunOptions};
use hbond_io::scene::default_scene;

fn history(directions: usize) -> (Vec<HistoryRow>, usize) {
    let mut s = default_scene();
    s.fabric.directions = directions;
    s.output.track_orientations_deg.clear();
    let r = run_scene(
        &s,
        RunOptions {
            keep_rows: true,
            ..RunOptions::default()
        },
    )
    .expect("the default scene runs");
    (r.history, r.summary.direction_error.unreliable_steps)
}

/// The raw half-differences `(e_q, e_p)` of eq. (63) and the strain of
/// every step of the default scene at `directions`, from the driver itself.
fn raw(directions: usize) -> Vec<hbond_core::record::StepRecord> {
    use hbond_core::driver::{self, Recorder};
    let s = default_scene();
    let mut f = s.fabric.clone();
    f.directions = directions;
    let mut m = hbond_core::Model::for_stages(s.material.clone(), f, s.numerics.clone(), &s.stages)
        .unwrap();
    let mut rec = Recorder::default();
    driver::run(&mut m, &s.stages, &mut rec).unwrap();
    rec.history
}

/// The run's `q_error` is the envelope of eq. (63b) over the raw
/// half-differences, the marks follow eq. (63a) on the raw values over
/// each stage's own steps; none falls on the elastic part; the summary
/// counts them; and against N = 720 the envelope is at least half the true
/// error at more of the steps than the raw half-difference.
#[test]
fn the_estimate_is_the_envelope_and_the_marks_are_the_dips() {
    let (h, counted) = history(90);
    let raw = raw(90);
    assert_eq!(raw.len(), h.len());
    let marked: Vec<&HistoryRow> = h.iter().filter(|r| !r.q_error_reliable).collect();
    assert_eq!(marked.len(), counted);
    assert!(marked.len() > 20, "{} marked steps", marked.len());
    let first_failure = h.iter().position(|r| r.bond_failure_ratio > 0.0).unwrap();
    assert!(h[..first_failure].iter().all(|r| r.q_error_reliable));
    let mut path = vec![0.0f64; raw.len()];
    for k in 1..raw.len() {
        let d: f64 = (0..3)
            .map(|i| (raw[k].strain[i] - raw[k - 1].strain[i]).powi(2))
            .sum();
        path[k] = path[k - 1] + d.sqrt();
    }
    for (k, r) in h.iter().enumerate() {
        let same = |j: usize| raw[j].stage == raw[k].stage;
        let window = (k.saturating_sub(19)..=k)
            .filter(|&j| same(j))
            .map(|j| raw[j].q_error)
            .fold(0.0, f64::max);
        let scale = r.stress().iter().fold(0.0f64, |a, x| a.max(x.abs()));
        let dip = raw[k].q_error < 0.3 * window && window > 1e-9 * scale;
        assert_eq!(!r.q_error_reliable, dip, "step {}", r.step);
        let envelope = (0..=k)
            .filter(|&j| same(j) && path[k] - path[j] <= hbond_core::direction_error::ENVELOPE)
            .map(|j| raw[j].q_error)
            .fold(0.0, f64::max);
        assert_eq!(r.q_error.to_bits(), envelope.to_bits(), "step {}", r.step);
    }
    let (reference, _) = history(720);
    let truth = |r: &HistoryRow| (r.q - reference[r.step].q).abs();
    let peak = h.iter().map(|r| r.q.abs()).fold(0.0, f64::max);
    let (mut n, mut covered, mut covered_raw) = (0usize, 0usize, 0usize);
    for (k, r) in h.iter().enumerate().filter(|(_, r)| truth(r) > 1e-6 * peak) {
        n += 1;
        covered += usize::from(r.q_error >= 0.5 * truth(r));
        covered_raw += usize::from(raw[k].q_error >= 0.5 * truth(r));
    }
    let (c, c0) = (covered as f64 / n as f64, covered_raw as f64 / n as f64);
    println!("at least half the true error: envelope {c:.3}, raw {c0:.3} of {n} steps");
    assert!(c > c0 && c >= 0.85, "envelope {c:.3}, raw {c0:.3}");
}

/// The history of the default scene at `directions`, shortened to 2 % of
/// axial strain in 200 steps, with Weibull strengths of modulus 5 (the
/// paper's means) and `k` replicas per direction.
fn scattered(directions: usize, k: usize) -> Vec<HistoryRow> {
    use hbond_core::params::{Distribution, Stage};
    let mut s = default_scene();
    s.fabric.directions = directions;
    s.fabric.cells_per_direction = k;
    s.output.track_orientations_deg.clear();
    let g = 0.918_168_742_399_760_6; // Γ(1 + 1/5)
    let weibull = |mean: f64| {
        Some(Distribution::Weibull {
            scale: mean / g,
            modulus: 5.0,
        })
    };
    let b = s.material.bond.as_mut().expect("bonded");
    b.strength.scatter.compression = weibull(5.0e5);
    b.strength.scatter.traction = weibull(5.0e5);
    b.strength.scatter.shear = weibull(6.0e5);
    if let Stage::Biaxial {
        steps,
        axial_strain,
        ..
    } = &mut s.stages[1]
    {
        (*steps, *axial_strain) = (200, 0.02);
    }
    run_scene(
        &s,
        RunOptions {
            keep_rows: true,
            ..RunOptions::default()
        },
    )
    .expect("runs")
    .history
}

/// With replicas the history gives the standard error over them (eq.
/// (72a)): zero on the elastic part and without replicas, positive once
/// bonds fail, and falling as `1/√k` (k = 4 against 16, the mean over the
/// loading within a factor 2 of the ratio 2).
#[test]
fn the_replica_standard_error_falls_as_one_over_root_k() {
    let one = history(90).0;
    assert!(one
        .iter()
        .all(|r| r.q_replica_se == 0.0 && r.p_replica_se == 0.0));
    let mean = |h: &[HistoryRow]| {
        let first = h.iter().position(|r| r.bond_failure_ratio > 0.0).unwrap();
        assert!(h[..first]
            .iter()
            .all(|r| r.q_replica_se < 1e-6 * r.p.abs().max(1.0)));
        assert!(h[first + 5..].iter().all(|r| r.q_replica_se > 0.0));
        h[first..].iter().map(|r| r.q_replica_se).sum::<f64>() / (h.len() - first) as f64
    };
    let (k4, k16) = (mean(&scattered(90, 4)), mean(&scattered(90, 16)));
    let ratio = k4 / k16;
    eprintln!("mean q_replica_se: k = 4: {k4:.1} Pa, k = 16: {k16:.1} Pa, ratio {ratio:.2}");
    assert!(
        (1.0..=4.0).contains(&ratio),
        "se(k = 4) / se(k = 16) = {ratio}"
    );
}
