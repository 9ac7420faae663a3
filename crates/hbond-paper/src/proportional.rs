//! The proportional strain paths dε2 = λ dε1: Fig. 11 (the stress–strain
//! curves), Fig. 12 (the bond 2 failure maps), and their numbers.

use super::numbers::{opt, Numbers};
use super::{series, Runs, EPS1};
use hbond_core::FailureMode::{Compression, Traction};
use hbond_figures::analysis::{argmax, curve_shape, first_peak};
use hbond_figures::chart::{
    curve, figure, Chart, DrawResult, FailureMap, BLUE, BONDED, MODES_FIG12, RED,
};
use plotters::prelude::SeriesLabelPosition;
use std::path::Path;

/// The three paths, as the legends name them.
const NAMES: [&str; 3] = [
    "λ = −0.8 (contractant)",
    "λ = −1 (isochoric)",
    "λ = −1.2 (dilatant)",
];

/// Fig. 11: the proportional strain paths.
pub fn fig11(p: &Path, r: &Runs) -> DrawResult {
    let x = (
        0.0,
        r.lambdas[0].1.points().last().map(|p| p.e1).unwrap_or(5.0),
    );
    figure(
        p,
        (1000, 660),
        "Fig. 11: proportional strain paths dε2 = λ dε1 (cemented specimen)",
        |a| {
            let mut c = Chart::new("deviatoric stress", EPS1, "q = σ1 − σ2 [kPa]", x);
            for (i, ((_, run), colour)) in r.lambdas.iter().zip([RED, BONDED, BLUE]).enumerate() {
                c.curves
                    .push(curve(NAMES[i], colour, series(run.points(), |p| p.q)));
            }
            c.legend = SeriesLabelPosition::UpperLeft;
            c.draw(a)
        },
    )
}

/// Fig. 12: bond 2 failure maps, the three λ.
pub fn fig12(p: &Path, r: &Runs) -> DrawResult {
    let x = (
        0.0,
        r.lambdas[0].1.points().last().map(|p| p.e1).unwrap_or(5.0),
    );
    let names = [
        "(a) λ = −0.8 (contractant)",
        "(b) λ = −1 (isochoric)",
        "(c) λ = −1.2 (dilatant)",
    ];
    figure(
        p,
        (1950, 640),
        "Fig. 12: bond 2 failure maps along the proportional strain paths (axial strain at which bond 2 of each H-cell fails)",
        |a| {
            let panels = a.split_evenly((1, 3));
            for (i, (_, run)) in r.lambdas.iter().enumerate() {
                FailureMap {
                    title: names[i],
                    failures: run
                        .loading
                        .failures
                        .iter()
                        .filter(|f| f.contact == 2)
                        .map(|f| (f.e1, f.theta, f.mode))
                        .collect(),
                    colours: MODES_FIG12.pairs(&[Compression, Traction]),
                    x,
                    first_lines: vec![(Traction, "first traction".into())],
                    first_at: Vec::new(),
                    bands: Vec::new(),
                }
                .draw(&panels[i])?;
            }
            Ok(())
        },
    )
}

/// The numbers of Figs. 11–12: q along each path, its shape, the onsets
/// of the bond 2 failures.
pub fn fig11_12_numbers(n: &mut Numbers, r: &Runs) {
    n.section("Figs. 11–12: proportional strain paths");
    for (l, run) in &r.lambdas {
        let h = run.points();
        let at = |e: f64| run.loading.at(e, |p| p.q);
        let m = argmax(h, |p| p.q).unwrap_or(0);
        n.row(
            &format!("λ = {l}: q at 0.5, 1, 2.5, 5 %"),
            format!(
                "{:.0}, {:.0}, {:.0}, {:.0} kPa",
                at(0.5),
                at(1.0),
                at(2.5),
                h[h.len() - 1].q
            ),
        );
        n.row(
            &format!("λ = {l}: max q"),
            format!("{:.0} kPa at {:.2} %", h[m].q, h[m].e1),
        );
        let fp = first_peak(h, 0.03);
        n.row(
            &format!("λ = {l}: first peak (a fall of ≥ 3 %)"),
            fp.map(|i| format!("{:.0} kPa at {:.2} %", h[i].q, h[i].e1))
                .unwrap_or("none".into()),
        );
        n.row(&format!("λ = {l}: shape"), curve_shape(h));
        let c2 = run.loading.first_failure(Compression, Some(2));
        let t2 = run.loading.first_failure(Traction, Some(2));
        n.row(
            &format!("λ = {l}: first bond-2 compression, traction"),
            format!("{}, {}", opt(c2, "%"), opt(t2, "%")),
        );
        n.row(
            &format!("λ = {l}: compression failures before the first traction failure"),
            run.loading.count_failures(Compression, t2),
        );
        n.row(
            &format!("λ = {l}: failure ratio at the end"),
            format!("{:.2}", h[h.len() - 1].ratio),
        );
        n.row(
            &format!("λ = {l}: active (not collapsed) cells at the end"),
            format!("{:.2}", h[h.len() - 1].active),
        );
    }
}
