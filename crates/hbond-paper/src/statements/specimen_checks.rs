//! The checks of the statements about the specimen, Figs. 9 to 15 of the
//! paper: the stress–strain and volumetric curves, the failure rates and
//! the bond failure ratios.

use super::measure::*;
use super::Verdict;
use crate::{Run, Runs};
use hbond_core::FailureMode::{self, Compression, Shear, Traction};
use hbond_figures::analysis::{
    curve_shape, failure_rate_peaks, first_peak, jump, peak_rate, rate, ratio_reached, second_peak,
    Point, Rate, RATE_WINDOW,
};

/// 9.1: the bonded first peak comes early (ε1 < 2 %) and lies 20 % above
/// the unbonded curve's peak. Partly: it lies above the unbonded q at the
/// same strain only.
pub(super) fn s9_1(r: &Runs) -> Verdict {
    let Some(p) = peak(&r.bonded) else {
        return Verdict::No;
    };
    let qu = at(&r.unbonded, p.e1, |x| x.q);
    Verdict::grade(
        p.e1 < 2.0 && p.q > 1.2 * q_max(&r.unbonded).max(qu),
        p.q > qu,
    )
}

/// 9.2: from the first peak q falls by at least 35 %, by more than 1.25
/// times the unbonded fall from its peak to the end, and within 1 % of
/// ε1. Partly: it falls by more than the unbonded one, but not as much or
/// as fast.
pub(super) fn s9_2(r: &Runs) -> Verdict {
    let b = r.bonded.points();
    let Some(i) = first_peak(b, PEAK_DROP) else {
        return Verdict::No;
    };
    let (tr, _) = second_peak(b, i);
    let drop = (b[i].q - b[tr].q) / b[i].q;
    let du = drop_to_end(&r.unbonded);
    Verdict::grade(
        drop >= 0.35 && drop > 1.25 * du && b[tr].e1 - b[i].e1 <= 1.0,
        drop > du,
    )
}

/// The largest contraction εv up to ε1 = 1.5 %.
pub(super) fn early_contraction(run: &Run) -> f64 {
    run.points()
        .iter()
        .filter(|p| p.e1 <= 1.5)
        .map(|p| p.ev)
        .fold(0.0, f64::max)
}

/// 9.3: up to ε1 = 1.5 % the bonded specimen contracts at least 1.5 times
/// as much as the unbonded one (and by more than 0.1 %). Partly: more,
/// but not that much.
pub(super) fn s9_3(r: &Runs) -> Verdict {
    let (b, u) = (early_contraction(&r.bonded), early_contraction(&r.unbonded));
    Verdict::grade(b > 0.1 && b > 1.5 * u, b > u)
}

/// The second peak of a curve: after the first peak, q rises by 8 % above
/// its trough over 0.5 % of ε1 at least (a hardening, not a wiggle of a
/// falling curve); the indices of the trough and of the peak.
pub(super) fn second_rise(h: &[Point]) -> Option<(usize, usize)> {
    let i = first_peak(h, PEAK_DROP)?;
    match second_peak(h, i) {
        (tr, Some(j)) if h[j].q >= 1.08 * h[tr].q && h[j].e1 - h[tr].e1 >= 0.5 => Some((tr, j)),
        _ => None,
    }
}

/// 9.4: after the first peak q hardens again to a second peak
/// ([`second_rise`]), and falls after it (the end 3 % below it). Partly:
/// it hardens again, but to the end of the test.
pub(super) fn s9_4(r: &Runs) -> Verdict {
    let b = r.bonded.points();
    match second_rise(b) {
        Some((_, j)) => Verdict::grade(last(&r.bonded).q < 0.97 * b[j].q, true),
        None => Verdict::No,
    }
}

/// 9.5: the first peak comes with a burst of bond failures: the failure
/// ratio gains 5 % between 0.02 % before and 0.05 % after it. Partly: 2 %
/// within 0.2 % after it.
pub(super) fn s9_5(r: &Runs) -> Verdict {
    let Some(p) = peak(&r.bonded) else {
        return Verdict::No;
    };
    let f = |x: &Point| x.ratio;
    Verdict::grade(
        gain(&r.bonded, p.e1 - 0.02, p.e1 + 0.05, f) >= 0.05,
        gain(&r.bonded, p.e1, p.e1 + 0.2, f) >= 0.02,
    )
}

