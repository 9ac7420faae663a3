//! The force plane panel ([`ForcePlane`]): contact 1 of a cell in the
//! (Fn, Ft) plane, with the bond strength box of the material
//! ([`Envelope`]) and the Coulomb lines.

use super::colour::{BONDED, FONT, GREY, INK, ORANGE, PURPLE};
use super::curves::Mark;
use super::layout::{frame, legend, Panel};
use super::range::span;
use super::{Area, DrawResult};
use hbond_core::params::Material;
use plotters::prelude::*;

/// The limits of contact 1 in the (Fn, Ft) plane.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Envelope {
    /// The bond strengths `(Rnc, Rnt, Rs)` \[kN\], any of them possibly
    /// infinite; `None` for an unbonded material.
    pub strength: Option<(f64, f64, f64)>,
    /// The friction coefficient `μ = tan φ`.
    pub mu: f64,
}

impl Envelope {
    /// The envelope of a material.
    pub fn of(material: &Material) -> Envelope {
        Envelope {
            strength: material.bond.map(|b| {
                (
                    b.strength.compression / 1e3,
                    b.strength.traction / 1e3,
                    b.strength.shear / 1e3,
                )
            }),
            mu: material.friction_angle_deg.to_radians().tan(),
        }
    }

    /// The strengths, NaN for an unbonded material.
    pub fn strengths(&self) -> (f64, f64, f64) {
        self.strength.unwrap_or((f64::NAN, f64::NAN, f64::NAN))
    }
}

/// Contact 1 of a cell in the (Fn, Ft) plane: its path, the bond strength
/// box `−Rnt ≤ Fn ≤ Rnc, |Ft| ≤ Rs` (an infinite side left open) and the
/// Coulomb lines `|Ft| = μ Fn`.
pub struct ForcePlane {
    /// The caption.
    pub title: String,
    /// The path `(Fn1, Ft1)` \[kN\] while the cell carries stress.
    pub path: Vec<(f64, f64)>,
    /// The limits.
    pub envelope: Envelope,
    /// The legend entry of the Coulomb lines.
    pub coulomb_label: String,
    /// The legend entry of the path.
    pub path_label: String,
    /// The legend entry of the dot at the start of the path.
    pub start_label: String,
    /// The legend entry of a cross at the end of the path, if any.
    pub end_label: Option<String>,
    /// Triangles on the path (their text is their legend entry): the
    /// state of the contact where a bond fails.
    pub failures: Vec<Mark>,
}

