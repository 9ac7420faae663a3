//! Parameter sweeps: axes of values, their combinations, one summary row
//! per run and the streaming `sweep.csv`.
//!
//! An [`Axis`] is one dimension of a sweep: a single scene key and its
//! values (`--set KEY=V1,V2`), or a group of *linked* keys that move
//! together (`--link K1,K2=V1,V2`: the keys are zipped, not crossed, so a
//! linked group is one axis). A [`Sweep`] is the Cartesian product of its
//! axes, the last varying fastest; each [`Combination`] has its run number,
//! label and directory name. [`Sweep::resolve`] validates every
//! combination's scene before anything runs and refuses the sweep with the
//! list of invalid combinations. [`run_one`] runs one combination into a
//! [`SweepRow`], and [`SweepCsv`] writes the rows to `sweep.csv` as they
//! finish, flushed, so an interrupted sweep keeps its rows.
//!
//! The `hbond sweep` command (which runs the combinations in parallel with
//! rayon) and the wheel's `hbond.sweep` (threads or Dask tasks) share all
//! of it, so that both give the same rows for the same grid.

use crate::output::{OutputError, RunResult, RunStatus};
use crate::run::{run_scene, RunError, RunOptions};
use crate::scene::{self, Scene, SceneError};
use hbond_core::FailureMode;
use serde::{Deserialize, Serialize};
use std::fs::File;
use std::io;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Why a sweep cannot run, or could not write its files.
#[derive(Debug, thiserror::Error)]
pub enum SweepError {
    /// An axis is malformed: no values, a key swept twice, or a linked
    /// value without one part per key.
    #[error("{0}")]
    Axis(String),
    /// Some combinations make an invalid scene; nothing was run.
    #[error("{}", render_invalid(.invalid, *.total))]
    Invalid {
        /// The invalid combinations, in run order.
        invalid: Vec<Invalid>,
        /// The number of combinations of the sweep.
        total: usize,
    },
    /// The sweep directory or `sweep.csv` could not be written.
    #[error(transparent)]
    Output(#[from] OutputError),
    /// A file of a sweep directory (`sweep.csv`, `sweep.yaml`, a run's
    /// files) could not be read back.
    #[error("cannot read {}: {reason}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// Why, with the line when there is one.
        reason: String,
    },
    /// The output directory of a sweep is not usable: it is a file, or it
    /// holds a sweep or a run that was neither resumed nor replaced.
    #[error("{0}")]
    Dir(String),
    /// A sweep asked to resume differs from the one in its directory (its
    /// grid or its scene); the message names what differs.
    #[error("cannot resume the sweep in {}: {what}", dir.display())]
    Mismatch {
        /// The sweep directory.
        dir: PathBuf,
        /// What differs, with both values.
        what: String,
    },
}

/// A combination whose scene is invalid.
#[derive(Clone, Debug, PartialEq)]
pub struct Invalid {
    /// Its run number.
    pub run: usize,
    /// Its label, `key=value, ...`.
    pub label: String,
    /// Why its scene is refused.
    pub error: SceneError,
}

/// At most this many invalid combinations are listed in a message.
const LISTED: usize = 100;

fn render_invalid(invalid: &[Invalid], total: usize) -> String {
    let mut s = format!(
        "{} of {} combinations make an invalid scene; nothing was run:",
        invalid.len(),
        total
    );
    for i in invalid.iter().take(LISTED) {
        s.push_str(&format!("\n  run {} ({}): {}", i.run, i.label, i.error));
    }
    if invalid.len() > LISTED {
        s.push_str(&format!("\n  ... and {} more", invalid.len() - LISTED));
    }
    s
}

/// One axis of a sweep: one key, or a group of linked keys, and its points.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Axis {
    /// The dotted scene paths: one for `--set`, one or more for `--link`.
    pub keys: Vec<String>,
    /// The points of the axis; each has one value (a YAML scalar) per key.
    pub points: Vec<Vec<String>>,
}

impl Axis {
    /// One key and its values.
    pub fn single(key: impl Into<String>, values: Vec<String>) -> Axis {
        Axis {
            keys: vec![key.into()],
            points: values.into_iter().map(|v| vec![v]).collect(),
        }
    }

