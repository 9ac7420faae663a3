//! Typed errors of the core.
//!
//! Every error names what went wrong in the user's terms: a parameter by its
//! scene path (`material.bond.strength.shear`, a [`FieldPath`]) with the kind
//! of refusal ([`Reason`]), or a stage by its name, the step and the strain
//! reached with why it stopped ([`StageFailure`]). Callers match on these
//! kinds; the messages (their `Display`) read as the CLI prints them.

use std::fmt;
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

/// One step of a [`FieldPath`].
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub enum Segment {
    /// A key of a map: `material`, `strength`.
    Key(String),
    /// An index into a list: the `1` of `stages[1]`.
    Index(usize),
}

/// The path of a field in a scene, or of an argument: `fabric.directions`,
/// `stages[1].steps`, `strength_factor[3]`.
///
/// It displays as it is written in a scene, and is read back from that
/// form ([`FieldPath::parse`], or `From<&str>`), so that a path built by
/// hand and one built segment by segment are equal. It compares equal to
/// its written form (`path == "fabric.directions"`).
#[derive(Clone, Debug, Default, PartialEq, Eq, Hash)]
pub struct FieldPath {
    segments: Vec<Segment>,
}

impl FieldPath {
    /// The path of one key: `FieldPath::key("material")`.
    pub fn key(key: impl Into<String>) -> FieldPath {
        FieldPath {
            segments: vec![Segment::Key(key.into())],
        }
    }

    /// This path followed by the key `key`: `material` → `material.radius`.
    pub fn then(mut self, key: impl Into<String>) -> FieldPath {
        self.segments.push(Segment::Key(key.into()));
        self
    }

    /// This path followed by the index `i`: `stages` → `stages[2]`.
    pub fn at(mut self, i: usize) -> FieldPath {
        self.segments.push(Segment::Index(i));
        self
    }

    /// Read a path in its written form. Each `.`-separated part is a key,
    /// followed by any number of `[i]` indices; a part that is not of this
    /// form (an index that is not a number, say) is kept whole as a key.
    pub fn parse(text: &str) -> FieldPath {
        let mut segments = Vec::new();
        if text.is_empty() {
            return FieldPath { segments };
        }
        for part in text.split('.') {
            match split_indices(part) {
                Some((key, indices)) => {
                    if !key.is_empty() {
                        segments.push(Segment::Key(key.to_string()));
                    }
                    segments.extend(indices.into_iter().map(Segment::Index));
                }
                None => segments.push(Segment::Key(part.to_string())),
            }
        }
        FieldPath { segments }
    }

    /// The segments, from the root.
    pub fn segments(&self) -> &[Segment] {
        &self.segments
    }

    /// The first key: `material` for `material.bond.fraction`.
    pub fn root(&self) -> Option<&str> {
        match self.segments.first() {
            Some(Segment::Key(k)) => Some(k),
            _ => None,
        }
    }

    /// The last key: `fraction` for `material.bond.fraction`.
    pub fn leaf(&self) -> Option<&str> {
        self.segments.iter().rev().find_map(|s| match s {
            Segment::Key(k) => Some(k.as_str()),
            Segment::Index(_) => None,
        })
    }

    /// The same path under another first key: a front end that names an
    /// argument differently (the C interface's `f` for the core's
    /// `strength_factor`) renames the root, and keeps the rest.
    pub fn with_root(&self, root: impl Into<String>) -> FieldPath {
        let mut segments = self.segments.clone();
        match segments.first_mut() {
            Some(Segment::Key(k)) => *k = root.into(),
            _ => segments.insert(0, Segment::Key(root.into())),
        }
        FieldPath { segments }
    }

    /// True when `prefix` is this path or one of its ancestors.
    pub fn starts_with(&self, prefix: &FieldPath) -> bool {
        self.segments.starts_with(&prefix.segments)
    }
}

