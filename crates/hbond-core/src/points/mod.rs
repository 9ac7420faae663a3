//! Batched material points for a finite-element code: the MGIS contract.
//!
//! [`Points`] holds `n` independent material points that share one material,
//! fabric and numerics; each has its own cells (every orientation, no mirror
//! reduction, so any strain, shear included, may be applied) and its own
//! state. A finite-element code integrates every point from its committed
//! begin-of-step state `s0` to a trial end-of-step state `s1`
//! ([`Points::integrate`]), asks for the stress and, optionally, the
//! consistent tangent, then calls [`Points::update`] (`s0 ← s1`) after a
//! converged global iteration or [`Points::revert`] (discard `s1`) to retry.
//! A Newton iteration calls `integrate` again and again from the same `s0`:
//! each call advances the trial cells from the committed ones, exactly as
//! [`crate::Model::evaluate`] does, and never accumulates.
//!
//! The points run the one cell kernel of [`crate::kernel`] through the one
//! loop over cells of [`crate::cell_arrays`], as [`crate::Model`] does, so they
//! take every option of the model: drawn strengths and partial bonding
//! (docs/theory.md §13, each point scaling its drawn strengths by its
//! strength factor), the elliptic envelope (§13.4) and replicas.
//!
//! # The stress
//!
//! Each point's stress is the homogenized stress of docs/theory.md §7.4,
//! eqs. (41)–(42), after the cells advanced by the point's strain increment
//! with the kinematics of eqs. (6)–(8) and the event scheme of §9.1. The
//! arithmetic is that of [`crate::Model`] in the same order: a point fed the
//! increments of a `Model` (through [`crate::Model::strain_increment`]) has
//! its stress and its cells bit for bit.
//!
//! # The consistent tangent
//!
//! The tangent is `D = ∂σ1/∂Δε` at fixed `s0`: the exact derivative of the
//! stress that [`Points::integrate`] returns, the operator that gives a
//! global Newton its quadratic convergence. It is eq. (58) of docs/theory.md
//! §9.7,
//!
//! ```text
//! D_ij = (1/V) Σ w ∂(σV)_i/∂Δε_j − (σ_i/V) ∂V/∂ε_j ,   V = V0 det(I − ε0 − Δε),
//! ```
//!
//! with each cell's part `∂(σV)/∂Δε = M ∂(δl1, δl2)/∂Δε` rotated by eq. (40),
//! as in eq. (59), but with two differences from the tangent of the trial
//! state that [`crate::Model::evaluate`] gives:
//!
//! - `∂(δl1, δl2)/∂Δε` is the derivative of the length update itself: eq. (7)
//!   gives `−l1 (cos²θ, sin²θ, 2 sinθ cosθ)` with `l1` at the **start** of the
//!   step (eq. (59) evaluated at `s0`), eq. (8) the same times `e^(−δε_n)`;
//! - `M = ∂((σV)nn, (σV)tt)/∂(δl1, δl2)` is the derivative of the whole
//!   increment of the cell, by forward-mode differentiation through it: the
//!   passes of eq. (24), the events located inside the step by eq. (49)
//!   (their fraction moves with the increment; a force snapped to a strength
//!   is constant), the state changes of §4.2, and the equilibrium corrections
//!   of §5.6 (eqs. (30)–(31)), then eqs. (39) and (35) at the end state.
//!
//! The tangent of the trial state (eqs. (59)–(61) at `s1`) differs from this
//! one by terms of the order of the step (about 1e-4 relative at a strain
//! step of 1e-4); this one equals centred finite differences of `integrate`
//! to rounding wherever no event enters or leaves the step (tested in
//! `tests/points.rs`).
//!
//! # Failures
//!
//! An increment that is not finite, too large (a component of magnitude 0.5
//! or more, as [`crate::Model::strain_increment`] refuses), that would invert
//! a point (eq. (57)), or a stress that is not finite makes [`Points::integrate`] return a [`PointFailure`]: the first
//! failed point's index, a message and a proposed step factor below 1 (like
//! MGIS's `rdt`). `s0` of every point is untouched and the trial is
//! discarded.
//!
//! # Threads
//!
//! With the `parallel` feature, the points are spread over rayon's threads
//! (`numerics.threads`: 0 for all cores, 1 for the calling thread only, `n`
//! for a pool of `n`); with fewer points than threads, the cells of each
//! point are spread instead, in the fixed chunks of [`crate::cell_arrays`]. Each
//! point's arithmetic is the same on any thread, so the results are bitwise
//! identical for any thread count and with the feature off
//! (docs/theory.md §10.13).
//!
//! ```
//! use hbond_core::params::{Fabric, Material, Numerics};
//! use hbond_core::Points;
//!
//! let fabric = Fabric { directions: 30, ..Fabric::default() };
//! let mut pts = Points::new(Material::default(), fabric, Numerics::default(), 4)?;
//! let de = vec![[1e-4, -2e-5, 0.0]; 4];
//! let r = pts.integrate(&de, true).expect("a small increment");
//! assert!(r.stress[0][0] > 0.0);
//! let d = r.tangent.unwrap()[0];
//! assert!(d[0][0] > 0.0);
//! pts.update();
//! assert_eq!(pts.strain(2), [1e-4, -2e-5, 0.0]);
//! # Ok::<(), hbond_core::HbondError>(())
//! ```