    /// Linked keys and their points, checked: at least one key, no key
    /// twice, at least one point, one value per key in every point.
    pub fn linked(keys: Vec<String>, points: Vec<Vec<String>>) -> Result<Axis, SweepError> {
        let a = Axis { keys, points };
        a.check()?;
        Ok(a)
    }

    /// The number of points.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// True when the axis has no point.
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    fn name(&self) -> String {
        self.keys.join(",")
    }

    fn check(&self) -> Result<(), SweepError> {
        if self.keys.is_empty() || self.keys.iter().any(|k| k.trim().is_empty()) {
            return Err(SweepError::Axis(format!(
                "`{}`: an empty key; give dotted scene paths such as material.bond.strength.shear",
                self.name()
            )));
        }
        for (i, k) in self.keys.iter().enumerate() {
            if self.keys[..i].contains(k) {
                return Err(SweepError::Axis(format!(
                    "`{k}` is linked to itself: a key appears once in a link"
                )));
            }
        }
        if self.points.is_empty() {
            return Err(SweepError::Axis(format!(
                "`{}`: no values; give at least one",
                self.name()
            )));
        }
        for p in &self.points {
            if p.len() != self.keys.len() {
                return Err(SweepError::Axis(format!(
                    "`{}`: the point {} has {} values for {} keys; give one value for every key, or one for all",
                    self.name(),
                    p.join(":"),
                    p.len(),
                    self.keys.len()
                )));
            }
            if let Some(k) = self.keys.iter().zip(p).find(|(_, v)| v.trim().is_empty()) {
                return Err(SweepError::Axis(format!("`{}`: an empty value", k.0)));
            }
        }
        Ok(())
    }
}

/// Split `text` on `sep` outside brackets and braces, trimming the parts.
fn split_top(text: &str, sep: char) -> Vec<String> {
    let mut parts = Vec::new();
    let (mut depth, mut cur) = (0i32, String::new());
    for ch in text.chars() {
        match ch {
            '[' | '{' => depth += 1,
            ']' | '}' => depth -= 1,
            _ => {}
        }
        if ch == sep && depth == 0 {
            parts.push(cur.trim().to_string());
            cur.clear();
        } else {
            cur.push(ch);
        }
    }
    parts.push(cur.trim().to_string());
    parts
}

/// Parse `KEY=V1,V2,...` (`hbond sweep --set`) into an axis; commas inside
/// brackets do not split, so `output.track_orientations_deg=[45, 49],[71]`
/// has two values.
pub fn parse_set(s: &str) -> Result<Axis, String> {
    let (key, vals) = scene::parse_assignment(s)?;
    let values = split_top(&vals, ',');
    if values.iter().any(String::is_empty) {
        return Err(format!("`{s}` has an empty value; write KEY=V1,V2,..."));
    }
    Ok(Axis::single(key, values))
}

/// Parse `K1,K2,...=V1,V2,...` (`hbond sweep --link`) into one axis of
/// linked keys: each value goes to every key, and a value `A:B:...` (one
/// part per key) gives each key its own, so `a,b=1:2,3:4` runs `a=1, b=2`
/// then `a=3, b=4`.
pub fn parse_link(s: &str) -> Result<Axis, String> {
    let (keys, vals) = scene::parse_assignment(s)?;
    let keys = split_top(&keys, ',');
    let mut points = Vec::new();
    for v in split_top(&vals, ',') {
        if v.is_empty() {
            return Err(format!(
                "`{s}` has an empty value; write K1,K2=V1,V2,... or K1,K2=A1:B1,A2:B2,..."
            ));
        }
        let parts = split_top(&v, ':');
        points.push(if parts.len() == 1 {
            vec![v; keys.len()]
        } else if parts.len() == keys.len() {
            parts
        } else {
            return Err(format!(
                "`{s}`: the value `{v}` has {} parts for {} keys; give one part per key \
                 (K1,K2=A:B) or one value for all",
                parts.len(),
                keys.len()
            ));
        });
    }
    Axis::linked(keys, points).map_err(|e| e.to_string())
}

