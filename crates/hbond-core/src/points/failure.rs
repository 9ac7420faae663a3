//! The failure of a material point (the MGIS error report): its kind, the
//! message and the proposed step factor, and the check of an increment
//! before it is integrated (docs/theory.md §9.3, eq. (57)).
use crate::error::sci;
use crate::model::strain_admissible;
use thiserror::Error;

/// Why a point could not be integrated.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum FailureKind {
    /// A component of the increment is NaN or infinite. Cutting the step
    /// does not help: the caller's increment is wrong.
    NonFiniteIncrement,
    /// A component of the increment has a magnitude of 0.5 or more, beyond
    /// the small-strain kinematics (docs/theory.md §9.3). Use a smaller step.
    IncrementTooLarge,
    /// The total strain would invert the point: `I − ε` would no longer be
    /// positive definite (docs/theory.md eq. (57)). The step factor brings
    /// the strain back inside.
    Inverted,
    /// The stress is not finite. Use a smaller step.
    NonFiniteStress,
    /// The caller gave a number of increments other than the number of
    /// points; `point` is the first index without a match.
    WrongLength,
}

/// Which edge of each point's jump [`crate::Points::locate_jump`] locates along its
/// path of increments `de(s)`, `s ∈ [0, 1]`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum JumpEdge {
    /// Just past the first new event: `de(s)` sets off more events than
    /// `de(0)`. Where an increment's first event, or a cascade, starts.
    First,
    /// Just past the whole jump: `de(s)` sets off at least the events of
    /// `de(1)`. The side past the jump between two Newton iterates.
    Last,
}

/// The failure of one point in [`crate::Points::integrate`]: the MGIS error report.
#[derive(Clone, Debug, PartialEq, Error)]
#[error("material point {point}: {message} (proposed step factor {step})", step = sci(*step_factor))]
pub struct PointFailure {
    /// Index of the first point that failed.
    pub point: usize,
    /// Why.
    pub kind: FailureKind,
    /// The message, in the terms of docs/theory.md.
    pub message: String,
    /// The proposed factor on the step, in `(0, 1)`, like MGIS's `rdt`.
    pub step_factor: f64,
}

/// A point's failure, before it is reported.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Failed {
    pub(super) kind: FailureKind,
    pub(super) message: String,
    pub(super) step_factor: f64,
}

/// Check the increment `de` of a point at the committed strain `e`: finite,
/// within the small-strain kinematics (docs/theory.md §9.3), and not
/// inverting the point (eq. (57)). The refusal carries its kind, message and
/// proposed step factor.
pub(crate) fn check_increment(e: &[f64; 3], de: &[f64; 3]) -> Result<(), Failed> {
    let fail = |kind, message, step_factor| {
        Err(Failed {
            kind,
            message,
            step_factor,
        })
    };
    if let Some(k) = (0..3).find(|&k| !de[k].is_finite()) {
        return fail(
            FailureKind::NonFiniteIncrement,
            format!(
                "strain increment component {k} is {}: it must be finite",
                de[k]
            ),
            0.5,
        );
    }
    let big = de.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    if big >= 0.5 {
        return fail(
            FailureKind::IncrementTooLarge,
            format!(
                "a strain increment component of magnitude {} is beyond the \
                 small-strain kinematics: each must lie in (−0.5, 0.5)",
                sci(big)
            ),
            (0.45 / big).min(0.9),
        );
    }
    let total = [e[0] + de[0], e[1] + de[1], e[2] + de[2]];
    if !strain_admissible(&total) {
        let t = admissible_fraction(e, de);
        return fail(
            FailureKind::Inverted,
            crate::error::StageFailure::of_strain(&total).to_string(),
            (0.5 * t).clamp(1e-6, 0.5),
        );
    }
    Ok(())
}

impl Failed {
    /// The report of point `point`.
    pub(crate) fn at(&self, point: usize) -> PointFailure {
        PointFailure {
            point,
            kind: self.kind,
            message: self.message.clone(),
            step_factor: self.step_factor,
        }
    }
}

/// The largest `t ∈ [0, 1]` with `e + t de` admissible (eq. (57)), by bisection.
fn admissible_fraction(e: &[f64; 3], de: &[f64; 3]) -> f64 {
    let at = |t: f64| [e[0] + t * de[0], e[1] + t * de[1], e[2] + t * de[2]];
    let (mut lo, mut hi) = (0.0, 1.0);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if strain_admissible(&at(mid)) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    lo
}
