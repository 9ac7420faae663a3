//! The chart layer of every SVG figure: `hbond plot`, the paper figures and
//! the work-precision study.
//!
//! A figure is an SVG file ([`svg`], or [`figure`] with a title line) whose
//! drawing area is split into panels; a panel is a [`Chart`] (curves,
//! vertical and horizontal marker [`Line`]s, labelled [`Mark`]s), a
//! [`FailureMap`] (orientation against strain at failure) or a
//! [`ForcePlane`] (contact 1 in the (Fn, Ft) plane with the bond strength
//! box and the Coulomb lines). Colours: a few named ones, a [`palette`] for
//! overlaid curves and one colour per failure mode ([`ModeColours`]).
//!
//! Text is written as SVG `<text>` elements in a generic `sans-serif`
//! family, so no font is needed to draw the figures, only to view them.

use hbond_core::params::Material;
use hbond_core::FailureMode;
use plotters::coord::types::RangedCoordf64;
use plotters::coord::{CoordTranslate, Shift};
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::path::Path;

/// A drawing area of an SVG figure.
pub type Area<'a> = DrawingArea<SVGBackend<'a>, Shift>;

/// The result of drawing: an error is a message.
pub type DrawResult = Result<(), String>;

/// `t!(x)`: `x?`, any drawing error turned into its message (exported for
/// the figures of `hbond-paper`, which draw on this layer).
#[macro_export]
#[doc(hidden)]
macro_rules! t {
    ($e:expr) => {
        $e.map_err(|e| e.to_string())?
    };
}
pub use crate::t;

/// The legend glyph of a dashed line: three dashes (a macro, as the
/// composed element's type depends on the backend).
macro_rules! dashed_legend {
    ($x:expr, $y:expr, $c:expr) => {{
        let st = $c.stroke_width(2);
        EmptyElement::at(($x, $y))
            + PathElement::new(vec![(0, 0), (5, 0)], st)
            + PathElement::new(vec![(8, 0), (13, 0)], st)
            + PathElement::new(vec![(16, 0), (21, 0)], st)
    }};
}

// ----------------------------------------------------------------- colours

/// The font family of every text.
pub const FONT: &str = "sans-serif";
/// Near-black, for a single curve and a collapsed cell.
pub const INK: RGBColor = RGBColor(20, 20, 20);
/// Grey, for axes, frames and secondary marks.
pub const GREY: RGBColor = RGBColor(130, 130, 130);
/// Light grey, for an intact bond.
pub const LIGHT: RGBColor = RGBColor(200, 200, 200);
/// The bonded (cemented) specimen.
pub const BONDED: RGBColor = RGBColor(30, 30, 30);
/// The unbonded (reference) specimen.
pub const UNBONDED: RGBColor = RGBColor(120, 120, 120);
/// Blue.
pub const BLUE: RGBColor = RGBColor(30, 90, 200);
/// Red.
pub const RED: RGBColor = RGBColor(200, 40, 40);
/// Green.
pub const GREEN: RGBColor = RGBColor(20, 140, 60);
/// Orange.
pub const ORANGE: RGBColor = RGBColor(230, 130, 20);
/// Purple, for the bond strengths.
pub const PURPLE: RGBColor = RGBColor(150, 60, 160);

/// One colour per failure mode.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ModeColours {
    /// Compression.
    pub compression: RGBColor,
    /// Traction.
    pub traction: RGBColor,
    /// Shear.
    pub shear: RGBColor,
}

impl ModeColours {
    /// The colour of `mode`.
    pub fn of(&self, mode: FailureMode) -> RGBColor {
        match mode {
            FailureMode::Compression => self.compression,
            FailureMode::Traction => self.traction,
            FailureMode::Shear => self.shear,
        }
    }

    /// `(mode, colour)` for the given modes, in that order.
    pub fn pairs(&self, modes: &[FailureMode]) -> Vec<(FailureMode, RGBColor)> {
        modes.iter().map(|&m| (m, self.of(m))).collect()
    }
}

