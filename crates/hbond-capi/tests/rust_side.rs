//! The interface called from Rust, for what a C program cannot provoke: a
//! panic inside a call, an overlap of two calls on one handle, and handles
//! used on several threads at once.

use hbond_capi::*;
use std::ffi::{c_char, CStr};
use std::ptr;

const YAML: &CStr = c"fabric: {directions: 30}\nnumerics: {threads: 1}\n";

fn last_error() -> String {
    // SAFETY: hbond_last_error returns a valid NUL-terminated string.
    unsafe { CStr::from_ptr(hbond_last_error()) }
        .to_string_lossy()
        .into_owned()
}

fn new_points(n: usize) -> *mut hbond_points {
    let mut p = ptr::null_mut();
    // SAFETY: valid string and output pointer.
    let s = unsafe { hbond_points_new(YAML.as_ptr(), n, 1e5, &mut p) };
    assert_eq!(s, HBOND_OK, "{}", last_error());
    p
}

/// Run `steps` strain steps on `p`; the committed stresses after each.
fn drive(p: *mut hbond_points, n: usize, steps: usize) -> Vec<f64> {
    let mut out = Vec::new();
    let mut stress = vec![0.0; 3 * n];
    for k in 0..steps {
        let de: Vec<f64> = (0..n)
            .flat_map(|i| {
                [
                    2e-4,
                    -(i as f64 + 1.0) * 3e-5,
                    if k % 2 == 0 { 1e-5 } else { 0.0 },
                ]
            })
            .collect();
        // SAFETY: arrays of n×3 doubles; no tangent, no failure report.
        let s = unsafe {
            hbond_points_integrate(
                p,
                de.as_ptr(),
                stress.as_mut_ptr(),
                ptr::null_mut(),
                ptr::null_mut(),
            )
        };
        assert_eq!(s, HBOND_OK, "{}", last_error());
        // SAFETY: a live handle.
        assert_eq!(unsafe { hbond_points_update(p) }, HBOND_OK);
        out.extend_from_slice(&stress);
    }
    out
}

/// A panic inside a call becomes `HBOND_ERR_PANIC` with its message; it
/// never unwinds into the caller.
#[test]
fn a_panic_becomes_a_status() {
    let s = guard_for_tests("hbond_points_integrate", || panic!("an index out of range"));
    assert_eq!(s, HBOND_ERR_PANIC);
    let msg = last_error();
    assert!(
        msg.starts_with("hbond_points_integrate: internal error"),
        "{msg}"
    );
    assert!(msg.contains("an index out of range"), "{msg}");
    // A formatted (String) payload too.
    let s = guard_for_tests("hbond_points_update", || panic!("step {}", 7));
    assert_eq!(s, HBOND_ERR_PANIC);
    assert!(last_error().contains("step 7"));
    // The next successful call clears the message.
    let mut v: *const c_char = ptr::null();
    // SAFETY: a valid output pointer.
    assert_eq!(unsafe { hbond_version(&mut v) }, HBOND_OK);
    assert_eq!(last_error(), "");
    // SAFETY: hbond_version gives a static NUL-terminated string.
    let version = unsafe { CStr::from_ptr(v) }.to_str().unwrap();
    assert_eq!(version, env!("CARGO_PKG_VERSION"));
}

/// A handle in use when a panic was caught refuses every later call with
/// `HBOND_ERR_PANIC`, and can still be freed.
#[test]
fn a_handle_poisoned_by_a_panic_refuses_calls() {
    let p = new_points(2);
    let r = std::panic::catch_unwind(|| hold_for_tests(p, || panic!("inside a call")));
    assert!(r.is_err());
    let mut n = 0usize;
    // SAFETY: a live handle and a valid output pointer.
    assert_eq!(unsafe { hbond_points_size(p, &mut n) }, HBOND_ERR_PANIC);
    assert!(last_error().contains("hbond_points_size: `p` was in use when a Rust panic was caught"));
    // SAFETY: a live handle.
    assert_eq!(unsafe { hbond_points_free(p) }, HBOND_OK);
}

