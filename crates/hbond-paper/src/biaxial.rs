//! The biaxial tests: Figs. 9 and 10 (the stress–strain curves, bonded
//! against unbonded, and the bond strengths), Figs. 13 and 14 (the bond
//! failure rate and ratio), Fig. 15 (the volumetric and lateral strains),
//! and their numbers.

use super::numbers::{opt, Numbers};
use super::{series, Runs, EPS1};
use hbond_core::FailureMode::{self, Compression, Shear, Traction};
use hbond_figures::analysis::{
    argmax, failure_rate_peaks, first_peak, jump, peak_rate, rate, ratio_reached, second_peak,
    Point, Rate, RATE_WINDOW,
};
use hbond_figures::chart::{
    curve, line, mark, side_by_side, Chart, DrawResult, BLUE, BONDED, GREY, MODES, ORANGE, RED,
    UNBONDED,
};
use plotters::prelude::SeriesLabelPosition;
use std::path::Path;

/// The drop after a local maximum of q that makes it the first peak.
const PEAK_DROP: f64 = 0.03;

/// The names of the failure rate peaks before B.
const A_NAMES: [&str; 2] = ["A", "A′"];

/// The failure rate of `f` over windows of [`RATE_WINDOW`], at their
/// mid-points.
fn rate_curve(h: &[Point], f: impl Fn(&Point) -> f64) -> Vec<(f64, f64)> {
    rate(h, RATE_WINDOW, f).iter().map(Rate::point).collect()
}

/// D: the end of the shear-and-traction regime, where the failure ratio
/// has reached 95 % of its final value.
fn point_d(h: &[Point]) -> f64 {
    ratio_reached(h, 0.95).unwrap_or(0.0)
}

/// The failure ratio at ε1 = `e`, and by mode.
fn at_modes(b: &[Point], e: f64) -> String {
    let l =
        |f: &dyn Fn(&Point) -> f64| 100.0 * hbond_figures::analysis::interpolate(b, e, |p| p.e1, f);
    format!(
        "R = {:.1} % (c {:.1}, t {:.1}, s {:.1})",
        l(&|x| x.ratio),
        l(&|x| x.failed(Compression)),
        l(&|x| x.failed(Traction)),
        l(&|x| x.failed(Shear))
    )
}

/// Fig. 9: q and εv, bonded against unbonded.
pub fn fig09(p: &Path, r: &Runs) -> DrawResult {
    let (b, u) = (r.bonded.points(), r.unbonded.points());
    let x = (0.0, b.last().map(|p| p.e1).unwrap_or(10.0));
    let fp = first_peak(b, PEAK_DROP).unwrap_or(0);
    let (tr, p2) = second_peak(b, fp);
    let mut left = Chart::new("(a) deviatoric stress", EPS1, "q = σ1 − σ2 [kPa]", x);
    left.curves
        .push(curve("bonded (cemented)", BONDED, series(b, |p| p.q)));
    left.curves
        .push(curve("unbonded (reference)", UNBONDED, series(u, |p| p.q)).dashed());
    left.marks.push(mark(
        b[fp].e1,
        b[fp].q,
        format!("  first peak {:.0} kPa at {:.2} %", b[fp].q, b[fp].e1),
        RED,
    ));
    left.marks.push(mark(
        b[tr].e1,
        b[tr].q,
        format!("  trough {:.0} kPa", b[tr].q),
        GREY,
    ));
    if let Some(p2) = p2 {
        left.marks.push(mark(
            b[p2].e1,
            b[p2].q,
            format!("  second peak {:.0} kPa at {:.1} %", b[p2].q, b[p2].e1),
            BLUE,
        ));
    }
    let mut right = Chart::new(
        "(b) volumetric strain",
        EPS1,
        "εv = ε1 + ε2 [%] (contraction > 0)",
        x,
    );
    right
        .curves
        .push(curve("bonded (cemented)", BONDED, series(b, |p| p.ev)));
    right
        .curves
        .push(curve("unbonded (reference)", UNBONDED, series(u, |p| p.ev)).dashed());
    right.legend = SeriesLabelPosition::LowerLeft;
    side_by_side(
        p,
        (1700, 640),
        Some("Fig. 9: biaxial test, cemented (bonded) and uncemented (unbonded) specimens"),
        850,
        &left,
        &right,
    )
}

