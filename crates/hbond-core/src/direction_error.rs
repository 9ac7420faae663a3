//! The discretization error of the orientation integral, estimated by the
//! run itself (docs/theory.md §7.6, eqs. (62)–(64)).
//!
//! The `N` orientations split into two interleaved halves, the even and the
//! odd indices `i`. Each half is an `N/2`-point rule of the same orientation
//! integral, on the same strain path. With `σ_e` and `σ_o` the homogenized
//! stresses of the halves (each half's weights normalised to the total),
//! `|σ_e − σ_o| / 2` estimates the error of the `N/2` rule against the `N`
//! rule, and so bounds, with a margin, that of the run.
//!
//! The halves are summed from the committed cells once per step, not in
//! every Newton evaluation: the estimate costs one pass over the cells'
//! meso-stresses per step, and no cell update. The stress itself is summed
//! as before, so it is unchanged bit for bit.
//!
//! With the mirror reduction, a simulated cell `i` stands for `i` and
//! `N − i`. For even `N` the two have the same parity, so the cell belongs
//! to one half. For odd `N` they do not: the cell's weight is split, `w_i`
//! to the half of `i` and `w_{N−i}` to the other, which is exact since the
//! two cells evolve alike.
//!
//! The difference of the halves is a signed quantity that changes sign
//! along the path; near a crossing its magnitude falls far below the error
//! it estimates. [`Reliability`] marks those steps (eq. (63a)): a step's
//! estimate is unreliable when it is below [`DIP`] times its largest value
//! over the last [`WINDOW`] steps of the stage.
//!
//! With `k` replicas per orientation (docs/theory.md §13.3) the halves are
//! still by orientation index, each replica with its weight `w/k`;
//! [`replica_stress`] gives the stress of each replica set alone, from
//! which a standard error over the replicas follows.

use crate::cell_arrays::CellArrays;
use crate::contact::ContactLaw;
use crate::fabric::Orientations;

/// The weights of the two halves, per simulated cell.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Halves {
    /// The part of each simulated cell's weight that belongs to the even
    /// indices.
    pub even: Vec<f64>,
    /// The part that belongs to the odd indices.
    pub odd: Vec<f64>,
    /// The total weight of the even half over the total weight.
    pub even_share: f64,
    /// The total weight of the odd half over the total weight.
    pub odd_share: f64,
}

impl Halves {
    /// The halves of a set of orientations.
    pub fn new(orient: &Orientations) -> Self {
        let n = orient.n;
        let mut even = vec![0.0; orient.index.len()];
        let mut odd = vec![0.0; orient.index.len()];
        for (slot, &i) in orient.index.iter().enumerate() {
            let partner = Orientations::partner_of(n, i);
            let members: &[usize] = if orient.mirrored && partner != i {
                &[i, partner]
            } else {
                &[i]
            };
            let k = orient.replicas.max(1);
            for &m in members {
                let w = if k == 1 {
                    orient.full_weight[m]
                } else {
                    orient.full_weight[m] / k as f64
                };
                if m % 2 == 0 {
                    even[slot] += w;
                } else {
                    odd[slot] += w;
                }
            }
        }
        let (we, wo) = (even.iter().sum::<f64>(), odd.iter().sum::<f64>());
        let w = we + wo;
        Halves {
            even,
            odd,
            even_share: we / w,
            odd_share: wo / w,
        }
    }
}

