//! Numerical settings: the integration scheme, the kinematics, the mirror
//! symmetry, tolerances and caps (docs/theory.md §5.6, §7.2, §9.1–9.6 and
//! §10), with [`Numerics::validate`].

use super::finite;
use crate::error::{HbondError, Reason, Result};
use serde::{Deserialize, Serialize};

/// How a cell integrates one strain increment (docs/theory.md §9.1–9.2).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(rename_all = "snake_case")]
#[non_exhaustive]
pub enum Scheme {
    /// Locate every event inside the increment and restart from it (default).
    Event,
    /// Apply the whole increment, then test the limits.
    Plain,
}

/// How the cell geometry (`l1`, `l2`) is advanced over an increment.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(rename_all = "snake_case")]
#[non_exhaustive]
pub enum Kinematics {
    /// `δl = −l (n·δε·n)` with `l` at the start of the increment
    /// (docs/theory.md eq. (7), default).
    Euler,
    /// The exact solution `l_end = l exp(−n·δε·n)` of the same rate equation:
    /// second order in the step, an option of hbond (docs/theory.md eq. (8), §10.2).
    Exponential,
}

/// Whether to use the mirror symmetry θ ↔ π − θ (compute one half of the
/// cells; docs/theory.md §7.2, §10.4).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(rename_all = "snake_case")]
#[non_exhaustive]
pub enum Symmetry {
    /// Use it when it holds (anisotropy axis a multiple of 90°, no shear imposed).
    Auto,
    /// Always simulate every orientation.
    Off,
}

/// Numerical settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields, default)]
pub struct Numerics {
    /// Event location (default) or plain stepping.
    pub scheme: Scheme,
    /// Relative tolerance on the controlled stresses.
    pub stress_tolerance: f64,
    /// Cap on the events located in one cell in one increment.
    pub max_events_per_step: usize,
    /// Let collapsed cells re-form when their contacts close (docs/theory.md §6.2).
    pub recontact: bool,
    /// Worker threads; 0 means all cores.
    pub threads: usize,
    /// Newton iterations allowed per increment before the fallbacks.
    pub max_iterations: usize,
    /// How many times an increment may be halved before the stage stops.
    pub max_step_cuts: usize,
    /// Geometric update of the cell lengths.
    pub kinematics: Kinematics,
    /// Mirror symmetry of the orientations.
    pub symmetry: Symmetry,
    /// Newton corrections of each cell's equilibrium at the end of an
    /// increment (0: the one-shot residual-corrected scheme of docs/theory.md
    /// §5.2; see §5.6 and §10.1).
    /// They stop as soon as `|R| ≤ 1e-12 max|F|`, so the cap costs nothing
    /// in the common case; the default 8 covers the hard ones (a slip that
    /// reverses during the corrections after a failure), where 3 could leave
    /// `|R|/max|F|` of 1e-3 (found by `tests/proptest_paths.rs`).
    pub equilibrium_corrections: usize,
}

impl Default for Numerics {
    fn default() -> Self {
        Numerics {
            scheme: Scheme::Event,
            stress_tolerance: 1.0e-8,
            max_events_per_step: 16,
            recontact: true,
            threads: 0,
            max_iterations: 25,
            max_step_cuts: 12,
            kinematics: Kinematics::Euler,
            symmetry: Symmetry::Auto,
            equilibrium_corrections: 8,
        }
    }
}

impl Numerics {
    /// Check every field; errors name the field as `numerics.…`.
    pub fn validate(&self) -> Result<()> {
        finite("numerics.stress_tolerance", self.stress_tolerance)?;
        if !(self.stress_tolerance > 0.0 && self.stress_tolerance < 1.0) {
            return Err(HbondError::invalid(
                "numerics.stress_tolerance",
                self.stress_tolerance,
                Reason::OutOfRange("must lie in (0, 1)".into()),
            ));
        }
        if self.max_events_per_step == 0 || self.max_events_per_step > 1000 {
            return Err(HbondError::invalid(
                "numerics.max_events_per_step",
                self.max_events_per_step,
                Reason::OutOfRange("must lie in [1, 1000]".into()),
            ));
        }
        if self.max_iterations == 0 || self.max_iterations > 1000 {
            return Err(HbondError::invalid(
                "numerics.max_iterations",
                self.max_iterations,
                Reason::OutOfRange("must lie in [1, 1000]".into()),
            ));
        }
        if self.max_step_cuts > 40 {
            return Err(HbondError::invalid(
                "numerics.max_step_cuts",
                self.max_step_cuts,
                Reason::OutOfRange("must lie in [0, 40]".into()),
            ));
        }
        if self.equilibrium_corrections > 20 {
            return Err(HbondError::invalid(
                "numerics.equilibrium_corrections",
                self.equilibrium_corrections,
                Reason::OutOfRange("must lie in [0, 20]".into()),
            ));
        }
        if self.threads > 1024 {
            return Err(HbondError::invalid(
                "numerics.threads",
                self.threads,
                Reason::OutOfRange("must lie in [0, 1024]".into()),
            ));
        }
        Ok(())
    }
}
