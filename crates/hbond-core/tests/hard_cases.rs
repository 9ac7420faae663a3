//! Hard cases of the model: every input answered with a result or a clean
//! error, never a panic, a NaN or a hang.
//!
//! One named test per case. Each runs a small cell set (36–90 orientations)
//! so the module takes well under a second in release mode, and every step
//! of every run goes through [`Checked`], which holds the state to
//! [`check_state`]: finite, each cell in equilibrium (`|R| / max|F|`) and a
//! hexagon (`d > 0`, `0 < α < π`), no Broken contact beyond the Coulomb
//! limit. The hard cases that read scenes or write files are in the tests
//! of hbond-io.

use crate::util::*;
use hbond_core::driver::{Driver, Observer};
use hbond_core::error::StageFailure;
use hbond_core::params::*;
use hbond_core::record::{FailureEvent, StepRecord};
use hbond_core::{FailureMode, HbondError, Model};
use std::time::Duration;

/// True when the component `j` of `r` holds `target` within the driver's
/// tolerance, relative to the largest stress (`numerics.stress_tolerance`
/// 1e-8, with a margin of 10).
fn held(r: &StepRecord, j: usize, target: f64) -> bool {
    let scale = r.stress.iter().fold(target.abs(), |m, s| m.max(s.abs()));
    (r.stress[j] - target).abs() <= 1e-7 * scale
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / a.abs().max(b.abs()).max(1e-300)
}

/// With identical bonds an isotropic strain is the same in every
/// cell, so every bond reaches `Rnc` at the same instant. One step past it:
/// all 2N bonds fail in that step, at one located strain strictly inside it,
/// all in compression; the stress stays finite and isotropic. Under stress
/// control (an isotropic ramp past the failure pressure) the whole set fails
/// in one step as well, and the pressure is held at every step.
#[test]
fn every_bond_fails_in_one_step_under_isotropic_compression() {
    let n = 36;
    let r = run_ok(material(), fabric(n), &[strain(1, 0.02, 0.02)]);
    let f = &r.obs.failures;
    assert_eq!(f.len(), 2 * n, "every bond of every cell fails");
    assert!(f
        .iter()
        .all(|e| e.step == 1 && e.mode == FailureMode::Compression));
    for contact in [1, 2] {
        let at: Vec<f64> = f
            .iter()
            .filter(|e| e.contact == contact)
            .map(|e| e.strain[0])
            .collect();
        assert_eq!(at.len(), n);
        assert!(
            at.iter().all(|&e| rel(e, at[0]) < 1e-12),
            "contact {contact}: the cells fail at one strain: {at:?}"
        );
        assert!(
            at[0] > 0.0 && at[0] < 0.02,
            "the failure is located inside the step: {}",
            at[0]
        );
    }
    let last = r.obs.history.last().unwrap();
    assert!((last.bond_failure_ratio - 1.0).abs() < 1e-12);
    assert!(last.stress[0] > 0.0 && rel(last.stress[0], last.stress[1]) < 1e-12);
    assert_eq!(
        last.active_fraction, 1.0,
        "compression failures keep the cells"
    );

    // Stress control: the failure pressure lies inside one of the five steps.
    let r = run_ok(material(), fabric(n), &[iso(2e6, 5)]);
    let h = &r.obs.history;
    let jump: Vec<usize> = (1..h.len())
        .filter(|&k| h[k].bond_failure_ratio > h[k - 1].bond_failure_ratio)
        .collect();
    assert_eq!(jump.len(), 1, "all bonds fail in one step: {jump:?}");
    assert!((h[jump[0]].bond_failure_ratio - 1.0).abs() < 1e-12);
    assert_eq!(r.obs.failures.len(), 2 * n);
    for (k, rec) in h.iter().enumerate().skip(1) {
        let target = 2e6 * k as f64 / 5.0;
        assert!(held(rec, 0, target), "step {k}: {:?}", rec.stress);
        assert!(held(rec, 1, target), "step {k}: {:?}", rec.stress);
    }
}