/// The mode colours of every figure (those of the paper's Fig. 16):
/// compression green, shear light blue, traction red.
pub const MODES: ModeColours = ModeColours {
    compression: RGBColor(0, 110, 50),
    traction: RGBColor(215, 40, 40),
    shear: RGBColor(60, 160, 230),
};

/// The mode colours of the paper's Fig. 12: compression red, traction blue.
pub const MODES_FIG12: ModeColours = ModeColours {
    compression: RGBColor(215, 40, 40),
    traction: RGBColor(30, 80, 200),
    shear: GREEN,
};

/// The colour of a failure mode ([`MODES`]).
pub fn mode_colour(mode: FailureMode) -> RGBColor {
    MODES.of(mode)
}

/// The `i`-th of ten distinct colours, for overlaid curves (cycling).
pub fn palette(i: usize) -> RGBColor {
    const P: [RGBColor; 10] = [
        RGBColor(31, 119, 180),
        RGBColor(255, 127, 14),
        RGBColor(44, 160, 44),
        RGBColor(214, 39, 40),
        RGBColor(148, 103, 189),
        RGBColor(140, 86, 75),
        RGBColor(227, 119, 194),
        RGBColor(80, 80, 80),
        RGBColor(188, 189, 34),
        RGBColor(23, 190, 207),
    ];
    P[i % P.len()]
}

/// The `i`-th of five pale colours, for shaded bands (cycling).
pub fn pale(i: usize) -> RGBColor {
    const P: [RGBColor; 5] = [
        RGBColor(170, 200, 240),
        RGBColor(200, 200, 200),
        RGBColor(240, 180, 210),
        RGBColor(180, 230, 230),
        RGBColor(220, 220, 150),
    ];
    P[i % P.len()]
}

// ------------------------------------------------------------------ ranges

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

// ------------------------------------------------------------------ figure

