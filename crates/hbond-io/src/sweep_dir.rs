//! The directory of a sweep, and the rule for one that already exists.
//!
//! A sweep directory holds `sweep.csv` (one row per finished run, appended
//! and flushed as each run ends: [`SweepCsv`]), `sweep.yaml` (what was
//! swept: the axes and the base scene, [`SweepSpec`]) and, when the runs'
//! files are kept, one directory per run named by its
//! [`Combination::dir`]. `hbond sweep` and the wheel's `hbond.sweep` write
//! the same layout.
//!
//! [`open`] makes a directory ready for a sweep. An existing sweep (or a
//! run's files) is refused, naming what it holds, unless the caller
//! replaces it ([`Existing::Replace`]: those files are removed, no other)
//! or resumes it ([`Existing::Resume`]). A resumed sweep must be the same
//! sweep (the same axes and values, the same scene: the error names what
//! differs); it keeps the rows of the runs that finished and runs only the
//! others.

use crate::dir::{prepare, run_files};
use crate::output::{read_run, write_result, OutputError, RunResult, Summary};
use crate::scene::Scene;
use crate::sweep::{read_csv, Combination, Sweep, SweepCsv, SweepError, SweepRow, SweepStatus};
use serde::{Deserialize, Serialize};
use serde_yaml::Value;
use std::path::{Path, PathBuf};

/// The rows of a sweep, one per finished run.
pub const CSV_FILE: &str = "sweep.csv";

/// What was swept: [`SweepSpec`], which a resumed sweep must match.
pub const SPEC_FILE: &str = "sweep.yaml";

/// The files a kept run's directory must hold for its row to count as
/// finished when a sweep resumes.
const RUN_FILES: [&str; 4] = ["history.csv", "failures.csv", "summary.json", "scene.yaml"];

/// What a sweep was: its axes (keys and values, as given) and its base
/// scene, resolved, without its output directory. Written to `sweep.yaml`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SweepSpec {
    /// The axes of the sweep, in order.
    pub axes: Vec<crate::sweep::Axis>,
    /// The base scene every combination starts from, in the scene format.
    pub scene: Value,
}

impl SweepSpec {
    /// The spec of `sweep` over the scene `base` (its output directory left
    /// out: it does not change the runs).
    pub fn new(base: &Scene, sweep: &Sweep) -> SweepSpec {
        let mut s = base.clone();
        s.output.dir = None;
        SweepSpec {
            axes: sweep.axes().to_vec(),
            scene: s.to_plain_value(),
        }
    }

    /// Read `sweep.yaml`.
    pub fn read(path: &Path) -> Result<SweepSpec, SweepError> {
        let bad = |reason: String| SweepError::Read {
            path: path.to_path_buf(),
            reason,
        };
        let text = std::fs::read_to_string(path).map_err(|e| bad(e.to_string()))?;
        serde_yaml::from_str(&text).map_err(|e| bad(e.to_string()))
    }

    /// Write `sweep.yaml`.
    pub fn write(&self, path: &Path) -> Result<(), OutputError> {
        let io = |source| OutputError::Io {
            path: path.to_path_buf(),
            source,
        };
        let body =
            serde_yaml::to_string(self).map_err(|e| io(std::io::Error::other(e.to_string())))?;
        let text = format!(
            "# The sweep of this directory: its axes and its base scene. A resumed sweep\n\
             # (hbond sweep ... -o DIR --resume, or hbond.sweep(..., out=DIR, resume=True))\n\
             # must have the same.\n{body}"
        );
        std::fs::write(path, text).map_err(io)
    }

