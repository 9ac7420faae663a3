//! The integration tests of hbond-cli, in one test binary; every module
//! runs the real `hbond` executable:
//!
//! - [`cli`]: the commands, their files, messages and exit codes;
//! - [`directions_auto`]: `fabric.directions: auto` from the command line;
//! - [`first_hour`]: what a new user meets first: built-in names,
//!   overwrites, the strain origin, honest summaries and figures;
//! - [`golden`]: the outputs of the built-in scenes against the reference
//!   in `tests/golden/reference/`, to round-off;
//! - [`validation`]: bad scenes and output directories refused with
//!   status 2;
//! - [`never_lost`]: a run killed with SIGKILL leaves complete rows;
//! - [`resume`]: a run killed after a checkpoint and resumed equals one never stopped;
//! - [`sweep_resume`]: a sweep directory refused, replaced (`--force`) or
//!   resumed (`--resume`).
//!
//! [`util`] holds the [`util::Sandbox`] they run the binary in. The paper's
//! regression tests are crates/hbond-paper's (`-p hbond-paper --test paper`).

mod util;

mod cli;
mod directions_auto;
mod first_hour;
mod golden;
mod issue26;
mod loading;
mod never_lost;
mod probe;
mod resume;
mod sweep_resume;
mod sweeps;
mod validation;
