//! The search of the parameter space for the set that reproduces the
//! paper: every [`ParamSet`] of a [`Grid`] runs the seven paper scenes in
//! memory ([`Runs::simulate`]) and is scored by the checks of
//! [`statements`](super::statements).
//!
//! A search writes one CSV row per set as soon as the set is done
//! (flushed), and skips on restart the sets already in its file, so an
//! interrupted search resumes where it stopped; when every set is done the
//! file is rewritten in the order of the grid, so an interrupted search
//! and one that was not give the same file. The sets run in parallel on
//! rayon's threads, each run on one thread (`numerics.threads = 1`). The
//! sets that differ only by the bond share their unbonded run.
//!
//! `./scripts/paper-search` (the example `paper_search`) runs the stages
//! of the study: a coarse grid, a finer grid around its best sets
//! ([`refine`]), the best sets again at the paper's 360 directions, then
//! the report ([`report`]): the best set, the Pareto front of the
//! statements on the specimen against those on the cells ([`pareto`]),
//! and the maps of which statement holds where ([`draw_map`]).

use super::statements::{self, Scale, Tally, Verdict, STATEMENTS};
use super::{Run, Runs, UNBONDED};
use hbond_cli::analysis::{argmax, first_peak};
use hbond_cli::chart::{figure, t, DrawResult, FONT, GREY, INK};
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use rayon::prelude::*;
use std::collections::{HashMap, HashSet};
use std::fmt::Write as _;
use std::io::Write as _;
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// The cell-volume conventions of the search (docs/theory.md §8).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Volume {
    /// `l1 (l2 − 2r cos α)`, eq. (45): the default.
    Hexagon,
    /// The area of the hexagon through the grain centres, eq. (48).
    Polygon,
    /// The box through the grain centres `l1 l2`, eq. (46).
    BoxIn,
}

impl Volume {
    /// The three, in the order of the grids.
    pub const ALL: [Volume; 3] = [Volume::Hexagon, Volume::Polygon, Volume::BoxIn];

    /// The scene's name of the convention (`fabric.cell_volume`).
    pub fn as_str(self) -> &'static str {
        match self {
            Volume::Hexagon => "hexagon",
            Volume::Polygon => "polygon",
            Volume::BoxIn => "box_in",
        }
    }

    /// The convention named `s`.
    pub fn parse(s: &str) -> Option<Volume> {
        Volume::ALL.into_iter().find(|v| v.as_str() == s)
    }
}

/// One point of the parameter space. The particle normal stiffness `knp`,
/// the radius, the friction angle, the strengths and the loadings are
/// those of the paper scenes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ParamSet {
    /// The initial opening angle α0 \[deg\] (`fabric.opening_angle_deg`).
    pub alpha0: f64,
    /// `kt/kn`: `ktp = kt/kn · knp` and `ktb = kt/kn · knb`.
    pub kt_kn: f64,
    /// `knb/knp`: the bond stiffnesses over the particle ones, normal and
    /// tangential.
    pub knb_knp: f64,
    /// The rotation constraint: `g = 1` (true) or `g = 0`, eq. (16).
    pub g: bool,
    /// The cell volume.
    pub volume: Volume,
}

/// `x` rounded to 1e-6, so that the values of a grid print short.
fn round6(x: f64) -> f64 {
    (x * 1e6).round() / 1e6
}

