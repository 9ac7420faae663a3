//! The constraint rows reproduce the stages of the driver that came
//! before them (per-component strain or stress control) bit for bit.
//!
//! The digests in `tests/loading_digests.txt` were recorded with that
//! driver (the per-component `Stage::controls` and `Driver::solve` of
//! commit 32e830a) on the current cell code: a scratch copy of the crate
//! with that `driver.rs` and `params.rs` (and without `Model::probe`) runs
//! this module alone with
//! `HBOND_UPDATE_LOADING_DIGESTS=1`, under a `CARGO_TARGET_DIR` of its own
//! (two copies of a crate in one target directory link the wrong one). A
//! deliberate change of the cell results re-records them that way; a
//! change of the driver must leave them as they are.

use crate::util::{fabric, iso, paper_material, unbonded};
use hbond_core::driver::{self, Recorder, RunStats};
use hbond_core::params::*;
use hbond_core::record::{FailureEvent, StepRecord};
use hbond_core::{HbondError, Model};
use std::path::Path;

/// Run `stages` to their end or to the first error.
fn run_any(
    m: Material,
    f: Fabric,
    n: Numerics,
    stages: &[Stage],
) -> (Model, Recorder, RunStats, Option<HbondError>) {
    let mut model = Model::for_stages(m, f, n, stages).expect("valid");
    let mut rec = Recorder::default();
    let mut d = driver::Driver::new(&mut model);
    let out = d.run(stages, &mut rec);
    let stats = d.stats().clone();
    (model, rec, stats, out.err().map(HbondError::from))
}

fn serial() -> Numerics {
    Numerics {
        threads: 1,
        ..Numerics::default()
    }
}

fn general(
    steps: usize,
    e11: Option<Component>,
    e22: Option<Component>,
    e12: Option<Component>,
) -> Stage {
    Stage::General {
        name: None,
        steps,
        e11,
        e22,
        e12,
    }
}

fn proportional(steps: usize, lambda: f64, axial_strain: f64) -> Stage {
    Stage::Proportional {
        name: None,
        steps,
        lambda,
        axial_strain,
    }
}

fn biaxial(steps: usize, lateral_stress: f64, axial_strain: f64) -> Stage {
    Stage::Biaxial {
        name: None,
        steps,
        lateral_stress,
        axial_strain,
    }
}

/// The reference scenes of [`constraint_rows_reproduce_the_stages_bit_for_bit`]:
/// every control of the stages of the driver before the constraint rows
/// (strain, stress, both normal stresses, shear, the proportional λ,
/// isochoric), with failures, jumps and relaxations, step cuts and a
/// stage that cannot be held.
fn reference_scenes() -> Vec<(&'static str, Material, Fabric, Stage, Vec<Stage>)> {
    use Component::{Strain, Stress};
    let aniso = Fabric {
        anisotropy: Anisotropy {
            amplitude: 0.3,
            direction_deg: 30.0,
        },
        ..fabric(90)
    };
    let iso20 = iso(1e5, 20);
    vec![
        (
            "biaxial-bonded",
            paper_material(),
            fabric(90),
            iso20.clone(),
            vec![biaxial(150, 1e5, 0.03)],
        ),
        (
            "biaxial-unbonded",
            unbonded(),
            fabric(90),
            iso20.clone(),
            vec![biaxial(100, 1e5, 0.03)],
        ),
        (
            "biaxial-ramped-lateral",
            paper_material(),
            fabric(72),
            iso20.clone(),
            vec![biaxial(80, 2e5, 0.01), biaxial(10, 5e5, -0.004)],
        ),
        (
            "proportional",
            paper_material(),
            fabric(90),
            iso20.clone(),
            vec![
                proportional(60, -0.8, 0.01),
                proportional(60, -1.0, 0.01),
                proportional(60, -1.2, 0.02),
            ],
        ),
        (
            "general-shear",
            paper_material(),
            aniso,
            iso20.clone(),
            vec![general(
                80,
                Some(Strain(0.02)),
                Some(Stress(1e5)),
                Some(Stress(0.0)),
            )],
        ),
        (
            "general-two-stresses",
            paper_material(),
            fabric(90),
            iso20.clone(),
            vec![general(60, Some(Stress(4e5)), Some(Stress(1.5e5)), None)],
        ),
        (
            "general-strain-shear",
            unbonded(),
            fabric(60),
            iso20.clone(),
            vec![general(40, Some(Strain(0.005)), None, Some(Strain(0.004)))],
        ),
        (
            "tension-cannot-be-held",
            paper_material(),
            fabric(90),
            iso20,
            vec![general(40, Some(Stress(-2e6)), Some(Stress(1e5)), None)],
        ),
        (
            "sigma11-cannot-be-held",
            paper_material(),
            fabric(90),
            iso(1e5, 10),
            vec![general(40, Some(Stress(-3e6)), Some(Strain(0.0)), None)],
        ),
    ]
}

