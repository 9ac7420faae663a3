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
//! The inverse normal CDF is Acklam's rational approximation (relative
//! error 1.15e-9) refined by one Halley step on `libm::erfc`, which makes
//! it accurate to a few ulps.

use crate::cell::Limits;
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
    0.5 * libm::erfc(-z * std::f64::consts::FRAC_1_SQRT_2)
}

/// The inverse standard normal CDF `Φ⁻¹(p)` for `p ∈ (0, 1)`: Acklam's
/// approximation refined by one Halley step.
pub fn normal_quantile(p: f64) -> f64 {
    const A: [f64; 6] = [
        -3.969_683_028_665_376e1,
        2.209_460_984_245_205e2,
        -2.759_285_104_469_687e2,
        1.383_577_518_672_69e2,
        -3.066_479_806_614_716e1,
        2.506_628_277_459_239,
    ];
    const B: [f64; 5] = [
        -5.447_609_879_822_406e1,
        1.615_858_368_580_409e2,
        -1.556_989_798_598_866e2,
        6.680_131_188_771_972e1,
        -1.328_068_155_288_572e1,
    ];
    const C: [f64; 6] = [
        -7.784_894_002_430_293e-3,
        -3.223_964_580_411_365e-1,
        -2.400_758_277_161_838,
        -2.549_732_539_343_734,
        4.374_664_141_464_968,
        2.938_163_982_698_783,
    ];
    const D: [f64; 4] = [
        7.784_695_709_041_462e-3,
        3.224_671_290_700_398e-1,
        2.445_134_137_142_996,
        3.754_408_661_907_416,
    ];
    if p <= 0.0 {
        return f64::NEG_INFINITY;
    }
    if p >= 1.0 {
        return f64::INFINITY;
    }
    let tail = |q: f64| {
        (((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    };
    const P_LOW: f64 = 0.02425;
    let x = if p < P_LOW {
        tail((-2.0 * p.ln()).sqrt())
    } else if p <= 1.0 - P_LOW {
        let q = p - 0.5;
        let r = q * q;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q
            / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    } else {
        -tail((-2.0 * (-p).ln_1p()).sqrt())
    };
    // One Halley step on e = Φ(x) − p, for x > 0 as (1 − p) − Q(x) with
    // the upper tail Q = 1 − Φ, to keep its digits.
    let e = if x > 0.0 {
        (1.0 - p) - 0.5 * libm::erfc(x * std::f64::consts::FRAC_1_SQRT_2)
    } else {
        normal_cdf(x) - p
    };
    let u = e * (2.0 * std::f64::consts::PI).sqrt() * (0.5 * x * x).exp();
    x - u / (1.0 + 0.5 * x * u)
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
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normal_quantile_inverts_the_cdf() {
        for k in 1..2000 {
            let p = k as f64 / 2000.0;
            let x = normal_quantile(p);
            approx::assert_relative_eq!(normal_cdf(x), p, max_relative = 1e-13);
        }
        for p in [1e-300, 1e-100, 1e-20, 1e-8, 1.0 - 1e-12] {
            let x = normal_quantile(p);
            approx::assert_relative_eq!(normal_cdf(x), p, max_relative = 1e-10);
        }
        assert_eq!(normal_quantile(0.5), 0.0);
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
