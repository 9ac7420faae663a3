//! Bond strength scatter and partial cementation: the per-cell draws
//! (docs/theory.md §13, eqs. (67)–(72)).
//!
//! Every draw is a pure function of `(seed, orientation, replica, bond,
//! stream, redraw)`: a keyed hash ([`key_uniform`], a chain of splitmix64
//! finalizers) gives a uniform quantile `u ∈ (0, 1)`, and the inverse CDF of
//! the strength's [`Distribution`] turns it into a strength (eqs.
//! (67)–(70)). No generator state is carried from one cell to the next, so
//! the draws do not depend on the number of threads, the order of
//! evaluation or the mirror reduction.
//!
//! The orientation key is the mirror base `min(i, N − i)` when the fabric
//! is mirror-symmetric (docs/theory.md §7.2): the cells at `θ` and `π − θ`
//! draw identically, so the mirror reduction (eq. (38)) stays exact with
//! scatter, and a run gives the same numbers with `numerics.symmetry:
//! auto` and `off`.
//!
//! Streams: 0, 1, 2 for the compressive, tensile and shear strengths
//! (with `correlation: same` all three use stream 0), 3 for whether the
//! bond exists (eq. (71)). A normal strength is truncated at zero by
//! redrawing: the `redraw` counter of the key goes 0, 1, 2, … until the
//! value is ≥ 0 (eq. (69)).
//!
//! The normal CDF and its inverse are statrs' `erfc` and `erfc_inv`.

use crate::kernel::Limits;
use crate::params::{Bond, Correlation, Distribution};

/// The splitmix64 finalizer: a bijection of `u64` with full avalanche.
#[inline]
fn mix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The stream of the compressive strength.
pub const STREAM_COMPRESSION: u8 = 0;
/// The stream of the tensile strength.
pub const STREAM_TRACTION: u8 = 1;
/// The stream of the shear strength.
pub const STREAM_SHEAR: u8 = 2;
/// The stream of the bond's existence.
pub const STREAM_EXISTS: u8 = 3;

/// The most redraws of a truncated normal before the inverse CDF of the
/// truncated distribution takes over (never reached in practice: the mean
/// is positive, so each draw is accepted with probability ≥ 1/2).
const MAX_REDRAWS: u32 = 200;

/// A uniform quantile in the open interval (0, 1), a pure function of its
/// key (docs/theory.md §13.3): `seed`, the orientation key,
/// the replica, the bond (1 or 2), the stream and the redraw counter.
#[inline]
pub fn key_uniform(
    seed: u64,
    orientation: u64,
    replica: u64,
    bond: u8,
    stream: u8,
    redraw: u32,
) -> f64 {
    let mut h = mix(seed);
    h = mix(h ^ orientation);
    h = mix(h ^ replica);
    h = mix(h ^ (u64::from(bond) | (u64::from(stream) << 8) | (u64::from(redraw) << 16)));
    ((h >> 11) as f64 + 0.5) * (1.0 / (1u64 << 53) as f64)
}

/// The standard normal CDF `Φ(z)`.
#[inline]
pub fn normal_cdf(z: f64) -> f64 {
    0.5 * statrs::function::erf::erfc(-z * std::f64::consts::FRAC_1_SQRT_2)
}

/// The inverse standard normal CDF `Φ⁻¹(p) = −√2 erfc⁻¹(2p)` for
/// `p ∈ (0, 1)` (statrs' `erfc_inv`); `∓∞` at 0 and 1.
pub fn normal_quantile(p: f64) -> f64 {
    if p <= 0.0 {
        return f64::NEG_INFINITY;
    }
    if p >= 1.0 {
        return f64::INFINITY;
    }
    -std::f64::consts::SQRT_2 * statrs::function::erf::erfc_inv(2.0 * p)
}

impl Distribution {
    /// The untruncated inverse CDF at `u ∈ (0, 1)` (eqs. (67)–(70)).
    pub fn quantile(&self, u: f64) -> f64 {
        match *self {
            Distribution::Weibull { scale, modulus } => scale * (-(-u).ln_1p()).powf(1.0 / modulus),
            Distribution::Lognormal { mean, cov } => {
                let s2 = (cov * cov).ln_1p();
                (mean.ln() - 0.5 * s2 + s2.sqrt() * normal_quantile(u)).exp()
            }
            Distribution::Normal { mean, std } => mean + std * normal_quantile(u),
            Distribution::Uniform { min, max } => min + u * (max - min),
        }
    }

