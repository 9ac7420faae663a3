//! The interface called from Rust.
