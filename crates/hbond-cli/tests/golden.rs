//! Golden outputs: each built-in scene run at 90 and 360 directions
//! (`hbond run <scene> --quiet -o DIR --set fabric.directions=N`) gives the
//! `history.csv`, `failures.csv` and `cells.csv` of
//! `tests/golden/reference/<scene>-<N>/` at the top of the workspace, to
//! round-off: a change of the kernel may move results at round-off level,
//! not physics.
//!
//! The comparison, by column name, with these tolerances:
//!
//! - `failures.csv`: the same number of events; events matched by
//!   (orientation, replica, contact, mode), as multisets ordered within a
//!   key by the located strain; each matched event in the same stage, its
//!   located `eps11`, `eps22`, `eps12` within [`STRAIN_TOL`] absolute and
//!   its orientation within [`ANGLE_TOL`]. Its `step` may differ by one (the
//!   event moved across a step boundary): that is recorded and printed, not
//!   a failure.
//! - `history.csv`: the same (stage, step) sequence; the stresses `sig11`,
//!   `sig22`, `sig12`, `p`, `q` within [`STRESS_REL`] × the stress scale
//!   (the largest |σ11|, |σ22|, |σ12| of the reference history); `q_error`
//!   within [`STRESS_REL`] × the scale + [`Q_ERROR_REL`] × |reference|;
//!   every other numeric column (the strains `eps11`, `eps22`, `eps12`
//!   that the mixed control solves for, `eps11_stage`, `eps_v`, `cycle`,
//!   `bond_failure_ratio`, `failed_*`, `active_fraction`,
//!   `sliding_fraction`) within [`ABS_TOL`] absolute. Not compared
//!   ([`HISTORY_SKIPPED`]): `p_error`, `q_error_reliable` (a threshold on
//!   `q_error`), `q_replica_se`, `p_replica_se`, `second_order_work` (a
//!   ratio of increments that can be round-off over round-off) and
//!   `iterations` (which round-off may change by one).
//! - `cells.csv`: rows matched by (stage, step, orientation, replica); the
//!   forces `fn1`, `ft1`, `fn2` within [`FORCE_REL`] × the force scale (the
//!   largest |force| of the reference file); `d1`, `d2` within
//!   [`LENGTH_REL`] × the largest |d|; `alpha_deg` within [`ANGLE_TOL`]
//!   degrees; the meso-strains `eps_n`, `eps_t` within [`STRAIN_TOL`]; the
//!   drawn strengths `rnc1` … `rs2` within [`STRENGTH_REL`] × the largest
//!   finite strength (`inf` only against `inf`); the contact states and the
//!   booleans equal.
//!
//! The one exception: the rows of `history.csv` and `cells.csv` within one
//! step of an event that moved across a step boundary (the step before,
//! the steps of, and the step after) may differ beyond tolerance; the test
//! prints those steps and what differed in them, and fails on anything
//! else. It prints the worst difference (relative to its tolerance) of
//! every scene and file, and writes the worst of every column to the file
//! named by `HBOND_GOLDEN_REPORT` if that is set.
//!
//! `q_error` is compared because it passes: on the reference itself, and
//! (checked when this test was written, with the validated binary) on runs
//! moved at round-off by one ulp of `material.radius` or of the normal
//! particle stiffness, where its worst difference was 1.5e-6 of its
//! tolerance and that of any compared value about 1e-4 (a force of a
//! tracked cell of `paper-biaxial-unbonded` at 90 directions). The
//! `summary.json` and `scene.yaml` of a run are not compared: the summary
//! is made of these rows and of Newton counts, which round-off may change.
//!
//! A change that moves results on purpose (a change of physics)
//! regenerates the reference with
//! `HBOND_UPDATE_GOLDEN=1 cargo test --release -p hbond-cli --test tests golden`
//! and says so in its commit.

use crate::util::Sandbox;
use std::cmp::Ordering;
use std::collections::{BTreeMap, BTreeSet};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

