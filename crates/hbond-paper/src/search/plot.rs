//! The figures of a search: the maps of where statements hold over
//! (α0, `kt/kn`) ([`draw_map`]) and the Pareto figure of the statements on
//! the specimen against those on the cells ([`draw_pareto`]).

use super::file::Row;
use super::front::{pareto, ranked};
use super::grid::{short, ParamSet};
use crate::statements::{self, Scale, Verdict, STATEMENTS};
use hbond_figures::chart::{figure, t, Area, DrawResult, FONT, GREY, INK};
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::collections::HashMap;
use std::path::Path;

/// A panel of the map: a title and the statements that must all hold.
#[derive(Clone, Debug)]
pub struct MapPanel {
    /// The title.
    pub title: String,
    /// The ids of the statements (all must be `Yes`); empty: the number of
    /// statements reproduced.
    pub ids: Vec<&'static str>,
}

/// The map of where statements hold: one panel per [`MapPanel`], α0 along
/// x and `kt/kn` along y; each cell is coloured by the share of the rows
/// of that (α0, `kt/kn`) (over `knb/knp`, `g` and the volume) on which every
/// statement of the panel holds, and marked with the share in %. A panel
/// without statements shows the most statements reproduced by one row of
/// the cell, coloured from the fewest to the most. The cells of `marks`
/// (α0, `kt/kn`) are framed in black on every panel, and named in the key.
pub fn draw_map(
    path: &Path,
    title: &str,
    rows: &[Row],
    panels: &[MapPanel],
    marks: &[(f64, f64, &str)],
) -> DrawResult {
    let ok = ranked(rows);
    let mut alphas: Vec<f64> = ok.iter().map(|r| r.set.alpha0).collect();
    let mut kts: Vec<f64> = ok.iter().map(|r| r.set.kt_kn).collect();
    for v in [&mut alphas, &mut kts] {
        v.sort_by(f64::total_cmp);
        v.dedup();
    }
    if alphas.is_empty() || kts.is_empty() {
        return Err("no rows to map".into());
    }
    let axes = MapAxes { alphas, kts };
    let cols = 2usize;
    let nrows = panels.len().div_ceil(cols);
    let (pw, ph) = (900u32, 420u32);
    let size = (pw * cols as u32, ph * nrows as u32 + 90);
    // The range of the most statements reproduced in one cell.
    let mut most: HashMap<(usize, usize), usize> = HashMap::new();
    for r in &ok {
        let e = most.entry(axes.cell_of(r)).or_insert(0);
        *e = (*e).max(r.score().0);
    }
    let lo = most.values().copied().min().unwrap_or(0);
    let hi = most.values().copied().max().unwrap_or(1).max(lo + 1);
    figure(path, size, title, |a| {
        let (grid, key) = a.split_vertically(ph * nrows as u32);
        let areas = grid.split_evenly((nrows, cols));
        for (panel, area) in panels.iter().zip(areas.iter()) {
            draw_map_panel(area, panel, &ok, &axes, (lo, hi), marks)?;
        }
        draw_map_key(&key, marks)
    })
}

/// The axes of the map: the α0 and the `kt/kn` of the rows, sorted.
struct MapAxes {
    alphas: Vec<f64>,
    kts: Vec<f64>,
}

impl MapAxes {
    /// The (column, row) of the cell of `r`.
    fn cell_of(&self, r: &Row) -> (usize, usize) {
        (
            self.alphas
                .iter()
                .position(|&a| a == r.set.alpha0)
                .unwrap_or(0),
            self.kts.iter().position(|&k| k == r.set.kt_kn).unwrap_or(0),
        )
    }
}