    /// What differs between this sweep (the directory's) and `now` (the
    /// one asked for), in words with both values; `None` when they are the
    /// same.
    pub fn difference(&self, now: &SweepSpec) -> Option<String> {
        let names =
            |s: &SweepSpec| -> Vec<String> { s.axes.iter().map(|a| a.keys.join(",")).collect() };
        let (there, here) = (names(self), names(now));
        if there != here {
            return Some(format!(
                "the swept keys are `{}` there, `{}` now",
                there.join("`, `"),
                here.join("`, `")
            ));
        }
        let points = |a: &crate::sweep::Axis| -> String {
            let p: Vec<String> = a.points.iter().map(|p| p.join(":")).collect();
            p.join(", ")
        };
        for (a, b) in self.axes.iter().zip(&now.axes) {
            if a.points != b.points {
                return Some(format!(
                    "`{}`: the values are {} there, {} now",
                    a.keys.join(","),
                    points(a),
                    points(b)
                ));
            }
        }
        value_difference("", &self.scene, &now.scene).map(|(path, there, here)| {
            format!("the scene differs at `{path}`: {there} there, {here} now")
        })
    }
}

/// The first place where two scene values differ: its dotted path (as
/// `--set` takes it) and both values, rendered.
fn value_difference(path: &str, a: &Value, b: &Value) -> Option<(String, String, String)> {
    let show = |v: Option<&Value>| match v {
        None => "absent".to_string(),
        Some(v) => serde_json::to_string(v).unwrap_or_else(|_| format!("{v:?}")),
    };
    match (a, b) {
        (Value::Mapping(x), Value::Mapping(y)) => {
            let keys = x.keys().chain(y.keys().filter(|k| !x.contains_key(*k)));
            for k in keys {
                let name = match k {
                    Value::String(s) => s.clone(),
                    other => show(Some(other)),
                };
                let sub = if path.is_empty() {
                    name
                } else {
                    format!("{path}.{name}")
                };
                match (x.get(k), y.get(k)) {
                    (Some(u), Some(v)) => {
                        if let Some(d) = value_difference(&sub, u, v) {
                            return Some(d);
                        }
                    }
                    (u, v) => return Some((sub, show(u), show(v))),
                }
            }
            None
        }
        (Value::Sequence(x), Value::Sequence(y)) => {
            for i in 0..x.len().max(y.len()) {
                let sub = format!("{path}[{i}]");
                match (x.get(i), y.get(i)) {
                    (Some(u), Some(v)) => {
                        if let Some(d) = value_difference(&sub, u, v) {
                            return Some(d);
                        }
                    }
                    (u, v) => return Some((sub, show(u), show(v))),
                }
            }
            None
        }
        _ if a == b => None,
        _ => Some((path.to_string(), show(Some(a)), show(Some(b)))),
    }
}

/// What to do with a directory that already holds a sweep or a run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Existing {
    /// Refuse it, naming what it holds (the default).
    Refuse,
    /// Remove the files of the sweep (and of its runs) first, and no other.
    Replace,
    /// Go on with the sweep it holds, which must be the same sweep.
    Resume,
}

/// How the caller asks to replace or to resume, for the messages:
/// `--force` and `--resume`, or `force=True` and `resume=True`.
#[derive(Clone, Copy, Debug)]
pub struct Hints<'a> {
    /// How to replace.
    pub force: &'a str,
    /// How to resume.
    pub resume: &'a str,
}

/// A sweep directory made ready by [`open`].
pub struct Opened {
    /// `sweep.csv`, open for the rows still to come.
    pub csv: SweepCsv,
    /// The rows of the runs that finished before (a resumed sweep), in run
    /// order; these runs are not to be run again.
    pub done: Vec<SweepRow>,
}

/// The directory of a run of a sweep.
pub fn run_dir(dir: &Path, c: &Combination) -> PathBuf {
    dir.join(&c.dir)
}

/// What `dir` holds of a sweep or a run of `sweep`: `sweep.csv`,
/// `sweep.yaml`, a run's files or figures, and the run directories that
/// hold files.
fn holdings(dir: &Path, sweep: &Sweep, old: &[SweepRow]) -> Vec<String> {
    let mut found: Vec<String> = [CSV_FILE, SPEC_FILE]
        .iter()
        .filter(|f| dir.join(f).exists())
        .map(|f| f.to_string())
        .collect();
    found.extend(run_files(dir));
    for c in sweep
        .combinations()
        .iter()
        .chain(old.iter().map(|r| &r.combination))
    {
        let name = format!("{}/", c.dir);
        if !found.contains(&name) && !run_files(&run_dir(dir, c)).is_empty() {
            found.push(name);
        }
    }
    found
}