use crate::cell_arrays::{self, CellArrays};
use crate::contact::ContactLaw;
use crate::draws::Draws;
use crate::error::{HbondError, Reason, Result};
use crate::fabric::{cell_volume, Orientations};
use crate::kernel::Cell;
use crate::model::{strain_admissible, Matrix3};
use crate::params::{Fabric, Material, Numerics};
use crate::Model;
use std::sync::Arc;

mod failure;
mod point;

pub(crate) use failure::check_increment;
use failure::Failed;
pub use failure::{FailureKind, JumpEdge, PointFailure};
use point::{law_of, scaled, Point, Shared};

/// What [`Points::integrate`] returns: each point's trial stress and, when
/// asked, its consistent tangent, borrowed from the points' buffers.
#[derive(Clone, Copy, Debug)]
pub struct Integration<'a> {
    /// The trial stress `[σ11, σ22, σ12]` of each point \[Pa\].
    pub stress: &'a [[f64; 3]],
    /// The consistent tangent `∂σ1/∂Δε` of each point (rows σ11, σ22, σ12;
    /// columns Δε11, Δε22, Δε12) \[Pa\], when asked for.
    pub tangent: Option<&'a [Matrix3]>,
}

/// `n` independent H-bond material points sharing one material, fabric and
/// numerics, each with a committed state `s0` and a trial state `s1`.
#[derive(Clone)]
pub struct Points {
    pub(crate) material: Material,
    pub(crate) fabric: Fabric,
    pub(crate) numerics: Numerics,
    pub(crate) law: ContactLaw,
    pub(crate) orient: Orientations,
    pub(crate) v0: f64,
    /// The drawn bonds of every cell (docs/theory.md §13), shared by the
    /// points (each scales them by its strength factor).
    draws: Option<Arc<Draws>>,
    pub(crate) points: Vec<Point>,
    stress_out: Vec<[f64; 3]>,
    tangent_out: Vec<Matrix3>,
    trial_valid: bool,
    #[cfg(feature = "parallel")]
    pool: Option<Arc<rayon::ThreadPool>>,
    cell_updates: u64,
}

impl std::fmt::Debug for Points {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Points")
            .field("points", &self.points.len())
            .field("cells", &self.orient.len())
            .field("trial_valid", &self.trial_valid)
            .finish()
    }
}

impl Points {
    /// `n` points of a validated material, fabric and numerics, every one at
    /// zero stress with the initial cells of docs/theory.md eq. (5).
    pub fn new(material: Material, fabric: Fabric, numerics: Numerics, n: usize) -> Result<Points> {
        let model = Model::new(material, fabric, numerics)?;
        Points::from_model(&model, n)
    }

