//! One run of a sweep: how it ended ([`SweepStatus`]), its summary row
//! ([`SweepRow`], the columns of `sweep.csv` and of the DataFrame of
//! `hbond.sweep`), and running one combination into that row ([`run_one`]).

use super::Combination;
use crate::output::{RunResult, RunStatus};
use crate::run::{run_scene, RunError, RunOptions};
use crate::scene::Scene;
use hbond_core::FailureMode;
use serde::{Deserialize, Serialize};
use std::time::Instant;

/// How one run of a sweep ended: the `status` column of `sweep.csv`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SweepStatus {
    /// Every stage ran to its end.
    Completed,
    /// A stage could not be held; the run's results up to there are kept.
    Failed,
    /// Stopped by the user.
    Interrupted,
    /// The model refused the scene when it was built; nothing was run. (A
    /// sweep validates every combination first and refuses to start when
    /// one is invalid, so this is rare.)
    Invalid,
}

impl SweepStatus {
    /// `completed`, `failed`, `interrupted` or `invalid`.
    pub fn as_str(self) -> &'static str {
        match self {
            SweepStatus::Completed => "completed",
            SweepStatus::Failed => "failed",
            SweepStatus::Interrupted => "interrupted",
            SweepStatus::Invalid => "invalid",
        }
    }
}

impl From<RunStatus> for SweepStatus {
    fn from(s: RunStatus) -> Self {
        match s {
            RunStatus::Completed => SweepStatus::Completed,
            RunStatus::Failed => SweepStatus::Failed,
            RunStatus::Interrupted => SweepStatus::Interrupted,
        }
    }
}

/// The outcome of one run of a sweep: a row of `sweep.csv`, and a row of
/// the DataFrame of `hbond.sweep`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SweepRow {
    /// The combination that was run.
    pub combination: Combination,
    /// How the run ended.
    pub status: SweepStatus,
    /// The summary's peak `q` \[Pa\] (its extreme, with its sign).
    pub peak_q: Option<f64>,
    /// Total `ε11` at the peak.
    pub peak_eps11: Option<f64>,
    /// `ε11` at the peak, from the start of the peak's stage.
    pub peak_eps11_stage: Option<f64>,
    /// `q` of the last state \[Pa\].
    pub final_q: Option<f64>,
    /// Total `ε11` of the last state.
    pub final_eps11: Option<f64>,
    /// Volumetric strain of the last state.
    pub final_eps_v: Option<f64>,
    /// Bond failure ratio of the last state (docs/theory.md eq. (43)).
    pub final_bond_failure_ratio: Option<f64>,
    /// Failure events by mode: compression, traction, shear.
    pub failures: [usize; 3],
    /// Steps computed.
    pub steps: usize,
    /// The run's count of directions: the one `fabric.directions: auto`
    /// chose (docs/theory.md §11.1), or the one given; 0 when an `auto`
    /// run stopped before choosing.
    pub directions: usize,
    /// Wall time of the run \[s\] (the only column that is not reproducible).
    pub wall_time_s: f64,
    /// Why the run did not complete; empty when it did.
    pub message: String,
}

/// The columns of `sweep.csv` after `run,dir,label` and the swept keys, in
/// order; [`SweepRow::fields`] gives them.
pub const SWEEP_COLUMNS: [&str; 16] = [
    "status",
    "peak_q",
    "peak_eps11",
    "peak_eps11_stage",
    "final_q",
    "final_eps11",
    "final_eps_v",
    "final_bond_failure_ratio",
    "failed_compression",
    "failed_traction",
    "failed_shear",
    "failures_total",
    "steps",
    "directions",
    "wall_time_s",
    "message",
];

/// A value of a [`SweepRow`] column.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Field<'a> {
    /// Text: the status and the message.
    Text(&'a str),
    /// A number; `None` when the run has none (empty in the CSV, NaN in a
    /// DataFrame).
    Float(Option<f64>),
    /// A count.
    Int(usize),
}

