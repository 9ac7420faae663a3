//! The H-cells: Fig. 16 (the bond failure maps and the domains), Fig. 17
//! (the chronology of the tracked cells), Figs. 18 and 20 (the
//! meso-strains of one cell), Figs. 19 and 21 (its contact forces and its
//! path in the (Fn, Ft) plane), and their numbers.

use super::numbers::{opt, Numbers};
use super::{Run, Runs, EPS1};
use hbond_core::FailureMode::{self, Compression, Shear, Traction};
use hbond_figures::analysis::{
    collapse_strain, domains, failure_rate_peaks, sequence_code, state_before, theta_range, Band,
    CellPoint, Failure,
};
use hbond_figures::chart::{
    curve, figure, line, mark, mode_colour, pale, side_by_side, swatch, t, tick, Chart, DrawResult,
    FailureMap, ForcePlane, BLUE, FONT, GREEN, GREY, INK, LIGHT, MODES, PURPLE, RED,
};
use hbond_io::rows::ContactLabel;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::collections::HashMap;
use std::path::Path;

/// The cells of Fig. 17, top-down.
pub const FIG17_CELLS: [f64; 6] = [45.0, 47.0, 49.0, 53.0, 55.0, 71.0];

/// The tracked cells whose numbers are measured: those of Fig. 17 and the
/// cell 53.5° of Figs. 18–19.
pub const TRACKED_CELLS: [f64; 7] = [45.0, 47.0, 49.0, 53.0, 53.5, 55.0, 71.0];

/// "bond 2 fails in traction": the failure as the legends say it.
fn fails_in(f: &Failure) -> String {
    format!("bond {} fails in {}", f.contact, f.mode.as_str())
}

/// A colour per domain label: the paper's domains have their own, the
/// other sequences take the next colour of a palette.
fn band_colours(bands: &[Band]) -> HashMap<String, RGBColor> {
    let mut m = HashMap::new();
    let mut i = 0;
    for b in bands {
        if m.contains_key(&b.domain.label) {
            continue;
        }
        let c = match b.domain.key {
            "A" => RGBColor(255, 190, 110),
            "A'" => RGBColor(255, 230, 150),
            "B" => RGBColor(180, 150, 235),
            "C" => RGBColor(140, 220, 160),
            "-" => WHITE,
            _ => {
                i += 1;
                pale(i - 1)
            }
        };
        m.insert(b.domain.label.clone(), c);
    }
    m
}

/// The step between two orientations of the run's fabric \[deg\].
fn direction_step(run: &Run) -> f64 {
    180.0 / run.scene.fabric.directions as f64
}

/// Fig. 16: bond 1 and bond 2 maps, with the domains.
pub fn fig16(p: &Path, r: &Runs) -> DrawResult {
    let b = &r.bonded;
    let x = (
        0.0,
        b.loading.failures.iter().map(|f| f.e1).fold(1.0, f64::max) * 1.03,
    );
    let bs = domains(&b.loading, b.scene.fabric.directions);
    let bc = band_colours(&bs);
    let shading: Vec<(f64, f64, RGBColor)> = bs
        .iter()
        .map(|b| {
            (
                b.from,
                b.to,
                bc.get(&b.domain.label).copied().unwrap_or(WHITE),
            )
        })
        .collect();
    let panel = |title, contact: u8| FailureMap {
        title,
        failures: b
            .loading
            .failures
            .iter()
            .filter(|f| f.contact == contact)
            .map(|f| (f.e1, f.theta, f.mode))
            .collect(),
        colours: MODES.pairs(&[Compression, Shear, Traction]),
        x,
        first_lines: vec![
            (Shear, "first shear".into()),
            (Traction, "first traction".into()),
        ],
        first_at: Vec::new(),
        bands: shading.clone(),
    };
    figure(p, (1800, 790), "Fig. 16: bond failure maps along the biaxial test (ε1 at which the bond of each H-cell orientation fails)", |a| {
        let (top, bottom) = a.split_vertically(620);
        let (l, rr) = top.split_horizontally(900);
        panel("(a) bond 1 (the four inclined contacts)", 1).draw(&l)?;
        panel("(b) bond 2 (the two contacts along the cell axis)", 2).draw(&rr)?;
        // The key of the shaded domains, with their orientation ranges.
        let mut seen: Vec<(String, Vec<(f64, f64)>)> = Vec::new();
        for b in &bs {
            match seen.iter_mut().find(|s| s.0 == b.domain.label) {
                Some(s) => s.1.push((b.from, b.to)),
                None => seen.push((b.domain.label.clone(), vec![(b.from, b.to)])),
            }
        }
        let step = direction_step(&r.bonded);
        t!(bottom.draw(&Text::new(
            "Shaded: H-cell orientations grouped by their failure sequence (the paper's domains A, B, C where they apply); \
             the map is symmetric about θ = 90°:",
            (40, 6),
            (FONT, 15)
        )));
        let rows = seen.len().div_ceil(2);
        for (i, (label, ranges)) in seen.iter().enumerate() {
            let at = (40 + (i / rows) as i32 * 880, 32 + (i % rows) as i32 * 24);
            let c = bc.get(label).copied().unwrap_or(WHITE);
            let rs: Vec<String> =
                ranges.iter().filter(|r| r.0 < 90.0).map(|r| theta_range(r.0, r.1, step)).collect();
            swatch(&bottom, at, c.mix(0.7).filled(), &format!("θ = {}: {label}", rs.join(", ")))?;
        }
        Ok(())
    })
}

