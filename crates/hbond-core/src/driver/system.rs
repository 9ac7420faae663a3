//! The linear algebra of one step (docs/theory.md §9.4, eqs. (52)–(55)):
//! the constraint rows with the kinematic rows eliminated ([`System`]),
//! Broyden's update of the Jacobian and the small dense solves of Newton.

use super::{Constraint, Rhs};
use crate::error::StageFailure;
use crate::model::Matrix3;

/// The three rows of one step with the kinematic rows (those without a
/// stress term) eliminated by Gauss–Jordan: the strain increment is
/// `δε = base + N x` over the free components `x`, and the rows with a
/// stress term are the residual of eq. (52). Under plain strain and stress
/// control the kinematic rows are unit rows: `N` selects the
/// stress-controlled components and every sum below reduces to the terms
/// of the component-wise control, in the same order, so the results are
/// bit for bit those of a stage that fixes each component.
pub(super) struct System {
    /// The free components, ascending: the unknowns `x`.
    pub(super) free: Vec<usize>,
    /// The components fixed by a kinematic row.
    pub(super) fixed: [bool; 3],
    /// `δε` at `x = 0`.
    pub(super) base: [f64; 3],
    /// `δε_p = base_p − Σ_f m[p][f] x_f` for a fixed component `p`.
    pub(super) m: Matrix3,
    /// The rows with a stress term, in order.
    pub(super) statics: Vec<Constraint>,
    /// Their right-hand sides at the end of the step.
    pub(super) targets: Vec<f64>,
}

/// `Σ a_i v(i)` over the non-zero `a_i`, from the first of them (so a unit
/// `a` gives `v(j)` exactly).
fn dot(a: &[f64; 3], v: impl Fn(usize) -> f64) -> f64 {
    let mut acc: Option<f64> = None;
    for (i, c) in a.iter().enumerate() {
        if *c != 0.0 {
            let t = c * v(i);
            acc = Some(acc.map_or(t, |s| s + t));
        }
    }
    acc.unwrap_or(0.0)
}

impl System {
    pub(super) fn new(
        rows: &[Constraint; 3],
        sigma0: &[f64; 3],
        eps0: &[f64; 3],
    ) -> std::result::Result<Self, StageFailure> {
        let singular = || StageFailure::Undetermined {
            rows: rows.iter().map(Constraint::label).collect(),
        };
        let mut kin: Vec<([f64; 3], f64)> = Vec::new();
        let mut statics = Vec::new();
        let mut targets = Vec::new();
        for r in rows {
            let strain_part = |e: &[f64; 3]| dot(&r.strain, |i| e[i]);
            if r.is_kinematic() {
                let g = match r.rhs {
                    Rhs::Increment(g) => g,
                    Rhs::Target { end, .. } => end - strain_part(eps0),
                };
                kin.push((r.strain, g));
            } else {
                targets.push(match r.rhs {
                    Rhs::Target { end, .. } => end,
                    Rhs::Increment(g) => dot(&r.stress, |i| sigma0[i]) + strain_part(eps0) + g,
                });
                statics.push(*r);
            }
        }
        let mut fixed = [false; 3];
        let mut pivots = Vec::with_capacity(kin.len());
        for r in 0..kin.len() {
            let b = kin[r].0;
            let size = b.iter().fold(0.0f64, |a, v| a.max(v.abs()));
            let mut best: Option<usize> = None;
            for c in 0..3 {
                if !fixed[c] && best.is_none_or(|p| b[c].abs() > b[p].abs()) {
                    best = Some(c);
                }
            }
            let c = best
                .filter(|&c| b[c].is_finite() && b[c].abs() > 1e-12 * size && size > 0.0)
                .ok_or_else(singular)?;
            let pivot = b[c];
            if pivot != 1.0 {
                for v in kin[r].0.iter_mut() {
                    *v /= pivot;
                }
                kin[r].1 /= pivot;
            }
            kin[r].0[c] = 1.0;
            let (row, g) = kin[r];
            for (s, other) in kin.iter_mut().enumerate() {
                let f = other.0[c];
                if s == r || f == 0.0 {
                    continue;
                }
                for (k, &rk) in row.iter().enumerate() {
                    if k != c && rk != 0.0 {
                        other.0[k] -= f * rk;
                    }
                }
                other.0[c] = 0.0;
                other.1 -= f * g;
            }
            fixed[c] = true;
            pivots.push(c);
        }
        let free: Vec<usize> = (0..3).filter(|&j| !fixed[j]).collect();
        if free.len() != statics.len() {
            return Err(singular());
        }
        let mut base = [0.0; 3];
        let mut m = [[0.0; 3]; 3];
        for (r, &c) in pivots.iter().enumerate() {
            base[c] = kin[r].1;
            for &f in &free {
                m[c][f] = kin[r].0[f];
            }
        }
        Ok(System {
            free,
            fixed,
            base,
            m,
            statics,
            targets,
        })
    }

    /// The strain increment at the unknowns `x`.
    pub(super) fn compose(&self, x: &[f64]) -> [f64; 3] {
        let mut d = self.base;
        for (k, &f) in self.free.iter().enumerate() {
            d[f] = x[k];
        }
        for (p, dp) in d.iter_mut().enumerate() {
            if !self.fixed[p] {
                continue;
            }
            for (k, &f) in self.free.iter().enumerate() {
                if self.m[p][f] != 0.0 {
                    *dp -= self.m[p][f] * x[k];
                }
            }
        }
        d
    }