/// The numbers of Fig. 9: the peaks, the trough, the contraction.
pub fn fig09_numbers(n: &mut Numbers, r: &Runs) {
    let b = r.bonded.points();
    let u = r.unbonded.points();
    let (bl, ul) = (&r.bonded.loading, &r.unbonded.loading);
    let fp = first_peak(b, PEAK_DROP).unwrap_or(0);
    let (tr, p2) = second_peak(b, fp);
    let up = argmax(u, |p| p.q).unwrap_or(0);
    n.section("Fig. 9: bonded against unbonded");
    n.row(
        "bonded first peak q, ε1",
        format!("{:.0} kPa at {:.2} %", b[fp].q, b[fp].e1),
    );
    n.row(
        "unbonded q at the same ε1",
        format!("{:.0} kPa", ul.at(b[fp].e1, |p| p.q)),
    );
    n.row(
        "bonded trough after the first peak",
        format!("{:.0} kPa at {:.2} %", b[tr].q, b[tr].e1),
    );
    n.row(
        "bonded relative drop first peak → trough",
        format!("{:.0} %", 100.0 * (b[fp].q - b[tr].q) / b[fp].q),
    );
    match p2 {
        Some(p2) => {
            n.row(
                "bonded second peak",
                format!("{:.0} kPa at {:.2} %", b[p2].q, b[p2].e1),
            );
            n.row(
                "bonded drop second peak → end",
                format!("{:.0} %", 100.0 * (b[p2].q - b[b.len() - 1].q) / b[p2].q),
            );
        }
        None => n.row("bonded second peak", "none"),
    }
    n.row(
        "unbonded peak",
        format!("{:.0} kPa at {:.2} %", u[up].q, u[up].e1),
    );
    let ue = u[u.len() - 1];
    n.row(
        "unbonded relative drop peak → end",
        format!(
            "{:.0} % (q = {:.0} kPa at {:.1} %)",
            100.0 * (u[up].q - ue.q) / u[up].q,
            ue.q,
            ue.e1
        ),
    );
    n.row(
        "bonded / unbonded q at the end",
        format!("{:.2}", b[b.len() - 1].q / ue.q),
    );
    for e in [2.0, 3.0, 5.0] {
        n.row(
            &format!("bonded / unbonded q at {e} %"),
            format!("{:.2}", bl.at(e, |p| p.q) / ul.at(e, |p| p.q)),
        );
    }
    let bc = argmax(b, |p| p.ev).unwrap_or(0);
    let uc = argmax(u, |p| p.ev).unwrap_or(0);
    n.row(
        "bonded max contraction εv",
        format!("{:.2} % at {:.2} %", b[bc].ev, b[bc].e1),
    );
    n.row(
        "unbonded max contraction εv",
        format!("{:.2} % at {:.2} %", u[uc].ev, u[uc].e1),
    );
    n.row(
        "εv at the end: bonded, unbonded",
        format!("{:.2} %, {:.2} %", b[b.len() - 1].ev, ue.ev),
    );
    let sigma = |q: f64| ((q / 2.0) / (100.0 + q / 2.0)).asin().to_degrees();
    n.row(
        "mobilised friction angle at the unbonded peak",
        format!("{:.1}°", sigma(u[up].q)),
    );
}

