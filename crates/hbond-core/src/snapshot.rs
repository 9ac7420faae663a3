//! [`Model`] and [`Points`] to bytes and back: the committed state, saved
//! and restored (the MGIS contract's "states can be saved").
//!
//! # Format
//!
//! ```text
//! offset  size  field
//!      0     8  magic  b"HBONDSNP"
//!      8     1  kind   b'M' (a Model) or b'P' (Points)
//!      9     2  format version, u16 little-endian (FORMAT_VERSION)
//!     11     8  payload length, u64 little-endian
//!     19     8  FNV-1a 64 of bytes 0..19 and of the payload, u64 little-endian
//!     27     …  payload: postcard (serde)
//! ```
//!
//! The payload is [postcard](https://docs.rs/postcard): a compact,
//! documented, stable wire format (varint integers, raw IEEE floats, so
//! every `f64` comes back bit for bit, NaN and infinities included) whose
//! decoder returns an error on malformed input instead of panicking. The
//! checksum catches what a decoder cannot: a flipped bit in a float. After
//! decoding, the parameters are validated as [`Model::new`] validates them
//! and every array length is checked against the fabric, so bytes that are
//! truncated, garbled, of another kind or of another version give a
//! [`SnapshotError`], never a panic or a wrong state.
//!
//! A snapshot holds the committed state (`s0`) only: a pending trial is not
//! saved. Restoring it and continuing gives the results of a run never
//! saved, bit for bit.
//!
//! ```
//! use hbond_core::params::{Fabric, Material, Numerics};
//! use hbond_core::Model;
//!
//! let fabric = Fabric { directions: 30, ..Fabric::default() };
//! let mut m = Model::new(Material::default(), fabric, Numerics::default())?;
//! m.strain_increment([1e-4, 0.0, 0.0])?;
//! let bytes = m.to_bytes();
//! let mut again = Model::from_bytes(&bytes).expect("a fresh snapshot");
//! assert_eq!(again.strain_increment([1e-4, 0.0, 0.0])?, m.strain_increment([1e-4, 0.0, 0.0])?);
//! assert!(Model::from_bytes(&bytes[..bytes.len() - 1]).is_err());
//! # Ok::<(), hbond_core::HbondError>(())
//! ```

use crate::cell_arrays::CellArrays;
use crate::error::HbondError;
use crate::model::Matrix3;
use crate::params::{
    Anisotropy, Bond, CellVolume, Correlation, Distribution, Envelope, Fabric, Material, Numerics,
    Scatter, Stiffness, Strength,
};
use crate::points::Points;
use crate::record::FailureEvent;
use crate::Model;
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// The first eight bytes of every snapshot.
pub const MAGIC: [u8; 8] = *b"HBONDSNP";

/// The format version this build writes and reads.
pub const FORMAT_VERSION: u16 = 2;

/// Bytes before the payload.
pub const HEADER_LEN: usize = 27;

/// Why bytes are not a snapshot that can be restored.
#[derive(Clone, Debug, PartialEq, Error)]
#[non_exhaustive]
pub enum SnapshotError {
    /// Fewer bytes than the header, or than the header announces: the
    /// snapshot was cut (an interrupted write, a short read).
    #[error("truncated hbond snapshot: {got} bytes, {expected} expected")]
    Truncated {
        /// Bytes the header (or the header itself) needs.
        expected: usize,
        /// Bytes given.
        got: usize,
    },
    /// More bytes than the header announces.
    #[error("hbond snapshot followed by {0} unexpected bytes")]
    TrailingBytes(usize),
    /// The bytes do not start with [`MAGIC`]: not an hbond snapshot.
    #[error("not an hbond snapshot (the bytes do not start with \"HBONDSNP\")")]
    BadMagic,
    /// A snapshot of another kind: a `Model` given where `Points` are
    /// expected, or the reverse.
    #[error("an hbond snapshot of {found}, expected one of {expected}")]
    WrongKind {
        /// What the caller asked for (`a Model`, `material points`).
        expected: &'static str,
        /// What the bytes hold.
        found: String,
    },
    /// A format version this build does not read (written by another
    /// version of hbond).
    #[error("hbond snapshot format version {found}, this build reads version {supported}")]
    UnsupportedVersion {
        /// The version in the bytes.
        found: u16,
        /// [`FORMAT_VERSION`].
        supported: u16,
    },
    /// The checksum does not match: the bytes were garbled.
    #[error("corrupted hbond snapshot: checksum mismatch")]
    Checksum,
    /// The payload does not decode.
    #[error("corrupted hbond snapshot: {0}")]
    Decode(String),
    /// The payload decodes to a state that is not valid (parameters out of
    /// range, arrays of the wrong length, non-finite strain).
    #[error("invalid hbond snapshot: {0}")]
    Invalid(String),
}

