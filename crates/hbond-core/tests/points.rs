//! `Points`, the batched material points of a finite-element code: bitwise
//! equivalence with `Model`, trial and revert, failures, the consistent
//! tangent against finite differences, snapshots and their corruption, and
//! determinism across thread counts and features.

use crate::util::{biaxial_test, fabric, iso, material};
use hbond_core::driver::{self, Recorder};
use hbond_core::params::*;
use hbond_core::{FailureKind, Integrator, JumpEdge, Model, Points, SnapshotError};

type M3 = [[f64; 3]; 3];

fn numerics(threads: usize) -> Numerics {
    Numerics {
        threads,
        ..Numerics::default()
    }
}

/// A model of every orientation consolidated to 100 kPa.
fn consolidated(directions: usize, n: Numerics) -> Model {
    let mut m = Model::new(material(), fabric(directions), n).unwrap();
    driver::run(&mut m, &[iso(1.0e5, 20)], &mut Recorder::default()).unwrap();
    m
}

/// The per-step strain increments of a bonded biaxial test run by the
/// driver (mixed control, σ22 held): a realistic path through bonded,
/// sliding and broken states, with bond failures and collapses.
fn biaxial_increments(steps: usize, axial: f64) -> Vec<[f64; 3]> {
    let stages = biaxial_test(steps, axial);
    let mut m = Model::for_stages(material(), fabric(90), numerics(1), &stages).unwrap();
    let mut rec = Recorder::default();
    driver::run(&mut m, &stages, &mut rec).unwrap();
    let h: Vec<[f64; 3]> = rec
        .history
        .iter()
        .filter(|r| r.stage == 1)
        .map(|r| r.strain)
        .collect();
    let mut prev = rec.history.iter().rfind(|r| r.stage == 0).unwrap().strain;
    let mut out = Vec::new();
    for e in h {
        out.push([e[0] - prev[0], e[1] - prev[1], e[2] - prev[2]]);
        prev = e;
    }
    out
}

fn bits3(a: [f64; 3]) -> [u64; 3] {
    a.map(f64::to_bits)
}

#[test]
fn points_equal_model_bit_for_bit_along_a_bonded_biaxial_path() {
    let mut model = consolidated(90, numerics(1));
    let mut pts = Points::from_model(&model, 3).unwrap();
    for i in 0..3 {
        assert_eq!(bits3(pts.stress(i)), bits3(model.stress()));
    }
    // A shear component, too, so that the mirror symmetry is broken.
    let path: Vec<[f64; 3]> = biaxial_increments(150, 0.015)
        .into_iter()
        .enumerate()
        .map(|(k, d)| if k >= 100 { [d[0], d[1], 2e-5] } else { d })
        .collect();
    let mut sliding_seen = false;
    for (k, de) in path.iter().enumerate() {
        let s = model.strain_increment(*de).unwrap();
        let r = pts.integrate(&[*de; 3], k % 2 == 0).unwrap();
        for i in 0..3 {
            assert_eq!(bits3(r.stress[i]), bits3(s), "step {k}, point {i}");
        }
        assert!(pts.update());
        for i in 0..3 {
            assert!(
                pts.cell_arrays(i) == model.cell_arrays(),
                "cells at step {k}"
            );
            assert_eq!(bits3(pts.strain(i)), bits3(model.strain()));
            let rec = model.record(0, k, 0);
            assert_eq!(
                pts.bond_failure_ratio(i).to_bits(),
                rec.bond_failure_ratio.to_bits()
            );
            assert_eq!(
                pts.active_fraction(i).to_bits(),
                rec.active_fraction.to_bits()
            );
            assert_eq!(pts.volume(i).to_bits(), model.volume().to_bits());
        }
        sliding_seen |= model.record(0, 0, 0).sliding_fraction > 0.0;
    }
    let last = model.record(0, 0, 0);
    assert!(!model.failures().is_empty(), "the path breaks bonds");
    assert!(sliding_seen, "the path makes cells slide");
    assert!(last.active_fraction < 1.0, "the path collapses cells");
}

#[test]
fn a_mirrored_model_expands_to_every_orientation() {
    let stages = vec![iso(1.0e5, 20)];
    let mut m = Model::for_stages(material(), fabric(90), numerics(1), &stages).unwrap();
    assert!(m.orientations().mirrored);
    driver::run(&mut m, &stages, &mut Recorder::default()).unwrap();
    let mut pts = Points::from_model(&m, 1).unwrap();
    let o = m.orientations();
    for i in 0..90 {
        assert!(
            pts.cell_arrays(0).get(i) == m.cell_arrays().get(o.slot_of(i)),
            "orientation {i}"
        );
    }
    let (s, t) = (pts.stress(0), m.stress());
    assert!(
        (s[0] - t[0]).abs() < 1e-9 * t[0]
            && (s[1] - t[1]).abs() < 1e-9 * t[0]
            && s[2].abs() < 1e-9 * t[0]
    );
    // Shear may be applied.
    let r = pts.integrate(&[[1e-4, -2e-5, 3e-5]], false).unwrap();
    assert!(r.stress[0][2].abs() > 1.0);
}

