//! Parameters of the model: material, fabric, numerics and loading stages.
//!
//! These are plain data with serde derives, so a front end (the CLI's YAML
//! scenes, the Python dicts) can fill them; every missing optional field
//! takes its default (the table of docs/theory.md §10). [`Material::validate`],
//! [`Fabric::validate`], [`Numerics::validate`] and [`Stage::validate`] check
//! the ranges and name the offending field by its scene path.
//!
//! Units are SI (m, N, Pa); compression is positive.

use crate::error::{HbondError, Result};
use serde::{Deserialize, Serialize};

/// Normal and tangential stiffness of a spring pair [N/m].
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Stiffness {
    /// Normal stiffness `kn` [N/m].
    pub normal: f64,
    /// Tangential stiffness `kt` [N/m].
    pub tangential: f64,
}

/// Bond strengths \[N\] (docs/theory.md §4.1, eq. (17)). Omitted strengths are infinite.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Strength {
    /// Compressive strength `Rnc`: the bond fails when `Fn ≥ Rnc`.
    #[serde(default = "infinite", with = "inf_as_null")]
    pub compression: f64,
    /// Tensile strength `Rnt` (a positive magnitude): fails when `Fn ≤ −Rnt`.
    #[serde(default = "infinite", with = "inf_as_null")]
    pub traction: f64,
    /// Shear strength `Rs` (contact 1 only): fails when `|Ft| ≥ Rs`.
    #[serde(default = "infinite", with = "inf_as_null")]
    pub shear: f64,
}

fn infinite() -> f64 {
    f64::INFINITY
}

/// Infinite strengths are written as `.inf` would not survive JSON; they are
/// serialized as `null` and read back from `null`, `.inf` or a number.
mod inf_as_null {
    use serde::{Deserialize, Deserializer, Serializer};
    pub fn serialize<S: Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
        if v.is_infinite() && *v > 0.0 {
            s.serialize_none()
        } else {
            s.serialize_f64(*v)
        }
    }
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::INFINITY))
    }
}

/// The solid bond between grains: its stiffness (in series with the two
/// particles, docs/theory.md §3.1, eq. (11)) and its brittle strengths.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Bond {
    /// Bond stiffness `knb`, `ktb` [N/m].
    pub stiffness: Stiffness,
    /// Strengths `Rnc`, `Rnt`, `Rs` \[N\].
    pub strength: Strength,
}

/// Grain and bond material (docs/theory.md §2.1, §3 and §4).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Material {
    /// Grain radius `r` \[m\].
    pub radius: f64,
    /// Particle stiffness `knp`, `ktp` [N/m].
    pub particle_stiffness: Stiffness,
    /// Inter-particle friction angle `φ` \[deg\]; `μ = tan φ`.
    pub friction_angle_deg: f64,
    /// The flag `g` of docs/theory.md §3.4, eq. (16): `true` (g = 1) is the H-bond paper's
    /// model; `false` (g = 0) is the original 2011 H-model.
    pub rotation_constraint: bool,
    /// The bond; `None` for an unbonded specimen.
    pub bond: Option<Bond>,
}

impl Default for Material {
    fn default() -> Self {
        Material {
            radius: 1.0,
            particle_stiffness: Stiffness {
                normal: 2.0e8,
                tangential: 1.0e8,
            },
            friction_angle_deg: 30.0,
            rotation_constraint: true,
            bond: Some(Bond {
                stiffness: Stiffness {
                    normal: 2.0e8,
                    tangential: 1.0e8,
                },
                strength: Strength {
                    compression: 5.0e5,
                    traction: 5.0e5,
                    shear: 6.0e5,
                },
            }),
        }
    }
}

/// Orientation anisotropy of the fabric (docs/theory.md §7.1, eq. (37)).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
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
#[serde(rename_all = "snake_case")]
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
}

impl Default for Fabric {
    fn default() -> Self {
        Fabric {
            opening_angle_deg: 40.0,
            directions: 360,
            anisotropy: Anisotropy::default(),
            cell_volume: CellVolume::Hexagon,
        }
    }
}

/// How a cell integrates one strain increment (docs/theory.md §9.1–9.2).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Scheme {
    /// Locate every event inside the increment and restart from it (default).
    Event,
    /// Apply the whole increment, then test the limits.
    Plain,
}

