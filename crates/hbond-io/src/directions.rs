//! `fabric.directions: auto`: the number of orientations chosen for a
//! target error (docs/theory.md §11.1, eq. (64a)).
//!
//! A pilot run of the scene at [`PILOT_DIRECTIONS`] gives its own estimate
//! of its direction error, `e = max q_error / max|q|` (eqs. (63b), (64)).
//! The error falls as `1/N` (as `1/√N` when the bonds are drawn, a sampling
//! error), so the count that brings it under the target `τ`, with the
//! safety factor [`MARGIN`], is
//!
//! ```text
//! N = N_p (MARGIN · e / τ)^r,   r = 1, or 2 with drawn bonds,
//! ```
//!
//! rounded up to a multiple of [`MULTIPLE`]: the pilot's own count when
//! that meets the target (the estimate is not extrapolated below the count
//! it was measured at), and never above the largest fabric the core
//! accepts. [`resolve`] runs
//! the pilot and returns the scene at that count with its
//! [`DirectionsChoice`]; [`crate::run::run_scene`] calls it, so the CLI, the
//! Python wheel and the sweeps all choose alike; when the count chosen is
//! the pilot's own and the pilot ran the whole scene, the pilot is the run
//! and is not run again. The mirror reduction and
//! `fabric.cells_per_direction` apply to the pilot and to the run as to any
//! count.

use crate::output::{RunResult, RunStatus};
use crate::run::{run_scene, Progress, RunError, RunFailure, RunOptions};
use crate::scene::Scene;
use serde::{Deserialize, Serialize};
use std::sync::atomic::AtomicBool;
use std::sync::Arc;
use std::time::Instant;

/// The count of the pilot run: the smallest count at which the estimate was
/// validated (docs/accuracy.md), even, so that the halves and the mirror
/// reduction pair every orientation with one of its own parity.
pub const PILOT_DIRECTIONS: usize = 90;

/// The target `fabric.error` when left out: 1 % of the peak `|q|`.
pub const DEFAULT_ERROR: f64 = 0.01;

/// The safety factor on the pilot's estimate. On the paper's seven scenes
/// the largest true error of a run, against a run at four times its count,
/// was up to 2.4 times its largest estimate (docs/theory.md §11.1); with 3
/// the chosen count met a target of 1 % on four of the seven (1.12–1.62 %
/// on the other three) and on the four validation scenes.
pub const MARGIN: f64 = 3.0;

/// The chosen count is a multiple of this: even, so that the interleaved
/// halves of eq. (62) have equal sizes and the mirror partner `N − i` of
/// an orientation has its parity, and each half is even too.
pub const MULTIPLE: usize = 4;

/// The largest count a fabric may have with `k` cells per orientation:
/// the limits of `Fabric::validate` (4,194,304 orientations, 16,777,216
/// cells), as a multiple of [`MULTIPLE`].
pub fn max_directions(cells_per_direction: usize) -> usize {
    let n = (1usize << 22).min((1usize << 24) / cells_per_direction.max(1));
    n / MULTIPLE * MULTIPLE
}

/// How `auto` chose the count of a run: `summary.json`'s
/// `directions_choice`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DirectionsChoice {
    /// The count chosen, the run's `fabric.directions`.
    pub directions: usize,
    /// The target `fabric.error`, relative to the peak `|q|`.
    pub target: f64,
    /// The pilot's count.
    pub pilot_directions: usize,
    /// The pilot's estimate, relative to its peak `|q|` (to its peak `|p|`
    /// when `q` stays negligible, `relative_to` = `peak_p`).
    pub pilot_estimate: f64,
    /// `peak_q`, or `peak_p` when the pilot's `q` stays negligible.
    pub relative_to: String,
    /// The exponent `r` of eq. (64a): 1 (an error as `1/N`), or 2 for
    /// drawn bonds (a sampling error, as `1/√N`).
    pub rate_exponent: u32,
    /// The safety factor, [`MARGIN`].
    pub margin: f64,
    /// The count eq. (64a) gives before rounding and bounds.
    pub from_rule: f64,
    /// The rule asked for more than the largest fabric the core accepts:
    /// the count is that largest one.
    pub capped: bool,
    /// How the pilot ended (a failed pilot gives its estimate up to where
    /// it stopped).
    pub pilot_status: RunStatus,
    /// The pilot's wall time \[s\].
    pub pilot_wall_time_s: f64,
    /// The run's own estimate at the chosen count, relative as
    /// `pilot_estimate` (filled when the run ends).
    #[serde(default)]
    pub run_estimate: Option<f64>,
    /// The count `auto` would choose with the run itself as its pilot,
    /// when the run's estimate ended above the target.
    #[serde(default)]
    pub suggested_directions: Option<usize>,
    /// Why: the sentence of the summary line.
    pub reason: String,
}