/// Write an SVG figure of `size` pixels, white, drawn by `draw`.
pub fn svg(
    path: &Path,
    size: (u32, u32),
    draw: impl FnOnce(&Area<'_>) -> DrawResult,
) -> DrawResult {
    let root = SVGBackend::new(path, size).into_drawing_area();
    t!(root.fill(&WHITE));
    draw(&root)?;
    t!(root.present());
    Ok(())
}

/// [`svg`] with a title line; `draw` draws below it.
pub fn figure(
    path: &Path,
    size: (u32, u32),
    title: &str,
    draw: impl FnOnce(&Area<'_>) -> DrawResult,
) -> DrawResult {
    svg(path, size, |root| {
        let area = t!(root.titled(title, (FONT, 22)));
        draw(&area)
    })
}

/// A legend swatch drawn straight on an area: a box filled with `fill`, a
/// grey frame, and `label` on its right; `at` is its top-left corner.
pub fn swatch(area: &Area<'_>, at: (i32, i32), fill: ShapeStyle, label: &str) -> DrawResult {
    let (cx, cy) = at;
    t!(area.draw(&Rectangle::new([(cx, cy), (cx + 26, cy + 16)], fill)));
    t!(area.draw(&Rectangle::new(
        [(cx, cy), (cx + 26, cy + 16)],
        GREY.stroke_width(1)
    )));
    t!(area.draw(&Text::new(label, (cx + 34, cy + 1), (FONT, 15))));
    Ok(())
}

/// A panel of a figure: a [`Chart`], a [`FailureMap`] or a [`ForcePlane`].
pub trait Panel {
    /// Draw the panel on `area`.
    fn draw_on(&self, area: &Area<'_>) -> DrawResult;
}

/// A figure of two panels side by side, the left one `split` pixels wide,
/// below a title line if there is one.
pub fn side_by_side(
    path: &Path,
    size: (u32, u32),
    title: Option<&str>,
    split: u32,
    left: &dyn Panel,
    right: &dyn Panel,
) -> DrawResult {
    let draw = |a: &Area<'_>| {
        let (l, r) = a.split_horizontally(split);
        left.draw_on(&l)?;
        right.draw_on(&r)
    };
    match title {
        Some(title) => figure(path, size, title, draw),
        None => svg(path, size, draw),
    }
}

/// The frame of a panel: its caption and its axes over `x` and `y`.
/// The font size of a caption that fits `width` pixels: 19, smaller (down
/// to 11) for a long one. Glyphs of `sans-serif` average about 0.5 em.
fn caption_size(title: &str, width: u32) -> f64 {
    let n = title.chars().count().max(1) as f64;
    (f64::from(width) / (0.5 * n)).clamp(11.0, 19.0)
}

/// The legend box of `labels` as plotters lays it out with [`legend`]'s
/// style (font 14, a margin of 10 and 30 pixels for the glyphs): its
/// width and height \[px\].
fn legend_size(labels: &[String]) -> (i32, i32) {
    let style: TextStyle = (FONT, 14).into_font().into();
    let mut text = MultiLineText::<(i32, i32), &str>::new((0, 0), style);
    for l in labels {
        text.push_line(l.as_str());
    }
    let (w, h) = text
        .estimate_dimension()
        .unwrap_or((9 * 30, 18 * labels.len() as i32));
    (w + 30 + 20, h + 20)
}

/// The legend's position: `preferred` when its box hides none of
/// `obstacles` (pixels in the plotting area, each with a weight: a data
/// point outweighs a marker line), else the corner or side that hides the
/// least, so that a legend never sits on data it could avoid.
fn clear_position(
    preferred: SeriesLabelPosition,
    labels: &[String],
    obstacles: &[(i32, i32, u32)],
    area: (u32, u32),
) -> SeriesLabelPosition {
    use SeriesLabelPosition::*;
    let (w, h) = legend_size(labels);
    let (aw, ah) = (area.0 as i32, area.1 as i32);
    let corner = |p: &SeriesLabelPosition| -> (i32, i32) {
        let x = match p {
            UpperLeft | MiddleLeft | LowerLeft => 5,
            UpperMiddle | MiddleMiddle | LowerMiddle => (aw - w) / 2,
            _ => aw - w - 5,
        };
        let y = match p {
            UpperLeft | UpperMiddle | UpperRight => 5,
            MiddleLeft | MiddleMiddle | MiddleRight => (ah - h) / 2,
            _ => ah - h - 5,
        };
        (x, y)
    };
    let hidden = |p: &SeriesLabelPosition| {
        let (x, y) = corner(p);
        obstacles
            .iter()
            .filter(|o| o.0 >= x - 4 && o.0 <= x + w + 4 && o.1 >= y - 4 && o.1 <= y + h + 4)
            .map(|o| u64::from(o.2))
            .sum::<u64>()
    };
    let candidates = [
        preferred,
        UpperRight,
        UpperLeft,
        LowerRight,
        LowerLeft,
        MiddleRight,
        MiddleLeft,
        UpperMiddle,
        LowerMiddle,
    ];
    let mut best = (u64::MAX, 0);
    for (i, c) in candidates.iter().enumerate() {
        let n = hidden(c);
        if n < best.0 {
            best = (n, i);
        }
        if n == 0 {
            break;
        }
    }
    candidates[best.1].clone()
}

/// The pixels (in the plotting area) of the points `p`, and of points
/// every 3 pixels between consecutive ones when `joined` (a curve).
fn pixels(
    chart: &ChartContext<'_, SVGBackend<'_>, Cartesian2d<RangedCoordf64, RangedCoordf64>>,
    p: &[(f64, f64)],
    joined: bool,
) -> Vec<(i32, i32)> {
    let base = chart.plotting_area().get_base_pixel();
    let px: Vec<(i32, i32)> = p
        .iter()
        .filter(|q| q.0.is_finite() && q.1.is_finite())
        .map(|q| {
            let (x, y) = chart.as_coord_spec().translate(q);
            (x - base.0, y - base.1)
        })
        .collect();
    if !joined {
        return px;
    }
    let mut out = Vec::with_capacity(px.len());
    for (i, &a) in px.iter().enumerate() {
        out.push(a);
        if let Some(&b) = px.get(i + 1) {
            let n = ((b.0 - a.0).abs().max((b.1 - a.1).abs()) / 3).min(2000);
            for k in 1..n {
                let f = f64::from(k) / f64::from(n);
                out.push((
                    a.0 + (f * f64::from(b.0 - a.0)) as i32,
                    a.1 + (f * f64::from(b.1 - a.1)) as i32,
                ));
            }
        }
    }
    out
}

fn frame<'a, 'b>(
    area: &'a Area<'b>,
    title: &str,
    x: (f64, f64),
    y: (f64, f64),
) -> Result<ChartContext<'a, SVGBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>, String> {
    let size = caption_size(title, area.dim_in_pixel().0.saturating_sub(28));
    Ok(t!(ChartBuilder::on(area)
        .caption(title, (FONT, size))
        .margin(14)
        .x_label_area_size(48)
        .y_label_area_size(72)
        .build_cartesian_2d(x.0..x.1, y.0..y.1)))
}

// ------------------------------------------------------------------- chart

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

/// The legend box of a chart.
fn legend<'a, 'b: 'a, CT: CoordTranslate>(
    chart: &mut ChartContext<'a, SVGBackend<'b>, CT>,
    position: SeriesLabelPosition,
) -> DrawResult {
    t!(chart
        .configure_series_labels()
        .position(position)
        .label_font((FONT, 14))
        .background_style(WHITE.mix(0.9))
        .border_style(GREY)
        .draw());
    Ok(())
}