/// How the cell geometry (`l1`, `l2`) is advanced over an increment.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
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
#[serde(rename_all = "snake_case")]
pub enum Symmetry {
    /// Use it when it holds (anisotropy axis a multiple of 90°, no shear imposed).
    Auto,
    /// Always simulate every orientation.
    Off,
}

/// Numerical settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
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

/// One macroscopic component of a `general` stage.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum Component {
    /// Strain-controlled: the total increment over the stage.
    Strain(f64),
    /// Stress-controlled: the target at the end of the stage \[Pa\], ramped linearly.
    Stress(f64),
}

/// A loading stage (docs/theory.md §9.3), tagged by `type`, run in `steps` equal increments.
///
/// Every variant has an optional `name` (default `stageN`) and its number of
/// `steps`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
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
        e11: Option<Component>,
        /// Component 22.
        #[serde(default, alias = "s22", skip_serializing_if = "Option::is_none")]
        e22: Option<Component>,
        /// Component 12 (tensor shear component).
        #[serde(default, alias = "s12", skip_serializing_if = "Option::is_none")]
        e12: Option<Component>,
    },
}

/// Per-component control of a stage, resolved against the state at its start.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Control {
    /// Strain increment per step.
    Strain(f64),
    /// Stress ramped linearly from `start` to `end` over the stage.
    Stress {
        /// Value at the start of the stage.
        start: f64,
        /// Value at its end.
        end: f64,
    },
}

impl Stage {
    /// The stage's name, or `stage{index+1}`.
    pub fn display_name(&self, index: usize) -> String {
        let name = match self {
            Stage::Isotropic { name, .. }
            | Stage::Biaxial { name, .. }
            | Stage::Proportional { name, .. }
            | Stage::General { name, .. } => name,
        };
        name.clone()
            .unwrap_or_else(|| format!("stage{}", index + 1))
    }

    /// The number of increments of the stage.
    pub fn steps(&self) -> usize {
        match self {
            Stage::Isotropic { steps, .. }
            | Stage::Biaxial { steps, .. }
            | Stage::Proportional { steps, .. }
            | Stage::General { steps, .. } => *steps,
        }
    }

