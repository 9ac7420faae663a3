//! # hbond-capi: the C interface of hbond
//!
//! Batched H-bond material points ([`hbond_core::Points`], the MGIS
//! contract of a finite-element material) behind a stable C ABI, for codes
//! in C, C++ or Fortran. The header `include/hbond.h` is generated from this
//! file by cbindgen (a test regenerates it and fails when the checked-in
//! file differs); `docs/c-api.md` shows the element loop of an FE code
//! written against it.
//!
//! # The contract
//!
//! A handle `hbond_points *` holds `n` points that share one material,
//! fabric and numerics (the scene sections, parsed by
//! [`hbond_io::scene::sections_from_str`]), each consolidated isotropically
//! to a pressure as an `isotropic` stage of [`HBOND_CONSOLIDATION_STEPS`]
//! steps does (the Python `MaterialPoints` default). Then, per global step:
//! `hbond_points_integrate` computes the trial state `s1` of every point
//! from its committed state `s0` (eqs. (6)–(8), (41)–(42) of
//! docs/theory.md) and, when asked, the consistent tangent (eq. (58));
//! `hbond_points_update` commits it, `hbond_points_revert` discards it. A
//! point's failure (§9.1 and eq. (57) of docs/theory.md) reports the point
//! and a proposed step factor and changes nothing.
//!
//! # Safety at the boundary
//!
//! - Every function returns an `int` status ([`HBOND_OK`] or one of the
//!   `HBOND_ERR_*` codes) and writes its output through pointers; on an
//!   error, `hbond_last_error()` gives a thread-local message that names
//!   the function, the argument and the reason.
//! - Every body runs inside [`std::panic::catch_unwind`]: a Rust panic
//!   never unwinds into C; it becomes [`HBOND_ERR_PANIC`].
//! - Handles and save buffers are looked up in registries before use, so a
//!   NULL, freed or foreign pointer gives an error status instead of a
//!   dereference. Array arguments are read and written element by element
//!   (unaligned accesses are allowed); their lengths follow from the
//!   handle's `n` and cannot be checked: a C array shorter than documented
//!   is the caller's undefined behaviour, as with `memcpy`.
//! - A handle carries a lock taken with `try_lock`: two overlapping calls
//!   on one handle (a violation of the thread-safety contract) give
//!   [`HBOND_ERR_BUSY`] to the later one instead of a data race.
#![allow(non_camel_case_types)]