/// A parameter value for a reader: three decimals at most, "2.83", "0.8".
pub fn short(x: f64) -> String {
    let s = format!("{x:.3}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    s.to_string()
}

impl ParamSet {
    /// The paper scenes as they are (`examples/paper/`): the best set of
    /// the search (`docs/paper.md`).
    pub const PAPER: ParamSet = ParamSet {
        alpha0: 45.0,
        kt_kn: 1.2,
        knb_knp: 1.0,
        g: true,
        volume: Volume::Hexagon,
    };

    /// The paper scenes before the search: α0 = 47°, `kt/kn` = 0.8.
    pub const BEFORE: ParamSet = ParamSet {
        alpha0: 47.0,
        kt_kn: 0.8,
        ..ParamSet::PAPER
    };

    /// The `--set` overrides of this set on the paper scenes, `knp` being
    /// their particle normal stiffness \[N/m\], at `directions`
    /// orientations, each run on one thread.
    pub fn overrides(&self, knp: f64, directions: usize) -> Vec<(String, String)> {
        let knb = knp * self.knb_knp;
        [
            ("fabric.opening_angle_deg", format!("{}", self.alpha0)),
            ("fabric.directions", directions.to_string()),
            ("fabric.cell_volume", self.volume.as_str().into()),
            ("material.rotation_constraint", self.g.to_string()),
            (
                "material.particle_stiffness.tangential",
                format!("{:e}", knp * self.kt_kn),
            ),
            ("material.bond.stiffness.normal", format!("{knb:e}")),
            (
                "material.bond.stiffness.tangential",
                format!("{:e}", knb * self.kt_kn),
            ),
            ("numerics.threads", "1".into()),
        ]
        .into_iter()
        .map(|(k, v)| (k.to_string(), v))
        .collect()
    }

    /// The same overrides as `HBOND_PAPER_SET` of `./scripts/paper` takes
    /// them (without the directions and threads).
    pub fn paper_set(&self, knp: f64) -> String {
        self.overrides(knp, 360)
            .iter()
            .filter(|(k, _)| !k.starts_with("numerics.") && k != "fabric.directions")
            .map(|(k, v)| format!("{k}={v}"))
            .collect::<Vec<_>>()
            .join(" ")
    }

    /// The identity of the set in a search file.
    pub fn key(&self) -> String {
        format!(
            "{}|{}|{}|{}|{}",
            self.alpha0,
            self.kt_kn,
            self.knb_knp,
            u8::from(self.g),
            self.volume.as_str()
        )
    }

    /// The parameters the unbonded run depends on (all but the bond).
    fn unbonded_key(&self) -> String {
        format!(
            "{}|{}|{}|{}",
            self.alpha0,
            self.kt_kn,
            u8::from(self.g),
            self.volume.as_str()
        )
    }

    /// The set in words: "α0 = 47°, kt/kn = 0.8, knb/knp = 1, g = 1, hexagon".
    pub fn label(&self) -> String {
        format!(
            "α0 = {}°, kt/kn = {}, knb/knp = {}, g = {}, {}",
            short(self.alpha0),
            short(self.kt_kn),
            short(self.knb_knp),
            u8::from(self.g),
            self.volume.as_str()
        )
    }
}

/// A grid: every combination of its values.
#[derive(Clone, Debug, PartialEq)]
pub struct Grid {
    /// The opening angles α0 \[deg\].
    pub alpha0: Vec<f64>,
    /// The ratios `kt/kn`.
    pub kt_kn: Vec<f64>,
    /// The ratios `knb/knp`.
    pub knb_knp: Vec<f64>,
    /// The rotation constraints.
    pub g: Vec<bool>,
    /// The cell volumes.
    pub volume: Vec<Volume>,
}

impl Grid {
    /// The coarse grid of the study: α0 from 38° to 60° by 1°, `kt/kn` from
    /// 0.3 to 1.2 by 0.1, `knb/knp` in {0.25, 0.5, 1, 2, 4}, both `g` and the
    /// three cell volumes: 6900 sets.
    pub fn coarse() -> Grid {
        Grid {
            alpha0: (38..=60).map(f64::from).collect(),
            kt_kn: (3..=12).map(|i| f64::from(i) / 10.0).collect(),
            knb_knp: vec![0.25, 0.5, 1.0, 2.0, 4.0],
            g: vec![true, false],
            volume: Volume::ALL.to_vec(),
        }
    }

    /// The number of sets.
    pub fn len(&self) -> usize {
        self.alpha0.len() * self.kt_kn.len() * self.knb_knp.len() * self.g.len() * self.volume.len()
    }

    /// Whether the grid has no set.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Every set, `knb/knp` varying fastest (the sets that share an
    /// unbonded run are neighbours), then the volume, `g`, `kt/kn` and α0.
    pub fn sets(&self) -> Vec<ParamSet> {
        let mut v = Vec::with_capacity(self.len());
        for &alpha0 in &self.alpha0 {
            for &kt_kn in &self.kt_kn {
                for &g in &self.g {
                    for &volume in &self.volume {
                        for &knb_knp in &self.knb_knp {
                            v.push(ParamSet {
                                alpha0: round6(alpha0),
                                kt_kn: round6(kt_kn),
                                knb_knp: round6(knb_knp),
                                g,
                                volume,
                            });
                        }
                    }
                }
            }
        }
        v
    }
}

// -------------------------------------------------------------- one set

/// What a search keeps of one set: its verdicts and a few numbers.
#[derive(Clone, Debug, PartialEq)]
pub struct Row {
    /// The set.
    pub set: ParamSet,
    /// The directions of its runs.
    pub directions: usize,
    /// The verdict of every statement, in the order of [`STATEMENTS`]
    /// (all `No` if a run failed).
    pub verdicts: Vec<Verdict>,
    /// The bonded first peak: q \[kPa\] and ε1 \[%\] (NaN without a peak).
    pub first_peak: (f64, f64),
    /// The unbonded peak: q \[kPa\] and ε1 \[%\].
    pub unbonded_peak: (f64, f64),
    /// εv of the unbonded run at its end \[%\]: negative for a dense,
    /// dilating specimen.
    pub unbonded_ev_end: f64,
    /// Why a run failed; `None` if all seven ran.
    pub error: Option<String>,
}

impl Row {
    /// The counts of the verdicts.
    pub fn tally(&self) -> Tally {
        Tally::of(&self.verdicts)
    }

    /// The score: statements reproduced, then partly reproduced.
    pub fn score(&self) -> (usize, usize) {
        let t = self.tally();
        (t.yes, t.partly)
    }

    /// Statements about `scale` reproduced.
    pub fn yes_on(&self, scale: Scale) -> usize {
        STATEMENTS
            .iter()
            .zip(&self.verdicts)
            .filter(|(s, v)| s.scale == scale && **v == Verdict::Yes)
            .count()
    }

    /// The verdict of statement `id`.
    pub fn verdict(&self, id: &str) -> Option<Verdict> {
        statements::index(id).and_then(|i| self.verdicts.get(i).copied())
    }
}

/// The columns of a search file.
pub const COLUMNS: [&str; 18] = [
    "alpha0_deg",
    "kt_kn",
    "knb_knp",
    "g",
    "cell_volume",
    "directions",
    "yes",
    "partly",
    "no",
    "untestable",
    "specimen_yes",
    "cells_yes",
    "first_peak_kpa",
    "first_peak_e1",
    "unbonded_peak_kpa",
    "unbonded_peak_e1",
    "unbonded_ev_end",
    "verdicts",
];

/// The status column after the verdicts: `ok`, or the error.
const STATUS: &str = "status";

/// A float of a search file: four decimals.
fn num(x: f64) -> String {
    if x.is_finite() {
        format!("{x:.4}")
    } else {
        "nan".into()
    }
}

impl Row {
    /// The fields of its CSV record, in the order of [`COLUMNS`], then the
    /// status.
    pub fn record(&self) -> Vec<String> {
        let t = self.tally();
        let s = &self.set;
        vec![
            format!("{}", s.alpha0),
            format!("{}", s.kt_kn),
            format!("{}", s.knb_knp),
            u8::from(s.g).to_string(),
            s.volume.as_str().into(),
            self.directions.to_string(),
            t.yes.to_string(),
            t.partly.to_string(),
            t.no.to_string(),
            t.untestable.to_string(),
            self.yes_on(Scale::Specimen).to_string(),
            self.yes_on(Scale::Cells).to_string(),
            num(self.first_peak.0),
            num(self.first_peak.1),
            num(self.unbonded_peak.0),
            num(self.unbonded_peak.1),
            num(self.unbonded_ev_end),
            statements::code(&self.verdicts),
            self.error
                .as_deref()
                .map_or("ok".into(), |e| e.replace(['\n', '\r'], " ")),
        ]
    }

    /// The row of a CSV record ([`Row::record`]).
    pub fn parse(rec: &csv::StringRecord) -> Result<Row, String> {
        if rec.len() != COLUMNS.len() + 1 {
            return Err(format!("{} fields, not {}", rec.len(), COLUMNS.len() + 1));
        }
        let f = |i: usize| -> Result<f64, String> {
            let s = &rec[i];
            if s == "nan" {
                return Ok(f64::NAN);
            }
            s.parse()
                .map_err(|_| format!("{}: not a number: {s:?}", COLUMNS[i]))
        };
        let set = ParamSet {
            alpha0: f(0)?,
            kt_kn: f(1)?,
            knb_knp: f(2)?,
            g: &rec[3] == "1",
            volume: Volume::parse(&rec[4]).ok_or_else(|| format!("cell volume {:?}", &rec[4]))?,
        };
        let directions = rec[5]
            .parse()
            .map_err(|_| format!("directions {:?}", &rec[5]))?;
        let verdicts =
            statements::decode(&rec[17]).ok_or_else(|| format!("verdicts {:?}", &rec[17]))?;
        let status = &rec[18];
        Ok(Row {
            set,
            directions,
            verdicts,
            first_peak: (f(12)?, f(13)?),
            unbonded_peak: (f(14)?, f(15)?),
            unbonded_ev_end: f(16)?,
            error: (status != "ok").then(|| status.to_string()),
        })
    }
}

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
                &super::without_bond(&over),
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

// ------------------------------------------------------------- the search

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

/// The key of a row in a search file: its set and its directions.
fn file_key(set: &ParamSet, directions: usize) -> String {
    format!("{}@{directions}", set.key())
}

/// Read the rows of the search file `path` (none if it does not exist).
/// A last line without its end of line (a write cut short) is dropped
/// from the file.
pub fn read(path: &Path) -> Result<Vec<Row>, String> {
    let text = match std::fs::read_to_string(path) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Vec::new()),
        Err(e) => return Err(format!("{}: {e}", path.display())),
    };
    let whole = match text.rfind('\n') {
        Some(i) => &text[..=i],
        None => "",
    };
    if whole.len() != text.len() {
        std::fs::write(path, whole).map_err(|e| format!("{}: {e}", path.display()))?;
    }
    let mut rd = csv::ReaderBuilder::new()
        .has_headers(true)
        .from_reader(whole.as_bytes());
    let header = rd
        .headers()
        .map_err(|e| format!("{}: {e}", path.display()))?;
    let expected: Vec<&str> = COLUMNS.iter().copied().chain([STATUS]).collect();
    if !whole.is_empty() && header.iter().collect::<Vec<_>>() != expected {
        return Err(format!(
            "{}: not a search file of this version (columns {:?})",
            path.display(),
            header
        ));
    }
    rd.records()
        .enumerate()
        .map(|(i, r)| {
            let r = r.map_err(|e| format!("{}: {e}", path.display()))?;
            Row::parse(&r).map_err(|e| format!("{}: row {}: {e}", path.display(), i + 1))
        })
        .collect()
}

