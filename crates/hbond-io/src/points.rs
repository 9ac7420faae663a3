//! Batched material points of a size the machine can hold, shared by
//! Python's `hbond.MaterialPoints` and the C interface.
//!
//! [`Points::from_model`] allocates every point's cells at once; a request
//! beyond the memory of the machine would abort the process ("memory
//! allocation of … bytes failed"), an interpreter or a finite-element code
//! with it. [`points_of_model`] first estimates the bytes the points need,
//! `n × (`[`POINT_BYTES`]` + 2 × cells × `[`CELL_BYTES`]`)` (a committed and a
//! trial state per point), and refuses, naming `n`, a request over the
//! machine's physical memory or one that the allocator cannot reserve.

use hbond_core::{HbondError, Model, Points};

/// The bytes of one point besides its cells (its record, the headers of its
/// two cell arrays, its contact law and its output slots), rounded up.
pub const POINT_BYTES: usize = 1536;

/// The bytes of one cell of one state (its fields, structure of arrays),
/// rounded up.
pub const CELL_BYTES: usize = 112;

/// The estimated bytes of `n` points of `cells` cells each, or `None` when
/// the product overflows.
pub fn points_bytes(n: usize, cells: usize) -> Option<usize> {
    cells
        .checked_mul(2 * CELL_BYTES)?
        .checked_add(POINT_BYTES)?
        .checked_mul(n)
}

/// The machine's physical memory in bytes, when it is known (Linux:
/// `MemTotal` of `/proc/meminfo`).
pub fn physical_memory() -> Option<usize> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemTotal:"))?;
    let kb: usize = line
        .trim_start_matches("MemTotal:")
        .trim()
        .trim_end_matches("kB")
        .trim()
        .parse()
        .ok()?;
    kb.checked_mul(1024)
}

/// A size in bytes for a message: `1.2 TB`, `15.6 GB`, `3.4 MB`.
fn human(bytes: f64) -> String {
    let units = ["bytes", "kB", "MB", "GB", "TB", "PB", "EB"];
    let mut v = bytes;
    let mut u = 0;
    while v >= 1000.0 && u + 1 < units.len() {
        v /= 1000.0;
        u += 1;
    }
    if u == 0 {
        format!("{v:.0} {}", units[u])
    } else {
        format!("{v:.1} {}", units[u])
    }
}

/// Check that `n` points of `cells` cells fit in `limit` bytes (the
/// physical memory, when known) and that the allocator can reserve them;
/// the error names `n`, its value and the bytes needed.
pub fn check_size(n: usize, cells: usize, limit: Option<usize>) -> Result<(), HbondError> {
    let refuse = |reason: String| Err(HbondError::invalid("n", n, reason));
    let Some(need) = points_bytes(n, cells).filter(|&b| b <= isize::MAX as usize) else {
        return refuse(format!(
            "{n} material points of {cells} cells each: too many points to address"
        ));
    };
    if let Some(limit) = limit.filter(|&l| need > l) {
        return refuse(format!(
            "{n} material points of {cells} cells each need about {}, more than this \
             machine's {} of memory; use fewer points or fewer directions",
            human(need as f64),
            human(limit as f64)
        ));
    }
    // A reservation of the whole (given back at once) fails where the
    // allocator could not give it; address space is reserved, no memory
    // touched.
    if Vec::<u8>::new().try_reserve_exact(need).is_err() {
        return refuse(format!(
            "{n} material points of {cells} cells each need about {}, which cannot be \
             allocated; use fewer points or fewer directions",
            human(need as f64)
        ));
    }
    Ok(())
}

/// `n` copies of the committed state of `model` ([`Points::from_model`]),
/// refused with an error naming `n` when they would not fit in memory
/// ([`check_size`] against [`physical_memory`]).
pub fn points_of_model(model: &Model, n: usize) -> Result<Points, HbondError> {
    let cells = Points::from_model(model, 0)?.cells_per_point();
    check_size(n, cells, physical_memory())?;
    Points::from_model(model, n)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_read_as_units() {
        assert_eq!(human(512.0), "512 bytes");
        assert_eq!(human(1.536e12), "1.5 TB");
        assert_eq!(points_bytes(usize::MAX, 4), None);
    }
}