#[test]
fn integrate_restarts_from_s0_and_revert_discards_the_trial() {
    let model = consolidated(90, numerics(1));
    let mut pts = Points::from_model(&model, 4).unwrap();
    let e0 = model.strain();
    let before = pts.to_bytes();
    let de1: Vec<[f64; 3]> = (0..4)
        .map(|i| [1e-4 * (i + 1) as f64, -3e-5, 1e-5])
        .collect();
    let de2 = vec![[5e-4, 1e-4, -2e-5]; 4];
    let (s1, t1) = {
        let r = pts.integrate(&de1, true).unwrap();
        (r.stress.to_vec(), r.tangent.unwrap().to_vec())
    };
    pts.integrate(&de2, true).unwrap();
    pts.revert();
    assert!(!pts.update(), "nothing to update after a revert");
    assert_eq!(pts.to_bytes(), before, "s0 untouched");
    let r = pts.integrate(&de1, true).unwrap();
    assert_eq!(r.stress, &s1[..]);
    assert_eq!(r.tangent.unwrap(), &t1[..]);
    // With or without the tangent, the same stress.
    let r = pts.integrate(&de1, false).unwrap();
    assert!(r.tangent.is_none());
    for (a, b) in r.stress.iter().zip(&s1) {
        assert_eq!(bits3(*a), bits3(*b));
    }
    assert!(pts.update());
    assert!(!pts.update(), "a trial is committed once");
    for i in 0..4 {
        assert_eq!(
            pts.strain(i),
            [e0[0] + de1[i][0], e0[1] + de1[i][1], e0[2] + de1[i][2]]
        );
        assert_eq!(bits3(pts.stress(i)), bits3(s1[i]));
    }
}

#[test]
fn a_failing_point_is_reported_and_leaves_s0_untouched() {
    let model = consolidated(60, numerics(1));
    let mut pts = Points::from_model(&model, 5).unwrap();
    let good = vec![[1e-4, -2e-5, 0.0]; 5];
    pts.integrate(&good, false).unwrap();
    pts.update();
    let before = pts.to_bytes();
    let reference = pts.integrate(&good, true).unwrap().stress.to_vec();
    pts.revert();

    let mut bad = good.clone();
    bad[3] = [f64::NAN, 0.0, 0.0];
    bad[4] = [0.6, 0.0, 0.0];
    let e = pts.integrate(&bad, true).unwrap_err();
    assert_eq!((e.point, e.kind), (3, FailureKind::NonFiniteIncrement));
    assert!(e.step_factor > 0.0 && e.step_factor < 1.0);
    assert!(e.to_string().contains("material point 3"), "{e}");
    assert!(
        !pts.update(),
        "a failed integration leaves nothing to update"
    );
    assert_eq!(pts.to_bytes(), before);

    bad[3] = good[3];
    let e = pts.integrate(&bad, true).unwrap_err();
    assert_eq!((e.point, e.kind), (4, FailureKind::IncrementTooLarge));
    assert!((e.step_factor - 0.75).abs() < 1e-12, "{}", e.step_factor);
    assert_eq!(pts.to_bytes(), before);

    let e = pts.integrate(&good[..2], true).unwrap_err();
    assert_eq!(e.kind, FailureKind::WrongLength);

    // The other points are not corrupted: the same results as before.
    let again = pts.integrate(&good, true).unwrap().stress.to_vec();
    assert_eq!(again, reference);
}

#[test]
fn an_increment_that_would_invert_a_point_proposes_a_step_factor() {
    let mut pts = Points::new(material(), fabric(30), numerics(1), 2).unwrap();
    for _ in 0..2 {
        pts.integrate(&[[0.0, 0.0, 0.45]; 2], false).unwrap();
        pts.update();
    }
    let de = [[0.0, 0.0, 0.0], [0.0, 0.0, 0.45]];
    let before = pts.to_bytes();
    let e = pts.integrate(&de, false).unwrap_err();
    assert_eq!((e.point, e.kind), (1, FailureKind::Inverted));
    assert!(e.message.contains("invert"), "{}", e.message);
    assert!(e.step_factor > 0.0 && e.step_factor < 1.0);
    assert_eq!(pts.to_bytes(), before);
    let cut = [de[0], [0.0, 0.0, 0.45 * e.step_factor]];
    pts.integrate(&cut, false)
        .expect("the proposed step is admissible");
}