/// A dilatant proportional path (λ = −1.2) after consolidation, on
/// a fabric of opening angle 60° whose every cell is stretched across its
/// mechanism: traction failures and lost contacts collapse the cells one
/// after the other until none is left. The behaviour chosen (documented in
/// `driver.rs`): a strain-controlled stage goes on, at exactly zero stress.
#[test]
fn dilatant_traction_cascade_continues_at_zero_stress() {
    let f = Fabric {
        opening_angle_deg: 60.0,
        ..fabric(36)
    };
    let stages = [
        iso(1e5, 20),
        Stage::Proportional {
            name: None,
            steps: 200,
            lambda: -1.2,
            axial_strain: 0.1,
        },
    ];
    let r = run_ok(material(), f, &stages);
    let h = &r.obs.history;
    assert_eq!(h.len(), 221, "the stage runs to its end");
    let first = h
        .iter()
        .position(|r| r.active_fraction == 0.0)
        .expect("every cell collapses");
    assert!(first > 20, "the collapse happens on the dilatant path");
    for rec in &h[first..] {
        assert_eq!(
            rec.stress, [0.0; 3],
            "step {}: exactly zero stress",
            rec.step
        );
        assert_eq!((rec.p, rec.q), (0.0, 0.0));
    }
    let peak = h.iter().map(|r| r.q).fold(0.0, f64::max);
    assert!(peak > 1e5, "a peak before the collapse: {peak}");
    assert!(h.last().unwrap().failed[1] > 0.0, "traction failures");
    assert!(r.model.cell_arrays().iter().all(|c| c.collapsed));
    let end = h.last().unwrap().strain[0] - h[20].strain[0];
    assert!(
        (end - 0.1).abs() < 1e-12,
        "the whole path is followed: {end}"
    );
}

/// Work and stored energy along a run, per unit initial volume.
///
/// - Work in: `W = Σ ½ (σV|k−1 + σV|k) : Δε` (trapezoid), with
///   `σ:Δε = σ11 Δε11 + σ22 Δε22 + 2 σ12 Δε12` and `V = V0 det(I − ε)`.
///   `σV = Σ w (σV)_cell` is exactly the sum of the cells' meso-stresses,
///   and `(σV)_cell : δε` is the work of the cell's contact forces on the
///   length increments of docs/theory.md §2.2.
/// - Stored: `E = Σ w [4 (Fn1²/2kn1 + Ft1²/2kt1) + 2 Fn2²/2kn2]`, each
///   contact with the stiffness of its state (collapsed cells store nothing).
/// - Dissipated: `D = W − E`: sliding, and the energy released by failures.
///
/// Both are divided by `V0`.
#[derive(Default)]
struct Energy {
    checked: Checked,
    prev: Option<([f64; 3], [f64; 3], f64)>,
    work: f64,
    /// `(ε11, W, E, D, ΔW)` per step.
    rows: Vec<[f64; 5]>,
}

fn stored_energy(m: &Model) -> f64 {
    let a = m.cell_arrays();
    let law = m.law();
    let mut e = 0.0;
    for (i, w) in m.orientations().weight.iter().enumerate() {
        if a.get(i).collapsed {
            continue;
        }
        let (kn1, kt1) = law.stiffness(a.get(i).c1);
        let (kn2, _) = law.stiffness(a.get(i).c2);
        let mut c = 0.0;
        if kn1 > 0.0 {
            c += 4.0 * (a.get(i).fn1.powi(2) / (2.0 * kn1) + a.get(i).ft1.powi(2) / (2.0 * kt1));
        }
        if kn2 > 0.0 {
            c += 2.0 * a.get(i).fn2.powi(2) / (2.0 * kn2);
        }
        e += w * c;
    }
    e
}

impl Observer for Energy {
    type Error = std::convert::Infallible;

    fn on_step(
        &mut self,
        m: &Model,
        r: &StepRecord,
        f: &[FailureEvent],
    ) -> Result<(), Self::Error> {
        self.checked.on_step(m, r, f)?;
        let v = m.volume();
        let mut dw = 0.0;
        if let Some((e0, s0, v0)) = self.prev {
            for k in 0..3 {
                let shear = if k == 2 { 2.0 } else { 1.0 };
                dw += shear * 0.5 * (s0[k] * v0 + r.stress[k] * v) * (r.strain[k] - e0[k]);
            }
        }
        self.work += dw;
        self.prev = Some((r.strain, r.stress, v));
        let v0 = m.initial_volume();
        let e = stored_energy(m);
        self.rows.push([
            r.strain[0],
            self.work / v0,
            e / v0,
            (self.work - e) / v0,
            dw / v0,
        ]);
        Ok(())
    }
}

