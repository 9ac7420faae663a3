//! The cost of a run before it starts: its wall time and output size
//! ([`run_cost`]), how a scene's cost is made up ([`cost_detail`]), and the
//! refusal of a run or sweep over [`OUTPUT_LIMIT`] without `--yes`
//! ([`refuse_large`]).

use super::Fail;
use hbond_io::scene::Scene;

/// The estimated output above which `hbond run` and `hbond sweep` refuse
/// to start without `--yes` \[bytes\]. A long run under it only says so.
pub const OUTPUT_LIMIT: f64 = 1e9;

/// Refuse a run or sweep (`what`) estimated to write more than
/// [`OUTPUT_LIMIT`] unless `yes`: the message gives the estimate, the
/// limit and the ways on (`--set output.every=N` with the `N` that brings
/// it under the limit, fewer steps or tracked orientations, `--yes`).
pub fn refuse_large(
    what: &str,
    (time, bytes): (f64, f64),
    every: usize,
    detail: &str,
    yes: bool,
) -> Result<(), Fail> {
    if yes || bytes <= OUTPUT_LIMIT {
        return Ok(());
    }
    let n = (every as f64 * bytes / OUTPUT_LIMIT).ceil() as u64;
    Err(Fail::new(format!(
        "{what} would write about {} of output ({detail}; about {} of computing), over the limit \
         of {} for a start without --yes. Write fewer history rows (--set output.every={n}: a row \
         every {n} steps), run fewer steps, or track fewer orientations \
         (output.track_orientations_deg: each adds a cells.csv row to every history row); \
         or give --yes to run it as it is",
        size(bytes),
        duration(time),
        size(OUTPUT_LIMIT),
    )))
}

/// How a scene's cost is made up: its steps, directions, row period
/// and tracked orientations.
pub fn cost_detail(scene: &Scene) -> String {
    let steps: usize = scene.stages.iter().map(|s| s.steps()).sum();
    let every = match scene.output.every {
        1 => "every step".to_string(),
        n => format!("every {n} steps"),
    };
    let tracked = match scene.output.track_orientations_deg.len() {
        0 => String::new(),
        1 => ", 1 tracked orientation".to_string(),
        n => format!(", {n} tracked orientations"),
    };
    format!(
        "{steps} steps at {} directions, a history row {every}{tracked}",
        scene.fabric.directions
    )
}

/// The estimated cost of a run: wall time \[s\] and output size \[bytes\].
pub fn run_cost(scene: &Scene) -> (f64, f64) {
    // Measured on the default scene: about 75 ns per cell update on one
    // core, about 3 evaluations per stress-controlled step; a history row
    // is about 330 bytes, a cell row about 250.
    let cells = scene.fabric.directions as f64;
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get()) as f64;
    let steps: f64 = scene.stages.iter().map(|s| s.steps() as f64).sum();
    let time = steps * cells * 3.0 * 75e-9 / threads.clamp(1.0, 2.0);
    let rows = steps / scene.output.every as f64;
    let bytes = rows * (330.0 + 250.0 * scene.output.track_orientations_deg.len() as f64);
    (time, bytes)
}

/// `1.2 h`, `14 min`, `35 s`.
pub fn duration(s: f64) -> String {
    if s >= 5400.0 {
        format!("{:.1} h", s / 3600.0)
    } else if s >= 90.0 {
        format!("{:.0} min", s / 60.0)
    } else {
        format!("{s:.0} s")
    }
}

/// `3.1 GB`, `120 MB`.
pub fn size(b: f64) -> String {
    if b >= 1e9 {
        format!("{:.1} GB", b / 1e9)
    } else {
        format!("{:.0} MB", b / 1e6)
    }
}