#[test]
fn strength_factors_weaken_a_point() {
    let model = consolidated(90, numerics(1));
    let mut pts = Points::from_model(&model, 2).unwrap();
    pts.set_strength_factors(&[1.0, 0.8]).unwrap();
    assert_eq!(pts.strength_factor(1), 0.8);
    assert!(pts.set_strength_factors(&[1.0, 0.0]).is_err());
    assert!(pts.set_strength_factors(&[1.0]).is_err());
    assert!(pts.set_strength_factors(&[1.0, f64::NAN]).is_err());
    let mut first = [None, None];
    for k in 0..200 {
        pts.integrate(&[[1e-4, -2e-5, 0.0]; 2], false).unwrap();
        pts.update();
        for (i, f) in first.iter_mut().enumerate() {
            if f.is_none() && pts.bond_failure_ratio(i) > 0.0 {
                *f = Some(k);
            }
        }
    }
    let (a, b) = (first[0].unwrap(), first[1].unwrap());
    assert!(b < a, "the weaker point breaks first ({b} vs {a})");
    // The same law as a material whose strengths are scaled.
    let mut m = material();
    let s = &mut m.bond.as_mut().unwrap().strength;
    s.compression *= 0.8;
    s.traction *= 0.8;
    s.shear *= 0.8;
    let mut weak = Points::new(m, fabric(90), numerics(1), 1).unwrap();
    let mut scaled = Points::new(material(), fabric(90), numerics(1), 1).unwrap();
    scaled.set_strength_factors(&[0.8]).unwrap();
    for _ in 0..150 {
        let de = [[2e-4, -5e-5, 1e-5]];
        let x = weak.integrate(&de, true).unwrap().stress[0];
        let y = scaled.integrate(&de, true).unwrap().stress[0];
        assert_eq!(bits3(x), bits3(y));
        weak.update();
        scaled.update();
    }
}

// ---------------------------------------------------------------- tangent

/// Centred finite differences of `integrate` from the same s0.
fn fd_tangent(pts: &mut Points, de: [f64; 3], h: f64) -> M3 {
    let mut d = [[0.0; 3]; 3];
    for j in 0..3 {
        let (mut a, mut b) = (de, de);
        a[j] += h;
        b[j] -= h;
        let sp = pts.integrate(&[a], false).unwrap().stress[0];
        let sm = pts.integrate(&[b], false).unwrap().stress[0];
        for i in 0..3 {
            d[i][j] = (sp[i] - sm[i]) / (2.0 * h);
        }
    }
    d
}

fn rel_err(a: &M3, b: &M3) -> f64 {
    let mut err: f64 = 0.0;
    let mut scale: f64 = 0.0;
    for i in 0..3 {
        for j in 0..3 {
            err = err.max((a[i][j] - b[i][j]).abs());
            scale = scale.max(a[i][j].abs());
        }
    }
    err / scale
}

/// The discrete state of every cell after integrating `de` (contact
/// states, collapse, failures): equal for `de ± h` when no event enters
/// or leaves the perturbation.
fn discrete_after(pts: &Points, de: [f64; 3]) -> Vec<u64> {
    let mut p = pts.clone();
    p.integrate(&[de], false).unwrap();
    p.update();
    let a = p.cell_arrays(0);
    (0..a.len())
        .map(|i| {
            let mut h = std::collections::hash_map::DefaultHasher::new();
            use std::hash::{Hash, Hasher};
            let c = a.get(i);
            (c.c1, c.c2, c.collapsed, c.failed1, c.failed2).hash(&mut h);
            h.finish()
        })
        .collect()
}

#[derive(Default, Debug)]
struct Errors {
    /// Largest error where no event enters the perturbation, and the count.
    clean: (f64, usize),
    /// Largest error where one does, and the count.
    event: (f64, usize),
}

/// Along a biaxial path (with a shear component), the tangent against
/// finite differences, sorted into the states of the brief.
fn tangent_errors(kin: Kinematics, h: f64) -> [Errors; 3] {
    let n = Numerics {
        kinematics: kin,
        ..numerics(1)
    };
    let mut pts = Points::from_model(&consolidated(90, n), 1).unwrap();
    let path: Vec<[f64; 3]> = biaxial_increments(200, 0.02)
        .into_iter()
        .map(|d| [d[0], d[1], 1.5e-5])
        .collect();
    let mut out: [Errors; 3] = Default::default();
    let mut bfr_before = 0.0;
    let mut failed_last = false;
    for de in path {
        let d = pts.integrate(&[de], true).unwrap().tangent.unwrap()[0];
        let f = fd_tangent(&mut pts, de, h);
        let err = rel_err(&d, &f);
        let sliding = {
            let a = pts.cell_arrays(0);
            a.iter().any(|c| c.c1.is_sliding())
        };
        let bonded = pts.bond_failure_ratio(0) == 0.0 && !sliding;
        let class = if failed_last {
            Some(2)
        } else if bonded {
            Some(0)
        } else if sliding {
            Some(1)
        } else {
            None
        };
        if let Some(class) = class {
            let mut dirs = Vec::new();
            for j in 0..3 {
                for s in [-h, h] {
                    let mut x = de;
                    x[j] += s;
                    dirs.push(discrete_after(&pts, x));
                }
            }
            let event = dirs.iter().any(|x| *x != dirs[0]);
            let slot = if event {
                &mut out[class].event
            } else {
                &mut out[class].clean
            };
            slot.0 = slot.0.max(err);
            slot.1 += 1;
        }
        pts.integrate(&[de], false).unwrap();
        pts.update();
        let bfr = pts.bond_failure_ratio(0);
        failed_last = bfr > bfr_before;
        bfr_before = bfr;
    }
    out
}