/// 9.6: bonds fail in traction from 0.05 % of ε1 before to 0.3 % after
/// the first peak, the cells carrying stress lose 10 % of the weight and q
/// falls by 15 % over these 0.3 %. Partly: traction failures after the
/// peak open cells (5 % of the weight), with a slower fall of q.
pub(super) fn s9_6(r: &Runs) -> Verdict {
    let b = &r.bonded;
    let Some(p) = peak(b) else {
        return Verdict::No;
    };
    let e = p.e1 + 0.3;
    let traction = |from: f64, to: f64| {
        b.loading
            .failures
            .iter()
            .any(|f| f.mode == Traction && f.e1 >= from && f.e1 <= to)
    };
    let lost = p.active - at(b, e, |x| x.active);
    Verdict::grade(
        traction(p.e1 - 0.05, e) && lost >= 0.1 && at(b, e, |x| x.q) < 0.85 * p.q,
        traction(p.e1 - 0.05, f64::INFINITY) && p.active - last(b).active >= 0.05,
    )
}

/// 9.7: at 3 %, 5 % and the end of the test the bonded q is within 8 %
/// of the unbonded one, and the bonded curve has a second peak
/// ([`second_rise`]) within 10 % of the unbonded peak, followed by a softening (the end 5 % below it).
/// Partly: it joins the unbonded curve without that second peak.
pub(super) fn s9_7(r: &Runs) -> Verdict {
    let (b, u) = (&r.bonded, &r.unbonded);
    let end = last(b).e1;
    let joins = [3.0, 5.0, end]
        .iter()
        .all(|&e| (at(b, e, |x| x.q) / at(u, e, |x| x.q) - 1.0).abs() < 0.08);
    let h = b.points();
    let second = second_rise(h).map(|(_, j)| j);
    let peak_ok =
        second.is_some_and(|j| (h[j].q / q_max(u) - 1.0).abs() < 0.1 && last(b).q < 0.95 * h[j].q);
    Verdict::grade(joins && peak_ok, joins)
}

/// The first-peak q of a run (0 without a peak).
pub(super) fn peak_q(run: &Run) -> f64 {
    peak(run).map_or(0.0, |p| p.q)
}

/// 10.1: `Rs` = 800 kN raises the first peak by 5 %. Partly: by 1 %.
pub(super) fn s10_1(r: &Runs) -> Verdict {
    let (b, s) = (peak_q(&r.bonded), peak_q(&r.rs800));
    Verdict::grade(b > 0.0 && s > 1.05 * b, b > 0.0 && s > 1.01 * b)
}

/// Whether some cell fails bond 1 in shear and then (or with it) bond 2
/// in traction: a shear failure that changes the stiffness of a cell
/// whose bond 2 then fails in traction.
pub(super) fn shear_then_traction_in_one_cell(run: &Run) -> bool {
    let n = run.scene.fabric.directions;
    let step = 180.0 / n as f64;
    (0..n).any(|i| {
        let ch = run.loading.chronology(i as f64 * step);
        let s = ch.iter().find(|f| f.contact == 1 && f.mode == Shear);
        let t = ch.iter().find(|f| f.contact == 2 && f.mode == Traction);
        matches!((s, t), (Some(s), Some(t)) if s.e1 <= t.e1)
    })
}

/// 10.2: the first shear failure comes before the first traction failure,
/// and some cell fails bond 1 in shear, then bond 2 in traction. Partly:
/// shear first, but in other cells than the traction failures.
pub(super) fn s10_2(r: &Runs) -> Verdict {
    let b = &r.bonded;
    let first = matches!(
        (onset(b, Shear, None), onset(b, Traction, None)),
        (Some(s), Some(t)) if s < t - 1e-9
    );
    Verdict::grade(first && shear_then_traction_in_one_cell(b), first)
}

/// 10.3: `Rs` = 800 kN delays the first shear and the first traction
/// failure by 0.05 % of ε1 each. Partly: one of them.
pub(super) fn s10_3(r: &Runs) -> Verdict {
    let later = |m: FailureMode| match (onset(&r.bonded, m, None), onset(&r.rs800, m, None)) {
        (Some(a), Some(b)) => b >= a + 0.05,
        (Some(_), None) => true,
        _ => false,
    };
    Verdict::of_parts(
        [later(Shear), later(Traction)]
            .iter()
            .filter(|&&x| x)
            .count(),
        2,
    )
}

/// 10.4: "the traction and compression strengths mainly affect the loading
/// sequence": too vague to test (the written verdict of `docs/paper.md`).
pub(super) fn untestable(_: &Runs) -> Verdict {
    Verdict::Untestable
}