/// Fig. 10: the bond strengths.
pub fn fig10(p: &Path, r: &Runs) -> DrawResult {
    let x = (0.0, 5.0);
    let (b, u) = (r.bonded.points(), r.unbonded.points());
    let mut left = Chart::new(
        "(a) shear strength Rs (Rnc = Rnt = 500 kN)",
        EPS1,
        "q = σ1 − σ2 [kPa]",
        x,
    );
    left.curves
        .push(curve("Rs = 600 kN", BONDED, series(b, |p| p.q)));
    left.curves
        .push(curve("Rs = 800 kN", RED, series(r.rs800.points(), |p| p.q)));
    left.curves.push(
        curve("unbonded", UNBONDED, series(u, |p| p.q))
            .dashed()
            .thin(),
    );
    let mut right = Chart::new(
        "(b) compression and traction strengths Rnc = Rnt (Rs = 600 kN)",
        EPS1,
        "q = σ1 − σ2 [kPa]",
        x,
    );
    right
        .curves
        .push(curve("Rnc = Rnt = 500 kN", BONDED, series(b, |p| p.q)));
    right.curves.push(curve(
        "Rnc = Rnt = 800 kN",
        BLUE,
        series(r.rn800.points(), |p| p.q),
    ));
    right.curves.push(
        curve("unbonded", UNBONDED, series(u, |p| p.q))
            .dashed()
            .thin(),
    );
    side_by_side(
        p,
        (1700, 640),
        Some("Fig. 10: biaxial test, bond strengths"),
        850,
        &left,
        &right,
    )
}

