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

/// The most steps one stage may have: 10⁸ (about 20 minutes at 90 directions
/// on one core, and gigabytes of `history.csv` when every step is written).
pub const MAX_STEPS_PER_STAGE: usize = 100_000_000;

/// Normal and tangential stiffness of a spring pair [N/m]. A stiffness
/// left out takes its default, [`Stiffness::PAPER`], for the particles and
/// the bond alike.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields, default)]
pub struct Stiffness {
    /// Normal stiffness `kn` [N/m].
    pub normal: f64,
    /// Tangential stiffness `kt` [N/m].
    pub tangential: f64,
}

impl Stiffness {
    /// The paper's calibrated stiffness (docs/paper.md), of the particles
    /// (`knp`, `ktp`) and of the bond (`knb = knp`, `ktb = ktp`):
    /// `kn = 2e8 N/m`, `kt = 1.2 kn = 2.4e8 N/m`.
    pub const PAPER: Stiffness = Stiffness {
        normal: 2.0e8,
        tangential: 2.4e8,
    };
}

impl Default for Stiffness {
    /// [`Stiffness::PAPER`].
    fn default() -> Self {
        Stiffness::PAPER
    }
}

/// Bond strengths \[N\] (docs/theory.md §4.1, eq. (17)). A strength left
/// out takes its default (the paper's 500, 500 and 600 kN); `null` or
/// `.inf` is an infinite strength: that mode never fails.
///
/// Each strength may instead be a [`Distribution`] (docs/theory.md §13):
/// every bond then draws its own value. The number kept in the field is
/// then the distribution's mean, and [`Strength::scatter`] holds the
/// distribution. In a scene each of `compression`, `traction` and `shear`
/// is either a number or a map such as `{distribution: weibull, scale: S,
/// modulus: m}`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(from = "StrengthWire", into = "StrengthWire")]
pub struct Strength {
    /// Compressive strength `Rnc`: the bond fails when `Fn ≥ Rnc`.
    pub compression: f64,
    /// Tensile strength `Rnt` (a positive magnitude): fails when `Fn ≤ −Rnt`.
    pub traction: f64,
    /// Shear strength `Rs` (contact 1 only): fails when `|Ft| ≥ Rs`.
    pub shear: f64,
    /// The distribution of each strength that is drawn per bond.
    pub scatter: Scatter,
}

/// The distributions of the three strengths; `None` for a fixed strength.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Scatter {
    /// Distribution of `Rnc`.
    pub compression: Option<Distribution>,
    /// Distribution of `Rnt`.
    pub traction: Option<Distribution>,
    /// Distribution of `Rs`.
    pub shear: Option<Distribution>,
}

impl Scatter {
    /// True when no strength is drawn.
    pub fn is_none(&self) -> bool {
        self.compression.is_none() && self.traction.is_none() && self.shear.is_none()
    }
}

/// A distribution of one bond strength \[N\] (docs/theory.md §13.1,
/// eqs. (67)–(70)), written in a scene as a map tagged by `distribution`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(tag = "distribution", rename_all = "snake_case", deny_unknown_fields)]
#[non_exhaustive]
pub enum Distribution {
    /// `F(x) = 1 − exp(−(x/S)^m)` (eq. (67)), as YADE's JCFpm draws bond
    /// sections: mean `S Γ(1 + 1/m)`.
    Weibull {
        /// Scale `S` \[N\], > 0.
        scale: f64,
        /// Weibull modulus `m` > 0; the larger, the narrower.
        modulus: f64,
    },
    /// `ln x` normal, given by the mean `M` and the coefficient of
    /// variation `c` of `x` (eq. (68)).
    Lognormal {
        /// Mean `M` \[N\], > 0.
        mean: f64,
        /// Coefficient of variation `c` > 0.
        cov: f64,
    },
    /// Normal of mean `M` and standard deviation `s`, truncated at zero by
    /// redrawing (eq. (69)), as PFC's parallel bond takes a mean and a
    /// standard deviation.
    Normal {
        /// Mean `M` \[N\], > 0.
        mean: f64,
        /// Standard deviation `s` \[N\], ≥ 0.
        std: f64,
    },
    /// Uniform on `[a, b]` (eq. (70)).
    Uniform {
        /// Lower bound `a` \[N\], ≥ 0.
        min: f64,
        /// Upper bound `b` \[N\], ≥ `a`.
        max: f64,
    },
}

