//! Memory stays flat in the number of steps: what a run keeps is bounded by
//! what it writes. A counting allocator measures the peak of live heap
//! bytes of a run that writes one history row every 10⁶ steps, at 2·10⁵ and
//! at 2·10⁶ steps.
//!
//! A binary of its own: the counting allocator is global.

use hbond_io::run::{run_scene, RunOptions};
use hbond_io::scene;
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

struct Counting;

static LIVE: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let p = unsafe { System.alloc(layout) };
        if !p.is_null() {
            let live = LIVE.fetch_add(layout.size(), Ordering::Relaxed) + layout.size();
            PEAK.fetch_max(live, Ordering::Relaxed);
        }
        p
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) };
        LIVE.fetch_sub(layout.size(), Ordering::Relaxed);
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

/// The tests of this binary measure one global count: they run one at a
/// time.
static SERIAL: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn serial() -> std::sync::MutexGuard<'static, ()> {
    SERIAL.lock().unwrap_or_else(|e| e.into_inner())
}

/// The peak live heap, above what was live before, of a run of `steps`
/// strain-controlled steps written every 10⁶ steps, as the CLI runs it.
fn peak_of_run(steps: usize) -> usize {
    let dir = tempfile::tempdir().unwrap();
    let text = format!(
        "name: memory\n\
         fabric: {{directions: 4}}\n\
         numerics: {{threads: 1}}\n\
         output: {{every: 1000000}}\n\
         stages:\n  - {{type: general, steps: {steps}, e11: {{strain: 0.001}}, e22: {{strain: 0.0005}}}}\n"
    );
    let sc = scene::from_str(&text).unwrap();
    let base = LIVE.load(Ordering::Relaxed);
    PEAK.store(base, Ordering::Relaxed);
    let result = run_scene(
        &sc,
        RunOptions {
            dir: Some(dir.path().to_path_buf()),
            ..RunOptions::default()
        },
    )
    .unwrap();
    assert_eq!(result.summary.steps, steps);
    PEAK.load(Ordering::Relaxed) - base
}

#[test]
fn memory_is_flat_in_the_number_of_steps() {
    let _one_at_a_time = serial();
    let short = peak_of_run(200_000);
    let long = peak_of_run(2_000_000);
    assert!(
        (long as f64) <= 1.1 * short as f64,
        "peak heap {long} bytes at 2e6 steps against {short} at 2e5: it grows with the steps"
    );
}

/// The live heap bytes of `n` points of `directions` orientations, built
/// as `hbond.MaterialPoints` and the C interface build them.
fn bytes_of_points(directions: usize, n: usize) -> (usize, usize) {
    let s = scene::sections_from_str(&format!(
        "fabric: {{directions: {directions}}}\nnumerics: {{threads: 1}}\n"
    ))
    .unwrap();
    let m = hbond_core::Model::new(s.material, s.fabric, s.numerics).unwrap();
    let base = LIVE.load(Ordering::Relaxed);
    let p = hbond_io::points::points_of_model(&m, n).unwrap();
    let live = LIVE.load(Ordering::Relaxed) - base;
    let cells = p.cells_per_point();
    drop(p);
    (live, cells)
}

/// Issue 26, item 8: the estimate behind the refusal of too many points
/// covers what the points take, and is not far above it (within 2×), so
/// that a request the machine can hold is not refused.
#[test]
fn the_estimate_of_points_memory_covers_the_points() {
    let _one_at_a_time = serial();
    for directions in [4, 30, 360] {
        let n = 2000;
        let (live, cells) = bytes_of_points(directions, n);
        let estimate = hbond_io::points::points_bytes(n, cells).unwrap();
        assert!(
            estimate >= live && estimate <= 2 * live,
            "{directions} directions ({cells} cells): {n} points take {live} bytes, estimated {estimate}"
        );
    }
}
