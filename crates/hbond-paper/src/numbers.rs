//! `docs/paper/numbers.md`: every number measured on the paper runs, one
//! section per figure (or group of figures), in the order of the paper.

use super::{biaxial, cells, proportional, Runs};
use std::fmt::Write as _;

/// A Markdown document of sections of two-column tables.
#[derive(Clone, Debug)]
pub struct Numbers(String);

impl Default for Numbers {
    fn default() -> Self {
        Self::new()
    }
}

impl Numbers {
    /// The document with its title and preamble.
    pub fn new() -> Self {
        Numbers(String::from(
            "# Numbers measured on the paper runs\n\nWritten by `./scripts/paper` \
             (`crates/hbond-paper/examples/paper_figures.rs`); `docs/paper.md` quotes them. \
             Strains in %, from the end of the consolidation; stresses in kPa.\n",
        ))
    }

    /// Start a section `s` and its table.
    pub fn section(&mut self, s: &str) {
        let _ = write!(self.0, "\n## {s}\n\n| quantity | value |\n| --- | --- |\n");
    }

    /// A row of the table: a quantity and its value.
    pub fn row(&mut self, k: &str, v: impl std::fmt::Display) {
        let _ = writeln!(self.0, "| {k} | {v} |");
    }

    /// The Markdown text.
    pub fn into_string(self) -> String {
        self.0
    }
}

/// A value with two decimals and its unit, or "none".
pub fn opt(v: Option<f64>, unit: &str) -> String {
    v.map(|x| format!("{x:.2} {unit}"))
        .unwrap_or_else(|| "none".into())
}

/// The whole of `docs/paper/numbers.md`.
pub fn numbers(r: &Runs) -> String {
    let mut n = Numbers::new();
    biaxial::fig09_numbers(&mut n, r);
    biaxial::fig10_numbers(&mut n, r);
    proportional::fig11_12_numbers(&mut n, r);
    biaxial::fig13_14_numbers(&mut n, r);
    biaxial::fig15_numbers(&mut n, r);
    cells::fig16_numbers(&mut n, r);
    cells::fig17_numbers(&mut n, r);
    cells::tracked_cells_numbers(&mut n, r);
    n.into_string()
}