impl Distribution {
    /// The mean of the distribution (of the untruncated normal for
    /// [`Distribution::Normal`]).
    pub fn mean(&self) -> f64 {
        match *self {
            Distribution::Weibull { scale, modulus } => {
                scale * statrs::function::gamma::gamma(1.0 + 1.0 / modulus)
            }
            Distribution::Lognormal { mean, .. } | Distribution::Normal { mean, .. } => mean,
            Distribution::Uniform { min, max } => 0.5 * (min + max),
        }
    }

    /// Check the parameters; `field` is the strength's scene path.
    pub fn validate(&self, field: &str) -> Result<()> {
        let fin = |k: &str, v: f64| finite(&format!("{field}.{k}"), v);
        match *self {
            Distribution::Weibull { scale, modulus } => {
                positive(&format!("{field}.scale"), scale)?;
                fin("modulus", modulus)?;
                if modulus <= 0.0 {
                    return Err(HbondError::invalid(
                        format!("{field}.modulus"),
                        modulus,
                        "a Weibull modulus must be > 0",
                    ));
                }
            }
            Distribution::Lognormal { mean, cov } => {
                positive(&format!("{field}.mean"), mean)?;
                fin("cov", cov)?;
                if cov <= 0.0 {
                    return Err(HbondError::invalid(
                        format!("{field}.cov"),
                        cov,
                        "a coefficient of variation must be > 0 (a fixed strength is a number)",
                    ));
                }
            }
            Distribution::Normal { mean, std } => {
                positive(&format!("{field}.mean"), mean)?;
                fin("std", std)?;
                if std < 0.0 {
                    return Err(HbondError::invalid(
                        format!("{field}.std"),
                        std,
                        "a standard deviation must be ≥ 0",
                    ));
                }
            }
            Distribution::Uniform { min, max } => {
                fin("min", min)?;
                fin("max", max)?;
                if min < 0.0 {
                    return Err(HbondError::invalid(
                        format!("{field}.min"),
                        min,
                        "a strength must be ≥ 0",
                    ));
                }
                if min > max {
                    return Err(HbondError::invalid(
                        format!("{field}.min"),
                        min,
                        format!("must be ≤ max = {max}"),
                    ));
                }
            }
        }
        Ok(())
    }
}

/// One strength as a scene writes it: a number (`null` or `.inf`:
/// infinite) or a distribution.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema), schemars(untagged))]
enum StrengthValue {
    #[cfg_attr(feature = "schema", schemars(with = "Option<f64>"))]
    Fixed(f64),
    Drawn(Distribution),
}

impl Serialize for StrengthValue {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        match self {
            StrengthValue::Fixed(v) => inf_as_null::serialize(v, s),
            StrengthValue::Drawn(d) => d.serialize(s),
        }
    }
}

