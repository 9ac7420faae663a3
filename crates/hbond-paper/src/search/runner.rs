//! The runner of a search: every parameter set runs the seven paper scenes
//! in memory and is checked ([`evaluate`]); [`run`] runs the sets of a grid
//! not yet in its search file, in parallel on rayon's threads, appending
//! each row as it is done, and resumes an interrupted search where it
//! stopped.

use super::file::{file_key, read, write, Appender, Row};
use super::grid::ParamSet;
use crate::statements::{self, Verdict, STATEMENTS};
use crate::{Run, Runs, UNBONDED};
use hbond_figures::analysis::{argmax, first_peak};
use rayon::prelude::*;
use std::collections::{HashMap, HashSet};
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// The particle normal stiffness `knp` of the paper scenes in `scenes`.
pub fn paper_knp(scenes: &Path) -> Result<f64, String> {
    let path = scenes.join("biaxial-bonded.yaml");
    let s =
        hbond_io::scene::from_path(&path, &[]).map_err(|e| format!("{}: {e}", path.display()))?;
    Ok(s.material.particle_stiffness.normal)
}

/// The row of a set from its runs.
pub fn row_of(set: ParamSet, directions: usize, runs: &Runs) -> Row {
    let b = runs.bonded.points();
    let u = runs.unbonded.points();
    let first = first_peak(b, 0.03).map_or((f64::NAN, f64::NAN), |i| (b[i].q, b[i].e1));
    let up = argmax(u, |p| p.q).map_or((f64::NAN, f64::NAN), |i| (u[i].q, u[i].e1));
    Row {
        set,
        directions,
        verdicts: statements::check(runs),
        first_peak: first,
        unbonded_peak: up,
        unbonded_ev_end: u.last().map_or(f64::NAN, |p| p.ev),
        error: None,
    }
}

/// Run the seven scenes of `scenes` with the set and check them; the
/// unbonded run is `unbonded` if given (it must be of the same α0, `kt/kn`,
/// `g` and volume), and is returned for the next set.
pub fn evaluate(
    scenes: &Path,
    knp: f64,
    set: ParamSet,
    directions: usize,
    unbonded: Option<&Run>,
) -> (Row, Option<Run>) {
    let over = set.overrides(knp, directions);
    let computed;
    let unbonded = match unbonded {
        Some(u) => Ok(u),
        None => {
            computed = Run::simulate(
                &scenes.join(format!("{UNBONDED}.yaml")),
                &crate::without_bond(&over),
            );
            computed.as_ref().map_err(Clone::clone)
        }
    };
    let runs = unbonded.and_then(|u| Runs::simulate(scenes, &over, Some(u)));
    match runs {
        Ok(r) => {
            let row = row_of(set, directions, &r);
            (row, Some(r.unbonded))
        }
        Err(e) => (
            Row {
                set,
                directions,
                verdicts: vec![Verdict::No; STATEMENTS.len()],
                first_peak: (f64::NAN, f64::NAN),
                unbonded_peak: (f64::NAN, f64::NAN),
                unbonded_ev_end: f64::NAN,
                error: Some(e),
            },
            None,
        ),
    }
}

/// How to run a search.
pub struct Options<'a> {
    /// The orientations of every run.
    pub directions: usize,
    /// Set to stop: the sets under way finish and are written, the others
    /// wait for the next start.
    pub interrupt: Option<&'a AtomicBool>,
    /// Told a line of progress every [`Options::every`] (sets done / total,
    /// the best so far, the time left), and a last one at the end.
    pub progress: Option<&'a (dyn Fn(&str) + Sync)>,
    /// The time between two progress lines.
    pub every: Duration,
}

/// What a search did.
#[derive(Clone, Debug, PartialEq)]
pub struct Search {
    /// One row per set of the grid that is done, in the order of the grid.
    pub rows: Vec<Row>,
    /// Sets run by this call.
    pub ran: usize,
    /// Sets found done in the file.
    pub skipped: usize,
    /// Whether every set is done (then the file is in the order of the
    /// grid).
    pub complete: bool,
    /// Wall time of this call \[s\].
    pub wall_s: f64,
}

/// "12 min", "45 s".
pub(super) fn duration(s: f64) -> String {
    if s >= 90.0 {
        format!("{:.0} min", s / 60.0)
    } else {
        format!("{s:.0} s")
    }
}

/// The progress of a search.
struct Progress {
    done: usize,
    ran: usize,
    best: Option<Row>,
    last: Instant,
}