#[test]
fn the_tangent_equals_finite_differences_of_integrate() {
    for kin in [Kinematics::Euler, Kinematics::Exponential] {
        let e = tangent_errors(kin, 1e-8);
        let names = ["bonded elastic", "sliding", "right after a failure"];
        for (name, e) in names.iter().zip(&e) {
            println!(
                "{kin:?} {name}: {} steps without an event in the perturbation, largest relative error {:.2e}; \
                 {} with one, largest {:.2e}",
                e.clean.1, e.clean.0, e.event.1, e.event.0
            );
            assert!(e.clean.1 > 0, "{kin:?} {name}: no step sampled");
            assert!(e.clean.0 < 1e-5, "{kin:?} {name}: {:.3e}", e.clean.0);
        }
    }
}

/// With a perturbation of 1e-5 (a tenth of the step) events enter it: the
/// finite differences then straddle a kink, and the error is reported.
/// Without an event, the error is the finite differences' own, of order h².
#[test]
fn the_tangent_where_an_event_falls_inside_the_perturbation() {
    let e = tangent_errors(Kinematics::Euler, 1e-5);
    let names = ["bonded elastic", "sliding", "right after a failure"];
    for (name, e) in names.iter().zip(&e) {
        println!(
            "h = 1e-5, {name}: {} steps without an event in the perturbation, largest relative error {:.2e}; \
             {} with one, largest {:.2e}",
            e.clean.1, e.clean.0, e.event.1, e.event.0
        );
        assert!(e.clean.0 < 1e-3, "{name}: {:.3e}", e.clean.0);
    }
    assert!(
        e.iter().any(|e| e.event.1 > 0),
        "some event falls inside the perturbation"
    );
}

#[test]
fn the_tangent_differs_from_the_trial_state_tangent_by_the_order_of_the_step() {
    let mut model = consolidated(90, numerics(1));
    let mut pts = Points::from_model(&model, 1).unwrap();
    let de = [1e-4, -3e-5, 2e-5];
    let d = pts.integrate(&[de], true).unwrap().tangent.unwrap()[0];
    model.evaluate(de, true);
    let t = model.trial_tangent().unwrap();
    let e = rel_err(&d, &t);
    assert!(e > 1e-6 && e < 1e-3, "{e:e}");
}

// ---------------------------------------------------------------- snapshots

/// A tiny deterministic generator (xorshift64*).
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
}

#[test]
fn model_snapshot_mid_run_continues_bit_for_bit() {
    let path = biaxial_increments(120, 0.012);
    let mut a = consolidated(90, numerics(1));
    for de in &path[..60] {
        a.strain_increment(*de).unwrap();
    }
    let bytes = a.to_bytes();
    let mut b = Model::from_bytes(&bytes).unwrap();
    assert_eq!(b.to_bytes(), bytes);
    assert_eq!(bits3(b.stress()), bits3(a.stress()));
    assert_eq!(b.failures(), a.failures());
    for de in &path[60..] {
        assert_eq!(
            bits3(a.strain_increment(*de).unwrap()),
            bits3(b.strain_increment(*de).unwrap())
        );
    }
    assert_eq!(a.to_bytes(), b.to_bytes());
    assert_eq!(a.tangent(), b.tangent());
    // A mirrored model, run by the driver, too.
    let stages = biaxial_test(40, 0.004);
    let mut m = Model::for_stages(material(), fabric(90), numerics(1), &stages).unwrap();
    driver::run(&mut m, &stages[..1], &mut Recorder::default()).unwrap();
    let mut again = Model::from_bytes(&m.to_bytes()).unwrap();
    assert!(again.orientations().mirrored);
    let (mut r1, mut r2) = (Recorder::default(), Recorder::default());
    driver::Driver::new(&mut m)
        .run_stage(1, &stages[1], &mut r1)
        .unwrap();
    driver::Driver::new(&mut again)
        .run_stage(1, &stages[1], &mut r2)
        .unwrap();
    assert_eq!(r1.history, r2.history);
}