impl<'de> Deserialize<'de> for StrengthValue {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        struct V;
        impl<'de> serde::de::Visitor<'de> for V {
            type Value = StrengthValue;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a number, null (.inf) or a map {distribution: weibull | lognormal | normal | uniform, ...}")
            }
            fn visit_f64<E: serde::de::Error>(self, v: f64) -> std::result::Result<Self::Value, E> {
                Ok(StrengthValue::Fixed(v))
            }
            fn visit_i64<E: serde::de::Error>(self, v: i64) -> std::result::Result<Self::Value, E> {
                Ok(StrengthValue::Fixed(v as f64))
            }
            fn visit_u64<E: serde::de::Error>(self, v: u64) -> std::result::Result<Self::Value, E> {
                Ok(StrengthValue::Fixed(v as f64))
            }
            fn visit_none<E: serde::de::Error>(self) -> std::result::Result<Self::Value, E> {
                Ok(StrengthValue::Fixed(f64::INFINITY))
            }
            fn visit_unit<E: serde::de::Error>(self) -> std::result::Result<Self::Value, E> {
                Ok(StrengthValue::Fixed(f64::INFINITY))
            }
            fn visit_some<D2: serde::Deserializer<'de>>(
                self,
                d: D2,
            ) -> std::result::Result<Self::Value, D2::Error> {
                d.deserialize_any(V)
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(
                self,
                map: A,
            ) -> std::result::Result<Self::Value, A::Error> {
                Distribution::deserialize(serde::de::value::MapAccessDeserializer::new(map))
                    .map(StrengthValue::Drawn)
            }
        }
        d.deserialize_any(V)
    }
}

/// The scene form of [`Strength`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields, default)]
struct StrengthWire {
    compression: StrengthValue,
    traction: StrengthValue,
    shear: StrengthValue,
}

impl Default for StrengthWire {
    fn default() -> Self {
        Strength::default().into()
    }
}

impl From<Strength> for StrengthWire {
    fn from(s: Strength) -> Self {
        let v = |x: f64, d: Option<Distribution>| match d {
            Some(d) => StrengthValue::Drawn(d),
            None => StrengthValue::Fixed(x),
        };
        StrengthWire {
            compression: v(s.compression, s.scatter.compression),
            traction: v(s.traction, s.scatter.traction),
            shear: v(s.shear, s.scatter.shear),
        }
    }
}

impl From<StrengthWire> for Strength {
    fn from(w: StrengthWire) -> Self {
        let v = |x: StrengthValue| match x {
            StrengthValue::Fixed(v) => (v, None),
            StrengthValue::Drawn(d) => (d.mean(), Some(d)),
        };
        let (compression, c) = v(w.compression);
        let (traction, t) = v(w.traction);
        let (shear, s) = v(w.shear);
        Strength {
            compression,
            traction,
            shear,
            scatter: Scatter {
                compression: c,
                traction: t,
                shear: s,
            },
        }
    }
}

impl Default for Strength {
    /// The paper's strengths: `Rnc = Rnt = 500 kN`, `Rs = 600 kN`.
    fn default() -> Self {
        Strength {
            compression: 5.0e5,
            traction: 5.0e5,
            shear: 6.0e5,
            scatter: Scatter {
                compression: None,
                traction: None,
                shear: None,
            },
        }
    }
}

impl Strength {
    /// No strength limit in any mode: a bond that never fails.
    pub const UNBREAKABLE: Strength = Strength {
        compression: f64::INFINITY,
        traction: f64::INFINITY,
        shear: f64::INFINITY,
        scatter: Scatter {
            compression: None,
            traction: None,
            shear: None,
        },
    };

    /// Fixed strengths `Rnc`, `Rnt`, `Rs` \[N\], without scatter.
    pub const fn fixed(compression: f64, traction: f64, shear: f64) -> Strength {
        Strength {
            compression,
            traction,
            shear,
            scatter: Scatter {
                compression: None,
                traction: None,
                shear: None,
            },
        }
    }
}

/// How the three strengths of one bond are drawn (docs/theory.md §13.1).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(rename_all = "snake_case")]
#[non_exhaustive]
pub enum Correlation {
    /// Each strength from its own uniform quantile (default).
    #[default]
    Independent,
    /// The three from one quantile: a bond that is weak is weak in every mode.
    Same,
}