/// One run of a sweep: its number, label, directory and values.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Combination {
    /// Run number, from 0, in the order of the product.
    pub run: usize,
    /// The run's directory name, `007_shear=8e5_traction=3e5`.
    pub dir: String,
    /// `shear=8e5, traction=3e5`: short keys (see [`Sweep::short_names`]).
    pub label: String,
    /// The value of every key of the sweep, in the order of
    /// [`Sweep::keys`].
    pub values: Vec<String>,
}

/// A sweep: the Cartesian product of its axes, the last axis varying
/// fastest.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Sweep {
    axes: Vec<Axis>,
    combinations: Vec<Combination>,
}

impl Sweep {
    /// The product of `axes`, checked: every axis well formed and no key
    /// swept twice. No axis gives a single run with the scene as it is.
    pub fn new(axes: Vec<Axis>) -> Result<Sweep, SweepError> {
        let mut seen: Vec<&str> = Vec::new();
        for a in &axes {
            a.check()?;
            for k in &a.keys {
                if seen.contains(&k.as_str()) {
                    return Err(SweepError::Axis(format!(
                        "`{k}` is swept twice; give its values once (link it to move it with another key)"
                    )));
                }
                seen.push(k);
            }
        }
        let shorts = short_names(&axes);
        let mut points: Vec<Vec<&[String]>> = vec![Vec::new()];
        for a in &axes {
            points = points
                .into_iter()
                .flat_map(|prefix| {
                    a.points.iter().map(move |p| {
                        let mut q = prefix.clone();
                        q.push(p.as_slice());
                        q
                    })
                })
                .collect();
        }
        let width = points.len().saturating_sub(1).to_string().len().max(3);
        let combinations = points
            .into_iter()
            .enumerate()
            .map(|(run, p)| {
                let values: Vec<String> = p.into_iter().flatten().cloned().collect();
                let pairs: Vec<String> = shorts
                    .iter()
                    .zip(&values)
                    .map(|(k, v)| format!("{k}={v}"))
                    .collect();
                Combination {
                    run,
                    dir: sanitize(&format!("{run:0width$}_{}", pairs.join("_"))),
                    label: pairs.join(", "),
                    values,
                }
            })
            .collect();
        Ok(Sweep { axes, combinations })
    }

    /// The axes.
    pub fn axes(&self) -> &[Axis] {
        &self.axes
    }

    /// Every key, axis by axis: the parameter columns of `sweep.csv`.
    pub fn keys(&self) -> Vec<String> {
        self.axes.iter().flat_map(|a| a.keys.clone()).collect()
    }

    /// The combinations, in run order.
    pub fn combinations(&self) -> &[Combination] {
        &self.combinations
    }

    /// The number of runs.
    pub fn len(&self) -> usize {
        self.combinations.len()
    }

    /// True for a sweep without runs (never: no axis gives one run).
    pub fn is_empty(&self) -> bool {
        self.combinations.is_empty()
    }

    /// The overrides of a combination: `fixed`, then its own values.
    pub fn overrides(&self, fixed: &[(String, String)], c: &Combination) -> Vec<(String, String)> {
        fixed
            .iter()
            .cloned()
            .chain(self.keys().into_iter().zip(c.values.iter().cloned()))
            .collect()
    }

    /// The scene of every combination: the scene `text` (YAML) with the
    /// `fixed` overrides, then the combination's values. Every combination
    /// is validated before any runs; when one or more are invalid, the
    /// error lists them all with their messages.
    pub fn resolve(
        &self,
        text: &str,
        fixed: &[(String, String)],
    ) -> Result<Vec<Scene>, SweepError> {
        let mut scenes = Vec::with_capacity(self.len());
        let mut invalid = Vec::new();
        for c in &self.combinations {
            match scene::from_str_with(text, &self.overrides(fixed, c)) {
                Ok(s) => scenes.push(s),
                Err(error) => invalid.push(Invalid {
                    run: c.run,
                    label: c.label.clone(),
                    error,
                }),
            }
        }
        if invalid.is_empty() {
            Ok(scenes)
        } else {
            Err(SweepError::Invalid {
                invalid,
                total: self.len(),
            })
        }
    }

