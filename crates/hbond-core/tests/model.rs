//! Material-point tests: tolerances of the event scheme, the Coulomb and
//! equilibrium invariants, the unbonded limit, the g flag, the macro
//! tangent, the mirror reduction, thread-count determinism and the same
//! results with and without the `parallel` feature.

use crate::util::{
    biaxial_test, check_state, fabric, largest_failure_strain_difference, material, Tolerance,
};
use hbond_core::driver::{self, Observer, Recorder};
use hbond_core::params::*;
use hbond_core::record::{FailureEvent, StepRecord};
use hbond_core::{ContactState, HbondError, Model};
use std::path::Path;

fn run(m: Material, f: Fabric, n: Numerics, stages: &[Stage]) -> (Model, Recorder) {
    let mut model = Model::for_stages(m, f, n, stages).expect("valid");
    let mut rec = Recorder::default();
    if let Err(e) = driver::run(&mut model, stages, &mut rec) {
        panic!("run failed: {e}");
    }
    (model, rec)
}

/// On a strain-controlled path, failure strains agree within 1e-6 between
/// 100 and 10000 steps (event location).
#[test]
fn failure_strains_converge_with_event_location() {
    let stages = |n| {
        vec![Stage::Proportional {
            name: None,
            steps: n,
            lambda: -1.0,
            axial_strain: 0.02,
        }]
    };
    let (_, coarse) = run(material(), fabric(90), Numerics::default(), &stages(100));
    let (_, fine) = run(material(), fabric(90), Numerics::default(), &stages(10000));
    assert!(
        coarse.failures.len() > 50,
        "{} failures",
        coarse.failures.len()
    );
    let worst = largest_failure_strain_difference(&coarse.failures, &fine.failures);
    eprintln!("largest failure-strain difference, 100 vs 10000 steps: {worst:.3e}");
    assert!(worst < 1e-6, "{worst}");
}

struct Invariants {
    mu: f64,
    steps: usize,
    worst_coulomb: f64,
    worst_residual: f64,
}

impl Observer for Invariants {
    type Error = std::convert::Infallible;

    fn on_step(
        &mut self,
        m: &Model,
        r: &StepRecord,
        _f: &[FailureEvent],
    ) -> Result<(), Self::Error> {
        // The Coulomb cone and |R| ≤ 1e-9 max|F| in every cell, with the
        // other invariants of a committed state.
        if let Err(e) = check_state(m, r, &Tolerance::tight(m.numerics())) {
            panic!("{e}");
        }
        let a = m.cell_arrays();
        for i in 0..a.len() {
            if a.get(i).collapsed {
                continue;
            }
            if let ContactState::Broken(_) = a.get(i).c1 {
                if a.get(i).fn1 > 0.0 {
                    let ratio = a.get(i).ft1.abs() / (self.mu * a.get(i).fn1);
                    self.worst_coulomb = self.worst_coulomb.max(ratio);
                }
            }
            let c = a.get(i);
            let scale = c.force_scale();
            if scale > 0.0 {
                let r = c.residual(m.law()).abs() / scale;
                self.worst_residual = self.worst_residual.max(r);
            }
        }
        self.steps += 1;
        Ok(())
    }
}

/// `|Ft1| ≤ μ Fn1 (1 + 1e-12)` for every Broken contact and `|R| ≤ 1e-9 max|F|`
/// after every step of the bonded biaxial test.
#[test]
fn coulomb_and_equilibrium_hold_after_every_step() {
    let m = material();
    let stages = biaxial_test(300, 0.06);
    let mut model = Model::for_stages(m.clone(), fabric(90), Numerics::default(), &stages).unwrap();
    let mut obs = Invariants {
        mu: m.friction_angle_deg.to_radians().tan(),
        steps: 0,
        worst_coulomb: 0.0,
        worst_residual: 0.0,
    };
    driver::run(&mut model, &stages, &mut obs).unwrap();
    eprintln!(
        "{} steps: max |Ft|/(mu Fn) = {:.15}, max |R|/max|F| = {:.3e}",
        obs.steps, obs.worst_coulomb, obs.worst_residual
    );
    assert!(obs.worst_coulomb > 0.999, "some contact slid");
}