/// The failure criterion of a bond (docs/theory.md §4.1 and §13.4).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(rename_all = "snake_case")]
#[non_exhaustive]
pub enum Envelope {
    /// The paper's three independent limits `Fn ≥ Rnc`, `Fn ≤ −Rnt`,
    /// `|Ft| ≥ Rs` (eq. (17), default).
    #[default]
    Independent,
    /// The coupled limit `(Fn/Rn)² + (Ft/Rs)² ≥ 1` with `Rn = Rnc` for
    /// `Fn ≥ 0` and `Rn = Rnt` for `Fn < 0` (eq. (73)).
    Elliptic,
}

/// Infinite strengths are written as `null` (`.inf` would not survive
/// JSON); [`StrengthValue`] reads them back from `null`, `.inf` or a number.
mod inf_as_null {
    use serde::Serializer;
    pub fn serialize<S: Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
        if v.is_infinite() && *v > 0.0 {
            s.serialize_none()
        } else {
            s.serialize_f64(*v)
        }
    }
}

/// The solid bond between grains: its stiffness (in series with the two
/// particles, docs/theory.md §3.1, eq. (11)) and its brittle strengths.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields, default)]
pub struct Bond {
    /// Bond stiffness `knb`, `ktb` [N/m].
    pub stiffness: Stiffness,
    /// Strengths `Rnc`, `Rnt`, `Rs` \[N\], fixed or drawn.
    pub strength: Strength,
    /// Whether the three drawn strengths of one bond are independent or
    /// share one quantile (docs/theory.md §13.1).
    pub correlation: Correlation,
    /// Probability in `[0, 1]` that a bond exists (default 1), drawn for
    /// bond 1 and bond 2 of each cell. A missing bond is an unbonded
    /// contact from the start (docs/theory.md §13.2).
    pub fraction: f64,
    /// Seed of the draws (docs/theory.md §13.3).
    pub seed: u64,
    /// The failure criterion: the paper's independent limits or the
    /// elliptic envelope (docs/theory.md §13.4).
    pub envelope: Envelope,
}

impl Bond {
    /// True when the bonds are drawn (a strength distribution or a
    /// fraction below 1): each cell then carries its own strengths.
    pub fn is_random(&self) -> bool {
        !self.strength.scatter.is_none() || self.fraction != 1.0
    }
}

impl Default for Bond {
    /// The paper's bond: the particles' material (`knb = knp = 2e8 N/m`,
    /// `ktb = ktp = 2.4e8 N/m`, docs/paper.md) and its strengths.
    fn default() -> Self {
        Bond {
            stiffness: Stiffness::PAPER,
            strength: Strength::default(),
            correlation: Correlation::Independent,
            fraction: 1.0,
            seed: 0,
            envelope: Envelope::Independent,
        }
    }
}

/// Grain and bond material (docs/theory.md §2.1, §3 and §4).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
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
    /// The bond; `None` (`bond: null` in a scene) for an unbonded specimen.
    /// Left out, it is [`Bond::default`].
    pub bond: Option<Bond>,
}

impl Default for Material {
    /// The paper's calibrated material (docs/paper.md): `r = 1 m`,
    /// `knp = 2e8 N/m`, `ktp = 1.2 knp`, `φ = 30°`, `g = 1`, bonded by
    /// [`Bond::default`].
    fn default() -> Self {
        Material {
            radius: 1.0,
            particle_stiffness: Stiffness::PAPER,
            friction_angle_deg: 30.0,
            rotation_constraint: true,
            bond: Some(Bond::default()),
        }
    }
}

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

/// The right-hand side of one [`Constraint`] row over one step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Rhs {
    /// A kinematic row (no stress term): `Σ b δε = increment` over the
    /// step. On a row with a stress term: `Σ a σ + Σ b ε` changes by
    /// `increment` over the step.
    Increment(f64),
    /// A row with a stress term: `Σ a σ + Σ b ε = c` at the end of the
    /// step. `c` goes from `begin` to `end` over the step (eq. (50)); a cut
    /// step splits it at the midpoint. On a kinematic row: `Σ b ε = end`.
    Target {
        /// `c` at the start of the step.
        begin: f64,
        /// `c` at its end.
        end: f64,
    },
}