    /// Resolve the three component controls against the stress at the start.
    pub fn controls(&self, stress: [f64; 3]) -> [Control; 3] {
        let n = self.steps().max(1) as f64;
        let ramp = |j: usize, end: f64| Control::Stress {
            start: stress[j],
            end,
        };
        match self {
            Stage::Isotropic { pressure, .. } => {
                [ramp(0, *pressure), ramp(1, *pressure), Control::Strain(0.0)]
            }
            Stage::Biaxial {
                lateral_stress,
                axial_strain,
                ..
            } => [
                Control::Strain(axial_strain / n),
                ramp(1, *lateral_stress),
                Control::Strain(0.0),
            ],
            Stage::Proportional {
                lambda,
                axial_strain,
                ..
            } => [
                Control::Strain(axial_strain / n),
                Control::Strain(lambda * axial_strain / n),
                Control::Strain(0.0),
            ],
            Stage::General { e11, e22, e12, .. } => {
                let c = |j: usize, comp: &Option<Component>| match comp {
                    None => Control::Strain(0.0),
                    Some(Component::Strain(e)) => Control::Strain(e / n),
                    Some(Component::Stress(s)) => ramp(j, *s),
                };
                [c(0, e11), c(1, e22), c(2, e12)]
            }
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
        if self.steps() == 0 {
            return Err(HbondError::invalid(
                format!("{path}.steps"),
                0,
                "a stage needs at least 1 step",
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
                        "a general stage must control at least one of e11/s11, e22/s22, e12/s12",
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
        }
        Ok(())
    }
}

fn strain_range(field: &str, e: f64) -> Result<()> {
    if e.abs() >= 0.5 {
        return Err(HbondError::invalid(
            field,
            e,
            "a strain increment over one stage must lie in (−0.5, 0.5): the cell kinematics (docs/theory.md §2.2) is small-strain",
        ));
    }
    Ok(())
}

/// Refuse NaN and infinities.
pub(crate) fn finite(field: &str, v: f64) -> Result<()> {
    if !v.is_finite() {
        return Err(HbondError::invalid(field, v, "must be a finite number"));
    }
    Ok(())
}

fn positive(field: &str, v: f64) -> Result<()> {
    finite(field, v)?;
    if v <= 0.0 {
        return Err(HbondError::invalid(field, v, "must be > 0"));
    }
    Ok(())
}

impl Material {
    /// Check every field; errors name the field as `material.…`.
    pub fn validate(&self) -> Result<()> {
        positive("material.radius", self.radius)?;
        positive(
            "material.particle_stiffness.normal",
            self.particle_stiffness.normal,
        )?;
        positive(
            "material.particle_stiffness.tangential",
            self.particle_stiffness.tangential,
        )?;
        finite("material.friction_angle_deg", self.friction_angle_deg)?;
        if !(self.friction_angle_deg > 0.0 && self.friction_angle_deg < 90.0) {
            return Err(HbondError::invalid(
                "material.friction_angle_deg",
                self.friction_angle_deg,
                "must lie in the open range (0°, 90°)",
            ));
        }
        if let Some(b) = &self.bond {
            positive("material.bond.stiffness.normal", b.stiffness.normal)?;
            positive("material.bond.stiffness.tangential", b.stiffness.tangential)?;
            for (k, v) in [
                ("compression", b.strength.compression),
                ("traction", b.strength.traction),
                ("shear", b.strength.shear),
            ] {
                let field = format!("material.bond.strength.{k}");
                if v.is_nan() || v == f64::NEG_INFINITY {
                    return Err(HbondError::invalid(
                        field,
                        v,
                        "must be a number ≥ 0 (or .inf)",
                    ));
                }
                if v < 0.0 {
                    return Err(HbondError::invalid(
                        field,
                        v,
                        "must be ≥ 0 (a magnitude; .inf or omitted for a bond that never fails this way)",
                    ));
                }
            }
        }
        Ok(())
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
                "must lie in (30°, 90°): at or below 30° grains 2 and 6 overlap (l2 = 4r sin α0 ≤ 2r)",
            ));
        }
        if a >= MAX_OPENING_ANGLE_DEG {
            return Err(HbondError::invalid(
                "fabric.opening_angle_deg",
                a,
                "must lie in (30°, 90°): at or above 90° grains 1 and 4 overlap (l1 = 2r + 4r cos α0 ≤ 2r)",
            ));
        }
        if self.directions < 2 {
            return Err(HbondError::invalid(
                "fabric.directions",
                self.directions,
                "needs at least 2 orientations",
            ));
        }
        if self.directions > 1 << 22 {
            return Err(HbondError::invalid(
                "fabric.directions",
                self.directions,
                "at most 4194304 orientations",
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
                "must lie in [0, 1): the weights 1 + a cos 2(θ − θa) must stay positive",
            ));
        }
        Ok(())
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
                "must lie in (0, 1)",
            ));
        }
        if self.max_events_per_step == 0 || self.max_events_per_step > 1000 {
            return Err(HbondError::invalid(
                "numerics.max_events_per_step",
                self.max_events_per_step,
                "must lie in [1, 1000]",
            ));
        }
        if self.max_iterations == 0 || self.max_iterations > 1000 {
            return Err(HbondError::invalid(
                "numerics.max_iterations",
                self.max_iterations,
                "must lie in [1, 1000]",
            ));
        }
        if self.max_step_cuts > 40 {
            return Err(HbondError::invalid(
                "numerics.max_step_cuts",
                self.max_step_cuts,
                "must lie in [0, 40]",
            ));
        }
        if self.equilibrium_corrections > 20 {
            return Err(HbondError::invalid(
                "numerics.equilibrium_corrections",
                self.equilibrium_corrections,
                "must lie in [0, 20]",
            ));
        }
        if self.threads > 1024 {
            return Err(HbondError::invalid(
                "numerics.threads",
                self.threads,
                "must lie in [0, 1024]",
            ));
        }
        Ok(())
    }
}

/// Check a list of stages (at least one).
pub fn validate_stages(stages: &[Stage]) -> Result<()> {
    if stages.is_empty() {
        return Err(HbondError::invalid(
            "stages",
            "[]",
            "at least one stage is needed",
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
        .is_none_or(|b| b.strength.traction == 0.0);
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
                "controls a stress that cannot be reached: the material carries no tension \
                 (no bond, or a bond of zero tensile strength), so σ11 + σ22 ≥ 0 in every state",
            ));
        }
    }
    Ok(())
}