/// Eq. (64a): the count for the target `target`, from a pilot at
/// `pilot_n` whose estimate is `estimate` (relative), with `exponent` 1 or
/// 2; `k` cells per orientation bound the count. Returns the count, the
/// rule's value before rounding, and whether it was capped.
pub fn rule(
    pilot_n: usize,
    estimate: f64,
    target: f64,
    exponent: u32,
    k: usize,
) -> (usize, f64, bool) {
    let raw = pilot_n as f64 * (MARGIN * estimate.max(0.0) / target).powi(exponent as i32);
    let max = max_directions(k);
    if raw >= max as f64 {
        return (max, raw, true);
    }
    if raw <= pilot_n as f64 {
        return (pilot_n, raw, false);
    }
    let n = (raw.ceil() as usize).div_ceil(MULTIPLE) * MULTIPLE;
    (n.min(max), raw, false)
}

/// The relative estimate of a run: over the peak `|q|`, or over the peak
/// `|p|` when `q` stays negligible; and which.
fn relative(de: &crate::output::DirectionError) -> (f64, &'static str) {
    if de.q_negligible {
        (de.relative_to_peak_p, "peak_p")
    } else {
        (de.relative_to_peak_q, "peak_q")
    }
}

impl DirectionsChoice {
    /// Record the run's own estimate at the chosen count, and the count to
    /// use when it ended above the target.
    pub fn finish(&mut self, de: &crate::output::DirectionError, cells_per_direction: usize) {
        let (e, _) = relative(de);
        self.run_estimate = Some(e);
        self.suggested_directions = (e > self.target).then(|| {
            rule(
                self.directions,
                e,
                self.target,
                self.rate_exponent,
                cells_per_direction,
            )
            .0
        });
    }

    /// The warning of a run whose own estimate ended above the target,
    /// naming the count to use; `None` when the target is met.
    pub fn warning(&self) -> Option<String> {
        let (e, n) = (self.run_estimate?, self.suggested_directions?);
        let of = if self.relative_to == "peak_p" {
            "peak |p|"
        } else {
            "peak q"
        };
        Some(format!(
            "`directions: auto` chose {} directions, but the run's own estimate of its \
             direction error is {:.2} % of {of}, above the target {} %: use about {n} \
             directions (--set fabric.directions={n}){}",
            self.directions,
            100.0 * e,
            100.0 * self.target,
            if self.capped {
                ", though that is above the largest fabric the core accepts"
            } else {
                ""
            }
        ))
    }
}

