//! Measurements on the rows of a run: pure functions, no drawing.
//!
//! The paper figures, the paper numbers (`docs/paper/numbers.md`), the
//! regression tests of the paper (`crates/hbond-paper/tests/paper.rs`) and `hbond plot` all
//! measure a run through this module, so a published number and the test
//! that guards it come from the same code.
//!
//! A run is first turned into a [`Loading`]: its steps as [`Point`]s, its
//! bond failures as [`Failure`]s and its tracked cells as [`TrackedCell`]s,
//! every strain in % and measured from an origin, either the end of the
//! consolidation ([`Loading::after_consolidation`], as the paper's curves,
//! which start at q = 0) or the unloaded state ([`Loading::from_start`]).
//! Stresses are in kPa and forces in kN. The rest of the module measures a
//! loading:
//!
//! - peaks: [`first_peak`], [`second_peak`], [`argmax`], [`argmin`];
//! - onsets: [`Loading::first_failure`], [`Loading::count_failures`];
//! - rates: [`rate`], [`peak_rate`], [`failure_rate_peaks`], [`ratio_reached`];
//! - interpolation: [`interpolate`], [`interpolate_xy`], [`Loading::at`];
//! - jumps of a slope: [`jump`]; the shape of a curve: [`curve_shape`];
//! - the failure sequence of a cell: [`Loading::chronology`],
//!   [`sequence_code`], [`sequence_words`], the paper's [`domain`]s and
//!   the [`domains`] of a fabric (ranges of θ with one sequence);
//! - the tracked cells: [`Loading::cell`], [`collapse_strain`],
//!   [`state_before`].

use hbond_core::FailureMode;
use hbond_io::rows::{CellRow, ContactLabel, FailureRow, HistoryRow};
use std::collections::HashMap;

// ------------------------------------------------------------ the loading

/// The index of the last row of the first stage (the consolidation) in
/// `history`: the origin of the strains of the paper's curves. `None` for
/// an empty history.
pub fn consolidation_end(history: &[HistoryRow]) -> Option<usize> {
    let first = history.first()?;
    history.iter().rposition(|r| r.stage == first.stage)
}

/// One output step: strains in % from the origin of its [`Loading`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Point {
    /// Axial strain ε1 \[%\].
    pub e1: f64,
    /// Lateral strain ε2 \[%\].
    pub e2: f64,
    /// Lateral strain ε2 from the unloaded state (consolidation included) \[%\].
    pub e2_total: f64,
    /// Volumetric strain εv \[%\] (contraction positive).
    pub ev: f64,
    /// Deviatoric stress q \[kPa\].
    pub q: f64,
    /// Bond failure ratio, all modes \[fraction\].
    pub ratio: f64,
    /// The failure ratio by mode, in the order of [`FailureMode::ALL`].
    pub failed: [f64; 3],
    /// Weight fraction of the cells that are not collapsed.
    pub active: f64,
}

impl Point {
    /// The failure ratio of `mode`.
    pub fn failed(&self, mode: FailureMode) -> f64 {
        self.failed[mode.index()]
    }
}

/// One bond failure.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Failure {
    /// Orientation θ of the cell \[deg\].
    pub theta: f64,
    /// 1 (the four inclined contacts) or 2 (the two axial contacts).
    pub contact: u8,
    /// How the bond failed.
    pub mode: FailureMode,
    /// ε1 at failure \[%\].
    pub e1: f64,
}

/// A tracked cell at one output step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CellPoint {
    /// ε1 of the step \[%\].
    pub e1: f64,
    /// Normal force of contact 1 \[kN\].
    pub fn1: f64,
    /// Tangential force of contact 1 \[kN\].
    pub ft1: f64,
    /// Normal force of contact 2 \[kN\].
    pub fn2: f64,
    /// State of contact 1.
    pub contact1: ContactLabel,
    /// State of contact 2.
    pub contact2: ContactLabel,
    /// Meso-strain εn \[%\], from the unloaded cell.
    pub eps_n: f64,
    /// Meso-strain εt \[%\], from the unloaded cell.
    pub eps_t: f64,
    /// Whether the cell has collapsed.
    pub collapsed: bool,
}

/// The steps of one tracked cell.
#[derive(Clone, Debug, PartialEq)]
pub struct TrackedCell {
    /// Orientation θ of the cell \[deg\].
    pub theta: f64,
    /// Its states, in the order of the steps.
    pub points: Vec<CellPoint>,
}

