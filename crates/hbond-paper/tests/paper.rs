//! Regression tests of the reproduction of the H-bond paper: every feature
//! of the paper that hbond reproduces (docs/paper.md), asserted on
//! CI-sized versions of the paper scenes (`examples/paper/*.yaml`): fewer
//! directions (90, or 360 where a tracked orientation such as 53.5° is
//! needed) and shorter loadings, at the step size of the paper runs where a
//! feature depends on it. A later change that breaks a reproduced feature
//! fails here.
//!
//! Strains are measured from the end of the consolidation, in %, as in
//! docs/paper.md. The measurements (peaks, onsets, rates, jumps, the
//! chronology of a cell) are those of `hbond_figures::analysis`, the module
//! that also writes the paper's numbers (`docs/paper/numbers.md`). The runs
//! are shared by the tests (computed once each).

use hbond_core::FailureMode;
use hbond_figures::analysis::{
    argmax, failure_rate_peaks, first_peak, jump, peak_rate, rate, CellPoint, Loading, Point,
};
use hbond_io::output::RunResult;
use hbond_io::rows::ContactLabel;
use hbond_io::run::{run_scene, RunOptions};
use hbond_io::scene;
use hbond_paper::search::{self, Grid, Options, ParamSet, Volume};
use hbond_paper::statements::{self, Verdict, STATEMENTS};
use hbond_paper::Runs;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::OnceLock;

// ------------------------------------------------------------------ runs

/// `examples/paper/`.
fn scenes() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../examples/paper")
}

fn scene_path(name: &str) -> PathBuf {
    scenes().join(format!("{name}.yaml"))
}

/// Run the paper scene `name` with `--set`-style overrides.
fn run(name: &str, set: &[(&str, &str)]) -> Run {
    let text = std::fs::read_to_string(scene_path(name)).expect("paper scene");
    let set: Vec<(String, String)> = set
        .iter()
        .map(|(k, v)| (k.to_string(), v.to_string()))
        .collect();
    let scene = scene::from_str_with(&text, &set).expect("valid scene");
    let opts = RunOptions {
        keep_rows: true,
        ..RunOptions::default()
    };
    Run::new(run_scene(&scene, opts).expect("the run completes"))
}

/// A run, and its loading from the end of the consolidation.
struct Run {
    r: RunResult,
    l: Loading,
}

impl Run {
    fn new(r: RunResult) -> Run {
        let l = Loading::after_consolidation(&r.history, &r.failures, &r.cells).expect("a history");
        Run { r, l }
    }

    /// The steps after the consolidation: ε1, ε2, εv in %, q in kPa.
    fn pts(&self) -> &[Point] {
        &self.l.points
    }

    /// ε1 of the first failure of `mode` (of `contact`, if given) [%].
    fn first(&self, mode: FailureMode, contact: Option<u8>) -> Option<f64> {
        self.l.first_failure(mode, contact)
    }

    /// The tracked cell `theta` after the consolidation (forces in kN).
    fn cell(&self, theta: f64) -> &[CellPoint] {
        self.l.cell(theta)
    }
}

/// The biaxial scenes: 90 directions, the paper runs' step (0.01 % of ε1)
/// up to 2 %, then 0.02 % up to 6 % for the long-range features.
const SHORT: [(&str, &str); 3] = [
    ("fabric.directions", "90"),
    ("stages.1.axial_strain", "0.02"),
    ("stages.1.steps", "200"),
];
const LONG: [(&str, &str); 3] = [
    ("fabric.directions", "90"),
    ("stages.1.axial_strain", "0.06"),
    ("stages.1.steps", "300"),
];

