//! The tests of the C interface, one binary: the header, the C programs of
//! `tests/c/` compiled with the system C compiler against the staticlib
//! (plain and under AddressSanitizer), and the Rust-side checks.

mod util;

mod c_programs;
mod header;
mod regression;
mod rust_side;
