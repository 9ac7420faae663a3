//! The statements of the paper about its Figs. 9 to 21, each a predicate
//! on the seven paper runs: the rows of `docs/paper.md`, in its order and
//! with its numbers (9.1 to 21.2).
//!
//! A check reads the runs through the [`analysis`](hbond_cli::analysis) module
//! (peaks, onsets, rates, jumps, the failure sequence of a cell, the
//! domains) and returns a [`Verdict`]. The thresholds say what the words
//! of the paper mean here ("a higher peak": 20 % above the unbonded peak;
//! "coincides": within 0.1 % of ε1), and each check's comment says what
//! makes it `Yes` and what only `Partly`. The verdicts of `docs/paper.md`
//! are these checks on the paper scenes (a test holds the two together),
//! and the search of the parameter space ([`super::search`]) counts them.
//!
//! The cells of the paper (45°, 47°, 49°, 53°, 53.5°, 55°, 71°) are the
//! orientations of the fabric nearest to them ([`Run::orientation`]), so
//! that the checks also run on coarser fabrics than the paper's 360
//! directions.

use super::{Run, Runs};
use hbond_cli::analysis::{
    curve_shape, domain, failure_rate_peaks, first_peak, jump, peak_rate, rate, ratio_reached,
    second_peak, CellPoint, Failure, Point, Rate, RATE_WINDOW,
};
use hbond_core::FailureMode::{self, Compression, Shear, Traction};
use hbond_io::rows::ContactLabel;

/// The verdict of one statement on a set of runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Verdict {
    /// hbond shows what the paper says, within the thresholds of the check.
    Yes,
    /// A part of the statement holds (the check says which).
    Partly,
    /// The statement does not hold.
    No,
    /// Too vague to test: `docs/paper.md` keeps a written verdict, and the
    /// counts list it apart.
    Untestable,
}

impl Verdict {
    /// Every verdict, in the order of the counts.
    pub const ALL: [Verdict; 4] = [
        Verdict::Yes,
        Verdict::Partly,
        Verdict::No,
        Verdict::Untestable,
    ];

    /// The word of `docs/paper.md`: `yes`, `partly`, `no`, `untestable`.
    pub fn as_str(self) -> &'static str {
        match self {
            Verdict::Yes => "yes",
            Verdict::Partly => "partly",
            Verdict::No => "no",
            Verdict::Untestable => "untestable",
        }
    }

    /// One letter, for a compact code of every verdict: `y`, `p`, `n`, `u`.
    pub fn letter(self) -> char {
        match self {
            Verdict::Yes => 'y',
            Verdict::Partly => 'p',
            Verdict::No => 'n',
            Verdict::Untestable => 'u',
        }
    }

    /// The verdict of a [`letter`](Verdict::letter).
    pub fn from_letter(c: char) -> Option<Verdict> {
        Verdict::ALL.into_iter().find(|v| v.letter() == c)
    }

    /// `Yes` if `yes`, else `Partly` if `partly`, else `No`.
    pub fn grade(yes: bool, partly: bool) -> Verdict {
        if yes {
            Verdict::Yes
        } else if partly {
            Verdict::Partly
        } else {
            Verdict::No
        }
    }

    /// `Yes` if all of `n` parts hold, `Partly` if some do, `No` if none.
    pub fn of_parts(holding: usize, n: usize) -> Verdict {
        Verdict::grade(holding == n, holding > 0)
    }
}

/// What a statement is about: the two objectives of the search.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Scale {
    /// The specimen (Figs. 9 to 15): stresses, strains, failure ratio and
    /// rate.
    Specimen,
    /// The cells (Figs. 16 to 21): the failure maps and domains, the
    /// tracked cells.
    Cells,
}

/// One statement of the paper and its check.
#[derive(Clone, Copy, Debug)]
pub struct Statement {
    /// Its number in `docs/paper.md`: the figure, a dot, the rank.
    pub id: &'static str,
    /// What it is about.
    pub scale: Scale,
    /// The paper's words, shortened.
    pub text: &'static str,
    /// The predicate on the seven runs.
    pub check: fn(&Runs) -> Verdict,
}

impl Statement {
    /// Whether the statement has a check (not a written verdict).
    pub fn testable(&self) -> bool {
        !std::ptr::fn_addr_eq(self.check, untestable as fn(&Runs) -> Verdict)
    }
}

/// How many statements have each verdict.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct Tally {
    /// Reproduced.
    pub yes: usize,
    /// Partly reproduced.
    pub partly: usize,
    /// Not reproduced.
    pub no: usize,
    /// Not testable (a written verdict).
    pub untestable: usize,
}