fn bonded() -> &'static Run {
    static R: OnceLock<Run> = OnceLock::new();
    R.get_or_init(|| run("biaxial-bonded", &SHORT))
}
fn bonded_long() -> &'static Run {
    static R: OnceLock<Run> = OnceLock::new();
    R.get_or_init(|| run("biaxial-bonded", &LONG))
}
fn unbonded_long() -> &'static Run {
    static R: OnceLock<Run> = OnceLock::new();
    R.get_or_init(|| run("biaxial-unbonded", &LONG))
}
fn rs800() -> &'static Run {
    static R: OnceLock<Run> = OnceLock::new();
    R.get_or_init(|| run("biaxial-rs800", &SHORT))
}
fn rn800() -> &'static Run {
    static R: OnceLock<Run> = OnceLock::new();
    R.get_or_init(|| run("biaxial-rn800", &SHORT))
}
/// The tracked cells need the paper's 360 directions (53.5° is one of them).
fn tracked() -> &'static Run {
    static R: OnceLock<Run> = OnceLock::new();
    R.get_or_init(|| {
        run(
            "biaxial-bonded",
            &[("stages.1.axial_strain", "0.03"), ("stages.1.steps", "300")],
        )
    })
}
fn lambda(l: &str) -> Run {
    run(
        &format!("proportional-lambda-{l}"),
        &[("fabric.directions", "90"), ("stages.1.steps", "250")],
    )
}
fn lambdas() -> &'static [Run; 3] {
    static R: OnceLock<[Run; 3]> = OnceLock::new();
    R.get_or_init(|| [lambda("0.8"), lambda("1.0"), lambda("1.2")])
}

// -------------------------------------------------------------- analysis

/// The first peak of q: the first local maximum followed by a fall of more
/// than 3 % before q rises above it again (as in the paper's numbers).
const PEAK_DROP: f64 = 0.03;

/// ε1 of the largest per-step failure rate (at the end of its step).
fn rate_peak(h: &[Point]) -> f64 {
    peak_rate(&rate(h, 0.0, |p| p.ratio)).expect("rates").to
}

/// Indices of the failure ratios by mode in [`Point::failed`].
const C: usize = 0;
const T: usize = 1;
const S: usize = 2;

// ------------------------------------------------------------ Fig. 9, 10

/// Fig. 9: "a higher stress peak occurs for the cemented specimen".
#[test]
fn first_peak_of_the_bonded_curve_exceeds_the_unbonded_q_at_the_same_strain() {
    let b = bonded_long().pts();
    let u = unbonded_long().pts();
    let fp = first_peak(b, PEAK_DROP).expect("a first peak");
    let qu = unbonded_long().l.at(b[fp].e1, |p| p.q);
    assert!(
        b[fp].q > 1.5 * qu,
        "first peak {:.0} kPa at {:.2} %, unbonded {qu:.0} kPa",
        b[fp].q,
        b[fp].e1
    );
    // It is also above the unbonded peak.
    let up = argmax(u, |p| p.q).expect("points");
    assert!(
        b[fp].q > 1.5 * u[up].q,
        "first peak {:.0}, unbonded peak {:.0}",
        b[fp].q,
        u[up].q
    );
}

/// Fig. 9: "followed by a more pronounced softening behavior".
#[test]
fn bonded_softening_after_the_first_peak_is_stronger_than_the_unbonded() {
    let b = bonded_long().pts();
    let u = unbonded_long().pts();
    let fp = first_peak(b, PEAK_DROP).expect("a first peak");
    let trough = b[fp..].iter().map(|p| p.q).fold(f64::INFINITY, f64::min);
    let up = argmax(u, |p| p.q).expect("points");
    let u_drop = (u[up].q - u[u.len() - 1].q) / u[up].q;
    let b_drop = (b[fp].q - trough) / b[fp].q;
    assert!(
        b_drop > 0.35 && b_drop > 3.0 * u_drop,
        "bonded drop {b_drop:.2}, unbonded drop {u_drop:.2}"
    );
    // And the bonded softening is fast: the trough within 1 % of ε1.
    let t = b
        .iter()
        .position(|p| p.e1 > b[fp].e1 && p.q <= trough + 1e-9)
        .expect("trough");
    assert!(b[t].e1 - b[fp].e1 < 1.0, "trough at {:.2} %", b[t].e1);
}