    /// `n` copies of the committed state of `model`, for example after an
    /// isotropic consolidation. A model that simulates one mirror half
    /// (docs/theory.md §7.2) is expanded to every orientation, each cell
    /// taking its mirror partner's state, so that shear may be applied.
    pub fn from_model(model: &Model, n: usize) -> Result<Points> {
        let material = model.material().clone();
        let fabric = model.fabric().clone();
        let numerics = model.numerics().clone();
        let orient = Orientations::new(&fabric, false);
        let src = model.orientations();
        let cells = if src.mirrored {
            let mut a = CellArrays::filled(orient.len(), model.cell_arrays().get(0));
            let mut out = a.as_chunk();
            for i in 0..orient.len() {
                let slot = src.slot_of_replica(orient.index[i], orient.replica[i]);
                let c = model.cell_arrays().get(slot);
                out.set(i, &c, crate::kernel::NO_FAILURES);
            }
            a
        } else {
            model.cell_arrays().clone()
        };
        let law = law_of(&material, &numerics);
        let alpha0 = fabric.opening_angle_deg.to_radians();
        let v0 = if src.mirrored {
            let c0 = Cell::initial(&law, alpha0);
            let total_w: f64 = orient.full_weight.iter().sum();
            total_w
                * cell_volume(
                    fabric.cell_volume,
                    c0.l1(),
                    c0.l2(),
                    alpha0,
                    material.radius,
                )
        } else {
            model.initial_volume()
        };
        let strain = model.strain();
        let mut pts = Points::assemble(material, fabric, numerics, law, orient, v0)?;
        let stress = pts.stress_of_cells(&cells, &strain);
        pts.points = (0..n)
            .map(|_| Point::new(law, cells.clone(), strain, stress))
            .collect();
        pts.stress_out = vec![[0.0; 3]; n];
        pts.tangent_out = vec![[[0.0; 3]; 3]; n];
        Ok(pts)
    }

    /// The shared parts, without points.
    pub(crate) fn assemble(
        material: Material,
        fabric: Fabric,
        numerics: Numerics,
        law: ContactLaw,
        orient: Orientations,
        v0: f64,
    ) -> Result<Points> {
        let draws = Draws::for_orientations(&material, &fabric, &orient).map(Arc::new);
        #[cfg(feature = "parallel")]
        let pool = match numerics.threads {
            0 | 1 => None,
            n => Some(Arc::new(
                rayon::ThreadPoolBuilder::new()
                    .num_threads(n)
                    .build()
                    .map_err(|e| HbondError::invalid("numerics.threads", n, e.to_string()))?,
            )),
        };
        Ok(Points {
            material,
            fabric,
            numerics,
            law,
            orient,
            v0,
            draws,
            points: Vec::new(),
            stress_out: Vec::new(),
            tangent_out: Vec::new(),
            trial_valid: false,
            #[cfg(feature = "parallel")]
            pool,
            cell_updates: 0,
        })
    }

    /// Add a point (used by the snapshots).
    pub(crate) fn push_point(
        &mut self,
        factor: f64,
        cells: CellArrays,
        strain: [f64; 3],
        stress: [f64; 3],
    ) {
        let mut p = Point::new(scaled(&self.law, factor), cells, strain, stress);
        p.factor = factor;
        self.points.push(p);
        self.stress_out.push([0.0; 3]);
        self.tangent_out.push([[0.0; 3]; 3]);
    }