/// Make `dir` ready for `sweep` (whose spec is `spec`) and open its
/// `sweep.csv`.
///
/// - `dir` is created when missing; a file there is an error.
/// - When it holds a sweep or a run's files: [`Existing::Refuse`] is an
///   error naming them and both ways on; [`Existing::Replace`] removes them
///   (`sweep.csv`, `sweep.yaml`, the files of the top level and of every
///   run directory, those directories when they are left empty) and no
///   other file; [`Existing::Resume`] checks that `sweep.yaml` is `spec`
///   and that every row of `sweep.csv` is the combination of its run
///   ([`SweepError::Mismatch`] names what differs), keeps the rows of the
///   runs that finished (an interrupted run's row is dropped, and with
///   `with_runs` so is a row whose run directory is not whole) and clears
///   the directories of the runs to run again.
/// - `with_runs`: the runs' files are kept, one directory per run.
pub fn open(
    dir: &Path,
    spec: &SweepSpec,
    sweep: &Sweep,
    existing: Existing,
    with_runs: bool,
    hints: Hints<'_>,
) -> Result<Opened, SweepError> {
    if dir.exists() && !dir.is_dir() {
        return Err(SweepError::Dir(format!(
            "{} is a file, not a directory; give the directory of the sweep",
            dir.display()
        )));
    }
    let csv_path = dir.join(CSV_FILE);
    let spec_path = dir.join(SPEC_FILE);
    // The rows of the sweep that is there, when its sweep.csv reads.
    let old: Vec<SweepRow> = if csv_path.exists() {
        match read_csv(&csv_path) {
            Ok((_, rows)) => rows,
            Err(e) if existing == Existing::Resume => return Err(e),
            Err(_) => Vec::new(),
        }
    } else {
        Vec::new()
    };
    let found = holdings(dir, sweep, &old);
    let mut done: Vec<SweepRow> = Vec::new();
    if !found.is_empty() {
        match existing {
            Existing::Refuse => {
                let mut list = found.iter().take(6).cloned().collect::<Vec<_>>().join(", ");
                if found.len() > 6 {
                    list.push_str(", ...");
                }
                let what = if found.iter().any(|f| f == CSV_FILE || f == SPEC_FILE) {
                    "a sweep"
                } else {
                    "the results of another run"
                };
                return Err(SweepError::Dir(format!(
                    "{} holds {what} ({list}); give another directory, {} to go on with the sweep, \
                     or {} to replace it",
                    dir.display(),
                    hints.resume,
                    hints.force
                )));
            }
            Existing::Replace => {
                crate::output::remove_files(dir, [CSV_FILE, SPEC_FILE, "sweep.csv.partial"])?;
                prepare(dir, true, hints.force).map_err(dir_error)?;
                for c in sweep
                    .combinations()
                    .iter()
                    .chain(old.iter().map(|r| &r.combination))
                {
                    let d = run_dir(dir, c);
                    if d.is_dir() {
                        prepare(&d, true, hints.force).map_err(dir_error)?;
                        // Left when the user keeps other files there.
                        let _ = std::fs::remove_dir(&d);
                    }
                }
            }
            Existing::Resume => {
                done = resumable(dir, spec, sweep, &spec_path, &csv_path, old, with_runs)?;
            }
        }
    }
    std::fs::create_dir_all(dir).map_err(|source| OutputError::Io {
        path: dir.to_path_buf(),
        source,
    })?;
    // The directories of the runs still to run: a killed run's files go.
    if with_runs {
        for c in sweep.combinations() {
            let d = run_dir(dir, c);
            if d.is_dir() && !done.iter().any(|r| r.combination.run == c.run) {
                prepare(&d, true, hints.force).map_err(dir_error)?;
            }
        }
    }
    spec.write(&spec_path)?;
    let csv = if done.is_empty() {
        SweepCsv::create(&csv_path, &sweep.keys())?
    } else {
        SweepCsv::reopen(&csv_path, &sweep.keys(), &done)?
    };
    Ok(Opened { csv, done })
}

fn dir_error(e: crate::dir::DirError) -> SweepError {
    match e {
        crate::dir::DirError::Output(o) => SweepError::Output(o),
        other => SweepError::Dir(other.to_string()),
    }
}

