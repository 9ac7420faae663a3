//! # hbond-cli: scenes, outputs and runs for the `hbond` command
//!
//! The library half of the `hbond` binary, shared with the Python wheel:
//!
//! - [`scene`]: YAML scenes, `--set` overrides and validation;
//! - [`output`]: the CSV and JSON files of a run;
//! - [`run`]: running a scene with streaming output and progress;
//! - [`plot`]: SVG figures of a run or a sweep, read back from its files;
//! - [`sweep`]: parameter sweeps, run in parallel;
//! - [`schema`]: the reference of every scene key.

#![warn(missing_docs)]

pub mod output;
pub mod plot;
pub mod run;
pub mod scene;
pub mod schema;
pub mod sweep;
