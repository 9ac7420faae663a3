//! Property tests: random valid materials, fabrics and numerics under
//! random strain paths and random mixed-control stages. Whatever is drawn,
//! the model never panics and never produces a non-finite value; every
//! cell stays a hexagon (`d > 0`, `0 < α < π`) and keeps its Broken contact
//! inside the Coulomb cone (`|Ft1| ≤ μ Fn1 (1 + 1e-12)`); every cell that
//! does not slide is in equilibrium (`|R| / max|F|` below tolerance after
//! each step, [`Tolerance::random_inputs`]); a driven run completes or
//! stops with a clean `StageFailed` whose strain is that of the last step
//! reported.
//!
//! The case count is `PROPTEST_CASES`. Without it (CI) each property runs
//! 32 cases from a fixed seed, so that it is deterministic; with it the
//! seed is random unless `PROPTEST_RNG_SEED` sets one. A long local run:
//!
//! ```text
//! PROPTEST_CASES=2000 cargo test --release -p hbond-core --test tests proptest_paths
//! ```
//!
//! Failures are not persisted: proptest prints the minimal input, and
//! `PROPTEST_RNG_SEED` reproduces a run.
//!
//! Known limitation, found by the long runs (about one case in 30 000 of
//! the strain-path property): a cell near a mechanism can take a rotation
//! of a radian or more in one increment (one was folded to α = 171° with
//! contact 1 crushed to `d1 = 0.007`), far outside what the linearised
//! increment (docs/theory.md §5.2) can follow; its residual is then not
//! bounded.

use crate::util::{check_state, Tolerance};
use hbond_core::driver::{Driver, Observer};
use hbond_core::error::Reason;
use hbond_core::params::*;
use hbond_core::record::{FailureEvent, StepRecord};
use hbond_core::{HbondError, Model};
use proptest::prelude::*;
use proptest::test_runner::RngSeed;
use std::time::{Duration, Instant};

fn cases() -> u32 {
    std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(32)
}

/// A fixed seed for the CI-sized run; a random one (or `PROPTEST_RNG_SEED`)
/// when `PROPTEST_CASES` asks for a long run.
fn seed() -> RngSeed {
    match std::env::var("PROPTEST_RNG_SEED") {
        Ok(s) => s.parse().unwrap_or(RngSeed::Random),
        Err(_) if std::env::var("PROPTEST_CASES").is_ok() => RngSeed::Random,
        Err(_) => RngSeed::Fixed(0x4b0_2d07),
    }
}

/// A strength: 0, infinite, or a value spanning several decades of the
/// contact-force scale `scale`.
fn strength(scale: f64) -> impl Strategy<Value = f64> {
    prop_oneof![
        1 => Just(0.0),
        2 => Just(f64::INFINITY),
        6 => (-4.0f64..1.0).prop_map(move |e| scale * 10f64.powf(e)),
    ]
}

fn material() -> impl Strategy<Value = Material> {
    (
        -3.0f64..3.0,  // log10 radius [m]
        3.0f64..12.0,  // log10 knp [N/m]
        -1.0f64..0.0,  // log10 ktp/knp
        10.0f64..60.0, // friction angle [deg]
        any::<bool>(),
        prop::option::weighted(0.8, (-2.0f64..2.0, -1.0f64..0.0)),
    )
        .prop_flat_map(|(lr, lk, lt, phi, g, bond)| {
            let knp = 10f64.powf(lk);
            let radius = 10f64.powf(lr);
            // Contact forces of interest: a strain of ~1e-3 on the particle spring.
            let scale = 1e-3 * knp * radius;
            (
                Just((radius, knp, lt, phi, g, bond)),
                strength(scale),
                strength(scale),
                strength(scale),
            )
        })
        .prop_map(|((radius, knp, lt, phi, g, bond), rnc, rnt, rs)| Material {
            radius,
            particle_stiffness: Stiffness {
                normal: knp,
                tangential: knp * 10f64.powf(lt),
            },
            friction_angle_deg: phi,
            rotation_constraint: g,
            bond: bond.map(|(lratio, lt)| {
                let knb = knp * 10f64.powf(lratio);
                Bond {
                    stiffness: Stiffness {
                        normal: knb,
                        tangential: knb * 10f64.powf(lt),
                    },
                    strength: Strength::fixed(rnc, rnt, rs),
                    ..Bond::default()
                }
            }),
        })
}