/// 10.5, as read: at the end of the test the `Rnc = Rnt` = 800 kN curve is
/// within 5 % of the unbonded one, and closer to it than the 500 kN curve
/// by 1 % of q at least. Partly: within 5 %, but not closer (the reading
/// "it too ends as an unbonded specimen").
pub(super) fn s10_5(r: &Runs) -> Verdict {
    let u = last(&r.unbonded).q;
    let d800 = (last(&r.rn800).q / u - 1.0).abs();
    let d500 = (last(&r.bonded).q / u - 1.0).abs();
    Verdict::grade(d800 <= 0.05 && d800 < d500 - 0.01, d800 <= 0.05)
}

/// 10.6: both `Rs` = 800 kN and `Rnc = Rnt` = 800 kN raise the first peak
/// by 5 %. Partly: one of them.
pub(super) fn s10_6(r: &Runs) -> Verdict {
    let b = peak_q(&r.bonded);
    let up = |run: &Run| b > 0.0 && peak_q(run) > 1.05 * b;
    Verdict::of_parts(
        [up(&r.rs800), up(&r.rn800)].iter().filter(|&&x| x).count(),
        2,
    )
}

// ---------------------------------------------------------- Figs. 11 and 12

/// An early peak of q below the level the curve reaches later: a first
/// peak (a fall of 3 %) under 98 % of the largest q.
pub(super) fn early_dip(run: &Run) -> bool {
    let h = run.points();
    first_peak(h, PEAK_DROP).is_some_and(|i| h[i].q < 0.98 * q_max(run))
}

/// 11.1: on λ = −0.8, q ends at its largest value without an early peak.
/// Partly: it ends at its largest value after an early peak and dip.
pub(super) fn s11_1(r: &Runs) -> Verdict {
    let run = &r.lambdas[0].1;
    let ends_max = last(run).q >= 0.99 * q_max(run);
    Verdict::grade(ends_max && !early_dip(run), ends_max)
}

/// 11.2: on λ = −1, q reaches a plateau (its second half changes by less
/// than 10 % of its largest value, and it ends within 10 % of it) without
/// an early peak. Partly: a plateau after an early peak and dip.
pub(super) fn s11_2(r: &Runs) -> Verdict {
    let run = &r.lambdas[1].1;
    let plateau = curve_shape(run.points()) == "plateau" && last(run).q >= 0.9 * q_max(run);
    Verdict::grade(plateau && !early_dip(run), plateau)
}

/// 11.3: on λ = −1.2, q peaks and falls to under a fifth of its peak, and
/// most cells have collapsed (less than half of the weight carries
/// stress). Partly: the peak and the fall only.
pub(super) fn s11_3(r: &Runs) -> Verdict {
    let run = &r.lambdas[2].1;
    let falls = curve_shape(run.points()) == "peak then decrease";
    let e = last(run);
    Verdict::grade(falls && e.q < 0.2 * q_max(run) && e.active < 0.5, falls)
}

/// 11.4: q at the end orders the paths, 5 % apart at least: λ = −0.8
/// above −1 above −1.2.
pub(super) fn s11_4(r: &Runs) -> Verdict {
    let [a, b, c] = lambda_ends(r);
    Verdict::grade(a > 1.05 * b && b > 1.05 * c && b > 0.0, false)
}

/// The first bond-2 compression and traction failures of a path.
pub(super) fn bond2_onsets(run: &Run) -> (Option<f64>, Option<f64>) {
    (
        onset(run, Compression, Some(2)),
        onset(run, Traction, Some(2)),
    )
}

/// 12.1: on every path the first bond-2 failure in compression comes
/// before the first in traction. Partly: on some paths.
pub(super) fn s12_1(r: &Runs) -> Verdict {
    let ok = r
        .lambdas
        .iter()
        .filter(|(_, run)| match bond2_onsets(run) {
            (Some(c), Some(t)) => c < t,
            (Some(_), None) => true,
            _ => false,
        })
        .count();
    Verdict::of_parts(ok, 3)
}

/// 12.2: the number of compression failures before the first bond-2
/// traction failure decreases from λ = −0.8 to −1 to −1.2. Partly: it is
/// largest on the contractant path.
pub(super) fn s12_2(r: &Runs) -> Verdict {
    let [a, b, c] = r.lambdas.each_ref().map(|(_, run)| {
        let t = bond2_onsets(run).1;
        run.loading.count_failures(Compression, t)
    });
    Verdict::grade(a > b && b > c, a > b && a > c)
}