/// Fig. 9: two peaks; "when most of the bonds have broken, the specimen
/// evolves as the unbonded specimen: a second stress peak is reached,
/// followed by a softening regime".
#[test]
fn bonded_curve_has_a_second_peak_and_rejoins_the_unbonded_curve() {
    let b = bonded_long().pts();
    let u = unbonded_long().pts();
    let fp = first_peak(b, PEAK_DROP).expect("a first peak");
    let trough = (fp..b.len())
        .filter(|&i| b[i].e1 < 2.0)
        .min_by(|&i, &j| b[i].q.total_cmp(&b[j].q))
        .expect("a trough");
    let p2 = trough + argmax(&b[trough..], |p| p.q).expect("points");
    assert!(
        b[p2].q > 1.08 * b[trough].q,
        "second peak {:.0} over trough {:.0}",
        b[p2].q,
        b[trough].q
    );
    assert!(
        b[p2].e1 > 2.5 && b[p2].e1 < 5.5,
        "second peak at {:.2} %",
        b[p2].e1
    );
    assert!(
        b[b.len() - 1].q < 0.98 * b[p2].q,
        "softening after the second peak"
    );
    assert!(b[p2].q < 0.7 * b[fp].q, "the first peak is the higher one");
    // Within 10 % of the unbonded peak, as the check of 9.7.
    let up = argmax(u, |p| p.q).expect("points");
    assert!(
        (b[p2].q / u[up].q - 1.0).abs() < 0.1,
        "second peak {:.0}, unbonded peak {:.0}",
        b[p2].q,
        u[up].q
    );
    for e in [2.0, 3.0, 5.0] {
        let ratio = bonded_long().l.at(e, |p| p.q) / unbonded_long().l.at(e, |p| p.q);
        assert!(
            (ratio - 1.0).abs() < 0.08,
            "bonded/unbonded q at {e} %: {ratio:.2}"
        );
    }
}

/// Fig. 9: "larger contractancy develops at small strains for the cemented
/// specimen".
#[test]
fn bonded_specimen_contracts_more_at_small_strains() {
    let b = bonded_long().pts();
    let u = unbonded_long().pts();
    let bi = argmax(b, |p| p.ev).expect("points");
    let ui = argmax(u, |p| p.ev).expect("points");
    assert!(
        b[bi].ev > 2.0 * u[ui].ev,
        "max contraction {:.2} % against {:.2} %",
        b[bi].ev,
        u[ui].ev
    );
    assert!(b[bi].e1 < 1.0, "at small strain ({:.2} %)", b[bi].e1);
}

/// Fig. 10a: "the increase in shear strength leads to an increase in the
/// first peak stress"; the shear failures come first and precede the
/// traction failures, and both are delayed.
#[test]
fn higher_shear_strength_raises_the_first_peak_and_delays_shear_and_traction() {
    let b = bonded();
    let s = rs800();
    let (hb, hs) = (b.pts(), s.pts());
    let peak = |h: &[Point]| h[first_peak(h, PEAK_DROP).expect("a first peak")];
    let (pb, ps) = (peak(hb), peak(hs));
    assert!(
        ps.q > 1.08 * pb.q,
        "Rs 800: {:.0} kPa, Rs 600: {:.0} kPa",
        ps.q,
        pb.q
    );
    let f = |r: &Run, m| r.first(m, None).expect("a failure");
    assert!(
        f(b, FailureMode::Shear) < f(b, FailureMode::Traction),
        "shear before traction"
    );
    assert!(
        f(s, FailureMode::Shear) > f(b, FailureMode::Shear) + 0.1,
        "Rs delays the shear failures"
    );
    assert!(
        f(s, FailureMode::Traction) > f(b, FailureMode::Traction) + 0.1,
        "and the traction failures"
    );
}

/// Fig. 10b and §4: "the increasing bond strength contributes to an
/// increase in this peak stress" (Rnc = Rnt = 800 kN).
#[test]
fn higher_normal_strengths_raise_the_first_peak() {
    let (hb, hn) = (bonded().pts(), rn800().pts());
    let peak = |h: &[Point]| h[first_peak(h, PEAK_DROP).expect("a first peak")];
    let (pb, pn) = (peak(hb), peak(hn));
    assert!(
        pn.q > 1.08 * pb.q,
        "Rn 800: {:.0} kPa, Rn 500: {:.0} kPa",
        pn.q,
        pb.q
    );
}

// ------------------------------------------------------------ Figs. 11–12