use hbond_core::{FailureKind, HbondError, Model, Points};
use std::cell::RefCell;
use std::collections::BTreeMap;
use std::ffi::{c_char, c_int, CStr, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::{Arc, Mutex, MutexGuard, TryLockError};

/// Success.
pub const HBOND_OK: c_int = 0;
/// A pointer argument that must not be NULL is NULL (the message names it).
pub const HBOND_ERR_NULL_POINTER: c_int = 1;
/// An argument is out of range: `n = 0`, a negative or non-finite pressure,
/// a strength factor that is not finite and positive, a non-finite strain
/// increment (cutting the step does not help), a buffer that was not
/// returned by `hbond_points_save` or was freed already, or a consolidation
/// that cannot reach the pressure.
pub const HBOND_ERR_INVALID_ARGUMENT: c_int = 2;
/// The `yaml` argument is not valid: not UTF-8, a YAML syntax error, not a
/// mapping, a key other than `material`, `fabric` and `numerics`, a wrong
/// type or a value out of range (the message names the scene key, its line
/// and column).
pub const HBOND_ERR_PARSE: c_int = 3;
/// A material point could not be integrated by its increment (too large,
/// inverting the point, or a non-finite stress): the `hbond_failure` output
/// names the point and a step factor. No committed state changed; cut the
/// step and integrate again.
pub const HBOND_ERR_POINT_FAILURE: c_int = 4;
/// The bytes given to `hbond_points_load` are not a snapshot of material
/// points: truncated, garbled, of another kind or of another format version.
pub const HBOND_ERR_CORRUPT_BUFFER: c_int = 5;
/// A Rust panic was caught at the boundary (a bug in hbond: please report
/// the message). A handle in use at the time refuses every later call with
/// this status but `hbond_points_free`.
pub const HBOND_ERR_PANIC: c_int = 6;
/// `hbond_points_update` found no trial state to commit: no successful
/// `hbond_points_integrate` since the last update, revert or
/// strength-factor change. Nothing changed.
pub const HBOND_ERR_NO_TRIAL: c_int = 7;
/// A non-NULL handle that is not live: freed already, or never returned by
/// `hbond_points_new` or `hbond_points_load`.
pub const HBOND_ERR_INVALID_HANDLE: c_int = 8;
/// Another call on the same handle is running (on another thread): a
/// violation of the thread-safety contract, detected. Nothing changed.
pub const HBOND_ERR_BUSY: c_int = 9;

/// `hbond_failure.kind`: no failure (the call succeeded).
pub const HBOND_FAILURE_NONE: c_int = 0;
/// `hbond_failure.kind`: a component of the point's increment is NaN or
/// infinite (status `HBOND_ERR_INVALID_ARGUMENT`).
pub const HBOND_FAILURE_NON_FINITE_INCREMENT: c_int = 1;
/// `hbond_failure.kind`: a component of the increment has a magnitude of
/// 0.5 or more, beyond the small-strain kinematics (docs/theory.md §9.3).
pub const HBOND_FAILURE_INCREMENT_TOO_LARGE: c_int = 2;
/// `hbond_failure.kind`: the total strain would invert the point
/// (docs/theory.md eq. (57)); the step factor brings it back inside.
pub const HBOND_FAILURE_INVERTED: c_int = 3;
/// `hbond_failure.kind`: the stress would not be finite.
pub const HBOND_FAILURE_NON_FINITE_STRESS: c_int = 4;

/// Steps of the isotropic consolidation of `hbond_points_new` (those of an
/// `isotropic` stage of the scene format, and of Python's `MaterialPoints`).
pub const HBOND_CONSOLIDATION_STEPS: usize = 100;

/// The version of this C interface: incremented when a function, a type or
/// a status changes incompatibly.
pub const HBOND_ABI_VERSION: c_int = 1;

/// `n` material points: an opaque handle from `hbond_points_new` or
/// `hbond_points_load`, released by `hbond_points_free`.
pub struct hbond_points {
    _opaque: [u8; 0],
}

/// What `hbond_points_integrate` reports about a failed point.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct hbond_failure {
    /// Index of the first point that failed (0 when none did).
    pub point: usize,
    /// The proposed factor on the step, in (0, 1), like MGIS's `rdt` (1
    /// when no point failed, and for a non-finite increment, which no cut
    /// of the step can help).
    pub step_factor: f64,
    /// Why: one of the `HBOND_FAILURE_*` codes.
    pub kind: c_int,
}

impl hbond_failure {
    const NONE: hbond_failure = hbond_failure {
        point: 0,
        step_factor: 1.0,
        kind: HBOND_FAILURE_NONE,
    };
}

/// The object behind an `hbond_points *`.
struct Handle {
    points: Mutex<Points>,
}

/// Live handles, by the address handed to C (never dereferenced by C).
static HANDLES: Mutex<BTreeMap<usize, Arc<Handle>>> = Mutex::new(BTreeMap::new());

/// Live save buffers, by the address of their first byte.
static BUFFERS: Mutex<BTreeMap<usize, Box<[u8]>>> = Mutex::new(BTreeMap::new());

/// The registries hold plain data: a poisoned lock is still consistent.
fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|e| e.into_inner())
}

thread_local! {
    static LAST_ERROR: RefCell<CString> = RefCell::new(CString::default());
}

/// The empty message, for a thread whose storage is gone.
static EMPTY: &CStr = c"";

fn set_last_error(msg: &str) {
    let c = CString::new(msg.replace('\0', "\\0")).unwrap_or_default();
    let _ = LAST_ERROR.try_with(|l| *l.borrow_mut() = c);
}

/// An error of one call: its status, the argument and the reason.
#[derive(Debug)]
struct Error {
    status: c_int,
    arg: String,
    reason: String,
}

impl Error {
    fn new(status: c_int, arg: impl Into<String>, reason: impl Into<String>) -> Error {
        Error {
            status,
            arg: arg.into(),
            reason: reason.into(),
        }
    }

    fn null(arg: &str) -> Error {
        Error::new(HBOND_ERR_NULL_POINTER, arg, "is NULL")
    }