/// A run measured from an origin: its steps, failures and tracked cells.
#[derive(Clone, Debug, PartialEq)]
pub struct Loading {
    /// The steps from the origin on.
    pub points: Vec<Point>,
    /// Every bond failure of the run, in the order of the file.
    pub failures: Vec<Failure>,
    /// The tracked cells from the origin on, in the order of their first row.
    pub cells: Vec<TrackedCell>,
}

/// Two orientations name the same cell.
fn same_theta(a: f64, b: f64) -> bool {
    (a - b).abs() < 1e-6
}

impl Loading {
    /// The run from the end of its consolidation (the last row of the
    /// first stage), as the paper's curves; `None` for an empty history.
    pub fn after_consolidation(
        history: &[HistoryRow],
        failures: &[FailureRow],
        cells: &[CellRow],
    ) -> Option<Loading> {
        let base = consolidation_end(history)?;
        let b = &history[base];
        let origin = [b.eps11, b.eps22, b.eps_v];
        Some(Self::measured(history, base, origin, failures, cells))
    }

    /// The whole run, strains from the unloaded state.
    pub fn from_start(history: &[HistoryRow], failures: &[FailureRow], cells: &[CellRow]) -> Self {
        Self::measured(history, 0, [0.0; 3], failures, cells)
    }

    /// The rows from `history[base]` on, strains from `origin`
    /// (ε11, ε22, εv).
    fn measured(
        history: &[HistoryRow],
        base: usize,
        origin: [f64; 3],
        failures: &[FailureRow],
        cells: &[CellRow],
    ) -> Loading {
        let [e0, e20, ev0] = origin;
        let points = history[base.min(history.len())..]
            .iter()
            .map(|r| Point {
                e1: 100.0 * (r.eps11 - e0),
                e2: 100.0 * (r.eps22 - e20),
                e2_total: 100.0 * r.eps22,
                ev: 100.0 * (r.eps_v - ev0),
                q: r.q / 1e3,
                ratio: r.bond_failure_ratio,
                failed: [r.failed_compression, r.failed_traction, r.failed_shear],
                active: r.active_fraction,
            })
            .collect();
        let failures = failures
            .iter()
            .map(|f| Failure {
                theta: f.orientation_deg,
                contact: f.contact,
                mode: f.mode,
                e1: 100.0 * (f.eps11 - e0),
            })
            .collect();
        // The cells are joined with the history on the step, for ε1.
        let by_step: HashMap<usize, f64> = history
            .iter()
            .map(|r| (r.step, 100.0 * (r.eps11 - e0)))
            .collect();
        let step0 = history.get(base).map_or(0, |r| r.step);
        let mut tracked: Vec<TrackedCell> = Vec::new();
        // With replicas (`fabric.cells_per_direction`), a tracked
        // orientation is drawn by its first replica.
        for c in cells.iter().filter(|c| c.step >= step0 && c.replica == 0) {
            let Some(&e1) = by_step.get(&c.step) else {
                continue;
            };
            let p = CellPoint {
                e1,
                fn1: c.fn1 / 1e3,
                ft1: c.ft1 / 1e3,
                fn2: c.fn2 / 1e3,
                contact1: c.contact1,
                contact2: c.contact2,
                eps_n: 100.0 * c.eps_n,
                eps_t: 100.0 * c.eps_t,
                collapsed: c.collapsed,
            };
            match tracked
                .iter_mut()
                .find(|t| same_theta(t.theta, c.orientation_deg))
            {
                Some(t) => t.points.push(p),
                None => tracked.push(TrackedCell {
                    theta: c.orientation_deg,
                    points: vec![p],
                }),
            }
        }
        Loading {
            points,
            failures,
            cells: tracked,
        }
    }

    /// A field of the steps at ε1 = `e1`, linearly interpolated
    /// ([`interpolate`]).
    pub fn at(&self, e1: f64, f: impl Fn(&Point) -> f64) -> f64 {
        interpolate(&self.points, e1, |p| p.e1, f)
    }

    /// The last step.
    pub fn end(&self) -> Option<&Point> {
        self.points.last()
    }