/// The estimated discretization error of `q` and `p` \[Pa\] of the cells
/// `cells` at the volume `volume` (eq. (64)): `(|q_e − q_o|/2, |p_e − p_o|/2)`.
/// Zero when a half is empty (fewer than two orientations).
pub fn stress_error(
    law: &ContactLaw,
    orient: &Orientations,
    halves: &Halves,
    cells: &CellArrays,
    volume: f64,
) -> (f64, f64) {
    if halves.even_share <= 0.0 || halves.odd_share <= 0.0 {
        return (0.0, 0.0);
    }
    // Σ w (σV) of each half, in the global frame: 11 and 22.
    let (mut e, mut o) = ([0.0f64; 2], [0.0f64; 2]);
    for slot in 0..cells.len() {
        let (nn, tt) = cells.get(slot).sigma_v(law);
        let (c, s) = (orient.cos[slot], orient.sin[slot]);
        let (cc, ss) = (c * c, s * s);
        let s11 = nn * cc + tt * ss;
        let s22 = nn * ss + tt * cc;
        e[0] += halves.even[slot] * s11;
        e[1] += halves.even[slot] * s22;
        o[0] += halves.odd[slot] * s11;
        o[1] += halves.odd[slot] * s22;
    }
    let half = |sum: [f64; 2], share: f64| [sum[0] / (share * volume), sum[1] / (share * volume)];
    let (se, so) = (half(e, halves.even_share), half(o, halves.odd_share));
    let q = ((se[0] - se[1]) - (so[0] - so[1])).abs() / 2.0;
    let p = ((se[0] + se[1]) - (so[0] + so[1])).abs() / 4.0;
    (q, p)
}

/// Steps over which [`Reliability`] looks back (eq. (63a)).
pub const WINDOW: usize = 20;

/// The fraction of its recent largest value below which an estimate is
/// marked unreliable (eq. (63a)).
pub const DIP: f64 = 0.3;

/// The relative size below which an estimate is round-off (eq. (63a)).
pub const FLOOR: f64 = 1e-9;

/// The length of strain path over which a step's estimate is the largest
/// half-difference of the halves (eq. (63b)): 0.6 % of strain.
pub const ENVELOPE: f64 = 6e-3;

/// Turns each step's half-difference of the halves into the run's estimate,
/// and marks its dips (docs/theory.md eqs. (63a)–(63b)). Fed with each
/// step's raw `(e_q, e_p)` of eq. (63) and total strain in order, it gives
/// the estimate of that step: the largest raw value over the last
/// [`ENVELOPE`] of strain path within the stage, which covers the steps
/// where the signed difference of the halves crosses zero. It also says
/// whether the raw value itself stands (eq. (63a)). Measured on the paper's
/// seven scenes against 2,880 directions (docs/accuracy.md), the estimate
/// is at least half the true error at 91 % of the steps, with a median
/// ratio of 2.5.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Reliability {
    /// The last [`WINDOW`] raw estimates, oldest first.
    recent: std::collections::VecDeque<f64>,
    /// The envelope's windows of `e_q` and `e_p` (eq. (63b)) as max-queues:
    /// strain-path position and raw value of the steps that can still be the
    /// largest, values decreasing from the front.
    #[serde(default)]
    window_q: std::collections::VecDeque<(f64, f64)>,
    #[serde(default)]
    window_p: std::collections::VecDeque<(f64, f64)>,
    /// The strain-path length travelled so far, and the last total strain.
    #[serde(default)]
    path: f64,
    #[serde(default)]
    last_strain: Option<[f64; 3]>,
}

/// At most this many steps are held in each window of the envelope, so
/// that memory stays flat however small the steps: the largest value of
/// the window is exact unless more than this many steps of decreasing
/// estimate fall within [`ENVELOPE`] of strain.
pub const ENVELOPE_STEPS: usize = 4096;

/// Push `(at, v)` into the max-queue `w` of a window of strain path, and
/// return the largest value within [`ENVELOPE`] of `at`.
fn window_max(w: &mut std::collections::VecDeque<(f64, f64)>, at: f64, v: f64) -> f64 {
    while w.back().is_some_and(|b| b.1 <= v) {
        w.pop_back();
    }
    w.push_back((at, v));
    while w.len() > ENVELOPE_STEPS || w.front().is_some_and(|f| at - f.0 > ENVELOPE) {
        w.pop_front();
    }
    w.front().map_or(v, |f| f.1)
}

impl Reliability {
    /// Forget the past (at the start of a stage).
    pub fn reset(&mut self) {
        self.recent.clear();
        self.window_q.clear();
        self.window_p.clear();
    }