/// The onsets of the three modes (compression, shear, traction).
fn onsets(
    l: &hbond_figures::analysis::Loading,
    contact: Option<u8>,
    modes: &[FailureMode],
) -> String {
    modes
        .iter()
        .map(|&m| opt(l.first_failure(m, contact), "%"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The numbers of Fig. 10: the first peak and the onsets of each strength.
pub fn fig10_numbers(n: &mut Numbers, r: &Runs) {
    let u = r.unbonded.points();
    let ue = u[u.len() - 1];
    n.section("Fig. 10: bond strengths");
    for (name, run) in [
        ("Rs = 600, Rn = 500", &r.bonded),
        ("Rs = 800", &r.rs800),
        ("Rnc = Rnt = 800", &r.rn800),
    ] {
        let h = run.points();
        let p = first_peak(h, PEAK_DROP).unwrap_or(0);
        n.row(
            &format!("{name}: first peak"),
            format!("{:.0} kPa at {:.2} %", h[p].q, h[p].e1),
        );
        n.row(
            &format!("{name}: first compression, shear, traction"),
            onsets(&run.loading, None, &[Compression, Shear, Traction]),
        );
        n.row(
            &format!("{name}: q / unbonded q at 3 %, at 10 %"),
            format!(
                "{:.2}, {:.2}",
                run.loading.at(3.0, |p| p.q) / r.unbonded.loading.at(3.0, |p| p.q),
                h[h.len() - 1].q / ue.q
            ),
        );
    }
}

/// Fig. 13: q and the failure rate up to 4 %.
pub fn fig13(p: &Path, r: &Runs) -> DrawResult {
    let x = (0.0, 4.0);
    let b = r.bonded.points();
    let fp = first_peak(b, PEAK_DROP).unwrap_or(0);
    let rt = rate_curve(b, |p| p.ratio);
    let peaks = failure_rate_peaks(b);
    let (a_pts, b_pt) = (&peaks.early, peaks.highest);
    let mut left = Chart::new("(a) deviatoric stress", EPS1, "q = σ1 − σ2 [kPa]", x);
    left.curves
        .push(curve("bonded", BONDED, series(b, |p| p.q)));
    left.marks.push(mark(
        b[fp].e1,
        b[fp].q,
        format!(" peak {:.0} kPa at {:.2} %", b[fp].q, b[fp].e1),
        RED,
    ));
    for (a, n) in a_pts.iter().zip(A_NAMES) {
        left.vlines.push(line(
            a.0,
            format!("{n}: compression-failure burst ({:.2} %)", a.0),
            MODES.compression,
        ));
    }
    left.vlines.push(line(
        b_pt.0,
        format!("B: failure-rate peak ({:.2} %)", b_pt.0),
        RED,
    ));
    let mut right = Chart::new(
        "(b) bond failure rate (over Δε1 = 0.02 %)",
        EPS1,
        "rate dR/dε1 [–]",
        x,
    );
    right.curves.push(curve("all modes", BONDED, rt));
    for m in [Compression, Shear, Traction] {
        right
            .curves
            .push(curve(m.as_str(), MODES.of(m), rate_curve(b, |p| p.failed(m))).thin());
    }
    for (a, n) in a_pts.iter().zip(A_NAMES) {
        right
            .marks
            .push(mark(a.0, a.1, format!(" {n}"), MODES.compression));
    }
    right.marks.push(mark(b_pt.0, b_pt.1, " B", RED));
    right.vlines.push(line(
        b[fp].e1,
        format!("first stress peak ({:.2} %)", b[fp].e1),
        GREY,
    ));
    side_by_side(
        p,
        (1700, 640),
        Some("Fig. 13: biaxial test of the cemented specimen up to ε1 = 4 %"),
        850,
        &left,
        &right,
    )
}

/// Fig. 14: the failure ratio, and by mode.
pub fn fig14(p: &Path, r: &Runs) -> DrawResult {
    let b = r.bonded.points();
    let x = (0.0, b.last().map(|p| p.e1).unwrap_or(10.0));
    let peaks = failure_rate_peaks(b);
    let (a_pts, b_pt) = (&peaks.early, peaks.highest);
    let d = point_d(b);
    let pct = |m: FailureMode| series(b, move |p| 100.0 * p.failed(m));
    let mut left = Chart::new(
        "(a) failure ratio",
        EPS1,
        "bond failure ratio R [% of the bonds]",
        x,
    );
    left.curves
        .push(curve("all modes", BONDED, series(b, |p| 100.0 * p.ratio)));
    let at = |e: f64| 100.0 * r.bonded.loading.at(e, |p| p.ratio);
    for (a, n) in a_pts.iter().zip(A_NAMES) {
        left.marks
            .push(mark(a.0, at(a.0), format!(" {n}"), MODES.compression));
    }
    left.marks.push(mark(b_pt.0, at(b_pt.0), " B", RED));
    left.marks.push(mark(d, at(d), " D", BLUE));
    left.legend = SeriesLabelPosition::LowerRight;
    let mut right = Chart::new(
        "(b) failure ratio by mode",
        EPS1,
        "bond failure ratio [% of the bonds]",
        x,
    );
    for m in [Compression, Traction, Shear] {
        right.curves.push(curve(m.as_str(), MODES.of(m), pct(m)));
    }
    right.vlines.push(line(b_pt.0, "B", RED));
    right.vlines.push(line(d, "D", BLUE));
    right.legend = SeriesLabelPosition::LowerRight;
    side_by_side(
        p,
        (1700, 640),
        Some("Fig. 14: bond failure ratio R = nb/Nb along the biaxial test (cemented specimen)"),
        850,
        &left,
        &right,
    )
}

/// The numbers of Figs. 13–14: the onsets, the rate peaks A, A′, B, the
/// ratio by mode at B and D.
pub fn fig13_14_numbers(n: &mut Numbers, r: &Runs) {
    let b = r.bonded.points();
    let bl = &r.bonded.loading;
    let fp = first_peak(b, PEAK_DROP).unwrap_or(0);
    n.section("Figs. 13–14: failure rate and ratio");
    let peaks = failure_rate_peaks(b);
    let (a_pts, b_pt) = (&peaks.early, peaks.highest);
    let ps = peak_rate(&rate(b, 1e-9, |p| p.ratio)).map_or((0.0, 0.0), |r| r.point());
    n.row(
        "first compression, shear, traction failure",
        onsets(bl, None, &[Compression, Shear, Traction]),
    );
    n.row(
        "first failure of bond 1 by mode (c, s, t)",
        onsets(bl, Some(1), &[Compression, Shear, Traction]),
    );
    n.row(
        "first failure of bond 2 by mode (c, t)",
        onsets(bl, Some(2), &[Compression, Traction]),
    );
    n.row(
        "per-step failure-rate peak",
        format!(
            "{:.1} at ε1 = {:.3} % (stress peak at {:.2} %)",
            ps.1, ps.0, b[fp].e1
        ),
    );
    for (a, nm) in a_pts.iter().zip(A_NAMES) {
        n.row(
            &format!("point {nm} (rate peak before B, 0.02 % windows)"),
            format!("rate {:.1} at {:.2} %: {}", a.1, a.0, at_modes(b, a.0)),
        );
    }
    n.row(
        "point B (rate peak, 0.02 % windows)",
        format!("rate {:.1} at {:.2} %", b_pt.1, b_pt.0),
    );
    let after = rate_curve(b, |p| p.ratio)
        .iter()
        .filter(|p| p.0 > b_pt.0 + 0.1 && p.0 < b_pt.0 + 0.3)
        .map(|p| p.1)
        .fold(0.0, f64::max);
    n.row("max rate 0.1–0.3 % after B", format!("{after:.1}"));
    let at = |e: f64| at_modes(b, e);
    n.row("ratio at the stress peak", at(b[fp].e1));
    n.row("ratio 0.05 % after the stress peak", at(b[fp].e1 + 0.05));
    n.row("ratio 0.2 % after the stress peak", at(b[fp].e1 + 0.2));
    let d = point_d(b);
    n.row(
        "point D (95 % of the final ratio)",
        format!("{d:.2} %: {}", at(d)),
    );
    n.row("ratio at the end", at(b[b.len() - 1].e1));
    n.row(
        "active (not collapsed) cells at the peak, 0.2 % later, at the end",
        format!(
            "{:.2}, {:.2}, {:.2}",
            b[fp].active,
            bl.at(b[fp].e1 + 0.2, |p| p.active),
            b[b.len() - 1].active
        ),
    );
}

/// Fig. 15: εv and ε2.
pub fn fig15(p: &Path, r: &Runs) -> DrawResult {
    let x = (0.0, 4.0);
    let (b, u) = (r.bonded.points(), r.unbonded.points());
    let massive = failure_rate_peaks(b).highest.0;
    let mut left = Chart::new(
        "(a) volumetric strain",
        EPS1,
        "εv = ε1 + ε2 [%] (contraction > 0)",
        x,
    );
    left.curves
        .push(curve("cemented (bonded)", BONDED, series(b, |p| p.ev)));
    left.curves
        .push(curve("uncemented (unbonded)", UNBONDED, series(u, |p| p.ev)).dashed());
    left.vlines.push(line(
        massive,
        format!("failure-rate peak B ({massive:.2} %)"),
        RED,
    ));
    left.legend = SeriesLabelPosition::LowerLeft;
    let mut right = Chart::new("(b) lateral strain", EPS1, "ε2 [%] (compression > 0)", x);
    right.curves.push(curve(
        "cemented, from the end of consolidation",
        BONDED,
        series(b, |p| p.e2),
    ));
    right.curves.push(
        curve(
            "cemented, total (with consolidation)",
            ORANGE,
            series(b, |p| p.e2_total),
        )
        .thin(),
    );
    right.curves.push(
        curve(
            "uncemented, from the end of consolidation",
            UNBONDED,
            series(u, |p| p.e2),
        )
        .dashed(),
    );
    right.vlines.push(line(massive, "B", RED));
    right.legend = SeriesLabelPosition::LowerLeft;
    side_by_side(
        p,
        (1700, 640),
        Some("Fig. 15: volumetric and lateral strains along the biaxial test"),
        850,
        &left,
        &right,
    )
}

/// The numbers of Fig. 15: the jumps of ε2 and εv at B.
pub fn fig15_numbers(n: &mut Numbers, r: &Runs) {
    let b = r.bonded.points();
    let b_pt = failure_rate_peaks(b).highest;
    n.section("Fig. 15: volumetric and lateral strains");
    let (j2, m2) = jump(b, b_pt.0, |p| p.e2);
    let (jv, mv) = jump(b, b_pt.0, |p| p.ev);
    n.row(
        "\\|dε2/dε1\\| at B, median before",
        format!("{j2:.1}, {m2:.2}"),
    );
    n.row(
        "\\|dεv/dε1\\| at B, median before",
        format!("{jv:.1}, {mv:.2}"),
    );
    let z = b.iter().find(|p| p.e2_total < 0.0).map(|p| p.e1);
    n.row(
        "total ε2 (with consolidation) at the start, turns negative at",
        format!("{:.3} %, {}", b[0].e2_total, opt(z, "%")),
    );
}