/// Fig. 11: "for the contractant case the deviatoric stress increases";
/// for λ = −1.2 it "increases at first and then decreases gradually after
/// the peak, corresponding to a static liquefaction process where most of
/// the bonded contacts open".
#[test]
fn contractant_path_ends_at_its_maximum_and_dilatant_path_liquefies() {
    let [l08, l10, l12] = lambdas();
    let h = l08.pts();
    let m = argmax(h, |p| p.q).expect("points");
    assert_eq!(m, h.len() - 1, "λ = −0.8: q is largest at the end");
    let fp = first_peak(h, PEAK_DROP).expect("a first peak");
    assert!(
        h[m].q > 1.5 * h[fp].q,
        "λ = −0.8: {:.0} against the early peak {:.0}",
        h[m].q,
        h[fp].q
    );
    // The ordering of the three paths at the end.
    let end = |r: &Run| r.pts().last().expect("points").q;
    assert!(
        end(l08) > end(l10) && end(l10) > end(l12),
        "q at 5 %: −0.8 > −1 > −1.2"
    );
    let h = l12.pts();
    let m = argmax(h, |p| p.q).expect("points");
    assert!(h[m].e1 < 1.0, "λ = −1.2: peak at {:.2} %", h[m].e1);
    assert!(
        h[h.len() - 1].q < 0.05 * h[m].q,
        "λ = −1.2: q falls to {:.0} kPa",
        h[h.len() - 1].q
    );
    let active = l12.l.end().expect("points").active;
    assert!(
        active < 0.05,
        "λ = −1.2: most cells have collapsed ({active:.2} active)"
    );
}

/// Fig. 12: "the bonds fail in compression regime first, whatever the
/// volumetric strain regime ... all the more noticeable when the volumetric
/// strain regime is contractant".
#[test]
fn bond_2_fails_in_compression_before_traction_on_every_proportional_path() {
    let mut before = Vec::new();
    for r in lambdas() {
        let c = r
            .first(FailureMode::Compression, Some(2))
            .expect("compression failures");
        let t = r
            .first(FailureMode::Traction, Some(2))
            .expect("traction failures");
        assert!(
            c < t,
            "bond 2: compression at {c:.2} %, traction at {t:.2} %"
        );
        before.push(r.l.count_failures(FailureMode::Compression, Some(t)));
    }
    assert!(
        before[0] > before[1] && before[1] > before[2],
        "compression failures before traction: {before:?}"
    );
}

// ------------------------------------------------------------ Figs. 13–15

/// §3.3 (required): the first traction failure comes after the first
/// compression failure.
#[test]
fn first_traction_failure_comes_after_the_first_compression_failure() {
    let b = bonded();
    let c = b
        .first(FailureMode::Compression, None)
        .expect("compression failures");
    let t = b
        .first(FailureMode::Traction, None)
        .expect("traction failures");
    assert!(c < t - 0.2, "compression at {c:.2} %, traction at {t:.2} %");
}

/// Fig. 13 (required): "the peak of the bond failure rate coincides with
/// the peak stress, and is followed by a sharp, subsequent decrease".
#[test]
fn failure_rate_peak_lies_within_0_1_percent_of_the_first_stress_peak() {
    let h = bonded().pts();
    let fp = first_peak(h, PEAK_DROP).expect("a first peak");
    let e = rate_peak(h);
    assert!(
        (e - h[fp].e1).abs() <= 0.1,
        "rate peak at {e:.3} %, stress peak at {:.3} %",
        h[fp].e1
    );
    // The sharp decrease, on the rate over windows of five steps, 0.05 %
    // (90 directions make the per-step rate spiky).
    let step = h[1].e1 - h[0].e1;
    let w = rate(h, 4.5 * step, |p| p.ratio);
    let peak = w.iter().map(|x| x.value).fold(0.0, f64::max);
    let later = w
        .iter()
        .filter(|x| x.to > e + 0.3)
        .map(|x| x.value)
        .fold(0.0, f64::max);
    assert!(
        later < 0.3 * peak,
        "rate {later:.0} 0.3 % after the peak, {peak:.0} at the peak"
    );
}

