//! Loading paths: the stage controls as linear constraint rows
//! (docs/theory.md §9.3–9.4), the cyclic and constant-p stages, the
//! second-order work of every step and the response probes.
//!
//! [`reference`] holds the bit-for-bit comparison with the driver that
//! came before the constraint rows.

mod reference;

use crate::util::{fabric, iso, paper_material, unbonded};
use hbond_core::driver::probe::ProbeControl;
use hbond_core::driver::{self, second_order_work, Recorder};
use hbond_core::error::StageFailure;
use hbond_core::params::*;
use hbond_core::record::StepRecord;
use hbond_core::{HbondError, Model};

fn run(
    m: Material,
    f: Fabric,
    n: Numerics,
    stages: &[Stage],
) -> (Model, Recorder, Option<HbondError>) {
    let mut model = Model::for_stages(m, f, n, stages).expect("valid");
    let mut rec = Recorder::default();
    let err = driver::run(&mut model, stages, &mut rec)
        .err()
        .map(HbondError::from);
    (model, rec, err)
}

fn run_ok(m: Material, f: Fabric, n: Numerics, stages: &[Stage]) -> (Model, Recorder) {
    let (model, rec, err) = run(m, f, n, stages);
    if let Some(e) = err {
        panic!("run failed: {e}");
    }
    (model, rec)
}

fn strain_wave(amplitude: f64) -> CyclicControl {
    CyclicControl {
        e11: Some(Amplitude { amplitude }),
        s11: None,
    }
}

fn stress_wave(amplitude: f64) -> CyclicControl {
    CyclicControl {
        e11: None,
        s11: Some(Amplitude { amplitude }),
    }
}

