//! The run's own estimate of its discretization error in the orientations
//! (docs/theory.md §11): small where the integrand is smooth, of the size
//! of the true error where failures make it rough, and free: the stress is
//! unchanged and the estimate is the same for any thread count.

use hbond_core::driver::{Driver, Recorder};
use hbond_core::params::*;
use hbond_core::record::StepRecord;
use hbond_core::Model;

/// The paper's bonded biaxial test (the default material and fabric) with
/// `n` directions, to 3 % axial strain.
fn biaxial(n: usize, threads: usize) -> Vec<StepRecord> {
    let stages = [
        Stage::Isotropic {
            name: None,
            steps: 50,
            pressure: 1e5,
        },
        Stage::Biaxial {
            name: None,
            steps: 300,
            lateral_stress: 1e5,
            axial_strain: 0.03,
        },
    ];
    let fabric = Fabric {
        directions: n,
        ..Fabric::default()
    };
    let numerics = Numerics {
        threads,
        ..Numerics::default()
    };
    let mut m = Model::for_stages(Material::default(), fabric, numerics, &stages).unwrap();
    let mut rec = Recorder::default();
    Driver::new(&mut m).run(&stages, &mut rec).unwrap();
    rec.history
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

#[test]
fn without_failures_the_estimate_is_negligible() {
    let h = biaxial(180, 1);
    let first = h
        .iter()
        .position(|r| r.bond_failure_ratio > 0.0)
        .expect("the test breaks bonds");
    assert!(first > 60, "an elastic part to test: {first}");
    for r in &h[1..first] {
        let scale = r.stress[0].abs().max(r.stress[1].abs());
        assert!(
            r.q_error <= 1e-6 * scale && r.p_error <= 1e-6 * scale,
            "step {}: q_error {} p_error {} against {scale}",
            r.step,
            r.q_error,
            r.p_error
        );
    }
}

#[test]
fn with_failures_the_estimate_is_within_a_factor_4_of_the_true_error() {
    let coarse = biaxial(180, 0);
    let fine = biaxial(1440, 0);
    // The reference q at the ε11 of a coarse step, along the fine run
    // (ε11 grows monotonically in the shear stage).
    let shear: Vec<(f64, f64)> = fine
        .iter()
        .filter(|r| r.stage == 1)
        .map(|r| (r.strain[0], r.q))
        .collect();
    let reference = |e: f64| {
        let k = shear.partition_point(|p| p.0 < e).clamp(1, shear.len() - 1);
        let (a, b) = (shear[k - 1], shear[k]);
        a.1 + (b.1 - a.1) * (e - a.0) / (b.0 - a.0)
    };
    let first = coarse
        .iter()
        .position(|r| r.bond_failure_ratio > 0.0)
        .unwrap();
    let mut ratios = Vec::new();
    for c in &coarse[first..] {
        let truth = (c.q - reference(c.strain[0])).abs();
        if truth > 0.0 && c.q_error > 0.0 {
            ratios.push(c.q_error / truth);
        }
    }
    assert!(ratios.len() > 100, "{} steps compared", ratios.len());
    let m = median(ratios);
    assert!(
        (0.25..=4.0).contains(&m),
        "median estimate / true error = {m}"
    );
}

#[test]
fn the_estimate_is_the_same_for_any_thread_count() {
    let one = biaxial(720, 1);
    for t in [2, 4] {
        let other = biaxial(720, t);
        for (a, b) in one.iter().zip(&other) {
            assert_eq!(a.q_error.to_bits(), b.q_error.to_bits(), "{t} threads");
            assert_eq!(a.p_error.to_bits(), b.p_error.to_bits(), "{t} threads");
        }
    }
}