    /// The homogenized stress of `cells` at the total strain `e`
    /// (docs/theory.md eqs. (41)–(42)), summed as [`cell_arrays::evaluate`] does.
    pub(crate) fn stress_of_cells(&self, cells: &CellArrays, e: &[f64; 3]) -> [f64; 3] {
        let sums = cell_arrays::evaluate(&self.law, &self.orient, cells, false, false);
        if !strain_admissible(e) {
            return [f64::NAN; 3];
        }
        let v = self.v0 * ((1.0 - e[0]) * (1.0 - e[1]) - e[2] * e[2]);
        [
            sums.sigma_v[0] / v,
            sums.sigma_v[1] / v,
            sums.sigma_v[2] / v,
        ]
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// True when there is no point.
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// The material (its strengths before the points' factors).
    pub fn material(&self) -> &Material {
        &self.material
    }

    /// The fabric.
    pub fn fabric(&self) -> &Fabric {
        &self.fabric
    }

    /// The numerics.
    pub fn numerics(&self) -> &Numerics {
        &self.numerics
    }

    /// The orientations of every point (the full set).
    pub fn orientations(&self) -> &Orientations {
        &self.orient
    }

    /// Cells per point.
    pub fn cells_per_point(&self) -> usize {
        self.orient.len()
    }

    /// Cell updates performed so far (for benchmarks).
    pub fn cell_updates(&self) -> u64 {
        self.cell_updates
    }

    /// Initial volume `V0` of every point (docs/theory.md eq. (41)).
    pub fn initial_volume(&self) -> f64 {
        self.v0
    }

    /// Integrate every point from its committed state `s0` by its own total
    /// strain increment `de[i] = [Δε11, Δε22, Δε12]` into the trial state
    /// `s1`, and return each trial stress and, with `tangent`, each
    /// consistent tangent `∂σ1/∂Δε` at fixed `s0` (module docs).
    ///
    /// Calling it again discards the previous trial: every call starts from
    /// `s0`. On failure the first failed point is reported; no point's `s0`
    /// changes and the trial is discarded.
    pub fn integrate(
        &mut self,
        de: &[[f64; 3]],
        tangent: bool,
    ) -> Result<Integration<'_>, PointFailure> {
        self.trial_valid = false;
        let n = self.points.len();
        if de.len() != n {
            return Err(PointFailure {
                point: de.len().min(n),
                kind: FailureKind::WrongLength,
                message: format!("{} strain increments for {} points", de.len(), n),
                step_factor: 0.5,
            });
        }
        let sh = Shared {
            kin: self.numerics.kinematics,
            orient: &self.orient,
            limits: self.draws.as_deref().map(|d| d.limits.as_slice()),
            v0: self.v0,
        };
        let cells = self.orient.len();
        let threads = self.numerics.threads;
        let (points, s_out, t_out) = (
            &mut self.points,
            &mut self.stress_out,
            &mut self.tangent_out,
        );
        #[cfg(feature = "parallel")]
        {
            use rayon::prelude::*;
            let mut run = move || {
                let nt = rayon::current_num_threads();
                if threads == 1 || nt == 1 {
                    sequential(points, de, s_out, t_out, sh, tangent, false);
                } else if n >= 2 * nt {
                    // 64 pieces per thread, of `len` points each: the
                    // points' costs differ (a sliding cell costs several
                    // passes, a collapsed one almost none), and larger
                    // pieces left one thread idle at the end. A minimum
                    // length alone let rayon's adaptive splitting run
                    // pieces of a hundred points and more, and one thread
                    // then waited 100-150 µs of a 1.7 ms call for the other
                    // (`cargo bench --bench points`); the maximum makes
                    // the pieces that size.
                    let len = n.div_ceil(64 * nt).max(1);
                    points
                        .par_iter_mut()
                        .zip(de.par_iter())
                        .zip(s_out.par_iter_mut().zip(t_out.par_iter_mut()))
                        .with_min_len(len)
                        .with_max_len(len)
                        .for_each(|((p, d), (s, t))| p.integrate(sh, d, tangent, s, t, false));
                } else {
                    let spread = cells >= cell_arrays::PARALLEL_THRESHOLD;
                    sequential(points, de, s_out, t_out, sh, tangent, spread);
                }
            };
            match &self.pool {
                Some(pool) => pool.install(run),
                None => run(),
            }
        }
        #[cfg(not(feature = "parallel"))]
        {
            let _ = (threads, cells);
            sequential(points, de, s_out, t_out, sh, tangent, false);
        }
        self.cell_updates += (n * cells) as u64;
        if let Some((i, f)) = self
            .points
            .iter()
            .enumerate()
            .find_map(|(i, p)| p.failed.as_ref().map(|f| (i, f)))
        {
            return Err(f.at(i));
        }
        self.trial_valid = true;
        Ok(Integration {
            stress: &self.stress_out,
            tangent: tangent.then_some(&self.tangent_out[..]),
        })
    }

    /// Make the trial state of the last successful [`Points::integrate`] the
    /// committed state of every point (`s0 ← s1`). Returns `false`, and does
    /// nothing, when there is no such trial (none yet, or it was reverted,
    /// failed or already committed).
    pub fn update(&mut self) -> bool {
        if !self.trial_valid {
            return false;
        }
        for p in &mut self.points {
            p.commit();
        }
        self.trial_valid = false;
        true
    }

    /// Discard the trial state (`s1`); the committed state is unchanged.
    pub fn revert(&mut self) {
        self.trial_valid = false;
    }

    /// True when a successful [`Points::integrate`] has not been committed
    /// or reverted yet.
    pub fn has_trial(&self) -> bool {
        self.trial_valid
    }

