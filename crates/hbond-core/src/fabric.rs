//! Orientations, weights and the initial volume (docs/theory.md §7.1–7.2,
//! §7.4, §8).
//!
//! `N` orientations `θ_i = iπ/N` (eq. (36)) carry the weights
//! `w_i = (1 + a cos 2(θ_i − θa)) / N` (eq. (37)). When the fabric is
//! symmetric about the axes (θa a multiple of 90°) and no stage imposes
//! shear, the cells at `θ` and `π − θ` are mirror images (eq. (38)): only
//! `i = 0 … ⌊N/2⌋` are simulated, each with the weight of its pair. The
//! cell-volume conventions of [`cell_volume`] are eqs. (45)–(48); they set
//! `V0` of eq. (41).
//!
//! With `fabric.cells_per_direction = k` each orientation holds `k`
//! replica cells of weight `w_i / k` (docs/theory.md eq. (72)), stored next
//! to each other: the cell of slot `s` is replica `s mod k` of the
//! orientation of slot `⌊s/k⌋` of the reduced set.

use crate::params::{CellVolume, Fabric};

/// The simulated orientations and their weights.
#[derive(Clone, Debug, PartialEq)]
pub struct Orientations {
    /// Number `N` of orientations of the full set.
    pub n: usize,
    /// Orientation index `i` of each simulated cell.
    pub index: Vec<usize>,
    /// Cells per orientation `k` (replicas).
    pub replicas: usize,
    /// Replica `r ∈ [0, k)` of each simulated cell.
    pub replica: Vec<usize>,
    /// `cos θ` of each simulated cell.
    pub cos: Vec<f64>,
    /// `sin θ` of each simulated cell.
    pub sin: Vec<f64>,
    /// Weight of each simulated cell, its mirror partner's included (and
    /// divided by the replicas `k`).
    pub weight: Vec<f64>,
    /// Weight `w_i` of every orientation of the full set (of all its
    /// replicas together).
    pub full_weight: Vec<f64>,
    /// Whether only one mirror half is simulated.
    pub mirrored: bool,
    /// The even and odd halves of the weights, for the error estimate
    /// (docs/theory.md §11).
    pub halves: crate::direction_error::Halves,
}

impl Orientations {
    /// The orientations of a validated fabric; `mirror` asks for the
    /// half set, granted only when the fabric allows it.
    pub fn new(f: &Fabric, mirror: bool) -> Self {
        let n = f.directions;
        let a = f.anisotropy.amplitude;
        let ta = f.anisotropy.direction_deg.to_radians();
        let theta = |i: usize| i as f64 * std::f64::consts::PI / n as f64;
        let symmetric = Self::mirror_allowed(f);
        // With a symmetric fabric, the orientations past 90° take their
        // mirror partner's weight, sine and cosine exactly (cos(π − θ) =
        // −cos θ): mirror pairs then evolve bitwise alike, with or without the
        // mirror reduction.
        let base = |i: usize| {
            if symmetric && i > n / 2 {
                Self::partner_of(n, i)
            } else {
                i
            }
        };
        let full_weight: Vec<f64> = (0..n)
            .map(|i| (1.0 + a * (2.0 * (theta(base(i)) - ta)).cos()) / n as f64)
            .collect();
        let trig = |i: usize| {
            let (s, c) = theta(base(i)).sin_cos();
            if base(i) != i {
                (s, -c)
            } else {
                (s, c)
            }
        };
        let mirrored = mirror && symmetric;
        let index: Vec<usize> = if mirrored {
            (0..=n / 2).collect()
        } else {
            (0..n).collect()
        };
        let k = f.cells_per_direction.max(1);
        let weight: Vec<f64> = index
            .iter()
            .flat_map(|&i| {
                let partner = Self::partner_of(n, i);
                let w = if mirrored && partner != i {
                    full_weight[i] + full_weight[partner]
                } else {
                    full_weight[i]
                };
                std::iter::repeat_n(if k == 1 { w } else { w / k as f64 }, k)
            })
            .collect();
        let index: Vec<usize> = index
            .iter()
            .flat_map(|&i| std::iter::repeat_n(i, k))
            .collect();
        let replica = (0..index.len()).map(|s| s % k).collect();
        let mut o = Orientations {
            n,
            cos: index.iter().map(|&i| trig(i).1).collect(),
            sin: index.iter().map(|&i| trig(i).0).collect(),
            index,
            replicas: k,
            replica,
            weight,
            full_weight,
            mirrored,
            halves: crate::direction_error::Halves::default(),
        };
        o.halves = crate::direction_error::Halves::new(&o);
        o
    }

    /// True when the weights are symmetric about the axes (θa a multiple of 90°).
    pub fn mirror_allowed(f: &Fabric) -> bool {
        let q = f.anisotropy.direction_deg / 90.0;
        f.anisotropy.amplitude == 0.0 || (q - q.round()).abs() < 1e-12
    }