/// The numbers of Fig. 16: the domains and their orientations.
pub fn fig16_numbers(n: &mut Numbers, r: &Runs) {
    let b = &r.bonded;
    n.section("Fig. 16: domains (bond maps)");
    for band in domains(&b.loading, b.scene.fabric.directions) {
        if band.from < 90.0 {
            // The labels of the paper's domains start with their key.
            let d = &band.domain;
            let text = if d.label.starts_with(&format!("{}:", d.key)) {
                d.label.clone()
            } else {
                format!("{}: {}", d.key, d.label)
            };
            n.row(
                &format!("θ = {}", theta_range(band.from, band.to, direction_step(b))),
                text,
            );
        }
    }
}

/// The state of a contact as drawn in Fig. 17.
fn state_colour(s: ContactLabel, collapsed: bool, mode: Option<FailureMode>) -> RGBColor {
    if collapsed {
        return INK;
    }
    match s {
        ContactLabel::Bonded => LIGHT,
        ContactLabel::Open => WHITE,
        _ => mode.map(mode_colour).unwrap_or(GREY),
    }
}

/// Fig. 17: the chronology of bond 1 and bond 2 in the tracked cells.
pub fn fig17(p: &Path, r: &Runs) -> DrawResult {
    let thetas = &FIG17_CELLS;
    let b = &r.bonded.loading;
    let last = thetas
        .iter()
        .flat_map(|&t| {
            b.chronology(t)
                .into_iter()
                .map(|f| f.e1)
                .collect::<Vec<_>>()
        })
        .fold(1.0, f64::max);
    let x = (
        0.0,
        (last * 1.2).min(b.points.last().map(|p| p.e1).unwrap_or(10.0)),
    );
    let n = thetas.len();
    // Rows from the bottom: per cell (listed top-down), bond 2 then bond 1,
    // then a gap.
    let row = |lane: usize, c: u8| (3 * (n - 1 - lane) + if c == 1 { 1 } else { 0 }) as f64;
    let mut labels: HashMap<i64, String> = HashMap::new();
    for (lane, t) in thetas.iter().enumerate() {
        for c in [1u8, 2] {
            labels.insert(row(lane, c) as i64, format!("θ = {t}°, bond {c}"));
        }
    }
    let top = 3.0 * n as f64 - 1.0;
    figure(
        p,
        (1500, 240 + 80 * n as u32),
        "Fig. 17: status of bond 1 and bond 2 in the tracked H-cells along the biaxial test",
        |a| {
            let (a, bottom) = a.split_vertically(120 + 80 * n as u32);
            let mut chart = t!(ChartBuilder::on(&a)
                .margin(14)
                .x_label_area_size(48)
                .y_label_area_size(150)
                .build_cartesian_2d(x.0..x.1, -1.4..top + 0.2));
            t!(chart
                .configure_mesh()
                .x_desc(EPS1)
                .disable_y_mesh()
                .y_labels((3 * n + 1) * 2)
                .y_label_formatter(&|y: &f64| {
                    let k = y.round();
                    if (y - k).abs() < 1e-6 {
                        labels.get(&(k as i64)).cloned().unwrap_or_default()
                    } else {
                        String::new()
                    }
                })
                .x_label_formatter(&|v| tick(*v, x.1 - x.0))
                .label_style((FONT, 14))
                .axis_desc_style((FONT, 16))
                .light_line_style(RGBColor(240, 240, 240))
                .bold_line_style(RGBColor(215, 215, 215))
                .x_labels(10)
                .draw());
            for (lane, &theta) in thetas.iter().enumerate() {
                let cells = b.cell(theta);
                let ch = b.chronology(theta);
                let mode_of = |c: u8| ch.iter().find(|f| f.contact == c).map(|f| f.mode);
                for c in [1u8, 2] {
                    let y = row(lane, c);
                    // Run-length segments of the state.
                    let mut segs: Vec<(f64, f64, RGBColor)> = Vec::new();
                    for w in cells.windows(2) {
                        let s = if c == 1 { w[0].contact1 } else { w[0].contact2 };
                        let col = state_colour(s, w[0].collapsed, mode_of(c));
                        match segs.last_mut() {
                            Some(l) if l.2 == col => l.1 = w[1].e1,
                            _ => segs.push((w[0].e1, w[1].e1, col)),
                        }
                    }
                    for (x0, x1, col) in segs {
                        let (x0, x1) = (x0.max(x.0), x1.min(x.1));
                        if x1 <= x0 {
                            continue;
                        }
                        let rect = [(x0, y - 0.3), (x1, y + 0.3)];
                        t!(chart.draw_series(std::iter::once(Rectangle::new(rect, col.filled()))));
                        t!(chart.draw_series(std::iter::once(Rectangle::new(
                            rect,
                            GREY.stroke_width(1)
                        ))));
                    }
                }
                for f in &ch {
                    // Bond 1 is labelled above its bar, bond 2 below.
                    let (y, v) = if f.contact == 1 {
                        (row(lane, 1) + 0.62, VPos::Bottom)
                    } else {
                        (row(lane, 2) - 0.62, VPos::Top)
                    };
                    let c = mode_colour(f.mode);
                    t!(chart.draw_series(std::iter::once(Circle::new(
                        (f.e1, row(lane, f.contact)),
                        6,
                        c.filled()
                    ))));
                    let style = TextStyle::from((FONT, 14).into_font())
                        .color(&c)
                        .pos(Pos::new(HPos::Left, v));
                    t!(chart.draw_series(std::iter::once(Text::new(
                        format!("{} at ε1 = {:.2} %", fails_in(f), f.e1),
                        (f.e1, y),
                        style
                    ))));
                }
            }
            let key = [
                ("intact (bonded)", LIGHT),
                ("broken in compression (contact kept)", MODES.compression),
                ("broken in shear (contact kept)", MODES.shear),
                ("broken in traction (contact open)", MODES.traction),
                ("cell collapsed (no stress)", INK),
            ];
            for (i, (label, c)) in key.into_iter().enumerate() {
                let at = (170 + (i % 3) as i32 * 420, 14 + (i / 3) as i32 * 26);
                swatch(&bottom, at, c.filled(), label)?;
            }
            Ok(())
        },
    )
}

