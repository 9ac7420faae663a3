//! `q_error_reliable` (docs/theory.md eq. (63a)): the history marks the
//! steps where the run's error estimate dips, on the default scene.

use hbond_io::rows::HistoryRow;
use hbond_io::run::{run_scene, RunOptions};
use hbond_io::scene::default_scene;

fn history(directions: usize) -> (Vec<HistoryRow>, usize) {
    let mut s = default_scene();
    s.fabric.directions = directions;
    s.output.track_orientations_deg.clear();
    let (r, outcome) = run_scene(
        &s,
        RunOptions {
            keep_rows: true,
            ..RunOptions::default()
        },
    );
    outcome.expect("the default scene runs");
    let r = r.expect("a result");
    (r.history, r.summary.direction_error.unreliable_steps)
}

/// The marks follow eq. (63a) over each stage's own steps; none falls on
/// the elastic part; the summary counts them; and the estimate is far more
/// often below half the true error (against N = 720) on the marked steps
/// than on the others.
#[test]
fn the_marked_steps_are_the_dips_of_the_estimate() {
    let (h, counted) = history(90);
    let marked: Vec<&HistoryRow> = h.iter().filter(|r| !r.q_error_reliable).collect();
    assert_eq!(marked.len(), counted);
    assert!(marked.len() > 20, "{} marked steps", marked.len());
    let first_failure = h.iter().position(|r| r.bond_failure_ratio > 0.0).unwrap();
    assert!(h[..first_failure].iter().all(|r| r.q_error_reliable));
    for (k, r) in h.iter().enumerate() {
        let window = h[k.saturating_sub(19)..=k]
            .iter()
            .filter(|x| x.stage == r.stage)
            .map(|x| x.q_error)
            .fold(0.0, f64::max);
        let scale = r.stress().iter().fold(0.0f64, |a, x| a.max(x.abs()));
        let dip = r.q_error < 0.3 * window && window > 1e-9 * scale;
        assert_eq!(!r.q_error_reliable, dip, "step {}", r.step);
    }
    let (reference, _) = history(720);
    let truth = |r: &HistoryRow| (r.q - reference[r.step].q).abs();
    let peak = h.iter().map(|r| r.q.abs()).fold(0.0, f64::max);
    let (mut n, mut below) = ([0usize; 2], [0usize; 2]);
    for r in h.iter().filter(|r| truth(r) > 1e-6 * peak) {
        let k = usize::from(!r.q_error_reliable);
        n[k] += 1;
        below[k] += usize::from(r.q_error < 0.5 * truth(r));
    }
    let rate = |k: usize| below[k] as f64 / n[k] as f64;
    assert!(
        rate(1) > 2.0 * rate(0),
        "below half: {:.2} of the marked steps, {:.2} of the others",
        rate(1),
        rate(0)
    );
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
    let (r, outcome) = run_scene(
        &s,
        RunOptions {
            keep_rows: true,
            ..RunOptions::default()
        },
    );
    outcome.expect("runs");
    r.expect("a result").history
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