/// 12.3: on every path bonds 2 then fail in traction, the first of them in
/// a cell on the lateral side (|θ − 90°| ≤ 45°). Partly: on some paths.
pub(super) fn s12_3(r: &Runs) -> Verdict {
    let ok = r
        .lambdas
        .iter()
        .filter(|(_, run)| {
            run.loading
                .failures
                .iter()
                .filter(|f| f.contact == 2 && f.mode == Traction)
                .min_by(|a, b| a.e1.total_cmp(&b.e1))
                .is_some_and(|f| (f.theta - 90.0).abs() <= 45.0)
        })
        .count();
    Verdict::of_parts(ok, 3)
}

// ------------------------------------------------------- Figs. 13, 14, 15

/// 13.1: the per-step failure-rate peak is within 0.1 % of ε1 of the
/// first stress peak. Partly: within 0.3 %.
pub(super) fn s13_1(r: &Runs) -> Verdict {
    let b = r.bonded.points();
    let (Some(p), Some(rp)) = (peak(&r.bonded), peak_rate(&rate(b, 1e-9, |x| x.ratio))) else {
        return Verdict::No;
    };
    let d = (rp.mid() - p.e1).abs();
    Verdict::grade(d <= 0.1, d <= 0.3)
}

/// 13.2: between 0.1 % and 0.3 % of ε1 after B the failure rate stays
/// under half of B's. Partly: under 80 %.
pub(super) fn s13_2(r: &Runs) -> Verdict {
    let peaks = failure_rate_peaks(r.bonded.points());
    let (e, top) = peaks.highest;
    if top <= 0.0 {
        return Verdict::No;
    }
    let later = rate(r.bonded.points(), RATE_WINDOW, |x| x.ratio)
        .iter()
        .map(Rate::point)
        .filter(|p| p.0 > e + 0.1 && p.0 < e + 0.3)
        .map(|p| p.1)
        .fold(0.0, f64::max);
    Verdict::grade(later < 0.5 * top, later < 0.8 * top)
}

/// 13.3: one failure-rate peak A before B, of compression failures only,
/// with q rising through it (0.05 % before and after). Partly: such an A,
/// and a second early peak (A′).
pub(super) fn s13_3(r: &Runs) -> Verdict {
    let b = &r.bonded;
    let early = failure_rate_peaks(b.points()).early;
    let Some(&(ea, _)) = early.first() else {
        return Verdict::No;
    };
    let compression = at(b, ea, |x| x.failed(Traction) + x.failed(Shear)) == 0.0
        && at(b, ea, ratio_of(Compression)) > 0.0;
    let q = |e: f64| at(b, e, |x| x.q);
    let rising = q(ea + 0.05) > q(ea) && q(ea) > q(ea - 0.05);
    let a = compression && rising;
    Verdict::grade(a && early.len() == 1, a)
}

/// The gains of the failure ratio by mode over the 0.2 % of ε1 after the
/// first peak: (compression, traction, shear).
pub(super) fn burst(run: &Run, p: &Point) -> (f64, f64, f64) {
    let g = |m: FailureMode| gain(run, p.e1, p.e1 + 0.2, ratio_of(m));
    (g(Compression), g(Traction), g(Shear))
}

/// Whether traction is the largest mode of the burst after the first peak
/// (at least 2 % of the bonds).
pub(super) fn traction_leads(run: &Run, p: &Point) -> bool {
    let (c, t, s) = burst(run, p);
    t >= 0.02 && t >= s && t >= c
}

/// 13.4: B is within 0.1 % of ε1 of the first stress peak, and traction is
/// the largest mode of the failures in the 0.2 % after it. Partly: B at
/// the peak, with traction failures following but not the largest mode.
pub(super) fn s13_4(r: &Runs) -> Verdict {
    let b = &r.bonded;
    let Some(p) = peak(b) else {
        return Verdict::No;
    };
    let near = (point_b(b) - p.e1).abs() <= 0.1;
    let (_, t, _) = burst(b, &p);
    Verdict::grade(near && traction_leads(b, &p), near && t > 0.0)
}

/// 13.5: within 0.2 % of ε1 after the first peak the cells carrying
/// stress lose 10 % of the weight, and q then falls by 20 % to its
/// trough. Partly: one of the two.
pub(super) fn s13_5(r: &Runs) -> Verdict {
    let b = &r.bonded;
    let h = b.points();
    let Some(i) = first_peak(h, PEAK_DROP) else {
        return Verdict::No;
    };
    let lost = h[i].active - at(b, h[i].e1 + 0.2, |x| x.active) >= 0.1;
    let (tr, _) = second_peak(h, i);
    let falls = h[tr].q < 0.8 * h[i].q;
    Verdict::of_parts([lost, falls].iter().filter(|&&x| x).count(), 2)
}