    /// ε1 \[%\] of the first failure in `mode` (of bond `contact`, if given).
    pub fn first_failure(&self, mode: FailureMode, contact: Option<u8>) -> Option<f64> {
        self.failures
            .iter()
            .filter(|f| f.mode == mode && contact.is_none_or(|c| f.contact == c))
            .map(|f| f.e1)
            .reduce(f64::min)
    }

    /// How many bonds fail in `mode` (before ε1 = `before`, if given).
    pub fn count_failures(&self, mode: FailureMode, before: Option<f64>) -> usize {
        self.failures
            .iter()
            .filter(|f| f.mode == mode && before.is_none_or(|e| f.e1 < e))
            .count()
    }

    /// The failures of the cell `theta`, in the order of ε1 (bond 1 first
    /// at the same strain).
    pub fn chronology(&self, theta: f64) -> Vec<&Failure> {
        let mut v: Vec<&Failure> = self
            .failures
            .iter()
            .filter(|f| same_theta(f.theta, theta))
            .collect();
        v.sort_by(|a, b| a.e1.total_cmp(&b.e1).then(a.contact.cmp(&b.contact)));
        v
    }

    /// The states of the tracked cell `theta` (empty if it is not tracked).
    pub fn cell(&self, theta: f64) -> &[CellPoint] {
        self.cells
            .iter()
            .find(|t| same_theta(t.theta, theta))
            .map_or(&[], |t| t.points.as_slice())
    }
}

// ----------------------------------------------------------- interpolation

/// The value at `x` of the piecewise-linear function through the items,
/// `key` giving their abscissa (non-decreasing) and `value` their ordinate.
/// Constant beyond either end; NaN without items.
pub fn interpolate<T>(
    items: &[T],
    x: f64,
    key: impl Fn(&T) -> f64,
    value: impl Fn(&T) -> f64,
) -> f64 {
    let Some(first) = items.first() else {
        return f64::NAN;
    };
    if x <= key(first) {
        return value(first);
    }
    // The first item at or after x.
    let i = 1 + items[1..].partition_point(|p| key(p) < x);
    let Some(b) = items.get(i) else {
        return value(&items[items.len() - 1]);
    };
    let a = &items[i - 1];
    let d = key(b) - key(a);
    let t = if d.abs() < 1e-300 {
        1.0
    } else {
        (x - key(a)) / d
    };
    value(a) + t * (value(b) - value(a))
}

/// [`interpolate`] on `(x, y)` points.
pub fn interpolate_xy(points: &[(f64, f64)], x: f64) -> f64 {
    interpolate(points, x, |p| p.0, |p| p.1)
}

// ------------------------------------------------------------------ peaks

/// The first peak of q: the first local maximum followed by a fall of more
/// than `drop` (relative) before q rises above it again.
pub fn first_peak(points: &[Point], drop: f64) -> Option<usize> {
    let h = points;
    (1..h.len().saturating_sub(1)).find(|&i| {
        if !(h[i].q >= h[i - 1].q && h[i].q > h[i + 1].q) {
            return false;
        }
        let mut m = h[i].q;
        for p in &h[i + 1..] {
            if p.q > h[i].q {
                break;
            }
            m = m.min(p.q);
        }
        (h[i].q - m) / h[i].q > drop
    })
}

/// After the first peak `first`: the trough, and the second peak, the
/// highest point that rises at least 5 % above the lowest point before it
/// (the trough is then that lowest point; without a second peak, the
/// lowest point after the first peak).
pub fn second_peak(points: &[Point], first: usize) -> (usize, Option<usize>) {
    let h = points;
    let mut m = first;
    let mut best: Option<(usize, usize)> = None;
    for i in first + 1..h.len() {
        if h[i].q < h[m].q {
            m = i;
        }
        if h[i].q > 1.05 * h[m].q && best.is_none_or(|(_, b)| h[i].q > h[b].q) {
            best = Some((m, i));
        }
    }
    match best {
        Some((t, p)) => (t, Some(p)),
        None => (
            first + argmin(&h[first.min(h.len())..], |p| p.q).unwrap_or(0),
            None,
        ),
    }
}

/// The index of the largest `f` (the last of equal ones); `None` if empty.
pub fn argmax<T>(items: &[T], f: impl Fn(&T) -> f64) -> Option<usize> {
    (0..items.len()).max_by(|&a, &b| f(&items[a]).total_cmp(&f(&items[b])))
}