/// The numbers of Fig. 17: the failures of each tracked cell, in order.
pub fn fig17_numbers(n: &mut Numbers, r: &Runs) {
    let b = &r.bonded.loading;
    n.section("Fig. 17: chronology of the tracked cells");
    for t in TRACKED_CELLS {
        let s: Vec<String> = b
            .chronology(t)
            .iter()
            .map(|f| format!("bond {} {} at {:.2} %", f.contact, f.mode.as_str(), f.e1))
            .collect();
        n.row(
            &format!("θ = {t}°"),
            format!(
                "{} (cell collapses at {})",
                if s.is_empty() {
                    "no failure".into()
                } else {
                    s.join(", then ")
                },
                opt(collapse_strain(b.cell(t)), "%")
            ),
        );
    }
}

/// A dashed line at each failure of a cell, labelled with its strain.
fn failure_lines(ch: &[&Failure]) -> Vec<hbond_figures::chart::Line> {
    ch.iter()
        .map(|f| {
            line(
                f.e1,
                format!("{} ({:.2} %)", fails_in(f), f.e1),
                mode_colour(f.mode),
            )
        })
        .collect()
}

/// The ε1 range of the figures of one cell: past its last failure.
fn cell_range(ch: &[&Failure]) -> (f64, f64) {
    let last = ch.iter().map(|f| f.e1).fold(1.0, f64::max);
    (0.0, (last * 1.4).max(2.0))
}

