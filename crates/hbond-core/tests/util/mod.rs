//! Shared by the test modules of hbond-core: scene builders and the
//! invariant checker ([`invariants`]).

use hbond_core::params::*;

pub mod invariants;

pub use invariants::*;

/// The material these tests were written for, every value written out so
/// that they do not follow the defaults: `r = 1 m`, `knp = knb = 2e8 N/m`,
/// `ktp = ktb = 1e8 N/m`, `φ = 30°`, `g = 1`, the paper's strengths.
pub fn material() -> Material {
    let stiffness = Stiffness {
        normal: 2.0e8,
        tangential: 1.0e8,
    };
    Material {
        radius: 1.0,
        particle_stiffness: stiffness,
        friction_angle_deg: 30.0,
        rotation_constraint: true,
        bond: Some(Bond {
            stiffness,
            strength: Strength::fixed(5.0e5, 5.0e5, 6.0e5),
            ..Bond::default()
        }),
    }
}

/// The paper material as it was calibrated before the parameter search
/// (`ktp = ktb = 1.6e8 N/m`), with which the loading-path tests and their
/// recorded digests were written: every value written out, so that they do
/// not follow the defaults.
pub fn paper_material() -> Material {
    let stiffness = Stiffness {
        normal: 2.0e8,
        tangential: 1.6e8,
    };
    Material {
        particle_stiffness: stiffness,
        bond: Some(Bond {
            stiffness,
            ..Bond::default()
        }),
        ..material()
    }
}

/// The fabric these tests were written for, with `n` orientations:
/// `α0 = 40°`, isotropic, the `hexagon` volume.
pub fn fabric(n: usize) -> Fabric {
    Fabric {
        directions: n,
        opening_angle_deg: 40.0,
        anisotropy: Anisotropy {
            amplitude: 0.0,
            direction_deg: 0.0,
        },
        cell_volume: CellVolume::Hexagon,
        cells_per_direction: 1,
    }
}

/// An isotropic stage to `pressure` in `steps` steps.
pub fn iso(pressure: f64, steps: usize) -> Stage {
    Stage::Isotropic {
        name: None,
        steps,
        pressure,
    }
}

/// A biaxial stage at a lateral stress of 100 kPa.
pub fn biaxial(steps: usize, axial_strain: f64) -> Stage {
    Stage::Biaxial {
        name: None,
        steps,
        lateral_stress: 1e5,
        axial_strain,
    }
}

/// The biaxial test: 20 steps of isotropic consolidation to 100 kPa, then
/// [`biaxial`].
pub fn biaxial_test(steps: usize, axial_strain: f64) -> Vec<Stage> {
    vec![iso(1.0e5, 20), biaxial(steps, axial_strain)]
}

/// A strain-controlled stage to `(ε11, ε22)`, `ε12` free.
pub fn strain(steps: usize, e11: f64, e22: f64) -> Stage {
    Stage::General {
        name: None,
        steps,
        e11: Some(Component::Strain(e11)),
        e22: Some(Component::Strain(e22)),
        e12: None,
    }
}

/// [`material`] without bonds.
pub fn unbonded() -> Material {
    Material {
        bond: None,
        ..material()
    }
}

/// The largest difference of ε11 at failure between two runs of one path
/// at different step counts, bond by bond: both must break the same bonds
/// (orientation, replica, contact) in the same modes.
pub fn largest_failure_strain_difference(
    coarse: &[hbond_core::record::FailureEvent],
    fine: &[hbond_core::record::FailureEvent],
) -> f64 {
    assert_eq!(coarse.len(), fine.len(), "the same number of failures");
    let key = |f: &hbond_core::record::FailureEvent| (f.orientation_index, f.replica, f.contact);
    let mut worst = 0.0f64;
    for c in coarse {
        let f = fine
            .iter()
            .find(|f| key(f) == key(c))
            .expect("same bond fails");
        assert_eq!(c.mode, f.mode);
        worst = worst.max((c.strain[0] - f.strain[0]).abs());
    }
    worst
}
