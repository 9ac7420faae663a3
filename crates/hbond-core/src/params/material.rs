//! The grains and the bond: stiffnesses, strengths and their scatter, the
//! failure envelope (docs/theory.md §2.1, §3, §4 and §13), with
//! [`Material::validate`].

use super::{finite, positive};
use crate::error::{HbondError, Reason, Result};
use serde::{Deserialize, Serialize};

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
                        Reason::OutOfRange("a Weibull modulus must be > 0".into()),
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
                        Reason::OutOfRange(
                            "a coefficient of variation must be > 0 (a fixed strength is a number)"
                                .into(),
                        ),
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
                        Reason::OutOfRange("a standard deviation must be ≥ 0".into()),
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
                        Reason::OutOfRange("a strength must be ≥ 0".into()),
                    ));
                }
                if min > max {
                    return Err(HbondError::invalid(
                        format!("{field}.min"),
                        min,
                        Reason::Inconsistent(format!("must be ≤ max = {max}")),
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
                Reason::OutOfRange("must lie in the open range (0°, 90°)".into()),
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
                        Reason::OutOfRange("must be a number ≥ 0 (or .inf)".into()),
                    ));
                }
                if v < 0.0 {
                    return Err(HbondError::invalid(
                        field,
                        v,
                        Reason::OutOfRange("must be ≥ 0 (a magnitude; .inf or omitted for a bond that never fails this way)".into()),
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
                    Reason::OutOfRange(
                        "a probability that a bond exists must lie in [0, 1]".into(),
                    ),
                ));
            }
        }
        Ok(())
    }
}