/// Bonds of strength 1e-9 N break at once: the same history as the unbonded
/// specimen to a relative 1e-6.
#[test]
fn negligible_bonds_equal_the_unbonded_specimen() {
    let stages = biaxial_test(200, 0.04);
    let mut weak = material();
    weak.bond = weak.bond.map(|mut b| {
        b.strength = Strength::fixed(1e-9, 1e-9, 1e-9);
        b
    });
    let unbonded = Material {
        bond: None,
        ..material()
    };
    let (_, a) = run(weak, fabric(90), Numerics::default(), &stages);
    let (_, b) = run(unbonded, fabric(90), Numerics::default(), &stages);
    assert_eq!(a.history.len(), b.history.len());
    let scale = b
        .history
        .iter()
        .map(|h| h.stress[0].abs())
        .fold(0.0, f64::max);
    let mut worst = 0.0f64;
    for (x, y) in a.history.iter().zip(&b.history) {
        for k in 0..3 {
            worst = worst.max((x.stress[k] - y.stress[k]).abs() / scale);
            worst = worst.max((x.strain[k] - y.strain[k]).abs() / 0.04);
        }
    }
    eprintln!("weak bonds vs unbonded: largest relative difference {worst:.3e}");
    assert!(worst < 1e-6, "{worst}");
    assert!(a.history.last().unwrap().bond_failure_ratio > 0.99);
}

/// `rotation_constraint: false` (g = 0) changes the response of a sliding
/// scene: the g term is wired into the cell system.
#[test]
fn rotation_constraint_flag_changes_a_sliding_response() {
    let stages = biaxial_test(100, 0.03);
    let unbonded = Material {
        bond: None,
        ..material()
    };
    let g0 = Material {
        rotation_constraint: false,
        ..unbonded.clone()
    };
    let (_, a) = run(unbonded, fabric(36), Numerics::default(), &stages);
    let (_, b) = run(g0, fabric(36), Numerics::default(), &stages);
    let (qa, qb) = (a.history.last().unwrap().q, b.history.last().unwrap().q);
    assert!(
        a.history.iter().any(|h| h.sliding_fraction > 0.0),
        "the scene slides"
    );
    assert!(
        ((qa - qb) / qa).abs() > 1e-3,
        "g has no effect: q = {qa} vs {qb}"
    );
}

/// The macro tangent agrees with central finite differences of the stress.
#[test]
fn macro_tangent_matches_finite_differences() {
    let mut model = Model::new(material(), fabric(36), Numerics::default()).unwrap();
    for _ in 0..10 {
        model.strain_increment([1e-4, -2e-5, 3e-5]).unwrap();
    }
    let d = model.tangent();
    let h = 1e-9;
    for j in 0..3 {
        let mut p = model.clone();
        let mut q = model.clone();
        let mut e = [0.0; 3];
        e[j] = h;
        let sp = p.evaluate(e, false);
        e[j] = -h;
        let sq = q.evaluate(e, false);
        for i in 0..3 {
            let fd = (sp[i] - sq[i]) / (2.0 * h);
            let scale = d.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
            assert!(
                (d[i][j] - fd).abs() < 1e-5 * scale,
                "D[{i}][{j}] = {} vs fd {fd}",
                d[i][j]
            );
        }
    }
}

/// The mirror reduction gives the full computation's results to 1e-12.
#[test]
fn mirror_reduction_matches_the_full_set() {
    let stages = biaxial_test(200, 0.05);
    let full = Numerics {
        symmetry: Symmetry::Off,
        ..Numerics::default()
    };
    let (mm, a) = run(material(), fabric(90), Numerics::default(), &stages);
    let (mf, b) = run(material(), fabric(90), full, &stages);
    assert!(mm.orientations().mirrored && !mf.orientations().mirrored);
    let scale = b
        .history
        .iter()
        .map(|h| h.stress[0].abs())
        .fold(0.0, f64::max);
    for (x, y) in a.history.iter().zip(&b.history) {
        for k in 0..3 {
            assert!(
                (x.stress[k] - y.stress[k]).abs() <= 1e-12 * scale,
                "step {}: {:?} vs {:?}",
                x.step,
                x.stress,
                y.stress
            );
            assert!(
                (x.strain[k] - y.strain[k]).abs() <= 1e-12,
                "step {}",
                x.step
            );
        }
        assert!((x.bond_failure_ratio - y.bond_failure_ratio).abs() <= 1e-12);
    }
    assert_eq!(a.failures.len(), b.failures.len());
    for (x, y) in a.failures.iter().zip(&b.failures) {
        assert_eq!(
            (x.orientation_index, x.contact, x.mode),
            (y.orientation_index, y.contact, y.mode)
        );
    }
}

