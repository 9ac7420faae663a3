//! The progress of a run or a sweep: a bar on a terminal ([`bar`], the one
//! place it is built), or a line every [`log_every`] seconds in a log
//! ([`run_line`] for a run).

use super::cost::duration;
use hbond_io::run::Progress;
use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;

/// The template of the bar of a run: steps, percent and time left.
pub const RUN_TEMPLATE: &str =
    "[{elapsed_precise}] {bar:30.cyan/blue} {percent:>3}% {pos}/{len}, {eta} left  {msg}";

/// The template of the bar of a sweep: runs done and time left.
pub const SWEEP_TEMPLATE: &str =
    "[{elapsed_precise}] {bar:30.cyan/blue} {pos}/{len} runs, {eta} left {msg}";

/// The progress bar, at `position` of `len`, drawn with `template`; none
/// when `quiet` or when standard error is not a terminal (then progress
/// goes to lines in the log).
pub fn bar(quiet: bool, len: u64, position: u64, template: &str) -> Option<ProgressBar> {
    (!quiet && std::io::stderr().is_terminal()).then(|| {
        let b = ProgressBar::new(len);
        b.set_position(position);
        b.set_style(
            ProgressStyle::with_template(template)
                .unwrap_or_else(|_| ProgressStyle::default_bar())
                .progress_chars("=> "),
        );
        b
    })
}

/// The time between two progress lines in a log [s]:
/// `HBOND_PROGRESS_SECONDS`, 5 by default.
pub fn log_every() -> f64 {
    std::env::var("HBOND_PROGRESS_SECONDS")
        .ok()
        .and_then(|v| v.parse::<f64>().ok())
        .unwrap_or(5.0)
}

/// What a run is doing, before its stage: the pilot of `directions: auto`,
/// or nothing.
fn pilot(p: &Progress<'_>) -> &'static str {
    if p.pilot {
        "pilot of directions: auto, "
    } else {
        ""
    }
}

/// The message of the bar of a run.
pub fn run_message(p: &Progress<'_>) -> String {
    format!(
        "{}{}  ε1 = {:.3} %  q = {:.1} kPa  broken = {}",
        pilot(p),
        p.stage,
        100.0 * p.record.strain[0],
        p.record.q / 1e3,
        p.failures
    )
}

/// One progress line of a run, for a log (standard error not a terminal).
pub fn run_line(p: &Progress<'_>, elapsed: f64) -> String {
    let frac = p.step as f64 / p.total_steps.max(1) as f64;
    let left = if frac > 0.0 {
        format!(", about {} left", duration(elapsed * (1.0 - frac) / frac))
    } else {
        String::new()
    };
    format!(
        "hbond: {}step {}/{} ({:.1} %), stage {}, ε1 = {:.3} %, q = {:.1} kPa, {} bonds broken, {} elapsed{left}",
        pilot(p),
        p.step,
        p.total_steps,
        100.0 * frac,
        p.stage,
        100.0 * p.record.strain[0],
        p.record.q / 1e3,
        p.failures,
        duration(elapsed)
    )
}