/// A 64-bit FNV-1a digest of everything a run reported before the
/// constraint rows: every field of every step record but the two added
/// with them (`cycle`, `second_order_work`), every failure, the run's
/// statistics and where it stopped (the message is not digested: a stage
/// that stops on several stress rows now says that they cannot be held).
fn digest(
    rec: &[StepRecord],
    failures: &[FailureEvent],
    stats: &RunStats,
    err: Option<&HbondError>,
) -> String {
    let mut h: u64 = 0xcbf29ce484222325;
    let mut eat = |bytes: &[u8]| {
        for b in bytes {
            h ^= *b as u64;
            h = h.wrapping_mul(0x100000001b3);
        }
    };
    for r in rec {
        eat(&(r.stage as u64).to_le_bytes());
        eat(&(r.step as u64).to_le_bytes());
        eat(&(r.iterations as u64).to_le_bytes());
        for x in r.strain.iter().chain(&r.stress).chain(&r.failed).chain(&[
            r.p,
            r.q,
            r.eps_v,
            r.bond_failure_ratio,
            r.active_fraction,
            r.sliding_fraction,
        ]) {
            eat(&x.to_bits().to_le_bytes());
        }
    }
    for f in failures {
        eat(&(f.step as u64).to_le_bytes());
        eat(&(f.orientation_index as u64).to_le_bytes());
        eat(&[f.contact, f.mode.index() as u8]);
        for x in &f.strain {
            eat(&x.to_bits().to_le_bytes());
        }
    }
    for n in [
        stats.steps,
        stats.newton_iterations,
        stats.controlled_steps,
        stats.max_iterations,
        stats.cuts,
        stats.relaxations,
    ] {
        eat(&(n as u64).to_le_bytes());
    }
    if let Some(HbondError::StageFailed {
        stage,
        step,
        strain,
        ..
    }) = err
    {
        eat(stage.as_bytes());
        eat(&(*step as u64).to_le_bytes());
        for x in strain {
            eat(&x.to_bits().to_le_bytes());
        }
    }
    format!("{h:016x}")
}

/// The constraint rows reproduce the stages of the driver that came before
/// them bit for bit: the digests of the reference scenes were recorded
/// with that driver in `tests/loading_digests.txt`.
#[test]
fn constraint_rows_reproduce_the_stages_bit_for_bit() {
    let mut got = String::new();
    for (name, m, f, first, rest) in reference_scenes() {
        let stages: Vec<Stage> = std::iter::once(first).chain(rest).collect();
        let (_, rec, stats, err) = run_any(m, f, serial(), &stages);
        let d = digest(&rec.history, &rec.failures, &stats, err.as_ref());
        got.push_str(&format!(
            "{name} {d} steps={} failures={} cuts={} relaxations={} newton={}{}\n",
            stats.steps,
            rec.failures.len(),
            stats.cuts,
            stats.relaxations,
            stats.newton_iterations,
            if err.is_some() { " stopped" } else { "" }
        ));
    }
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/loading_digests.txt");
    if std::env::var_os("HBOND_UPDATE_LOADING_DIGESTS").is_some() {
        std::fs::write(&path, &got).unwrap();
        return;
    }
    let want = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert_eq!(
        got, want,
        "the stages no longer reproduce the reference bit for bit"
    );
}