    /// Locate the brittle jump of each point along a path of increments
    /// (docs/theory.md §9.5): the increments `de(s) = start + s (to − start)`,
    /// `s ∈ [0, 1]`, each integrated from the committed state `s0` as
    /// [`Points::integrate`] does (`start` absent: `de(s) = s to`, from `s0`
    /// itself). For each point, the fraction `s ∈ (0, 1]` just past its
    /// jump's `edge`: with [`JumpEdge::First`], its first new event, the
    /// increment `de(s)` setting off more events (cells with a bond failure
    /// or a collapse, [`Points::trial_events`]) than `de(0)`; with
    /// [`JumpEdge::Last`], its whole jump, `de(s)` setting off at least the
    /// events of `de(1)`. `de(s − w)` does not, to a bracket width
    /// `w ≤ 2^−bisections`. `None` for a point whose `de(1)` sets off no
    /// more events than `de(0)`.
    ///
    /// Without `start`, the fractions at which the cells' bonds failed
    /// inside the increment `to` (eq. (49)) give the first bracket, so that
    /// a few integrations locate it; otherwise the path is bisected. It is
    /// the location of the jump between the two sides of an oscillating
    /// global Newton iteration (`start` and `to` its two iterates,
    /// [`JumpEdge::Last`]), or of the first event of a step
    /// ([`JumpEdge::First`]), that a finite-element code commits before
    /// restoring the equilibrium by relaxation.
    ///
    /// Only the points with new events are searched (every integration
    /// counts in [`Points::cell_updates`]); the trial state is
    /// discarded (as by [`Points::revert`]) and [`Points::trial_events`]
    /// keeps the counts of the last [`Points::integrate`]. An increment that
    /// cannot be integrated (see [`Points::integrate`]) is reported as
    /// [`Points::integrate`] reports it, for the first such point.
    pub fn locate_jump(
        &mut self,
        to: &[[f64; 3]],
        start: Option<&[[f64; 3]]>,
        bisections: u32,
        edge: JumpEdge,
    ) -> Result<Vec<Option<f64>>, PointFailure> {
        self.trial_valid = false;
        let n = self.points.len();
        for (name, len) in [("to", Some(to.len())), ("start", start.map(<[_]>::len))] {
            if let Some(len) = len.filter(|&l| l != n) {
                return Err(PointFailure {
                    point: len.min(n),
                    kind: FailureKind::WrongLength,
                    message: format!("{len} strain increments `{name}` for {n} points"),
                    step_factor: 0.5,
                });
            }
        }
        let sh = Shared {
            kin: self.numerics.kinematics,
            orient: &self.orient,
            limits: self.draws.as_deref().map(|d| d.limits.as_slice()),
            v0: self.v0,
        };
        let mut out: Vec<(Result<Option<f64>, Failed>, u64)> = vec![(Ok(None), 0); n];
        type Found = (Result<Option<f64>, Failed>, u64);
        let one = |(i, (p, o)): (usize, (&mut Point, &mut Found))| {
            *o = p.locate_jump(sh, &to[i], start.map(|a| &a[i]), bisections, edge);
        };
        let points = &mut self.points;
        #[cfg(feature = "parallel")]
        {
            use rayon::prelude::*;
            let threads = self.numerics.threads;
            let mut run = || {
                if threads == 1 || rayon::current_num_threads() == 1 {
                    points
                        .iter_mut()
                        .zip(out.iter_mut())
                        .enumerate()
                        .for_each(one);
                } else {
                    points
                        .par_iter_mut()
                        .zip(out.par_iter_mut())
                        .enumerate()
                        .for_each(one);
                }
            };
            match &self.pool {
                Some(pool) => pool.install(run),
                None => run(),
            }
        }
        #[cfg(not(feature = "parallel"))]
        points
            .iter_mut()
            .zip(out.iter_mut())
            .enumerate()
            .for_each(one);
        let integrations: u64 = out.iter().map(|o| o.1).sum();
        self.cell_updates += integrations * self.orient.len() as u64;
        out.into_iter()
            .enumerate()
            .map(|(i, (r, _))| r.map_err(|f| f.at(i)))
            .collect()
    }