    /// Whether the estimate `q_error` of the next step stands; `stress` is
    /// the step's stress scale (its largest component in magnitude). An
    /// estimate whose recent largest value is below [`FLOOR`] times that
    /// is round-off, and is never marked: the halves agree there.
    pub fn push(&mut self, q_error: f64, stress: f64) -> bool {
        if self.recent.len() == WINDOW {
            self.recent.pop_front();
        }
        self.recent.push_back(q_error);
        let top = self.recent.iter().copied().fold(0.0, f64::max);
        q_error >= DIP * top || top <= FLOOR * stress
    }

    /// The estimate `(q_error, p_error)` of the step at the total strain
    /// `strain` whose raw half-differences are `(e_q, e_p)` (eq. (63b)).
    pub fn envelope(&mut self, e_q: f64, e_p: f64, strain: [f64; 3]) -> (f64, f64) {
        if let Some(last) = self.last_strain {
            let d: f64 = (0..3).map(|k| (strain[k] - last[k]).powi(2)).sum();
            self.path += d.sqrt();
        }
        self.last_strain = Some(strain);
        (
            window_max(&mut self.window_q, self.path, e_q),
            window_max(&mut self.window_p, self.path, e_p),
        )
    }
}

/// The homogenized stress `[σ11, σ22, σ12]` \[Pa\] of each replica set
/// alone (replica `r` of every orientation, its weights normalised to the
/// total), at the volume `volume` (docs/theory.md eq. (72)). One entry
/// without replicas.
pub fn replica_stress(
    law: &ContactLaw,
    orient: &Orientations,
    cells: &CellArrays,
    volume: f64,
) -> Vec<[f64; 3]> {
    let k = orient.replicas.max(1);
    let mut sums = vec![[0.0f64; 3]; k];
    let mut weights = vec![0.0f64; k];
    for slot in 0..cells.len() {
        let (nn, tt) = cells.get(slot).sigma_v(law);
        let (c, s) = (orient.cos[slot], orient.sin[slot]);
        let w = orient.weight[slot];
        let r = orient.replica[slot];
        sums[r][0] += w * (nn * c * c + tt * s * s);
        sums[r][1] += w * (nn * s * s + tt * c * c);
        sums[r][2] += w * ((nn - tt) * c * s);
        weights[r] += w;
    }
    let total: f64 = weights.iter().sum();
    sums.iter()
        .zip(&weights)
        .map(|(s, w)| {
            let f = total / (w * volume);
            let mut out = [s[0] * f, s[1] * f, s[2] * f];
            if orient.mirrored {
                out[2] = 0.0;
            }
            out
        })
        .collect()
}