/// The index of the smallest `f` (the first of equal ones); `None` if empty.
pub fn argmin<T>(items: &[T], f: impl Fn(&T) -> f64) -> Option<usize> {
    (0..items.len()).min_by(|&a, &b| f(&items[a]).total_cmp(&f(&items[b])))
}

/// The shape of a q–ε1 curve: "peak then decrease" (it ends below 80 % of
/// its maximum), "plateau" (its second half changes by less than 10 % of
/// the maximum), else "increase".
pub fn curve_shape(points: &[Point]) -> &'static str {
    let h = points;
    if h.is_empty() {
        return "plateau";
    }
    let mx = h.iter().map(|p| p.q).fold(f64::MIN, f64::max);
    let (qm, qe) = (h[h.len() / 2].q, h[h.len() - 1].q);
    if qe < 0.8 * mx {
        "peak then decrease"
    } else if (qe - qm).abs() < 0.1 * mx {
        "plateau"
    } else {
        "increase"
    }
}

// ------------------------------------------------------------------ rates

/// The rate of a quantity over one window of ε1.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rate {
    /// ε1 at the start of the window \[%\].
    pub from: f64,
    /// ε1 at its end \[%\].
    pub to: f64,
    /// The rate d/dε1, ε1 as a fraction (for a failure ratio: dR/dε1,
    /// dimensionless).
    pub value: f64,
}

impl Rate {
    /// The middle of the window \[%\].
    pub fn mid(&self) -> f64 {
        0.5 * (self.to + self.from)
    }

    /// `(mid, value)`, a point of a rate curve.
    pub fn point(&self) -> (f64, f64) {
        (self.mid(), self.value)
    }
}

/// The rate df/dε1 over consecutive windows of at least `width` \[% of ε1\];
/// a width of 0 gives the rate of every step.
pub fn rate(points: &[Point], width: f64, f: impl Fn(&Point) -> f64) -> Vec<Rate> {
    let mut out = Vec::new();
    let Some(mut s) = points.first() else {
        return out;
    };
    for p in &points[1..] {
        let de = p.e1 - s.e1;
        if de >= width {
            out.push(Rate {
                from: s.e1,
                to: p.e1,
                value: (f(p) - f(s)) / (de / 100.0),
            });
            s = p;
        }
    }
    out
}

/// The largest rate (the last of equal ones).
pub fn peak_rate(rates: &[Rate]) -> Option<Rate> {
    rates
        .iter()
        .max_by(|a, b| a.value.total_cmp(&b.value))
        .copied()
}

/// The peaks of the failure rate of the paper's Figs. 13–14.
#[derive(Clone, Debug, PartialEq)]
pub struct RatePeaks {
    /// A and A′: before B, the local maxima above a quarter of B, at least
    /// 0.1 % apart (the two highest), in order of ε1; `(ε1, rate)`.
    pub early: Vec<(f64, f64)>,
    /// B, the highest rate: `(ε1, rate)`.
    pub highest: (f64, f64),
}

/// The width of the windows of the failure rate of Figs. 13–15 \[% of ε1\].
pub const RATE_WINDOW: f64 = 0.02;

/// The failure rate peaks A, A′ and B, on windows of [`RATE_WINDOW`], at
/// the window mid-points.
pub fn failure_rate_peaks(points: &[Point]) -> RatePeaks {
    let rt: Vec<(f64, f64)> = rate(points, RATE_WINDOW, |p| p.ratio)
        .iter()
        .map(Rate::point)
        .collect();
    let bi = argmax(&rt, |p| p.1).unwrap_or(0);
    let bp = rt.get(bi).copied().unwrap_or((0.0, 0.0));
    let mut cand: Vec<(f64, f64)> = (1..rt.len().saturating_sub(1))
        .filter(|&i| rt[i].1 > rt[i - 1].1 && rt[i].1 >= rt[i + 1].1)
        .map(|i| rt[i])
        .filter(|p| p.0 < bp.0 - 0.03 && p.1 >= 0.25 * bp.1)
        .collect();
    cand.sort_by(|p, q| q.1.total_cmp(&p.1));
    let mut kept: Vec<(f64, f64)> = Vec::new();
    for c in cand {
        if kept.iter().all(|k| (k.0 - c.0).abs() >= 0.1) {
            kept.push(c);
        }
    }
    kept.truncate(2);
    kept.sort_by(|p, q| p.0.total_cmp(&q.0));
    RatePeaks {
        early: kept,
        highest: bp,
    }
}

