//! Parameters of the model: material, fabric, numerics and loading stages.
//!
//! These are plain data with serde derives, so a front end (the CLI's YAML
//! scenes, the Python dicts) can fill them; every missing optional field
//! takes its default (the table of docs/theory.md §10). [`Material::validate`],
//! [`Fabric::validate`], [`Numerics::validate`] and [`Stage::validate`] check
//! the ranges and name the offending field by its scene path.
//!
//! Units are SI (m, N, Pa); compression is positive.
//!
//! Each concern has its own module: [`material`] (grains, bond, strengths
//! and their scatter), [`fabric`] (the statistical set of cells),
//! [`numerics`] (schemes, tolerances, caps) and [`stage`] (loading stages
//! and their checks). Every item is re-exported here, so
//! `hbond_core::params::Stage` and the like are the public paths.

use crate::error::{HbondError, Reason, Result};

pub mod fabric;
pub mod material;
pub mod numerics;
pub mod stage;

pub use fabric::*;
pub use material::*;
pub use numerics::*;
pub use stage::*;

/// Refuse NaN and infinities.
pub(crate) fn finite(field: &str, v: f64) -> Result<()> {
    if !v.is_finite() {
        return Err(HbondError::invalid(field, v, Reason::NotFinite));
    }
    Ok(())
}

fn positive(field: &str, v: f64) -> Result<()> {
    finite(field, v)?;
    if v <= 0.0 {
        return Err(HbondError::invalid(field, v, Reason::NotPositive));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::error::FieldPath;

    /// The kind of each refusal, for a caller to match on.
    fn refusal(r: Result<()>) -> (FieldPath, Reason) {
        match r {
            Err(HbondError::InvalidParameter { field, reason, .. }) => (field, reason),
            other => panic!("not a refused parameter: {other:?}"),
        }
    }

    #[test]
    fn refusals_name_the_field_and_say_their_kind() {
        let m = Material {
            radius: f64::NAN,
            ..Material::default()
        };
        assert_eq!(
            refusal(m.validate()),
            ("material.radius".into(), Reason::NotFinite)
        );
        let m = Material {
            radius: -1.0,
            ..Material::default()
        };
        assert_eq!(
            refusal(m.validate()),
            ("material.radius".into(), Reason::NotPositive)
        );
        let f = Fabric {
            directions: 1 << 23,
            ..Fabric::default()
        };
        let (field, reason) = refusal(f.validate());
        assert_eq!(field, "fabric.directions");
        assert!(matches!(reason, Reason::TooMany(_)), "{reason:?}");
        let stages = [Stage::Isotropic {
            name: None,
            steps: 0,
            pressure: 1e5,
        }];
        let (field, reason) = refusal(validate_stages(&stages));
        assert_eq!(field, FieldPath::key("stages").at(0).then("steps"));
        assert!(matches!(reason, Reason::OutOfRange(_)), "{reason:?}");
        let tension = [Stage::Isotropic {
            name: None,
            steps: 10,
            pressure: -1e5,
        }];
        let unbonded = Material {
            bond: None,
            ..Material::default()
        };
        let (field, reason) = refusal(validate_reachable(&unbonded, &tension));
        assert_eq!(field, "stages[0].pressure");
        assert!(matches!(reason, Reason::Unreachable(_)), "{reason:?}");
    }
}