/// The standard error of `q` and `p` over the replica sets of
/// [`replica_stress`] (docs/theory.md eq. (72a)): with `x_r` the value of
/// set `r` and `x̄` their mean, `√(Σ (x_r − x̄)² / (k (k − 1)))`. Zero for
/// fewer than two sets.
pub fn replica_error(sets: &[[f64; 3]]) -> (f64, f64) {
    let k = sets.len();
    if k < 2 {
        return (0.0, 0.0);
    }
    let se = |f: &dyn Fn(&[f64; 3]) -> f64| {
        let mean = sets.iter().map(f).sum::<f64>() / k as f64;
        let ss: f64 = sets.iter().map(|s| (f(s) - mean).powi(2)).sum();
        (ss / (k * (k - 1)) as f64).sqrt()
    };
    (se(&|s| s[0] - s[1]), se(&|s| 0.5 * (s[0] + s[1])))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::Fabric;

    /// A dip below 0.3 of the recent largest estimate is marked; a flat or
    /// rising estimate, zero included, is not; a reset forgets the past.
    /// The standard error of two or four sets, by hand.
    #[test]
    fn replica_error_is_the_standard_error_of_the_mean() {
        assert_eq!(replica_error(&[[1.0, 0.0, 0.0]]), (0.0, 0.0));
        // q = 3 and 1: mean 2, Σ(x − x̄)² = 2, se = √(2 / 2) = 1; p = 2 and 1.
        let (q, p) = replica_error(&[[3.0, 0.0, 0.0], [1.0, 0.0, 0.0]]);
        approx::assert_relative_eq!(q, 1.0);
        approx::assert_relative_eq!(p, 0.5);
        // q = 1, 2, 3, 4: Σ(x − x̄)² = 5, se = √(5 / 12).
        let sets: Vec<[f64; 3]> = (1..=4).map(|x| [x as f64, 0.0, 0.0]).collect();
        approx::assert_relative_eq!(replica_error(&sets).0, (5.0f64 / 12.0).sqrt());
    }

    #[test]
    fn reliability_marks_the_dips() {
        let mut r = Reliability::default();
        assert!(r.push(0.0, 1.0) && r.push(0.0, 1.0));
        assert!(r.push(10.0, 1.0) && r.push(9.0, 1.0) && r.push(3.0, 1.0));
        // The 10.0 of step 2 stays in the window up to step 2 + WINDOW − 1.
        for _ in 5..=(2 + WINDOW - 1) {
            assert!(!r.push(2.9, 1.0));
        }
        // Then the largest is the 9.0, and 2.9 ≥ 0.3 × 9.0.
        assert!(r.push(2.9, 1.0));
        r.push(100.0, 1.0);
        r.reset();
        assert!(r.push(1.0, 1.0));
        // Round-off: a dip of an estimate 1e-10 of the stress is not marked.
        r.reset();
        assert!(r.push(1e-4, 1e6) && r.push(1e-6, 1e6));
        // Above round-off the same dip is.
        assert!(!r.push(1e-6, 1e2));
    }

    /// The envelope is the largest raw value over the last [`ENVELOPE`] of
    /// strain path, and forgets the previous stage.
    #[test]
    fn the_envelope_covers_the_last_stretch_of_strain() {
        let mut r = Reliability::default();
        // Steps of 0.19 of the window: step 5 is 0.95 window past step 0.
        let at = |k: usize| [0.19 * ENVELOPE * k as f64, 0.0, 0.0];
        assert_eq!(r.envelope(5.0, 1.0, at(0)), (5.0, 1.0));
        // The 5.0 of step 0 stays up to step 5 (one window), not past it.
        for k in 1..=5 {
            assert_eq!(r.envelope(1.0, 2.0, at(k)), (5.0, 2.0), "step {k}");
        }
        assert_eq!(r.envelope(1.0, 0.5, at(6)), (1.0, 2.0));
        r.reset();
        assert_eq!(r.envelope(0.5, 0.1, at(7)), (0.5, 0.1));
        // Path length counts every component.
        let mut r = Reliability::default();
        r.envelope(3.0, 0.0, [0.0; 3]);
        // A step of length 0.99 ENVELOPE (0.6 and 0.8 of 0.99 ENVELOPE).
        let (a, b) = (0.6 * 0.99 * ENVELOPE, 0.8 * 0.99 * ENVELOPE);
        assert_eq!(r.envelope(0.0, 0.0, [a, b, 0.0]).0, 3.0);
        assert_eq!(r.envelope(0.0, 0.0, [a, b, 0.02 * ENVELOPE]).0, 0.0);
    }

    #[test]
    fn halves_split_the_weight_by_parity_with_and_without_the_mirror() {
        for (n, mirror) in [(8, false), (8, true), (9, true), (9, false)] {
            let f = Fabric {
                directions: n,
                ..Fabric::default()
            };
            let o = Orientations::new(&f, mirror);
            let h = Halves::new(&o);
            let total: f64 = o.weight.iter().sum();
            for slot in 0..o.index.len() {
                approx::assert_relative_eq!(h.even[slot] + h.odd[slot], o.weight[slot]);
            }
            let evens = n.div_ceil(2) as f64;
            approx::assert_relative_eq!(h.even_share, evens / n as f64, max_relative = 1e-12);
            approx::assert_relative_eq!(h.even_share + h.odd_share, 1.0, max_relative = 1e-12);
            assert!(total > 0.0);
        }
    }
}
