//! Parameter sweeps: the Cartesian product of `--set KEY=V1,V2,...`, run in
//! parallel with rayon, each run in its own directory, and one row per run
//! in `sweep.csv`.
//!
//! A run that fails (an invalid value, a stage that cannot be held) is
//! reported in its row, with its message, and does not stop the others.

use hbond_core::FailureMode;
use hbond_io::output::RunStatus;
use hbond_io::run::{run_scene, RunOptions};
use hbond_io::scene::{self, SceneError};
use rayon::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Instant;

/// Why a sweep could not start, or could not write `sweep.csv`.
#[derive(Debug, thiserror::Error)]
pub enum SweepError {
    /// The scene is invalid with the first value of every axis.
    #[error(transparent)]
    Scene(#[from] SceneError),
    /// The sweep directory or `sweep.csv` could not be written, or the
    /// thread pool could not start.
    #[error("{0}")]
    Io(String),
}

/// One swept key and its values.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Axis {
    /// Dotted scene path.
    pub key: String,
    /// Values, as YAML scalars.
    pub values: Vec<String>,
}

/// Split `KEY=V1,V2,...` into an axis; commas inside brackets do not split.
pub fn parse_axis(s: &str) -> Result<Axis, String> {
    let (key, vals) = scene::parse_assignment(s)?;
    let mut values = Vec::new();
    let (mut depth, mut cur) = (0i32, String::new());
    for ch in vals.chars() {
        match ch {
            '[' | '{' => depth += 1,
            ']' | '}' => depth -= 1,
            _ => {}
        }
        if ch == ',' && depth == 0 {
            values.push(cur.trim().to_string());
            cur.clear();
        } else {
            cur.push(ch);
        }
    }
    values.push(cur.trim().to_string());
    if values.iter().any(String::is_empty) {
        return Err(format!("`{s}` has an empty value; write KEY=V1,V2,..."));
    }
    Ok(Axis { key, values })
}

/// The Cartesian product of the axes, the last axis varying fastest.
pub fn combinations(axes: &[Axis]) -> Vec<Vec<(String, String)>> {
    let mut out: Vec<Vec<(String, String)>> = vec![Vec::new()];
    for a in axes {
        out = out
            .into_iter()
            .flat_map(|prefix| {
                a.values.iter().map(move |v| {
                    let mut p = prefix.clone();
                    p.push((a.key.clone(), v.clone()));
                    p
                })
            })
            .collect();
    }
    out
}