impl Field<'_> {
    /// The CSV text: floats in their shortest form that reads back to the
    /// same bits.
    pub fn text(&self) -> String {
        match self {
            Field::Text(s) => (*s).to_string(),
            Field::Float(Some(x)) => x.to_string(),
            Field::Float(None) => String::new(),
            Field::Int(n) => n.to_string(),
        }
    }
}

impl SweepRow {
    /// A row for `combination` before it runs: completed, nothing measured.
    pub fn new(combination: Combination) -> SweepRow {
        SweepRow {
            combination,
            status: SweepStatus::Completed,
            peak_q: None,
            peak_eps11: None,
            peak_eps11_stage: None,
            final_q: None,
            final_eps11: None,
            final_eps_v: None,
            final_bond_failure_ratio: None,
            failures: [0; 3],
            steps: 0,
            directions: 0,
            wall_time_s: 0.0,
            message: String::new(),
        }
    }

    /// The row of a run: the figures of its result (when it produced one)
    /// and its error (when it did not complete).
    pub fn of_run(
        combination: Combination,
        result: Option<&RunResult>,
        outcome: &Result<(), RunError>,
    ) -> SweepRow {
        let mut row = SweepRow::new(combination);
        if let Some(r) = result {
            let s = &r.summary;
            row.status = s.status.into();
            if let Some(f) = &s.final_state {
                row.peak_q = Some(s.peak.q);
                row.peak_eps11 = Some(s.peak.eps11);
                row.peak_eps11_stage = Some(s.peak.eps11_stage);
                row.final_q = Some(f.q);
                row.final_eps11 = Some(f.strain[0]);
                row.final_eps_v = Some(f.eps_v);
                row.final_bond_failure_ratio = Some(f.bond_failure_ratio);
            }
            row.failures = [
                s.failures.by_mode(FailureMode::Compression),
                s.failures.by_mode(FailureMode::Traction),
                s.failures.by_mode(FailureMode::Shear),
            ];
            row.steps = s.steps;
            row.directions = r.scene.fabric.directions;
        }
        if let Err(e) = outcome {
            if result.is_none() {
                row.status = match e {
                    RunError::Scene(_) => SweepStatus::Invalid,
                    _ if e.is_interrupt() => SweepStatus::Interrupted,
                    _ => SweepStatus::Failed,
                };
            }
            row.message = e.to_string();
        }
        row
    }

    /// The columns of [`SWEEP_COLUMNS`] with their values.
    pub fn fields(&self) -> Vec<(&'static str, Field<'_>)> {
        let f = Field::Float;
        let values = [
            Field::Text(self.status.as_str()),
            f(self.peak_q),
            f(self.peak_eps11),
            f(self.peak_eps11_stage),
            f(self.final_q),
            f(self.final_eps11),
            f(self.final_eps_v),
            f(self.final_bond_failure_ratio),
            Field::Int(self.failures[0]),
            Field::Int(self.failures[1]),
            Field::Int(self.failures[2]),
            Field::Int(self.failures.iter().sum()),
            Field::Int(self.steps),
            Field::Int(self.directions),
            f(Some(self.wall_time_s)),
            Field::Text(&self.message),
        ];
        SWEEP_COLUMNS.iter().copied().zip(values).collect()
    }

    /// The CSV record: `run,dir,label`, the values, then [`Self::fields`].
    pub fn record(&self) -> Vec<String> {
        let c = &self.combination;
        let mut rec = vec![c.run.to_string(), c.dir.clone(), c.label.clone()];
        rec.extend(c.values.iter().cloned());
        rec.extend(self.fields().iter().map(|(_, v)| v.text()));
        rec
    }