    /// The CDF of the drawn strength, the normal's truncation at zero
    /// included.
    pub fn cdf(&self, x: f64) -> f64 {
        match *self {
            Distribution::Weibull { scale, modulus } => {
                if x <= 0.0 {
                    0.0
                } else {
                    -(-(x / scale).powf(modulus)).exp_m1()
                }
            }
            Distribution::Lognormal { mean, cov } => {
                if x <= 0.0 {
                    0.0
                } else {
                    let s2 = (cov * cov).ln_1p();
                    normal_cdf((x.ln() - (mean.ln() - 0.5 * s2)) / s2.sqrt())
                }
            }
            Distribution::Normal { mean, std } => {
                if x < 0.0 {
                    0.0
                } else if std == 0.0 {
                    if x >= mean {
                        1.0
                    } else {
                        0.0
                    }
                } else {
                    let z0 = normal_cdf(-mean / std);
                    (normal_cdf((x - mean) / std) - z0) / (1.0 - z0)
                }
            }
            Distribution::Uniform { min, max } => {
                if x < min {
                    0.0
                } else if x >= max {
                    1.0
                } else {
                    (x - min) / (max - min)
                }
            }
        }
    }

    /// True for a distribution whose untruncated values may be negative.
    fn truncated(&self) -> bool {
        matches!(self, Distribution::Normal { .. })
    }

    /// The value of the truncated normal at the quantile `u` of the
    /// truncated distribution (the fallback after [`MAX_REDRAWS`]).
    fn truncated_quantile(&self, u: f64) -> f64 {
        match *self {
            Distribution::Normal { mean, std } if std > 0.0 => {
                let z0 = normal_cdf(-mean / std);
                (mean + std * normal_quantile(z0 + u * (1.0 - z0))).max(0.0)
            }
            _ => self.quantile(u).max(0.0),
        }
    }
}

/// One strength of one bond: fixed, or drawn from `dist` with the key's
/// quantiles, redrawing while the value is negative.
fn draw_one(fixed: f64, dist: Option<Distribution>, key: impl Fn(u32) -> f64) -> f64 {
    let Some(d) = dist else { return fixed };
    if !d.truncated() {
        return d.quantile(key(0));
    }
    for r in 0..MAX_REDRAWS {
        let x = d.quantile(key(r));
        if x >= 0.0 {
            return x;
        }
    }
    d.truncated_quantile(key(MAX_REDRAWS))
}

/// The drawn state of one bond.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BondDraw {
    /// Whether the bond exists (eq. (71)).
    pub bonded: bool,
    /// `Rnc` \[N\] (0 for a missing bond).
    pub rnc: f64,
    /// `Rnt` \[N\] (0 for a missing bond).
    pub rnt: f64,
    /// `Rs` \[N\] (0 for a missing bond).
    pub rs: f64,
}

/// The draw of bond `bond` (1 or 2) of the cell of orientation key
/// `orientation` and replica `replica` (docs/theory.md §13.3).
pub fn draw_bond(b: &Bond, orientation: u64, replica: u64, bond: u8) -> BondDraw {
    let seed = b.seed;
    let exists = b.fraction >= 1.0
        || key_uniform(seed, orientation, replica, bond, STREAM_EXISTS, 0) < b.fraction;
    if !exists {
        return BondDraw {
            bonded: false,
            rnc: 0.0,
            rnt: 0.0,
            rs: 0.0,
        };
    }
    let s = &b.strength;
    let sc = &s.scatter;
    match b.correlation {
        Correlation::Independent => {
            let k =
                |stream: u8| move |r: u32| key_uniform(seed, orientation, replica, bond, stream, r);
            BondDraw {
                bonded: true,
                rnc: draw_one(s.compression, sc.compression, k(STREAM_COMPRESSION)),
                rnt: draw_one(s.traction, sc.traction, k(STREAM_TRACTION)),
                rs: draw_one(s.shear, sc.shear, k(STREAM_SHEAR)),
            }
        }
        Correlation::Same => {
            // One quantile for the three; redrawn as a whole while a
            // truncated strength is negative.
            let value = |u: f64| {
                let v = |fixed: f64, d: Option<Distribution>| d.map_or(fixed, |d| d.quantile(u));
                (
                    v(s.compression, sc.compression),
                    v(s.traction, sc.traction),
                    v(s.shear, sc.shear),
                )
            };
            let key = |r: u32| key_uniform(seed, orientation, replica, bond, STREAM_COMPRESSION, r);
            let mut out = value(key(0));
            let mut r = 0;
            while (out.0 < 0.0 || out.1 < 0.0 || out.2 < 0.0) && r < MAX_REDRAWS {
                r += 1;
                out = value(key(r));
            }
            BondDraw {
                bonded: true,
                rnc: out.0.max(0.0),
                rnt: out.1.max(0.0),
                rs: out.2.max(0.0),
            }
        }
    }
}

