//! Loading stages, tagged by `type` (docs/theory.md §9.3), and their
//! checks: [`Stage::validate`], [`validate_stages`] and
//! [`validate_reachable`]. The constraint rows a stage resolves to are the
//! driver's ([`crate::driver::Constraint`]).

use super::{finite, Material};
use crate::error::{HbondError, Reason, Result};
use serde::{Deserialize, Serialize};

/// The most steps one stage may have: 10⁸ (about 20 minutes at 90 directions
/// on one core, and gigabytes of `history.csv` when every step is written).
pub const MAX_STEPS_PER_STAGE: usize = 100_000_000;

/// One macroscopic component of a `general` stage.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum Component {
    /// Strain-controlled: the total increment over the stage.
    Strain(f64),
    /// Stress-controlled: the target at the end of the stage \[Pa\], ramped linearly.
    Stress(f64),
}

/// A loading stage (docs/theory.md §9.3), tagged by `type`.
///
/// Every variant has an optional `name` (default `stageN`). A `cyclic`
/// stage runs `cycles × steps_per_cycle` increments, every other stage its
/// `steps` equal increments. Each step's control is three linear
/// constraint rows ([`Stage::constraints`], docs/theory.md §9.4).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
#[non_exhaustive]
pub enum Stage {
    /// Ramp `σ11 = σ22` to `pressure` under stress control, with `ε12 = 0`.
    Isotropic {
        /// Name used in outputs.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        name: Option<String>,
        /// Number of equal increments.
        steps: usize,
        /// Target mean stress \[Pa\].
        pressure: f64,
    },
    /// Add `axial_strain` to ε11, hold `σ22 = lateral_stress`, keep `ε12 = 0`.
    Biaxial {
        /// Name used in outputs.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        name: Option<String>,
        /// Number of equal increments.
        steps: usize,
        /// Lateral stress held \[Pa\] (ramped from the current value).
        lateral_stress: f64,
        /// Axial strain added over the stage.
        axial_strain: f64,
    },
    /// Strain path `δε22 = λ δε11`, `ε12 = 0`.
    Proportional {
        /// Name used in outputs.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        name: Option<String>,
        /// Number of equal increments.
        steps: usize,
        /// The ratio `λ` (−1 is isochoric).
        lambda: f64,
        /// Axial strain added over the stage.
        axial_strain: f64,
    },
    /// Each of 11, 22, 12 strain- or stress-controlled. Keys `e11`/`s11`,
    /// `e22`/`s22` and `e12`/`s12` are synonyms; a component left out is
    /// `{strain: 0}`.
    General {
        /// Name used in outputs.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        name: Option<String>,
        /// Number of equal increments.
        steps: usize,
        /// Component 11.
        #[serde(default, alias = "s11", skip_serializing_if = "Option::is_none")]
        #[cfg_attr(feature = "schema", schemars(extend("x-aliases" = ["s11"])))]
        e11: Option<Component>,
        /// Component 22.
        #[serde(default, alias = "s22", skip_serializing_if = "Option::is_none")]
        #[cfg_attr(feature = "schema", schemars(extend("x-aliases" = ["s22"])))]
        e22: Option<Component>,
        /// Component 12 (tensor shear component).
        #[serde(default, alias = "s12", skip_serializing_if = "Option::is_none")]
        #[cfg_attr(feature = "schema", schemars(extend("x-aliases" = ["s12"])))]
        e12: Option<Component>,
    },
    /// A triangle wave of `ε11` or `σ11`: each cycle goes from the value at
    /// the start of the stage up to start + A, down to start − A and back
    /// to the start, in `steps_per_cycle` equal steps. The lateral
    /// direction is held by `lateral`, and `ε12 = 0`.
    Cyclic {
        /// Name used in outputs.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        name: Option<String>,
        /// The driven component and its amplitude.
        control: CyclicControl,
        /// What holds the lateral direction.
        #[serde(default)]
        lateral: Lateral,
        /// Number of cycles.
        cycles: usize,
        /// Steps per cycle, a multiple of 4 (a quarter cycle is
        /// `steps_per_cycle / 4` steps).
        steps_per_cycle: usize,
    },
    /// Add `axial_strain` to ε11 at constant mean stress: `p = (σ11 +
    /// σ22)/2` held at its value at the start of the stage, `ε12 = 0`.
    ConstantP {
        /// Name used in outputs.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        name: Option<String>,
        /// Number of equal increments.
        steps: usize,
        /// Axial strain added over the stage.
        axial_strain: f64,
    },
}

/// The driven component of a `cyclic` stage: exactly one of `e11` (a
/// strain wave) and `s11` (a stress wave).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct CyclicControl {
    /// Strain control: `ε11` follows the wave of this amplitude.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub e11: Option<Amplitude>,
    /// Stress control: `σ11` follows the wave of this amplitude \[Pa\].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub s11: Option<Amplitude>,
}