    /// The row of a CSV record written by [`Self::record`]: `run,dir,label`,
    /// the values of the swept keys (as many as the record has beyond the
    /// other columns), then [`SWEEP_COLUMNS`]. Every float reads back to
    /// the bits that were written; an empty float is `None`. The error names
    /// the column and the value refused.
    pub fn from_record<S: AsRef<str>>(record: &[S]) -> Result<SweepRow, String> {
        let fixed = 3 + SWEEP_COLUMNS.len();
        if record.len() < fixed {
            return Err(format!(
                "{} fields where a row has at least {fixed} (run, dir, label, the swept values, {})",
                record.len(),
                SWEEP_COLUMNS.join(", ")
            ));
        }
        let text = |i: usize| record[i].as_ref();
        let n = record.len() - fixed;
        let int = |i: usize, name: &str| {
            text(i)
                .parse::<usize>()
                .map_err(|_| format!("`{name}`: `{}` is not a whole number", text(i)))
        };
        let float = |i: usize, name: &str| -> Result<Option<f64>, String> {
            match text(i) {
                "" => Ok(None),
                t => t
                    .parse::<f64>()
                    .map(Some)
                    .map_err(|_| format!("`{name}`: `{t}` is not a number")),
            }
        };
        let at = |name: &str| 3 + n + SWEEP_COLUMNS.iter().position(|c| *c == name).unwrap_or(0);
        let status = match text(at("status")) {
            "completed" => SweepStatus::Completed,
            "failed" => SweepStatus::Failed,
            "interrupted" => SweepStatus::Interrupted,
            "invalid" => SweepStatus::Invalid,
            other => {
                return Err(format!(
                    "`status`: `{other}` is not one of completed, failed, interrupted, invalid"
                ))
            }
        };
        let failures = [
            int(at("failed_compression"), "failed_compression")?,
            int(at("failed_traction"), "failed_traction")?,
            int(at("failed_shear"), "failed_shear")?,
        ];
        let total = int(at("failures_total"), "failures_total")?;
        if total != failures.iter().sum::<usize>() {
            return Err(format!(
                "`failures_total`: {total} is not the sum of the failures by mode ({})",
                failures.iter().sum::<usize>()
            ));
        }
        Ok(SweepRow {
            combination: Combination {
                run: int(0, "run")?,
                dir: text(1).to_string(),
                label: text(2).to_string(),
                values: (3..3 + n).map(|i| text(i).to_string()).collect(),
            },
            status,
            peak_q: float(at("peak_q"), "peak_q")?,
            peak_eps11: float(at("peak_eps11"), "peak_eps11")?,
            peak_eps11_stage: float(at("peak_eps11_stage"), "peak_eps11_stage")?,
            final_q: float(at("final_q"), "final_q")?,
            final_eps11: float(at("final_eps11"), "final_eps11")?,
            final_eps_v: float(at("final_eps_v"), "final_eps_v")?,
            final_bond_failure_ratio: float(
                at("final_bond_failure_ratio"),
                "final_bond_failure_ratio",
            )?,
            failures,
            steps: int(at("steps"), "steps")?,
            directions: int(at("directions"), "directions")?,
            wall_time_s: float(at("wall_time_s"), "wall_time_s")?
                .ok_or_else(|| "`wall_time_s`: empty".to_string())?,
            message: text(at("message")).to_string(),
        })
    }
}

/// Run one combination's resolved `scene` with `opts` (a directory to
/// stream the run's files into, an interrupt flag, whether to keep the
/// rows) and measure its row. The run's own error is in the row, never
/// returned: a failing run does not stop a sweep.
pub fn run_one(
    scene: &Scene,
    combination: &Combination,
    opts: RunOptions<'_>,
) -> (SweepRow, Option<RunResult>) {
    let t0 = Instant::now();
    let (result, outcome) = match run_scene(scene, opts) {
        Ok(r) => (Some(r), Ok(())),
        Err(f) => (f.partial.map(|r| *r), Err(f.error)),
    };
    let mut row = SweepRow::of_run(combination.clone(), result.as_ref(), &outcome);
    if result.is_none() && scene.directions_auto.is_none() {
        row.directions = scene.fabric.directions;
    }
    row.wall_time_s = t0.elapsed().as_secs_f64();
    (row, result)
}

/// The header of `sweep.csv`: `run,dir,label`, the keys, then
/// [`SWEEP_COLUMNS`].
pub fn header(keys: &[String]) -> Vec<String> {
    let mut h: Vec<String> = vec!["run".into(), "dir".into(), "label".into()];
    h.extend(keys.iter().cloned());
    h.extend(SWEEP_COLUMNS.iter().map(|s| s.to_string()));
    h
}
