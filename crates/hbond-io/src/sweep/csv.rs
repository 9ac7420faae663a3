//! `sweep.csv`: streamed as the runs finish ([`SweepCsv`], flushed after
//! every row, so an interrupted sweep keeps its rows), rewritten in run
//! order at the end, and read back ([`read_csv`]) to resume a sweep.

use super::{header, SweepError, SweepRow, SWEEP_COLUMNS};
use crate::output::OutputError;
use std::fs::File;
use std::io;
use std::path::{Path, PathBuf};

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
    use crate::sweep::{Axis, Sweep};

    fn axis(key: &str, values: &[&str]) -> Axis {
        Axis::single(key, values.iter().map(|v| v.to_string()).collect())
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