/// Fig. 13b: a first rate peak (A) of compression failures, with no
/// important effect on the stress–strain curve, before the peak B.
#[test]
fn an_early_burst_of_compression_failures_leaves_q_rising() {
    let h = bonded().pts();
    let fp = first_peak(h, PEAK_DROP).expect("a first peak");
    // The per-step rate, at the end of each step.
    let r: Vec<_> = rate(h, 0.0, |p| p.ratio)
        .into_iter()
        .filter(|x| x.to < 0.5 * h[fp].e1)
        .collect();
    let a = peak_rate(&r).expect("rates");
    let (ea, ra) = (a.to, a.value);
    assert!(ra > 0.0, "failures before half the peak strain");
    let i = h.iter().position(|p| p.e1 >= ea).expect("A");
    assert!(
        h[i].failed[T] + h[i].failed[S] == 0.0 && h[i].failed[C] > 0.0,
        "A is compression only"
    );
    // q keeps rising through A.
    assert!(
        h[i + 5].q > h[i].q && h[i].q > h[i - 5].q,
        "q rises through A at {ea:.2} %"
    );
}

/// Fig. 13b: "two peaks are observed. The first peak (point A) corresponds
/// to the bonds undergoing a compressive failure ... the second peak is
/// observed at point B": before B the failure rate has one peak above a
/// quarter of B's, A, of compression failures only, with q rising through
/// it (reproduced since the search: before it, a second compression peak
/// A′ held q just under its peak). On the paper's 360 directions and step.
#[test]
fn the_failure_rate_has_one_compression_peak_a_before_b() {
    let r = tracked();
    let h = r.pts();
    let peaks = failure_rate_peaks(h);
    assert_eq!(peaks.early.len(), 1, "peaks before B: {:?}", peaks.early);
    let (ea, _) = peaks.early[0];
    let fp = first_peak(h, PEAK_DROP).expect("a first peak");
    assert!(
        ea < h[fp].e1 - 0.1,
        "A at {ea:.2} %, the peak at {:.2} %",
        h[fp].e1
    );
    let at = |e: f64, f: fn(&Point) -> f64| r.l.at(e, f);
    assert!(
        at(ea, |p| p.failed[T] + p.failed[S]) == 0.0 && at(ea, |p| p.failed[C]) > 0.0,
        "A is compression only"
    );
    assert!(
        at(ea + 0.05, |p| p.q) > at(ea, |p| p.q) && at(ea, |p| p.q) > at(ea - 0.05, |p| p.q),
        "q rises through A at {ea:.2} %"
    );
}

/// Fig. 14: "the bond failure ratio increases with two different regimes.
/// The A–B stage corresponds to a compressive bond failure regime, whereas
/// the B–D stage corresponds to a shear and a traction bond failure regime".
#[test]
fn failure_ratio_has_a_compression_regime_then_a_shear_and_traction_regime() {
    let l = &bonded_long().l;
    let h = &l.points;
    let fp = first_peak(h, PEAK_DROP).expect("a first peak");
    let at_b = h[fp].failed;
    assert!(
        at_b[C] > 0.1 && at_b[T] + at_b[S] == 0.0,
        "up to B only compression: {at_b:?}"
    );
    let after = l.at(h[fp].e1 + 0.2, |p| p.failed[T] + p.failed[S]);
    let c_after = l.at(h[fp].e1 + 0.2, |p| p.failed[C]);
    assert!(after > 0.15, "shear and traction after B: {after:.3}");
    // The burst at B has compression failures too (bond 1 of the lateral
    // cells), fewer than half of the shear and traction ones.
    assert!(
        c_after - at_b[C] < 0.5 * after,
        "compression after B: {:.3}, shear and traction {after:.3}",
        c_after - at_b[C]
    );
    // Shear and traction keep increasing to the end, compression does not.
    let end = h[h.len() - 1].failed;
    assert!(end[S] > l.at(h[fp].e1 + 0.2, |p| p.failed[S]) + 0.05);
    assert!(end[T] > l.at(h[fp].e1 + 0.2, |p| p.failed[T]) + 0.03);
}

