//! The search of the parameter space for the set that reproduces the
//! paper: every [`ParamSet`] of a [`Grid`] runs the seven paper scenes in
//! memory ([`Runs::simulate`](crate::Runs::simulate)) and is scored by the
//! checks of [`statements`](crate::statements).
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
//! the report ([`report()`]): the best set, the Pareto front of the
//! statements on the specimen against those on the cells ([`pareto`]),
//! and the maps of which statement holds where ([`draw_map`]).
//!
//! Each concern is a module, and every public item is re-exported here:
//!
//! - [`grid`]: the parameter space, its sets and grids;
//! - [`file`](mod@file): the search file, one CSV row per set, resumable;
//! - [`runner`]: running the sets of a grid and resuming a search;
//! - [`front`]: the ranking and the Pareto front of the rows;
//! - [`plot`]: the map and Pareto figures;
//! - [`report`](mod@report): the Markdown report of a study.

pub mod file;
pub mod front;
pub mod grid;
pub mod plot;
pub mod report;
pub mod runner;

pub use file::{read, write, Row, COLUMNS};
pub use front::{best_with, contested, pareto, ranked};
pub use grid::{refine, short, Grid, ParamSet, Volume};
pub use plot::{draw_map, draw_pareto, MapPanel};
pub use report::{report, rows_table, runs_of, together, together_table, Cost};
pub use runner::{evaluate, paper_knp, row_of, run, Options, Search};