    /// Index of the mirror orientation `π − θ_i`.
    #[inline]
    pub fn partner_of(n: usize, i: usize) -> usize {
        (n - i) % n
    }

    /// Orientation `θ_i` in degrees.
    #[inline]
    pub fn theta_deg(&self, i: usize) -> f64 {
        i as f64 * 180.0 / self.n as f64
    }

    /// The simulated cell that represents orientation `i` of the full set
    /// (its first replica).
    #[inline]
    pub fn slot_of(&self, i: usize) -> usize {
        self.slot_of_replica(i, 0)
    }

    /// The simulated cell that represents replica `r` of orientation `i`.
    #[inline]
    pub fn slot_of_replica(&self, i: usize, r: usize) -> usize {
        let base = if self.mirrored && i > self.n / 2 {
            Self::partner_of(self.n, i)
        } else {
            i
        };
        base * self.replicas + r
    }

    /// The key of orientation `i` for the draws (docs/theory.md §13.3):
    /// its mirror base `min(i, N − i)` when the fabric is mirror-symmetric,
    /// so that mirror images draw alike; `i` otherwise.
    #[inline]
    pub fn draw_key(f: &Fabric, i: usize) -> u64 {
        let n = f.directions;
        if Self::mirror_allowed(f) && i > n / 2 {
            Self::partner_of(n, i) as u64
        } else {
            i as u64
        }
    }

    /// Number of simulated cells (replicas included).
    #[inline]
    pub fn len(&self) -> usize {
        self.index.len()
    }

    /// True when no cell is simulated (never, for a validated fabric).
    #[inline]
    pub fn is_empty(&self) -> bool {
        self.index.is_empty()
    }
}

/// Volume of one cell of lengths `l1`, `l2` and opening angle `α` under a
/// convention (docs/theory.md §8, eqs. (45)–(48)).
pub fn cell_volume(kind: CellVolume, l1: f64, l2: f64, alpha: f64, r: f64) -> f64 {
    match kind {
        CellVolume::Hexagon => l1 * (l2 - 2.0 * r * alpha.cos()),
        CellVolume::BoxIn => l1 * l2,
        CellVolume::BoxOut => (l1 + 2.0 * r) * (l2 + 2.0 * r),
        CellVolume::Polygon => l2 * (l1 - 0.5 * l2 / alpha.tan()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn weights_sum_to_one_with_anisotropy() {
        let mut f = Fabric::default();
        f.anisotropy.amplitude = 0.9;
        f.anisotropy.direction_deg = 30.0;
        for n in [2, 3, 7, 360] {
            f.directions = n;
            let o = Orientations::new(&f, false);
            let s: f64 = o.full_weight.iter().sum();
            approx::assert_relative_eq!(s, 1.0, max_relative = 1e-12);
        }
    }

    #[test]
    fn mirror_half_carries_the_whole_weight() {
        for n in [2, 5, 360, 361] {
            let f = Fabric {
                directions: n,
                ..Fabric::default()
            };
            let o = Orientations::new(&f, true);
            assert!(o.mirrored);
            assert_eq!(o.len(), n / 2 + 1);
            let s: f64 = o.weight.iter().sum();
            approx::assert_relative_eq!(s, 1.0, max_relative = 1e-12);
        }
    }

    #[test]
    fn mirror_refused_for_oblique_anisotropy() {
        let mut f = Fabric::default();
        f.anisotropy.amplitude = 0.5;
        f.anisotropy.direction_deg = 30.0;
        assert!(!Orientations::new(&f, true).mirrored);
        f.anisotropy.direction_deg = 90.0;
        assert!(Orientations::new(&f, true).mirrored);
    }

    #[test]
    fn polygon_volume_is_the_true_hexagon_area() {
        // Regular hexagon of side 2r = 2: area 6√3.
        let a = 60f64.to_radians();
        let v = cell_volume(CellVolume::Polygon, 4.0, 2.0 * 3f64.sqrt(), a, 1.0);
        approx::assert_relative_eq!(v, 6.0 * 3f64.sqrt(), max_relative = 1e-14);
        // α = 40°, d1 = d2 = 2: l2 (d2 + d1 cos α).
        let a = 40f64.to_radians();
        let (l1, l2) = (2.0 + 4.0 * a.cos(), 4.0 * a.sin());
        let v = cell_volume(CellVolume::Polygon, l1, l2, a, 1.0);
        approx::assert_relative_eq!(v, l2 * (2.0 + 2.0 * a.cos()), max_relative = 1e-14);
    }

    #[test]
    fn hexagon_volume_of_regular_cell() {
        // α = 60°, r = 1: l1 = 4, l2 = 2√3, V = 4 (2√3 − 1).
        let a = 60f64.to_radians();
        let v = cell_volume(CellVolume::Hexagon, 4.0, 2.0 * 3f64.sqrt(), a, 1.0);
        approx::assert_relative_eq!(v, 4.0 * (2.0 * 3f64.sqrt() - 1.0), max_relative = 1e-14);
    }
}