impl Tally {
    /// The counts of `verdicts`.
    pub fn of(verdicts: &[Verdict]) -> Tally {
        let n = |v: Verdict| verdicts.iter().filter(|&&x| x == v).count();
        Tally {
            yes: n(Verdict::Yes),
            partly: n(Verdict::Partly),
            no: n(Verdict::No),
            untestable: n(Verdict::Untestable),
        }
    }
}

/// Check every statement on the runs, in the order of [`STATEMENTS`].
pub fn check(runs: &Runs) -> Vec<Verdict> {
    STATEMENTS.iter().map(|s| (s.check)(runs)).collect()
}

/// The verdicts as one letter each ([`Verdict::letter`]), in the order of
/// [`STATEMENTS`].
pub fn code(verdicts: &[Verdict]) -> String {
    verdicts.iter().map(|v| v.letter()).collect()
}

/// The verdicts of a [`code`]; `None` if a letter is not a verdict's or
/// the length is not that of [`STATEMENTS`].
pub fn decode(code: &str) -> Option<Vec<Verdict>> {
    let v: Option<Vec<Verdict>> = code.chars().map(Verdict::from_letter).collect();
    v.filter(|v| v.len() == STATEMENTS.len())
}

/// The index of statement `id` in [`STATEMENTS`].
pub fn index(id: &str) -> Option<usize> {
    STATEMENTS.iter().position(|s| s.id == id)
}

/// The verdicts as a Markdown table: number, the paper's words, verdict.
pub fn table(verdicts: &[Verdict]) -> String {
    let mut s = String::from("| # | paper | verdict |\n| --- | --- | --- |\n");
    for (st, v) in STATEMENTS.iter().zip(verdicts) {
        s.push_str(&format!("| {} | {} | {} |\n", st.id, st.text, v.as_str()));
    }
    s
}

// ------------------------------------------------------------ measurements

/// The drop after a local maximum of q that makes it the first peak (as in
/// the figures and the numbers).
const PEAK_DROP: f64 = 0.03;

/// The first peak of q.
fn peak(run: &Run) -> Option<Point> {
    let h = run.points();
    first_peak(h, PEAK_DROP).map(|i| h[i])
}

/// The largest q.
fn q_max(run: &Run) -> f64 {
    run.points().iter().map(|p| p.q).fold(0.0, f64::max)
}

/// The last step (a zero point for an empty run).
fn last(run: &Run) -> Point {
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
fn at(run: &Run, e1: f64, f: impl Fn(&Point) -> f64) -> f64 {
    run.loading.at(e1, f)
}

/// The gain of a field from ε1 = `from` to `to`.
fn gain(run: &Run, from: f64, to: f64, f: impl Fn(&Point) -> f64 + Copy) -> f64 {
    at(run, to, f) - at(run, from, f)
}

/// The failure ratio of one mode.
fn ratio_of(mode: FailureMode) -> impl Fn(&Point) -> f64 + Copy {
    move |p: &Point| p.failed(mode)
}

/// ε1 of the first failure of `mode` (of bond `contact`, if given).
fn onset(run: &Run, mode: FailureMode, contact: Option<u8>) -> Option<f64> {
    run.loading.first_failure(mode, contact)
}

/// The first failure of bond `contact`, any mode.
fn first_of(run: &Run, contact: u8) -> Option<&Failure> {
    run.loading
        .failures
        .iter()
        .filter(|f| f.contact == contact)
        .min_by(|a, b| a.e1.total_cmp(&b.e1))
}

/// The failures of the paper's cell `theta`, in order.
fn sequence(run: &Run, theta: f64) -> Vec<&Failure> {
    run.loading.chronology(run.orientation(theta))
}

/// The domain key of the paper's cell `theta`.
fn domain_of(run: &Run, theta: f64) -> &'static str {
    domain(&sequence(run, theta)).key
}

/// Whether some orientation of the fabric has the domain `key`.
fn has_domain(run: &Run, key: &str) -> bool {
    let n = run.scene.fabric.directions;
    let step = 180.0 / n as f64;
    (0..n).any(|i| domain(&run.loading.chronology(i as f64 * step)).key == key)
}

/// The states of the paper's tracked cell `theta` while it carries stress.
fn alive(run: &Run, theta: f64) -> Vec<CellPoint> {
    run.loading
        .cell(run.orientation(theta))
        .iter()
        .take_while(|c| !c.collapsed)
        .copied()
        .collect()
}

/// ε1 at which `f` first holds on the states of a cell.
fn when(cell: &[CellPoint], f: impl Fn(&CellPoint) -> bool) -> Option<f64> {
    cell.iter().find(|c| f(c)).map(|c| c.e1)
}

/// B: the highest failure-rate peak (windows of [`RATE_WINDOW`]).
fn point_b(run: &Run) -> f64 {
    failure_rate_peaks(run.points()).highest.0
}

/// q at the end of each proportional path, λ = −0.8, −1, −1.2.
fn lambda_ends(r: &Runs) -> [f64; 3] {
    r.lambdas.each_ref().map(|(_, run)| last(run).q)
}