impl ForcePlane {
    /// Draw the plane on `area`.
    pub fn draw(&self, area: &Area<'_>) -> DrawResult {
        let (rnc, rnt, rs) = self.envelope.strengths();
        let mu = self.envelope.mu;
        let pts = &self.path;
        let (x0, x1) = span(pts.iter().map(|p| p.0).chain([rnc, -rnt, 0.0]), 0.08);
        let ym = pts
            .iter()
            .map(|p| p.1.abs())
            .chain([rs])
            .filter(|v| v.is_finite())
            .fold(0.0, f64::max)
            * 1.1;
        let ym = if ym > 0.0 { ym } else { 1.0 };
        let mut chart = frame(area, &self.title, (x0, x1), (-ym, ym))?;
        t!(chart
            .configure_mesh()
            .x_desc("normal force Fn1 [kN] (compression > 0)")
            .y_desc("tangential force Ft1 [kN]")
            .label_style((FONT, 14))
            .axis_desc_style((FONT, 16))
            .light_line_style(RGBColor(240, 240, 240))
            .bold_line_style(RGBColor(215, 215, 215))
            .x_label_formatter(&|v| format!("{v:.0}"))
            .y_label_formatter(&|v| format!("{v:.0}"))
            .draw());
        t!(chart.draw_series(LineSeries::new(
            vec![(x0, 0.0), (x1, 0.0)],
            GREY.stroke_width(1)
        )));
        t!(chart.draw_series(LineSeries::new(
            vec![(0.0, -ym), (0.0, ym)],
            GREY.stroke_width(1)
        )));
        if self.envelope.strength.is_some() {
            let label =
                format!("bond strength box: −{rnt:.0} ≤ Fn ≤ {rnc:.0} kN, |Ft| ≤ {rs:.0} kN");
            // The closed box, or its finite sides.
            let edges: Vec<Vec<(f64, f64)>> = if [rnc, rnt, rs].iter().all(|v| v.is_finite()) {
                vec![vec![
                    (-rnt, -rs),
                    (rnc, -rs),
                    (rnc, rs),
                    (-rnt, rs),
                    (-rnt, -rs),
                ]]
            } else {
                let (l, r) = (
                    if rnt.is_finite() { -rnt } else { x0 },
                    if rnc.is_finite() { rnc } else { x1 },
                );
                let (lo, hi) = if rs.is_finite() { (-rs, rs) } else { (-ym, ym) };
                let mut e = Vec::new();
                if rnc.is_finite() {
                    e.push(vec![(r, lo), (r, hi)]);
                }
                if rnt.is_finite() {
                    e.push(vec![(l, lo), (l, hi)]);
                }
                if rs.is_finite() {
                    e.push(vec![(l, hi), (r, hi)]);
                    e.push(vec![(l, lo), (r, lo)]);
                }
                e
            };
            for (i, e) in edges.into_iter().enumerate() {
                let s =
                    t!(chart.draw_series(DashedLineSeries::new(e, 8, 4, PURPLE.stroke_width(2))));
                if i == 0 {
                    s.label(label.clone())
                        .legend(|(x, y)| dashed_legend!(x, y, PURPLE));
                }
            }
        }
        let xe = x1.max(0.0);
        // The Coulomb lines, when the friction is known.
        let signs: &[f64] = if mu.is_finite() { &[1.0, -1.0] } else { &[] };
        for (i, &s) in signs.iter().enumerate() {
            let series = t!(chart.draw_series(LineSeries::new(
                vec![(0.0, 0.0), (xe, s * mu * xe)],
                ORANGE.stroke_width(2)
            )));
            if i == 0 {
                series.label(self.coulomb_label.clone()).legend(|(x, y)| {
                    PathElement::new(vec![(x, y), (x + 22, y)], ORANGE.stroke_width(2))
                });
            }
        }
        t!(chart
            .draw_series(LineSeries::new(pts.clone(), BONDED.stroke_width(2)))
            .map(|s| s.label(self.path_label.clone()).legend(|(x, y)| {
                PathElement::new(vec![(x, y), (x + 22, y)], BONDED.stroke_width(2))
            })));
        if let Some(&f) = pts.first() {
            t!(chart
                .draw_series(std::iter::once(Circle::new(f, 5, BONDED.filled())))
                .map(|s| s
                    .label(self.start_label.clone())
                    .legend(|(x, y)| Circle::new((x + 10, y), 4, BONDED.filled()))));
        }
        if let (Some(label), Some(&l)) = (&self.end_label, pts.last()) {
            t!(chart
                .draw_series(std::iter::once(Cross::new(l, 7, INK.stroke_width(2))))
                .map(|s| s.label(label.clone()).legend(|(x, y)| Cross::new(
                    (x + 10, y),
                    5,
                    INK.stroke_width(2)
                ))));
        }
        for m in &self.failures {
            let col = m.colour;
            t!(chart
                .draw_series(std::iter::once(TriangleMarker::new(
                    (m.x, m.y),
                    8,
                    col.filled()
                )))
                .map(|s| s
                    .label(m.text.clone())
                    .legend(move |(x, y)| TriangleMarker::new((x + 10, y), 6, col.filled()))));
        }
        legend(&mut chart, SeriesLabelPosition::LowerLeft)
    }
}

impl Panel for ForcePlane {
    fn draw_on(&self, area: &Area<'_>) -> DrawResult {
        self.draw(area)
    }
}