const SCENES: [&str; 4] = [
    "paper-biaxial-bonded",
    "paper-biaxial-unbonded",
    "proportional",
    "general",
];
const DIRECTIONS: [usize; 2] = [90, 360];
const FILES: [&str; 3] = ["history.csv", "failures.csv", "cells.csv"];

/// Strains (the located strains of an event, the history's strains, the
/// meso-strains of a cell), absolute.
const STRAIN_TOL: f64 = 1e-9;
/// Stresses, relative to the stress scale of the scene.
const STRESS_REL: f64 = 1e-9;
/// `q_error`: relative to itself, on top of [`STRESS_REL`] × the scale.
const Q_ERROR_REL: f64 = 1e-6;
/// The other numeric columns of the history (fractions, ratios), absolute.
const ABS_TOL: f64 = 1e-9;
/// Forces of a cell, relative to the force scale of the file.
const FORCE_REL: f64 = 1e-9;
/// Branch lengths of a cell, relative to the largest of the file.
const LENGTH_REL: f64 = 1e-9;
/// Angles (`alpha_deg`, `orientation_deg`), in degrees.
const ANGLE_TOL: f64 = 1e-9;
/// Drawn bond strengths, relative to the largest finite one of the file.
const STRENGTH_REL: f64 = 1e-9;
/// History columns not compared.
const HISTORY_SKIPPED: [&str; 6] = [
    "p_error",
    "q_error_reliable",
    "q_replica_se",
    "p_replica_se",
    "second_order_work",
    "iterations",
];
/// How many offending values the failure message lists.
const LISTED: usize = 10;

/// `tests/golden/reference` at the top of the workspace.
fn reference_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/golden/reference")
}

// ---------------------------------------------------------------------------
// A CSV file, read by header name.

/// The header and the fields of a CSV file.
#[derive(Clone, Debug)]
struct Table {
    header: Vec<String>,
    rows: Vec<Vec<String>>,
}

impl Table {
    fn parse(text: &str) -> Result<Table, String> {
        let mut r = csv::Reader::from_reader(text.as_bytes());
        let header = r
            .headers()
            .map_err(|e| e.to_string())?
            .iter()
            .map(str::to_string)
            .collect();
        let rows = r
            .records()
            .map(|x| {
                x.map(|x| x.iter().map(str::to_string).collect())
                    .map_err(|e| e.to_string())
            })
            .collect::<Result<_, _>>()?;
        Ok(Table { header, rows })
    }

    fn read(path: &Path) -> Table {
        let text =
            std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        Table::parse(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
    }

    fn col(&self, name: &str) -> Option<usize> {
        self.header.iter().position(|h| h == name)
    }

    /// The field of row `i` in column `name` ("" if there is no such
    /// column: a missing column is reported once, by [`header_check`]).
    fn get(&self, i: usize, name: &str) -> &str {
        self.col(name).map_or("", |c| &self.rows[i][c])
    }

    /// The field as a number (NaN if it is not one).
    fn num(&self, i: usize, name: &str) -> f64 {
        self.get(i, name).parse().unwrap_or(f64::NAN)
    }

    /// Sets a field (the self-checks perturb a table in memory).
    fn set(&mut self, i: usize, name: &str, value: f64) {
        let c = self.col(name).unwrap();
        self.rows[i][c] = value.to_string();
    }

    /// The largest |value| of the columns `names`, finite values only.
    fn scale(&self, names: &[&str]) -> f64 {
        (0..self.rows.len())
            .flat_map(|i| names.iter().map(move |n| (i, n)))
            .map(|(i, n)| self.num(i, n).abs())
            .filter(|x| x.is_finite())
            .fold(0.0, f64::max)
    }
}

/// The three files of one run.
#[derive(Clone, Debug)]
struct Run {
    history: Table,
    failures: Table,
    cells: Table,
}

impl Run {
    fn read(dir: &Path) -> Run {
        Run {
            history: Table::read(&dir.join("history.csv")),
            failures: Table::read(&dir.join("failures.csv")),
            cells: Table::read(&dir.join("cells.csv")),
        }
    }
}

/// An orientation as a key: to 1e-6 degree, so that round-off in it does
/// not unmatch rows (the value itself is compared within [`ANGLE_TOL`]).
fn angle_key(field: &str) -> String {
    match field.parse::<f64>() {
        Ok(x) => format!("{:.6}", x + 0.0),
        Err(_) => field.to_string(),
    }
}

// ---------------------------------------------------------------------------
// The report of a comparison.

/// One value compared.
#[derive(Clone, Debug)]
struct Diff {
    case: String,
    file: &'static str,
    row: String,
    column: String,
    reference: String,
    new: String,
    /// |new − reference|; infinite for text that differs or a missing value.
    diff: f64,
    tol: f64,
}

impl Diff {
    /// The difference relative to the tolerance.
    fn ratio(&self) -> f64 {
        if self.diff == 0.0 {
            0.0
        } else if self.tol > 0.0 {
            self.diff / self.tol
        } else {
            f64::INFINITY
        }
    }