/// Fig. 15: "a strong contractancy followed with a quick volume change ...
/// due to massive bond failure"; "a sharp increase in the lateral strain".
#[test]
fn volumetric_and_lateral_strains_jump_at_the_failure_rate_peak() {
    let h = bonded().pts();
    let b = rate_peak(h);
    let (j2, m2) = jump(h, b, |p| p.e2);
    assert!(
        j2 > 5.0 * m2,
        "|dε2/dε1| {j2:.2} at B against {m2:.2} before"
    );
    let (jv, mv) = jump(h, b, |p| p.ev);
    assert!(
        jv > 3.0 * mv,
        "|dεv/dε1| {jv:.2} at B against {mv:.2} before"
    );
    // Contraction up to B, dilation right after.
    let ib = h.iter().position(|p| p.e1 >= b).expect("B");
    assert!(h[ib - 2].ev > 0.3 && h[ib + 10].ev < h[ib - 2].ev - 0.05);
}

// ----------------------------------------------------------- Figs. 16–21

/// Fig. 16: "whatever the bond category, the bonds break in compression
/// regime first ... then, the bonds 2 break in a traction regime".
#[test]
fn both_bonds_break_in_compression_first_then_bonds_2_in_traction() {
    let b = bonded();
    let c1 = b
        .first(FailureMode::Compression, Some(1))
        .expect("bond 1 compression");
    let c2 = b
        .first(FailureMode::Compression, Some(2))
        .expect("bond 2 compression");
    let t2 = b
        .first(FailureMode::Traction, Some(2))
        .expect("bond 2 traction");
    let s1 = b.first(FailureMode::Shear, Some(1)).expect("bond 1 shear");
    assert!(
        c2 < t2 && c1 < t2 && c1 <= s1,
        "c1 {c1:.2}, c2 {c2:.2}, s1 {s1:.2}, t2 {t2:.2}"
    );
}

/// Fig. 17, domain A: "the response of H-cells along the directions 55 deg
/// and 71 deg is dominated by the failure of bond 2 in a traction regime"
/// (the lateral cells first).
#[test]
fn cells_55_and_71_degrees_lose_bond_2_in_traction() {
    let r = tracked();
    let c71 = r.l.chronology(71.0);
    let c55 = r.l.chronology(55.0);
    assert_eq!(
        c71.first().map(|f| (f.contact, f.mode)),
        Some((2, FailureMode::Traction)),
        "71°: {c71:?}"
    );
    assert_eq!(
        c55.first().map(|f| (f.contact, f.mode)),
        Some((2, FailureMode::Traction)),
        "55°: {c55:?}"
    );
    assert!(c71[0].e1 < c55[0].e1, "71° before 55°");
}

/// Figs. 18–19 (θ = 53.5°): meso-strains in compression first; after the
/// massive failure εn turns to extension while εt stays in compression;
/// Fn1 and Fn2 in compression first, then Fn2 becomes a traction force
/// while Fn1 stays in compression; the cell vanishes when bond 2 breaks.
#[test]
fn cell_53_5_degrees_extends_along_its_axis_and_loses_bond_2_in_traction() {
    let r = tracked();
    let b = rate_peak(r.pts());
    let cell = r.cell(53.5);
    assert!(!cell.is_empty(), "53.5° is tracked");
    let c0 = &cell[0];
    assert!(
        c0.eps_n > 0.0 && c0.eps_t > 0.0 && c0.fn1 > 0.0 && c0.fn2 > 0.0,
        "compression first"
    );
    let en_neg = cell
        .iter()
        .find(|c| c.eps_n < 0.0)
        .map(|c| c.e1)
        .expect("εn turns negative");
    assert!(
        en_neg > b && en_neg < b + 0.4,
        "εn < 0 from {en_neg:.2} % (B at {b:.2} %)"
    );
    let fn2_neg = cell
        .iter()
        .find(|c| c.fn2 < 0.0)
        .map(|c| c.e1)
        .expect("Fn2 turns to traction");
    assert!(
        fn2_neg > b - 0.05 && fn2_neg < en_neg + 0.05,
        "Fn2 < 0 from {fn2_neg:.2} %"
    );
    let alive: Vec<_> = cell.iter().filter(|c| !c.collapsed).collect();
    assert!(
        alive.iter().all(|c| c.eps_t > 0.0 && c.fn1 > 0.0),
        "εt and Fn1 stay in compression"
    );
    let ch = r.l.chronology(53.5);
    assert_eq!(
        ch.first().map(|f| (f.contact, f.mode)),
        Some((2, FailureMode::Traction)),
        "53.5°: {ch:?}"
    );
    let after = cell
        .iter()
        .find(|c| c.e1 > ch[0].e1 + 0.02)
        .expect("after the failure");
    assert!(
        after.collapsed && after.fn1 == 0.0 && after.contact2 == ContactLabel::Open,
        "the cell vanishes"
    );
}