impl Progress {
    fn line(&self, total: usize, t0: Instant) -> String {
        let el = t0.elapsed().as_secs_f64();
        let left = if self.ran > 0 {
            duration(el / self.ran as f64 * (total - self.done) as f64)
        } else {
            "?".into()
        };
        let best = self.best.as_ref().map_or("none".into(), |b| {
            let t = b.tally();
            format!("{} yes, {} partly ({})", t.yes, t.partly, b.set.label())
        });
        format!(
            "search: {}/{} sets ({:.0} %), {:.1} sets/s, best {best}, {left} left",
            self.done,
            total,
            100.0 * self.done as f64 / total.max(1) as f64,
            self.ran as f64 / el.max(1e-9),
        )
    }
}

/// Run the sets not yet in the search file `csv` (the rows of `scenes`),
/// appending a row per set; when every set is done, rewrite the file in
/// the order of `sets`.
pub fn run(
    scenes: &Path,
    sets: &[ParamSet],
    csv: &Path,
    opts: &Options<'_>,
) -> Result<Search, String> {
    let t0 = Instant::now();
    let knp = paper_knp(scenes)?;
    let d = opts.directions;
    let wanted: HashSet<String> = sets.iter().map(|s| file_key(s, d)).collect();
    let old = read(csv)?;
    let mut done: HashMap<String, Row> = HashMap::new();
    for r in old {
        let k = file_key(&r.set, r.directions);
        if wanted.contains(&k) {
            done.insert(k, r);
        }
    }
    let skipped = done.len();
    // The pending sets, grouped by their unbonded run, in the order of the grid.
    let mut groups: Vec<Vec<ParamSet>> = Vec::new();
    let mut at: HashMap<String, usize> = HashMap::new();
    let mut seen = HashSet::new();
    for s in sets {
        let k = file_key(s, d);
        if done.contains_key(&k) || !seen.insert(k) {
            continue;
        }
        let g = *at.entry(s.unbonded_key()).or_insert_with(|| {
            groups.push(Vec::new());
            groups.len() - 1
        });
        groups[g].push(*s);
    }
    let total = wanted.len();
    let best = done
        .values()
        .max_by(|a, b| a.score().cmp(&b.score()))
        .cloned();
    let progress = Mutex::new(Progress {
        done: skipped,
        ran: 0,
        best,
        last: Instant::now(),
    });
    let out = Mutex::new(Appender::open(csv)?);
    let failed: Mutex<Option<String>> = Mutex::new(None);
    let stop = || opts.interrupt.is_some_and(|f| f.load(Ordering::SeqCst));
    let fresh: Vec<Row> = groups
        .par_iter()
        .with_max_len(1)
        .flat_map_iter(|group| {
            let mut rows = Vec::new();
            let mut unbonded: Option<Run> = None;
            for &s in group {
                if stop() || failed.lock().map_or(true, |f| f.is_some()) {
                    break;
                }
                let (row, u) = evaluate(scenes, knp, s, d, unbonded.as_ref());
                if unbonded.is_none() {
                    unbonded = u;
                }
                if let Err(e) = out
                    .lock()
                    .map_err(|e| e.to_string())
                    .and_then(|mut o| o.push(&row))
                {
                    if let Ok(mut f) = failed.lock() {
                        *f = Some(e);
                    }
                    break;
                }
                if let Ok(mut p) = progress.lock() {
                    p.done += 1;
                    p.ran += 1;
                    if p.best.as_ref().is_none_or(|b| row.score() > b.score()) {
                        p.best = Some(row.clone());
                    }
                    if let Some(f) = opts.progress {
                        if p.last.elapsed() >= opts.every {
                            p.last = Instant::now();
                            f(&p.line(total, t0));
                        }
                    }
                }
                rows.push(row);
            }
            rows
        })
        .collect();
    if let Some(e) = failed.into_inner().ok().flatten() {
        return Err(format!("{}: {e}", csv.display()));
    }
    let ran = fresh.len();
    for r in fresh {
        done.insert(file_key(&r.set, r.directions), r);
    }
    let mut rows = Vec::new();
    let mut seen = HashSet::new();
    for s in sets {
        let k = file_key(s, d);
        if seen.insert(k.clone()) {
            if let Some(r) = done.remove(&k) {
                rows.push(r);
            }
        }
    }
    let complete = rows.len() == total;
    drop(out);
    if complete {
        write(csv, &rows)?;
    }
    if let (Some(f), Ok(p)) = (opts.progress, progress.lock()) {
        f(&p.line(total, t0));
    }
    Ok(Search {
        rows,
        ran,
        skipped,
        complete,
        wall_s: t0.elapsed().as_secs_f64(),
    })
}
