//! The x–y panel ([`Chart`]): its [`Curve`]s, vertical and horizontal
//! marker [`Line`]s, labelled [`Mark`]s and shaded [`Band`]s.

use super::colour::{FONT, GREY};
use super::layout::{clear_position, frame, legend, pixels, Panel};
use super::range::{clip, span, tick};
use super::{Area, DrawResult};
use plotters::prelude::*;
use plotters::style::text_anchor::HPos;
use plotters::style::text_anchor::Pos;
use plotters::style::text_anchor::VPos;

/// One curve of a [`Chart`].
#[derive(Clone, Debug)]
pub struct Curve {
    /// The legend entry; empty for none.
    pub label: String,
    /// Its colour.
    pub colour: RGBColor,
    /// Its points.
    pub points: Vec<(f64, f64)>,
    /// Dashed rather than solid.
    pub dashed: bool,
    /// The stroke width \[px\].
    pub width: u32,
}

/// A solid curve, 2 px wide.
pub fn curve(label: impl Into<String>, colour: RGBColor, points: Vec<(f64, f64)>) -> Curve {
    Curve {
        label: label.into(),
        colour,
        points,
        dashed: false,
        width: 2,
    }
}

impl Curve {
    /// The curve, dashed.
    pub fn dashed(mut self) -> Self {
        self.dashed = true;
        self
    }

    /// The curve, 1 px wide.
    pub fn thin(mut self) -> Self {
        self.width = 1;
        self
    }
}

/// A dashed marker line across a [`Chart`], vertical or horizontal.
#[derive(Clone, Debug)]
pub struct Line {
    /// Where it crosses its axis.
    pub at: f64,
    /// The legend entry; empty for none.
    pub label: String,
    /// Its colour.
    pub colour: RGBColor,
}

/// A marker line.
pub fn line(at: f64, label: impl Into<String>, colour: RGBColor) -> Line {
    Line {
        at,
        label: label.into(),
        colour,
    }
}

/// A labelled point of a [`Chart`].
#[derive(Clone, Debug)]
pub struct Mark {
    /// Its abscissa.
    pub x: f64,
    /// Its ordinate.
    pub y: f64,
    /// The text written on its upper right.
    pub text: String,
    /// Its colour.
    pub colour: RGBColor,
}

/// A labelled point.
pub fn mark(x: f64, y: f64, text: impl Into<String>, colour: RGBColor) -> Mark {
    Mark {
        x,
        y,
        text: text.into(),
        colour,
    }
}

/// A line chart: curves, marker lines and marks, clipped to an x range.
pub struct Chart<'a> {
    /// The caption.
    pub title: String,
    /// The x-axis description.
    pub x_desc: &'a str,
    /// The y-axis description.
    pub y_desc: &'a str,
    /// The x range.
    pub x: (f64, f64),
    /// The y range; `None` fits the curves, lines and marks (from 0 when
    /// they start near it).
    pub y: Option<(f64, f64)>,
    /// The curves.
    pub curves: Vec<Curve>,
    /// Vertical marker lines.
    pub vlines: Vec<Line>,
    /// Horizontal marker lines.
    pub hlines: Vec<Line>,
    /// Labelled points.
    pub marks: Vec<Mark>,
    /// Where the legend goes (drawn when anything is labelled).
    pub legend: SeriesLabelPosition,
    /// Shaded bands, drawn under the curves.
    pub bands: Vec<Band>,
}

/// A shaded band between two curves: `(x, low, high)` points.
#[derive(Clone, Debug, PartialEq)]
pub struct Band {
    /// The legend entry; empty for none.
    pub label: String,
    /// Its colour (drawn pale).
    pub colour: RGBColor,
    /// Its points, in order of `x`.
    pub points: Vec<(f64, f64, f64)>,
}

impl<'a> Chart<'a> {
    /// An empty chart over the x range `x`, legend upper right.
    pub fn new(title: impl Into<String>, x_desc: &'a str, y_desc: &'a str, x: (f64, f64)) -> Self {
        Chart {
            title: title.into(),
            x_desc,
            y_desc,
            x,
            y: None,
            curves: Vec::new(),
            vlines: Vec::new(),
            hlines: Vec::new(),
            marks: Vec::new(),
            legend: SeriesLabelPosition::UpperRight,
            bands: Vec::new(),
        }
    }

