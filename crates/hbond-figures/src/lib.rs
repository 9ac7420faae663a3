//! # hbond-figures: the figures of a run, a sweep or a probe
//!
//! The SVG figures that `hbond run --plot`, `hbond plot` and `hbond probe
//! --plot` write, and that the paper's reproduction (`crates/hbond-paper`)
//! draws too. One analysis module ([`analysis`]) measures the runs (peaks,
//! failure statistics by mode and orientation, cell histories, the loading
//! path), one chart layer ([`chart`]) draws panels with plotters, and
//! [`plot`] puts them together into the files a run directory holds. It
//! reads the output files through `hbond-io`'s row types, the ones every
//! writer uses.

#![warn(missing_docs)]

pub mod analysis;
pub mod chart;
pub mod plot;