fn cyclic(
    control: CyclicControl,
    lateral: Lateral,
    cycles: usize,
    steps_per_cycle: usize,
) -> Stage {
    Stage::Cyclic {
        name: None,
        control,
        lateral,
        cycles,
        steps_per_cycle,
    }
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// Bond failures per cycle of the stage that starts after the record
/// `start` (index 0 unused: outside the cyclic stage).
fn failures_per_cycle(rec: &Recorder, cycles: usize) -> Vec<usize> {
    let mut per = vec![0; cycles + 1];
    for f in &rec.failures {
        let h = rec
            .history
            .iter()
            .find(|h| h.step == f.step)
            .expect("a step");
        per[h.cycle] += 1;
    }
    per
}

/// Within the range where no bond fails and no contact slides, a strain
/// cycle closes on itself: the stress at the end of every cycle is the
/// stress at its start to 1e-9. The closure is limited by the time
/// integration, not by the driver: it is of order `A²/steps_per_cycle`,
/// first order in the step (forward Euler lengths, eq. (7), leave `2A²/q`
/// after a quarter of `q` steps up and down; the exact exponential update,
/// eq. (8), removes that part), so the cycle is small and the kinematics
/// exponential.
#[test]
fn an_elastic_strain_cycle_closes_on_itself() {
    let n = Numerics {
        kinematics: Kinematics::Exponential,
        ..Numerics::default()
    };
    let (cycles, per) = (3, 80);
    let stages = [
        iso(1e5, 20),
        cyclic(strain_wave(2e-5), Lateral::Stress, cycles, per),
    ];
    let (_, rec) = run_ok(paper_material(), fabric(90), n, &stages);
    let h = &rec.history;
    assert_eq!(h.len(), 21 + cycles * per);
    assert!(rec.failures.is_empty(), "no bond fails");
    assert!(
        h.iter().all(|r| r.sliding_fraction == 0.0),
        "no contact slides"
    );
    let start = &h[20];
    let mut worst = 0.0f64;
    for c in 1..=cycles {
        let end = &h[20 + c * per];
        assert_eq!((end.cycle, h[20 + c * per - 1].cycle), (c, c));
        for j in 0..2 {
            worst = worst.max(rel(end.stress[j], start.stress[j]));
        }
        assert!((end.strain[0] - start.strain[0]).abs() < 1e-15);
        // Each quarter cycle reaches start ± A.
        let up = &h[20 + (c - 1) * per + per / 4];
        assert!((up.strain[0] - start.strain[0] - 2e-5).abs() < 1e-15);
    }
    eprintln!("elastic strain cycle: worst relative stress closure {worst:e}");
    assert!(worst <= 1e-9, "closure {worst:e}");
    assert!(h[..=20].iter().all(|r| r.cycle == 0));
}

/// Drained cycles (σ22 held) of an amplitude above the first failures
/// break bonds in the first cycle and fewer in the later ones: the
/// specimen shakes down.
#[test]
fn drained_cycles_above_the_failure_threshold_break_fewer_bonds_later() {
    let cycles = 6;
    let stages = [
        iso(1e5, 20),
        cyclic(strain_wave(5e-3), Lateral::Stress, cycles, 40),
    ];
    let (_, rec) = run_ok(paper_material(), fabric(90), Numerics::default(), &stages);
    let per = failures_per_cycle(&rec, cycles);
    eprintln!("drained cycles, failures per cycle: {:?}", &per[1..]);
    assert_eq!(per[0], 0, "none during the consolidation");
    assert!(per[1] > 0, "the first cycle breaks bonds");
    assert!(per[2..].iter().all(|&k| k < per[1]), "{per:?}");
    assert!(per[cycles] < per[1] && per[cycles] <= per[2], "{per:?}");
    // σ22 is held at its value at the start of the stage.
    let s22 = rec.history[20].stress[1];
    assert!(rec.history[20..]
        .iter()
        .all(|r| rel(r.stress[1], s22) < 1e-7));
}

/// A constant-p stage holds `p = (σ11 + σ22)/2` at its start value: to
/// the tolerance of eq. (56), `τ max|σ|`, on every step, and to 1e-8 of
/// `p` when `τ = 1e-9` (with the default `τ = 1e-8` the error exceeds
/// 1e-8 of `p` near the peak, where `σ11 ≈ 2.9 p` sets the scale).
#[test]
fn constant_p_is_held_on_every_step() {
    for (m, name) in [(paper_material(), "bonded"), (unbonded(), "unbonded")] {
        for tau in [1e-8, 1e-9] {
            let n = Numerics {
                stress_tolerance: tau,
                ..Numerics::default()
            };
            let stages = [
                iso(1e5, 20),
                Stage::ConstantP {
                    name: None,
                    steps: 200,
                    axial_strain: 0.03,
                },
            ];
            let (_, rec) = run_ok(m.clone(), fabric(90), n, &stages);
            let p0 = rec.history[20].p;
            let mut worst = 0.0f64;
            for r in &rec.history[20..] {
                let scale = r.stress.iter().fold(p0, |a, s| a.max(s.abs()));
                assert!((r.p - p0).abs() <= tau * scale, "{name}: step {}", r.step);
                assert_eq!(r.strain[2], 0.0);
                worst = worst.max(rel(r.p, p0));
            }
            eprintln!("constant p, {name}, tolerance {tau:e}: worst |p − p0|/p0 = {worst:e}");
            if tau == 1e-9 {
                assert!(worst <= 1e-8, "{name}: {worst:e}");
            }
            let last = rec.history.last().unwrap();
            assert!((last.strain[0] - rec.history[20].strain[0] - 0.03).abs() < 1e-12);
            assert!(last.q > 1e5, "{name}: sheared, q = {}", last.q);
        }
    }
}

/// Isochoric (undrained) cycles keep the volume: `εv` stays at its value
/// at the start of the stage to 1e-12 on every step, bonded or not,
/// strain- or stress-driven.
#[test]
fn isochoric_cycles_keep_the_volume() {
    for (m, name) in [(paper_material(), "bonded"), (unbonded(), "unbonded")] {
        for (control, kind) in [(strain_wave(1e-3), "strain"), (stress_wave(3e4), "stress")] {
            let stages = [iso(1e5, 20), cyclic(control, Lateral::Isochoric, 3, 40)];
            let (_, rec) = run_ok(m.clone(), fabric(90), Numerics::default(), &stages);
            let ev0 = rec.history[20].eps_v;
            let worst = rec.history[20..]
                .iter()
                .map(|r| (r.eps_v - ev0).abs())
                .fold(0.0, f64::max);
            eprintln!("isochoric cycles, {name}, {kind}-driven: worst |εv − εv0| = {worst:e}");
            assert!(worst <= 1e-12, "{name} {kind}: {worst:e}");
            assert_eq!(rec.history.len(), 21 + 120);
            // Undrained: the mean stress is free, and moves.
            let dp = rec.history[20..]
                .iter()
                .map(|r| (r.p - rec.history[20].p).abs())
                .fold(0.0, f64::max);
            assert!(dp > 1.0, "{name} {kind}: p moves ({dp})");
        }
    }
}

/// A stress cycle of an amplitude the specimen cannot carry stops cleanly
/// at the limit load, with the "cannot be held" error and every step
/// before it kept, whether σ22 is held too (two stress rows, Newton) or
/// the lateral strain follows (one stress row, bracketing).
#[test]
fn a_stress_cycle_past_the_peak_stops_cleanly() {
    for lateral in [Lateral::Stress, Lateral::Isochoric] {
        let stages = [iso(1e5, 20), cyclic(stress_wave(1e6), lateral, 2, 40)];
        let (model, rec, err) = run(paper_material(), fabric(90), Numerics::default(), &stages);
        let Some(HbondError::StageFailed {
            stage,
            step,
            reason,
            ..
        }) = err
        else {
            panic!("{lateral:?}: the stage should stop, got {err:?}");
        };
        eprintln!("stress cycle past the peak, {lateral:?}: step {step}: {reason}");
        assert_eq!(stage, "stage2");
        // σ11 alone (bracketing) or with σ22 (Newton on both) cannot be held.
        let held = match &reason {
            StageFailure::NotHeld { label, .. } => vec![label.as_str()],
            StageFailure::NotHeldTogether { targets, .. } => {
                targets.iter().map(|(l, _)| l.as_str()).collect()
            }
            other => panic!("{lateral:?}: {other}"),
        };
        assert!(held.contains(&"sigma11"), "{reason}");
        assert!(reason.to_string().contains("cannot be held"), "{reason}");
        let h = &rec.history;
        assert!(h.len() > 25, "the steps before the limit are kept");
        assert_eq!(h.last().unwrap().step, step);
        assert!(h
            .iter()
            .all(|r| r.stress.iter().chain(&r.strain).all(|x| x.is_finite())));
        // It stopped in the first quarter, below start + A, with bonds broken.
        assert!(h.last().unwrap().stress[0] < h[20].stress[0] + 1e6);
        assert!(h.iter().all(|r| r.cycle <= 1));
        assert!(!model.failures().is_empty());
    }
}

/// Recompute the normalised second-order work of each step from the
/// strains and stresses of consecutive records.
fn recomputed(prev: &StepRecord, r: &StepRecord) -> f64 {
    let ds: Vec<f64> = (0..3).map(|j| r.stress[j] - prev.stress[j]).collect();
    let de: Vec<f64> = (0..3).map(|j| r.strain[j] - prev.strain[j]).collect();
    let dot = |a: &[f64], b: &[f64]| a[0] * b[0] + a[1] * b[1] + 2.0 * a[2] * b[2];
    let (ns, ne) = (dot(&ds, &ds).sqrt(), dot(&de, &de).sqrt());
    if ns == 0.0 || ne == 0.0 {
        0.0
    } else {
        dot(&ds, &de) / (ns * ne)
    }
}

/// The `second_order_work` of every step is `Δσ:Δε / (|Δσ| |Δε|)` of its
/// increments, with the tensor contraction (shear counted twice).
#[test]
fn second_order_work_is_that_of_the_step_increments() {
    let aniso = Fabric {
        anisotropy: Anisotropy {
            amplitude: 0.3,
            direction_deg: 30.0,
        },
        ..fabric(72)
    };
    let stages = [
        iso(1e5, 10),
        Stage::Biaxial {
            name: None,
            steps: 80,
            lateral_stress: 1e5,
            axial_strain: 0.02,
        },
    ];
    let (_, rec) = run_ok(paper_material(), aniso, Numerics::default(), &stages);
    let h = &rec.history;
    assert_eq!(h[0].second_order_work, 0.0);
    assert!(
        h.iter().any(|r| r.stress[2] != 0.0),
        "the shear terms count"
    );
    for w in h.windows(2) {
        let want = recomputed(&w[0], &w[1]);
        assert!(
            (w[1].second_order_work - want).abs() <= 1e-12,
            "step {}: {} vs {want}",
            w[1].step,
            w[1].second_order_work
        );
        assert!(w[1].second_order_work.abs() <= 1.0 + 1e-12);
    }
    assert!(h.iter().any(|r| r.second_order_work < 0.0), "the softening");
    assert_eq!(second_order_work([1.0, 0.0, 0.0], [0.0; 3]), 0.0);
    assert!((second_order_work([0.0, 0.0, 1.0], [0.0, 0.0, 2.0]) - 1.0).abs() < 1e-15);
    assert!((second_order_work([1.0, -1.0, 0.0], [-1.0, 1.0, 0.0]) + 1.0).abs() < 1e-15);
}

/// In a bonded elastic state the strain probes follow the macro tangent,
/// `dσ = D dε` to 1e-8, and the second-order work is positive in every
/// direction. (The response is quadratic in the probe, through the cell
/// geometry and the volume: the comparison takes a probe of 1e-9, where
/// the quadratic part is 1e-9 of the linear one.)
#[test]
fn strain_probes_of_a_bonded_elastic_state_follow_the_tangent() {
    let (mut model, _) = run_ok(
        paper_material(),
        fabric(90),
        Numerics::default(),
        &[iso(1e5, 20)],
    );
    let d = model.tangent();
    let probes = model.probe(36, 1e-9, ProbeControl::Strain).unwrap();
    assert_eq!(probes.len(), 36);
    let mut worst = 0.0f64;
    for p in &probes {
        assert!(p.ok);
        let want: Vec<f64> = (0..3)
            .map(|i| (0..3).map(|j| d[i][j] * p.strain[j]).sum())
            .collect();
        let norm = want.iter().map(|v| v * v).sum::<f64>().sqrt();
        let err = (0..3)
            .map(|i| (p.stress[i] - want[i]).powi(2))
            .sum::<f64>()
            .sqrt();
        worst = worst.max(err / norm);
        assert!(p.second_order_work > 0.0, "ψ = {}", p.angle_deg);
        let psi = p.angle_deg.to_radians();
        assert!((p.strain[0] - 1e-9 * psi.cos()).abs() < 1e-15);
        assert!((p.strain[1] - 1e-9 * psi.sin()).abs() < 1e-15);
        assert_eq!(p.strain[2], 0.0);
    }
    eprintln!("strain probes of 1e-9: worst |dσ − D dε| / |D dε| = {worst:e}");
    assert!(worst <= 1e-8, "{worst:e}");
    let wmin = model
        .probe(36, 1e-5, ProbeControl::Strain)
        .unwrap()
        .iter()
        .map(|p| p.second_order_work)
        .fold(1.0, f64::min);
    eprintln!("strain probes of 1e-5: smallest w2 = {wmin}");
    assert!(wmin > 0.0);
    // A stress probe of the same state: positive too, the increments held.
    for p in model.probe(36, 100.0, ProbeControl::Stress).unwrap() {
        assert!(p.ok && p.second_order_work > 0.0);
        let psi = p.angle_deg.to_radians();
        assert!((p.stress[0] - 100.0 * psi.cos()).abs() < 1e-6);
        assert!((p.stress[1] - 100.0 * psi.sin()).abs() < 1e-6);
    }
}

/// The bits of everything a model holds.
fn fingerprint(m: &Model) -> String {
    format!(
        "{:?} {:?} {:?} {:?} {:?} {:?}",
        m.strain().map(f64::to_bits),
        m.stress().map(f64::to_bits),
        m.cell_arrays(),
        m.failures(),
        m.record(0, 0, 0),
        m.volume().to_bits()
    )
}

/// Probing leaves the model as it was, bit for bit, also past the peak
/// where probes break bonds or cannot be held.
#[test]
fn probing_leaves_the_model_unchanged() {
    let stages = [
        iso(1e5, 20),
        Stage::Biaxial {
            name: None,
            steps: 60,
            lateral_stress: 1e5,
            axial_strain: 0.012,
        },
    ];
    let (mut model, _) = run_ok(paper_material(), fabric(90), Numerics::default(), &stages);
    let before = fingerprint(&model);
    let tangent = model.clone().tangent();
    for (control, size) in [(ProbeControl::Strain, 1e-3), (ProbeControl::Stress, 1e5)] {
        let probes = model.probe(24, size, control).unwrap();
        assert!(probes
            .iter()
            .all(|p| p.strain.iter().chain(&p.stress).all(|x| x.is_finite())));
    }
    assert_eq!(fingerprint(&model), before);
    assert_eq!(model.tangent(), tangent);
}

/// Past a limit point a stress probe that cannot be held is not `ok`, with
/// zeros (never a NaN); bad arguments name the argument.
#[test]
fn stress_probes_that_cannot_be_held_are_not_ok() {
    let stages = [
        iso(1e5, 20),
        Stage::Biaxial {
            name: None,
            steps: 80,
            lateral_stress: 1e5,
            axial_strain: 0.016,
        },
    ];
    let (model, _) = run_ok(paper_material(), fabric(90), Numerics::default(), &stages);
    let probes = model.probe(36, 1e6, ProbeControl::Stress).unwrap();
    let lost: Vec<_> = probes.iter().filter(|p| !p.ok).collect();
    eprintln!(
        "stress probes of 1 MPa past the peak: {} of 36 cannot be held",
        lost.len()
    );
    assert!(!lost.is_empty() && lost.len() < 36);
    for p in lost {
        assert_eq!(
            (p.strain, p.stress, p.second_order_work),
            ([0.0; 3], [0.0; 3], 0.0)
        );
    }
    assert!(probes.iter().all(|p| p.second_order_work.is_finite()));
    for (d, s, field) in [
        (0, 1e-5, "directions"),
        (36, -1e-5, "size"),
        (36, f64::NAN, "size"),
    ] {
        match model.probe(d, s, ProbeControl::Strain) {
            Err(HbondError::InvalidParameter { field: f, .. }) => assert_eq!(f, field),
            other => panic!("{other:?}"),
        }
    }
    assert!("shear".parse::<ProbeControl>().is_err());
}

/// Bad cyclic and constant-p stages are refused, naming the field.
#[test]
fn bad_loading_stages_name_the_field() {
    let bad = |s: Stage| match s.validate("stages[1]") {
        Err(HbondError::InvalidParameter { field, .. }) => field,
        other => panic!("{other:?}"),
    };
    let both = CyclicControl {
        e11: Some(Amplitude { amplitude: 1e-3 }),
        s11: Some(Amplitude { amplitude: 1e5 }),
    };
    assert_eq!(
        bad(cyclic(both, Lateral::Stress, 1, 4)),
        "stages[1].control"
    );
    assert_eq!(
        bad(cyclic(CyclicControl::default(), Lateral::Stress, 1, 4)),
        "stages[1].control"
    );
    assert_eq!(
        bad(cyclic(strain_wave(1e-3), Lateral::Stress, 1, 6)),
        "stages[1].steps_per_cycle"
    );
    assert_eq!(
        bad(cyclic(strain_wave(0.0), Lateral::Stress, 1, 4)),
        "stages[1].control.e11.amplitude"
    );
    assert_eq!(
        bad(cyclic(stress_wave(-1.0), Lateral::Stress, 1, 4)),
        "stages[1].control.s11.amplitude"
    );
    assert_eq!(
        bad(cyclic(strain_wave(0.6), Lateral::Stress, 1, 4)),
        "stages[1].control.e11.amplitude"
    );
    assert_eq!(
        bad(cyclic(strain_wave(1e-3), Lateral::Stress, 0, 4)),
        "stages[1].cycles"
    );
    assert_eq!(
        bad(Stage::ConstantP {
            name: None,
            steps: 0,
            axial_strain: 0.01
        }),
        "stages[1].steps"
    );
    assert_eq!(
        bad(Stage::ConstantP {
            name: None,
            steps: 10,
            axial_strain: f64::INFINITY
        }),
        "stages[1].axial_strain"
    );
}