/// ε1 where the failure ratio first reaches `fraction` of its final value
/// (the paper's point D for 0.95).
pub fn ratio_reached(points: &[Point], fraction: f64) -> Option<f64> {
    let fin = points.last()?.ratio;
    points
        .iter()
        .find(|p| p.ratio >= fraction * fin)
        .map(|p| p.e1)
}

/// A jump of the slope |df/dε1| at ε1 = `e`: the largest step-wise slope
/// within 0.015 % of `e`, and the median slope of the steps between 0.05 %
/// and `e − 0.1 %` (NaN if there is none).
pub fn jump(points: &[Point], e: f64, f: impl Fn(&Point) -> f64) -> (f64, f64) {
    let slopes: Vec<(f64, f64)> = points
        .windows(2)
        .map(|w| (w[1].e1, ((f(&w[1]) - f(&w[0])) / (w[1].e1 - w[0].e1)).abs()))
        .collect();
    let at = slopes
        .iter()
        .filter(|s| (s.0 - e).abs() <= 0.015)
        .map(|s| s.1)
        .fold(0.0, f64::max);
    let mut before: Vec<f64> = slopes
        .iter()
        .filter(|s| s.0 < e - 0.1 && s.0 > 0.05)
        .map(|s| s.1)
        .collect();
    before.sort_by(f64::total_cmp);
    let med = before.get(before.len() / 2).copied().unwrap_or(f64::NAN);
    (at, med)
}

// ---------------------------------------------------------------- domains

/// The first letter of a mode's name: `c`, `t` or `s`.
pub fn mode_letter(mode: FailureMode) -> char {
    mode.as_str().chars().next().unwrap_or('?')
}

/// A failure sequence as a short code: `2c 1s` = bond 2 in compression,
/// then bond 1 in shear.
pub fn sequence_code(sequence: &[&Failure]) -> String {
    sequence
        .iter()
        .map(|f| format!("{}{}", f.contact, mode_letter(f.mode)))
        .collect::<Vec<_>>()
        .join(" ")
}

/// A failure sequence in words: "bond 2 compression, then bond 1 shear".
pub fn sequence_words(sequence: &[&Failure]) -> String {
    sequence
        .iter()
        .map(|f| format!("bond {} {}", f.contact, f.mode.as_str()))
        .collect::<Vec<_>>()
        .join(", then ")
}

/// The domain of a cell's failure sequence.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Domain {
    /// The paper's name: `A`, `B`, `C`; `A'` (A without the bond-1 shear),
    /// `-` (no failure) or `other`.
    pub key: &'static str,
    /// What it is, e.g. "B: bond 1 compression, then bond 2 traction".
    pub label: String,
}

