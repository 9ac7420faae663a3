//! The integration tests of hbond-core, in one test binary:
//!
//! - [`model`]: material-point tests of the event scheme, the invariants,
//!   the mirror reduction, determinism across threads and features;
//! - [`hard_cases`]: the hard cases of the model, each a named test;
//! - [`loading`]: the loading paths and their stage controls;
//! - [`proptest_paths`]: property tests on random parameters and paths;
//! - [`points`]: the batched material points of a finite-element code;
//! - [`scatter`]: strength scatter, bonded fraction, replicas and the
//!   elliptic envelope.
//!
//! [`util`] holds the scene builders and the invariant checker they share.
//! Run one module with `cargo test --release -p hbond-core --test tests
//! hard_cases`.

mod util;

mod estimate;
mod hard_cases;
mod loading;
mod model;
mod points;
mod proptest_paths;
mod scatter;