#[test]
fn points_snapshot_mid_run_continues_bit_for_bit() {
    let path = biaxial_increments(120, 0.012);
    let mut a = Points::from_model(&consolidated(90, numerics(1)), 3).unwrap();
    a.set_strength_factors(&[1.0, 0.9, 1.1]).unwrap();
    let de = |d: [f64; 3]| vec![d, [d[0], d[1], 1e-5], [0.5 * d[0], d[1], 0.0]];
    for d in &path[..60] {
        a.integrate(&de(*d), true).unwrap();
        a.update();
    }
    // A pending trial is not part of the snapshot.
    a.integrate(&de(path[60]), true).unwrap();
    let bytes = a.to_bytes();
    let mut b = Points::from_bytes(&bytes).unwrap();
    assert!(!b.has_trial());
    assert_eq!(b.to_bytes(), bytes);
    a.revert();
    for d in &path[60..] {
        let x = a.integrate(&de(*d), true).unwrap();
        let (sx, tx) = (x.stress.to_vec(), x.tangent.unwrap().to_vec());
        let y = b.integrate(&de(*d), true).unwrap();
        assert_eq!(sx, y.stress);
        assert_eq!(tx, y.tangent.unwrap());
        a.update();
        b.update();
    }
    assert_eq!(a.to_bytes(), b.to_bytes());
}

#[test]
fn corrupted_snapshots_give_typed_errors() {
    let mut m = consolidated(30, numerics(1));
    m.strain_increment([1e-3, -2e-4, 1e-4]).unwrap();
    let mut p = Points::from_model(&m, 3).unwrap();
    p.integrate(&[[1e-3, 0.0, 0.0]; 3], false).unwrap();
    p.update();
    let (mb, pb) = (m.to_bytes(), p.to_bytes());

    assert!(matches!(
        Model::from_bytes(&pb),
        Err(SnapshotError::WrongKind { .. })
    ));
    assert!(matches!(
        Points::from_bytes(&mb),
        Err(SnapshotError::WrongKind { .. })
    ));
    assert!(matches!(
        Model::from_bytes(b""),
        Err(SnapshotError::Truncated { .. })
    ));
    assert!(matches!(
        Model::from_bytes(b"HBOND"),
        Err(SnapshotError::Truncated { .. })
    ));
    assert!(matches!(
        Model::from_bytes(b"not a snapshot at all, just text"),
        Err(SnapshotError::BadMagic)
    ));
    let mut v = mb.clone();
    v[9] = 3;
    let e = Model::from_bytes(&v).unwrap_err();
    assert!(
        matches!(
            e,
            SnapshotError::UnsupportedVersion {
                found: 3,
                supported: 2
            }
        ),
        "{e}"
    );
    assert!(e.to_string().contains("version 3"));
    assert!(matches!(
        Model::from_bytes(&mb[..mb.len() - 1]),
        Err(SnapshotError::Truncated { .. })
    ));
    let mut longer = mb.clone();
    longer.push(0);
    assert!(matches!(
        Model::from_bytes(&longer),
        Err(SnapshotError::TrailingBytes(1))
    ));

    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    let mut kinds = std::collections::BTreeMap::new();
    for trial in 0..3000 {
        let src = if trial % 2 == 0 { &mb } else { &pb };
        let mut b = src.clone();
        match rng.below(5) {
            0 => b.truncate(rng.below(src.len())),
            1 => {
                let i = rng.below(b.len());
                b[i] ^= 1 << rng.below(8);
            }
            2 => {
                let i = rng.below(b.len());
                b[i] = rng.next() as u8;
            }
            3 => {
                let i = rng.below(b.len());
                b.insert(i, rng.next() as u8);
            }
            _ => {
                let i = rng.below(b.len());
                let n = 1 + rng.below(16);
                for x in b.iter_mut().skip(i).take(n) {
                    *x = rng.next() as u8;
                }
            }
        }
        let result = std::panic::catch_unwind(|| {
            if trial % 2 == 0 {
                Model::from_bytes(&b).map(|m| m.to_bytes())
            } else {
                Points::from_bytes(&b).map(|p| p.to_bytes())
            }
        })
        .expect("no panic on corrupted bytes");
        match result {
            // Only a mutation that changed nothing decodes.
            Ok(again) => assert_eq!(&again, src, "trial {trial}: a wrong state was accepted"),
            Err(e) => {
                assert!(!e.to_string().is_empty());
                *kinds
                    .entry(
                        format!("{e:?}")
                            .split(['(', ' ', '{'])
                            .next()
                            .unwrap()
                            .to_string(),
                    )
                    .or_insert(0) += 1;
            }
        }
    }
    println!("corruptions rejected: {kinds:?}");
    assert!(kinds.len() >= 4, "{kinds:?}");
}

