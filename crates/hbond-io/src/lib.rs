//! # hbond-io: scenes, output files and runs
//!
//! What the `hbond` command and the Python wheel share, and nothing they do
//! not:
//!
//! - [`scene`]: YAML scenes, `--set` overrides and validation into a
//!   resolved [`Scene`](scene::Scene) with every default filled in;
//! - [`schema`]: the scene schema, derived from the types (schemars), and
//!   the reference of every scene key built from it (`hbond schema`), with
//!   its default read from the code;
//! - [`rows`]: one typed row per output file ([`HistoryRow`](rows::HistoryRow),
//!   [`FailureRow`](rows::FailureRow), [`CellRow`](rows::CellRow)), with the
//!   single column list used by every writer, reader and plot;
//! - [`directions`]: `fabric.directions: auto`, the count of orientations
//!   chosen by a pilot run for a target error;
//! - [`dir`]: the rule of a run's directory (refuse another run's files
//!   unless forced), shared by `hbond run` and `Result.save`;
//! - [`output`]: the streaming CSV writers, `summary.json` and its
//!   [`Summary`](output::Summary), and reading a run's files back;
//! - [`run`]: running a scene with streaming output, progress and
//!   interruption;
//! - [`points`]: batched material points of a size the machine can hold
//!   (`hbond.MaterialPoints` and the C interface);
//! - [`probe`]: running a scene up to a stage and a step, probing the
//!   response there and writing `probe.csv` (`hbond probe`);
//! - [`sweep`]: parameter sweeps (crossed and linked values, validated up
//!   front, `sweep.csv` streamed), shared by `hbond sweep` and `hbond.sweep`;
//!   [`sweep_dir`]: the directory of a sweep, refused, replaced or resumed.

#![warn(missing_docs)]

pub mod dir;
pub mod directions;
pub mod output;
pub mod points;
pub mod probe;
pub mod rows;
pub mod run;
pub mod scene;
pub mod schema;
pub mod sweep;
pub mod sweep_dir;
