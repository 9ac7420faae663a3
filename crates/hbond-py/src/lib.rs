//! Placeholder for the Python bindings.