/// The drop of q from its largest value to the end of the run (relative).
fn drop_to_end(run: &Run) -> f64 {
    let m = q_max(run);
    if m > 0.0 {
        (m - last(run).q) / m
    } else {
        0.0
    }
}

// ---------------------------------------------------------- Figs. 9 and 10

/// 9.1: the bonded first peak comes early (ε1 < 2 %) and lies 20 % above
/// the unbonded curve's peak. Partly: it lies above the unbonded q at the
/// same strain only.
fn s9_1(r: &Runs) -> Verdict {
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
fn s9_2(r: &Runs) -> Verdict {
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
fn early_contraction(run: &Run) -> f64 {
    run.points()
        .iter()
        .filter(|p| p.e1 <= 1.5)
        .map(|p| p.ev)
        .fold(0.0, f64::max)
}

/// 9.3: up to ε1 = 1.5 % the bonded specimen contracts at least 1.5 times
/// as much as the unbonded one (and by more than 0.1 %). Partly: more,
/// but not that much.
fn s9_3(r: &Runs) -> Verdict {
    let (b, u) = (early_contraction(&r.bonded), early_contraction(&r.unbonded));
    Verdict::grade(b > 0.1 && b > 1.5 * u, b > u)
}

/// The second peak of a curve: after the first peak, q rises by 8 % above
/// its trough over 0.5 % of ε1 at least (a hardening, not a wiggle of a
/// falling curve); the indices of the trough and of the peak.
fn second_rise(h: &[Point]) -> Option<(usize, usize)> {
    let i = first_peak(h, PEAK_DROP)?;
    match second_peak(h, i) {
        (tr, Some(j)) if h[j].q >= 1.08 * h[tr].q && h[j].e1 - h[tr].e1 >= 0.5 => Some((tr, j)),
        _ => None,
    }
}

/// 9.4: after the first peak q hardens again to a second peak
/// ([`second_rise`]), and falls after it (the end 3 % below it). Partly:
/// it hardens again, but to the end of the test.
fn s9_4(r: &Runs) -> Verdict {
    let b = r.bonded.points();
    match second_rise(b) {
        Some((_, j)) => Verdict::grade(last(&r.bonded).q < 0.97 * b[j].q, true),
        None => Verdict::No,
    }
}

/// 9.5: the first peak comes with a burst of bond failures: the failure
/// ratio gains 5 % between 0.02 % before and 0.05 % after it. Partly: 2 %
/// within 0.2 % after it.
fn s9_5(r: &Runs) -> Verdict {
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
fn s9_6(r: &Runs) -> Verdict {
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
fn s9_7(r: &Runs) -> Verdict {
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
fn peak_q(run: &Run) -> f64 {
    peak(run).map_or(0.0, |p| p.q)
}

/// 10.1: `Rs` = 800 kN raises the first peak by 5 %. Partly: by 1 %.
fn s10_1(r: &Runs) -> Verdict {
    let (b, s) = (peak_q(&r.bonded), peak_q(&r.rs800));
    Verdict::grade(b > 0.0 && s > 1.05 * b, b > 0.0 && s > 1.01 * b)
}

/// Whether some cell fails bond 1 in shear and then (or with it) bond 2
/// in traction: a shear failure that changes the stiffness of a cell
/// whose bond 2 then fails in traction.
fn shear_then_traction_in_one_cell(run: &Run) -> bool {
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
fn s10_2(r: &Runs) -> Verdict {
    let b = &r.bonded;
    let first = matches!(
        (onset(b, Shear, None), onset(b, Traction, None)),
        (Some(s), Some(t)) if s < t - 1e-9
    );
    Verdict::grade(first && shear_then_traction_in_one_cell(b), first)
}

/// 10.3: `Rs` = 800 kN delays the first shear and the first traction
/// failure by 0.05 % of ε1 each. Partly: one of them.
fn s10_3(r: &Runs) -> Verdict {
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
fn untestable(_: &Runs) -> Verdict {
    Verdict::Untestable
}

/// 10.5, as read: at the end of the test the `Rnc = Rnt` = 800 kN curve is
/// within 5 % of the unbonded one, and closer to it than the 500 kN curve
/// by 1 % of q at least. Partly: within 5 %, but not closer (the reading
/// "it too ends as an unbonded specimen").
fn s10_5(r: &Runs) -> Verdict {
    let u = last(&r.unbonded).q;
    let d800 = (last(&r.rn800).q / u - 1.0).abs();
    let d500 = (last(&r.bonded).q / u - 1.0).abs();
    Verdict::grade(d800 <= 0.05 && d800 < d500 - 0.01, d800 <= 0.05)
}

/// 10.6: both `Rs` = 800 kN and `Rnc = Rnt` = 800 kN raise the first peak
/// by 5 %. Partly: one of them.
fn s10_6(r: &Runs) -> Verdict {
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
fn early_dip(run: &Run) -> bool {
    let h = run.points();
    first_peak(h, PEAK_DROP).is_some_and(|i| h[i].q < 0.98 * q_max(run))
}

/// 11.1: on λ = −0.8, q ends at its largest value without an early peak.
/// Partly: it ends at its largest value after an early peak and dip.
fn s11_1(r: &Runs) -> Verdict {
    let run = &r.lambdas[0].1;
    let ends_max = last(run).q >= 0.99 * q_max(run);
    Verdict::grade(ends_max && !early_dip(run), ends_max)
}

/// 11.2: on λ = −1, q reaches a plateau (its second half changes by less
/// than 10 % of its largest value, and it ends within 10 % of it) without
/// an early peak. Partly: a plateau after an early peak and dip.
fn s11_2(r: &Runs) -> Verdict {
    let run = &r.lambdas[1].1;
    let plateau = curve_shape(run.points()) == "plateau" && last(run).q >= 0.9 * q_max(run);
    Verdict::grade(plateau && !early_dip(run), plateau)
}

/// 11.3: on λ = −1.2, q peaks and falls to under a fifth of its peak, and
/// most cells have collapsed (less than half of the weight carries
/// stress). Partly: the peak and the fall only.
fn s11_3(r: &Runs) -> Verdict {
    let run = &r.lambdas[2].1;
    let falls = curve_shape(run.points()) == "peak then decrease";
    let e = last(run);
    Verdict::grade(falls && e.q < 0.2 * q_max(run) && e.active < 0.5, falls)
}

/// 11.4: q at the end orders the paths, 5 % apart at least: λ = −0.8
/// above −1 above −1.2.
fn s11_4(r: &Runs) -> Verdict {
    let [a, b, c] = lambda_ends(r);
    Verdict::grade(a > 1.05 * b && b > 1.05 * c && b > 0.0, false)
}

/// The first bond-2 compression and traction failures of a path.
fn bond2_onsets(run: &Run) -> (Option<f64>, Option<f64>) {
    (
        onset(run, Compression, Some(2)),
        onset(run, Traction, Some(2)),
    )
}

/// 12.1: on every path the first bond-2 failure in compression comes
/// before the first in traction. Partly: on some paths.
fn s12_1(r: &Runs) -> Verdict {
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
fn s12_2(r: &Runs) -> Verdict {
    let [a, b, c] = r.lambdas.each_ref().map(|(_, run)| {
        let t = bond2_onsets(run).1;
        run.loading.count_failures(Compression, t)
    });
    Verdict::grade(a > b && b > c, a > b && a > c)
}

/// 12.3: on every path bonds 2 then fail in traction, the first of them in
/// a cell on the lateral side (|θ − 90°| ≤ 45°). Partly: on some paths.
fn s12_3(r: &Runs) -> Verdict {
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
fn s13_1(r: &Runs) -> Verdict {
    let b = r.bonded.points();
    let (Some(p), Some(rp)) = (peak(&r.bonded), peak_rate(&rate(b, 1e-9, |x| x.ratio))) else {
        return Verdict::No;
    };
    let d = (rp.mid() - p.e1).abs();
    Verdict::grade(d <= 0.1, d <= 0.3)
}

/// 13.2: between 0.1 % and 0.3 % of ε1 after B the failure rate stays
/// under half of B's. Partly: under 80 %.
fn s13_2(r: &Runs) -> Verdict {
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
fn s13_3(r: &Runs) -> Verdict {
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
fn burst(run: &Run, p: &Point) -> (f64, f64, f64) {
    let g = |m: FailureMode| gain(run, p.e1, p.e1 + 0.2, ratio_of(m));
    (g(Compression), g(Traction), g(Shear))
}

/// Whether traction is the largest mode of the burst after the first peak
/// (at least 2 % of the bonds).
fn traction_leads(run: &Run, p: &Point) -> bool {
    let (c, t, s) = burst(run, p);
    t >= 0.02 && t >= s && t >= c
}

/// 13.4: B is within 0.1 % of ε1 of the first stress peak, and traction is
/// the largest mode of the failures in the 0.2 % after it. Partly: B at
/// the peak, with traction failures following but not the largest mode.
fn s13_4(r: &Runs) -> Verdict {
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
fn s13_5(r: &Runs) -> Verdict {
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
fn s14_1(r: &Runs) -> Verdict {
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
fn s14_2(r: &Runs) -> Verdict {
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
fn s14_3(r: &Runs) -> Verdict {
    let b = &r.bonded;
    let Some(p) = peak(b) else {
        return Verdict::No;
    };
    let (_, t, _) = burst(b, &p);
    Verdict::grade(traction_leads(b, &p), t >= 0.02)
}

/// 15.1: εv contracts by 0.2 % before B, and |dεv/dε1| at B is three times
/// its median before. Partly: one of the two.
fn s15_1(r: &Runs) -> Verdict {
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
fn compression_then_extension(h: &[Point], f: impl Fn(&Point) -> f64) -> bool {
    let first = h.iter().map(&f).find(|v| v.abs() > 1e-4);
    first.is_some_and(|v| v > 0.0) && h.iter().any(|p| f(p) < 0.0)
}

/// 15.2: ε2 (from the end of the consolidation) is compressive first, then
/// extension. Partly: only the total ε2 (with the consolidation) is.
fn s15_2(r: &Runs) -> Verdict {
    let h = r.bonded.points();
    Verdict::grade(
        compression_then_extension(h, |p| p.e2),
        compression_then_extension(h, |p| p.e2_total),
    )
}

/// 15.3: some cells go from compression to traction: bonds 2 fail in
/// traction. Partly: a tracked cell's `Fn2` turns to traction without
/// failing.
fn s15_3(r: &Runs) -> Verdict {
    let b = &r.bonded;
    let failed = onset(b, Traction, Some(2)).is_some();
    let turns = b.loading.cells.iter().any(|c| {
        c.points.first().is_some_and(|p| p.fn2 > 0.0) && c.points.iter().any(|p| p.fn2 < 0.0)
    });
    Verdict::grade(failed, turns)
}

/// 15.4: |dε2/dε1| at B is five times its median before. Partly: twice.
fn s15_4(r: &Runs) -> Verdict {
    let b = &r.bonded;
    let (j, m) = jump(b.points(), point_b(b), |p| p.e2);
    Verdict::grade(j > 5.0 * m, j > 2.0 * m)
}

// ------------------------------------------------------------------ Fig. 16

/// 16.1: the first failure of bond 2 and the first of bond 1 are both in
/// compression. Partly: one of them.
fn s16_1(r: &Runs) -> Verdict {
    let c = |k: u8| first_of(&r.bonded, k).is_some_and(|f| f.mode == Compression);
    Verdict::of_parts([c(1), c(2)].iter().filter(|&&x| x).count(), 2)
}

/// 16.2: bonds 2 fail in traction after the first bond-2 compression
/// failure. Partly: in traction, without compression failures before.
fn s16_2(r: &Runs) -> Verdict {
    let b = &r.bonded;
    let t = onset(b, Traction, Some(2));
    let c = onset(b, Compression, Some(2));
    Verdict::grade(matches!((c, t), (Some(c), Some(t)) if c < t), t.is_some())
}

/// 16.3: the first shear failure comes before the first traction failure.
/// Partly: in the same step.
fn s16_3(r: &Runs) -> Verdict {
    match (
        onset(&r.bonded, Shear, None),
        onset(&r.bonded, Traction, None),
    ) {
        (Some(s), Some(t)) => Verdict::grade(s < t - 1e-9, (s - t).abs() <= 1e-9),
        _ => Verdict::No,
    }
}

/// 16.4: domain A: some cells fail bond 1 in shear and bond 2 in traction.
/// Partly: cells fail bond 2 in traction only, and bond 1 fails in shear
/// in other cells.
fn s16_4(r: &Runs) -> Verdict {
    let b = &r.bonded;
    Verdict::grade(
        has_domain(b, "A"),
        has_domain(b, "A'") && onset(b, Shear, Some(1)).is_some(),
    )
}

/// 16.5: domain C: some cells fail both bonds in compression.
fn s16_5(r: &Runs) -> Verdict {
    Verdict::grade(has_domain(&r.bonded, "C"), false)
}

/// 16.6: domain B: some cells fail bond 1 in compression, then bond 2 in
/// traction.
fn s16_6(r: &Runs) -> Verdict {
    Verdict::grade(has_domain(&r.bonded, "B"), false)
}

// ------------------------------------------------------------------ Fig. 17

/// 17.1: the cell 45° is in domain C. Partly: one of its bonds fails in
/// compression.
fn s17_1(r: &Runs) -> Verdict {
    let b = &r.bonded;
    Verdict::grade(
        domain_of(b, 45.0) == "C",
        sequence(b, 45.0).iter().any(|f| f.mode == Compression),
    )
}

/// 17.2: the cells 47°, 49° and 53° are in domain B. Partly: some of them.
fn s17_2(r: &Runs) -> Verdict {
    let n = [47.0, 49.0, 53.0]
        .iter()
        .filter(|&&t| domain_of(&r.bonded, t) == "B")
        .count();
    Verdict::of_parts(n, 3)
}

/// 17.3: the cells 55° and 71° fail bond 2 in traction, with or without a
/// bond-1 shear failure (domain A, or A without the shear). Partly: one of
/// them.
fn s17_3(r: &Runs) -> Verdict {
    let n = [55.0, 71.0]
        .iter()
        .filter(|&&t| matches!(domain_of(&r.bonded, t), "A" | "A'"))
        .count();
    Verdict::of_parts(n, 2)
}

// ----------------------------------------------------------- Figs. 18–21

/// Whether a cell starts in compression along and across its axis, and
/// both meso-strains increase from there before the first peak; `None`
/// for no state. The second value: it starts in compression.
fn contracts_first(run: &Run, theta: f64) -> Option<(bool, bool)> {
    let cell = alive(run, theta);
    let c0 = cell.first()?;
    let start = c0.eps_n > 0.0 && c0.eps_t > 0.0;
    let e = peak(run).map_or(0.0, |p| p.e1);
    let before: Vec<&CellPoint> = cell.iter().filter(|c| c.e1 <= e).collect();
    let up = |f: fn(&CellPoint) -> f64| before.iter().any(|c| f(c) > f(c0) + 1e-6);
    Some((start && up(|c| c.eps_n) && up(|c| c.eps_t), start))
}

/// 18.1: the cell 53.5° starts with εn, εt > 0 and both increase before
/// the first peak. Partly: it starts in compression only.
fn s18_1(r: &Runs) -> Verdict {
    match contracts_first(&r.bonded, 53.5) {
        Some((up, start)) => Verdict::grade(up, start),
        None => Verdict::No,
    }
}

/// 18.2: εn of the cell 53.5° turns to extension within 0.5 % of ε1 after
/// B, while εt is still compressive. Partly: later, εt still compressive.
fn s18_2(r: &Runs) -> Verdict {
    let b = &r.bonded;
    let cell = alive(b, 53.5);
    let Some(c) = cell.iter().find(|c| c.eps_n < 0.0) else {
        return Verdict::No;
    };
    let e = point_b(b);
    let t = c.eps_t > 0.0;
    Verdict::grade(t && c.e1 > e && c.e1 <= e + 0.5, t)
}

/// 19.1: `Fn1` and `Fn2` of the cell 53.5° are compressive at the start.
fn s19_1(r: &Runs) -> Verdict {
    let cell = alive(&r.bonded, 53.5);
    Verdict::grade(
        cell.first().is_some_and(|c| c.fn1 > 0.0 && c.fn2 > 0.0),
        false,
    )
}

/// 19.2: `Fn2` of the cell 53.5° turns to traction within 0.3 % of ε1 of
/// εn turning to extension. Partly: `Fn2` turns to traction, apart from
/// εn.
fn s19_2(r: &Runs) -> Verdict {
    let cell = alive(&r.bonded, 53.5);
    let f = when(&cell, |c| c.fn2 < 0.0);
    let e = when(&cell, |c| c.eps_n < 0.0);
    Verdict::grade(
        matches!((f, e), (Some(f), Some(e)) if (f - e).abs() <= 0.3),
        f.is_some(),
    )
}

/// 19.3: `Fn1` of the cell 53.5° stays compressive while the cell carries
/// stress.
fn s19_3(r: &Runs) -> Verdict {
    let cell = alive(&r.bonded, 53.5);
    Verdict::grade(!cell.is_empty() && cell.iter().all(|c| c.fn1 > 0.0), false)
}

/// Whether bond 1 of the paper's cell `theta` fails in compression.
fn bond1_compression(run: &Run, theta: f64) -> bool {
    sequence(run, theta)
        .iter()
        .any(|f| f.contact == 1 && f.mode == Compression)
}

/// 19.4: bond 1 of the cell 53.5° fails in compression.
fn s19_4(r: &Runs) -> Verdict {
    Verdict::grade(bond1_compression(&r.bonded, 53.5), false)
}

/// 19.5: after bond 1 of the cell 53.5° fails in compression, contact 1
/// slides on the Coulomb line. Partly: bond 1 fails in compression, and
/// contact 1 never slides.
fn s19_5(r: &Runs) -> Verdict {
    let b = &r.bonded;
    let broken = bond1_compression(b, 53.5);
    let slides = alive(b, 53.5)
        .iter()
        .any(|c| c.contact1 == ContactLabel::Sliding);
    Verdict::grade(broken && slides, broken)
}

/// 19.6: bond 2 of the cell 53.5° fails in traction and the cell collapses
/// within 0.05 % of ε1. Partly: bond 2 fails in traction, the cell does
/// not collapse.
fn s19_6(r: &Runs) -> Verdict {
    let b = &r.bonded;
    let t = sequence(b, 53.5)
        .iter()
        .find(|f| f.contact == 2 && f.mode == Traction)
        .map(|f| f.e1);
    let collapse = b
        .loading
        .cell(b.orientation(53.5))
        .iter()
        .find(|c| c.collapsed)
        .map(|c| c.e1);
    Verdict::grade(
        matches!((t, collapse), (Some(t), Some(c)) if c <= t + 0.05),
        t.is_some(),
    )
}

/// 20.1: the cell 49° starts with εn, εt > 0 and both increase before the
/// first peak. Partly: it starts in compression only.
fn s20_1(r: &Runs) -> Verdict {
    match contracts_first(&r.bonded, 49.0) {
        Some((up, start)) => Verdict::grade(up, start),
        None => Verdict::No,
    }
}

/// 20.2: εn of the cell 49° reaches extension while the cell carries
/// stress. Partly: it decreases (its last value is below its largest).
fn s20_2(r: &Runs) -> Verdict {
    let cell = alive(&r.bonded, 49.0);
    let top = cell.iter().map(|c| c.eps_n).fold(f64::MIN, f64::max);
    Verdict::grade(
        cell.iter().any(|c| c.eps_n < 0.0),
        cell.last().is_some_and(|c| c.eps_n < top - 1e-6),
    )
}

/// 21.1: the first failure of the cell 49° is bond 1 in compression.
/// Partly: bond 1 fails in compression after another failure.
fn s21_1(r: &Runs) -> Verdict {
    let b = &r.bonded;
    let first = sequence(b, 49.0)
        .first()
        .is_some_and(|f| f.contact == 1 && f.mode == Compression);
    Verdict::grade(first, bond1_compression(b, 49.0))
}

/// 21.2: `Fn2` of the cell 49° goes from compression to traction, and bond
/// 2 fails in traction. Partly: `Fn2` turns to traction without failing.
fn s21_2(r: &Runs) -> Verdict {
    let b = &r.bonded;
    let cell = alive(b, 49.0);
    let turns = cell.first().is_some_and(|c| c.fn2 > 0.0) && cell.iter().any(|c| c.fn2 < 0.0);
    let fails = sequence(b, 49.0)
        .iter()
        .any(|f| f.contact == 2 && f.mode == Traction);
    Verdict::grade(turns && fails, turns)
}

/// A statement about the specimen.
const fn specimen(id: &'static str, text: &'static str, check: fn(&Runs) -> Verdict) -> Statement {
    Statement {
        id,
        scale: Scale::Specimen,
        text,
        check,
    }
}

/// A statement about the cells.
const fn cells(id: &'static str, text: &'static str, check: fn(&Runs) -> Verdict) -> Statement {
    Statement {
        id,
        scale: Scale::Cells,
        text,
        check,
    }
}

/// Every statement of `docs/paper.md`, in its order.
pub const STATEMENTS: [Statement; 53] = [
    specimen("9.1", "a higher stress peak occurs for the cemented specimen", s9_1),
    specimen("9.2", "followed by a more pronounced softening behavior", s9_2),
    specimen("9.3", "larger contractancy develops at small strains for the cemented specimen", s9_3),
    specimen("9.4", "the deviatoric stress curve exhibits two peaks", s9_4),
    specimen("9.5", "the first stress peak stems from an intense bond failure activity", s9_5),
    specimen("9.6", "some H-cells were in traction regime at failure … contact opening … stress decrease", s9_6),
    specimen("9.7", "the specimen evolves as the unbonded specimen: a second stress peak … softening", s9_7),
    specimen("10.1", "the increase in shear strength leads to an increase in the first peak stress", s10_1),
    specimen("10.2", "the failure of bond in shear occurs first, and affects … traction … change of stiffness", s10_2),
    specimen("10.3", "the increase in shear strength delays the bond failure in shear, and … in traction", s10_3),
    specimen("10.4", "the traction and compression strengths mainly affect the loading sequence …", untestable),
    specimen("10.5", "the increase in the traction strength makes the bonded specimen convert into an unbonded specimen", s10_5),
    specimen("10.6", "the increasing bond strength contributes to an increase in this peak stress", s10_6),
    specimen("11.1", "λ = −0.8: the deviatoric stress increases continuously", s11_1),
    specimen("11.2", "λ = −1: the deviatoric stress increases until it reaches a plateau", s11_2),
    specimen("11.3", "λ = −1.2: increases at first and then decreases … static liquefaction", s11_3),
    specimen("11.4", "the ordering of the three paths", s11_4),
    specimen("12.1", "the bonds fail in compression regime first, whatever the volumetric strain regime", s12_1),
    specimen("12.2", "this is all the more noticeable when the volumetric strain regime is contractant", s12_2),
    specimen("12.3", "then, the contacts behaving in a traction regime fail", s12_3),
    specimen("13.1", "the peak of the bond failure rate coincides with the peak stress", s13_1),
    specimen("13.2", "… and is followed by a sharp, subsequent decrease", s13_2),
    specimen("13.3", "the first peak (point A) corresponds to … compressive failure … no important effect", s13_3),
    specimen("13.4", "point B … nearly corresponds to the peak stress … tensile failure … massively", s13_4),
    specimen("13.5", "as the bonds break in traction … H-cells vanish … a noticeable softening", s13_5),
    specimen("14.1", "the bond failure ratio increases with two different regimes", s14_1),
    specimen("14.2", "A–B: compressive failure regime; B–D: shear and traction failure regime", s14_2),
    specimen("14.3", "Fig. 14b: the tensile failures take place massively at B", s14_3),
    specimen("15.1", "a strong contractancy followed with a quick volume change … massive bond failure", s15_1),
    specimen("15.2", "the lateral strain ε2 is first in compression and then gradually evolves into extension", s15_2),
    specimen("15.3", "a transition along some H-cell directions from a compression regime to a traction regime", s15_3),
    specimen("15.4", "the subsequent contact opening results in a sharp increase in the lateral strain", s15_4),
    cells("16.1", "whatever the bond category, the bonds break in compression regime first", s16_1),
    cells("16.2", "then, the bonds 2 break in a traction regime", s16_2),
    cells("16.3", "bonds start failing in shear and in traction (in that order)", s16_3),
    cells("16.4", "domain A: failure of bond 1 in shear and failure of bond 2 in traction", s16_4),
    cells("16.5", "domain C: both bond 1 and bond 2 experience failure in a compression regime", s16_5),
    cells("16.6", "domain B: failure of bond 1 in compression … making bond 2 break earlier in traction", s16_6),
    cells("17.1", "45°: the failure of bonds in compression as shown in the domain C", s17_1),
    cells("17.2", "47°, 49°, 53°: bond 1 in compression first and then bond 2 in traction (domain B)", s17_2),
    cells("17.3", "55°, 71°: dominated by the failure of bond 2 in a traction regime (domain A)", s17_3),
    cells("18.1", "53.5°: the H-cell is in compression first, whatever the meso-strain", s18_1),
    cells("18.2", "53.5°: εn goes from compression to extension, while εt is still in compression", s18_2),
    cells("19.1", "53.5°: the normal contact forces (Fn1, Fn2) are in compression first", s19_1),
    cells("19.2", "53.5°: εn takes negative values … Fn2 becomes a traction force", s19_2),
    cells("19.3", "53.5°: the normal contact force Fn1 remains in compression", s19_3),
    cells("19.4", "53.5°: Fn1 reaches the compression strength limit, causing the failure of bond 1", s19_4),
    cells("19.5", "53.5°: the residual contact law is activated and Ft1 reaches the Mohr-Coulomb limit", s19_5),
    cells("19.6", "53.5°: the H-cell meso-stress vanishes once the bond 2 brakes in traction", s19_6),
    cells("20.1", "49°: the H-cell is in contraction first along both axial and lateral directions", s20_1),
    cells("20.2", "49°: εn gradually decreases and reaches an extension regime", s20_2),
    cells("21.1", "49°: Fn1 reaches first the compression strength limit, making bond 1 fail", s21_1),
    cells("21.2", "49°: Fn2 evolves from compression to traction until the bond fails", s21_2),
];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_statements_are_those_of_docs_paper_md_in_order() {
        let ids: Vec<&str> = STATEMENTS.iter().map(|s| s.id).collect();
        let mut expected = Vec::new();
        for (fig, n) in [
            (9, 7),
            (10, 6),
            (11, 4),
            (12, 3),
            (13, 5),
            (14, 3),
            (15, 4),
            (16, 6),
            (17, 3),
            (18, 2),
            (19, 6),
            (20, 2),
            (21, 2),
        ] {
            for i in 1..=n {
                expected.push(format!("{fig}.{i}"));
            }
        }
        assert_eq!(ids, expected);
        let cells = STATEMENTS
            .iter()
            .filter(|s| s.scale == Scale::Cells)
            .count();
        assert_eq!(cells, 21);
        assert_eq!(index("16.5"), Some(36));
    }

    #[test]
    fn verdicts_round_trip_through_their_code() {
        let v: Vec<Verdict> = (0..53).map(|i| Verdict::ALL[i % 4]).collect();
        let c = code(&v);
        assert_eq!(c.len(), 53);
        assert_eq!(decode(&c), Some(v.clone()));
        assert_eq!(decode("yy"), None);
        assert_eq!(decode(&c.replace('y', "x")), None);
        assert_eq!(
            Tally::of(&v),
            Tally {
                yes: 14,
                partly: 13,
                no: 13,
                untestable: 13
            }
        );
        assert_eq!(Verdict::of_parts(2, 2), Verdict::Yes);
        assert_eq!(Verdict::of_parts(1, 2), Verdict::Partly);
        assert_eq!(Verdict::of_parts(0, 3), Verdict::No);
    }
}