/// Figs. 20–21 (θ = 49°): "in contraction first along both directions; then
/// εn gradually decreases and reaches an extension regime ... the normal
/// force in bond 2 evolves from a compression regime to a traction regime
/// until the bond fails".
#[test]
fn cell_49_degrees_goes_from_contraction_to_extension_until_bond_2_fails() {
    let r = tracked();
    let cell = r.cell(49.0);
    let c0 = &cell[0];
    assert!(
        c0.eps_n > 0.0 && c0.eps_t > 0.0 && c0.fn2 > 0.0,
        "contraction first"
    );
    assert!(cell.iter().any(|c| c.eps_n < 0.0), "εn reaches extension");
    let ch = r.l.chronology(49.0);
    let first = ch[0];
    assert_eq!(
        (first.contact, first.mode),
        (2, FailureMode::Traction),
        "49°: {ch:?}"
    );
    let last = cell
        .iter()
        .rev()
        .find(|c| c.e1 < first.e1)
        .expect("before the failure");
    // Rnt in kN, as the forces of the cell.
    let rnt = r.r.scene.material.bond.expect("bonded").strength.traction / 1e3;
    assert!(
        last.fn2 < -0.95 * rnt,
        "Fn2 reaches −Rnt: {:.0} kN",
        last.fn2
    );
}

// ------------------------------------------------------ every statement

/// The verdict column of every statement row of docs/paper.md (the tables
/// of the figures: `| id | paper | hbond | verdict | why |`), in order.
fn published_verdicts() -> Vec<(String, String)> {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../docs/paper.md");
    let text = std::fs::read_to_string(path).expect("docs/paper.md");
    text.lines()
        .filter_map(|l| {
            // An escaped `\|` (in |dεv/dε1|) is no cell border.
            let l = l.replace("\\|", "¦");
            let cells: Vec<&str> = l.split('|').map(str::trim).collect();
            // "", id, paper, hbond, verdict, why, ""
            if cells.len() != 7 {
                return None;
            }
            let id = cells[1];
            let numbered =
                id.split('.').count() == 2 && id.split('.').all(|p| p.parse::<u32>().is_ok());
            numbered.then(|| (id.to_string(), cells[4].to_string()))
        })
        .collect()
}

/// The checker on the paper scenes as they are (360 directions, the whole
/// loadings) gives the verdicts published in docs/paper.md, statement by
/// statement: no statement changes its reading silently. A statement the
/// checker cannot test keeps its written verdict, marked "not testable".
#[test]
fn the_checker_on_the_paper_scenes_gives_the_verdicts_of_docs_paper_md() {
    let runs = Runs::simulate(&scenes(), &[], None).expect("the paper scenes run");
    let verdicts = statements::check(&runs);
    let published = published_verdicts();
    let ids: Vec<&str> = published.iter().map(|(id, _)| id.as_str()).collect();
    let expected: Vec<&str> = STATEMENTS.iter().map(|s| s.id).collect();
    assert_eq!(ids, expected, "the statements of docs/paper.md");
    let mut differ = Vec::new();
    for ((id, doc), v) in published.iter().zip(&verdicts) {
        let same = match v {
            Verdict::Untestable => doc.contains("not testable"),
            v => doc == v.as_str(),
        };
        if !same {
            differ.push(format!(
                "{id}: docs/paper.md {doc:?}, checker {}",
                v.as_str()
            ));
        }
    }
    assert!(differ.is_empty(), "{}", differ.join("\n"));
}

/// The verdicts docs/paper.md published for the paper scenes before the
/// search (α0 = 47°, kt/kn = 0.8), one letter per statement in its order
/// (`y`es, `p`artly, `n`o), 10.4 now `u`ntestable (its written verdict
/// stays "partly"): 36 yes, 7 partly, 9 no.
const EARLIER: &str = "yyyyyyyypyunypnyyyyyyyppyyypypyyyyypnnnnyyyyyynnyyyny";