/// `name[1][2]` as `("name", [1, 2])`, or `None` when the brackets do not
/// hold numbers.
fn split_indices(part: &str) -> Option<(&str, Vec<usize>)> {
    let Some(open) = part.find('[') else {
        return Some((part, Vec::new()));
    };
    let (key, mut rest) = part.split_at(open);
    let mut indices = Vec::new();
    while !rest.is_empty() {
        let inner = rest.strip_prefix('[')?;
        let close = inner.find(']')?;
        indices.push(inner[..close].parse().ok()?);
        rest = &inner[close + 1..];
    }
    Some((key, indices))
}

impl fmt::Display for FieldPath {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, s) in self.segments.iter().enumerate() {
            match s {
                Segment::Key(k) if i == 0 => f.write_str(k)?,
                Segment::Key(k) => write!(f, ".{k}")?,
                Segment::Index(n) => write!(f, "[{n}]")?,
            }
        }
        Ok(())
    }
}

impl From<&str> for FieldPath {
    fn from(text: &str) -> Self {
        FieldPath::parse(text)
    }
}

impl From<String> for FieldPath {
    fn from(text: String) -> Self {
        FieldPath::parse(&text)
    }
}

impl From<&String> for FieldPath {
    fn from(text: &String) -> Self {
        FieldPath::parse(text)
    }
}

impl From<FieldPath> for String {
    fn from(path: FieldPath) -> Self {
        path.to_string()
    }
}

impl PartialEq<str> for FieldPath {
    fn eq(&self, other: &str) -> bool {
        *self == FieldPath::parse(other)
    }
}

impl PartialEq<&str> for FieldPath {
    fn eq(&self, other: &&str) -> bool {
        *self == FieldPath::parse(other)
    }
}

/// Why a value is refused: the kind, for callers to match on, and the
/// words of the message, which say the valid range.
#[derive(Clone, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum Reason {
    /// NaN or infinite where a finite number is needed ("must be a finite
    /// number").
    NotFinite,
    /// Zero or negative where a positive number is needed ("must be > 0").
    NotPositive,
    /// Outside its admissible range; the message gives the range and why.
    OutOfRange(String),
    /// A count beyond what the model, the machine or the run can take
    /// (steps per stage, orientations, cells, material points).
    TooMany(String),
    /// In conflict with another field or with the object it is given to:
    /// a lower bound above its upper bound, a number of values other than
    /// the number of points, two controls of one component.
    Inconsistent(String),
    /// A name that is not one of the choices.
    UnknownChoice(String),
    /// A stress the material can never carry (docs/theory.md §9.3).
    Unreachable(String),
    /// Any other refusal, in words.
    Other(String),
}

impl Reason {
    /// The message's words.
    pub fn message(&self) -> &str {
        match self {
            Reason::NotFinite => "must be a finite number",
            Reason::NotPositive => "must be > 0",
            Reason::OutOfRange(m)
            | Reason::TooMany(m)
            | Reason::Inconsistent(m)
            | Reason::UnknownChoice(m)
            | Reason::Unreachable(m)
            | Reason::Other(m) => m,
        }
    }
}

impl fmt::Display for Reason {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.message())
    }
}

impl From<&str> for Reason {
    fn from(m: &str) -> Self {
        Reason::Other(m.into())
    }
}

impl From<String> for Reason {
    fn from(m: String) -> Self {
        Reason::Other(m)
    }
}

impl From<Reason> for String {
    fn from(r: Reason) -> Self {
        r.to_string()
    }
}

/// Why a stress could not be held by bracketing its one free strain
/// component ([`StageFailure::NotHeld`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum HoldFailure {
    /// The response to a trial strain is not finite.
    NonFiniteResponse,
    /// Every cell has collapsed: the specimen carries no stress.
    Collapsed,
    /// No strain increment within ±0.5 reaches the target.
    OutOfReach,
    /// The response jumps across the target without a bond failure or a
    /// collapse to commit.
    Jump,
}

impl fmt::Display for HoldFailure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            HoldFailure::NonFiniteResponse => "the response is not finite",
            HoldFailure::Collapsed => "every cell has collapsed, so the specimen carries no stress",
            HoldFailure::OutOfReach => {
                "no strain increment within ±0.5 reaches it (has the specimen lost all its cells?)"
            }
            HoldFailure::Jump => {
                "the response jumps across it without a bond failure or a collapse"
            }
        })
    }
}