impl From<HbondError> for SnapshotError {
    fn from(e: HbondError) -> Self {
        SnapshotError::Invalid(e.to_string())
    }
}

/// FNV-1a, 64 bits.
fn fnv1a(parts: &[&[u8]]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for p in parts {
        for b in *p {
            h ^= u64::from(*b);
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
    h
}

fn kind_name(k: u8) -> String {
    match k {
        b'M' => "a Model".into(),
        b'P' => "material points".into(),
        b'C' => "a run checkpoint".into(),
        k => format!("unknown kind {k:#04x}"),
    }
}

/// Frame a payload.
fn frame(kind: u8, payload: &[u8]) -> Vec<u8> {
    let mut out = Vec::with_capacity(HEADER_LEN + payload.len());
    out.extend_from_slice(&MAGIC);
    out.push(kind);
    out.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
    out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    let sum = fnv1a(&[&out[..19], payload]);
    out.extend_from_slice(&sum.to_le_bytes());
    out.extend_from_slice(payload);
    out
}

/// Check the header and the checksum; the payload.
fn unframe(bytes: &[u8], kind: u8) -> Result<&[u8], SnapshotError> {
    if bytes.len() < MAGIC.len() || bytes[..MAGIC.len()] != MAGIC {
        if bytes.len() < MAGIC.len() && MAGIC.starts_with(bytes) {
            return Err(SnapshotError::Truncated {
                expected: HEADER_LEN,
                got: bytes.len(),
            });
        }
        return Err(SnapshotError::BadMagic);
    }
    if bytes.len() < HEADER_LEN {
        return Err(SnapshotError::Truncated {
            expected: HEADER_LEN,
            got: bytes.len(),
        });
    }
    let version = u16::from_le_bytes([bytes[9], bytes[10]]);
    if version != FORMAT_VERSION {
        return Err(SnapshotError::UnsupportedVersion {
            found: version,
            supported: FORMAT_VERSION,
        });
    }
    let mut len8 = [0u8; 8];
    len8.copy_from_slice(&bytes[11..19]);
    let len = u64::from_le_bytes(len8);
    let have = (bytes.len() - HEADER_LEN) as u64;
    if len > have {
        return Err(SnapshotError::Truncated {
            expected: usize::try_from(len).map_or(usize::MAX, |l| l.saturating_add(HEADER_LEN)),
            got: bytes.len(),
        });
    }
    if len < have {
        return Err(SnapshotError::TrailingBytes((have - len) as usize));
    }
    let mut sum8 = [0u8; 8];
    sum8.copy_from_slice(&bytes[19..27]);
    let payload = &bytes[HEADER_LEN..];
    if u64::from_le_bytes(sum8) != fnv1a(&[&bytes[..19], payload]) {
        return Err(SnapshotError::Checksum);
    }
    if bytes[8] != kind {
        return Err(SnapshotError::WrongKind {
            expected: match kind {
                b'M' => "a Model",
                b'P' => "material points",
                _ => "a run checkpoint",
            },
            found: kind_name(bytes[8]),
        });
    }
    Ok(payload)
}

/// Any serializable state in the snapshot frame (the header above, with
/// kind `b'C'`, "a run checkpoint"): how `hbond-io` saves a run's
/// checkpoint around the [`Model`] bytes, with the same checks on reading.
pub fn seal_checkpoint<T: Serialize>(state: &T) -> Vec<u8> {
    let payload =
        postcard::to_allocvec(state).expect("serializing plain data into a Vec cannot fail");
    frame(b'C', &payload)
}

/// The state of [`seal_checkpoint`] back; truncated, garbled, wrong-kind or
/// wrong-version bytes give a [`SnapshotError`].
pub fn open_checkpoint<T: serde::de::DeserializeOwned>(bytes: &[u8]) -> Result<T, SnapshotError> {
    decode(unframe(bytes, b'C')?)
}

fn decode<'a, T: Deserialize<'a>>(payload: &'a [u8]) -> Result<T, SnapshotError> {
    let (v, rest) =
        postcard::take_from_bytes(payload).map_err(|e| SnapshotError::Decode(e.to_string()))?;
    if !rest.is_empty() {
        return Err(SnapshotError::Decode(format!(
            "{} bytes left after the state",
            rest.len()
        )));
    }
    Ok(v)
}

/// A bond: stiffness (normal, tangential), strengths (compression,
/// traction, shear) and the draws (docs/theory.md §13).
type BondRepr = ((f64, f64), (f64, f64, f64), DrawsRepr);

/// A distribution as (kind, first, second parameter): 0 Weibull (scale,
/// modulus), 1 lognormal (mean, cov), 2 normal (mean, std), 3 uniform
/// (min, max).
type DistRepr = (u8, f64, f64);

/// The drawn part of a bond: the three distributions, the correlation
/// (0 independent, 1 same), the fraction, the seed and the envelope (0
/// independent, 1 elliptic).
type DrawsRepr = ([Option<DistRepr>; 3], u8, f64, u64, u8);

fn dist_repr(d: Option<Distribution>) -> Option<DistRepr> {
    d.map(|d| match d {
        Distribution::Weibull { scale, modulus } => (0, scale, modulus),
        Distribution::Lognormal { mean, cov } => (1, mean, cov),
        Distribution::Normal { mean, std } => (2, mean, std),
        Distribution::Uniform { min, max } => (3, min, max),
    })
}

fn dist_of(r: Option<DistRepr>) -> Option<Distribution> {
    r.map(|(k, a, b)| match k {
        0 => Distribution::Weibull {
            scale: a,
            modulus: b,
        },
        1 => Distribution::Lognormal { mean: a, cov: b },
        2 => Distribution::Normal { mean: a, std: b },
        // An unknown kind is refused by validation (a uniform of NaN).
        3 => Distribution::Uniform { min: a, max: b },
        _ => Distribution::Uniform {
            min: f64::NAN,
            max: f64::NAN,
        },
    })
}

/// [`Fabric`] as the snapshot stores it: every field, always (its own serde
/// form leaves defaults out of a scene).
#[derive(Serialize, Deserialize)]
struct FabricRepr {
    opening_angle_deg: f64,
    directions: u64,
    anisotropy: Anisotropy,
    cell_volume: CellVolume,
    cells_per_direction: u64,
}

impl From<&Fabric> for FabricRepr {
    fn from(f: &Fabric) -> Self {
        FabricRepr {
            opening_angle_deg: f.opening_angle_deg,
            directions: f.directions as u64,
            anisotropy: f.anisotropy,
            cell_volume: f.cell_volume,
            cells_per_direction: f.cells_per_direction as u64,
        }
    }
}

impl From<FabricRepr> for Fabric {
    fn from(r: FabricRepr) -> Self {
        Fabric {
            opening_angle_deg: r.opening_angle_deg,
            directions: usize::try_from(r.directions).unwrap_or(usize::MAX),
            anisotropy: r.anisotropy,
            cell_volume: r.cell_volume,
            cells_per_direction: usize::try_from(r.cells_per_direction).unwrap_or(usize::MAX),
        }
    }
}

/// [`Material`] in a form a non-self-describing format round-trips (its own
/// serde form writes an infinite strength as `null`, for JSON and YAML).
#[derive(Serialize, Deserialize)]
struct MaterialRepr {
    radius: f64,
    particle_stiffness: (f64, f64),
    friction_angle_deg: f64,
    rotation_constraint: bool,
    bond: Option<BondRepr>,
}

impl From<&Material> for MaterialRepr {
    fn from(m: &Material) -> Self {
        MaterialRepr {
            radius: m.radius,
            particle_stiffness: (m.particle_stiffness.normal, m.particle_stiffness.tangential),
            friction_angle_deg: m.friction_angle_deg,
            rotation_constraint: m.rotation_constraint,
            bond: m.bond.map(|b| {
                (
                    (b.stiffness.normal, b.stiffness.tangential),
                    (
                        b.strength.compression,
                        b.strength.traction,
                        b.strength.shear,
                    ),
                    (
                        [
                            dist_repr(b.strength.scatter.compression),
                            dist_repr(b.strength.scatter.traction),
                            dist_repr(b.strength.scatter.shear),
                        ],
                        match b.correlation {
                            Correlation::Independent => 0,
                            Correlation::Same => 1,
                        },
                        b.fraction,
                        b.seed,
                        match b.envelope {
                            Envelope::Independent => 0,
                            Envelope::Elliptic => 1,
                        },
                    ),
                )
            }),
        }
    }
}

impl From<MaterialRepr> for Material {
    fn from(r: MaterialRepr) -> Self {
        Material {
            radius: r.radius,
            particle_stiffness: Stiffness {
                normal: r.particle_stiffness.0,
                tangential: r.particle_stiffness.1,
            },
            friction_angle_deg: r.friction_angle_deg,
            rotation_constraint: r.rotation_constraint,
            bond: r.bond.map(
                |((kn, kt), (c, t, s), (d, corr, fraction, seed, env))| Bond {
                    stiffness: Stiffness {
                        normal: kn,
                        tangential: kt,
                    },
                    strength: Strength {
                        compression: c,
                        traction: t,
                        shear: s,
                        scatter: Scatter {
                            compression: dist_of(d[0]),
                            traction: dist_of(d[1]),
                            shear: dist_of(d[2]),
                        },
                    },
                    correlation: if corr == 0 {
                        Correlation::Independent
                    } else {
                        Correlation::Same
                    },
                    // An unknown fraction code is refused by validation.
                    fraction: if corr > 1 { f64::NAN } else { fraction },
                    seed,
                    envelope: if env == 0 {
                        Envelope::Independent
                    } else {
                        Envelope::Elliptic
                    },
                },
            ),
        }
    }
}

#[derive(Serialize, Deserialize)]
struct ModelRepr {
    material: MaterialRepr,
    fabric: FabricRepr,
    numerics: Numerics,
    mirrored: bool,
    cells: CellArrays,
    strain: [f64; 3],
    stress: [f64; 3],
    tangent: Option<Matrix3>,
    failures: Vec<FailureEvent>,
    label: (u64, u64),
    cell_updates: u64,
}

#[derive(Serialize, Deserialize)]
struct PointRepr {
    strength_factor: f64,
    cells: CellArrays,
    strain: [f64; 3],
    stress: [f64; 3],
}

#[derive(Serialize, Deserialize)]
struct PointsRepr {
    material: MaterialRepr,
    fabric: FabricRepr,
    numerics: Numerics,
    points: Vec<PointRepr>,
}

/// Every array of `a` has `n` cells.
fn check_cells(a: &CellArrays, n: usize, what: &str) -> Result<(), SnapshotError> {
    let lens = [
        a.d1.len(),
        a.d2.len(),
        a.alpha.len(),
        a.sa.len(),
        a.ca.len(),
        a.fn1.len(),
        a.ft1.len(),
        a.fn2.len(),
        a.d0_1.len(),
        a.d0_2.len(),
        a.c1.len(),
        a.c2.len(),
        a.collapsed.len(),
        a.failed1.len(),
        a.failed2.len(),
        a.fails.len(),
    ];
    if lens.iter().any(|&l| l != n) {
        return Err(SnapshotError::Invalid(format!(
            "{what}: cell arrays of lengths {lens:?}, the fabric has {n} cells"
        )));
    }
    Ok(())
}

fn check_finite(v: &[f64], what: &str) -> Result<(), SnapshotError> {
    if v.iter().any(|x| !x.is_finite()) {
        return Err(SnapshotError::Invalid(format!(
            "{what} is not finite: {v:?}"
        )));
    }
    Ok(())
}

fn usize_of(x: u64, what: &str) -> Result<usize, SnapshotError> {
    usize::try_from(x).map_err(|_| SnapshotError::Invalid(format!("{what} {x} is too large")))
}

impl Model {
    /// The committed state as bytes (module [`crate::snapshot`]): the
    /// parameters, the cells, strain, stress, the failure log and the cell
    /// update count. A pending trial is not saved.
    pub fn to_bytes(&self) -> Vec<u8> {
        let (tangent, label) = self.snapshot_extra();
        let repr = ModelRepr {
            material: self.material().into(),
            fabric: self.fabric().into(),
            numerics: self.numerics().clone(),
            mirrored: self.orientations().mirrored,
            cells: self.cell_arrays().clone(),
            strain: self.strain(),
            stress: self.stress(),
            tangent,
            failures: self.failures().to_vec(),
            label: (label.0 as u64, label.1 as u64),
            cell_updates: self.cell_updates(),
        };
        let payload =
            postcard::to_allocvec(&repr).expect("serializing plain data into a Vec cannot fail");
        frame(b'M', &payload)
    }

    /// A model from [`Model::to_bytes`]. Truncated, garbled, wrong-kind or
    /// wrong-version bytes give a [`SnapshotError`].
    pub fn from_bytes(bytes: &[u8]) -> Result<Model, SnapshotError> {
        let r: ModelRepr = decode(unframe(bytes, b'M')?)?;
        check_finite(&r.strain, "the strain")?;
        let label = (usize_of(r.label.0, "stage")?, usize_of(r.label.1, "step")?);
        let n = r.cells.d1.len();
        check_cells(&r.cells, n, "the model")?;
        Ok(Model::restore(
            r.material.into(),
            r.fabric.into(),
            r.numerics,
            r.mirrored,
            r.cells,
            r.strain,
            r.stress,
            r.tangent,
            r.failures,
            label,
            r.cell_updates,
        )?)
    }
}

impl Points {
    /// The committed state of every point as bytes (module
    /// [`crate::snapshot`]): the parameters, and each point's strength
    /// factor, cells, strain and stress. A pending trial is not saved.
    pub fn to_bytes(&self) -> Vec<u8> {
        let repr = PointsRepr {
            material: (&self.material).into(),
            fabric: (&self.fabric).into(),
            numerics: self.numerics.clone(),
            points: self
                .points
                .iter()
                .map(|p| PointRepr {
                    strength_factor: p.factor,
                    cells: p.state.clone(),
                    strain: p.strain,
                    stress: p.stress,
                })
                .collect(),
        };
        let payload =
            postcard::to_allocvec(&repr).expect("serializing plain data into a Vec cannot fail");
        frame(b'P', &payload)
    }

    /// Points from [`Points::to_bytes`]. Truncated, garbled, wrong-kind or
    /// wrong-version bytes give a [`SnapshotError`].
    pub fn from_bytes(bytes: &[u8]) -> Result<Points, SnapshotError> {
        let r: PointsRepr = decode(unframe(bytes, b'P')?)?;
        let mut base = Points::new(r.material.into(), r.fabric.into(), r.numerics, 0)?;
        let n = base.cells_per_point();
        for (i, p) in r.points.into_iter().enumerate() {
            check_cells(&p.cells, n, &format!("point {i}"))?;
            check_finite(&p.strain, &format!("the strain of point {i}"))?;
            if !(p.strength_factor.is_finite() && p.strength_factor > 0.0) {
                return Err(SnapshotError::Invalid(format!(
                    "the strength factor of point {i} is {}",
                    p.strength_factor
                )));
            }
            base.push_point(p.strength_factor, p.cells, p.strain, p.stress);
        }
        Ok(base)
    }
}