/// Write `rows` as a whole search file (through a temporary file).
pub fn write(path: &Path, rows: &[Row]) -> Result<(), String> {
    let tmp = path.with_extension("csv.tmp");
    {
        let mut w = csv::Writer::from_path(&tmp).map_err(|e| format!("{}: {e}", tmp.display()))?;
        w.write_record(COLUMNS.iter().copied().chain([STATUS]))
            .map_err(|e| e.to_string())?;
        for r in rows {
            w.write_record(r.record()).map_err(|e| e.to_string())?;
        }
        w.flush().map_err(|e| e.to_string())?;
    }
    std::fs::rename(&tmp, path).map_err(|e| format!("{}: {e}", path.display()))
}

/// The appending writer of a search file, one flushed record per row.
struct Appender {
    file: std::fs::File,
}

impl Appender {
    fn open(path: &Path) -> Result<Appender, String> {
        let new = !path.exists() || std::fs::metadata(path).is_ok_and(|m| m.len() == 0);
        let mut file = std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(path)
            .map_err(|e| format!("{}: {e}", path.display()))?;
        if new {
            let header: Vec<&str> = COLUMNS.iter().copied().chain([STATUS]).collect();
            file.write_all(line(header.iter().map(|s| s.to_string())).as_bytes())
                .map_err(|e| e.to_string())?;
        }
        Ok(Appender { file })
    }