/// Why a stage stopped ([`HbondError::StageFailed`]), by kind
/// (docs/theory.md §9.4–9.6, eq. (57)).
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum StageFailure {
    /// The constraint rows, by their labels, do not determine the strain
    /// increment.
    Undetermined {
        /// The labels of the three rows (`sigma22`, `eps11`, …).
        rows: Vec<String>,
    },
    /// The strain increment gives a non-finite stress.
    NonFiniteStress,
    /// The strain would invert the specimen: `I − ε` is no longer positive
    /// definite (eq. (57)).
    Inverted {
        /// The total strain `[e11, e22, e12]` that would be reached.
        strain: [f64; 3],
    },
    /// Newton on several rows with a stress term did not converge.
    NotHeldTogether {
        /// Each row's label and its target \[Pa\].
        targets: Vec<(String, f64)>,
        /// The iterations allowed (`numerics.max_iterations`).
        iterations: usize,
    },
    /// The one row with a stress term could not be held.
    NotHeld {
        /// The row's label.
        label: String,
        /// Its target \[Pa\].
        target: f64,
        /// Why.
        cause: HoldFailure,
    },
    /// A failure cascade could not be relaxed to equilibrium (§9.5).
    CascadeNotRelaxed {
        /// The relaxation increments tried.
        relaxations: usize,
    },
    /// The state reached is not finite.
    NonFiniteState,
}

impl StageFailure {
    /// Why the strain `e` gives no finite stress: it inverts the specimen
    /// (eq. (57)), or else the stress itself is not finite.
    pub fn of_strain(e: &[f64; 3]) -> StageFailure {
        if crate::model::strain_admissible(e) {
            StageFailure::NonFiniteStress
        } else {
            StageFailure::Inverted { strain: *e }
        }
    }
}

impl fmt::Display for StageFailure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            StageFailure::Undetermined { rows } => write!(
                f,
                "the constraint rows {} do not determine the strain increment",
                rows.join(", ")
            ),
            StageFailure::NonFiniteStress => {
                f.write_str("the strain increment gives a non-finite stress")
            }
            StageFailure::Inverted { strain: e } => write!(
                f,
                "the strain increment would invert the specimen: I − ε is no longer positive \
                 definite (eps11 = {}, eps22 = {}, eps12 = {}), so V = V0 det(I − ε) \
                 vanishes",
                sci(e[0]),
                sci(e[1]),
                sci(e[2])
            ),
            StageFailure::NotHeldTogether {
                targets,
                iterations,
            } => {
                let held: Vec<String> = targets
                    .iter()
                    .map(|(l, t)| format!("{l} = {} Pa", sci(*t)))
                    .collect();
                let labels: Vec<&str> = targets.iter().map(|(l, _)| l.as_str()).collect();
                write!(
                    f,
                    "the stresses {} cannot be held together: Newton on {} did not converge in {} iterations",
                    held.join(", "),
                    labels.join(", "),
                    iterations
                )
            }
            StageFailure::NotHeld {
                label,
                target,
                cause,
            } => write!(
                f,
                "the stress {label} = {} Pa cannot be held: {cause}",
                sci(*target)
            ),
            StageFailure::CascadeNotRelaxed { relaxations } => write!(
                f,
                "equilibrium could not be restored after {relaxations} relaxations of a failure cascade"
            ),
            StageFailure::NonFiniteState => f.write_str("the state became non-finite"),
        }
    }
}

/// Any error the model can report.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum HbondError {
    /// A parameter is out of its valid range, non-finite, or inconsistent.
    #[error("invalid value for `{field}`: {value}: {reason}")]
    InvalidParameter {
        /// The parameter's scene path, e.g. `fabric.directions`.
        field: FieldPath,
        /// The offending value, as written.
        value: String,
        /// Why it is refused, with the valid range.
        reason: Reason,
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
        reason: StageFailure,
    },
    /// The run was interrupted by its observer (for example Ctrl-C).
    #[error("interrupted after step {step} of stage `{stage}`")]
    Interrupted {
        /// The stage being run.
        stage: String,
        /// The last step completed.
        step: usize,
    },
}