/// One panel of [`draw_map`] on `area`: its cells, coloured and marked, and
/// the frames of `marks`; `(lo, hi)` is the range of the most statements
/// reproduced in one cell, for a panel without statements.
fn draw_map_panel(
    area: &Area<'_>,
    panel: &MapPanel,
    ok: &[&Row],
    axes: &MapAxes,
    (lo, hi): (usize, usize),
    marks: &[(f64, f64, &str)],
) -> DrawResult {
    let (alphas, kts) = (&axes.alphas, &axes.kts);
    let idx: Vec<usize> = panel
        .ids
        .iter()
        .filter_map(|id| statements::index(id))
        .collect();
    // (holding, total) per cell, or the most reproduced.
    let mut cells: HashMap<(usize, usize), (usize, usize)> = HashMap::new();
    for r in ok {
        let e = cells.entry(axes.cell_of(r)).or_insert((0, 0));
        if idx.is_empty() {
            e.0 = e.0.max(r.score().0);
        } else {
            e.1 += 1;
            if idx.iter().all(|&i| r.verdicts[i] == Verdict::Yes) {
                e.0 += 1;
            }
        }
    }
    let mut chart = t!(ChartBuilder::on(area)
        .caption(&panel.title, (FONT, 17))
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(56)
        .build_cartesian_2d(
            -0.5..alphas.len() as f64 - 0.5,
            -0.5..kts.len() as f64 - 0.5
        ));
    t!(chart
        .configure_mesh()
        .disable_mesh()
        .x_desc("opening angle α0 [°]")
        .y_desc("kt/kn")
        .x_labels(alphas.len())
        .y_labels(kts.len())
        .x_label_formatter(&|x| {
            let i = x.round();
            if (x - i).abs() < 1e-6 && i >= 0.0 && (i as usize) < alphas.len() {
                let a = alphas[i as usize];
                if a.fract() == 0.0 && (a as i64) % 2 == 0 {
                    return format!("{a}");
                }
            }
            String::new()
        })
        .y_label_formatter(&|y| {
            let i = y.round();
            if (y - i).abs() < 1e-6 && i >= 0.0 && (i as usize) < kts.len() {
                format!("{}", kts[i as usize])
            } else {
                String::new()
            }
        })
        .label_style((FONT, 13))
        .axis_desc_style((FONT, 14))
        .draw());
    for (&(i, j), &(n, tot)) in &cells {
        let share = if idx.is_empty() {
            (0.05 + 0.95 * (n.saturating_sub(lo)) as f64 / (hi - lo) as f64).min(1.0)
        } else {
            n as f64 / tot.max(1) as f64
        };
        let fill = heat(share);
        let (x, y) = (i as f64, j as f64);
        t!(chart.draw_series(std::iter::once(Rectangle::new(
            [(x - 0.5, y - 0.5), (x + 0.5, y + 0.5)],
            fill.filled()
        ))));
        let text = if idx.is_empty() {
            format!("{n}")
        } else if n == 0 {
            String::new()
        } else {
            format!("{:.0}", 100.0 * share)
        };
        let style = TextStyle::from((FONT, 10).into_font())
            .color(if share > 0.6 { &WHITE } else { &INK })
            .pos(Pos::new(HPos::Center, VPos::Center));
        t!(chart.draw_series(std::iter::once(Text::new(text, (x, y), style))));
    }
    for &(a, k, _) in marks {
        let (Some(i), Some(j)) = (
            alphas.iter().position(|&x| (x - a).abs() < 1e-9),
            kts.iter().position(|&x| (x - k).abs() < 1e-9),
        ) else {
            continue;
        };
        let (x, y) = (i as f64, j as f64);
        t!(chart.draw_series(std::iter::once(Rectangle::new(
            [(x - 0.5, y - 0.5), (x + 0.5, y + 0.5)],
            INK.stroke_width(3)
        ))));
    }
    Ok(())
}

/// The key under the panels of [`draw_map`]: what a cell shows, the cells
/// of `marks` named, and the colour scale.
fn draw_map_key(key: &Area<'_>, marks: &[(f64, f64, &str)]) -> DrawResult {
    let style = TextStyle::from((FONT, 15).into_font()).color(&GREY);
    let named: Vec<String> = marks
        .iter()
        .map(|(a, k, l)| format!("{l} (α0 = {}°, kt/kn = {})", short(*a), short(*k)))
        .collect();
    t!(key.draw(&Text::new(
        "Each cell: one (α0, kt/kn); the number is the share [%] of its sets (knb/knp, g, cell volume) \
         on which every statement of the panel holds (white: none); first panel: the most statements \
         reproduced by one set.",
        (30, 8),
        style.clone()
    )));
    t!(key.draw(&Text::new(
        format!("Framed: {}.", named.join("; ")),
        (30, 28),
        style.clone()
    )));
    for (k, s) in [0.0, 0.25, 0.5, 0.75, 1.0].iter().enumerate() {
        let x = 30 + 110 * k as i32;
        t!(key.draw(&Rectangle::new([(x, 50), (x + 30, 70)], heat(*s).filled())));
        t!(key.draw(&Rectangle::new(
            [(x, 50), (x + 30, 70)],
            GREY.stroke_width(1)
        )));
        t!(key.draw(&Text::new(
            format!("{:.0} %", 100.0 * s),
            (x + 36, 53),
            (FONT, 14)
        )));
    }
    Ok(())
}

/// A colour from white (0) through yellow and orange to dark red (1).
fn heat(s: f64) -> RGBColor {
    if s <= 0.0 {
        return WHITE;
    }
    let s = s.clamp(0.0, 1.0);
    let stops = [
        (0.0, (255.0, 245.0, 200.0)),
        (0.35, (250.0, 200.0, 90.0)),
        (0.7, (225.0, 100.0, 40.0)),
        (1.0, (140.0, 20.0, 30.0)),
    ];
    let i = stops.iter().rposition(|(x, _)| *x <= s).unwrap_or(0).min(2);
    let (x0, c0) = stops[i];
    let (x1, c1) = stops[i + 1];
    let f = (s - x0) / (x1 - x0);
    let m = |a: f64, b: f64| (a + f * (b - a)).round() as u8;
    RGBColor(m(c0.0, c1.0), m(c0.1, c1.1), m(c0.2, c1.2))
}

