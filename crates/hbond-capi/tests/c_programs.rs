//! The C programs of `tests/c/`.