impl HbondError {
    /// Shorthand for [`HbondError::InvalidParameter`]: the field by its
    /// path (a `&str` in its written form, or a [`FieldPath`]), the value as
    /// written, and the reason (a [`Reason`], or words, which are
    /// [`Reason::Other`]).
    pub fn invalid(
        field: impl Into<FieldPath>,
        value: impl ToString,
        reason: impl Into<Reason>,
    ) -> Self {
        HbondError::InvalidParameter {
            field: field.into(),
            value: value.to_string(),
            reason: reason.into(),
        }
    }

    /// The field of an [`HbondError::InvalidParameter`].
    pub fn field(&self) -> Option<&FieldPath> {
        match self {
            HbondError::InvalidParameter { field, .. } => Some(field),
            _ => None,
        }
    }
}

/// Result alias of the core.
pub type Result<T, E = HbondError> = std::result::Result<T, E>;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_path_reads_back_its_written_form() {
        for text in [
            "fabric.directions",
            "stages[1].e11.strain",
            "strength_factor[3]",
            "n",
            "m[1][2].k",
        ] {
            assert_eq!(FieldPath::parse(text).to_string(), text);
        }
        let built = FieldPath::key("stages").at(1).then("e11").then("strain");
        assert_eq!(built, "stages[1].e11.strain");
        assert_eq!(
            built.segments()[1],
            Segment::Index(1),
            "an index is a segment of its own"
        );
        assert_eq!(built.root(), Some("stages"));
        assert_eq!(built.leaf(), Some("strain"));
    }

    #[test]
    fn a_part_that_is_not_a_key_with_indices_is_kept_whole() {
        let p = FieldPath::parse("de[0, 1]");
        assert_eq!(p.segments(), &[Segment::Key("de[0, 1]".into())]);
        assert_eq!(p.to_string(), "de[0, 1]");
    }

    #[test]
    fn a_renamed_root_keeps_the_rest_of_the_path() {
        let p = FieldPath::key("strength_factor").at(4);
        assert_eq!(p.with_root("f").to_string(), "f[4]");
        assert!(p.starts_with(&FieldPath::key("strength_factor")));
        assert!(!p.starts_with(&FieldPath::key("f")));
    }

    #[test]
    fn the_shorthand_keeps_the_message_and_gives_the_kind() {
        let e = HbondError::invalid("material.radius", -1.0, Reason::NotPositive);
        assert_eq!(
            e.to_string(),
            "invalid value for `material.radius`: -1: must be > 0"
        );
        let HbondError::InvalidParameter { field, reason, .. } = &e else {
            panic!("{e:?}")
        };
        assert_eq!(*field, "material.radius");
        assert_eq!(*reason, Reason::NotPositive);
        let words = HbondError::invalid("n", 0, "at least one point");
        assert!(matches!(
            words,
            HbondError::InvalidParameter {
                reason: Reason::Other(_),
                ..
            }
        ));
    }

    #[test]
    fn stage_failures_read_as_before() {
        let e = HbondError::StageFailed {
            stage: "pull".into(),
            step: 3,
            strain: [1e-3, 0.0, 0.0],
            reason: StageFailure::NotHeld {
                label: "sigma22".into(),
                target: -2e6,
                cause: HoldFailure::Collapsed,
            },
        };
        assert_eq!(
            e.to_string(),
            "stage `pull` stopped at step 3: the stress sigma22 = -2.000000e6 Pa cannot be held: \
             every cell has collapsed, so the specimen carries no stress \
             (strain reached: eps11 = 1.000000e-3, eps22 = 0, eps12 = 0)"
        );
        let together = StageFailure::NotHeldTogether {
            targets: vec![("sigma11".into(), 1e5), ("sigma22".into(), 2e5)],
            iterations: 25,
        };
        assert_eq!(
            together.to_string(),
            "the stresses sigma11 = 1.000000e5 Pa, sigma22 = 2.000000e5 Pa cannot be held \
             together: Newton on sigma11, sigma22 did not converge in 25 iterations"
        );
    }
}