// ------------------------------------------------------------- failure map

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

// ------------------------------------------------------------- force plane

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

impl Panel for Chart<'_> {
    fn draw_on(&self, area: &Area<'_>) -> DrawResult {
        self.draw(area)
    }
}

impl Panel for FailureMap<'_> {
    fn draw_on(&self, area: &Area<'_>) -> DrawResult {
        self.draw(area)
    }
}

impl Panel for ForcePlane {
    fn draw_on(&self, area: &Area<'_>) -> DrawResult {
        self.draw(area)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spans_are_never_empty() {
        assert_eq!(span([], 0.1), (0.0, 1.0));
        let (a, b) = span([2.0, 2.0], 0.1);
        assert!(a < 2.0 && b > 2.0);
        assert_eq!(span([f64::NAN, 1.0, 3.0, f64::INFINITY], 0.5), (0.0, 4.0));
        assert_eq!(span0([1.0, 3.0], 0.0), (0.0, 3.0));
        assert_eq!(span0([-1.0, 3.0], 0.0), (-1.0, 3.0));
    }

    #[test]
    fn ticks_have_the_decimals_of_the_axis() {
        assert_eq!(tick(600.0, 1000.0), "600");
        assert_eq!(tick(0.24, 1.0), "0.2");
        assert_eq!(tick(0.25, 0.5), "0.25");
        assert_eq!(tick(-0.0001, 1.0), "0.0");
    }

    #[test]
    fn clipping_keeps_one_point_beyond_each_end() {
        let p: Vec<(f64, f64)> = (0..10).map(|i| (i as f64, i as f64)).collect();
        let c = clip(&p, (2.5, 5.5));
        assert_eq!(
            c,
            [(2.5, 2.0), (3.0, 3.0), (4.0, 4.0), (5.0, 5.0), (5.5, 6.0)]
        );
    }

    #[test]
    fn mode_colours_are_distinct() {
        for pal in [MODES, MODES_FIG12] {
            let c: Vec<RGBColor> = FailureMode::ALL.iter().map(|&m| pal.of(m)).collect();
            assert!(c[0] != c[1] && c[1] != c[2] && c[0] != c[2]);
        }
        assert_eq!(palette(0), palette(10));
        assert_eq!(mode_colour(FailureMode::Shear), MODES.shear);
    }
}
