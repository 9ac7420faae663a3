//! The failure map panel ([`FailureMap`]): the orientation of every bond
//! failure against the axial strain at failure, one marker per mode.

use super::colour::{FONT, GREY};
use super::layout::{clear_position, frame, legend, pixels, Panel};
use super::range::tick;
use super::{Area, DrawResult};
use hbond_core::FailureMode;
use plotters::prelude::*;

/// A failure map: the orientation θ of each failed bond against ε1 at its
/// failure, a dot per failure coloured by mode, with a dashed line at the
/// first failure of some modes and shaded bands of orientations.
pub struct FailureMap<'a> {
    /// The caption.
    pub title: &'a str,
    /// The failures: `(ε1 [%], θ [deg], mode)`.
    pub failures: Vec<(f64, f64, FailureMode)>,
    /// The modes drawn, with their colours, in the order of the legend.
    pub colours: Vec<(FailureMode, RGBColor)>,
    /// The ε1 range.
    pub x: (f64, f64),
    /// A labelled dashed line at the first failure of these modes: the
    /// legend reads `<label> (<ε1> %)`.
    pub first_lines: Vec<(FailureMode, String)>,
    /// Where the first failure of a mode lies, when the caller knows it
    /// (the first in the loading, whose ε1 need not be the smallest on a
    /// path that reverses); a mode not listed takes its smallest ε1.
    pub first_at: Vec<(FailureMode, f64)>,
    /// Shaded bands of orientations: `(from, to, colour)` \[deg\].
    pub bands: Vec<(f64, f64, RGBColor)>,
}

impl FailureMap<'_> {
    /// Draw the map on `area`.
    pub fn draw(&self, area: &Area<'_>) -> DrawResult {
        let x = self.x;
        let mut chart = frame(area, self.title, x, (0.0, 180.0))?;
        for &(from, to, c) in &self.bands {
            t!(chart.draw_series(std::iter::once(Rectangle::new(
                [(x.0, from), (x.1, to)],
                c.mix(0.45).filled()
            ))));
        }
        t!(chart
            .configure_mesh()
            .x_desc("axial strain ε1 at failure [%]")
            .y_desc("H-cell orientation θ [deg] (0 = axial, 90 = lateral)")
            .label_style((FONT, 14))
            .axis_desc_style((FONT, 16))
            .light_line_style(RGBColor(238, 238, 238))
            .bold_line_style(RGBColor(210, 210, 210))
            .y_labels(10)
            .x_labels(10)
            .x_label_formatter(&|v| tick(*v, x.1 - x.0))
            .y_label_formatter(&|v| format!("{v:.0}"))
            .draw());
        let of_mode = |m: FailureMode| self.failures.iter().filter(move |f| f.2 == m);
        let mut labels = Vec::new();
        let mut obstacles = Vec::new();
        for (m, label) in &self.first_lines {
            let c = self
                .colours
                .iter()
                .find(|x| x.0 == *m)
                .map(|x| x.1)
                .unwrap_or(GREY);
            let given = self.first_at.iter().find(|f| f.0 == *m).map(|f| f.1);
            if let Some(first) = given.or_else(|| of_mode(*m).map(|f| f.0).reduce(f64::min)) {
                labels.push(format!("{label} ({first:.2} %)"));
                // A marker line: a legend may cross it.
                obstacles.extend(
                    pixels(&chart, &[(first, 0.0), (first, 180.0)], true)
                        .into_iter()
                        .map(|(x, y)| (x, y, 1)),
                );
                t!(chart
                    .draw_series(DashedLineSeries::new(
                        vec![(first, 0.0), (first, 180.0)],
                        3,
                        4,
                        c.stroke_width(2)
                    ))
                    .map(|s| s
                        .label(format!("{label} ({first:.2} %)"))
                        .legend(move |(x, y)| dashed_legend!(x, y, c))));
            }
        }
        for &(m, c) in &self.colours {
            let n = of_mode(m).count();
            if n == 0 {
                continue;
            }
            let pts: Vec<(f64, f64)> = of_mode(m)
                .filter(|f| f.0 <= x.1)
                .map(|f| (f.0, f.1))
                .collect();
            labels.push(format!("{} ({n} cells)", m.as_str()));
            for (x, y) in pixels(&chart, &pts, false) {
                // A dot of radius 3: data, never to hide.
                let d = 1000;
                obstacles.extend([
                    (x, y, d),
                    (x - 3, y, d),
                    (x + 3, y, d),
                    (x, y - 3, d),
                    (x, y + 3, d),
                ]);
            }
            t!(chart
                .draw_series(pts.into_iter().map(|p| Circle::new(p, 3, c.filled())))
                .map(|s| s
                    .label(format!("{} ({n} cells)", m.as_str()))
                    .legend(move |(x, y)| Circle::new((x + 10, y), 4, c.filled()))));
        }
        if self.failures.is_empty() {
            let style = TextStyle::from((FONT, 18).into_font()).color(&GREY);
            t!(chart.draw_series(std::iter::once(Text::new(
                "no failure",
                (x.0 + 0.4 * (x.1 - x.0), 90.0),
                style
            ))));
        }
        let area = chart.plotting_area().dim_in_pixel();
        let at = clear_position(SeriesLabelPosition::UpperRight, &labels, &obstacles, area);
        legend(&mut chart, at)
    }
}

impl Panel for FailureMap<'_> {
    fn draw_on(&self, area: &Area<'_>) -> DrawResult {
        self.draw(area)
    }
}