    fn invalid(arg: impl Into<String>, reason: impl Into<String>) -> Error {
        Error::new(HBOND_ERR_INVALID_ARGUMENT, arg, reason)
    }
}

/// The text of a panic payload.
fn panic_text(payload: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "a panic without a message".into()
    }
}

/// Run the body of `func`: clear the thread's message, catch any panic,
/// and turn an error into its status and message.
fn guard(func: &str, body: impl FnOnce() -> Result<(), Error>) -> c_int {
    set_last_error("");
    match catch_unwind(AssertUnwindSafe(body)) {
        Ok(Ok(())) => HBOND_OK,
        Ok(Err(e)) => {
            set_last_error(&format!("{func}: `{}` {}", e.arg, e.reason));
            e.status
        }
        Err(payload) => {
            let text = panic_text(payload.as_ref());
            // A payload whose destructor panics must not escape either.
            let _ = catch_unwind(AssertUnwindSafe(move || drop(payload)));
            set_last_error(&format!(
                "{func}: internal error (a Rust panic, caught at the C boundary; please report it): {text}"
            ));
            HBOND_ERR_PANIC
        }
    }
}

/// [`guard`] for the tests: runs `body` as the body of a C function named
/// `func` and returns its status (a panic in `body` gives
/// [`HBOND_ERR_PANIC`]).
#[doc(hidden)]
pub fn guard_for_tests(func: &str, body: impl FnOnce()) -> c_int {
    guard(func, || {
        body();
        Ok(())
    })
}

/// The live handle `p`.
fn handle(p: *const hbond_points) -> Result<Arc<Handle>, Error> {
    if p.is_null() {
        return Err(Error::null("p"));
    }
    lock(&HANDLES).get(&(p as usize)).cloned().ok_or_else(|| {
        Error::new(
            HBOND_ERR_INVALID_HANDLE,
            "p",
            "is not a live handle: freed already, or never returned by hbond_points_new or hbond_points_load",
        )
    })
}

/// Run `f` on the points of `p`, holding the handle's lock.
fn with_points<T>(
    p: *const hbond_points,
    f: impl FnOnce(&mut Points) -> Result<T, Error>,
) -> Result<T, Error> {
    let h = handle(p)?;
    let mut g = match h.points.try_lock() {
        Ok(g) => g,
        Err(TryLockError::WouldBlock) => return Err(Error::new(
            HBOND_ERR_BUSY,
            "p",
            "is in use by another call (on another thread): calls on one handle must not overlap",
        )),
        Err(TryLockError::Poisoned(_)) => {
            return Err(Error::new(
                HBOND_ERR_PANIC,
                "p",
                "was in use when a Rust panic was caught; its state may be inconsistent: free it",
            ))
        }
    };
    f(&mut g)
}

/// Hold the lock of handle `p` while `f` runs, for the tests of
/// [`HBOND_ERR_BUSY`]; `false` when `p` is not a live handle.
#[doc(hidden)]
pub fn hold_for_tests(p: *const hbond_points, f: impl FnOnce()) -> bool {
    let Ok(h) = handle(p) else { return false };
    let _g = lock(&h.points);
    f();
    true
}

/// Register points as a new handle.
fn register(points: Points) -> *mut hbond_points {
    let h = Arc::new(Handle {
        points: Mutex::new(points),
    });
    let ptr = Arc::as_ptr(&h) as *mut hbond_points;
    lock(&HANDLES).insert(ptr as usize, h);
    ptr
}

/// Read `len` doubles from `ptr`.
///
/// # Safety
/// `ptr` is non-NULL and points to at least `len` doubles.
unsafe fn read_doubles(ptr: *const f64, len: usize) -> Vec<f64> {
    (0..len).map(|i| ptr.add(i).read_unaligned()).collect()
}

/// Write `values` to `ptr`.
///
/// # Safety
/// `ptr` is non-NULL and points to room for `values.len()` doubles.
unsafe fn write_doubles(ptr: *mut f64, values: impl IntoIterator<Item = f64>) {
    for (i, v) in values.into_iter().enumerate() {
        ptr.add(i).write_unaligned(v);
    }
}