fn fabric() -> impl Strategy<Value = Fabric> {
    (
        35.0f64..85.0,
        2usize..90,
        prop_oneof![2 => Just(0.0), 3 => 0.0f64..0.95],
        0.0f64..180.0,
        prop_oneof![
            Just(CellVolume::Hexagon),
            Just(CellVolume::BoxIn),
            Just(CellVolume::BoxOut),
            Just(CellVolume::Polygon)
        ],
    )
        .prop_map(|(alpha, n, amp, dir, vol)| Fabric {
            opening_angle_deg: alpha,
            directions: n,
            anisotropy: Anisotropy {
                amplitude: amp,
                direction_deg: dir,
            },
            cell_volume: vol,
            cells_per_direction: 1,
        })
}

fn numerics() -> impl Strategy<Value = Numerics> {
    (
        prop_oneof![3 => Just(Scheme::Event), 1 => Just(Scheme::Plain)],
        any::<bool>(),
        prop_oneof![Just(Kinematics::Euler), Just(Kinematics::Exponential)],
        prop_oneof![
            4 => Just(Numerics::default().equilibrium_corrections),
            1 => Just(0usize)
        ],
        1usize..20,
    )
        .prop_map(
            |(scheme, recontact, kinematics, corrections, events)| Numerics {
                scheme,
                recontact,
                kinematics,
                equilibrium_corrections: corrections,
                max_events_per_step: events,
                threads: 1,
                ..Numerics::default()
            },
        )
}

/// A strain path: up to 60 increments of ±2 % per component, some scaled
/// by 1e-3 or 2.5 and clamped to ±5 %, turned back so that the total
/// strain stays within ±0.2. (Beyond, a contact much softer than the others
/// can be crushed to a small fraction of its length, `d2 → 0`, where the
/// linear springs of the model lose their meaning and the cell distorts
/// past what a linearised increment can follow.)
fn path() -> impl Strategy<Value = Vec<[f64; 3]>> {
    prop::collection::vec(
        (
            -0.02f64..0.02,
            -0.02f64..0.02,
            -0.01f64..0.01,
            prop_oneof![3 => Just(1.0), 1 => Just(1e-3), 1 => Just(2.5)],
        )
            .prop_map(|(a, b, c, s)| [a * s, b * s, c * s]),
        1..60,
    )
    .prop_map(|mut p| {
        let mut total = [0.0f64; 3];
        for de in &mut p {
            for k in 0..3 {
                de[k] = de[k].clamp(-0.05, 0.05);
                if (total[k] + de[k]).abs() > 0.2 {
                    de[k] = -de[k];
                }
                total[k] += de[k];
            }
        }
        p
    })
}

/// The invariants of the state after step `step` ([`check_state`] with
/// [`Tolerance::random_inputs`]), `stress` the stress the step returned.
fn check(model: &Model, n: &Numerics, step: usize, stress: &[f64; 3]) -> Result<(), TestCaseError> {
    prop_assert!(
        stress.iter().all(|s| s.is_finite()),
        "step {}: stress {:?}",
        step,
        stress
    );
    check_state(
        model,
        &model.record(0, step, 0),
        &Tolerance::random_inputs(n),
    )
    .map_err(TestCaseError::fail)
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: cases(),
        max_shrink_iters: 2000,
        rng_seed: seed(),
        failure_persistence: None,
        ..ProptestConfig::default()
    })]

    /// Random valid parameters, random strain path: finite, in equilibrium,
    /// Coulomb respected, never a panic. A refused increment is a clean
    /// `StageFailed` and leaves the committed state as it was.
    #[test]
    fn random_strain_paths_stay_finite_and_in_equilibrium(
        m in material(),
        f in fabric(),
        n in numerics(),
        p in path(),
    ) {
        let mut model = Model::new(m, f, n.clone()).expect("valid parameters");
        check(&model, &n, 0, &model.stress())?;
        for (k, de) in p.iter().enumerate() {
            let before = model.strain();
            match model.strain_increment(*de) {
                Ok(s) => check(&model, &n, k + 1, &s)?,
                Err(HbondError::StageFailed { reason, .. }) => {
                    prop_assert_eq!(model.strain(), before, "refused: {}", reason);
                    check(&model, &n, k + 1, &model.stress())?;
                }
                Err(e) => prop_assert!(false, "step {}: unexpected error {}", k + 1, e),
            }
        }
    }
}

