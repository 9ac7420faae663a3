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