/// Figs. 18 and 20: the meso-strains of the cell `theta`.
fn meso_strains(p: &Path, r: &Runs, n: u32, theta: f64) -> DrawResult {
    let b = &r.bonded.loading;
    let cells = b.cell(theta);
    let ch = b.chronology(theta);
    let massive = failure_rate_peaks(&b.points).highest.0;
    let x = cell_range(&ch);
    figure(
        p,
        (1100, 660),
        &format!("Fig. {n}: meso-strains of the H-cell θ = {theta}° along the biaxial test"),
        |a| {
            let mut c = Chart::new(
                format!("εn along the cell axis, εt across it (θ = {theta}°)"),
                EPS1,
                "meso-strain [%] (compression > 0, from the unloaded cell)",
                x,
            );
            c.curves.push(curve(
                "εn (relative shortening along the cell axis n)",
                RED,
                cells.iter().map(|c| (c.e1, c.eps_n)).collect(),
            ));
            c.curves.push(curve(
                "εt (relative shortening across the cell, along t)",
                BLUE,
                cells.iter().map(|c| (c.e1, c.eps_t)).collect(),
            ));
            c.vlines.push(line(
                massive,
                format!("failure-rate peak B ({massive:.2} %)"),
                GREY,
            ));
            c.vlines.extend(failure_lines(&ch));
            c.legend = SeriesLabelPosition::LowerLeft;
            c.draw(a)
        },
    )
}

/// Contact 1 of a cell in the (Fn, Ft) plane.
fn force_plane(title: String, run: &Run, cells: &[CellPoint], ch: &[&Failure]) -> ForcePlane {
    let envelope = run.envelope();
    let collapse = collapse_strain(cells);
    ForcePlane {
        title,
        // The path while the cell carries stress; a collapsed cell has no force.
        path: cells
            .iter()
            .take_while(|c| !c.collapsed)
            .map(|c| (c.fn1, c.ft1))
            .collect(),
        envelope,
        coulomb_label: format!("Mohr–Coulomb: |Ft| = μ Fn, μ = tan φ = {:.3}", envelope.mu),
        path_label: "path of contact 1 (Fn1, Ft1)".into(),
        start_label: "start of the biaxial stage".into(),
        end_label: collapse
            .map(|e| format!("cell collapses (ε1 = {e:.2} %): all forces drop to 0")),
        // The last state before each failure of the cell.
        failures: ch
            .iter()
            .filter_map(|f| {
                let s = state_before(cells, f.e1)?;
                Some(mark(
                    s.fn1,
                    s.ft1,
                    format!("{} (ε1 = {:.2} %)", fails_in(f), f.e1),
                    mode_colour(f.mode),
                ))
            })
            .collect(),
    }
}

/// Figs. 19 and 21: the contact forces of the cell `theta` and its
/// (Fn1, Ft1) path.
fn contact_forces(p: &Path, r: &Runs, n: u32, theta: f64) -> DrawResult {
    let b = &r.bonded.loading;
    let cells = b.cell(theta);
    let ch = b.chronology(theta);
    let x = cell_range(&ch);
    let (rnc, rnt, _) = r.bonded.envelope().strengths();
    let title_a = if n == 21 {
        format!("(a) contact forces, bond 2 normal force Fn2 in blue (θ = {theta}°)")
    } else {
        format!("(a) contact forces (θ = {theta}°)")
    };
    let mut c = Chart::new(title_a, EPS1, "contact force [kN] (compression > 0)", x);
    let along = |f: fn(&CellPoint) -> f64| cells.iter().map(|c| (c.e1, f(c))).collect();
    c.curves
        .push(curve("Fn1 (bond 1, normal)", RED, along(|c| c.fn1)));
    c.curves
        .push(curve("Ft1 (bond 1, tangential)", GREEN, along(|c| c.ft1)));
    c.curves
        .push(curve("Fn2 (bond 2, normal)", BLUE, along(|c| c.fn2)));
    if rnc.is_finite() {
        c.hlines
            .push(line(rnc, format!("Rnc = {rnc:.0} kN"), PURPLE));
        c.hlines
            .push(line(-rnt, format!("−Rnt = −{rnt:.0} kN"), PURPLE));
    }
    c.vlines.extend(failure_lines(&ch));
    c.legend = SeriesLabelPosition::LowerLeft;
    let plane = force_plane(
        format!("(b) bond 1 in the Mohr–Coulomb plane (θ = {theta}°)"),
        &r.bonded,
        cells,
        &ch,
    );
    let title =
        format!("Fig. {n}: contact forces of the H-cell θ = {theta}° along the biaxial test");
    side_by_side(p, (1800, 680), Some(&title), 900, &c, &plane)
}

