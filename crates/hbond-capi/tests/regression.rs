//! Regression tests of what a new user of the C interface meets first: an
//! increment that is not finite, too many points, one stiffness given.

use hbond_capi::*;
use std::ffi::{CStr, CString};
use std::ptr;

fn last_error() -> String {
    // SAFETY: hbond_last_error returns a valid NUL-terminated string.
    unsafe { CStr::from_ptr(hbond_last_error()) }
        .to_string_lossy()
        .into_owned()
}

/// `hbond_points_new(yaml, n, pressure)`: the status and the handle.
fn new_points(yaml: &str, n: usize, pressure: f64) -> (i32, *mut hbond_points) {
    let yaml = CString::new(yaml).unwrap();
    let mut p = ptr::null_mut();
    // SAFETY: a valid string and output pointer.
    let s = unsafe { hbond_points_new(yaml.as_ptr(), n, pressure, &mut p) };
    (s, p)
}

fn free(p: *mut hbond_points) {
    // SAFETY: a live handle.
    assert_eq!(unsafe { hbond_points_free(p) }, HBOND_OK);
}

/// Item 9: a NaN or infinite increment is an argument error. Its message
/// proposes no step factor and the failure report proposes no cut (1), so
/// that the documented step-cutting loop cannot spin on it.
#[test]
fn a_non_finite_increment_proposes_no_step_factor() {
    let (s, p) = new_points("fabric: {directions: 30}\nnumerics: {threads: 1}\n", 2, 1e5);
    assert_eq!(s, HBOND_OK, "{}", last_error());
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let de = [1e-4, -2e-5, 0.0, 1e-4, bad, 0.0];
        let mut stress = [0.0; 6];
        let mut f = hbond_failure {
            point: 99,
            step_factor: 0.0,
            kind: -1,
        };
        // SAFETY: arrays of n×3 doubles, a writable failure report.
        let s = unsafe {
            hbond_points_integrate(p, de.as_ptr(), stress.as_mut_ptr(), ptr::null_mut(), &mut f)
        };
        let msg = last_error();
        assert_eq!(s, HBOND_ERR_INVALID_ARGUMENT, "{msg}");
        assert!(msg.contains(&format!("`de[4]` = {bad}")), "{msg}");
        assert!(msg.contains("must be finite"), "{msg}");
        assert!(!msg.contains("step factor"), "{msg}");
        assert_eq!(f.point, 1);
        assert_eq!(f.kind, HBOND_FAILURE_NON_FINITE_INCREMENT);
        assert_eq!(f.step_factor, 1.0, "no cut proposed");
    }
    free(p);
}

/// Item 8: a count of points beyond the machine's memory is refused with
/// `HBOND_ERR_INVALID_ARGUMENT` naming `n` and the bytes needed, instead of
/// aborting the process in the allocator.
#[test]
fn too_many_points_is_an_error_not_an_abort() {
    for n in [1_000_000_000, usize::MAX / 2] {
        let (s, p) = new_points("fabric: {directions: 4}\n", n, 0.0);
        let msg = last_error();
        assert_eq!(s, HBOND_ERR_INVALID_ARGUMENT, "{msg}");
        assert!(p.is_null());
        assert!(
            msg.starts_with(&format!("hbond_points_new: `n` = {n}: ")),
            "{msg}"
        );
        assert!(
            msg.contains("memory")
                || msg.contains("cannot be allocated")
                || msg.contains("address"),
            "{msg}"
        );
    }
    // A count that fits is still accepted.
    let (s, p) = new_points("fabric: {directions: 4}\n", 1000, 0.0);
    assert_eq!(s, HBOND_OK, "{}", last_error());
    free(p);
}

/// Item 5: the YAML of `hbond_points_new` takes the default of a key left
/// out at any level, one of two stiffnesses included.
#[test]
fn one_stiffness_given_keeps_the_other_default() {
    for yaml in [
        "material: {particle_stiffness: {normal: 3.0e8}}\nfabric: {directions: 4}\n",
        "material: {bond: {stiffness: {tangential: 1.0e8}}}\nfabric: {directions: 4}\n",
    ] {
        let (s, p) = new_points(yaml, 1, 1e5);
        assert_eq!(s, HBOND_OK, "{yaml}: {}", last_error());
        free(p);
    }
}
