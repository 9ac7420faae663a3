//! # hbond-cli: scenes, outputs and runs for the `hbond` command
//!
//! The library half of the `hbond` binary, shared with the Python wheel:
//!
//! - [`scene`]: YAML scenes, `--set` overrides and validation;
//! - [`output`]: the CSV and JSON files of a run;
//! - [`run`]: running a scene with streaming output and progress.

#![warn(missing_docs)]

pub mod output;
pub mod run;
pub mod scene;