/// The amplitude of a cyclic wave.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct Amplitude {
    /// `A > 0`: a strain, or a stress \[Pa\].
    pub amplitude: f64,
}

/// What holds the lateral direction of a `cyclic` stage.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(rename_all = "snake_case")]
pub enum Lateral {
    /// `σ22` held at its value at the start of the stage: a drained test
    /// (default).
    #[default]
    Stress,
    /// `δε22 = −δε11`: the volume held, the undrained test of a dry analogue.
    Isochoric,
}

impl Stage {
    /// The stage's name, or `stage{index+1}`.
    pub fn display_name(&self, index: usize) -> String {
        let name = match self {
            Stage::Isotropic { name, .. }
            | Stage::Biaxial { name, .. }
            | Stage::Proportional { name, .. }
            | Stage::General { name, .. }
            | Stage::Cyclic { name, .. }
            | Stage::ConstantP { name, .. } => name,
        };
        name.clone()
            .unwrap_or_else(|| format!("stage{}", index + 1))
    }

    /// The number of increments of the stage (`cycles × steps_per_cycle`
    /// for a cyclic stage, saturating).
    pub fn steps(&self) -> usize {
        match self {
            Stage::Isotropic { steps, .. }
            | Stage::Biaxial { steps, .. }
            | Stage::Proportional { steps, .. }
            | Stage::General { steps, .. }
            | Stage::ConstantP { steps, .. } => *steps,
            Stage::Cyclic {
                cycles,
                steps_per_cycle,
                ..
            } => cycles.saturating_mul(*steps_per_cycle),
        }
    }

    /// The cycle of step `k` (1-based in the stage): 1, 2, … in a cyclic
    /// stage, 0 in any other.
    pub fn cycle(&self, k: usize) -> usize {
        match self {
            Stage::Cyclic {
                steps_per_cycle, ..
            } if k > 0 && *steps_per_cycle > 0 => (k - 1) / steps_per_cycle + 1,
            _ => 0,
        }
    }

    /// True when the stage keeps ε12 and σ12 at zero (mirror symmetry allowed).
    pub fn imposes_no_shear(&self) -> bool {
        match self {
            Stage::General {
                e12: Some(Component::Strain(e) | Component::Stress(e)),
                ..
            } => *e == 0.0,
            _ => true,
        }
    }

    /// Check the stage; `path` is its scene path, e.g. `stages[1]`.
    pub fn validate(&self, path: &str) -> Result<()> {
        if let Stage::Cyclic {
            control,
            cycles,
            steps_per_cycle,
            ..
        } = self
        {
            return validate_cyclic(path, control, *cycles, *steps_per_cycle);
        }
        if self.steps() == 0 {
            return Err(HbondError::invalid(
                format!("{path}.steps"),
                0,
                Reason::OutOfRange("a stage needs at least 1 step".into()),
            ));
        }
        if self.steps() > MAX_STEPS_PER_STAGE {
            return Err(HbondError::invalid(
                format!("{path}.steps"),
                self.steps(),
                Reason::TooMany(format!(
                    "at most {MAX_STEPS_PER_STAGE} steps per stage (10⁸, hours of computing and gigabytes of output); split the path into stages, or take larger steps"
                )),
            ));
        }
        let finite = |key: &str, v: f64| finite(&format!("{path}.{key}"), v);
        match self {
            Stage::Isotropic { pressure, .. } => finite("pressure", *pressure)?,
            Stage::Biaxial {
                lateral_stress,
                axial_strain,
                ..
            } => {
                finite("lateral_stress", *lateral_stress)?;
                finite("axial_strain", *axial_strain)?;
                strain_range(&format!("{path}.axial_strain"), *axial_strain)?;
            }
            Stage::Proportional {
                lambda,
                axial_strain,
                ..
            } => {
                finite("lambda", *lambda)?;
                finite("axial_strain", *axial_strain)?;
                strain_range(&format!("{path}.axial_strain"), *axial_strain)?;
                strain_range(&format!("{path}.lambda"), lambda * axial_strain)?;
            }
            Stage::General { e11, e22, e12, .. } => {
                if e11.is_none() && e22.is_none() && e12.is_none() {
                    return Err(HbondError::invalid(
                        path,
                        "general stage",
                        Reason::Inconsistent("a general stage must control at least one of e11/s11, e22/s22, e12/s12".into()),
                    ));
                }
                for (key, c) in [("e11", e11), ("e22", e22), ("e12", e12)] {
                    match c {
                        Some(Component::Strain(e)) => {
                            finite(&format!("{key}.strain"), *e)?;
                            strain_range(&format!("{path}.{key}.strain"), *e)?;
                        }
                        // A stress is written under its synonym `s11`, `s22`, `s12`.
                        Some(Component::Stress(s)) => {
                            finite(&format!("{}.stress", key.replacen('e', "s", 1)), *s)?
                        }
                        None => {}
                    }
                }
            }
            Stage::ConstantP { axial_strain, .. } => {
                finite("axial_strain", *axial_strain)?;
                strain_range(&format!("{path}.axial_strain"), *axial_strain)?;
            }
            Stage::Cyclic { .. } => {}
        }
        Ok(())
    }
}