#[test]
fn reframed_payload_corruptions_never_panic() {
    // A flipped bit in the payload under a recomputed checksum (a forged
    // snapshot): decoding and validation refuse it or give another state,
    // never a panic.
    let p = Points::new(material(), fabric(30), numerics(1), 2).unwrap();
    let pb = p.to_bytes();
    let start = hbond_core::snapshot::HEADER_LEN;
    let mut refused = 0;
    for i in start..pb.len() {
        let mut c = pb.clone();
        c[i] ^= 0x80;
        let sum = fnv(&[&c[..19], &c[start..]]);
        c[19..27].copy_from_slice(&sum.to_le_bytes());
        let r = std::panic::catch_unwind(|| Points::from_bytes(&c).map(|x| x.to_bytes()))
            .expect("no panic");
        match r {
            Ok(x) => assert_ne!(x, pb, "byte {i}"),
            Err(e) => {
                assert!(!matches!(e, SnapshotError::Checksum), "byte {i}: {e}");
                refused += 1;
            }
        }
    }
    assert!(refused > 0);
}

fn fnv(parts: &[&[u8]]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for p in parts {
        for b in *p {
            h ^= u64::from(*b);
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
    h
}

// ---------------------------------------------------------------- determinism

/// FNV-1a of the bits of every stress and tangent along a path.
fn run_digest(threads: usize, points: usize, directions: usize) -> u64 {
    let model = consolidated(directions, numerics(threads));
    let mut pts = Points::from_model(&model, points).unwrap();
    let factors: Vec<f64> = (0..points)
        .map(|i| 0.9 + 0.2 * (i as f64 / points.max(2) as f64))
        .collect();
    pts.set_strength_factors(&factors).unwrap();
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut eat = |x: f64| {
        for b in x.to_bits().to_le_bytes() {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
    };
    for k in 0..120 {
        let de: Vec<[f64; 3]> = (0..points)
            .map(|i| {
                [
                    1.5e-4,
                    -4e-5 - 1e-6 * i as f64,
                    if k > 60 { 2e-5 } else { 0.0 },
                ]
            })
            .collect();
        let r = pts.integrate(&de, true).unwrap();
        for (s, t) in r.stress.iter().zip(r.tangent.unwrap()) {
            s.iter().for_each(|x| eat(*x));
            t.iter().flatten().for_each(|x| eat(*x));
        }
        pts.update();
    }
    h
}

/// The digests of [`run_digest`] (16 points of 90 directions; 1 point of
/// 600 directions), recorded with the `parallel` feature: `scripts/check`
/// runs the core tests with the feature on and off, so both builds are held
/// to them.
const DIGESTS: [u64; 2] = [0xc8b8_08f0_1acf_dde8, 0x5716_31e9_0f60_d728];

#[test]
fn points_are_bitwise_identical_for_1_2_4_threads_and_without_the_feature() {
    let many: Vec<u64> = [1, 2, 4].iter().map(|&t| run_digest(t, 16, 90)).collect();
    assert!(many.iter().all(|d| *d == many[0]), "{many:x?}");
    // Few points of many cells: the cells are spread instead.
    let wide: Vec<u64> = [1, 2, 4].iter().map(|&t| run_digest(t, 1, 600)).collect();
    assert!(wide.iter().all(|d| *d == wide[0]), "{wide:x?}");
    println!("digests: [{:#x}, {:#x}]", many[0], wide[0]);
    assert_eq!(
        [many[0], wide[0]],
        DIGESTS,
        "the bits moved: cfg(feature = \"parallel\") = {}",
        cfg!(feature = "parallel")
    );
}

// ---------------------------------------------------------------- contract

/// Drive any [`Integrator`] along a path; the stresses of every step.
fn drive<I: Integrator>(m: &mut I, path: &[[f64; 3]]) -> Vec<[u64; 3]> {
    let mut out = Vec::new();
    for (k, de) in path.iter().enumerate() {
        let r = m.integrate(&[*de], k % 3 == 0).unwrap();
        out.push(bits3(r.stress[0]));
        if k % 7 == 3 {
            // A revert, then the same increment again.
            m.revert();
            assert!(!m.update(), "nothing to commit after a revert");
            m.integrate(&[*de], false).unwrap();
        }
        assert!(m.update());
        assert!(!m.update(), "a trial commits once");
    }
    out
}

/// `Model` and `Points` share one contract: the same stresses along a path
/// through the trait, the same refusals with the same kinds and step
/// factors, and no NaN stress.
#[test]
fn model_and_points_share_the_integrator_contract() {
    let model = consolidated(30, numerics(1));
    let mut pts = Points::from_model(&model, 1).unwrap();
    let mut model = model;
    let path: Vec<[f64; 3]> = biaxial_increments(120, 0.012)
        .into_iter()
        .map(|d| [d[0], d[1], 1e-5])
        .collect();
    assert_eq!(drive(&mut model, &path), drive(&mut pts, &path));
    assert_eq!(Integrator::points(&model), 1);
    for bad in [
        [f64::NAN, 0.0, 0.0],
        [0.6, 0.0, 0.0],
        [0.0, f64::INFINITY, 0.0],
    ] {
        let a = Integrator::integrate(&mut model, &[bad], true).unwrap_err();
        let b = pts.integrate(&[bad], true).unwrap_err();
        assert_eq!(a, b, "{bad:?}");
        assert!(!model.update() && !pts.update());
    }
    let e = Integrator::integrate(&mut model, &[[0.0; 3]; 2], false).unwrap_err();
    assert_eq!(e.kind, FailureKind::WrongLength);
}

// ---------------------------------------------------------------- jumps

/// Points consolidated to 100 kPa and one increment per point, growing from
/// point to point: the first ones set off no event, the last ones several.
fn jump_setup(threads: usize) -> (Points, Vec<[f64; 3]>) {
    let model = consolidated(60, numerics(threads));
    let pts = Points::from_model(&model, 6).unwrap();
    let de = (0..6)
        .map(|i| {
            let k = 0.2 + 0.8 * i as f64;
            [2e-3 * k, -6e-4 * k, 1e-4 * k]
        })
        .collect();
    (pts, de)
}

/// The events of point `i` for the increment `de_i` (every other point at 0).
fn events_of(pts: &mut Points, i: usize, de_i: [f64; 3]) -> usize {
    let mut de = vec![[0.0; 3]; pts.len()];
    de[i] = de_i;
    pts.integrate(&de, false).unwrap();
    pts.revert();
    pts.trial_events(i)
}

fn along(start: Option<[f64; 3]>, to: [f64; 3], s: f64) -> [f64; 3] {
    match start {
        None => [s * to[0], s * to[1], s * to[2]],
        Some(a) => [
            a[0] + s * (to[0] - a[0]),
            a[1] + s * (to[1] - a[1]),
            a[2] + s * (to[2] - a[2]),
        ],
    }
}

#[test]
fn locate_jump_gives_the_fraction_just_past_each_points_first_event() {
    let (mut pts, de) = jump_setup(1);
    let before = pts.to_bytes();
    let counts: Vec<usize> = {
        pts.integrate(&de, false).unwrap();
        (0..6).map(|i| pts.trial_events(i)).collect()
    };
    println!("events of the whole increments: {counts:?}");
    assert_eq!(counts[0], 0, "the smallest increment sets off no event");
    assert!(counts[5] > 1, "the largest sets off several");
    let b = 30;
    let w = 0.5f64.powi(b as i32);
    let found = pts.locate_jump(&de, None, b, JumpEdge::First).unwrap();
    println!("fractions: {found:?}");
    assert!(!pts.update(), "the trial is discarded");
    assert_eq!(pts.to_bytes(), before, "s0 untouched");
    for (i, c) in counts.iter().enumerate() {
        assert_eq!(pts.trial_events(i), *c, "trial_events kept");
    }
    for (i, s) in found.iter().enumerate() {
        let Some(s) = *s else {
            assert_eq!(counts[i], 0, "point {i}: events, but no jump located");
            continue;
        };
        assert!(counts[i] > 0 && s > 0.0 && s <= 1.0, "point {i}: {s}");
        // Just past the first event: it is set off at s, not a bracket
        // width before, and the later points meet it sooner.
        assert!(
            events_of(&mut pts, i, along(None, de[i], s)) > 0,
            "point {i}"
        );
        assert_eq!(
            events_of(&mut pts, i, along(None, de[i], s - w)),
            0,
            "point {i}"
        );
    }
    let s: Vec<f64> = found.iter().flatten().copied().collect();
    assert!(s.len() >= 4 && s.windows(2).all(|p| p[1] < p[0]), "{s:?}");
    assert_eq!(pts.to_bytes(), before);
}

#[test]
fn locate_jump_between_two_increments_is_a_bisection_of_each_point() {
    // A path that does not start at s0 (two iterates of a global Newton
    // iteration on the two sides of a jump): each point is bisected on its
    // own, the bracket halved `bisections` times from [0, 1], exactly as a
    // caller would bisect it with `integrate` and `trial_events`.
    let (mut pts, to) = jump_setup(1);
    let start: Vec<[f64; 3]> = to.iter().map(|d| [0.6 * d[0], 0.5 * d[1], 0.0]).collect();
    let b = 12;
    let found = pts
        .locate_jump(&to, Some(&start), b, JumpEdge::First)
        .unwrap();
    let mut located = 0;
    for i in 0..6 {
        let e0 = events_of(&mut pts, i, start[i]);
        let e1 = events_of(&mut pts, i, to[i]);
        let expect = (e1 > e0).then(|| {
            let (mut lo, mut hi) = (0.0, 1.0);
            for _ in 0..b {
                let mid = 0.5 * (lo + hi);
                if events_of(&mut pts, i, along(Some(start[i]), to[i], mid)) > e0 {
                    hi = mid;
                } else {
                    lo = mid;
                }
            }
            hi
        });
        assert_eq!(
            found[i].map(f64::to_bits),
            expect.map(f64::to_bits),
            "point {i}"
        );
        located += expect.is_some() as usize;
    }
    assert!(located >= 3, "{found:?}");
    // The last edge: just past the whole jump, every event of `to` reached.
    let last = pts
        .locate_jump(&to, Some(&start), b, JumpEdge::Last)
        .unwrap();
    let w = 0.5f64.powi(b as i32);
    for i in 0..6 {
        let e1 = events_of(&mut pts, i, to[i]);
        assert_eq!(last[i].is_some(), found[i].is_some(), "point {i}");
        if let (Some(l), Some(f)) = (last[i], found[i]) {
            assert!(
                l >= f,
                "point {i}: the whole jump ends past its first event"
            );
            assert!(events_of(&mut pts, i, along(Some(start[i]), to[i], l)) >= e1);
            assert!(events_of(&mut pts, i, along(Some(start[i]), to[i], l - w)) < e1);
        }
    }
    let several = (0..6).any(|i| last[i] > found[i]);
    assert!(
        several,
        "a point whose jump is several events: {found:?} {last:?}"
    );
    // From s0 itself, the bracket of the cells' failure fractions locates
    // the same first event as the bisection of the path from zero.
    let zero = vec![[0.0; 3]; 6];
    let cells = pts.cells_per_point() as u64;
    let c0 = pts.cell_updates();
    let guessed = pts.locate_jump(&to, None, 40, JumpEdge::First).unwrap();
    let c1 = pts.cell_updates();
    let bisected = pts
        .locate_jump(&to, Some(&zero), 40, JumpEdge::First)
        .unwrap();
    let c2 = pts.cell_updates();
    let searched = guessed.iter().flatten().count() as u64;
    // Bisected: 2 integrations per point and 40 per located jump; with the
    // failure fractions, 1 per point, 2 checks and the ~20 halvings from the
    // bracket of width 2e-6 to 2^-40 per jump.
    assert_eq!(c2 - c1, (2 * 6 + 40 * searched) * cells);
    assert!(
        c1 - c0 <= (6 + 24 * searched) * cells,
        "{} integrations",
        (c1 - c0) / cells
    );
    println!(
        "integrations: {} with the fractions, {} bisected",
        (c1 - c0) / cells,
        (c2 - c1) / cells
    );
    let close = |guessed: &[Option<f64>], bisected: &[Option<f64>]| {
        for (g, s) in guessed.iter().zip(bisected) {
            assert_eq!(g.is_some(), s.is_some());
            if let (Some(g), Some(s)) = (g, s) {
                assert!((g - s).abs() <= 2.0 * 0.5f64.powi(40), "{g} against {s}");
            }
        }
    };
    close(&guessed, &bisected);
    let guessed = pts.locate_jump(&to, None, 40, JumpEdge::Last).unwrap();
    let bisected = pts
        .locate_jump(&to, Some(&zero), 40, JumpEdge::Last)
        .unwrap();
    close(&guessed, &bisected);
}

#[test]
fn locate_jump_refuses_what_integrate_refuses_and_is_the_same_on_any_thread_count() {
    let (mut pts, de) = jump_setup(1);
    let e = pts
        .locate_jump(&de[..4], None, 20, JumpEdge::First)
        .unwrap_err();
    assert_eq!((e.point, e.kind), (4, FailureKind::WrongLength));
    assert!(e.message.contains("`to`"), "{}", e.message);
    let e = pts
        .locate_jump(&de, Some(&de[..2]), 20, JumpEdge::First)
        .unwrap_err();
    assert_eq!((e.point, e.kind), (2, FailureKind::WrongLength));
    assert!(e.message.contains("`start`"), "{}", e.message);
    let mut bad = de.clone();
    bad[2] = [0.7, 0.0, 0.0];
    let e = pts
        .locate_jump(&bad, None, 20, JumpEdge::First)
        .unwrap_err();
    assert_eq!((e.point, e.kind), (2, FailureKind::IncrementTooLarge));
    let one = pts.locate_jump(&de, None, 50, JumpEdge::First).unwrap();
    for threads in [2, 4] {
        let (mut p, de) = jump_setup(threads);
        let many = p.locate_jump(&de, None, 50, JumpEdge::First).unwrap();
        assert_eq!(
            one.iter().map(|s| s.map(f64::to_bits)).collect::<Vec<_>>(),
            many.iter().map(|s| s.map(f64::to_bits)).collect::<Vec<_>>(),
            "{threads} threads"
        );
    }
}