/// One linear constraint row of a step (docs/theory.md §9.4, eqs.
/// (52)–(53)): `Σ aᵢ σᵢ + Σ bᵢ εᵢ = c`, over the components 11, 22, 12.
///
/// A step has three rows. Strain control of a component (`b = e_j`, an
/// [`Rhs::Increment`]), stress control (`a = e_j`, an [`Rhs::Target`]),
/// the proportional path `δε22 = λ δε11` (two strain rows), the isochoric
/// `δε11 + δε22 = 0` and a constant `p` (`a = (½, ½, 0)`) are all rows.
/// The driver eliminates the kinematic rows (those without a stress term)
/// and solves the others by Newton with the macro tangent.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Constraint {
    /// The stress coefficients `a` (11, 22, 12).
    pub stress: [f64; 3],
    /// The strain coefficients `b` (11, 22, 12).
    pub strain: [f64; 3],
    /// The right-hand side `c`.
    pub rhs: Rhs,
}

const COMPONENTS: [&str; 3] = ["11", "22", "12"];

impl Constraint {
    /// Strain control of component `j`: `δεj = increment` over the step.
    pub fn strain(j: usize, increment: f64) -> Constraint {
        let mut b = [0.0; 3];
        b[j] = 1.0;
        Constraint {
            stress: [0.0; 3],
            strain: b,
            rhs: Rhs::Increment(increment),
        }
    }

    /// Stress control of component `j`: `σj` from `begin` to `end` over the step.
    pub fn stress(j: usize, begin: f64, end: f64) -> Constraint {
        let mut a = [0.0; 3];
        a[j] = 1.0;
        Constraint {
            stress: a,
            strain: [0.0; 3],
            rhs: Rhs::Target { begin, end },
        }
    }

    /// True for a row without a stress term.
    pub fn is_kinematic(&self) -> bool {
        self.stress == [0.0; 3]
    }

    /// The row over the first or the second half of its step: a strain
    /// increment halved, a target split at its midpoint.
    pub fn half(&self, second: bool) -> Constraint {
        let rhs = match self.rhs {
            Rhs::Increment(g) => Rhs::Increment(g * 0.5),
            Rhs::Target { begin, end } => {
                let mid = 0.5 * (begin + end);
                if second {
                    Rhs::Target { begin: mid, end }
                } else {
                    Rhs::Target { begin, end: mid }
                }
            }
        };
        Constraint { rhs, ..*self }
    }

    /// The row of a relaxation (docs/theory.md §9.5): kinematic rows
    /// frozen (no increment), targets kept.
    pub fn frozen(&self) -> Constraint {
        match self.rhs {
            Rhs::Increment(_) => Constraint {
                rhs: Rhs::Increment(0.0),
                ..*self
            },
            Rhs::Target { .. } => *self,
        }
    }

    /// The controlled quantity, for messages: `sigma22`, `p`, or the
    /// combination (`sigma11 - sigma22`, `sigma11 + 100000000 eps11`).
    pub fn label(&self) -> String {
        let unit = |v: &[f64; 3]| {
            let nz: Vec<usize> = (0..3).filter(|&i| v[i] != 0.0).collect();
            (nz.len() == 1 && v[nz[0]] == 1.0).then(|| nz[0])
        };
        if self.strain == [0.0; 3] {
            if let Some(j) = unit(&self.stress) {
                return format!("sigma{}", COMPONENTS[j]);
            }
            if self.stress == [0.5, 0.5, 0.0] {
                return "p".into();
            }
        }
        if self.stress == [0.0; 3] {
            if let Some(j) = unit(&self.strain) {
                return format!("eps{}", COMPONENTS[j]);
            }
        }
        let mut out = String::new();
        for (name, v) in [("sigma", &self.stress), ("eps", &self.strain)] {
            for (j, c) in v.iter().enumerate() {
                if *c == 0.0 {
                    continue;
                }
                let sign = match (out.is_empty(), *c < 0.0) {
                    (true, false) => "",
                    (true, true) => "-",
                    (false, false) => " + ",
                    (false, true) => " - ",
                };
                let size = c.abs();
                let factor = if size == 1.0 {
                    String::new()
                } else {
                    format!("{size} ")
                };
                out.push_str(&format!("{sign}{factor}{name}{}", COMPONENTS[j]));
            }
        }
        out
    }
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