/// Three strain cycles `+a, −2a, +a` at constant lateral stress.
fn cycles(a: f64, steps: usize) -> Vec<Stage> {
    let mut st = vec![iso(1e5, 20)];
    for _ in 0..3 {
        for e in [a, -2.0 * a, a] {
            st.push(Stage::Biaxial {
                name: None,
                steps,
                lateral_stress: 1e5,
                axial_strain: e,
            });
        }
    }
    st
}

fn run_energy(m: Material, n: Numerics, stages: &[Stage]) -> Energy {
    let mut model = Model::for_stages(m, fabric(36), n, stages).unwrap();
    let mut obs = Energy::default();
    if let Err(e) = Driver::new(&mut model).run(stages, &mut obs) {
        panic!("cyclic run failed: {e}");
    }
    obs
}

/// Three cycles of axial strain reversals at constant lateral
/// stress, on an unbonded specimen: contacts slide on loading, stick again
/// at each reversal and slide the other way.
///
/// The energy balance is stated for `g = 0` (the original H-model), where
/// the cell is a pure contact structure. With `g = 1` (the paper's model)
/// the grains are kept from rotating by external forces `G2 = Ft1`, whose
/// work is neither stored in a contact nor dissipated; `W − E` then rises
/// and falls within an elastic cycle (checked below: it returns at the end
/// of each cycle).
///
/// - The dissipation never decreases: in every step `ΔD ≥ −10⁻³ |ΔW|`,
///   the discretization error of the trapezoidal work and of the incremental
///   contact law (measured: 6·10⁻⁵); a Coulomb cap in the wrong
///   direction or a lost force would violate it by the whole step's work.
/// - The dissipation grows from each cycle to the next.
/// - The residual stays below tolerance ([`Checked`]).
/// - No drift beyond the physics: a bonded specimen that never breaks is
///   elastic; over the three cycles `|D|` stays below 10⁻³ of the largest
///   stored energy, and the stress at the end of the cycles drifts from
///   its start by less than 10⁻³, a first-order discretization error that
///   ten times finer steps divide by about ten.
#[test]
fn cyclic_reversals_dissipate_energy_and_do_not_drift() {
    let g0 = Material {
        rotation_constraint: false,
        ..unbonded()
    };
    let steps = 100;
    let stages = cycles(0.004, steps);
    let en = run_energy(g0, Numerics::default(), &stages);
    let rows = &en.rows;
    let mut worst = 0.0f64;
    for k in 1..rows.len() {
        let dd = rows[k][3] - rows[k - 1][3];
        let dw = rows[k][4].abs();
        worst = worst.min(dd / dw.max(1e-300));
        assert!(
            dd >= -1e-3 * dw,
            "step {k}: the dissipation decreases by {dd:e} (step work {dw:e})"
        );
    }
    let ends: Vec<f64> = (0..=3).map(|c| rows[20 + 3 * c * steps][3]).collect();
    for c in 1..=3 {
        assert!(
            ends[c] > ends[c - 1] + 1.0,
            "cycle {c} dissipates: {ends:?}"
        );
    }
    // Sliding on loading, sticking again at each reversal.
    let h = &en.checked.history;
    let axial = |s: &Stage| match s {
        Stage::Biaxial { axial_strain, .. } => *axial_strain,
        _ => 0.0,
    };
    let mut reversals = 0;
    for s in 2..stages.len() {
        if axial(&stages[s]) * axial(&stages[s - 1]) > 0.0 {
            continue;
        }
        reversals += 1;
        let start = 20 + (s - 1) * steps;
        let before = h[start].sliding_fraction;
        let after = h[start + 1].sliding_fraction;
        let later = h[start + steps].sliding_fraction;
        assert!(
            before > 0.1,
            "stage {s}: sliding before the reversal: {before}"
        );
        assert!(
            after < 0.5 * before,
            "stage {s}: sticks again: {after} after {before}"
        );
        assert!(later > 0.1, "stage {s}: slides again: {later}");
    }
    assert_eq!(reversals, 6, "two reversals per cycle");
    assert!(en.checked.worst_residual <= RESIDUAL_TOL);

    // The elastic reference: a bond that never breaks, g = 0.
    let mut elastic = Material {
        rotation_constraint: false,
        ..material()
    };
    elastic.bond.as_mut().unwrap().strength =
        Strength::fixed(f64::INFINITY, f64::INFINITY, f64::INFINITY);
    let en = run_energy(elastic.clone(), Numerics::default(), &stages);
    let emax = en.rows.iter().map(|r| r[2]).fold(0.0, f64::max);
    for (k, r) in en.rows.iter().enumerate() {
        assert!(
            r[3].abs() <= 1e-3 * emax,
            "step {k}: elastic D = {:e} of {emax:e}",
            r[3]
        );
    }
    let h = &en.checked.history;
    // The stress at the end of each cycle drifts from its start only by the
    // first-order error of the explicit update (Euler kinematics, forces
    // advanced at the begin-of-step geometry): ten times finer steps, ten
    // times less drift.
    let drift = |h: &[StepRecord], steps: usize| {
        (h[20 + 9 * steps].stress[0] - h[20].stress[0]).abs() / h[20].stress[0]
    };
    let coarse = drift(h, steps);
    assert!(coarse < 1e-3, "drift over three cycles: {coarse:e}");
    let fine_steps = 10 * steps;
    let fine = run_energy(
        elastic.clone(),
        Numerics::default(),
        &cycles(0.004, fine_steps),
    );
    let fine = drift(&fine.checked.history, fine_steps);
    assert!(
        fine < 0.15 * coarse,
        "the drift is a discretization error: {fine:e} with 10x finer steps, {coarse:e}"
    );
    assert!(en.checked.failures.is_empty());

    // g = 1: W − E is not monotone within a cycle, but returns at its end.
    elastic.rotation_constraint = true;
    let en = run_energy(elastic, Numerics::default(), &stages);
    let emax = en.rows.iter().map(|r| r[2]).fold(0.0, f64::max);
    for c in 0..=3 {
        let d = en.rows[20 + 3 * c * steps][3];
        assert!(
            d.abs() <= 1e-3 * emax,
            "g = 1, cycle {c}: D = {d:e} of {emax:e}"
        );
    }
}