/// `n` points of `yaml`'s sections, consolidated to `pressure`, as Python's
/// `MaterialPoints` builds them.
fn build(text: &str, n: usize, pressure: f64) -> Result<Points, Error> {
    let s = hbond_io::scene::sections_from_str(text)
        .map_err(|e| Error::new(HBOND_ERR_PARSE, "yaml", format!("is not valid: {e}")))?;
    let mut m = Model::new(s.material, s.fabric, s.numerics)
        .map_err(|e| Error::new(HBOND_ERR_PARSE, "yaml", format!("is not valid: {e}")))?;
    m.consolidate(pressure, HBOND_CONSOLIDATION_STEPS)
        .map_err(|e| {
            Error::invalid(
                "pressure",
                format!("= {pressure:e} Pa: the consolidation to it failed: {e}"),
            )
        })?;
    // Refuse, naming `n`, a count of points beyond the machine's memory
    // instead of aborting in the allocator.
    hbond_io::points::points_of_model(&m, n).map_err(|e| match e {
        HbondError::InvalidParameter { field, reason, .. } if field == "n" => {
            Error::invalid("n", format!("= {n}: {reason}"))
        }
        e => Error::invalid("yaml", e.to_string()),
    })
}

/// Create `n` material points of one material, each consolidated
/// isotropically to `pressure`.
///
/// - `yaml`: a NUL-terminated UTF-8 YAML mapping with the scene keys
///   `material`, `fabric` and `numerics`, each optional, with the defaults
///   of the scene format (`""` or `"{}"` gives the paper's calibrated
///   defaults). Errors: `HBOND_ERR_PARSE`, naming the key.
/// - `n`: the number of points, at least 1; a count whose points would
///   not fit in the machine's memory is refused (`HBOND_ERR_INVALID_ARGUMENT`,
///   with the bytes needed) rather than aborting in the allocator.
/// - `pressure`: the isotropic consolidation pressure \[Pa\], finite and
///   ≥ 0, reached in `HBOND_CONSOLIDATION_STEPS` steps as an `isotropic`
///   stage does; 0 leaves the points at zero stress and strain.
/// - `out`: receives the new handle (NULL on any error).
///
/// # Safety
/// `yaml` is NULL or a NUL-terminated string; `out` is NULL or points to
/// writable storage for one pointer.
#[no_mangle]
pub unsafe extern "C" fn hbond_points_new(
    yaml: *const c_char,
    n: usize,
    pressure: f64,
    out: *mut *mut hbond_points,
) -> c_int {
    guard("hbond_points_new", || {
        if out.is_null() {
            return Err(Error::null("out"));
        }
        out.write_unaligned(std::ptr::null_mut());
        if yaml.is_null() {
            return Err(Error::null("yaml"));
        }
        let text = CStr::from_ptr(yaml)
            .to_str()
            .map_err(|e| Error::new(HBOND_ERR_PARSE, "yaml", format!("is not UTF-8: {e}")))?;
        if n == 0 {
            return Err(Error::invalid(
                "n",
                "= 0: at least one material point is needed",
            ));
        }
        if !(pressure.is_finite() && pressure >= 0.0) {
            return Err(Error::invalid(
                "pressure",
                format!("= {pressure}: a finite consolidation pressure ≥ 0 [Pa] is needed"),
            ));
        }
        let points = build(text, n, pressure)?;
        out.write_unaligned(register(points));
        Ok(())
    })
}

