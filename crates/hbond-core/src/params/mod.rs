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