    fn push(&mut self, r: &Row) -> Result<(), String> {
        // One write per record, so that a cut leaves at most one partial line.
        self.file
            .write_all(line(r.record().into_iter()).as_bytes())
            .and_then(|_| self.file.flush())
            .map_err(|e| e.to_string())
    }
}

/// One CSV line of `fields`.
fn line(fields: impl Iterator<Item = String>) -> String {
    let mut w = csv::Writer::from_writer(Vec::new());
    let fields: Vec<String> = fields.collect();
    let _ = w.write_record(&fields);
    String::from_utf8(w.into_inner().unwrap_or_default()).unwrap_or_default()
}

/// "12 min", "45 s".
fn duration(s: f64) -> String {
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

// ------------------------------------------------------------ the analysis

/// The rows in order of score (best first; the order of the grid between
/// equal scores).
pub fn ranked(rows: &[Row]) -> Vec<&Row> {
    let mut v: Vec<&Row> = rows.iter().filter(|r| r.error.is_none()).collect();
    v.sort_by_key(|r| std::cmp::Reverse(r.score()));
    v
}

/// The Pareto front of the statements on the specimen against those on the
/// cells: the rows no other row beats on both (at least as many of each,
/// more of one), one per pair of counts (the best score, then the first),
/// by decreasing specimen count.
pub fn pareto(rows: &[Row]) -> Vec<&Row> {
    let obj = |r: &Row| (r.yes_on(Scale::Specimen), r.yes_on(Scale::Cells));
    let ok: Vec<&Row> = ranked(rows);
    let mut front: Vec<&Row> = Vec::new();
    for r in &ok {
        let (a, b) = obj(r);
        let dominated = ok.iter().any(|o| {
            let (x, y) = obj(o);
            x >= a && y >= b && (x > a || y > b)
        });
        if !dominated && !front.iter().any(|f| obj(f) == (a, b)) {
            front.push(r);
        }
    }
    front.sort_by_key(|r| std::cmp::Reverse(obj(r)));
    front
}

/// The finer grid around the sets `centres`: α0 ± 0.5° by 0.5°, `kt/kn`
/// ± 0.1 by 0.05 (within 0.3–1.2), `knb/knp` × 2^±½ (within 0.25–4),
/// with the centre's `g` and volume; the sets of `exclude` left out.
pub fn refine(centres: &[ParamSet], exclude: &[ParamSet]) -> Vec<ParamSet> {
    let mut seen: HashSet<String> = exclude.iter().map(ParamSet::key).collect();
    let mut v = Vec::new();
    for c in centres {
        for da in [-0.5, 0.0, 0.5] {
            for dk in [-0.1, -0.05, 0.0, 0.05, 0.1] {
                for fb in [-0.5f64, 0.0, 0.5] {
                    let s = ParamSet {
                        alpha0: round6(c.alpha0 + da),
                        kt_kn: round6(c.kt_kn + dk),
                        knb_knp: round6(c.knb_knp * fb.exp2()),
                        ..*c
                    };
                    let inside = (0.3 - 1e-9..=1.2 + 1e-9).contains(&s.kt_kn)
                        && (0.25 - 1e-9..=4.0 + 1e-9).contains(&s.knb_knp)
                        && s.alpha0 > 30.0
                        && s.alpha0 < 90.0;
                    if inside && seen.insert(s.key()) {
                        v.push(s);
                    }
                }
            }
        }
    }
    v
}

/// The statements whose verdict is not the same on every row: the ones a
/// choice of parameters decides.
pub fn contested(rows: &[Row]) -> Vec<usize> {
    let ok = ranked(rows);
    (0..STATEMENTS.len())
        .filter(|&i| {
            let first = ok.first().map(|r| r.verdicts[i]);
            ok.iter().any(|r| Some(r.verdicts[i]) != first)
        })
        .collect()
}

/// How many rows reproduce statement `i`, and the largest number of
/// statements reproduced by a row that reproduces it.
pub fn best_with(rows: &[Row], i: usize) -> (usize, Option<&Row>) {
    let ok = ranked(rows);
    let with: Vec<&&Row> = ok
        .iter()
        .filter(|r| r.verdicts[i] == Verdict::Yes)
        .collect();
    (with.len(), with.first().map(|r| **r))
}

// ------------------------------------------------------------- the figures

/// A panel of the map: a title and the statements that must all hold.
#[derive(Clone, Debug)]
pub struct MapPanel {
    /// The title.
    pub title: String,
    /// The ids of the statements (all must be `Yes`); empty: the number of
    /// statements reproduced.
    pub ids: Vec<&'static str>,
}

/// The map of where statements hold: one panel per [`MapPanel`], α0 along
/// x and `kt/kn` along y; each cell is coloured by the share of the rows
/// of that (α0, `kt/kn`) (over `knb/knp`, `g` and the volume) on which every
/// statement of the panel holds, and marked with the share in %. A panel
/// without statements shows the most statements reproduced by one row of
/// the cell, coloured from the fewest to the most. The cells of `marks`
/// (α0, `kt/kn`) are framed in black on every panel, and named in the key.
pub fn draw_map(
    path: &Path,
    title: &str,
    rows: &[Row],
    panels: &[MapPanel],
    marks: &[(f64, f64, &str)],
) -> DrawResult {
    let ok = ranked(rows);
    let mut alphas: Vec<f64> = ok.iter().map(|r| r.set.alpha0).collect();
    let mut kts: Vec<f64> = ok.iter().map(|r| r.set.kt_kn).collect();
    for v in [&mut alphas, &mut kts] {
        v.sort_by(f64::total_cmp);
        v.dedup();
    }
    if alphas.is_empty() || kts.is_empty() {
        return Err("no rows to map".into());
    }
    let cols = 2usize;
    let nrows = panels.len().div_ceil(cols);
    let (pw, ph) = (900u32, 420u32);
    let size = (pw * cols as u32, ph * nrows as u32 + 90);
    let cell_of = |r: &Row| {
        (
            alphas.iter().position(|&a| a == r.set.alpha0).unwrap_or(0),
            kts.iter().position(|&k| k == r.set.kt_kn).unwrap_or(0),
        )
    };
    // The range of the most statements reproduced in one cell.
    let mut most: HashMap<(usize, usize), usize> = HashMap::new();
    for r in &ok {
        let e = most.entry(cell_of(r)).or_insert(0);
        *e = (*e).max(r.score().0);
    }
    let lo = most.values().copied().min().unwrap_or(0);
    let hi = most.values().copied().max().unwrap_or(1).max(lo + 1);
    figure(path, size, title, |a| {
        let (grid, key) = a.split_vertically(ph * nrows as u32);
        let areas = grid.split_evenly((nrows, cols));
        for (panel, area) in panels.iter().zip(areas.iter()) {
            let idx: Vec<usize> = panel
                .ids
                .iter()
                .filter_map(|id| statements::index(id))
                .collect();
            // (holding, total) per cell, or the most reproduced.
            let mut cells: HashMap<(usize, usize), (usize, usize)> = HashMap::new();
            for r in &ok {
                let e = cells.entry(cell_of(r)).or_insert((0, 0));
                if idx.is_empty() {
                    e.0 = e.0.max(r.score().0);
                } else {
                    e.1 += 1;
                    if idx.iter().all(|&i| r.verdicts[i] == Verdict::Yes) {
                        e.0 += 1;
                    }
                }
            }
            let mut chart = t!(ChartBuilder::on(area)
                .caption(&panel.title, (FONT, 17))
                .margin(10)
                .x_label_area_size(40)
                .y_label_area_size(56)
                .build_cartesian_2d(
                    -0.5..alphas.len() as f64 - 0.5,
                    -0.5..kts.len() as f64 - 0.5
                ));
            t!(chart
                .configure_mesh()
                .disable_mesh()
                .x_desc("opening angle α0 [°]")
                .y_desc("kt/kn")
                .x_labels(alphas.len())
                .y_labels(kts.len())
                .x_label_formatter(&|x| {
                    let i = x.round();
                    if (x - i).abs() < 1e-6 && i >= 0.0 && (i as usize) < alphas.len() {
                        let a = alphas[i as usize];
                        if a.fract() == 0.0 && (a as i64) % 2 == 0 {
                            return format!("{a}");
                        }
                    }
                    String::new()
                })
                .y_label_formatter(&|y| {
                    let i = y.round();
                    if (y - i).abs() < 1e-6 && i >= 0.0 && (i as usize) < kts.len() {
                        format!("{}", kts[i as usize])
                    } else {
                        String::new()
                    }
                })
                .label_style((FONT, 13))
                .axis_desc_style((FONT, 14))
                .draw());
            for (&(i, j), &(n, tot)) in &cells {
                let share = if idx.is_empty() {
                    (0.05 + 0.95 * (n.saturating_sub(lo)) as f64 / (hi - lo) as f64).min(1.0)
                } else {
                    n as f64 / tot.max(1) as f64
                };
                let fill = heat(share);
                let (x, y) = (i as f64, j as f64);
                t!(chart.draw_series(std::iter::once(Rectangle::new(
                    [(x - 0.5, y - 0.5), (x + 0.5, y + 0.5)],
                    fill.filled()
                ))));
                let text = if idx.is_empty() {
                    format!("{n}")
                } else if n == 0 {
                    String::new()
                } else {
                    format!("{:.0}", 100.0 * share)
                };
                let style = TextStyle::from((FONT, 10).into_font())
                    .color(if share > 0.6 { &WHITE } else { &INK })
                    .pos(Pos::new(HPos::Center, VPos::Center));
                t!(chart.draw_series(std::iter::once(Text::new(text, (x, y), style))));
            }
            for &(a, k, _) in marks {
                let (Some(i), Some(j)) = (
                    alphas.iter().position(|&x| (x - a).abs() < 1e-9),
                    kts.iter().position(|&x| (x - k).abs() < 1e-9),
                ) else {
                    continue;
                };
                let (x, y) = (i as f64, j as f64);
                t!(chart.draw_series(std::iter::once(Rectangle::new(
                    [(x - 0.5, y - 0.5), (x + 0.5, y + 0.5)],
                    INK.stroke_width(3)
                ))));
            }
        }
        let style = TextStyle::from((FONT, 15).into_font()).color(&GREY);
        let named: Vec<String> = marks
            .iter()
            .map(|(a, k, l)| format!("{l} (α0 = {}°, kt/kn = {})", short(*a), short(*k)))
            .collect();
        t!(key.draw(&Text::new(
            "Each cell: one (α0, kt/kn); the number is the share [%] of its sets (knb/knp, g, cell volume) \
             on which every statement of the panel holds (white: none); first panel: the most statements \
             reproduced by one set.",
            (30, 8),
            style.clone()
        )));
        t!(key.draw(&Text::new(
            format!("Framed: {}.", named.join("; ")),
            (30, 28),
            style.clone()
        )));
        for (k, s) in [0.0, 0.25, 0.5, 0.75, 1.0].iter().enumerate() {
            let x = 30 + 110 * k as i32;
            t!(key.draw(&Rectangle::new([(x, 50), (x + 30, 70)], heat(*s).filled())));
            t!(key.draw(&Rectangle::new(
                [(x, 50), (x + 30, 70)],
                GREY.stroke_width(1)
            )));
            t!(key.draw(&Text::new(
                format!("{:.0} %", 100.0 * s),
                (x + 36, 53),
                (FONT, 14)
            )));
        }
        Ok(())
    })
}

/// A colour from white (0) through yellow and orange to dark red (1).
fn heat(s: f64) -> RGBColor {
    if s <= 0.0 {
        return WHITE;
    }
    let s = s.clamp(0.0, 1.0);
    let stops = [
        (0.0, (255.0, 245.0, 200.0)),
        (0.35, (250.0, 200.0, 90.0)),
        (0.7, (225.0, 100.0, 40.0)),
        (1.0, (140.0, 20.0, 30.0)),
    ];
    let i = stops.iter().rposition(|(x, _)| *x <= s).unwrap_or(0).min(2);
    let (x0, c0) = stops[i];
    let (x1, c1) = stops[i + 1];
    let f = (s - x0) / (x1 - x0);
    let m = |a: f64, b: f64| (a + f * (b - a)).round() as u8;
    RGBColor(m(c0.0, c1.0), m(c0.1, c1.1), m(c0.2, c1.2))
}

/// The Pareto figure: every row as a disc (statements on the specimen
/// against statements on the cells reproduced; its area, the number of
/// rows with those counts), the front joined and labelled (with the count
/// at the directions of `verified` where a row of it has the set), the
/// most statements each scale has as dashed lines, and the sets of `marks`
/// circled and named.
pub fn draw_pareto(
    path: &Path,
    title: &str,
    rows: &[Row],
    verified: &[Row],
    marks: &[(ParamSet, &str)],
) -> DrawResult {
    let ok = ranked(rows);
    let front = pareto(rows);
    let testable = |scale: Scale| {
        STATEMENTS
            .iter()
            .filter(|s| s.scale == scale && s.testable())
            .count() as f64
    };
    let (sp, ce) = (testable(Scale::Specimen), testable(Scale::Cells));
    let obj = |r: &Row| {
        (
            r.yes_on(Scale::Specimen) as f64,
            r.yes_on(Scale::Cells) as f64,
        )
    };
    figure(path, (1300, 820), title, |a| {
        let mut chart = t!(ChartBuilder::on(a)
            .margin(20)
            .x_label_area_size(50)
            .y_label_area_size(60)
            .build_cartesian_2d(-0.5..sp + 1.0, -0.5..ce + 1.0));
        t!(chart
            .configure_mesh()
            .x_desc("statements on the specimen reproduced (Figs. 9–15)")
            .y_desc("statements on the cells reproduced (Figs. 16–21)")
            .x_labels(sp as usize / 2 + 2)
            .y_labels(ce as usize / 2 + 2)
            .x_label_formatter(&|v| format!("{v:.0}"))
            .y_label_formatter(&|v| format!("{v:.0}"))
            .label_style((FONT, 14))
            .axis_desc_style((FONT, 16))
            .light_line_style(RGBColor(240, 240, 240))
            .draw());
        let dash = |from: (f64, f64), to: (f64, f64)| {
            DashedLineSeries::new(vec![from, to], 6, 4, GREY.stroke_width(1))
        };
        t!(chart.draw_series(dash((sp, -0.5), (sp, ce + 1.0))));
        t!(chart.draw_series(dash((-0.5, ce), (sp + 1.0, ce))));
        let small = TextStyle::from((FONT, 13).into_font()).color(&GREY);
        t!(chart.draw_series(std::iter::once(Text::new(
            format!("all {ce:.0} testable statements on the cells"),
            (0.0, ce + 0.1),
            small.clone().pos(Pos::new(HPos::Left, VPos::Bottom))
        ))));
        t!(chart.draw_series(std::iter::once(Text::new(
            format!("all {sp:.0} testable statements on the specimen "),
            (sp, 1.0),
            small.pos(Pos::new(HPos::Right, VPos::Bottom))
        ))));
        let mut at: HashMap<(usize, usize), usize> = HashMap::new();
        for r in &ok {
            *at.entry((r.yes_on(Scale::Specimen), r.yes_on(Scale::Cells)))
                .or_insert(0) += 1;
        }
        for (&(x, y), &n) in &at {
            let rad = (2.0 + 2.0 * (n as f64).sqrt()).min(24.0) as i32;
            t!(chart.draw_series(std::iter::once(Circle::new(
                (x as f64, y as f64),
                rad,
                RGBColor(60, 120, 200).mix(0.35).filled()
            ))));
        }
        let pts: Vec<(f64, f64)> = front.iter().map(|r| obj(r)).collect();
        t!(chart.draw_series(LineSeries::new(pts.clone(), RED.stroke_width(2))));
        for (r, p) in front.iter().zip(&pts) {
            t!(chart.draw_series(std::iter::once(Circle::new(*p, 5, RED.filled()))));
            let again = verified
                .iter()
                .find(|v| v.set == r.set)
                .map_or(String::new(), |v| {
                    format!(" ({} at {} directions)", v.score().0, v.directions)
                });
            let label = format!(" {} yes{again}: {} ", r.score().0, r.set.label());
            // Right of the point in the left half, left of it in the right half.
            let h = if p.0 > 0.6 * sp {
                HPos::Right
            } else {
                HPos::Left
            };
            let style = TextStyle::from((FONT, 13).into_font())
                .color(&INK)
                .pos(Pos::new(h, VPos::Bottom));
            t!(chart.draw_series(std::iter::once(Text::new(label, *p, style))));
        }
        for (k, (set, name)) in marks.iter().enumerate() {
            let Some(r) = ok.iter().find(|r| r.set == *set) else {
                continue;
            };
            let p = obj(r);
            t!(chart.draw_series(std::iter::once(Circle::new(p, 9, INK.stroke_width(2)))));
            let style = TextStyle::from((FONT, 13).into_font())
                .color(&INK)
                .pos(Pos::new(HPos::Right, VPos::Top));
            let y = p.1 - 0.35 - 0.45 * k as f64;
            t!(chart.draw_series(std::iter::once(Text::new(
                format!(
                    "{name}: {} yes at {} directions ",
                    r.score().0,
                    r.directions
                ),
                (p.0 - 0.2, y),
                style
            ))));
        }
        Ok(())
    })
}

// -------------------------------------------------------------- the report

/// The Markdown table of rows: the set, the counts and the verdicts of the
/// `ids`.
pub fn rows_table(rows: &[&Row], ids: &[&str]) -> String {
    let mut s =
        String::from("| α0 [°] | kt/kn | knb/knp | g | volume | yes | partly | specimen | cells |");
    for id in ids {
        let _ = write!(s, " {id} |");
    }
    s.push_str("\n| ---: | ---: | ---: | ---: | --- | ---: | ---: | ---: | ---: |");
    for _ in ids {
        s.push_str(" --- |");
    }
    s.push('\n');
    for r in rows {
        let t = r.tally();
        let p = &r.set;
        let _ = write!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            short(p.alpha0),
            short(p.kt_kn),
            short(p.knb_knp),
            u8::from(p.g),
            p.volume.as_str(),
            t.yes,
            t.partly,
            r.yes_on(Scale::Specimen),
            r.yes_on(Scale::Cells)
        );
        for id in ids {
            let v = r.verdict(id).map_or("?", Verdict::as_str);
            let _ = write!(s, " {v} |");
        }
        s.push('\n');
    }
    s
}