    /// Scale the three bond strengths (`Rnc`, `Rnt`, `Rs`, docs/theory.md
    /// eq. (17)) of each point by its factor: how a finite-element model
    /// places an imperfection. The factors replace the previous ones (each
    /// starts at 1) and take effect at the next integration; the trial is
    /// discarded. Each must be finite and positive.
    pub fn set_strength_factors(&mut self, factors: &[f64]) -> Result<()> {
        if factors.len() != self.points.len() {
            return Err(HbondError::invalid(
                "strength_factor",
                format!("{} values", factors.len()),
                Reason::Inconsistent(format!(
                    "needs one factor per point ({})",
                    self.points.len()
                )),
            ));
        }
        if let Some((i, f)) = factors
            .iter()
            .enumerate()
            .find(|(_, f)| !(f.is_finite() && **f > 0.0))
        {
            return Err(HbondError::invalid(
                format!("strength_factor[{i}]"),
                f,
                Reason::OutOfRange("must be finite and positive".into()),
            ));
        }
        for (p, &f) in self.points.iter_mut().zip(factors) {
            p.factor = f;
            p.law = scaled(&self.law, f);
        }
        self.trial_valid = false;
        Ok(())
    }

    /// Cells of point `i` whose bonds failed or that collapsed in the last
    /// successful [`Points::integrate`]: the events that make the response
    /// jump (docs/theory.md §9.5). A driver compares them on the two sides
    /// of a jump, as the mixed-control driver does.
    pub fn trial_events(&self, i: usize) -> usize {
        self.points[i].trial_events
    }

    /// The strength factor of point `i`.
    pub fn strength_factor(&self, i: usize) -> f64 {
        self.points[i].factor
    }

    /// Committed stress `[σ11, σ22, σ12]` of point `i` \[Pa\].
    pub fn stress(&self, i: usize) -> [f64; 3] {
        self.points[i].stress
    }

    /// Committed strain `[ε11, ε22, ε12]` of point `i`.
    pub fn strain(&self, i: usize) -> [f64; 3] {
        self.points[i].strain
    }

    /// Committed volume `V0 det(I − ε)` of point `i` (docs/theory.md eq. (41)).
    pub fn volume(&self, i: usize) -> f64 {
        let e = self.points[i].strain;
        self.v0 * ((1.0 - e[0]) * (1.0 - e[1]) - e[2] * e[2])
    }

    /// Committed cells of point `i`.
    pub fn cell_arrays(&self, i: usize) -> &CellArrays {
        &self.points[i].state
    }

    /// Bond failure ratio of point `i` (docs/theory.md §7.5, eq. (43)): the
    /// weighted fraction of failed bonds, as [`Model::record`] reports it.
    pub fn bond_failure_ratio(&self, i: usize) -> f64 {
        let a = &self.points[i].state;
        let mut total_w = 0.0;
        let mut failed = [0.0; 3];
        for k in 0..a.len() {
            let w = self.orient.weight[k];
            total_w += w;
            if let Some(m) = a.failed1[k] {
                failed[m.index()] += 4.0 * w;
            }
            if let Some(m) = a.failed2[k] {
                failed[m.index()] += 2.0 * w;
            }
        }
        for f in &mut failed {
            *f /= 6.0 * total_w;
        }
        failed.iter().sum()
    }

    /// Weight fraction of the cells of point `i` that carry stress (not
    /// collapsed, docs/theory.md §6.1), as [`Model::active_fraction`].
    pub fn active_fraction(&self, i: usize) -> f64 {
        let a = &self.points[i].state;
        let (mut t, mut w) = (0.0, 0.0);
        for k in 0..a.len() {
            t += self.orient.weight[k];
            if !a.collapsed[k] {
                w += self.orient.weight[k];
            }
        }
        w / t
    }
}

/// Integrate the points one after the other (each point's cells spread over
/// the threads with `spread`).
#[allow(clippy::too_many_arguments)]
fn sequential(
    points: &mut [Point],
    de: &[[f64; 3]],
    s_out: &mut [[f64; 3]],
    t_out: &mut [Matrix3],
    sh: Shared<'_>,
    tangent: bool,
    spread: bool,
) {
    for (((p, d), s), t) in points
        .iter_mut()
        .zip(de)
        .zip(s_out.iter_mut())
        .zip(t_out.iter_mut())
    {
        p.integrate(sh, d, tangent, s, t, spread);
    }
}