/// 14.1: the failure ratio reaches 5 % by the first peak (B), then gains
/// another 10 % up to D (95 % of its final value), which comes at least
/// 0.2 % after B. Partly: a ratio that rises in one regime only.
pub(super) fn s14_1(r: &Runs) -> Verdict {
    let b = &r.bonded;
    let Some(p) = peak(b) else {
        return Verdict::No;
    };
    let d = ratio_reached(b.points(), 0.95).unwrap_or(0.0);
    let second = at(b, d, |x| x.ratio) - p.ratio >= 0.1 && d >= p.e1 + 0.2;
    Verdict::grade(p.ratio >= 0.05 && second, last(b).ratio > 0.0)
}

/// 14.2: up to B (the first peak) at least 90 % of the failures are in
/// compression (and 2 % of the bonds have failed); from B to D, shear and
/// traction (1 % each) gain three times as much as compression. Partly:
/// one of the two regimes.
pub(super) fn s14_2(r: &Runs) -> Verdict {
    let b = &r.bonded;
    let Some(p) = peak(b) else {
        return Verdict::No;
    };
    let c = p.failed(Compression);
    let first = c >= 0.02 && c >= 0.9 * p.ratio;
    let d = ratio_reached(b.points(), 0.95).unwrap_or(p.e1);
    let g = |m: FailureMode| gain(b, p.e1, d, ratio_of(m));
    let (dc, dt, ds) = (g(Compression), g(Traction), g(Shear));
    let second = dt >= 0.01 && ds >= 0.01 && dt + ds >= 3.0 * dc;
    Verdict::of_parts([first, second].iter().filter(|&&x| x).count(), 2)
}

/// 14.3: traction is the largest mode of the failures in the 0.2 % of ε1
/// after B. Partly: traction failures of 2 % of the bonds there, another
/// mode larger.
pub(super) fn s14_3(r: &Runs) -> Verdict {
    let b = &r.bonded;
    let Some(p) = peak(b) else {
        return Verdict::No;
    };
    let (_, t, _) = burst(b, &p);
    Verdict::grade(traction_leads(b, &p), t >= 0.02)
}

/// 15.1: εv contracts by 0.2 % before B, and |dεv/dε1| at B is three times
/// its median before. Partly: one of the two.
pub(super) fn s15_1(r: &Runs) -> Verdict {
    let b = &r.bonded;
    let e = point_b(b);
    let contracts = b
        .points()
        .iter()
        .filter(|p| p.e1 <= e)
        .map(|p| p.ev)
        .fold(0.0, f64::max)
        >= 0.2;
    let (j, m) = jump(b.points(), e, |p| p.ev);
    let quick = j > 3.0 * m;
    Verdict::of_parts([contracts, quick].iter().filter(|&&x| x).count(), 2)
}

/// Whether a lateral strain is compressive first (its first value away
/// from 0 is positive) and later in extension.
pub(super) fn compression_then_extension(h: &[Point], f: impl Fn(&Point) -> f64) -> bool {
    let first = h.iter().map(&f).find(|v| v.abs() > 1e-4);
    first.is_some_and(|v| v > 0.0) && h.iter().any(|p| f(p) < 0.0)
}

/// 15.2: ε2 (from the end of the consolidation) is compressive first, then
/// extension. Partly: only the total ε2 (with the consolidation) is.
pub(super) fn s15_2(r: &Runs) -> Verdict {
    let h = r.bonded.points();
    Verdict::grade(
        compression_then_extension(h, |p| p.e2),
        compression_then_extension(h, |p| p.e2_total),
    )
}

/// 15.3: some cells go from compression to traction: bonds 2 fail in
/// traction. Partly: a tracked cell's `Fn2` turns to traction without
/// failing.
pub(super) fn s15_3(r: &Runs) -> Verdict {
    let b = &r.bonded;
    let failed = onset(b, Traction, Some(2)).is_some();
    let turns = b.loading.cells.iter().any(|c| {
        c.points.first().is_some_and(|p| p.fn2 > 0.0) && c.points.iter().any(|p| p.fn2 < 0.0)
    });
    Verdict::grade(failed, turns)
}

/// 15.4: |dε2/dε1| at B is five times its median before. Partly: twice.
pub(super) fn s15_4(r: &Runs) -> Verdict {
    let b = &r.bonded;
    let (j, m) = jump(b.points(), point_b(b), |p| p.e2);
    Verdict::grade(j > 5.0 * m, j > 2.0 * m)
}