/// The scene to run: `scene` itself for a count; for `directions: auto`,
/// the scene at the count chosen by a pilot run (eq. (64a)), with the
/// choice. The pilot writes nothing, keeps no rows, and stops with
/// `interrupt`; `progress` sees its steps with [`Progress::pilot`] set.
/// A pilot that fails gives its estimate up to where it stopped; an
/// interrupted one is an error.
pub fn resolve(
    scene: &Scene,
    interrupt: Option<Arc<AtomicBool>>,
    progress: Option<&mut dyn FnMut(&Progress<'_>)>,
) -> Result<(Scene, Option<DirectionsChoice>), RunError> {
    resolve_with(scene, interrupt, progress, false).map(|r| (r.scene, r.choice))
}

/// What [`resolve_reusing`] gives: the scene to run and how its count was
/// chosen, or the run itself when the pilot was it.
pub(crate) struct Resolved {
    /// The scene at the count chosen.
    pub scene: Scene,
    /// How `auto` chose it (`None` for a count).
    pub choice: Option<DirectionsChoice>,
    /// The pilot's result, with its rows, when the count chosen is the
    /// pilot's and the pilot ran the whole scene: the run at that count, bit
    /// for bit, so that it is not run a second time. Its summary has no
    /// `directions_choice` yet.
    pub pilot: Option<RunResult>,
}

/// [`resolve`] for [`run_scene`]: the pilot keeps its rows and tracks the
/// scene's orientations, so that when the count chosen is the pilot's and
/// the pilot completed, the pilot is the run ([`Resolved::pilot`]).
pub(crate) fn resolve_reusing(
    scene: &Scene,
    interrupt: Option<Arc<AtomicBool>>,
    progress: Option<&mut dyn FnMut(&Progress<'_>)>,
) -> Result<Resolved, RunError> {
    resolve_with(scene, interrupt, progress, true)
}

fn resolve_with(
    scene: &Scene,
    interrupt: Option<Arc<AtomicBool>>,
    progress: Option<&mut dyn FnMut(&Progress<'_>)>,
    reuse: bool,
) -> Result<Resolved, RunError> {
    let Some(auto) = scene.directions_auto else {
        return Ok(Resolved {
            scene: scene.clone(),
            choice: None,
            pilot: None,
        });
    };
    let target = auto.target();
    let mut pilot = scene.clone();
    pilot.directions_auto = None;
    pilot.fabric.directions = PILOT_DIRECTIONS;
    if !reuse {
        pilot.output.track_orientations_deg.clear();
    }
    let mut forward = progress.map(|p| move |q: &Progress<'_>| p(&Progress { pilot: true, ..*q }));
    let t0 = Instant::now();
    let outcome = run_scene(
        &pilot,
        RunOptions {
            interrupt,
            keep_rows: reuse,
            progress: forward.as_mut().map(|f| f as &mut dyn FnMut(&Progress<'_>)),
            ..RunOptions::default()
        },
    );
    let wall = t0.elapsed().as_secs_f64();
    // A pilot that failed still gives its estimate up to where it stopped.
    let result = match outcome {
        Ok(r) => r,
        Err(f) if f.is_interrupt() => return Err(f.error),
        Err(RunFailure {
            partial: Some(r), ..
        }) => *r,
        Err(f) => return Err(f.error),
    };
    let summary = &result.summary;
    let (estimate, relative_to) = relative(&summary.direction_error);
    let random = scene.material.bond.as_ref().is_some_and(|b| b.is_random());
    let exponent = if random { 2 } else { 1 };
    let k = scene.fabric.cells_per_direction;
    let (n, raw, capped) = rule(PILOT_DIRECTIONS, estimate, target, exponent, k);
    let of = if relative_to == "peak_p" {
        "peak |p|"
    } else {
        "peak q"
    };
    let rate = if random {
        "(margin × e / target)², the error of drawn bonds falling as 1/√N"
    } else {
        "margin × e / target, the error falling as 1/N"
    };
    let reused = reuse && n == PILOT_DIRECTIONS && summary.status == RunStatus::Completed;
    let bound = if capped {
        ", capped at the largest fabric the core accepts".to_string()
    } else if reused {
        ", the pilot's own count; the pilot ran the whole scene at it and is the run".to_string()
    } else if n == PILOT_DIRECTIONS {
        ", the pilot's own count".to_string()
    } else {
        format!(", rounded up to a multiple of {MULTIPLE}")
    };
    let failed = if summary.status == RunStatus::Completed {
        String::new()
    } else {
        format!(" (the pilot {}; its estimate up to there)", summary.status)
    };
    let reason = format!(
        "a pilot at {PILOT_DIRECTIONS} directions estimated e = {:.3} % of {of}{failed}; \
         for the target {} %, N = {PILOT_DIRECTIONS} × {rate} with margin {MARGIN} \
         (docs/theory.md eq. (64a)) gives {:.0}{bound}",
        100.0 * estimate,
        100.0 * target,
        raw
    );
    let mut run = scene.clone();
    run.directions_auto = None;
    run.fabric.directions = n;
    let choice = DirectionsChoice {
        directions: n,
        target,
        pilot_directions: PILOT_DIRECTIONS,
        pilot_estimate: estimate,
        relative_to: relative_to.into(),
        rate_exponent: exponent,
        margin: MARGIN,
        from_rule: raw,
        capped,
        pilot_status: summary.status,
        pilot_wall_time_s: wall,
        run_estimate: None,
        suggested_directions: None,
        reason,
    };
    Ok(Resolved {
        scene: run,
        choice: Some(choice),
        pilot: reused.then_some(result),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Eq. (64a) by hand: the rate, the margin, the rounding, the floor at
    /// the pilot and the cap.
    #[test]
    fn the_rule_rounds_up_floors_at_the_pilot_and_caps() {
        // 90 × 3 × 0.02 / 0.01 = 540, a multiple of 4.
        let (n, raw, capped) = rule(90, 0.02, 0.01, 1, 1);
        assert!(n == 540 && (raw - 540.0).abs() < 1e-9 && !capped);
        // 90 × 3 × 0.021 / 0.01 = 567 → 568.
        assert_eq!(rule(90, 0.021, 0.01, 1, 1).0, 568);
        // Drawn bonds: 90 × (3 × 0.02 / 0.01)² = 3240.
        assert_eq!(rule(90, 0.02, 0.01, 2, 1).0, 3240);
        // An estimate that meets the target at the pilot: the pilot's count.
        assert_eq!(rule(90, 0.001, 0.01, 1, 1).0, 90);
        assert_eq!(rule(90, 0.0, 0.01, 1, 1).0, 90);
        // Just above it: the next multiple of 4.
        assert_eq!(rule(90, 0.0034, 0.01, 1, 1).0, 92);
        // More than the core accepts: capped, and said so.
        let (n, _, capped) = rule(90, 0.5, 1e-6, 2, 1);
        assert!(capped && n == 1 << 22);
        let (n, _, capped) = rule(90, 0.5, 1e-6, 2, 64);
        assert!(capped && n == (1 << 24) / 64);
        assert!(hbond_core::params::Fabric {
            directions: n,
            cells_per_direction: 64,
            ..Default::default()
        }
        .validate()
        .is_ok());
    }
}