    /// The three constraint rows of step `k` (1-based) of the stage,
    /// resolved against the stress `start` at the start of the stage
    /// (docs/theory.md §9.3–9.4). A stress target is ramped by eq. (50);
    /// a strain is added in equal increments.
    pub fn constraints(&self, k: usize, start: [f64; 3]) -> [Constraint; 3] {
        let steps = self.steps().max(1);
        let n = steps as f64;
        let t0 = k as f64 - 1.0;
        let ramp = |j: usize, end: f64| {
            Constraint::stress(
                j,
                start[j] + (end - start[j]) * t0 / steps as f64,
                start[j] + (end - start[j]) * k as f64 / steps as f64,
            )
        };
        let no_shear = Constraint::strain(2, 0.0);
        match self {
            Stage::Isotropic { pressure, .. } => [ramp(0, *pressure), ramp(1, *pressure), no_shear],
            Stage::Biaxial {
                lateral_stress,
                axial_strain,
                ..
            } => [
                Constraint::strain(0, axial_strain / n),
                ramp(1, *lateral_stress),
                no_shear,
            ],
            Stage::Proportional {
                lambda,
                axial_strain,
                ..
            } => [
                Constraint::strain(0, axial_strain / n),
                Constraint::strain(1, lambda * axial_strain / n),
                no_shear,
            ],
            Stage::General { e11, e22, e12, .. } => {
                let c = |j: usize, comp: &Option<Component>| match comp {
                    None => Constraint::strain(j, 0.0),
                    Some(Component::Strain(e)) => Constraint::strain(j, e / n),
                    Some(Component::Stress(s)) => ramp(j, *s),
                };
                [c(0, e11), c(1, e22), c(2, e12)]
            }
            Stage::Cyclic {
                control,
                lateral,
                steps_per_cycle,
                ..
            } => {
                let quarter = (steps_per_cycle / 4).max(1);
                let q = quarter as f64;
                // Position in the cycle: 1 ..= steps_per_cycle.
                let i = (k.max(1) - 1) % (4 * quarter) + 1;
                let axial = match (control.e11, control.s11) {
                    (Some(Amplitude { amplitude }), _) => {
                        let rising = i <= quarter || i > 3 * quarter;
                        Constraint::strain(
                            0,
                            if rising {
                                amplitude / q
                            } else {
                                -amplitude / q
                            },
                        )
                    }
                    (None, Some(Amplitude { amplitude })) => {
                        // The wave's fraction of A after position i: exactly
                        // 0 at the end of a cycle, so each cycle starts
                        // from the same target.
                        let w = |i: usize| {
                            let i = i as f64;
                            if i <= q {
                                i / q
                            } else if i <= 3.0 * q {
                                (2.0 * q - i) / q
                            } else {
                                (i - 4.0 * q) / q
                            }
                        };
                        Constraint::stress(
                            0,
                            start[0] + amplitude * w(i - 1),
                            start[0] + amplitude * w(i),
                        )
                    }
                    (None, None) => Constraint::strain(0, 0.0),
                };
                let side = match lateral {
                    Lateral::Stress => Constraint::stress(1, start[1], start[1]),
                    Lateral::Isochoric => Constraint {
                        stress: [0.0; 3],
                        strain: [1.0, 1.0, 0.0],
                        rhs: Rhs::Increment(0.0),
                    },
                };
                [axial, side, no_shear]
            }
            Stage::ConstantP { axial_strain, .. } => {
                let p = 0.5 * (start[0] + start[1]);
                [
                    Constraint::strain(0, axial_strain / n),
                    Constraint {
                        stress: [0.5, 0.5, 0.0],
                        strain: [0.0; 3],
                        rhs: Rhs::Target { begin: p, end: p },
                    },
                    no_shear,
                ]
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
                "a stage needs at least 1 step",
            ));
        }
        if self.steps() > MAX_STEPS_PER_STAGE {
            return Err(HbondError::invalid(
                format!("{path}.steps"),
                self.steps(),
                format!(
                    "at most {MAX_STEPS_PER_STAGE} steps per stage (10⁸, hours of computing and gigabytes of output); split the path into stages, or take larger steps"
                ),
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
    let (key, amplitude) =
        match (control.e11, control.s11) {
            (Some(a), None) => ("e11", a.amplitude),
            (None, Some(a)) => ("s11", a.amplitude),
            (given, _) => return Err(HbondError::invalid(
                format!("{path}.control"),
                if given.is_some() { "e11 and s11" } else { "{}" },
                "a cyclic stage drives exactly one component: `{e11: {amplitude: A}}` (strain) \
                 or `{s11: {amplitude: A}}` (stress)",
            )),
        };
    let field = format!("{path}.control.{key}.amplitude");
    finite(&field, amplitude)?;
    if amplitude <= 0.0 {
        return Err(HbondError::invalid(
            field,
            amplitude,
            "must be > 0: each cycle goes from the start up to start + A, down to start − A and back",
        ));
    }
    if key == "e11" {
        strain_range(&field, amplitude)?;
    }
    if cycles == 0 {
        return Err(HbondError::invalid(
            format!("{path}.cycles"),
            0,
            "a cyclic stage needs at least 1 cycle",
        ));
    }
    if steps_per_cycle == 0 || steps_per_cycle % 4 != 0 {
        return Err(HbondError::invalid(
            format!("{path}.steps_per_cycle"),
            steps_per_cycle,
            "must be a positive multiple of 4: a cycle is four quarter cycles of equal steps",
        ));
    }
    match cycles.checked_mul(steps_per_cycle) {
        Some(n) if n <= MAX_STEPS_PER_STAGE => Ok(()),
        _ => Err(HbondError::invalid(
            format!("{path}.cycles"),
            cycles,
            format!(
                "cycles × steps_per_cycle must be at most {MAX_STEPS_PER_STAGE} steps per stage; split the path into stages"
            ),
        )),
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
            let sc = &b.strength.scatter;
            for (k, d) in [
                ("compression", sc.compression),
                ("traction", sc.traction),
                ("shear", sc.shear),
            ] {
                if let Some(d) = d {
                    d.validate(&format!("material.bond.strength.{k}"))?;
                }
            }
            if !(0.0..=1.0).contains(&b.fraction) {
                return Err(HbondError::invalid(
                    "material.bond.fraction",
                    b.fraction,
                    "a probability that a bond exists must lie in [0, 1]",
                ));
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
        if self.cells_per_direction == 0 {
            return Err(HbondError::invalid(
                "fabric.cells_per_direction",
                0,
                "each orientation needs at least 1 cell",
            ));
        }
        if self.cells_per_direction > 1 << 16 {
            return Err(HbondError::invalid(
                "fabric.cells_per_direction",
                self.cells_per_direction,
                "at most 65536 cells per orientation",
            ));
        }
        if self.directions.saturating_mul(self.cells_per_direction) > 1 << 24 {
            return Err(HbondError::invalid(
                "fabric.cells_per_direction",
                self.cells_per_direction,
                format!(
                    "directions × cells_per_direction = {} × {} exceeds 16777216 cells",
                    self.directions, self.cells_per_direction
                ),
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
                "controls a stress that cannot be reached: the material carries no tension \
                 (no bond, or a bond of zero tensile strength), so σ11 + σ22 ≥ 0 in every state",
            ));
        }
    }
    Ok(())
}
