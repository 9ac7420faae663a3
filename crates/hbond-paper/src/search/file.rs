//! The search file: one CSV row per parameter set ([`Row`], its
//! [`COLUMNS`]), read back on restart ([`read`]), appended a flushed row at
//! a time while a search runs (`Appender`) and rewritten whole in the
//! order of the grid at its end ([`write()`]).

use super::grid::{ParamSet, Volume};
use crate::statements::{self, Scale, Tally, Verdict, STATEMENTS};
use std::io::Write as _;
use std::path::Path;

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

/// The key of a row in a search file: its set and its directions.
pub(super) fn file_key(set: &ParamSet, directions: usize) -> String {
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
pub(super) struct Appender {
    file: std::fs::File,
}

impl Appender {
    /// Open `path` to append to it, with the header if it is new or empty.
    pub(super) fn open(path: &Path) -> Result<Appender, String> {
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

    /// Append the record of `r`, flushed.
    pub(super) fn push(&mut self, r: &Row) -> Result<(), String> {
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