/// The short name of a key in directory names and labels: its last
/// segment, or the whole key when two axes share a last segment.
fn short_names(axes: &[Axis]) -> Vec<String> {
    let last = |k: &str| k.rsplit('.').next().unwrap_or(k).to_string();
    axes.iter()
        .map(|a| {
            let l = last(&a.key);
            if axes.iter().filter(|b| last(&b.key) == l).count() > 1 {
                a.key.clone()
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
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SweepStatus {
    /// Every stage ran to its end.
    Completed,
    /// A stage could not be held; the run's results up to there are kept.
    Failed,
    /// Stopped by the user.
    Interrupted,
    /// The values make an invalid scene; nothing was run.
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

/// The outcome of one run of a sweep: a row of `sweep.csv`.
#[derive(Clone, Debug, PartialEq)]
pub struct SweepRow {
    /// Run number, from 0.
    pub run: usize,
    /// The run's directory, relative to the sweep directory.
    pub dir: String,
    /// `key=value, ...`, short keys.
    pub label: String,
    /// The swept values, in the order of the axes.
    pub values: Vec<String>,
    /// How the run ended.
    pub status: SweepStatus,
    /// Peak `q` \[Pa\] and `ε11` at the peak.
    pub peak: Option<(f64, f64)>,
    /// Final `q` \[Pa\].
    pub final_q: Option<f64>,
    /// Failure events by mode: compression, traction, shear.
    pub failures: [usize; 3],
    /// Wall time of the run \[s\].
    pub wall_time_s: f64,
    /// Why the run did not complete.
    pub message: String,
}

/// The columns of `sweep.csv` after the swept keys.
pub const SWEEP_COLUMNS: [&str; 10] = [
    "status",
    "peak_q",
    "peak_eps11",
    "final_q",
    "failed_compression",
    "failed_traction",
    "failed_shear",
    "failures_total",
    "wall_time_s",
    "message",
];

/// How to run a sweep.
pub struct SweepOptions {
    /// The sweep directory; each run gets a directory inside it.
    pub dir: PathBuf,
    /// Runs at once (0: as many as cores).
    pub jobs: usize,
    /// Set to stop every run after its current step.
    pub interrupt: Option<Arc<AtomicBool>>,
}

/// Run the scene `text` (YAML) once for every combination of `axes`, on
/// top of the fixed `overrides`. `on_done` is called as each run ends.
pub fn run_sweep(
    text: &str,
    overrides: &[(String, String)],
    axes: &[Axis],
    opts: &SweepOptions,
    on_done: &(dyn Fn(&SweepRow) + Sync),
) -> Result<Vec<SweepRow>, SweepError> {
    // The base scene must be valid on its own, with the first value of each axis.
    let first: Vec<(String, String)> = overrides
        .iter()
        .cloned()
        .chain(axes.iter().map(|a| (a.key.clone(), a.values[0].clone())))
        .collect();
    scene::from_str_with(text, &first)?;
    std::fs::create_dir_all(&opts.dir)
        .map_err(|e| SweepError::Io(format!("cannot create {}: {e}", opts.dir.display())))?;
    let shorts = short_names(axes);
    let combos = combinations(axes);
    let width = combos.len().saturating_sub(1).to_string().len().max(3);
    let one = |(i, combo): (usize, &Vec<(String, String)>)| -> SweepRow {
        let t0 = Instant::now();
        let label = combo
            .iter()
            .zip(&shorts)
            .map(|((_, v), k)| format!("{k}={v}"))
            .collect::<Vec<_>>()
            .join(", ");
        let dir = sanitize(&format!(
            "{i:0width$}_{}",
            combo
                .iter()
                .zip(&shorts)
                .map(|((_, v), k)| format!("{k}={v}"))
                .collect::<Vec<_>>()
                .join("_")
        ));
        let mut row = SweepRow {
            run: i,
            dir: dir.clone(),
            label,
            values: combo.iter().map(|(_, v)| v.clone()).collect(),
            status: SweepStatus::Completed,
            peak: None,
            final_q: None,
            failures: [0; 3],
            wall_time_s: 0.0,
            message: String::new(),
        };
        let all: Vec<(String, String)> = overrides
            .iter()
            .cloned()
            .chain(combo.iter().cloned())
            .collect();
        match scene::from_str_with(text, &all) {
            Err(e) => {
                row.status = SweepStatus::Invalid;
                row.message = e.to_string();
            }
            Ok(mut sc) => {
                sc.output.dir = None;
                let run_opts = RunOptions {
                    dir: Some(opts.dir.join(&dir)),
                    interrupt: opts.interrupt.clone(),
                    ..RunOptions::default()
                };
                let (result, outcome) = run_scene(&sc, run_opts);
                if let Some(r) = &result {
                    let s = &r.summary;
                    row.status = s.status.into();
                    if s.final_state.is_some() {
                        row.peak = Some((s.peak.q, s.peak.eps11));
                    }
                    row.final_q = s.final_state.as_ref().map(|f| f.q);
                    row.failures = [
                        s.failures.by_mode(FailureMode::Compression),
                        s.failures.by_mode(FailureMode::Traction),
                        s.failures.by_mode(FailureMode::Shear),
                    ];
                }
                if let Err(e) = outcome {
                    if result.is_none() {
                        row.status = SweepStatus::Failed;
                    }
                    row.message = e.to_string();
                }
            }
        }
        row.wall_time_s = t0.elapsed().as_secs_f64();
        on_done(&row);
        row
    };
    let rows: Vec<SweepRow> = if opts.jobs == 1 {
        combos.iter().enumerate().map(one).collect()
    } else {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(opts.jobs)
            .build()
            .map_err(|e| SweepError::Io(format!("cannot start the worker threads: {e}")))?;
        pool.install(|| combos.par_iter().enumerate().map(one).collect())
    };
    write_csv(&opts.dir.join("sweep.csv"), axes, &rows).map_err(|e| {
        SweepError::Io(format!(
            "cannot write {}: {e}",
            opts.dir.join("sweep.csv").display()
        ))
    })?;
    Ok(rows)
}

/// True when the sweep's interrupt flag is set.
pub fn interrupted(flag: &Option<Arc<AtomicBool>>) -> bool {
    flag.as_ref().is_some_and(|f| f.load(Ordering::SeqCst))
}

fn num(v: Option<f64>) -> String {
    v.map(|x| x.to_string()).unwrap_or_default()
}

/// Write `sweep.csv`: `run,dir,label,<keys...>,status,peak_q,...`.
pub fn write_csv(path: &Path, axes: &[Axis], rows: &[SweepRow]) -> Result<(), csv::Error> {
    let mut w = csv::Writer::from_path(path)?;
    let mut header: Vec<String> = vec!["run".into(), "dir".into(), "label".into()];
    header.extend(axes.iter().map(|a| a.key.clone()));
    header.extend(SWEEP_COLUMNS.iter().map(|s| s.to_string()));
    w.write_record(&header)?;
    for r in rows {
        let mut rec = vec![r.run.to_string(), r.dir.clone(), r.label.clone()];
        rec.extend(r.values.iter().cloned());
        rec.push(r.status.as_str().to_string());
        rec.push(num(r.peak.map(|p| p.0)));
        rec.push(num(r.peak.map(|p| p.1)));
        rec.push(num(r.final_q));
        rec.extend(r.failures.iter().map(|n| n.to_string()));
        rec.push(r.failures.iter().sum::<usize>().to_string());
        rec.push(r.wall_time_s.to_string());
        rec.push(r.message.clone());
        w.write_record(&rec)?;
    }
    w.flush()?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn axes_split_on_top_level_commas() {
        let a = parse_axis("output.track_orientations_deg=[45, 49],[71]").unwrap();
        assert_eq!(a.values, vec!["[45, 49]", "[71]"]);
        let a = parse_axis("material.bond.strength.shear=4e5, 6e5,8e5").unwrap();
        assert_eq!(a.key, "material.bond.strength.shear");
        assert_eq!(a.values, vec!["4e5", "6e5", "8e5"]);
        assert!(parse_axis("a=1,,2").is_err());
        assert!(parse_axis("a").is_err());
    }

    #[test]
    fn the_product_has_every_combination_once() {
        let axes = vec![
            Axis {
                key: "a".into(),
                values: vec!["1".into(), "2".into()],
            },
            Axis {
                key: "b".into(),
                values: vec!["x".into(), "y".into(), "z".into()],
            },
        ];
        let c = combinations(&axes);
        assert_eq!(c.len(), 6);
        assert_eq!(
            c[0],
            vec![("a".into(), "1".into()), ("b".into(), "x".into())]
        );
        assert_eq!(
            c[5],
            vec![("a".into(), "2".into()), ("b".into(), "z".into())]
        );
    }

    #[test]
    fn short_names_stay_unique() {
        let axes = vec![
            Axis {
                key: "material.bond.stiffness.normal".into(),
                values: vec![],
            },
            Axis {
                key: "material.particle_stiffness.normal".into(),
                values: vec![],
            },
            Axis {
                key: "fabric.directions".into(),
                values: vec![],
            },
        ];
        assert_eq!(
            short_names(&axes),
            vec![
                "material.bond.stiffness.normal",
                "material.particle_stiffness.normal",
                "directions"
            ]
        );
    }
}
