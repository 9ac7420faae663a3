//! The checks of the statements about the cells, Figs. 16 to 21 of the
//! paper: the failure domains over the orientations and the chronology of
//! a cell (its contact forces, its meso-strains, its collapse).

use super::measure::*;
use super::Verdict;
use crate::{Run, Runs};
use hbond_core::FailureMode::{Compression, Shear, Traction};
use hbond_figures::analysis::CellPoint;
use hbond_io::rows::ContactLabel;

/// 16.1: the first failure of bond 2 and the first of bond 1 are both in
/// compression. Partly: one of them.
pub(super) fn s16_1(r: &Runs) -> Verdict {
    let c = |k: u8| first_of(&r.bonded, k).is_some_and(|f| f.mode == Compression);
    Verdict::of_parts([c(1), c(2)].iter().filter(|&&x| x).count(), 2)
}

/// 16.2: bonds 2 fail in traction after the first bond-2 compression
/// failure. Partly: in traction, without compression failures before.
pub(super) fn s16_2(r: &Runs) -> Verdict {
    let b = &r.bonded;
    let t = onset(b, Traction, Some(2));
    let c = onset(b, Compression, Some(2));
    Verdict::grade(matches!((c, t), (Some(c), Some(t)) if c < t), t.is_some())
}

/// 16.3: the first shear failure comes before the first traction failure.
/// Partly: in the same step.
pub(super) fn s16_3(r: &Runs) -> Verdict {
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
pub(super) fn s16_4(r: &Runs) -> Verdict {
    let b = &r.bonded;
    Verdict::grade(
        has_domain(b, "A"),
        has_domain(b, "A'") && onset(b, Shear, Some(1)).is_some(),
    )
}

/// 16.5: domain C: some cells fail both bonds in compression.
pub(super) fn s16_5(r: &Runs) -> Verdict {
    Verdict::grade(has_domain(&r.bonded, "C"), false)
}

/// 16.6: domain B: some cells fail bond 1 in compression, then bond 2 in
/// traction.
pub(super) fn s16_6(r: &Runs) -> Verdict {
    Verdict::grade(has_domain(&r.bonded, "B"), false)
}

// ------------------------------------------------------------------ Fig. 17

/// 17.1: the cell 45° is in domain C. Partly: one of its bonds fails in
/// compression.
pub(super) fn s17_1(r: &Runs) -> Verdict {
    let b = &r.bonded;
    Verdict::grade(
        domain_of(b, 45.0) == "C",
        sequence(b, 45.0).iter().any(|f| f.mode == Compression),
    )
}

/// 17.2: the cells 47°, 49° and 53° are in domain B. Partly: some of them.
pub(super) fn s17_2(r: &Runs) -> Verdict {
    let n = [47.0, 49.0, 53.0]
        .iter()
        .filter(|&&t| domain_of(&r.bonded, t) == "B")
        .count();
    Verdict::of_parts(n, 3)
}

/// 17.3: the cells 55° and 71° fail bond 2 in traction, with or without a
/// bond-1 shear failure (domain A, or A without the shear). Partly: one of
/// them.
pub(super) fn s17_3(r: &Runs) -> Verdict {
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
pub(super) fn contracts_first(run: &Run, theta: f64) -> Option<(bool, bool)> {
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
pub(super) fn s18_1(r: &Runs) -> Verdict {
    match contracts_first(&r.bonded, 53.5) {
        Some((up, start)) => Verdict::grade(up, start),
        None => Verdict::No,
    }
}

/// 18.2: εn of the cell 53.5° turns to extension within 0.5 % of ε1 after
/// B, while εt is still compressive. Partly: later, εt still compressive.
pub(super) fn s18_2(r: &Runs) -> Verdict {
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
pub(super) fn s19_1(r: &Runs) -> Verdict {
    let cell = alive(&r.bonded, 53.5);
    Verdict::grade(
        cell.first().is_some_and(|c| c.fn1 > 0.0 && c.fn2 > 0.0),
        false,
    )
}

/// 19.2: `Fn2` of the cell 53.5° turns to traction within 0.3 % of ε1 of
/// εn turning to extension. Partly: `Fn2` turns to traction, apart from
/// εn.
pub(super) fn s19_2(r: &Runs) -> Verdict {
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
pub(super) fn s19_3(r: &Runs) -> Verdict {
    let cell = alive(&r.bonded, 53.5);
    Verdict::grade(!cell.is_empty() && cell.iter().all(|c| c.fn1 > 0.0), false)
}

/// Whether bond 1 of the paper's cell `theta` fails in compression.
pub(super) fn bond1_compression(run: &Run, theta: f64) -> bool {
    sequence(run, theta)
        .iter()
        .any(|f| f.contact == 1 && f.mode == Compression)
}

/// 19.4: bond 1 of the cell 53.5° fails in compression.
pub(super) fn s19_4(r: &Runs) -> Verdict {
    Verdict::grade(bond1_compression(&r.bonded, 53.5), false)
}

/// 19.5: after bond 1 of the cell 53.5° fails in compression, contact 1
/// slides on the Coulomb line. Partly: bond 1 fails in compression, and
/// contact 1 never slides.
pub(super) fn s19_5(r: &Runs) -> Verdict {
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
pub(super) fn s19_6(r: &Runs) -> Verdict {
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
pub(super) fn s20_1(r: &Runs) -> Verdict {
    match contracts_first(&r.bonded, 49.0) {
        Some((up, start)) => Verdict::grade(up, start),
        None => Verdict::No,
    }
}

/// 20.2: εn of the cell 49° reaches extension while the cell carries
/// stress. Partly: it decreases (its last value is below its largest).
pub(super) fn s20_2(r: &Runs) -> Verdict {
    let cell = alive(&r.bonded, 49.0);
    let top = cell.iter().map(|c| c.eps_n).fold(f64::MIN, f64::max);
    Verdict::grade(
        cell.iter().any(|c| c.eps_n < 0.0),
        cell.last().is_some_and(|c| c.eps_n < top - 1e-6),
    )
}

/// 21.1: the first failure of the cell 49° is bond 1 in compression.
/// Partly: bond 1 fails in compression after another failure.
pub(super) fn s21_1(r: &Runs) -> Verdict {
    let b = &r.bonded;
    let first = sequence(b, 49.0)
        .first()
        .is_some_and(|f| f.contact == 1 && f.mode == Compression);
    Verdict::grade(first, bond1_compression(b, 49.0))
}

/// 21.2: `Fn2` of the cell 49° goes from compression to traction, and bond
/// 2 fails in traction. Partly: `Fn2` turns to traction without failing.
pub(super) fn s21_2(r: &Runs) -> Verdict {
    let b = &r.bonded;
    let cell = alive(b, 49.0);
    let turns = cell.first().is_some_and(|c| c.fn2 > 0.0) && cell.iter().any(|c| c.fn2 < 0.0);
    let fails = sequence(b, 49.0)
        .iter()
        .any(|f| f.contact == 2 && f.mode == Traction);
    Verdict::grade(turns && fails, turns)
}