/// The checker on the parameters before the search gives the verdicts
/// published for them: turning the written verdicts into code changed the
/// reading of no statement.
#[test]
fn the_checker_on_the_earlier_parameters_gives_the_earlier_verdicts() {
    let over = ParamSet::BEFORE.overrides(2e8, 360);
    let runs = Runs::simulate(&scenes(), &over, None).expect("the earlier scenes run");
    let got = statements::code(&statements::check(&runs));
    let differ: Vec<String> = STATEMENTS
        .iter()
        .zip(got.chars().zip(EARLIER.chars()))
        .filter(|(_, (a, b))| a != b)
        .map(|(s, (a, b))| format!("{}: checker {a}, published {b}", s.id))
        .collect();
    assert!(differ.is_empty(), "{}", differ.join("\n"));
}

// ------------------------------------------------------------ the search

/// The small search: α0 = 45°, 47°, 49° and kt/kn = 0.8, 1, 1.2, at 90
/// directions (the paper scenes before and after the search among them).
fn small_grid() -> Vec<ParamSet> {
    Grid {
        alpha0: vec![45.0, 47.0, 49.0],
        kt_kn: vec![0.8, 1.0, 1.2],
        knb_knp: vec![1.0],
        g: vec![true],
        volume: vec![Volume::Hexagon],
    }
    .sets()
}

/// A search stopped after its first set, whose file then loses the end of
/// a line (a write cut short), resumes where it stopped and writes the
/// same file as a search that was not interrupted; the paper's set scores
/// as the checker does.
#[test]
fn a_small_search_resumes_after_an_interruption_and_gives_the_same_table() {
    let dir = tempfile::tempdir().expect("a temporary directory");
    let sets = small_grid();
    assert_eq!(sets.len(), 9);
    let quiet = Options {
        directions: 90,
        interrupt: None,
        progress: None,
        every: std::time::Duration::ZERO,
    };
    let whole = dir.path().join("whole.csv");
    let s = search::run(&scenes(), &sets, &whole, &quiet).expect("the search");
    assert!(s.complete && s.ran == 9 && s.skipped == 0, "{s:?}");

    // Stopped from the first progress line, after the first set (on one
    // thread, so that no other set is under way then).
    let cut = dir.path().join("cut.csv");
    let stop = AtomicBool::new(false);
    let on_progress = |_: &str| stop.store(true, Ordering::SeqCst);
    let first = Options {
        directions: 90,
        interrupt: Some(&stop),
        progress: Some(&on_progress),
        every: std::time::Duration::ZERO,
    };
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .expect("a pool");
    let s = one
        .install(|| search::run(&scenes(), &sets, &cut, &first))
        .expect("the interrupted search");
    assert!(!s.complete && s.ran == 1, "{} sets ran", s.ran);
    let mut text = std::fs::read_to_string(&cut).expect("the cut file");
    text.push_str("47,1,1,1,hexa");
    std::fs::write(&cut, text).expect("a cut line");

    let s = search::run(&scenes(), &sets, &cut, &quiet).expect("the resumed search");
    assert!(
        s.complete && s.skipped >= 1 && s.ran + s.skipped == 9,
        "{s:?}"
    );
    let a = std::fs::read_to_string(&whole).expect("whole");
    let b = std::fs::read_to_string(&cut).expect("resumed");
    assert_eq!(a, b, "the resumed search writes the same table");
    assert_eq!(a.lines().count(), 10);

    // A complete file is not run again.
    let s = search::run(&scenes(), &sets, &cut, &quiet).expect("again");
    assert_eq!((s.ran, s.skipped), (0, 9));

    // The row of the paper's set is the checker's on the same runs.
    let row = s
        .rows
        .iter()
        .find(|r| r.set == ParamSet::PAPER)
        .expect("the paper's set");
    let over = ParamSet::PAPER.overrides(2e8, 90);
    let runs = Runs::simulate(&scenes(), &over, None).expect("runs");
    assert_eq!(row.verdicts, statements::check(&runs));
}