/// Integrate every point from its committed state `s0` by its own strain
/// increment into the trial state `s1`.
///
/// - `de`: `n×3` doubles, point `i`'s increment `[Δε11, Δε22, Δε12]` at
///   `de[3i..3i+3]` (compression positive, `ε12` the tensor shear
///   component).
/// - `stress`: receives `n×3` doubles, the trial stresses `[σ11, σ22, σ12]`
///   \[Pa\] (written only on success; it may be the array `de`).
/// - `tangent`: NULL, or receives `n×9` doubles, the consistent tangent
///   `∂σ1/∂Δε` of each point at fixed `s0` (docs/theory.md eq. (58)),
///   row-major: `tangent[9i + 3r + c] = ∂σ_r/∂Δε_c` with rows and columns
///   in the order [11, 22, 12]. Written only on success.
/// - `failure`: NULL, or receives the failure report: on success
///   `{0, 1.0, HBOND_FAILURE_NONE}`, else the first failed point, its step
///   factor and kind.
///
/// Every call starts again from `s0`, so a Newton iteration calls it again
/// and again. Statuses: `HBOND_ERR_POINT_FAILURE` (cut the step by the
/// factor and integrate again), `HBOND_ERR_INVALID_ARGUMENT` for a
/// non-finite increment (the message names `de[k]`). On any error no
/// committed state changes and the trial is discarded.
///
/// # Safety
/// Each non-NULL array has at least the documented number of doubles;
/// `failure` is NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn hbond_points_integrate(
    p: *mut hbond_points,
    de: *const f64,
    stress: *mut f64,
    tangent: *mut f64,
    failure: *mut hbond_failure,
) -> c_int {
    guard("hbond_points_integrate", || {
        if !failure.is_null() {
            failure.write_unaligned(hbond_failure::NONE);
        }
        with_points(p, |pts| {
            if de.is_null() {
                return Err(Error::null("de"));
            }
            if stress.is_null() {
                return Err(Error::null("stress"));
            }
            let n = pts.len();
            let flat = read_doubles(de, 3 * n);
            let incs: Vec<[f64; 3]> = flat.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
            match pts.integrate(&incs, !tangent.is_null()) {
                Ok(r) => {
                    write_doubles(stress, r.stress.iter().flatten().copied());
                    if let Some(t) = r.tangent {
                        write_doubles(tangent, t.iter().flatten().flatten().copied());
                    }
                    Ok(())
                }
                Err(f) => {
                    let kind = match f.kind {
                        FailureKind::NonFiniteIncrement => HBOND_FAILURE_NON_FINITE_INCREMENT,
                        FailureKind::IncrementTooLarge => HBOND_FAILURE_INCREMENT_TOO_LARGE,
                        FailureKind::Inverted => HBOND_FAILURE_INVERTED,
                        FailureKind::NonFiniteStress => HBOND_FAILURE_NON_FINITE_STRESS,
                        // Cannot happen: there is one increment per point.
                        FailureKind::WrongLength => HBOND_FAILURE_NONE,
                        // A kind added later (the enum is non-exhaustive):
                        // its message says what it is.
                        _ => HBOND_FAILURE_NONE,
                    };
                    // A non-finite increment is the caller's error: no cut
                    // of the step makes it finite, so none is proposed.
                    let argument = f.kind == FailureKind::NonFiniteIncrement;
                    if !failure.is_null() {
                        failure.write_unaligned(hbond_failure {
                            point: f.point,
                            step_factor: if argument { 1.0 } else { f.step_factor },
                            kind,
                        });
                    }
                    if argument {
                        let k = (3 * f.point..3 * f.point + 3)
                            .find(|&k| !flat[k].is_finite())
                            .unwrap_or(3 * f.point);
                        Err(Error::invalid(
                            format!("de[{k}]"),
                            format!(
                                "= {}: the strain increment of material point {} must be finite \
                                 (an argument error: cutting the step does not help)",
                                flat[k], f.point
                            ),
                        ))
                    } else {
                        Err(Error::new(
                            HBOND_ERR_POINT_FAILURE,
                            "de",
                            format!("failed: {f}"),
                        ))
                    }
                }
            }
        })
    })
}

/// Commit the trial state of the last successful `hbond_points_integrate`
/// (`s0 ← s1`) for every point. Without such a trial (none yet, or it
/// failed, was reverted or was committed already) it changes nothing and
/// returns `HBOND_ERR_NO_TRIAL`: a step the caller believes committed was
/// not.
///
/// # Safety
/// `p` is NULL or a pointer value; it is looked up, never trusted.
#[no_mangle]
pub unsafe extern "C" fn hbond_points_update(p: *mut hbond_points) -> c_int {
    guard("hbond_points_update", || {
        with_points(p, |pts| {
            if pts.update() {
                Ok(())
            } else {
                Err(Error::new(
                    HBOND_ERR_NO_TRIAL,
                    "p",
                    "has no trial state to commit: no successful hbond_points_integrate since the last update, revert or strength-factor change",
                ))
            }
        })
    })
}