/// The drawn bonds of every simulated cell, one array per field.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Draws {
    /// Whether bond 1 exists.
    pub bonded1: Vec<bool>,
    /// Whether bond 2 exists.
    pub bonded2: Vec<bool>,
    /// The strengths each cell's kernel uses (a missing bond's are never
    /// read: its contact starts Broken).
    pub limits: Vec<Limits>,
    /// The shear strength drawn for bond 2 (reported; contact 2 carries no
    /// tangential force).
    pub rs2: Vec<f64>,
}

impl Draws {
    /// The draws of the cells whose orientation keys and replicas are
    /// given, slot by slot.
    pub fn new(b: &Bond, keys: &[u64], replicas: &[u64]) -> Self {
        let mut d = Draws::default();
        for (&o, &r) in keys.iter().zip(replicas) {
            let b1 = draw_bond(b, o, r, 1);
            let b2 = draw_bond(b, o, r, 2);
            d.bonded1.push(b1.bonded);
            d.bonded2.push(b2.bonded);
            d.limits.push(Limits {
                rnc1: b1.rnc,
                rnt1: b1.rnt,
                rs1: b1.rs,
                rnc2: b2.rnc,
                rnt2: b2.rnt,
            });
            d.rs2.push(b2.rs);
        }
        d
    }

    /// The draws of every simulated cell of `orient`, keyed by orientation
    /// (docs/theory.md §13.3, [`Orientations::draw_key`]) and replica, when
    /// the material's bonds are drawn; `None` when they are not.
    pub fn for_orientations(
        material: &crate::params::Material,
        fabric: &crate::params::Fabric,
        orient: &crate::fabric::Orientations,
    ) -> Option<Draws> {
        let b = material.bond.as_ref().filter(|b| b.is_random())?;
        let keys: Vec<u64> = orient
            .index
            .iter()
            .map(|&i| crate::fabric::Orientations::draw_key(fabric, i))
            .collect();
        let reps: Vec<u64> = orient.replica.iter().map(|&r| r as u64).collect();
        Some(Draws::new(b, &keys, &reps))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normal_quantile_inverts_the_cdf() {
        // statrs' erfc_inv is accurate to about 1e-10 relative in p (measured
        // largest 1.03e-10 on this grid): far below the sampling error of any
        // number of draws.
        let mut worst = 0.0f64;
        for k in 1..2000 {
            let p = k as f64 / 2000.0;
            worst = worst.max((normal_cdf(normal_quantile(p)) / p - 1.0).abs());
        }
        for p in [1e-300, 1e-100, 1e-20, 1e-8, 1.0 - 1e-12] {
            worst = worst.max((normal_cdf(normal_quantile(p)) / p - 1.0).abs());
        }
        assert!(worst < 1e-9, "largest relative error {worst:e}");
        assert_eq!(normal_quantile(0.5), 0.0);
        assert_eq!(normal_quantile(0.0), f64::NEG_INFINITY);
        assert_eq!(normal_quantile(1.0), f64::INFINITY);
    }

    #[test]
    fn keyed_uniforms_are_open_and_distinct() {
        let a = key_uniform(0, 1, 0, 1, 0, 0);
        let b = key_uniform(0, 1, 0, 2, 0, 0);
        let c = key_uniform(1, 1, 0, 1, 0, 0);
        assert!(a != b && a != c && b != c);
        for i in 0..10_000 {
            let u = key_uniform(7, i, 0, 1, 0, 0);
            assert!(u > 0.0 && u < 1.0);
        }
    }
}