/// How many rows reproduce both statement `a` and statement `b`.
pub fn together(rows: &[Row], a: &str, b: &str) -> usize {
    ranked(rows)
        .iter()
        .filter(|r| r.verdict(a) == Some(Verdict::Yes) && r.verdict(b) == Some(Verdict::Yes))
        .count()
}

/// The Markdown table of [`together`]: a row per statement of `rows_ids`,
/// a column per statement of `cols_ids`; the first column counts the rows
/// that reproduce the row's statement.
pub fn together_table(rows: &[Row], rows_ids: &[&str], cols_ids: &[&str]) -> String {
    let mut s = String::from("| | alone |");
    for c in cols_ids {
        let _ = write!(s, " {c} |");
    }
    s.push_str("\n| --- | ---: |");
    for _ in cols_ids {
        s.push_str(" ---: |");
    }
    s.push('\n');
    let _ = write!(s, "| alone | |");
    for c in cols_ids {
        let _ = write!(s, " {} |", together(rows, c, c));
    }
    s.push('\n');
    for r in rows_ids {
        let _ = write!(s, "| {r} | {} |", together(rows, r, r));
        for c in cols_ids {
            let _ = write!(s, " {} |", together(rows, r, c));
        }
        s.push('\n');
    }
    s
}

/// Wall time and size of one stage of a study.
#[derive(Clone, Debug, PartialEq)]
pub struct Cost {
    /// The stage.
    pub stage: String,
    /// Its parameter sets.
    pub sets: usize,
    /// Its runs (seven per set, less the unbonded runs shared).
    pub runs: usize,
    /// Directions of the runs.
    pub directions: usize,
    /// Wall time \[s\] (of the calls that ran it).
    pub wall_s: f64,
}