/// Check a cyclic stage: exactly one driven component, a positive
/// amplitude, at least one cycle of a multiple of 4 steps.
fn validate_cyclic(
    path: &str,
    control: &CyclicControl,
    cycles: usize,
    steps_per_cycle: usize,
) -> Result<()> {
    let (key, amplitude) = match (control.e11, control.s11) {
        (Some(a), None) => ("e11", a.amplitude),
        (None, Some(a)) => ("s11", a.amplitude),
        (given, _) => return Err(HbondError::invalid(
            format!("{path}.control"),
            if given.is_some() { "e11 and s11" } else { "{}" },
            Reason::Inconsistent(
                "a cyclic stage drives exactly one component: `{e11: {amplitude: A}}` (strain) \
                 or `{s11: {amplitude: A}}` (stress)"
                    .into(),
            ),
        )),
    };
    let field = format!("{path}.control.{key}.amplitude");
    finite(&field, amplitude)?;
    if amplitude <= 0.0 {
        return Err(HbondError::invalid(
            field,
            amplitude,
            Reason::OutOfRange("must be > 0: each cycle goes from the start up to start + A, down to start − A and back".into()),
        ));
    }
    if key == "e11" {
        strain_range(&field, amplitude)?;
    }
    if cycles == 0 {
        return Err(HbondError::invalid(
            format!("{path}.cycles"),
            0,
            Reason::OutOfRange("a cyclic stage needs at least 1 cycle".into()),
        ));
    }
    if steps_per_cycle == 0 || steps_per_cycle % 4 != 0 {
        return Err(HbondError::invalid(
            format!("{path}.steps_per_cycle"),
            steps_per_cycle,
            Reason::OutOfRange(
                "must be a positive multiple of 4: a cycle is four quarter cycles of equal steps"
                    .into(),
            ),
        ));
    }
    match cycles.checked_mul(steps_per_cycle) {
        Some(n) if n <= MAX_STEPS_PER_STAGE => Ok(()),
        _ => Err(HbondError::invalid(
            format!("{path}.cycles"),
            cycles,
            Reason::TooMany(format!(
                "cycles × steps_per_cycle must be at most {MAX_STEPS_PER_STAGE} steps per stage; split the path into stages"
            )),
        )),
    }
}

fn strain_range(field: &str, e: f64) -> Result<()> {
    if e.abs() >= 0.5 {
        return Err(HbondError::invalid(
            field,
            e,
            Reason::OutOfRange("a strain increment over one stage must lie in (−0.5, 0.5): the cell kinematics (docs/theory.md §2.2) is small-strain".into()),
        ));
    }
    Ok(())
}

/// Check a list of stages (at least one).
pub fn validate_stages(stages: &[Stage]) -> Result<()> {
    if stages.is_empty() {
        return Err(HbondError::invalid(
            "stages",
            "[]",
            Reason::OutOfRange("at least one stage is needed".into()),
        ));
    }
    for (i, s) in stages.iter().enumerate() {
        s.validate(&format!("stages[{i}]"))?;
    }
    Ok(())
}

/// Check that no stage controls a stress that `material` can never carry.
///
/// A material without tensile strength (no bond, or `Rnt = 0`) has
/// compressive normal forces only. The trace of its Love–Weber sum
/// (docs/theory.md eq. (39)) is then `Σ w (4 d1 Fn1 + 2 d2 Fn2) ≥ 0`, and
/// the secondary contacts are compressive too (eq. (35)), so
/// `σ11 + σ22 ≥ 0` in every state (docs/theory.md §9.3). A stage
/// that controls both normal stresses with a negative sum (an isotropic
/// tension) can never be reached, and is refused before the run.
pub fn validate_reachable(material: &Material, stages: &[Stage]) -> Result<()> {
    let tensionless = material
        .bond
        .as_ref()
        .is_none_or(|b| b.strength.traction == 0.0 || b.fraction == 0.0);
    if !tensionless {
        return Ok(());
    }
    for (i, s) in stages.iter().enumerate() {
        let (field, value, sum) = match s {
            Stage::Isotropic { pressure, .. } => (
                format!("stages[{i}].pressure"),
                pressure.to_string(),
                2.0 * pressure,
            ),
            Stage::General {
                e11: Some(Component::Stress(a)),
                e22: Some(Component::Stress(b)),
                ..
            } => (
                format!("stages[{i}]"),
                format!("s11 + s22 = {}", a + b),
                a + b,
            ),
            _ => continue,
        };
        if sum < 0.0 {
            return Err(HbondError::invalid(
                field,
                value,
                Reason::Unreachable(
                    "controls a stress that cannot be reached: the material carries no tension \
                 (no bond, or a bond of zero tensile strength), so σ11 + σ22 ≥ 0 in every state"
                        .into(),
                ),
            ));
        }
    }
    Ok(())
}