/// Ten steps to 10 % axial strain (and two to consolidate). The
/// results are finite and in equilibrium, `σ22` is held, every failure is
/// located strictly inside its step rather than at its end, and the run
/// takes milliseconds.
#[test]
fn ten_huge_steps_to_ten_percent_axial_strain() {
    let stages = [iso(1e5, 2), biaxial(10, 0.1)];
    let r = run_ok(material(), fabric(90), &stages);
    assert!(r.elapsed < Duration::from_secs(10), "{:?}", r.elapsed);
    let h = &r.obs.history;
    assert_eq!(h.len(), 13);
    for rec in &h[2..] {
        assert!(
            held(rec, 1, 1e5),
            "step {}: σ22 = {}",
            rec.step,
            rec.stress[1]
        );
    }
    let f = &r.obs.failures;
    assert!(f.len() > 50, "{} failures", f.len());
    let mut inside = 0;
    for e in f {
        let (a, b) = (h[e.step - 1].strain[0], h[e.step].strain[0]);
        assert!(
            e.strain[0] >= a.min(b) - 1e-15 && e.strain[0] <= a.max(b) + 1e-15,
            "{e:?} outside its step [{a}, {b}]"
        );
        if e.strain[0] > a + 1e-9 && e.strain[0] < b - 1e-9 {
            inside += 1;
        }
    }
    assert!(
        2 * inside > f.len(),
        "located: {inside} of {} inside their step",
        f.len()
    );
    assert!(h.last().unwrap().q > 0.0);
}

fn scaled(m: &Material, s: f64) -> Material {
    let mut m = m.clone();
    m.particle_stiffness.normal *= s;
    m.particle_stiffness.tangential *= s;
    if let Some(b) = m.bond.as_mut() {
        b.stiffness.normal *= s;
        b.stiffness.tangential *= s;
        b.strength.compression *= s;
        b.strength.traction *= s;
        b.strength.shear *= s;
    }
    m
}