    /// Draw the chart on `area`.
    pub fn draw(&self, area: &Area<'_>) -> DrawResult {
        let curves: Vec<Curve> = self
            .curves
            .iter()
            .map(|c| Curve {
                points: clip(&c.points, self.x),
                ..c.clone()
            })
            .collect();
        let y = self.y.unwrap_or_else(|| {
            let ys = curves
                .iter()
                .flat_map(|c| c.points.iter().map(|p| p.1))
                .chain(self.hlines.iter().map(|l| l.at))
                .chain(self.marks.iter().map(|m| m.y));
            let (lo, hi) = span(ys, 0.06);
            (if lo > 0.0 && lo < 0.3 * hi { 0.0 } else { lo }, hi)
        });
        let mut chart = frame(area, &self.title, self.x, y)?;
        t!(chart
            .configure_mesh()
            .x_desc(self.x_desc)
            .y_desc(self.y_desc)
            .label_style((FONT, 14))
            .axis_desc_style((FONT, 16))
            .light_line_style(RGBColor(240, 240, 240))
            .bold_line_style(RGBColor(215, 215, 215))
            .x_labels(10)
            .y_labels(8)
            .x_label_formatter(&|v| tick(*v, self.x.1 - self.x.0))
            .y_label_formatter(&|v| tick(*v, y.1 - y.0))
            .draw());
        if y.0 < 0.0 && y.1 > 0.0 {
            t!(chart.draw_series(LineSeries::new(
                vec![(self.x.0, 0.0), (self.x.1, 0.0)],
                GREY.stroke_width(1)
            )));
        }
        let x = self.x;
        let lines = self
            .vlines
            .iter()
            .map(|l| (l, vec![(l.at, y.0), (l.at, y.1)]))
            .chain(
                self.hlines
                    .iter()
                    .map(|l| (l, vec![(x.0, l.at), (x.1, l.at)])),
            );
        for (l, ends) in lines {
            let c = l.colour;
            let s = t!(chart.draw_series(DashedLineSeries::new(ends, 5, 4, c.stroke_width(1))));
            if !l.label.is_empty() {
                s.label(l.label.clone())
                    .legend(move |(x, y)| dashed_legend!(x, y, c));
            }
        }
        for b in &self.bands {
            let inside: Vec<&(f64, f64, f64)> = b
                .points
                .iter()
                .filter(|p| p.0 >= x.0 && p.0 <= x.1 && p.1.is_finite() && p.2.is_finite())
                .collect();
            let outline: Vec<(f64, f64)> = inside
                .iter()
                .map(|p| (p.0, p.2.min(y.1)))
                .chain(inside.iter().rev().map(|p| (p.0, p.1.max(y.0))))
                .collect();
            let c = b.colour;
            let s =
                t!(chart.draw_series(std::iter::once(Polygon::new(outline, c.mix(0.25).filled()))));
            if !b.label.is_empty() {
                s.label(b.label.clone()).legend(move |(x, y)| {
                    Rectangle::new([(x, y - 5), (x + 22, y + 5)], c.mix(0.25).filled())
                });
            }
        }
        for c in &curves {
            let colour = c.colour;
            let style = colour.stroke_width(c.width);
            let w = c.width;
            let s = if c.dashed {
                t!(chart.draw_series(DashedLineSeries::new(c.points.clone(), 7, 4, style)))
            } else {
                t!(chart.draw_series(LineSeries::new(c.points.clone(), style)))
            };
            if !c.label.is_empty() {
                if c.dashed {
                    s.label(c.label.clone())
                        .legend(move |(x, y)| dashed_legend!(x, y, colour));
                } else {
                    s.label(c.label.clone()).legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 22, y)], colour.stroke_width(w))
                    });
                }
            }
        }
        for m in &self.marks {
            let c = m.colour;
            t!(chart.draw_series(std::iter::once(Circle::new((m.x, m.y), 5, c.filled()))));
            let style = TextStyle::from((FONT, 16).into_font())
                .color(&c)
                .pos(Pos::new(HPos::Left, VPos::Bottom));
            t!(chart.draw_series(std::iter::once(Text::new(
                m.text.clone(),
                (m.x, m.y),
                style
            ))));
        }
        let labelled = curves.iter().any(|c| !c.label.is_empty())
            || self.bands.iter().any(|b| !b.label.is_empty())
            || self
                .vlines
                .iter()
                .chain(&self.hlines)
                .any(|l| !l.label.is_empty());
        if labelled {
            let labels: Vec<String> = self
                .vlines
                .iter()
                .chain(&self.hlines)
                .map(|l| l.label.clone())
                .chain(self.bands.iter().map(|b| b.label.clone()))
                .chain(curves.iter().map(|c| c.label.clone()))
                .filter(|l| !l.is_empty())
                .collect();
            let mut obstacles = Vec::new();
            for c in &curves {
                obstacles.extend(
                    pixels(&chart, &c.points, true)
                        .into_iter()
                        .map(|(x, y)| (x, y, 1)),
                );
            }
            for m in &self.marks {
                // The dot, and its text to the upper right (16 px, about 9 px a glyph).
                let (x, y) = pixels(&chart, &[(m.x, m.y)], false)
                    .first()
                    .copied()
                    .unwrap_or((i32::MIN, i32::MIN));
                let len = 9 * m.text.chars().count() as i32;
                for dx in (0..=len).step_by(6) {
                    obstacles.extend([(x + dx, y, 1), (x + dx, y - 8, 1), (x + dx, y - 16, 1)]);
                }
            }
            let area = chart.plotting_area().dim_in_pixel();
            let at = clear_position(self.legend.clone(), &labels, &obstacles, area);
            legend(&mut chart, at)?;
        }
        Ok(())
    }
}

impl Panel for Chart<'_> {
    fn draw_on(&self, area: &Area<'_>) -> DrawResult {
        self.draw(area)
    }
}