    /// The short name of every key in labels and directory names: its last
    /// segment, or the whole key when two keys share a last segment.
    pub fn short_names(&self) -> Vec<String> {
        short_names(&self.axes)
    }
}

fn short_names(axes: &[Axis]) -> Vec<String> {
    let keys: Vec<&String> = axes.iter().flat_map(|a| &a.keys).collect();
    let last = |k: &str| k.rsplit('.').next().unwrap_or(k).to_string();
    keys.iter()
        .map(|k| {
            let l = last(k);
            if keys.iter().filter(|b| last(b) == l).count() > 1 {
                (*k).clone()
            } else {
                l
            }
        })
        .collect()
}

fn sanitize(s: &str) -> String {
    s.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || matches!(c, '.' | '-' | '+' | '=' | '_') {
                c
            } else {
                '_'
            }
        })
        .collect()
}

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

fn csv_err(path: &Path) -> impl Fn(csv::Error) -> OutputError + '_ {
    move |e| OutputError::Io {
        path: path.to_path_buf(),
        source: io::Error::other(e),
    }
}

fn io_err(path: &Path) -> impl Fn(io::Error) -> OutputError + '_ {
    move |source| OutputError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// `sweep.csv`, written as the runs finish: the header when created, then
/// each row as it comes, flushed, so that a sweep killed half-way leaves
/// the rows of the runs that finished (in the order they finished).
/// [`SweepCsv::finish`] rewrites the file in run order at the end.
pub struct SweepCsv {
    path: PathBuf,
    keys: Vec<String>,
    writer: csv::Writer<File>,
}

impl SweepCsv {
    /// Create (or truncate) the file at `path` and write its header.
    pub fn create(path: &Path, keys: &[String]) -> Result<SweepCsv, OutputError> {
        let f = File::create(path).map_err(io_err(path))?;
        let mut writer = csv::Writer::from_writer(f);
        writer.write_record(header(keys)).map_err(csv_err(path))?;
        writer.flush().map_err(io_err(path))?;
        Ok(SweepCsv {
            path: path.to_path_buf(),
            keys: keys.to_vec(),
            writer,
        })
    }

    /// Go on with `sweep.csv` at `path`: rewrite it with its header and
    /// `rows` (in run order; written beside it and renamed over it), then
    /// append to it, as [`SweepCsv::create`] would have.
    pub fn reopen(
        path: &Path,
        keys: &[String],
        rows: &[SweepRow],
    ) -> Result<SweepCsv, OutputError> {
        let mut sorted: Vec<&SweepRow> = rows.iter().collect();
        sorted.sort_by_key(|r| r.combination.run);
        let tmp = path.with_extension("csv.partial");
        write_csv(&tmp, keys, sorted.iter().copied())?;
        std::fs::rename(&tmp, path).map_err(io_err(path))?;
        let f = std::fs::OpenOptions::new()
            .append(true)
            .open(path)
            .map_err(io_err(path))?;
        Ok(SweepCsv {
            path: path.to_path_buf(),
            keys: keys.to_vec(),
            writer: csv::Writer::from_writer(f),
        })
    }

    /// The file's path.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Append one row and flush it to the file.
    pub fn append(&mut self, row: &SweepRow) -> Result<(), OutputError> {
        self.writer
            .write_record(row.record())
            .map_err(csv_err(&self.path))?;
        self.writer.flush().map_err(io_err(&self.path))
    }

    /// Rewrite the file with `rows` sorted by run number: written beside it
    /// and renamed over it, so the file is whole at every moment.
    pub fn finish(self, rows: &[SweepRow]) -> Result<(), OutputError> {
        let SweepCsv { path, keys, writer } = self;
        drop(writer);
        let mut sorted: Vec<&SweepRow> = rows.iter().collect();
        sorted.sort_by_key(|r| r.combination.run);
        let tmp = path.with_extension("csv.partial");
        write_csv(&tmp, &keys, sorted.iter().copied())?;
        std::fs::rename(&tmp, &path).map_err(io_err(&path))
    }
}

