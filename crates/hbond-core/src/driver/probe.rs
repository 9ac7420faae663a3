//! Response probes: small increments in every direction of the (11, 22)
//! plane from copies of a state, each solved by the mixed-control driver
//! (docs/theory.md §9.4–9.6), with the normalised second-order work of the
//! response ([`super::second_order_work`]).
//!
//! A strain probe imposes `dε = size (cos ψ, sin ψ, 0)`. A stress probe
//! imposes `dσ = size (cos ψ, sin ψ)` on `(σ11, σ22)` with `σ12` held (or
//! `ε12 = 0` on a mirror-reduced model, whose `σ12` vanishes). The model
//! probed is never changed: each direction runs on its own copy.

use super::{second_order_work, Driver};
use crate::error::{HbondError, Result};
use crate::model::Model;
use crate::params::Constraint;
use serde::{Deserialize, Serialize};

/// The most directions of one probe.
pub const MAX_DIRECTIONS: usize = 100_000;

/// What a probe imposes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ProbeControl {
    /// Strain increments `dε = size (cos ψ, sin ψ, 0)` in `(ε11, ε22)`,
    /// `ε12` held: the response is the stress increment.
    Strain,
    /// Stress increments `dσ = size (cos ψ, sin ψ)` \[Pa\] in `(σ11, σ22)`,
    /// `σ12` held: the response is the strain increment, found by the
    /// mixed-control Newton. Past a limit point in a direction the
    /// increment cannot be held, and that direction is not `ok`.
    Stress,
}

impl ProbeControl {
    /// `strain` or `stress`.
    pub fn as_str(self) -> &'static str {
        match self {
            ProbeControl::Strain => "strain",
            ProbeControl::Stress => "stress",
        }
    }
}

impl std::str::FromStr for ProbeControl {
    type Err = HbondError;
    fn from_str(s: &str) -> Result<Self> {
        match s {
            "strain" => Ok(ProbeControl::Strain),
            "stress" => Ok(ProbeControl::Stress),
            _ => Err(HbondError::invalid(
                "control",
                format!("`{s}`"),
                "must be `strain` or `stress`",
            )),
        }
    }
}

/// The response to one probe direction.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Probe {
    /// The direction `ψ` \[deg\] in the (11, 22) plane, from axis 11.
    pub angle_deg: f64,
    /// The strain increment `[dε11, dε22, dε12]`.
    pub strain: [f64; 3],
    /// The stress increment `[dσ11, dσ22, dσ12]` \[Pa\].
    pub stress: [f64; 3],
    /// The normalised second-order work `dσ:dε / (|dσ| |dε|)`.
    pub second_order_work: f64,
    /// False when the increment could not be solved (a stress probe past
    /// a limit point, a strain that would invert the specimen); the
    /// increments and the work are then 0.
    pub ok: bool,
}

/// Probe `model` in `directions` directions `ψ_i = 360° i / directions`
/// with increments of magnitude `size` (a strain, or a stress in Pa),
/// each from a copy of the model. The model itself is unchanged.
///
/// A stress probe is solved to the tolerance `numerics.stress_tolerance`
/// relative to the probe (`max(size, 1e-6 max|σ|)`, eq. (56) with the probe
/// as its scale), not to the stress, so that a small probe is resolved.
pub fn probe(
    model: &Model,
    directions: usize,
    size: f64,
    control: ProbeControl,
) -> Result<Vec<Probe>> {
    if directions == 0 || directions > MAX_DIRECTIONS {
        return Err(HbondError::invalid(
            "directions",
            directions,
            format!("must lie in [1, {MAX_DIRECTIONS}]"),
        ));
    }
    if !(size.is_finite() && size > 0.0) {
        return Err(HbondError::invalid(
            "size",
            size,
            "must be a finite number > 0",
        ));
    }
    if control == ProbeControl::Strain && size >= 0.5 {
        return Err(HbondError::invalid(
            "size",
            size,
            "a strain probe must lie in (0, 0.5): the cell kinematics (docs/theory.md §2.2) is small-strain",
        ));
    }
    let (e0, s0) = (model.strain(), model.stress());
    let mirrored = model.orientations().mirrored;
    let scale = size
        .max(1e-6 * s0.iter().fold(0.0f64, |a, v| a.max(v.abs())))
        .max(1e-12 * model.material().particle_stiffness.normal);
    let mut out = Vec::with_capacity(directions);
    for i in 0..directions {
        let angle_deg = 360.0 * i as f64 / directions as f64;
        let (sin, cos) = angle_deg.to_radians().sin_cos();
        let rows = match control {
            ProbeControl::Strain => [
                Constraint::strain(0, size * cos),
                Constraint::strain(1, size * sin),
                Constraint::strain(2, 0.0),
            ],
            ProbeControl::Stress => [
                Constraint::stress(0, s0[0], s0[0] + size * cos),
                Constraint::stress(1, s0[1], s0[1] + size * sin),
                if mirrored {
                    Constraint::strain(2, 0.0)
                } else {
                    Constraint::stress(2, s0[2], s0[2])
                },
            ],
        };
        let mut copy = model.clone();
        let solved = {
            let mut d = Driver::new(&mut copy);
            d.scale = (control == ProbeControl::Stress).then_some(scale);
            d.increment(&rows, 0).is_ok()
        };
        let delta = |a: [f64; 3], b: [f64; 3]| [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
        let (de, ds) = (delta(copy.strain(), e0), delta(copy.stress(), s0));
        let finite = de.iter().chain(&ds).all(|v| v.is_finite());
        out.push(if solved && finite {
            Probe {
                angle_deg,
                strain: de,
                stress: ds,
                second_order_work: second_order_work(ds, de),
                ok: true,
            }
        } else {
            Probe {
                angle_deg,
                strain: [0.0; 3],
                stress: [0.0; 3],
                second_order_work: 0.0,
                ok: false,
            }
        });
    }
    Ok(out)
}