    fn fails(&self) -> bool {
        self.diff > self.tol || self.tol.is_nan()
    }

    fn line(&self) -> String {
        format!(
            "{} {} {}, column {}: reference {}, new {}, difference {:.3e}, tolerance {:.3e}",
            self.case,
            self.file,
            self.row,
            self.column,
            self.reference,
            self.new,
            self.diff,
            self.tol
        )
    }
}

/// An event found in another step than in the reference.
#[derive(Clone, Debug)]
struct Moved {
    case: String,
    event: String,
    reference_step: usize,
    new_step: usize,
}

/// Everything a comparison found.
#[derive(Default, Debug)]
struct Report {
    /// Beyond tolerance, outside the excepted rows.
    failures: Vec<Diff>,
    /// Beyond tolerance inside the excepted rows: printed, allowed.
    excepted: Vec<Diff>,
    moved: Vec<Moved>,
    /// The excepted steps of each case.
    excepted_steps: BTreeMap<String, BTreeSet<usize>>,
    /// The worst numeric difference (relative to its tolerance) of each
    /// (case, file, column), excepted rows left out.
    worst: BTreeMap<(String, &'static str, String), Diff>,
    /// Numeric values compared, and how many of them differ at all.
    compared: usize,
    differing: usize,
    /// The same, per (case, file).
    counts: BTreeMap<(String, &'static str), (usize, usize)>,
}

impl Report {
    /// Records one comparison; `tol` of `None` asks for equal text.
    #[allow(clippy::too_many_arguments)]
    fn check(
        &mut self,
        case: &str,
        file: &'static str,
        row: &str,
        column: &str,
        reference: &str,
        new: &str,
        tol: Option<f64>,
        excepted: bool,
    ) {
        let (diff, tol, numeric) = match tol {
            Some(tol) => match (reference.parse::<f64>(), new.parse::<f64>()) {
                (Ok(a), Ok(b)) if a == b => (0.0, tol, true),
                (Ok(a), Ok(b)) if (a - b).is_finite() => ((a - b).abs(), tol, true),
                _ => (f64::INFINITY, tol, true),
            },
            None if reference == new => (0.0, 0.0, false),
            None => (f64::INFINITY, 0.0, false),
        };
        let d = Diff {
            case: case.to_string(),
            file,
            row: row.to_string(),
            column: column.to_string(),
            reference: reference.to_string(),
            new: new.to_string(),
            diff,
            tol,
        };
        if numeric && !excepted {
            let count = self.counts.entry((case.to_string(), file)).or_default();
            self.compared += 1;
            count.0 += 1;
            if reference != new {
                self.differing += 1;
                count.1 += 1;
            }
            let key = (case.to_string(), file, column.to_string());
            let worse = self.worst.get(&key).is_none_or(|w| d.ratio() > w.ratio());
            if worse {
                self.worst.insert(key, d.clone());
            }
        }
        if d.fails() {
            if excepted {
                self.excepted.push(d);
            } else {
                self.failures.push(d);
            }
        }
    }

    /// A failure that is not a value: a count, a missing row or column.
    fn fail(&mut self, case: &str, file: &'static str, row: &str, what: &str, r: &str, n: &str) {
        self.failures.push(Diff {
            case: case.to_string(),
            file,
            row: row.to_string(),
            column: what.to_string(),
            reference: r.to_string(),
            new: n.to_string(),
            diff: f64::INFINITY,
            tol: 0.0,
        });
    }

    /// The worst difference of each (case, file), numeric columns only.
    fn worst_per_file(&self) -> BTreeMap<(String, &'static str), &Diff> {
        let mut out: BTreeMap<(String, &'static str), &Diff> = BTreeMap::new();
        for ((case, file, _), d) in &self.worst {
            let e = out.entry((case.clone(), file)).or_insert(d);
            if d.ratio() > e.ratio() {
                *e = d;
            }
        }
        out
    }

    /// The worst difference of every column, one tab-separated line each.
    fn summary(&self) -> String {
        let mut s =
            String::from("case\tfile\tcolumn\tratio\tdifference\ttolerance\trow\treference\tnew\n");
        for d in self.worst.values() {
            writeln!(
                s,
                "{}\t{}\t{}\t{:e}\t{:e}\t{:e}\t{}\t{}\t{}",
                d.case,
                d.file,
                d.column,
                d.ratio(),
                d.diff,
                d.tol,
                d.row,
                d.reference,
                d.new
            )
            .unwrap();
        }
        s
    }
}

/// Both tables have the same columns (in any order); a missing one is a
/// failure.
fn header_check(rep: &mut Report, case: &str, file: &'static str, r: &Table, n: &Table) {
    for h in &r.header {
        if n.col(h).is_none() {
            rep.fail(case, file, "header", h, "present", "missing");
        }
    }
    for h in &n.header {
        if r.col(h).is_none() {
            rep.fail(case, file, "header", h, "missing", "present");
        }
    }
}

/// Orders two values of a strain (NaN last).
fn by_strain(t: &Table, a: usize, b: usize) -> Ordering {
    ["eps11", "eps22", "eps12"]
        .iter()
        .map(|c| t.num(a, c).total_cmp(&t.num(b, c)))
        .find(|o| o.is_ne())
        .unwrap_or(Ordering::Equal)
}

// ---------------------------------------------------------------------------
// The comparisons.

/// `failures.csv`. The steps the events that moved across a step boundary
/// except, into the report.
fn compare_failures(rep: &mut Report, case: &str, r: &Table, n: &Table) {
    const F: &str = "failures.csv";
    header_check(rep, case, F, r, n);
    if r.rows.len() != n.rows.len() {
        rep.fail(
            case,
            F,
            "all",
            "number of events",
            &r.rows.len().to_string(),
            &n.rows.len().to_string(),
        );
    }
    let groups = |t: &Table| {
        let mut g: BTreeMap<[String; 4], Vec<usize>> = BTreeMap::new();
        for i in 0..t.rows.len() {
            let key = [
                angle_key(t.get(i, "orientation_deg")),
                t.get(i, "replica").to_string(),
                t.get(i, "contact").to_string(),
                t.get(i, "mode").to_string(),
            ];
            g.entry(key).or_default().push(i);
        }
        for v in g.values_mut() {
            v.sort_by(|&a, &b| by_strain(t, a, b));
        }
        g
    };
    let (gr, gn) = (groups(r), groups(n));
    let mut excepted = BTreeSet::new();
    for key in gr.keys().chain(gn.keys()).collect::<BTreeSet<_>>() {
        let name = format!(
            "event (θ {}, replica {}, contact {}, {})",
            key[0], key[1], key[2], key[3]
        );
        let (a, b) = (
            gr.get(key).map_or(&[][..], Vec::as_slice),
            gn.get(key).map_or(&[][..], Vec::as_slice),
        );
        if a.len() != b.len() {
            rep.fail(
                case,
                F,
                &name,
                "events of the key",
                &a.len().to_string(),
                &b.len().to_string(),
            );
            continue;
        }
        for (k, (&i, &j)) in a.iter().zip(b).enumerate() {
            let row = if a.len() > 1 {
                format!("{name} #{k}")
            } else {
                name.clone()
            };
            rep.check(
                case,
                F,
                &row,
                "stage",
                r.get(i, "stage"),
                n.get(j, "stage"),
                None,
                false,
            );
            let (sr, sn) = (r.get(i, "step"), n.get(j, "step"));
            match (sr.parse::<usize>(), sn.parse::<usize>()) {
                (Ok(x), Ok(y)) if x == y => {}
                (Ok(x), Ok(y)) if x.abs_diff(y) == 1 => {
                    rep.moved.push(Moved {
                        case: case.to_string(),
                        event: row.clone(),
                        reference_step: x,
                        new_step: y,
                    });
                    excepted.extend(x.min(y).saturating_sub(1)..=x.max(y) + 1);
                }
                _ => rep.check(case, F, &row, "step", sr, sn, None, false),
            }
            for (c, tol) in [
                ("orientation_deg", ANGLE_TOL),
                ("eps11", STRAIN_TOL),
                ("eps22", STRAIN_TOL),
                ("eps12", STRAIN_TOL),
            ] {
                rep.check(case, F, &row, c, r.get(i, c), n.get(j, c), Some(tol), false);
            }
        }
    }
    rep.excepted_steps
        .entry(case.to_string())
        .or_default()
        .extend(excepted);
}

/// `history.csv`.
fn compare_history(rep: &mut Report, case: &str, r: &Table, n: &Table) {
    const F: &str = "history.csv";
    header_check(rep, case, F, r, n);
    let excepted = rep.excepted_steps.get(case).cloned().unwrap_or_default();
    let scale = r.scale(&["sig11", "sig22", "sig12"]);
    if r.rows.len() != n.rows.len() {
        rep.fail(
            case,
            F,
            "all",
            "number of rows",
            &r.rows.len().to_string(),
            &n.rows.len().to_string(),
        );
    }
    for i in 0..r.rows.len().min(n.rows.len()) {
        let (stage, step) = (r.get(i, "stage"), r.get(i, "step"));
        let row = format!("line {} ({stage} step {step})", i + 2);
        if (stage, step) != (n.get(i, "stage"), n.get(i, "step")) {
            // The rest would be compared with other steps.
            let new = format!("{} step {}", n.get(i, "stage"), n.get(i, "step"));
            rep.fail(
                case,
                F,
                &row,
                "stage, step",
                &format!("{stage} step {step}"),
                &new,
            );
            break;
        }
        let exc = step.parse().is_ok_and(|s: usize| excepted.contains(&s));
        for c in &r.header {
            let c = c.as_str();
            if c == "stage" || c == "step" || HISTORY_SKIPPED.contains(&c) || n.col(c).is_none() {
                continue;
            }
            let (a, b) = (r.get(i, c), n.get(i, c));
            let tol = match c {
                "sig11" | "sig22" | "sig12" | "p" | "q" => Some(STRESS_REL * scale),
                "q_error" => Some(STRESS_REL * scale + Q_ERROR_REL * r.num(i, c).abs()),
                "eps11" | "eps22" | "eps12" => Some(STRAIN_TOL),
                _ if a.parse::<f64>().is_ok() => Some(ABS_TOL),
                _ => None,
            };
            rep.check(case, F, &row, c, a, b, tol, exc);
        }
    }
}

/// `cells.csv`.
fn compare_cells(rep: &mut Report, case: &str, r: &Table, n: &Table) {
    const F: &str = "cells.csv";
    header_check(rep, case, F, r, n);
    let excepted = rep.excepted_steps.get(case).cloned().unwrap_or_default();
    const STRENGTHS: [&str; 6] = ["rnc1", "rnt1", "rs1", "rnc2", "rnt2", "rs2"];
    let force = r.scale(&["fn1", "ft1", "fn2"]);
    let length = r.scale(&["d1", "d2"]);
    let strength = r.scale(&STRENGTHS);
    let index = |t: &Table| {
        let mut m = BTreeMap::new();
        let mut dup = Vec::new();
        for i in 0..t.rows.len() {
            let key = (
                t.get(i, "stage").to_string(),
                t.num(i, "step") as usize,
                angle_key(t.get(i, "orientation_deg")),
                t.get(i, "replica").to_string(),
            );
            if m.insert(key.clone(), i).is_some() {
                dup.push(key);
            }
        }
        (m, dup)
    };
    let ((ir, dr), (in_, dn)) = (index(r), index(n));
    for (k, which) in dr
        .iter()
        .map(|k| (k, "reference"))
        .chain(dn.iter().map(|k| (k, "new")))
    {
        let row = format!("({} step {}, θ {}, replica {})", k.0, k.1, k.2, k.3);
        rep.fail(case, F, &row, "row", "once", &format!("twice in {which}"));
    }
    for key in ir.keys().chain(in_.keys()).collect::<BTreeSet<_>>() {
        let row = format!("({} step {}, θ {}, replica {})", key.0, key.1, key.2, key.3);
        let (Some(&i), Some(&j)) = (ir.get(key), in_.get(key)) else {
            let has = |m: &BTreeMap<_, usize>| {
                if m.contains_key(key) {
                    "present"
                } else {
                    "missing"
                }
            };
            rep.fail(case, F, &row, "row", has(&ir), has(&in_));
            continue;
        };
        let exc = excepted.contains(&key.1);
        for c in &r.header {
            let c = c.as_str();
            if ["stage", "step", "replica"].contains(&c) || n.col(c).is_none() {
                continue;
            }
            let (a, b) = (r.get(i, c), n.get(j, c));
            let tol = match c {
                "fn1" | "ft1" | "fn2" => Some(FORCE_REL * force),
                "d1" | "d2" => Some(LENGTH_REL * length),
                "alpha_deg" | "orientation_deg" => Some(ANGLE_TOL),
                "eps_n" | "eps_t" => Some(STRAIN_TOL),
                _ if STRENGTHS.contains(&c) => Some(STRENGTH_REL * strength),
                "contact1" | "contact2" | "collapsed" | "bonded1" | "bonded2" => None,
                _ if a.parse::<f64>().is_ok() => Some(ABS_TOL),
                _ => None,
            };
            rep.check(case, F, &row, c, a, b, tol, exc);
        }
    }
}

/// One run against its reference; failures first, for the steps the
/// events that moved except.
fn compare_run(rep: &mut Report, case: &str, r: &Run, n: &Run) {
    for f in FILES {
        rep.counts.entry((case.to_string(), f)).or_default();
    }
    compare_failures(rep, case, &r.failures, &n.failures);
    compare_history(rep, case, &r.history, &n.history);
    compare_cells(rep, case, &r.cells, &n.cells);
}

/// Prints the moved events, the excepted steps and the worst differences.
fn print_report(rep: &Report) {
    for m in &rep.moved {
        eprintln!(
            "golden: {} {} moved from step {} to {}",
            m.case, m.event, m.reference_step, m.new_step
        );
    }
    for (case, steps) in rep.excepted_steps.iter().filter(|(_, s)| !s.is_empty()) {
        eprintln!("golden: {case}: rows of steps {steps:?} excepted");
    }
    for d in rep.excepted.iter().take(3 * LISTED) {
        eprintln!("golden: excepted: {}", d.line());
    }
    if rep.excepted.len() > 3 * LISTED {
        eprintln!(
            "golden: excepted: and {} more",
            rep.excepted.len() - 3 * LISTED
        );
    }
    eprintln!(
        "golden: {} values compared, {} not bit-identical; the worst of each file:",
        rep.compared, rep.differing
    );
    let worst = rep.worst_per_file();
    for ((case, file), &(compared, differing)) in &rep.counts {
        match worst.get(&(case.clone(), *file)) {
            None => eprintln!("golden:   {case} {file}: no values (no rows)"),
            Some(d) if d.ratio() == 0.0 => {
                eprintln!("golden:   {case} {file}: all {compared} values bit-identical")
            }
            Some(d) => eprintln!(
                "golden:   {case} {file}: {:.3e} of its tolerance ({} {}: {:.3e} against {:.3e}; \
                 {differing} of {compared} values not bit-identical)",
                d.ratio(),
                d.row,
                d.column,
                d.diff,
                d.tol
            ),
        }
    }
}

/// The message of a failed comparison: the first [`LISTED`] offenders.
fn failure_message(rep: &Report) -> String {
    let mut s = format!(
        "{} values differ from tests/golden/reference beyond round-off \
         (a deliberate change of physics regenerates it with HBOND_UPDATE_GOLDEN=1); the first:\n",
        rep.failures.len()
    );
    for d in rep.failures.iter().take(LISTED) {
        writeln!(s, "  {}", d.line()).unwrap();
    }
    let mut per_file: BTreeMap<(&str, &str), usize> = BTreeMap::new();
    for d in &rep.failures {
        *per_file.entry((d.case.as_str(), d.file)).or_default() += 1;
    }
    s.push_str("by file:");
    for ((case, file), k) in per_file {
        write!(s, " {case} {file}: {k};").unwrap();
    }
    s
}

#[test]
fn built_in_scenes_give_the_reference_outputs_to_round_off() {
    let tmp = Sandbox::new();
    let update = std::env::var_os("HBOND_UPDATE_GOLDEN").is_some();
    let mut rep = Report::default();
    for scene in SCENES {
        for n in DIRECTIONS {
            let case = format!("{scene}-{n}");
            let out = format!("out-{case}");
            let args = [
                "run",
                scene,
                "--quiet",
                "-o",
                &out,
                "--set",
                &format!("fabric.directions={n}"),
            ];
            tmp.ok(&args);
            let new_dir = tmp.path().join(&out);
            let ref_dir = reference_root().join(&case);
            if update {
                std::fs::create_dir_all(&ref_dir).unwrap();
                for f in FILES {
                    std::fs::copy(new_dir.join(f), ref_dir.join(f)).unwrap();
                }
                continue;
            }
            compare_run(&mut rep, &case, &Run::read(&ref_dir), &Run::read(&new_dir));
        }
    }
    if update {
        eprintln!("golden: regenerated {}", reference_root().display());
        return;
    }
    print_report(&rep);
    if let Some(path) = std::env::var_os("HBOND_GOLDEN_REPORT") {
        std::fs::write(&path, rep.summary()).unwrap();
    }
    assert!(rep.failures.is_empty(), "{}", failure_message(&rep));
}

// ---------------------------------------------------------------------------
// Self-checks of the comparison, on a reference perturbed in memory.

/// A reference with failures and tracked cells.
fn reference(case: &str) -> Run {
    Run::read(&reference_root().join(case))
}

/// The first row of the shear stage.
fn first_shear_row(t: &Table) -> usize {
    (0..t.rows.len())
        .find(|&i| t.get(i, "stage") == "shear")
        .unwrap()
}

#[test]
fn golden_comparison_passes_the_reference_against_itself() {
    for case in ["paper-biaxial-bonded-90", "general-360"] {
        let r = reference(case);
        let mut rep = Report::default();
        compare_run(&mut rep, case, &r, &r);
        assert!(rep.failures.is_empty(), "{}", failure_message(&rep));
        assert!(rep.moved.is_empty() && rep.excepted.is_empty());
        assert_eq!(rep.differing, 0);
        assert!(rep.compared > 5_000, "{} values compared", rep.compared);
        // Every file of the bonded scene had something to compare.
        if case == "paper-biaxial-bonded-90" {
            for f in FILES {
                assert!(rep.worst.keys().any(|(_, g, _)| *g == f), "{f}");
            }
        }
    }
}

#[test]
fn golden_comparison_reports_a_stress_moved_by_1e_7_of_its_scale() {
    let case = "paper-biaxial-bonded-90";
    let r = reference(case);
    let scale = r.history.scale(&["sig11", "sig22", "sig12"]);
    let mut n = r.clone();
    let i = first_shear_row(&n.history) + 200;
    let v = n.history.num(i, "sig11");
    n.history.set(i, "sig11", v + 1e-7 * scale);
    let mut rep = Report::default();
    compare_run(&mut rep, case, &r, &n);
    assert_eq!(rep.failures.len(), 1, "{:?}", rep.failures);
    let d = &rep.failures[0];
    assert_eq!((d.file, d.column.as_str()), ("history.csv", "sig11"));
    assert_eq!(
        d.row,
        format!("line {} (shear step {})", i + 2, r.history.get(i, "step"))
    );
    assert!((d.ratio() - 100.0).abs() < 1.0, "{}", d.ratio());
    assert!(failure_message(&rep).contains("sig11"));
}

#[test]
fn golden_comparison_passes_a_stress_moved_by_1e_12_of_its_scale() {
    let case = "paper-biaxial-bonded-90";
    let r = reference(case);
    let scale = r.history.scale(&["sig11", "sig22", "sig12"]);
    let mut n = r.clone();
    let i = first_shear_row(&n.history) + 200;
    for c in ["sig11", "sig22", "sig12", "p", "q"] {
        let v = n.history.num(i, c);
        n.history.set(i, c, v + 1e-12 * scale);
    }
    let mut rep = Report::default();
    compare_run(&mut rep, case, &r, &n);
    assert!(rep.failures.is_empty(), "{}", failure_message(&rep));
    // Seen, and measured against its tolerance.
    assert_eq!(rep.differing, 5);
    let w = &rep.worst[&(case.to_string(), "history.csv", "sig11".to_string())];
    assert!((w.ratio() - 1e-3).abs() < 1e-4, "{}", w.ratio());
}

#[test]
fn golden_comparison_excepts_an_event_moved_by_one_step() {
    let case = "paper-biaxial-bonded-90";
    let r = reference(case);
    let mut n = r.clone();
    // An event, one step later; the history of that step changed by far
    // more than round-off, as a bond that breaks a step later does.
    let e = 0;
    let step = r.failures.num(e, "step") as usize;
    n.failures.set(e, "step", (step + 1) as f64);
    let h = (0..r.history.rows.len())
        .find(|&i| r.history.num(i, "step") as usize == step)
        .unwrap();
    let v = n.history.num(h, "bond_failure_ratio");
    n.history.set(h, "bond_failure_ratio", v + 0.01);
    let v = n.history.num(h, "q");
    n.history.set(h, "q", v * 1.01);
    let mut rep = Report::default();
    compare_run(&mut rep, case, &r, &n);
    assert!(rep.failures.is_empty(), "{}", failure_message(&rep));
    assert_eq!(rep.moved.len(), 1);
    assert_eq!(
        (rep.moved[0].reference_step, rep.moved[0].new_step),
        (step, step + 1)
    );
    let steps: Vec<usize> = rep.excepted_steps[case].iter().copied().collect();
    assert_eq!(steps, vec![step - 1, step, step + 1, step + 2]);
    let cols: BTreeSet<&str> = rep.excepted.iter().map(|d| d.column.as_str()).collect();
    assert_eq!(cols, BTreeSet::from(["bond_failure_ratio", "q"]));

    // Two steps is not round-off.
    n.failures.set(e, "step", (step + 2) as f64);
    let mut rep = Report::default();
    compare_run(&mut rep, case, &r, &n);
    assert!(rep.moved.is_empty());
    assert!(
        rep.failures.iter().any(|d| d.column == "step"),
        "{:?}",
        rep.failures
    );
}

#[test]
fn golden_comparison_reports_a_lost_event_and_a_changed_contact_state() {
    let case = "paper-biaxial-bonded-90";
    let r = reference(case);
    let mut n = r.clone();
    n.failures.rows.pop();
    let c = n.cells.col("contact1").unwrap();
    let i = n.cells.rows.len() - 1;
    n.cells.rows[i][c] = if n.cells.rows[i][c] == "open" {
        "sliding".into()
    } else {
        "open".into()
    };
    let mut rep = Report::default();
    compare_run(&mut rep, case, &r, &n);
    let what: BTreeSet<&str> = rep.failures.iter().map(|d| d.column.as_str()).collect();
    assert!(
        what.contains("number of events")
            && what.contains("events of the key")
            && what.contains("contact1"),
        "{what:?}"
    );
}