/// Read `sweep.csv` back: its swept keys (the columns between `label` and
/// `status`) and its rows, in the file's order. A last line without its
/// newline is the row a killed sweep was writing, and is left out; any
/// other malformed line is an error naming it.
pub fn read_csv(path: &Path) -> Result<(Vec<String>, Vec<SweepRow>), SweepError> {
    let bad = |reason: String| SweepError::Read {
        path: path.to_path_buf(),
        reason,
    };
    let bytes = std::fs::read(path).map_err(|e| bad(e.to_string()))?;
    let torn = !bytes.is_empty() && !bytes.ends_with(b"\n");
    let mut reader = csv::ReaderBuilder::new()
        .flexible(true)
        .from_reader(bytes.as_slice());
    let head: Vec<String> = reader
        .headers()
        .map_err(|e| bad(e.to_string()))?
        .iter()
        .map(String::from)
        .collect();
    let fixed = 3 + SWEEP_COLUMNS.len();
    if head.len() < fixed
        || head[..3] != ["run", "dir", "label"]
        || head[head.len() - SWEEP_COLUMNS.len()..] != SWEEP_COLUMNS
    {
        return Err(bad(format!(
            "its header `{}` is not that of a sweep (run,dir,label, the swept keys, {})",
            head.join(","),
            SWEEP_COLUMNS.join(",")
        )));
    }
    let keys = head[3..head.len() - SWEEP_COLUMNS.len()].to_vec();
    let records: Vec<csv::StringRecord> = reader
        .records()
        .collect::<Result<_, _>>()
        .map_err(|e| bad(e.to_string()))?;
    let whole = records.len() - usize::from(torn && !records.is_empty());
    let mut rows = Vec::with_capacity(whole);
    for rec in &records[..whole] {
        let line = rec.position().map_or(0, |p| p.line());
        let fields: Vec<&str> = rec.iter().collect();
        if fields.len() != head.len() {
            return Err(bad(format!(
                "line {line} has {} fields, the header {}",
                fields.len(),
                head.len()
            )));
        }
        rows.push(SweepRow::from_record(&fields).map_err(|e| bad(format!("line {line}: {e}")))?);
    }
    Ok((keys, rows))
}