/// A consolidation then a biaxial stage, with stresses on the scale of the
/// softest contact (`k · 10^u`, u in [−5, −2], `k` the smaller of the
/// particle and bond normal stiffnesses) and a lateral stress that may be
/// tensile. (A pressure of several times the bond stiffness would crush a
/// soft-bonded cell until its grains pass through each other, `d2 < 0`,
/// where the linear springs of the model have no meaning.)
fn mixed_stages(k: f64) -> impl Strategy<Value = Vec<Stage>> {
    (
        -5.0f64..-2.0,
        -0.5f64..2.0,
        -0.05f64..0.1,
        1usize..20,
        1usize..60,
    )
        .prop_map(move |(u, lateral, strain, n1, n2)| {
            let p = k * 10f64.powf(u);
            vec![
                Stage::Isotropic {
                    name: Some("consolidation".into()),
                    steps: n1,
                    pressure: p,
                },
                Stage::Biaxial {
                    name: Some("shear".into()),
                    steps: n2,
                    lateral_stress: lateral * p,
                    axial_strain: strain,
                },
            ]
        })
}

/// Checks every committed step of a driven run.
struct Steps {
    numerics: Numerics,
    last: Option<StepRecord>,
    error: Option<String>,
}

impl Observer for Steps {
    type Error = std::convert::Infallible;

    fn on_step(
        &mut self,
        m: &Model,
        r: &StepRecord,
        _: &[FailureEvent],
    ) -> Result<(), Self::Error> {
        if self.error.is_none() {
            if let Err(e) = check(m, &self.numerics, r.step, &r.stress) {
                self.error = Some(e.to_string());
            }
        }
        self.last = Some(r.clone());
        Ok(())
    }
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: cases(),
        max_shrink_iters: 500,
        rng_seed: seed(),
        failure_persistence: None,
        ..ProptestConfig::default()
    })]

    /// Random parameters under mixed control (σ22 held, possibly in
    /// tension): the run completes or stops with a clean `StageFailed`
    /// naming a stage and the strain of the last step reported; every
    /// step reported is finite and in equilibrium, and the run is quick.
    #[test]
    fn random_mixed_stages_end_cleanly(
        (m, stages) in material().prop_flat_map(|m| {
            let k = m
                .bond
                .map_or(f64::INFINITY, |b| b.stiffness.normal)
                .min(m.particle_stiffness.normal);
            (Just(m), mixed_stages(k))
        }),
        f in fabric(),
        n in numerics(),
    ) {
        let mut model = Model::for_stages(m, f, n.clone(), &stages).expect("valid parameters");
        let mut obs = Steps { numerics: n, last: None, error: None };
        let t = Instant::now();
        let r = Driver::new(&mut model).run(&stages, &mut obs).map_err(HbondError::from);
        prop_assert!(t.elapsed() < Duration::from_secs(20), "slow: {:?}", t.elapsed());
        if let Some(e) = obs.error {
            prop_assert!(false, "{}", e);
        }
        match r {
            Ok(_) => {}
            Err(HbondError::StageFailed { stage, step, strain, reason }) => {
                prop_assert!(stage == "consolidation" || stage == "shear");
                prop_assert!(!reason.to_string().is_empty());
                let last = obs.last.expect("the initial state is reported");
                prop_assert_eq!(last.step, step);
                prop_assert_eq!(last.strain, strain);
            }
            Err(HbondError::InvalidParameter { reason, .. }) => {
                // An isotropic tension of a tensionless material is refused up front.
                prop_assert!(matches!(reason, Reason::Unreachable(_)), "{}", reason);
                prop_assert!(reason.to_string().contains("cannot be reached"), "{}", reason);
            }
            Err(e) => prop_assert!(false, "unexpected error {}", e),
        }
    }
}
