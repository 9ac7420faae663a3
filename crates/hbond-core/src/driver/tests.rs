//! Unit tests of the driver: the elimination of the kinematic rows and the
//! control of a step.

use super::*;
use crate::params::{Fabric, Material, Numerics};

fn consolidated() -> Model {
    let stages = [Stage::Isotropic {
        name: None,
        steps: 10,
        pressure: 1e5,
    }];
    let fabric = Fabric {
        directions: 36,
        ..Fabric::default()
    };
    let mut m = Model::for_stages(Material::default(), fabric, Numerics::default(), &stages)
        .expect("valid");
    run(&mut m, &stages, &mut Recorder::default()).expect("runs");
    m
}

/// Unit rows leave the increment as given; the isochoric row fixes
/// `δε22 = −δε11` exactly.
#[test]
fn kinematic_rows_are_eliminated() {
    let (s0, e0) = ([1e5; 3], [1e-3; 3]);
    let rows = [
        Constraint::strain(0, 3e-4),
        Constraint::stress(1, 1e5, 2e5),
        Constraint::strain(2, 0.0),
    ];
    let sys = System::new(&rows, &s0, &e0).unwrap();
    assert_eq!((sys.free.clone(), sys.base), (vec![1], [3e-4, 0.0, 0.0]));
    assert_eq!(sys.compose(&[7e-5]), [3e-4, 7e-5, 0.0]);
    assert_eq!(sys.targets, vec![2e5]);
    let iso = Constraint {
        stress: [0.0; 3],
        strain: [1.0, 1.0, 0.0],
        rhs: Rhs::Increment(0.0),
    };
    let rows = [
        Constraint::stress(0, 1e5, 2e5),
        iso,
        Constraint::strain(2, 0.0),
    ];
    let sys = System::new(&rows, &s0, &e0).unwrap();
    let d = sys.compose(&[1.25e-4]);
    assert_eq!(d[0], -d[1]);
    let rows = [Constraint::strain(0, 1e-3), iso, Constraint::strain(2, 0.0)];
    let sys = System::new(&rows, &s0, &e0).unwrap();
    assert_eq!(sys.base, [1e-3, -1e-3, 0.0]);
    // Two rows on the same strain leave the increment undetermined.
    let rows = [Constraint::strain(0, 1e-3), Constraint::strain(0, 0.0), iso];
    assert!(System::new(&rows, &s0, &e0).is_err());
}

/// A row mixing stress and strain, `σ11 + K ε11 = c` (a spring on axis
/// 1), is held by the same Newton; so is a constant `σ11 − σ22`.
#[test]
fn mixed_rows_are_held() {
    let mut m = consolidated();
    let (s0, e0) = (m.stress(), m.strain());
    let k = 1e8;
    let c = s0[0] + k * e0[0] + 5e4;
    let spring = Constraint {
        stress: [1.0, 0.0, 0.0],
        strain: [k, 0.0, 0.0],
        rhs: Rhs::Target { begin: c, end: c },
    };
    let q0 = s0[0] - s0[1];
    let deviator = Constraint {
        stress: [1.0, -1.0, 0.0],
        strain: [0.0; 3],
        rhs: Rhs::Increment(0.0),
    };
    let rows = [spring, deviator, Constraint::strain(2, 0.0)];
    Driver::new(&mut m)
        .increment(&rows, 0)
        .ok()
        .expect("solved");
    let (s, e) = (m.stress(), m.strain());
    let tol = 1e-8 * s.iter().fold(c.abs(), |a, v| a.max(v.abs()));
    assert!((s[0] + k * e[0] - c).abs() <= tol);
    assert!((s[0] - s[1] - q0).abs() <= tol);
    assert!(s[0] > s0[0] + 1e3, "loaded: {s:?}");
    assert_eq!(spring.label(), "sigma11 + 100000000 eps11");
    assert_eq!(deviator.label(), "sigma11 - sigma22");
}

/// Records every step, and saves the model and the resume point after
/// step `at`.
struct Saving {
    rec: Recorder,
    at: usize,
    saved: Option<(Vec<u8>, ResumePoint)>,
}

impl Observer for Saving {
    type Error = std::convert::Infallible;

    fn on_step(
        &mut self,
        m: &Model,
        r: &StepRecord,
        f: &[FailureEvent],
    ) -> std::result::Result<(), Self::Error> {
        self.rec.on_step(m, r, f)
    }
    fn checkpoint(
        &mut self,
        m: &Model,
        at: &ResumePoint,
        _stopping: bool,
    ) -> std::result::Result<(), Self::Error> {
        if at.step == self.at {
            self.saved = Some((m.to_bytes(), at.clone()));
        }
        Ok(())
    }
}

/// A run saved after a step, restored and resumed, reports the steps
/// that follow bit for bit as the run never stopped: across a stage
/// boundary, in a stress-controlled stage with failures.
#[test]
fn resume_from_a_saved_state_is_bitwise_the_same_run() {
    let stages = [
        Stage::Isotropic {
            name: None,
            steps: 20,
            pressure: 1e5,
        },
        Stage::Biaxial {
            name: None,
            steps: 400,
            lateral_stress: 1e5,
            axial_strain: 0.02,
        },
    ];
    let fabric = Fabric {
        directions: 60,
        ..Fabric::default()
    };
    let model = || {
        Model::for_stages(
            Material::default(),
            fabric.clone(),
            Numerics::default(),
            &stages,
        )
        .expect("valid")
    };
    for at in [20, 150] {
        let mut whole = Saving {
            rec: Recorder::default(),
            at,
            saved: None,
        };
        let mut m = model();
        let stats = run(&mut m, &stages, &mut whole).expect("runs");
        assert!(!whole.rec.failures.is_empty(), "a path with failures");
        let (bytes, point) = whole.saved.expect("saved");
        let mut restored = Model::from_bytes(&bytes).expect("a fresh snapshot");
        let mut rest = Recorder::default();
        let resumed = Driver::new(&mut restored)
            .resume(&stages, &point, &mut rest)
            .expect("resumes");
        assert_eq!(resumed, stats);
        assert_eq!(rest.history[..], whole.rec.history[at + 1..]);
        assert_eq!(restored.failures(), m.failures());
        assert_eq!(restored.to_bytes(), m.to_bytes());
    }
}