/// The rows of the sweep in `dir` to keep when it resumes as `sweep`.
fn resumable(
    dir: &Path,
    spec: &SweepSpec,
    sweep: &Sweep,
    spec_path: &Path,
    csv_path: &Path,
    old: Vec<SweepRow>,
    with_runs: bool,
) -> Result<Vec<SweepRow>, SweepError> {
    let mismatch = |what: String| SweepError::Mismatch {
        dir: dir.to_path_buf(),
        what,
    };
    if !spec_path.exists() {
        return Err(mismatch(format!(
            "it has no {SPEC_FILE}, which records the grid and the scene of a sweep, \
             so they cannot be checked"
        )));
    }
    if let Some(d) = SweepSpec::read(spec_path)?.difference(spec) {
        return Err(mismatch(d));
    }
    if csv_path.exists() {
        let (keys, _) = read_csv(csv_path)?;
        if keys != sweep.keys() {
            return Err(mismatch(format!(
                "{CSV_FILE} has the keys `{}`, the grid `{}`",
                keys.join("`, `"),
                sweep.keys().join("`, `")
            )));
        }
    }
    let planned = sweep.combinations();
    let mut keep: Vec<Option<SweepRow>> = vec![None; planned.len()];
    for row in old {
        let c = &row.combination;
        match planned.get(c.run) {
            Some(p) if p == c => {}
            Some(p) => {
                return Err(mismatch(format!(
                    "run {} of {CSV_FILE} is `{}`, the grid makes it `{}`",
                    c.run, c.label, p.label
                )))
            }
            None => {
                return Err(mismatch(format!(
                    "{CSV_FILE} has run {} (`{}`), the grid only {} runs",
                    c.run,
                    c.label,
                    planned.len()
                )))
            }
        }
        if row.status == SweepStatus::Interrupted {
            continue;
        }
        let ran = matches!(row.status, SweepStatus::Completed | SweepStatus::Failed);
        if with_runs && ran && !run_is_whole(&run_dir(dir, c)) {
            continue;
        }
        let run = c.run;
        keep[run] = Some(row);
    }
    Ok(keep.into_iter().flatten().collect())
}

fn run_is_whole(d: &Path) -> bool {
    RUN_FILES.iter().all(|f| d.join(f).is_file())
}

/// Write the files of a finished run of a sweep into its directory, as
/// `hbond sweep` leaves them (the scene without an output directory).
pub fn write_run(dir: &Path, c: &Combination, result: &RunResult) -> Result<(), SweepError> {
    let d = run_dir(dir, c);
    std::fs::create_dir_all(&d).map_err(|source| OutputError::Io {
        path: d.clone(),
        source,
    })?;
    let mut r = result.clone();
    r.scene.output.dir = None;
    r.summary.scene.output.dir = None;
    write_result(&d, &r)?;
    Ok(())
}

