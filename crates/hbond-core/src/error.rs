//! Typed errors of the core.
//!
//! Every error names what went wrong in the user's terms: a parameter by its
//! scene path (`material.bond.strength.shear`), or a stage by its name, the
//! step and the strain reached.

use thiserror::Error;

/// A number in a message: `0` for zero, else in scientific notation with
/// seven significant digits (`3.399863e-2`).
pub fn sci(x: f64) -> String {
    if x == 0.0 {
        "0".into()
    } else {
        format!("{x:.6e}")
    }
}

/// Any error the model can report.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum HbondError {
    /// A parameter is out of its valid range, non-finite, or inconsistent.
    #[error("invalid value for `{field}`: {value}: {reason}")]
    InvalidParameter {
        /// The parameter's dotted scene path, e.g. `fabric.directions`.
        field: String,
        /// The offending value, as written.
        value: String,
        /// Why it is refused, with the valid range.
        reason: String,
    },
    /// A loading stage could not be continued. The results up to `step` are kept.
    #[error(
        "stage `{stage}` stopped at step {step}: {reason} \
         (strain reached: eps11 = {e11}, eps22 = {e22}, eps12 = {e12})",
        e11 = sci(strain[0]), e22 = sci(strain[1]), e12 = sci(strain[2])
    )]
    StageFailed {
        /// The stage's name.
        stage: String,
        /// The last step reported (global step counter): the last one
        /// completed, or the failed step itself when part of it was committed
        /// and reported as a partial step.
        step: usize,
        /// The macroscopic strain reached `[e11, e22, e12]`: that of the last
        /// step reported.
        strain: [f64; 3],
        /// Why the stage could not be held.
        reason: String,
    },
    /// The run was interrupted by its observer (for example Ctrl-C).
    #[error("interrupted after step {step} of stage `{stage}`")]
    Interrupted {
        /// The stage being run.
        stage: String,
        /// The last step completed.
        step: usize,
    },
    /// The observer (an output writer) refused a record.
    #[error("{0}")]
    Observer(String),
}

impl HbondError {
    /// Shorthand for [`HbondError::InvalidParameter`].
    pub fn invalid(
        field: impl Into<String>,
        value: impl ToString,
        reason: impl Into<String>,
    ) -> Self {
        HbondError::InvalidParameter {
            field: field.into(),
            value: value.to_string(),
            reason: reason.into(),
        }
    }
}

/// Result alias of the core.
pub type Result<T, E = HbondError> = std::result::Result<T, E>;
