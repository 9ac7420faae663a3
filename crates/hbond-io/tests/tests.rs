//! The integration tests of hbond-io, in one test binary:
//!
//! - [`validation`]: every bad scene refused with its path, value and range;
//! - [`never_lost`]: the writers refuse non-finite values and never write
//!   them;
//! - [`hard_cases`]: the hard cases that read a scene or write the files;
//! - [`reliability`]: the steps whose error estimate dips are marked;
//! - [`directions_auto`]: `fabric.directions: auto`, its estimate and its
//!   bad targets;
//! - [`schema`]: the scene schema, derived from the types, is the README's
//!   reference and what the validators and the parser accept.
//!
//! [`util`] holds the temporary directory, the scene builders and the
//! invariant checker they share. The tests that run the `hbond` binary are
//! in the tests of hbond-cli.

mod util;

mod directions_auto;
mod hard_cases;
mod loading;
mod never_lost;
mod regression;
mod reliability;
mod schema;
mod validation;
