//! # hbond-cli: the `hbond` command's library
//!
//! What the binary adds to [`hbond_io`]: parameter sweeps run in parallel
//! ([`sweep`]) and the SVG figures of a run or a sweep ([`plot`]). Scenes,
//! output files and runs live in `hbond-io`, shared with the Python wheel,
//! which never compiles this crate.

#![warn(missing_docs)]

pub mod plot;
pub mod sweep;
