//! The integrate / update / revert contract of a material point, shared by
//! [`Model`] (one point, with the driver's extras: the mirror reduction,
//! replicas, the failure log and tracked cells) and [`Points`] (a batch for
//! a finite-element code). It is the behaviour-integration contract of
//! MFront's generic interface (MGIS): integrate from the committed state
//! `s0` into a trial state `s1`, then commit (`s0 ← s1`) or revert.
//!
//! Both implementations run the one cell kernel of [`crate::kernel`] through
//! the one loop over cells of [`crate::cell_arrays`], and refuse the same
//! increments with the same [`PointFailure`]: a non-finite increment, one
//! beyond the small-strain kinematics (docs/theory.md §9.3), one that would
//! invert the point (eq. (57)), and a non-finite stress. Neither returns a
//! NaN stress, and neither commits silently: [`Integrator::update`] says
//! whether there was a trial to commit.
//!
//! The tangent differs by design. [`Points`] return the consistent tangent
//! `∂σ1/∂Δε` at fixed `s0` (docs/theory.md eq. (58)); [`Model`] returns the
//! tangent of its trial state (eqs. (59)–(61)), which its mixed-control
//! driver uses.

use crate::model::Matrix3;
use crate::points::{check_increment, FailureKind, Integration, PointFailure};
use crate::{Model, Points};

/// A set of material points that integrate, commit and revert (module docs).
pub trait Integrator {
    /// Number of material points.
    fn points(&self) -> usize;

    /// Integrate every point from its committed state by its own strain
    /// increment `de[i] = [Δε11, Δε22, Δε12]` into the trial state, and return
    /// the trial stresses and, with `tangent`, the tangents. Every call
    /// starts again from the committed state. On failure nothing changes.
    fn integrate(
        &mut self,
        de: &[[f64; 3]],
        tangent: bool,
    ) -> Result<Integration<'_>, PointFailure>;

    /// Commit the trial state of the last successful [`Integrator::integrate`];
    /// `false`, and nothing done, when there is none.
    fn update(&mut self) -> bool;

    /// Discard the trial state; the committed state is unchanged.
    fn revert(&mut self);
}

impl Integrator for Points {
    fn points(&self) -> usize {
        self.len()
    }

    fn integrate(
        &mut self,
        de: &[[f64; 3]],
        tangent: bool,
    ) -> Result<Integration<'_>, PointFailure> {
        Points::integrate(self, de, tangent)
    }

    fn update(&mut self) -> bool {
        Points::update(self)
    }

    fn revert(&mut self) {
        Points::revert(self)
    }
}

impl Integrator for Model {
    fn points(&self) -> usize {
        1
    }

    fn integrate(
        &mut self,
        de: &[[f64; 3]],
        tangent: bool,
    ) -> Result<Integration<'_>, PointFailure> {
        self.discard_trial();
        let [d] = de else {
            return Err(PointFailure {
                point: de.len().min(1),
                kind: FailureKind::WrongLength,
                message: format!("{} strain increments for 1 point", de.len()),
                step_factor: 0.5,
            });
        };
        check_increment(&self.strain(), d).map_err(|f| f.at(0))?;
        let s = self.evaluate(*d, tangent);
        if s.iter().any(|x| !x.is_finite()) {
            self.discard_trial();
            return Err(PointFailure {
                point: 0,
                kind: FailureKind::NonFiniteStress,
                message: "the strain increment gives a non-finite stress".into(),
                step_factor: 0.5,
            });
        }
        let (stress, tangent): (&[f64; 3], Option<&Matrix3>) = self.trial_parts();
        Ok(Integration {
            stress: std::slice::from_ref(stress),
            tangent: tangent.map(std::slice::from_ref),
        })
    }

    fn update(&mut self) -> bool {
        let had = self.has_trial();
        self.commit();
        had
    }

    fn revert(&mut self) {
        self.discard_trial();
    }
}