/// Fig. 18: the meso-strains of the cell 53.5°.
pub fn fig18(p: &Path, r: &Runs) -> DrawResult {
    meso_strains(p, r, 18, 53.5)
}

/// Fig. 19: the contact forces of the cell 53.5°.
pub fn fig19(p: &Path, r: &Runs) -> DrawResult {
    contact_forces(p, r, 19, 53.5)
}

/// Fig. 20: the meso-strains of the cell 49°.
pub fn fig20(p: &Path, r: &Runs) -> DrawResult {
    meso_strains(p, r, 20, 49.0)
}

/// Fig. 21: the contact forces of the cell 49°.
pub fn fig21(p: &Path, r: &Runs) -> DrawResult {
    contact_forces(p, r, 21, 49.0)
}

/// The numbers of Figs. 17–21: the meso-strains and forces of each
/// tracked cell.
pub fn tracked_cells_numbers(n: &mut Numbers, r: &Runs) {
    let b = &r.bonded.loading;
    n.section("Figs. 17–21: the tracked cells");
    for t in TRACKED_CELLS {
        let c = b.cell(t);
        if c.is_empty() {
            continue;
        }
        let active: Vec<&CellPoint> = c.iter().filter(|c| !c.collapsed).collect();
        let zero_n = c.iter().find(|c| c.eps_n < 0.0).map(|c| c.e1);
        let min_t = c.iter().map(|c| c.eps_t).fold(f64::INFINITY, f64::min);
        n.row(
            &format!("{t}°: εn, εt at the start"),
            format!("{:.3} %, {:.3} %", c[0].eps_n, c[0].eps_t),
        );
        n.row(&format!("{t}°: εn < 0 (extension) from"), opt(zero_n, "%"));
        n.row(
            &format!("{t}°: min εt over the run"),
            format!("{min_t:.3} %"),
        );
        n.row(
            &format!("{t}°: Fn1, Ft1, Fn2 at the start"),
            format!("{:.0}, {:.0}, {:.0} kN", c[0].fn1, c[0].ft1, c[0].fn2),
        );
        if let Some(l) = active.last() {
            n.row(
                &format!("{t}°: Fn1, Ft1, Fn2 at the last step before the collapse (or the end)"),
                format!(
                    "{:.0}, {:.0}, {:.0} kN at {:.2} %",
                    l.fn1, l.ft1, l.fn2, l.e1
                ),
            );
        }
        let mx1 = active.iter().map(|c| c.fn1).fold(f64::MIN, f64::max);
        let e_mx1 = active.iter().find(|c| c.fn1 == mx1).map(|c| c.e1);
        n.row(
            &format!("{t}°: max Fn1 (cell not collapsed)"),
            format!("{mx1:.0} kN at {}", opt(e_mx1, "%")),
        );
        let fn2_neg = c.iter().find(|c| c.fn2 < 0.0).map(|c| c.e1);
        n.row(&format!("{t}°: Fn2 < 0 (traction) from"), opt(fn2_neg, "%"));
        let mn2 = active.iter().map(|c| c.fn2).fold(f64::MAX, f64::min);
        n.row(
            &format!("{t}°: min Fn2 (cell not collapsed)"),
            format!("{mn2:.0} kN"),
        );
        let mxt = active.iter().map(|c| c.ft1.abs()).fold(0.0, f64::max);
        n.row(&format!("{t}°: max \\|Ft1\\|"), format!("{mxt:.0} kN"));
        let slid = c
            .iter()
            .find(|c| c.contact1 == ContactLabel::Sliding && !c.collapsed)
            .map(|c| c.e1);
        n.row(
            &format!("{t}°: contact 1 slides (Coulomb limit) from"),
            opt(slid, "%"),
        );
        n.row(&format!("{t}°: failures"), sequence_code(&b.chronology(t)));
    }
}