/// The paper's domain (§3.4, Fig. 16b) of a cell's failure sequence.
pub fn domain(sequence: &[&Failure]) -> Domain {
    use FailureMode::{Compression, Shear, Traction};
    let b1 = sequence.iter().find(|f| f.contact == 1);
    let b2 = sequence.iter().find(|f| f.contact == 2);
    let (key, label): (&'static str, String) =
        match (b1.map(|f| (f.mode, f.e1)), b2.map(|f| (f.mode, f.e1))) {
            (Some((Compression, _)), Some((Compression, _))) => {
                ("C", "C: bonds 1 and 2 in compression".into())
            }
            (Some((Compression, a)), Some((Traction, b))) if a <= b => {
                ("B", "B: bond 1 compression, then bond 2 traction".into())
            }
            (Some((Shear, _)), Some((Traction, _))) => {
                ("A", "A: bond 1 shear, bond 2 traction".into())
            }
            (None, Some((Traction, _))) => (
                "A'",
                "bond 2 traction only (domain A without the bond-1 shear)".into(),
            ),
            (None, None) => ("-", "no failure".into()),
            _ => (
                "other",
                format!("none of the paper's domains: {}", sequence_words(sequence)),
            ),
        };
    Domain { key, label }
}

/// A band of consecutive orientations `[from, to)` with one domain.
#[derive(Clone, Debug, PartialEq)]
pub struct Band {
    /// The first orientation \[deg\].
    pub from: f64,
    /// The end of the band, one direction past its last orientation \[deg\].
    pub to: f64,
    /// The domain of its cells.
    pub domain: Domain,
}

/// The bands of consecutive orientations in \[0°, 180°) of a fabric of
/// `directions` cells whose failure sequences have the same domain label.
pub fn domains(loading: &Loading, directions: usize) -> Vec<Band> {
    let mut out: Vec<Band> = Vec::new();
    let step = 180.0 / directions as f64;
    for i in 0..directions {
        let th = i as f64 * step;
        let d = domain(&loading.chronology(th));
        match out.last_mut() {
            Some(b) if b.domain.label == d.label => b.to = th + step,
            _ => out.push(Band {
                from: th,
                to: th + step,
                domain: d,
            }),
        }
    }
    out
}

/// The orientations `[lo, hi)` of a band of directions `step` apart:
/// "12.0–40.5°", or "42.5°" for one direction.
pub fn theta_range(lo: f64, hi: f64, step: f64) -> String {
    if hi - lo > 1.5 * step {
        format!("{lo:.1}–{:.1}°", hi - step)
    } else {
        format!("{lo:.1}°")
    }
}

// ---------------------------------------------------------- tracked cells

/// ε1 at which a tracked cell is first seen collapsed.
pub fn collapse_strain(cell: &[CellPoint]) -> Option<f64> {
    cell.iter().find(|c| c.collapsed).map(|c| c.e1)
}

/// The last state of a tracked cell before ε1 = `e1` (the state nearest
/// to `e1` when none is before); `None` for no state.
pub fn state_before(cell: &[CellPoint], e1: f64) -> Option<&CellPoint> {
    let nearest = cell
        .iter()
        .min_by(|a, b| (a.e1 - e1).abs().total_cmp(&(b.e1 - e1).abs()))?;
    Some(
        cell.iter()
            .rev()
            .find(|c| c.e1 < e1 - 1e-9)
            .unwrap_or(nearest),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pt(e1: f64, q: f64, ratio: f64) -> Point {
        Point {
            e1,
            e2: -0.5 * e1,
            e2_total: -0.5 * e1,
            ev: 0.5 * e1,
            q,
            ratio,
            failed: [ratio, 0.0, 0.0],
            active: 1.0,
        }
    }

    /// A row of `R`: every column zero (false, empty), but `set`.
    fn row<R: hbond_io::rows::Row>(set: &[(&str, serde_json::Value)]) -> R {
        use hbond_io::rows::Kind;
        let mut m = serde_json::Map::new();
        for (c, k) in R::COLUMNS.iter().zip(R::KINDS) {
            let v = match k {
                Kind::Text => serde_json::json!(""),
                Kind::Int => serde_json::json!(0),
                Kind::Float => serde_json::json!(0.0),
                Kind::Bool => serde_json::json!(false),
            };
            m.insert(c.to_string(), v);
        }
        for (c, v) in set {
            m.insert(c.to_string(), v.clone());
        }
        serde_json::from_value(serde_json::Value::Object(m)).expect("a row")
    }

    fn history_row(stage: &str, step: usize, eps11: f64, q: f64) -> HistoryRow {
        use serde_json::json;
        row(&[
            ("stage", json!(stage)),
            ("step", json!(step)),
            ("eps11", json!(eps11)),
            ("eps22", json!(-0.25 * eps11)),
            ("eps_v", json!(0.75 * eps11)),
            ("q", json!(q)),
            ("active_fraction", json!(1.0)),
        ])
    }

    fn failure(theta: f64, contact: u8, mode: FailureMode, e1: f64) -> Failure {
        Failure {
            theta,
            contact,
            mode,
            e1,
        }
    }

    #[test]
    fn strains_are_measured_from_the_end_of_the_consolidation() {
        let h = vec![
            history_row("consolidation", 0, 0.0, 0.0),
            history_row("consolidation", 1, 0.001, 0.0),
            history_row("shear", 2, 0.003, 2e5),
            history_row("shear", 3, 0.005, 3e5),
        ];
        use serde_json::json;
        let f: Vec<FailureRow> = vec![row(&[
            ("stage", json!("shear")),
            ("step", json!(3)),
            ("orientation_deg", json!(10.0)),
            ("contact", json!(2)),
            ("mode", json!("traction")),
            ("eps11", json!(0.004)),
        ])];
        let cell = |step: usize| -> CellRow {
            row(&[
                ("step", json!(step)),
                ("orientation_deg", json!(10.0)),
                ("fn1", json!(1e3)),
                ("fn2", json!(-2e3)),
                ("contact1", json!("bonded")),
                ("contact2", json!("bonded")),
                ("eps_n", json!(0.001)),
            ])
        };
        let cells = vec![cell(0), cell(1), cell(2), cell(3)];
        assert_eq!(consolidation_end(&h), Some(1));
        let l = Loading::after_consolidation(&h, &f, &cells).unwrap();
        assert_eq!(l.points.len(), 3);
        assert_eq!(l.points[0].e1, 0.0);
        assert!((l.points[2].e1 - 0.4).abs() < 1e-12);
        assert!((l.points[2].q - 300.0).abs() < 1e-12);
        assert!((l.failures[0].e1 - 0.3).abs() < 1e-12);
        // The cell from the end of the consolidation on, forces in kN.
        let c = l.cell(10.0);
        assert_eq!(c.len(), 3);
        assert_eq!((c[0].fn1, c[0].fn2), (1.0, -2.0));
        assert!((c[0].eps_n - 0.1).abs() < 1e-12);
        assert!(l.cell(11.0).is_empty());
        // From the start: every row, total strains.
        let w = Loading::from_start(&h, &f, &cells);
        assert_eq!(w.points.len(), 4);
        assert!((w.points[3].e1 - 0.5).abs() < 1e-12);
        assert_eq!(w.cell(10.0).len(), 4);
        assert!(Loading::after_consolidation(&[], &[], &[]).is_none());
    }

    #[test]
    fn interpolation_is_linear_inside_and_constant_outside() {
        let p = [(0.0, 0.0), (1.0, 10.0), (3.0, 30.0)];
        assert_eq!(interpolate_xy(&p, 0.5), 5.0);
        assert_eq!(interpolate_xy(&p, 2.0), 20.0);
        assert_eq!(interpolate_xy(&p, 1.0), 10.0);
        assert_eq!(interpolate_xy(&p, -1.0), 0.0);
        assert_eq!(interpolate_xy(&p, 9.0), 30.0);
        assert!(interpolate_xy(&[], 1.0).is_nan());
        assert_eq!(interpolate_xy(&[(1.0, 4.0)], 2.0), 4.0);
    }

    #[test]
    fn the_first_peak_needs_a_fall_and_the_second_a_rise() {
        // Up to 10 at ε1 = 1, down to 4, up to 6, down to 5.
        let q = [0.0, 10.0, 7.0, 4.0, 5.0, 6.0, 5.0];
        let h: Vec<Point> = q
            .iter()
            .enumerate()
            .map(|(i, &q)| pt(i as f64, q, 0.0))
            .collect();
        assert_eq!(first_peak(&h, 0.03), Some(1));
        assert_eq!(second_peak(&h, 1), (3, Some(5)));
        assert_eq!(argmax(&h, |p| p.q), Some(1));
        assert_eq!(argmin(&h[1..], |p| p.q), Some(2));
        // A wobble smaller than the drop is no peak.
        let h: Vec<Point> = [0.0, 10.0, 9.9, 12.0]
            .iter()
            .enumerate()
            .map(|(i, &q)| pt(i as f64, q, 0.0))
            .collect();
        assert_eq!(first_peak(&h, 0.03), None);
        assert_eq!(curve_shape(&h), "increase");
    }

    #[test]
    fn rate_of_a_linear_ratio_is_its_slope() {
        let h: Vec<Point> = (0..=100)
            .map(|i| pt(i as f64 * 0.1, 0.0, 0.02 * i as f64 * 0.1))
            .collect();
        let r = rate(&h, 1.0, |p| p.ratio);
        assert!(!r.is_empty());
        assert!(r.iter().all(|x| (x.value - 2.0).abs() < 1e-9), "{r:?}");
        assert!(r.iter().all(|x| x.to - x.from >= 1.0 - 1e-9));
        assert_eq!(rate(&h, 0.0, |p| p.ratio).len(), 100);
        let per_step = rate(&h, 0.0, |p| p.q);
        assert_eq!(peak_rate(&per_step).map(|r| r.value), Some(0.0));
    }

    #[test]
    fn failure_rate_peaks_find_b_and_an_earlier_burst() {
        // Failure ratio steps: a burst at ε1 ≈ 0.2 %, a larger one at 0.6 %.
        let mut ratio = 0.0;
        let h: Vec<Point> = (0..=100)
            .map(|i| {
                let e = i as f64 * 0.01;
                ratio += match i {
                    20 => 0.01,
                    60 => 0.03,
                    _ => 0.0001,
                };
                pt(e, 0.0, ratio)
            })
            .collect();
        let p = failure_rate_peaks(&h);
        // Windows of two steps: the mid-points are within a step of the bursts.
        assert!((p.highest.0 - 0.6).abs() < 0.02, "{p:?}");
        assert_eq!(p.early.len(), 1, "{p:?}");
        assert!((p.early[0].0 - 0.2).abs() < 0.02, "{p:?}");
        let d = ratio_reached(&h, 0.95).unwrap();
        assert!(d > 0.6 && d < 1.0, "{d}");
    }

    #[test]
    fn a_jump_of_the_slope_stands_out_of_the_median() {
        let h: Vec<Point> = (0..100)
            .map(|i| {
                let e = i as f64 * 0.01;
                let mut p = pt(e, 0.0, 0.0);
                p.e2 = 0.3 * e + if i >= 50 { 0.1 } else { 0.0 };
                p
            })
            .collect();
        let (at, med) = jump(&h, 0.5, |p| p.e2);
        assert!((med - 0.3).abs() < 1e-9 && at > 5.0, "{at} {med}");
        assert!(jump(&h, 0.1, |p| p.e2).1.is_nan());
    }

    #[test]
    fn onsets_and_chronology() {
        let l = Loading {
            points: vec![],
            failures: vec![
                failure(50.0, 2, FailureMode::Traction, 1.2),
                failure(50.0, 1, FailureMode::Shear, 1.2),
                failure(10.0, 2, FailureMode::Compression, 0.3),
                failure(10.0, 1, FailureMode::Compression, 0.5),
            ],
            cells: vec![],
        };
        assert_eq!(l.first_failure(FailureMode::Compression, None), Some(0.3));
        assert_eq!(
            l.first_failure(FailureMode::Compression, Some(1)),
            Some(0.5)
        );
        assert_eq!(l.first_failure(FailureMode::Traction, Some(1)), None);
        assert_eq!(l.count_failures(FailureMode::Compression, Some(0.4)), 1);
        assert_eq!(l.count_failures(FailureMode::Compression, None), 2);
        let ch = l.chronology(50.0);
        assert_eq!(sequence_code(&ch), "1s 2t");
        assert_eq!(sequence_words(&ch), "bond 1 shear, then bond 2 traction");
        assert_eq!(domain(&ch).key, "A");
        assert_eq!(domain(&l.chronology(10.0)).key, "C");
        assert_eq!(domain(&l.chronology(90.0)).key, "-");
    }

    #[test]
    fn domains_group_consecutive_orientations() {
        let l = Loading {
            points: vec![],
            failures: (0..4)
                .map(|i| failure(45.0 * i as f64, 2, FailureMode::Traction, 1.0))
                .chain([failure(135.0, 1, FailureMode::Compression, 0.5)])
                .collect(),
            cells: vec![],
        };
        let b = domains(&l, 4);
        let keys: Vec<(f64, f64, &str)> = b.iter().map(|b| (b.from, b.to, b.domain.key)).collect();
        assert_eq!(keys, [(0.0, 135.0, "A'"), (135.0, 180.0, "B")]);
        assert_eq!(theta_range(0.0, 135.0, 45.0), "0.0–90.0°");
        assert_eq!(theta_range(135.0, 180.0, 45.0), "135.0°");
    }

    #[test]
    fn a_cell_collapses_after_its_last_state() {
        let c = |e1: f64, collapsed: bool| CellPoint {
            e1,
            fn1: e1,
            ft1: 0.0,
            fn2: 0.0,
            contact1: ContactLabel::Bonded,
            contact2: ContactLabel::Bonded,
            eps_n: 0.0,
            eps_t: 0.0,
            collapsed,
        };
        let cell = [c(0.0, false), c(1.0, false), c(2.0, true)];
        assert_eq!(collapse_strain(&cell), Some(2.0));
        assert_eq!(state_before(&cell, 1.5).map(|c| c.e1), Some(1.0));
        assert_eq!(state_before(&cell, 1.0).map(|c| c.e1), Some(0.0));
        assert_eq!(state_before(&cell, -1.0).map(|c| c.e1), Some(0.0));
        assert!(state_before(&[], 1.0).is_none());
    }
}
