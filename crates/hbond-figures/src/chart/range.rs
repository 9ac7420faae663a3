//! The ranges and ticks of the axes: the span of some values with a
//! margin ([`span`], [`span0`] with zero in it), a curve clipped to a range
//! ([`clip`]) and the text of a tick ([`tick`]).

/// A range holding every finite value, with a margin (a fraction of its
/// width); never empty: `(0, 1)` without values, widened around a single
/// value.
pub fn span(values: impl IntoIterator<Item = f64>, margin: f64) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values {
        if v.is_finite() {
            lo = lo.min(v);
            hi = hi.max(v);
        }
    }
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    if hi - lo < 1e-12 * (1.0 + lo.abs().max(hi.abs())) {
        let d = if lo == 0.0 { 1.0 } else { 0.1 * lo.abs() };
        return (lo - d, hi + d);
    }
    let d = margin * (hi - lo);
    (lo - d, hi + d)
}

/// [`span`], starting at zero when no value is negative.
pub fn span0(values: impl IntoIterator<Item = f64> + Clone, margin: f64) -> (f64, f64) {
    let (lo, hi) = span(values.clone(), margin);
    let min = values
        .into_iter()
        .filter(|v| v.is_finite())
        .fold(f64::INFINITY, f64::min);
    if min >= 0.0 {
        (0.0, hi)
    } else {
        (lo, hi)
    }
}

/// Keep the points with x in `x` (plus one on each side, for the lines to
/// reach the frame), x clamped to the range.
pub fn clip(points: &[(f64, f64)], x: (f64, f64)) -> Vec<(f64, f64)> {
    let inside = |p: &(f64, f64)| p.0 >= x.0 && p.0 <= x.1;
    let mut out = Vec::new();
    for (i, p) in points.iter().enumerate() {
        let next_in = points.get(i + 1).is_some_and(inside);
        let prev_in = i > 0 && inside(&points[i - 1]);
        if inside(p) || next_in || prev_in {
            out.push((p.0.clamp(x.0, x.1), p.1));
        }
    }
    out
}

/// A tick label with as many decimals as an axis of width `span` needs.
pub fn tick(v: f64, span: f64) -> String {
    let d = (-(span / 10.0).log10()).ceil().clamp(0.0, 4.0) as usize;
    let p = 10f64.powi(d as i32);
    format!("{:.*}", d, (v * p).round() / p + 0.0)
}