/// Discard the trial state (`s1`); the committed state is unchanged.
/// Idempotent: without a trial (a second revert, a revert after a failed
/// integration) it does nothing and returns `HBOND_OK`.
///
/// # Safety
/// `p` is NULL or a pointer value; it is looked up, never trusted.
#[no_mangle]
pub unsafe extern "C" fn hbond_points_revert(p: *mut hbond_points) -> c_int {
    guard("hbond_points_revert", || {
        with_points(p, |pts| {
            pts.revert();
            Ok(())
        })
    })
}

/// Scale the three bond strengths (`Rnc`, `Rnt`, `Rs`, docs/theory.md eq.
/// (17)) of each point by its factor, to place an imperfection: `f` holds
/// `n` doubles, each finite and positive; they replace the previous
/// factors (each starts at 1) and take effect at the next integration. The
/// trial is discarded. A refused factor changes nothing.
///
/// # Safety
/// `f` is NULL or points to at least `n` doubles.
#[no_mangle]
pub unsafe extern "C" fn hbond_points_set_strength_factors(
    p: *mut hbond_points,
    f: *const f64,
) -> c_int {
    guard("hbond_points_set_strength_factors", || {
        with_points(p, |pts| {
            if f.is_null() {
                return Err(Error::null("f"));
            }
            let v = read_doubles(f, pts.len());
            // The core names the factors `strength_factor[i]`; here they are `f[i]`.
            pts.set_strength_factors(&v).map_err(|e| match e {
                HbondError::InvalidParameter {
                    field,
                    value,
                    reason,
                } if field.root() == Some("strength_factor") => {
                    Error::invalid(field.with_root("f"), format!("= {value}: {reason}"))
                }
                other => Error::invalid("f", other.to_string()),
            })
        })
    })
}

/// The number of points of `p`, into `n`.
///
/// # Safety
/// `n` is NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn hbond_points_size(p: *const hbond_points, n: *mut usize) -> c_int {
    guard("hbond_points_size", || {
        with_points(p, |pts| {
            if n.is_null() {
                return Err(Error::null("n"));
            }
            n.write_unaligned(pts.len());
            Ok(())
        })
    })
}

/// The committed state of every point. Each output may be NULL to skip it:
/// `stress` receives `n×3` doubles `[σ11, σ22, σ12]` \[Pa\], `strain` `n×3`
/// doubles `[ε11, ε22, ε12]` (the total strain from the unloaded state,
/// consolidation included), `failure_ratio` `n` doubles, the bond failure
/// ratio of docs/theory.md eq. (43) (0 intact, 1 every bond broken).
///
/// # Safety
/// Each non-NULL array has room for the documented number of doubles.
#[no_mangle]
pub unsafe extern "C" fn hbond_points_state(
    p: *const hbond_points,
    stress: *mut f64,
    strain: *mut f64,
    failure_ratio: *mut f64,
) -> c_int {
    guard("hbond_points_state", || {
        with_points(p, |pts| {
            let n = pts.len();
            if !stress.is_null() {
                write_doubles(stress, (0..n).flat_map(|i| pts.stress(i)));
            }
            if !strain.is_null() {
                write_doubles(strain, (0..n).flat_map(|i| pts.strain(i)));
            }
            if !failure_ratio.is_null() {
                write_doubles(failure_ratio, (0..n).map(|i| pts.bond_failure_ratio(i)));
            }
            Ok(())
        })
    })
}

/// Save the committed state of every point (a pending trial is not saved)
/// into a new buffer: `*buf` receives its address and `*len` its length in
/// bytes (NULL and 0 on an error). Release it with `hbond_buffer_free`.
/// The bytes are a versioned, checksummed snapshot, the same as Rust's
/// `Points::to_bytes` and Python's `MaterialPoints.to_bytes`: they may be
/// written to a file and loaded on another machine.
///
/// # Safety
/// `buf` and `len` are NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn hbond_points_save(
    p: *const hbond_points,
    buf: *mut *mut u8,
    len: *mut usize,
) -> c_int {
    guard("hbond_points_save", || {
        if buf.is_null() {
            return Err(Error::null("buf"));
        }
        buf.write_unaligned(std::ptr::null_mut());
        if len.is_null() {
            return Err(Error::null("len"));
        }
        len.write_unaligned(0);
        let mut bytes = with_points(p, |pts| Ok(pts.to_bytes().into_boxed_slice()))?;
        let (ptr, n) = (bytes.as_mut_ptr(), bytes.len());
        lock(&BUFFERS).insert(ptr as usize, bytes);
        buf.write_unaligned(ptr);
        len.write_unaligned(n);
        Ok(())
    })
}