/// Read back the result of a finished run of a sweep from its directory;
/// `scene` is the run's resolved scene, which the result records.
pub fn read_run_result(
    dir: &Path,
    c: &Combination,
    scene: &Scene,
) -> Result<RunResult, SweepError> {
    let d = run_dir(dir, c);
    let files = read_run(&d).map_err(|e| SweepError::Read {
        path: d.clone(),
        reason: e.to_string(),
    })?;
    let path = d.join("summary.json");
    let text = std::fs::read_to_string(&path).map_err(|e| SweepError::Read {
        path: path.clone(),
        reason: e.to_string(),
    })?;
    let mut summary: Summary = serde_json::from_str(&text).map_err(|e| SweepError::Read {
        path: path.clone(),
        reason: e.to_string(),
    })?;
    summary.scene = scene.clone();
    Ok(RunResult {
        scene: scene.clone(),
        history: files.history,
        failures: files.failures,
        cells: files.cells,
        summary,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sweep::Axis;

    fn sweep(values: &[&str]) -> Sweep {
        Sweep::new(vec![Axis::single(
            "fabric.opening_angle_deg",
            values.iter().map(|v| v.to_string()).collect(),
        )])
        .unwrap()
    }

    fn spec(s: &Sweep, directions: usize) -> SweepSpec {
        let text = crate::scene::default_scene().to_yaml();
        let set = [("fabric.directions".to_string(), directions.to_string())];
        SweepSpec::new(&crate::scene::from_str_with(&text, &set).unwrap(), s)
    }

    const HINTS: Hints<'static> = Hints {
        force: "--force",
        resume: "--resume",
    };

    fn row(s: &Sweep, run: usize, status: SweepStatus) -> SweepRow {
        let mut r = SweepRow::new(s.combinations()[run].clone());
        r.status = status;
        r.peak_q = Some(1.0 / 3.0 + run as f64);
        r.wall_time_s = 0.125;
        r
    }

    #[test]
    fn a_row_reads_back_to_the_same_bits() {
        let s = sweep(&["45", "47"]);
        let mut r = row(&s, 1, SweepStatus::Failed);
        r.final_eps_v = Some(-1e-300);
        r.failures = [1, 2, 3];
        r.message = "a, \"quoted\"\nmessage".into();
        let rec = r.record();
        assert_eq!(SweepRow::from_record(&rec).unwrap(), r);
        let mut bad = rec.clone();
        bad[3 + 1] = "done".into();
        let e = SweepRow::from_record(&bad).unwrap_err();
        assert!(e.contains("`status`: `done`"), "{e}");
    }

    #[test]
    fn an_existing_sweep_is_refused_replaced_or_resumed() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path().join("sw");
        let s = sweep(&["45", "47", "50"]);
        let sp = spec(&s, 90);
        let mut o = open(&dir, &sp, &s, Existing::Refuse, false, HINTS).unwrap();
        o.csv.append(&row(&s, 2, SweepStatus::Completed)).unwrap();
        o.csv.append(&row(&s, 0, SweepStatus::Interrupted)).unwrap();
        drop(o);
        // A killed sweep's last line, cut short.
        let csv = dir.join(CSV_FILE);
        let mut text = std::fs::read_to_string(&csv).unwrap();
        text.push_str("1,001_opening");
        std::fs::write(&csv, &text).unwrap();

        let e = open(&dir, &sp, &s, Existing::Refuse, false, HINTS)
            .err()
            .unwrap()
            .to_string();
        assert!(e.contains("holds a sweep (sweep.csv, sweep.yaml)"), "{e}");
        assert!(e.contains("--resume") && e.contains("--force"), "{e}");

        let e = open(&dir, &spec(&s, 60), &s, Existing::Resume, false, HINTS)
            .err()
            .unwrap()
            .to_string();
        assert!(
            e.contains("the scene differs at `fabric.directions`: 90 there, 60 now"),
            "{e}"
        );
        let other = sweep(&["45", "48"]);
        let e = open(
            &dir,
            &spec(&other, 90),
            &other,
            Existing::Resume,
            false,
            HINTS,
        )
        .err()
        .unwrap()
        .to_string();
        assert!(
            e.contains("`fabric.opening_angle_deg`: the values are 45, 47, 50 there, 45, 48 now"),
            "{e}"
        );

        let o = open(&dir, &sp, &s, Existing::Resume, false, HINTS).unwrap();
        assert_eq!(o.done, vec![row(&s, 2, SweepStatus::Completed)]);
        drop(o);
        let (_, rows) = read_csv(&csv).unwrap();
        assert_eq!(
            rows,
            vec![row(&s, 2, SweepStatus::Completed)],
            "the torn line is gone"
        );

        std::fs::write(dir.join("notes.txt"), "mine").unwrap();
        let o = open(&dir, &sp, &s, Existing::Replace, false, HINTS).unwrap();
        assert!(o.done.is_empty());
        assert_eq!(read_csv(&csv).unwrap().1, vec![]);
        assert!(dir.join("notes.txt").exists(), "no other file is touched");

        let file = tmp.path().join("file");
        std::fs::write(&file, "x").unwrap();
        let e = open(&file, &sp, &s, Existing::Resume, false, HINTS)
            .err()
            .unwrap()
            .to_string();
        assert!(e.contains("is a file, not a directory"), "{e}");
    }
}