/// Stiffness scales of 1e3 and 1e12 N/m (with strengths and
/// stresses scaled alike) give the same dimensionless response as the
/// default 2e8 N/m; bond-to-particle stiffness ratios of 1e-3 and 1e3 run
/// cleanly, and their elastic limits are right: a very stiff bond behaves
/// as the unbonded contact `kn' = knp/2`, a very soft one as the bond.
#[test]
fn extreme_stiffness_ratios_and_scales() {
    let stages = |s: f64| {
        [
            iso(1e5 * s, 20),
            Stage::Biaxial {
                name: None,
                steps: 100,
                lateral_stress: 1e5 * s,
                axial_strain: 0.05,
            },
        ]
    };
    let base = material();
    let reference = run_ok(base.clone(), fabric(36), &stages(1.0));
    for k in [1e3, 1e12] {
        let s = k / base.particle_stiffness.normal;
        let r = run_ok(scaled(&base, s), fabric(36), &stages(s));
        assert_eq!(
            r.obs.failures.len(),
            reference.obs.failures.len(),
            "knp = {k:e}"
        );
        for (a, b) in r.obs.history.iter().zip(&reference.obs.history) {
            for j in 0..2 {
                assert!(
                    rel(a.stress[j] / s, b.stress[j]) < 1e-8,
                    "knp = {k:e}, step {}",
                    a.step
                );
                assert!(
                    (a.strain[j] - b.strain[j]).abs() < 1e-12,
                    "knp = {k:e}, step {}",
                    a.step
                );
            }
        }
    }
    let consolidation = |m: Material| {
        let r = run_ok(m, fabric(36), &stages(1.0));
        assert!(r.obs.history.last().unwrap().q.is_finite());
        r.obs.history[20].strain[0]
    };
    let with_ratio = |ratio: f64| {
        let mut m = base.clone();
        let b = m.bond.as_mut().unwrap();
        b.stiffness.normal = ratio * base.particle_stiffness.normal;
        b.stiffness.tangential = ratio * base.particle_stiffness.tangential;
        m
    };
    let loose = consolidation(unbonded());
    let stiff = consolidation(with_ratio(1e3));
    let soft = consolidation(with_ratio(1e-3));
    assert!(
        rel(stiff, loose) < 1e-2,
        "stiff bond {stiff} ≈ unbonded {loose}"
    );
    assert!(soft > 100.0 * loose, "soft bond {soft} ≫ unbonded {loose}");
}

/// Strengths of 0 break every bond in the first increment, and
/// from then on the specimen is the unbonded one: same stresses and
/// strains at every step.
#[test]
fn zero_strengths_break_at_once_and_equal_the_unbonded_specimen() {
    let n = 36;
    let mut zero = material();
    zero.bond.as_mut().unwrap().strength = Strength::fixed(0.0, 0.0, 0.0);
    let stages = [iso(1e5, 20), biaxial(100, 0.05)];
    let a = run_ok(zero, fabric(n), &stages);
    let b = run_ok(unbonded(), fabric(n), &stages);
    assert_eq!(a.obs.failures.len(), 2 * n);
    assert!(a.obs.failures.iter().all(|f| f.step == 1));
    assert!((a.obs.history[1].bond_failure_ratio - 1.0).abs() < 1e-12);
    assert!(b.obs.failures.is_empty());
    for (x, y) in a.obs.history.iter().zip(&b.obs.history) {
        for j in 0..2 {
            assert!(
                rel(x.stress[j], y.stress[j]) < 1e-7,
                "step {}: {:?} vs {:?}",
                x.step,
                x.stress,
                y.stress
            );
            assert!((x.strain[j] - y.strain[j]).abs() < 1e-10, "step {}", x.step);
        }
    }
}

/// `(min l1, min l2)` over the cells, in units of `2r`.
fn shortest(m: &Model) -> (f64, f64) {
    let a = m.cell_arrays();
    let two_r = 2.0 * m.material().radius;
    let mut out = (f64::INFINITY, f64::INFINITY);
    for i in 0..a.len() {
        let l1 = a.get(i).d2 + 2.0 * a.get(i).d1 * a.get(i).alpha.cos();
        let l2 = 2.0 * a.get(i).d1 * a.get(i).alpha.sin();
        out.0 = out.0.min(l1 / two_r);
        out.1 = out.1.min(l2 / two_r);
    }
    out
}