/// Write a whole `sweep.csv`: the header, then `rows` in the order given.
pub fn write_csv<'a>(
    path: &Path,
    keys: &[String],
    rows: impl IntoIterator<Item = &'a SweepRow>,
) -> Result<(), OutputError> {
    let mut w = csv::Writer::from_path(path).map_err(csv_err(path))?;
    w.write_record(header(keys)).map_err(csv_err(path))?;
    for r in rows {
        w.write_record(r.record()).map_err(csv_err(path))?;
    }
    w.flush().map_err(io_err(path))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn axis(key: &str, values: &[&str]) -> Axis {
        Axis::single(key, values.iter().map(|v| v.to_string()).collect())
    }

    #[test]
    fn set_axes_split_on_top_level_commas() {
        let a = parse_set("output.track_orientations_deg=[45, 49],[71]").unwrap();
        assert_eq!(a.points, vec![vec!["[45, 49]"], vec!["[71]"]]);
        let a = parse_set("material.bond.strength.shear=4e5, 6e5,8e5").unwrap();
        assert_eq!(a.keys, vec!["material.bond.strength.shear"]);
        assert_eq!(a.points, vec![vec!["4e5"], vec!["6e5"], vec!["8e5"]]);
        assert!(parse_set("a=1,,2").is_err());
        assert!(parse_set("a").is_err());
    }

    #[test]
    fn a_link_gives_every_key_each_value_or_one_part_each() {
        let a = parse_link("stages[0].pressure,stages[1].lateral_stress=1e5,2e5").unwrap();
        assert_eq!(
            a.keys,
            vec!["stages[0].pressure", "stages[1].lateral_stress"]
        );
        assert_eq!(a.points, vec![vec!["1e5", "1e5"], vec!["2e5", "2e5"]]);
        let a = parse_link("a,b=1:2,3:4").unwrap();
        assert_eq!(a.points, vec![vec!["1", "2"], vec!["3", "4"]]);
        let e = parse_link("a,b=1:2:3").unwrap_err();
        assert!(e.contains("3 parts for 2 keys"), "{e}");
        assert!(parse_link("a,a=1")
            .unwrap_err()
            .contains("linked to itself"));
        assert!(parse_link("a,b=").is_err());
    }

    #[test]
    fn a_linked_group_is_one_axis_of_the_product() {
        let s = Sweep::new(vec![
            axis("x", &["1", "2", "3"]),
            parse_link("a,b=10:20,30:40").unwrap(),
        ])
        .unwrap();
        assert_eq!(s.len(), 6);
        assert_eq!(s.keys(), vec!["x", "a", "b"]);
        let c = s.combinations();
        assert_eq!(c[0].values, vec!["1", "10", "20"]);
        assert_eq!(c[1].values, vec!["1", "30", "40"]);
        assert_eq!(c[5].values, vec!["3", "30", "40"]);
        assert_eq!(c[1].label, "x=1, a=30, b=40");
        assert_eq!(c[1].dir, "001_x=1_a=30_b=40");
    }

    #[test]
    fn a_key_swept_twice_is_refused() {
        let e = Sweep::new(vec![axis("a", &["1", "2"]), parse_link("b,a=1").unwrap()]).unwrap_err();
        assert!(e.to_string().contains("`a` is swept twice"), "{e}");
        let e = Sweep::new(vec![axis("a", &[])]).unwrap_err();
        assert!(e.to_string().contains("`a`: no values"), "{e}");
    }

    #[test]
    fn the_product_has_every_combination_once_the_last_axis_fastest() {
        let s = Sweep::new(vec![axis("a", &["1", "2"]), axis("b", &["x", "y", "z"])]).unwrap();
        let v: Vec<Vec<String>> = s.combinations().iter().map(|c| c.values.clone()).collect();
        assert_eq!(v.len(), 6);
        assert_eq!(v[0], vec!["1", "x"]);
        assert_eq!(v[5], vec!["2", "z"]);
        assert_eq!(Sweep::new(vec![]).unwrap().len(), 1);
    }

    #[test]
    fn short_names_stay_unique() {
        let s = Sweep::new(vec![
            axis("material.bond.stiffness.normal", &["1"]),
            axis("material.particle_stiffness.normal", &["1"]),
            axis("fabric.directions", &["90"]),
        ])
        .unwrap();
        assert_eq!(
            s.short_names(),
            vec![
                "material.bond.stiffness.normal",
                "material.particle_stiffness.normal",
                "directions"
            ]
        );
    }

    #[test]
    fn the_columns_are_the_fields_of_a_row() {
        let s = Sweep::new(vec![axis("a", &["1"])]).unwrap();
        let row = SweepRow::new(s.combinations()[0].clone());
        let names: Vec<&str> = row.fields().iter().map(|(n, _)| *n).collect();
        assert_eq!(names, SWEEP_COLUMNS);
        assert_eq!(row.record().len(), header(&s.keys()).len());
    }

    #[test]
    fn sweep_csv_has_each_row_as_soon_as_it_is_appended() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("sweep.csv");
        let s = Sweep::new(vec![axis("a", &["1", "2", "3"])]).unwrap();
        let row = |i: usize| {
            let mut r = SweepRow::new(s.combinations()[i].clone());
            r.peak_q = Some(0.1 + i as f64);
            r
        };
        let mut csv = SweepCsv::create(&path, &s.keys()).unwrap();
        let lines = || std::fs::read_to_string(&path).unwrap().lines().count();
        assert_eq!(lines(), 1, "the header, at once");
        csv.append(&row(2)).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        assert_eq!(text.lines().nth(1).unwrap(), row(2).record().join(","));
        csv.append(&row(0)).unwrap();
        assert_eq!(lines(), 3);
        csv.finish(&[row(2), row(0)]).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        let runs: Vec<&str> = text.lines().skip(1).map(|l| &l[..1]).collect();
        assert_eq!(runs, vec!["0", "2"], "rewritten in run order");
        assert!(text.contains(",2.1,"), "{text}");
        assert!(!dir.path().join("sweep.csv.partial").exists());
    }
}