    /// `∂δε_i/∂x_f`.
    pub(super) fn n(&self, i: usize, f: usize) -> f64 {
        if self.fixed[i] {
            -self.m[i][f]
        } else if i == f {
            1.0
        } else {
            0.0
        }
    }

    /// `(D N)_{if}`: the stress `σi` per unit of the free component `f`.
    pub(super) fn dn(&self, d: &Matrix3, i: usize, f: usize) -> f64 {
        let mut v = d[i][f];
        for (p, dip) in d[i].iter().enumerate() {
            if self.fixed[p] && self.m[p][f] != 0.0 {
                v -= dip * self.m[p][f];
            }
        }
        v
    }

    /// The Jacobian of the residual in `x` for the macro tangent `d`:
    /// `a·D N + b·N` per row.
    pub(super) fn jacobian(&self, d: &Matrix3) -> Matrix3 {
        let mut j = [[0.0; 3]; 3];
        for (s, row) in self.statics.iter().enumerate() {
            for (k, &f) in self.free.iter().enumerate() {
                let mut v = dot(&row.stress, |i| self.dn(d, i, f));
                if row.strain != [0.0; 3] {
                    v += dot(&row.strain, |i| self.n(i, f));
                }
                j[s][k] = v;
            }
        }
        j
    }

    /// The residual of row `s`: `a·σ + b·ε − c`.
    pub(super) fn residual_of(
        &self,
        s: usize,
        sigma: &[f64; 3],
        eps0: &[f64; 3],
        de: &[f64; 3],
    ) -> f64 {
        let row = &self.statics[s];
        let mut v = dot(&row.stress, |i| sigma[i]);
        if row.strain != [0.0; 3] {
            v += dot(&row.strain, |i| eps0[i] + de[i]);
        }
        v - self.targets[s]
    }

    /// The residuals of every row with a stress term (eq. (52)).
    pub(super) fn residual(&self, sigma: &[f64; 3], eps0: &[f64; 3], de: &[f64; 3]) -> Vec<f64> {
        (0..self.statics.len())
            .map(|s| self.residual_of(s, sigma, eps0, de))
            .collect()
    }

    /// The right-hand side of the predictor (eq. (53)): the rows linearised
    /// about the begin state with the tangent `d`, `c − a·σ − b·ε − (a·D +
    /// b)·base`.
    pub(super) fn predictor(&self, d: &Matrix3, sigma0: &[f64; 3], eps0: &[f64; 3]) -> Vec<f64> {
        self.statics
            .iter()
            .zip(&self.targets)
            .map(|(row, t)| {
                let mixed = row.strain != [0.0; 3];
                let mut v = t - dot(&row.stress, |i| sigma0[i]);
                if mixed {
                    v -= dot(&row.strain, |i| eps0[i]);
                }
                for (k, bk) in self.base.iter().enumerate() {
                    if self.fixed[k] {
                        v -= dot(&row.stress, |i| d[i][k]) * bk;
                    }
                }
                if mixed {
                    v -= dot(&row.strain, |i| self.base[i]);
                }
                v
            })
            .collect()
    }
}

/// Broyden's rank-one update of the `n × n` Jacobian `d` from the step
/// `x0 → x1` and the residuals `r0 → r1` (eq. (55)).
pub(super) fn broyden(d: &mut Matrix3, n: usize, x0: &[f64], x1: &[f64], r0: &[f64], r1: &[f64]) {
    let dx: Vec<f64> = (0..n).map(|k| x1[k] - x0[k]).collect();
    let dr: Vec<f64> = (0..n).map(|k| r1[k] - r0[k]).collect();
    let dd: f64 = dx.iter().map(|v| v * v).sum();
    if dd == 0.0 || !dd.is_finite() {
        return;
    }
    let mut u = vec![0.0; n];
    for a in 0..n {
        let jdx: f64 = (0..n).map(|b| d[a][b] * dx[b]).sum();
        u[a] = (dr[a] - jdx) / dd;
    }
    for a in 0..n {
        for b in 0..n {
            let v = d[a][b] + u[a] * dx[b];
            if v.is_finite() {
                d[a][b] = v;
            }
        }
    }
}

/// Solve `d[..n, ..n] x = b` (n ≤ 3) by LU with partial pivoting on the
/// stack (no allocation in the Newton loop), `None` when singular.
pub(super) fn solve_block(d: &Matrix3, n: usize, b: &[f64]) -> Option<Vec<f64>> {
    macro_rules! solve {
        ($n:literal) => {{
            let a = nalgebra::SMatrix::<f64, $n, $n>::from_fn(|r, c| d[r][c]);
            let scale = a.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            if scale == 0.0 || !scale.is_finite() {
                return None;
            }
            let lu = a.lu();
            let det = lu.determinant();
            if det.abs() <= 1e-13 * scale.powi($n) {
                return None;
            }
            let x = lu.solve(&nalgebra::SVector::<f64, $n>::from_column_slice(b))?;
            Some(x.iter().copied().collect())
        }};
    }
    match n {
        1 => solve!(1),
        2 => solve!(2),
        3 => solve!(3),
        _ => None,
    }
}