/// Results are bitwise identical for 1, 2 and 4 threads (with enough cells
/// for the parallel path to be taken).
#[test]
fn bitwise_identical_across_thread_counts() {
    let stages = biaxial_test(60, 0.02);
    let runs: Vec<Recorder> = [1usize, 2, 4]
        .iter()
        .map(|&t| {
            run(
                material(),
                fabric(2048),
                Numerics {
                    threads: t,
                    ..Numerics::default()
                },
                &stages,
            )
            .1
        })
        .collect();
    for r in &runs[1..] {
        assert_eq!(r.history, runs[0].history);
        assert_eq!(r.failures, runs[0].failures);
    }
}

/// A stage that cannot be held stops with an error naming the stage and the
/// strain; the steps before it are kept.
#[test]
fn lost_stress_control_is_a_clean_error() {
    // A lateral tension held while the specimen is pulled axially: the
    // bonds fail in traction until no cell is left to carry it.
    let stages = vec![Stage::Biaxial {
        name: Some("pull".into()),
        steps: 200,
        lateral_stress: -1.0e5,
        axial_strain: -0.05,
    }];
    let mut model =
        Model::for_stages(material(), fabric(36), Numerics::default(), &stages).unwrap();
    let mut rec = Recorder::default();
    let err = HbondError::from(driver::run(&mut model, &stages, &mut rec).unwrap_err());
    match &err {
        HbondError::StageFailed { stage, strain, .. } => {
            assert_eq!(stage, "pull");
            assert!(strain[0] < 0.0);
        }
        other => panic!("unexpected {other}"),
    }
    let msg = err.to_string();
    assert!(msg.contains("pull") && msg.contains("eps11"), "{msg}");
    assert!(rec.history.len() > 10, "the steps before are kept");
    assert!(rec
        .history
        .iter()
        .all(|h| h.stress.iter().all(|s| s.is_finite())));
}

/// Results are bitwise the same with and without the `parallel` feature
/// (rayon): the digest of a run's bits must be the one committed in
/// `tests/digest.txt`. `scripts/check` runs the core tests with the feature
/// on and off, so both builds are held to that digest. A change that moves
/// results on purpose rewrites it with `HBOND_UPDATE_DIGEST=1` (and says
/// so in its commit).
#[test]
fn digest_for_feature_parity() {
    let stages = biaxial_test(60, 0.02);
    let n = Numerics {
        threads: 2,
        ..Numerics::default()
    };
    let (model, rec) = run(material(), fabric(1024), n, &stages);
    let mut h: u64 = 0xcbf29ce484222325;
    let mut eat = |x: f64| {
        for b in x.to_bits().to_le_bytes() {
            h ^= b as u64;
            h = h.wrapping_mul(0x100000001b3);
        }
    };
    for r in &rec.history {
        r.stress.iter().chain(r.strain.iter()).for_each(|x| eat(*x));
        eat(r.bond_failure_ratio);
    }
    for f in model.failures() {
        f.strain.iter().for_each(|x| eat(*x));
    }
    assert!(rec.failures.len() > 100, "the run exercises failures");
    let feature = if cfg!(feature = "parallel") {
        "parallel"
    } else {
        "serial"
    };
    let got = format!("{h:016x}");
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/digest.txt");
    if std::env::var_os("HBOND_UPDATE_DIGEST").is_some() {
        std::fs::write(&path, format!("{got}\n")).unwrap();
        return;
    }
    let want = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert_eq!(
        got,
        want.trim(),
        "the digest of the run ({feature}) differs from crates/hbond-core/tests/digest.txt \
         (a deliberate change of the results rewrites it with HBOND_UPDATE_DIGEST=1)"
    );
}
