//! The statistical set of cells: opening angle, orientations, anisotropy
//! and the cell-volume convention (docs/theory.md §2.1, §7.1 and §8), with
//! [`Fabric::validate`].

use super::finite;
use crate::error::{HbondError, Reason, Result};
use serde::{Deserialize, Serialize};

/// Orientation anisotropy of the fabric (docs/theory.md §7.1, eq. (37)).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields, default)]
pub struct Anisotropy {
    /// Amplitude `a ∈ [0, 1)` of `w(θ) ∝ 1 + a cos 2(θ − θa)`.
    pub amplitude: f64,
    /// Direction `θa` \[deg\] of the most populated orientation.
    pub direction_deg: f64,
}

impl Default for Anisotropy {
    fn default() -> Self {
        Anisotropy {
            amplitude: 0.0,
            direction_deg: 0.0,
        }
    }
}

/// Convention for the volume of one cell (docs/theory.md §8, eqs. (45)–(48));
/// it sets `V0` (eq. (41)).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(rename_all = "snake_case")]
#[non_exhaustive]
pub enum CellVolume {
    /// `l1 (l2 − 2r cos α)` (default, eq. (45)): the 2011 H-model's `Vhexagon`.
    /// Despite its name it is not the area of the hexagon through the grain
    /// centres; that is [`CellVolume::Polygon`].
    Hexagon,
    /// The box through the grain centres: `l1 l2` (eq. (46), the 2011
    /// H-model's `Vboxin`).
    BoxIn,
    /// The box around the grains: `(l1 + 2r)(l2 + 2r)` (eq. (47), the 2011
    /// H-model's `Vboxout`).
    BoxOut,
    /// The true area of the hexagon through the six grain centres,
    /// `l2 (l1 − l2 / (2 tan α)) = l2 (d2 + d1 cos α)` (eq. (48)): hbond's
    /// variant of `hexagon` (docs/theory.md §8 and §10.3).
    Polygon,
}

/// The statistical set of cells (docs/theory.md §2.1 and §7.1).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields, default)]
pub struct Fabric {
    /// Initial opening angle `α0` \[deg\], in the admissible range (30°, 90°).
    pub opening_angle_deg: f64,
    /// Number `N` of orientations `θ_i = iπ/N`.
    pub directions: usize,
    /// Orientation anisotropy.
    pub anisotropy: Anisotropy,
    /// Cell-volume convention.
    pub cell_volume: CellVolume,
    /// Cells `k` per orientation (default 1), each of weight `w/k` with
    /// its own draws (docs/theory.md §13.3, eq. (72)).
    pub cells_per_direction: usize,
}

impl Default for Fabric {
    /// The paper's dense specimen (docs/paper.md): `α0 = 45°`, 360 directions, isotropic.
    fn default() -> Self {
        Fabric {
            opening_angle_deg: 45.0,
            directions: 360,
            anisotropy: Anisotropy::default(),
            cell_volume: CellVolume::Hexagon,
            cells_per_direction: 1,
        }
    }
}

/// Smallest admissible opening angle \[deg\]: below 30° grains 2 and 6 overlap (`l2 < 2r`).
pub const MIN_OPENING_ANGLE_DEG: f64 = 30.0;
/// Largest admissible opening angle \[deg\]: at 90° grains 1 and 4 touch (`l1 = 2r`).
pub const MAX_OPENING_ANGLE_DEG: f64 = 90.0;

impl Fabric {
    /// Check every field; errors name the field as `fabric.…`.
    pub fn validate(&self) -> Result<()> {
        finite("fabric.opening_angle_deg", self.opening_angle_deg)?;
        let a = self.opening_angle_deg;
        if a <= MIN_OPENING_ANGLE_DEG {
            return Err(HbondError::invalid(
                "fabric.opening_angle_deg",
                a,
                Reason::OutOfRange("must lie in (30°, 90°): at or below 30° grains 2 and 6 overlap (l2 = 4r sin α0 ≤ 2r)".into()),
            ));
        }
        if a >= MAX_OPENING_ANGLE_DEG {
            return Err(HbondError::invalid(
                "fabric.opening_angle_deg",
                a,
                Reason::OutOfRange("must lie in (30°, 90°): at or above 90° grains 1 and 4 overlap (l1 = 2r + 4r cos α0 ≤ 2r)".into()),
            ));
        }
        if self.directions < 2 {
            return Err(HbondError::invalid(
                "fabric.directions",
                self.directions,
                Reason::OutOfRange("needs at least 2 orientations".into()),
            ));
        }
        if self.directions > 1 << 22 {
            return Err(HbondError::invalid(
                "fabric.directions",
                self.directions,
                Reason::TooMany("at most 4194304 orientations".into()),
            ));
        }
        if self.cells_per_direction == 0 {
            return Err(HbondError::invalid(
                "fabric.cells_per_direction",
                0,
                Reason::OutOfRange("each orientation needs at least 1 cell".into()),
            ));
        }
        if self.cells_per_direction > 1 << 16 {
            return Err(HbondError::invalid(
                "fabric.cells_per_direction",
                self.cells_per_direction,
                Reason::TooMany("at most 65536 cells per orientation".into()),
            ));
        }
        if self.directions.saturating_mul(self.cells_per_direction) > 1 << 24 {
            return Err(HbondError::invalid(
                "fabric.cells_per_direction",
                self.cells_per_direction,
                Reason::TooMany(format!(
                    "directions × cells_per_direction = {} × {} exceeds 16777216 cells",
                    self.directions, self.cells_per_direction
                )),
            ));
        }
        finite("fabric.anisotropy.amplitude", self.anisotropy.amplitude)?;
        finite(
            "fabric.anisotropy.direction_deg",
            self.anisotropy.direction_deg,
        )?;
        let amp = self.anisotropy.amplitude;
        if !(0.0..1.0).contains(&amp) {
            return Err(HbondError::invalid(
                "fabric.anisotropy.amplitude",
                amp,
                Reason::OutOfRange(
                    "must lie in [0, 1): the weights 1 + a cos 2(θ − θa) must stay positive".into(),
                ),
            ));
        }
        Ok(())
    }
}