/// The runs of a set of sets: six per set, plus one unbonded run per
/// (α0, `kt/kn`, `g`, volume).
pub fn runs_of(sets: &[ParamSet]) -> usize {
    let u: HashSet<String> = sets.iter().map(ParamSet::unbonded_key).collect();
    6 * sets.len() + u.len()
}

/// The report of a study: the search file rows of each stage, and their
/// costs.
pub fn report(coarse: &[Row], refined: &[Row], verified: &[Row], costs: &[Cost]) -> String {
    let mut s = String::from(
        "# The search of the parameter space\n\nWritten by `./scripts/paper-search` \
         (`crates/hbond-cli/examples/paper_search.rs`, `crates/hbond-cli/src/paper/search.rs`); \
         `docs/paper.md` discusses it. Each set runs the seven paper scenes and checks the 53 \
         statements of `docs/paper.md` (`crates/hbond-cli/src/paper/statements.rs`); \
         \"yes\" counts the statements reproduced, \"specimen\" and \"cells\" those of Figs. 9–15 \
         and of Figs. 16–21.\n",
    );
    s.push_str("\n## Cost\n\n| stage | sets | runs | directions | wall time |\n| --- | ---: | ---: | ---: | ---: |\n");
    for c in costs {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} |",
            c.stage,
            c.sets,
            c.runs,
            c.directions,
            duration(c.wall_s)
        );
    }
    let all: Vec<Row> = coarse.iter().chain(refined).cloned().collect();
    let ids: Vec<&str> = [
        "9.4", "9.7", "11.2", "10.5", "16.5", "16.6", "17.1", "17.2", "19.4", "21.1",
    ]
    .to_vec();
    s.push_str("\n## Best sets at 360 directions\n\n");
    let v = ranked(verified);
    s.push_str(&rows_table(&v, &ids));
    s.push_str("\n## Best sets of the search (180 directions)\n\n");
    let r = ranked(&all);
    s.push_str(&rows_table(&r[..r.len().min(20)], &ids));
    s.push_str(
        "\n## Pareto front: statements on the specimen against the cells (180 directions)\n\n",
    );
    s.push_str(&rows_table(&pareto(&all), &ids));
    s.push_str(
        "\n## Statements reproduced together (sets of the coarse and the fine grids, 180 directions)\n\n",
    );
    s.push_str(&together_table(
        &all,
        &["9.2", "9.3", "9.4", "9.7", "11.1", "11.2", "13.5"],
        &["16.5", "16.6", "17.1", "17.2", "19.4", "19.5", "21.1"],
    ));
    s.push_str("\n## Each statement: how many sets reproduce it, and the best of them\n\n");
    s.push_str("| # | paper | sets (of ");
    let _ = write!(
        s,
        "{}) | best set with it | its yes |\n| --- | --- | ---: | --- | ---: |\n",
        r.len()
    );
    for (i, st) in STATEMENTS.iter().enumerate() {
        let (n, best) = best_with(&all, i);
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} |",
            st.id,
            st.text,
            n,
            best.map_or("none".into(), |b| b.set.label()),
            best.map_or("–".into(), |b| b.score().0.to_string())
        );
    }
    s
}
