//! The figure and its panels: an SVG file ([`svg`], [`figure`] with a
//! title line, [`side_by_side`] for two [`Panel`]s), legend swatches, and
//! what the panels share: their frame and caption, the pixels of their
//! points and the placement of their legend clear of the curves.

use super::colour::{FONT, GREY};
use super::{Area, DrawResult};
use plotters::coord::types::RangedCoordf64;
use plotters::coord::CoordTranslate;
use plotters::prelude::*;
use std::path::Path;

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

/// A panel of a figure: a [`Chart`](super::Chart), a [`FailureMap`](super::FailureMap) or a
/// [`ForcePlane`](super::ForcePlane).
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

/// The font size of a caption that fits `width` pixels: 19, smaller (down
/// to 11) for a long one. Glyphs of `sans-serif` average about 0.5 em.
pub(super) fn caption_size(title: &str, width: u32) -> f64 {
    let n = title.chars().count().max(1) as f64;
    (f64::from(width) / (0.5 * n)).clamp(11.0, 19.0)
}

/// The legend box of `labels` as plotters lays it out with [`legend`]'s
/// style (font 14, a margin of 10 and 30 pixels for the glyphs): its
/// width and height \[px\].
pub(super) fn legend_size(labels: &[String]) -> (i32, i32) {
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
pub(super) fn clear_position(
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
pub(super) fn pixels(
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

/// The frame of a panel: its caption and its axes over `x` and `y`.
pub(super) fn frame<'a, 'b>(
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

/// The legend box of a chart.
pub(super) fn legend<'a, 'b: 'a, CT: CoordTranslate>(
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