/// The Pareto figure: every row as a disc (statements on the specimen
/// against statements on the cells reproduced; its area, the number of
/// rows with those counts), the front joined and labelled (with the count
/// at the directions of `verified` where a row of it has the set), the
/// most statements each scale has as dashed lines, and the sets of `marks`
/// circled and named.
pub fn draw_pareto(
    path: &Path,
    title: &str,
    rows: &[Row],
    verified: &[Row],
    marks: &[(ParamSet, &str)],
) -> DrawResult {
    let ok = ranked(rows);
    let front = pareto(rows);
    let testable = |scale: Scale| {
        STATEMENTS
            .iter()
            .filter(|s| s.scale == scale && s.testable())
            .count() as f64
    };
    let (sp, ce) = (testable(Scale::Specimen), testable(Scale::Cells));
    let obj = |r: &Row| {
        (
            r.yes_on(Scale::Specimen) as f64,
            r.yes_on(Scale::Cells) as f64,
        )
    };
    figure(path, (1300, 820), title, |a| {
        let mut chart = t!(ChartBuilder::on(a)
            .margin(20)
            .x_label_area_size(50)
            .y_label_area_size(60)
            .build_cartesian_2d(-0.5..sp + 1.0, -0.5..ce + 1.0));
        t!(chart
            .configure_mesh()
            .x_desc("statements on the specimen reproduced (Figs. 9–15)")
            .y_desc("statements on the cells reproduced (Figs. 16–21)")
            .x_labels(sp as usize / 2 + 2)
            .y_labels(ce as usize / 2 + 2)
            .x_label_formatter(&|v| format!("{v:.0}"))
            .y_label_formatter(&|v| format!("{v:.0}"))
            .label_style((FONT, 14))
            .axis_desc_style((FONT, 16))
            .light_line_style(RGBColor(240, 240, 240))
            .draw());
        let dash = |from: (f64, f64), to: (f64, f64)| {
            DashedLineSeries::new(vec![from, to], 6, 4, GREY.stroke_width(1))
        };
        t!(chart.draw_series(dash((sp, -0.5), (sp, ce + 1.0))));
        t!(chart.draw_series(dash((-0.5, ce), (sp + 1.0, ce))));
        let small = TextStyle::from((FONT, 13).into_font()).color(&GREY);
        t!(chart.draw_series(std::iter::once(Text::new(
            format!("all {ce:.0} testable statements on the cells"),
            (0.0, ce + 0.1),
            small.clone().pos(Pos::new(HPos::Left, VPos::Bottom))
        ))));
        t!(chart.draw_series(std::iter::once(Text::new(
            format!("all {sp:.0} testable statements on the specimen "),
            (sp, 1.0),
            small.pos(Pos::new(HPos::Right, VPos::Bottom))
        ))));
        let mut at: HashMap<(usize, usize), usize> = HashMap::new();
        for r in &ok {
            *at.entry((r.yes_on(Scale::Specimen), r.yes_on(Scale::Cells)))
                .or_insert(0) += 1;
        }
        for (&(x, y), &n) in &at {
            let rad = (2.0 + 2.0 * (n as f64).sqrt()).min(24.0) as i32;
            t!(chart.draw_series(std::iter::once(Circle::new(
                (x as f64, y as f64),
                rad,
                RGBColor(60, 120, 200).mix(0.35).filled()
            ))));
        }
        let pts: Vec<(f64, f64)> = front.iter().map(|r| obj(r)).collect();
        t!(chart.draw_series(LineSeries::new(pts.clone(), RED.stroke_width(2))));
        for (r, p) in front.iter().zip(&pts) {
            t!(chart.draw_series(std::iter::once(Circle::new(*p, 5, RED.filled()))));
            let again = verified
                .iter()
                .find(|v| v.set == r.set)
                .map_or(String::new(), |v| {
                    format!(" ({} at {} directions)", v.score().0, v.directions)
                });
            let label = format!(" {} yes{again}: {} ", r.score().0, r.set.label());
            // Right of the point in the left half, left of it in the right half.
            let h = if p.0 > 0.6 * sp {
                HPos::Right
            } else {
                HPos::Left
            };
            let style = TextStyle::from((FONT, 13).into_font())
                .color(&INK)
                .pos(Pos::new(h, VPos::Bottom));
            t!(chart.draw_series(std::iter::once(Text::new(label, *p, style))));
        }
        for (k, (set, name)) in marks.iter().enumerate() {
            let Some(r) = ok.iter().find(|r| r.set == *set) else {
                continue;
            };
            let p = obj(r);
            t!(chart.draw_series(std::iter::once(Circle::new(p, 9, INK.stroke_width(2)))));
            let style = TextStyle::from((FONT, 13).into_font())
                .color(&INK)
                .pos(Pos::new(HPos::Right, VPos::Top));
            let y = p.1 - 0.35 - 0.45 * k as f64;
            t!(chart.draw_series(std::iter::once(Text::new(
                format!(
                    "{name}: {} yes at {} directions ",
                    r.score().0,
                    r.directions
                ),
                (p.0 - 0.2, y),
                style
            ))));
        }
        Ok(())
    })
}
