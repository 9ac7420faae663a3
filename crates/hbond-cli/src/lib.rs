//! # hbond-cli: the `hbond` command's library
//!
//! What the binary adds to [`hbond_io`]: parameter sweeps run in parallel
//! ([`sweep`]) and the SVG figures of a run or a sweep ([`plot`]). Scenes,
//! output files and runs live in `hbond-io`, shared with the Python wheel,
//! which never compiles this crate.
//!
//! The figures are drawn by one chart layer ([`chart`]) from measurements
//! made by one analysis module ([`analysis`]). The reproduction of the
//! H-bond paper, its figures, statements and search, is the crate
//! `hbond-paper` (`crates/hbond-paper`, with `./scripts/paper` and
//! `./scripts/paper-search`), which uses both.

#![warn(missing_docs)]

pub mod analysis;
pub mod chart;
pub mod plot;
pub mod sweep;