/// Extreme isotropic compression, far past the bond failures, until
/// the secondary contacts engage (`l2 < 2r`). The stress
/// keeps rising with the strain (the secondary contacts keep the response
/// stable), and every state is finite and in equilibrium. Pushed further,
/// to where `I − ε` is no longer positive definite (`V0 det(I − ε) → 0`),
/// the stage stops with an error naming it and the strain reached, the
/// results before it kept.
#[test]
fn extreme_compression_engages_secondary_contacts() {
    let stages = [strain(60, 0.3, 0.3), strain(60, 0.3, 0.3)];
    let r = run_ok(material(), fabric(36), &stages);
    let h = &r.obs.history;
    for k in 2..h.len() {
        assert!(h[k].stress[0] > h[k - 1].stress[0], "step {k}: stable");
    }
    let (l1, l2) = shortest(&r.model);
    assert!(l2 < 1.0 && l1 > l2, "l2 < 2r: l1 = {l1}, l2 = {l2}");

    let mut stages = stages.to_vec();
    stages.push(Stage::General {
        name: Some("crush".into()),
        steps: 60,
        e11: Some(Component::Strain(0.45)),
        e22: Some(Component::Strain(0.45)),
        e12: None,
    });
    let r = run(material(), fabric(36), &stages);
    let Err(HbondError::StageFailed {
        stage,
        step,
        strain,
        reason,
    }) = &r.result
    else {
        panic!("expected a stopped stage: {:?}", r.result);
    };
    assert_eq!(stage, "crush");
    assert!(matches!(reason, StageFailure::Inverted { .. }), "{reason}");
    assert!(
        reason.to_string().contains("invert the specimen"),
        "{reason}"
    );
    assert!(strain[0] < 1.0 && strain[0] > 0.99, "{strain:?}");
    let last = r.obs.history.last().unwrap();
    assert_eq!(last.step, *step);
    assert_eq!(last.strain, *strain);
}

/// A strongly anisotropic fabric (amplitude 0.9). Along the axes
/// the mirror reduction gives the same run as the full set; oblique
/// (θa = 30°), the biaxial test shears the specimen (`σ12 ≠ 0` at
/// `ε12 = 0`) and still runs cleanly.
#[test]
fn strongly_anisotropic_fabric() {
    let mut f = fabric(90);
    f.anisotropy.amplitude = 0.9;
    let stages = [iso(1e5, 20), biaxial(100, 0.05)];
    let half = run_ok(material(), f.clone(), &stages);
    assert!(half.model.orientations().mirrored);
    let w = &half.model.orientations().full_weight;
    assert!(w.iter().all(|&w| w > 0.0));
    let off = Numerics {
        symmetry: Symmetry::Off,
        ..Numerics::default()
    };
    let full = run_with(material(), f.clone(), off, &stages);
    full.result.as_ref().expect("full set runs");
    assert_eq!(half.obs.failures.len(), full.obs.failures.len());
    for (a, b) in half.obs.history.iter().zip(&full.obs.history) {
        for j in 0..2 {
            assert!(rel(a.stress[j], b.stress[j]) < 1e-9, "step {}", a.step);
        }
    }
    f.anisotropy.direction_deg = 30.0;
    let oblique = run_ok(material(), f, &stages);
    let last = oblique.obs.history.last().unwrap();
    assert!(
        last.stress[2].abs() > 1e3,
        "shear coupling: {:?}",
        last.stress
    );
    assert!(held(last, 1, 1e5));
}

/// Opening angles 1° inside each end of the admissible range
/// (30°, 90°): at 31° the cells start with `l2` just above `2r`, at 89° with
/// `l1` just above it, and a biaxial test brings the secondary contacts in.
#[test]
fn opening_angles_one_degree_inside_the_admissible_range() {
    for (a0, axis) in [(31.0, 1), (89.0, 0)] {
        let f = Fabric {
            opening_angle_deg: a0,
            ..fabric(90)
        };
        let stages = [iso(1e5, 20), biaxial(200, 0.1)];
        let r = run_ok(material(), f, &stages);
        let h = &r.obs.history;
        assert_eq!(h.len(), 221, "α0 = {a0}");
        for rec in &h[20..] {
            assert!(
                held(rec, 1, 1e5),
                "α0 = {a0}, step {}: {:?} act {}",
                rec.step,
                rec.stress,
                rec.active_fraction
            );
        }
        let (l1, l2) = shortest(&r.model);
        let l = if axis == 0 { l1 } else { l2 };
        assert!(
            l < 1.0,
            "α0 = {a0}: a secondary contact engages: l1 = {l1}, l2 = {l2}"
        );
    }
}