/// Release a buffer of `hbond_points_save`. NULL is a no-op (`HBOND_OK`),
/// as for `free`; a pointer that is not a live buffer of
/// `hbond_points_save` gives `HBOND_ERR_INVALID_ARGUMENT` and frees
/// nothing.
///
/// # Safety
/// None: the pointer is looked up, never dereferenced.
#[no_mangle]
pub unsafe extern "C" fn hbond_buffer_free(buf: *mut u8) -> c_int {
    guard("hbond_buffer_free", || {
        if buf.is_null() {
            return Ok(());
        }
        match lock(&BUFFERS).remove(&(buf as usize)) {
            Some(b) => {
                drop(b);
                Ok(())
            }
            None => Err(Error::invalid(
                "buf",
                "is not a live buffer of hbond_points_save: freed already, or never returned by it",
            )),
        }
    })
}

/// Restore points saved by `hbond_points_save` from `len` bytes at `buf`
/// into a new handle `*out` (NULL on an error). Bytes that are truncated,
/// garbled, of another kind or of another format version give
/// `HBOND_ERR_CORRUPT_BUFFER` with the reason. Continuing the restored
/// points gives the results of the points never saved, bit for bit.
///
/// # Safety
/// `buf` is NULL or points to at least `len` readable bytes; `out` is NULL
/// or writable.
#[no_mangle]
pub unsafe extern "C" fn hbond_points_load(
    buf: *const u8,
    len: usize,
    out: *mut *mut hbond_points,
) -> c_int {
    guard("hbond_points_load", || {
        if out.is_null() {
            return Err(Error::null("out"));
        }
        out.write_unaligned(std::ptr::null_mut());
        if buf.is_null() {
            return Err(Error::null("buf"));
        }
        if len > isize::MAX as usize {
            return Err(Error::invalid(
                "len",
                format!("= {len}: larger than memory"),
            ));
        }
        let bytes = std::slice::from_raw_parts(buf, len);
        let points = Points::from_bytes(bytes).map_err(|e| {
            Error::new(
                HBOND_ERR_CORRUPT_BUFFER,
                "buf",
                format!("({len} bytes) is not a snapshot of material points: {e}"),
            )
        })?;
        out.write_unaligned(register(points));
        Ok(())
    })
}

/// Release a handle. NULL is a no-op (`HBOND_OK`), as for `free`; a handle
/// freed already gives `HBOND_ERR_INVALID_HANDLE` (unless its address was
/// reused by a new handle, which it would then free).
///
/// # Safety
/// None: the pointer is looked up, never dereferenced.
#[no_mangle]
pub unsafe extern "C" fn hbond_points_free(p: *mut hbond_points) -> c_int {
    guard("hbond_points_free", || {
        if p.is_null() {
            return Ok(());
        }
        match lock(&HANDLES).remove(&(p as usize)) {
            Some(h) => {
                drop(h);
                Ok(())
            }
            None => Err(Error::new(
                HBOND_ERR_INVALID_HANDLE,
                "p",
                "is not a live handle: freed already, or never returned by hbond_points_new or hbond_points_load",
            )),
        }
    })
}

/// The version of hbond, a static NUL-terminated string such as `"0.1.0"`,
/// into `*version`.
///
/// # Safety
/// `version` is NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn hbond_version(version: *mut *const c_char) -> c_int {
    guard("hbond_version", || {
        if version.is_null() {
            return Err(Error::null("version"));
        }
        static VERSION: &str = concat!(env!("CARGO_PKG_VERSION"), "\0");
        version.write_unaligned(VERSION.as_ptr().cast());
        Ok(())
    })
}

/// The message of the last call on this thread: `""` after a success, else
/// `"function: `argument` reason"`. The string belongs to hbond and stays
/// valid until the next hbond call on this thread; copy it to keep it. This
/// function itself changes nothing and never fails.
#[no_mangle]
pub extern "C" fn hbond_last_error() -> *const c_char {
    catch_unwind(|| {
        LAST_ERROR
            .try_with(|l| l.borrow().as_ptr())
            .unwrap_or(EMPTY.as_ptr())
    })
    .unwrap_or(EMPTY.as_ptr())
}
