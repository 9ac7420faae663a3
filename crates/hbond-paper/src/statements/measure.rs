//! The measurements the checks share: the peaks, onsets, sequences and
//! cells of a paper run, read through [`hbond_figures::analysis`].

use crate::{Run, Runs};
use hbond_core::FailureMode::{self};
use hbond_figures::analysis::{domain, failure_rate_peaks, first_peak, CellPoint, Failure, Point};

/// The drop after a local maximum of q that makes it the first peak (as in
/// the figures and the numbers).
pub(super) const PEAK_DROP: f64 = 0.03;

/// The first peak of q.
pub(super) fn peak(run: &Run) -> Option<Point> {
    let h = run.points();
    first_peak(h, PEAK_DROP).map(|i| h[i])
}

/// The largest q.
pub(super) fn q_max(run: &Run) -> f64 {
    run.points().iter().map(|p| p.q).fold(0.0, f64::max)
}

/// The last step (a zero point for an empty run).
pub(super) fn last(run: &Run) -> Point {
    run.loading.end().copied().unwrap_or(Point {
        e1: 0.0,
        e2: 0.0,
        e2_total: 0.0,
        ev: 0.0,
        q: 0.0,
        ratio: 0.0,
        failed: [0.0; 3],
        active: 0.0,
    })
}

/// A field at ε1 = `e1`.
pub(super) fn at(run: &Run, e1: f64, f: impl Fn(&Point) -> f64) -> f64 {
    run.loading.at(e1, f)
}

/// The gain of a field from ε1 = `from` to `to`.
pub(super) fn gain(run: &Run, from: f64, to: f64, f: impl Fn(&Point) -> f64 + Copy) -> f64 {
    at(run, to, f) - at(run, from, f)
}

/// The failure ratio of one mode.
pub(super) fn ratio_of(mode: FailureMode) -> impl Fn(&Point) -> f64 + Copy {
    move |p: &Point| p.failed(mode)
}

/// ε1 of the first failure of `mode` (of bond `contact`, if given).
pub(super) fn onset(run: &Run, mode: FailureMode, contact: Option<u8>) -> Option<f64> {
    run.loading.first_failure(mode, contact)
}

/// The first failure of bond `contact`, any mode.
pub(super) fn first_of(run: &Run, contact: u8) -> Option<&Failure> {
    run.loading
        .failures
        .iter()
        .filter(|f| f.contact == contact)
        .min_by(|a, b| a.e1.total_cmp(&b.e1))
}

/// The failures of the paper's cell `theta`, in order.
pub(super) fn sequence(run: &Run, theta: f64) -> Vec<&Failure> {
    run.loading.chronology(run.orientation(theta))
}

/// The domain key of the paper's cell `theta`.
pub(super) fn domain_of(run: &Run, theta: f64) -> &'static str {
    domain(&sequence(run, theta)).key
}

/// Whether some orientation of the fabric has the domain `key`.
pub(super) fn has_domain(run: &Run, key: &str) -> bool {
    let n = run.scene.fabric.directions;
    let step = 180.0 / n as f64;
    (0..n).any(|i| domain(&run.loading.chronology(i as f64 * step)).key == key)
}

/// The states of the paper's tracked cell `theta` while it carries stress.
pub(super) fn alive(run: &Run, theta: f64) -> Vec<CellPoint> {
    run.loading
        .cell(run.orientation(theta))
        .iter()
        .take_while(|c| !c.collapsed)
        .copied()
        .collect()
}

/// ε1 at which `f` first holds on the states of a cell.
pub(super) fn when(cell: &[CellPoint], f: impl Fn(&CellPoint) -> bool) -> Option<f64> {
    cell.iter().find(|c| f(c)).map(|c| c.e1)
}

/// B: the highest failure-rate peak (windows of [`RATE_WINDOW`]).
pub(super) fn point_b(run: &Run) -> f64 {
    failure_rate_peaks(run.points()).highest.0
}

/// q at the end of each proportional path, λ = −0.8, −1, −1.2.
pub(super) fn lambda_ends(r: &Runs) -> [f64; 3] {
    r.lambdas.each_ref().map(|(_, run)| last(run).q)
}

/// The drop of q from its largest value to the end of the run (relative).
pub(super) fn drop_to_end(run: &Run) -> f64 {
    let m = q_max(run);
    if m > 0.0 {
        (m - last(run).q) / m
    } else {
        0.0
    }
}
