//! The integration tests of hbond-cli, in one test binary; every module
//! runs the real `hbond` executable:
//!
//! - [`cli`]: the commands, their files, messages and exit codes;
//! - [`auto_directions_from_flags`]: `fabric.directions: auto` from the
//!   command line;
//! - [`first_hour`]: what a new user meets first: built-in names,
//!   overwrites, the strain origin, honest summaries and figures;
//! - [`new_user_pitfalls`]: what a new user hits next: figures that agree
//!   with the history, refusals that say what to do, stress probes;
//! - [`golden`]: the outputs of the built-in scenes against the reference
//!   in `tests/golden/reference/`, to round-off;
//! - [`bad_input_exits_2`]: bad scenes and output directories refused with
//!   status 2;
//! - [`killed_run_keeps_its_rows`]: a run killed with SIGKILL leaves
//!   complete rows;
//! - [`loading_path_figures`]: the figures of cyclic runs and of probes;
//! - [`probe`]: `hbond probe` and its bad input;
//! - [`resume`]: a run killed after a checkpoint and resumed equals one never stopped;
//! - [`sweeps`]: `hbond sweep`, its grid and its table;
//! - [`sweep_resume`]: a sweep directory refused, replaced (`--force`) or
//!   resumed (`--resume`).
//!
//! [`util`] holds the [`util::Sandbox`] they run the binary in. The paper's
//! regression tests are crates/hbond-paper's (`-p hbond-paper --test paper`).

mod util;

mod auto_directions_from_flags;
mod bad_input_exits_2;
mod cli;
mod first_hour;
mod golden;
mod killed_run_keeps_its_rows;
mod loading_path_figures;
mod new_user_pitfalls;
mod probe;
mod resume;
mod sweep_resume;
mod sweeps;