/// Two overlapping calls on one handle: the later one returns
/// `HBOND_ERR_BUSY`, changes nothing, and the handle works afterwards.
#[test]
fn overlapping_calls_on_one_handle_are_refused() {
    let p = new_points(2);
    let addr = p as usize;
    let held = hold_for_tests(p, || {
        let (status, msg) = std::thread::spawn(move || {
            let de = [1e-4, 0.0, 0.0, 1e-4, 0.0, 0.0];
            let mut stress = [0.0; 6];
            // SAFETY: arrays of n×3 doubles.
            let s = unsafe {
                hbond_points_integrate(
                    addr as *mut hbond_points,
                    de.as_ptr(),
                    stress.as_mut_ptr(),
                    ptr::null_mut(),
                    ptr::null_mut(),
                )
            };
            (s, last_error())
        })
        .join()
        .unwrap();
        assert_eq!(status, HBOND_ERR_BUSY);
        assert!(
            msg.contains("hbond_points_integrate: `p` is in use by another call"),
            "{msg}"
        );
    });
    assert!(held);
    // SAFETY: a live handle; nothing was integrated, so there is no trial.
    assert_eq!(unsafe { hbond_points_update(p) }, HBOND_ERR_NO_TRIAL);
    assert_eq!(drive(p, 2, 3).len(), 18);
    // SAFETY: a live handle.
    assert_eq!(unsafe { hbond_points_free(p) }, HBOND_OK);
}

/// Handles on different threads at once give the results of one thread
/// alone, bit for bit, and each thread has its own message.
#[test]
fn handles_on_threads_run_concurrently() {
    let n = 3;
    let alone = {
        let p = new_points(n);
        let r = drive(p, n, 40);
        // SAFETY: a live handle.
        unsafe { hbond_points_free(p) };
        r
    };
    let threads: Vec<_> = (0..4)
        .map(|t| {
            std::thread::spawn(move || {
                let p = new_points(n);
                let r = drive(p, n, 40);
                if t % 2 == 0 {
                    // SAFETY: a live handle; NULL is refused.
                    assert_eq!(
                        unsafe { hbond_points_size(p, ptr::null_mut()) },
                        HBOND_ERR_NULL_POINTER
                    );
                }
                let msg = last_error();
                // SAFETY: a live handle.
                unsafe { hbond_points_free(p) };
                (t, r, msg)
            })
        })
        .collect();
    for h in threads {
        let (t, r, msg) = h.join().unwrap();
        assert_eq!(r, alone, "thread {t}");
        if t % 2 == 0 {
            assert!(msg.contains("hbond_points_size: `n` is NULL"), "{msg}");
        } else {
            assert_eq!(msg, "", "thread {t}: another thread's message");
        }
    }
}

/// A saved buffer loads into points that go on exactly as the original.
#[test]
fn save_and_load_continue_bit_for_bit() {
    let n = 2;
    let p = new_points(n);
    drive(p, n, 10);
    let (mut buf, mut len) = (ptr::null_mut(), 0usize);
    let mut q = ptr::null_mut();
    // SAFETY: valid output pointers; the buffer is read within its length.
    unsafe {
        assert_eq!(hbond_points_save(p, &mut buf, &mut len), HBOND_OK);
        assert_eq!(hbond_points_load(buf, len, &mut q), HBOND_OK);
        assert_eq!(hbond_buffer_free(buf), HBOND_OK);
    }
    assert_eq!(drive(p, n, 10), drive(q, n, 10));
    // SAFETY: live handles.
    unsafe {
        assert_eq!(hbond_points_free(p), HBOND_OK);
        assert_eq!(hbond_points_free(q), HBOND_OK);
    }
}

/// A refused strength factor is an argument error naming it as the C
/// caller wrote it, `f[i]` (the core's `strength_factor[i]`), with its
/// value and the reason; the factors before it are not applied.
#[test]
fn a_refused_strength_factor_is_named_by_its_index_in_f() {
    let p = new_points(3);
    for (bad, i) in [(-1.0, 2), (f64::NAN, 0), (0.0, 1)] {
        let mut f = [1.0, 1.0, 1.0];
        f[i] = bad;
        // SAFETY: a live handle and n doubles.
        let s = unsafe { hbond_points_set_strength_factors(p, f.as_ptr()) };
        let msg = last_error();
        assert_eq!(s, HBOND_ERR_INVALID_ARGUMENT, "{msg}");
        assert!(
            msg.starts_with(&format!(
                "hbond_points_set_strength_factors: `f[{i}]` = {bad}: must be finite and positive"
            )),
            "{msg}"
        );
        assert!(!msg.contains("`strength_factor"), "{msg}");
    }
    // SAFETY: a live handle.
    assert_eq!(unsafe { hbond_points_free(p) }, HBOND_OK);
}
