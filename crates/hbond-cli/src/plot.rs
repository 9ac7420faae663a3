//! Figures of a run or a sweep, as SVG files next to the results.
//!
//! The figures are drawn from the files of a run directory, read back:
//! `history.csv`, `failures.csv`, `cells.csv` and `scene.yaml` (for the
//! bond strengths and the friction angle). A sweep directory (one with a
//! `sweep.csv`) gets the `q–ε1` curves of its runs overlaid.
//!
//! | file | what it shows |
//! | --- | --- |
//! | `q_eps1.svg` | deviatoric stress `q = σ11 − σ22` against the axial strain |
//! | `epsv_eps1.svg` | volumetric strain `εv = ε11 + ε22` against the axial strain |
//! | `bond_failure.svg` | the bond failure ratio and its rate `dR/dε1`, by mode |
//! | `failure_map.svg` | orientation θ against the axial strain at failure, bond 1 and bond 2 (paper Figs. 12, 16) |
//! | `cell_<θ>deg.svg` | a tracked cell: its contact forces, and contact 1 in the (Fn, Ft) plane (paper Figs. 19, 21) |
//! | `sweep_q_eps1.svg` | a sweep: the `q–ε1` curve of every run |
//!
//! Text is written as SVG `<text>` elements in a generic `sans-serif`
//! family, so no font is needed to draw the figures, only to view them.

use crate::sweep::SweepStatus;
use hbond_core::FailureMode;
use hbond_io::output::read_run;
use hbond_io::rows::{self, CellRow, FailureRow, HistoryRow, ReadError};
use plotters::coord::Shift;
use plotters::prelude::*;
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// A figure could not be drawn.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// A results file is missing or unreadable.
    #[error("cannot read {}: {message}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// Why.
        message: String,
    },
    /// The directory holds neither a run nor a sweep.
    #[error("{} holds neither the results of a run (history.csv) nor of a sweep (sweep.csv)", .0.display())]
    NotResults(PathBuf),
    /// Drawing or writing a figure failed.
    #[error("cannot draw {}: {message}", path.display())]
    Draw {
        /// The figure.
        path: PathBuf,
        /// Why.
        message: String,
    },
}

type Result<T> = std::result::Result<T, PlotError>;

/// Read a CSV file into rows, by column name.
fn read_csv<T: for<'de> Deserialize<'de>>(path: &Path) -> Result<Vec<T>> {
    let err = |message: String| PlotError::Read {
        path: path.to_path_buf(),
        message,
    };
    let mut r = csv::Reader::from_path(path).map_err(|e| err(e.to_string()))?;
    r.deserialize()
        .map(|row| row.map_err(|e| err(e.to_string())))
        .collect()
}

impl From<ReadError> for PlotError {
    fn from(e: ReadError) -> Self {
        PlotError::Read {
            path: e.path,
            message: e.message,
        }
    }
}

/// The bond-strength box and the friction of a scene, for the (Fn, Ft) plane.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Limits {
    /// `Rnc` \[N\], if the scene has bonds (may be infinite).
    pub compression: Option<f64>,
    /// `Rnt` \[N\].
    pub traction: Option<f64>,
    /// `Rs` \[N\].
    pub shear: Option<f64>,
    /// Friction coefficient `μ = tan φ`.
    pub mu: f64,
}

fn limits(dir: &Path) -> Option<Limits> {
    let scene = hbond_io::scene::from_path(&dir.join("scene.yaml"), &[]).ok()?;
    let b = scene.material.bond;
    Some(Limits {
        compression: b.map(|b| b.strength.compression),
        traction: b.map(|b| b.strength.traction),
        shear: b.map(|b| b.strength.shear),
        mu: scene.material.friction_angle_deg.to_radians().tan(),
    })
}

// ---------------------------------------------------------------- style

const W: u32 = 900;
const H: u32 = 600;
const FONT: &str = "sans-serif";
const COMPRESSION: RGBColor = RGBColor(200, 40, 40);
const TRACTION: RGBColor = RGBColor(30, 90, 200);
const SHEAR: RGBColor = RGBColor(20, 150, 70);
const TOTAL: RGBColor = RGBColor(20, 20, 20);
const GREY: RGBColor = RGBColor(120, 120, 120);

/// One colour per failure mode, the same in every figure.
fn mode_colour(mode: FailureMode) -> RGBColor {
    match mode {
        FailureMode::Compression => COMPRESSION,
        FailureMode::Traction => TRACTION,
        FailureMode::Shear => SHEAR,
    }
}

/// A range that holds every value, with a margin; never empty.
fn span(values: impl IntoIterator<Item = f64>, margin: f64) -> (f64, f64) {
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

/// A range starting at zero when every value is ≥ 0.
fn span0(values: impl IntoIterator<Item = f64> + Clone, margin: f64) -> (f64, f64) {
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

/// A tick label without trailing zeros: `600`, `0.25`, `-1.5`.
fn tick(v: &f64) -> String {
    let t = format!("{:.4}", v);
    let t = t.trim_end_matches('0').trim_end_matches('.');
    if t == "-0" {
        "0".into()
    } else {
        t.to_string()
    }
}

fn draw_err(path: &Path) -> impl Fn(String) -> PlotError + '_ {
    move |message| PlotError::Draw {
        path: path.to_path_buf(),
        message,
    }
}

/// `q?` on a plotters result: any drawing error becomes a message.
macro_rules! q {
    ($e:expr) => {
        $e.map_err(|e| e.to_string())?
    };
}

type Area<'a> = DrawingArea<SVGBackend<'a>, Shift>;
type Points = Vec<(f64, f64)>;

/// One curve of a line chart.
struct Curve {
    label: String,
    colour: RGBColor,
    points: Vec<(f64, f64)>,
    dashed: bool,
}

impl Curve {
    fn new(label: impl Into<String>, colour: RGBColor, points: Vec<(f64, f64)>) -> Self {
        Curve {
            label: label.into(),
            colour,
            points,
            dashed: false,
        }
    }
}

/// A vertical marker line with a label.
struct VLine {
    x: f64,
    label: String,
    colour: RGBColor,
}

/// A line chart in `area`.
fn line_chart(
    area: &Area<'_>,
    title: &str,
    x_desc: &str,
    y_desc: &str,
    curves: &[Curve],
    vlines: &[VLine],
    legend: SeriesLabelPosition,
) -> std::result::Result<(), String> {
    let (x0, x1) = span0(
        curves.iter().flat_map(|c| c.points.iter().map(|p| p.0)),
        0.02,
    );
    let (y0, y1) = span0(
        curves.iter().flat_map(|c| c.points.iter().map(|p| p.1)),
        0.05,
    );
    let mut chart = q!(ChartBuilder::on(area)
        .caption(title, (FONT, 22))
        .margin(12)
        .x_label_area_size(50)
        .y_label_area_size(75)
        .build_cartesian_2d(x0..x1, y0..y1));
    q!(chart
        .configure_mesh()
        .x_desc(x_desc)
        .y_desc(y_desc)
        .label_style((FONT, 15))
        .axis_desc_style((FONT, 17))
        .light_line_style(RGBColor(235, 235, 235))
        .bold_line_style(RGBColor(210, 210, 210))
        .x_labels(8)
        .y_labels(8)
        .x_label_formatter(&tick)
        .y_label_formatter(&tick)
        .draw());
    for v in vlines {
        let c = v.colour;
        q!(chart
            .draw_series(DashedLineSeries::new(
                vec![(v.x, y0), (v.x, y1)],
                4,
                4,
                c.stroke_width(2)
            ))
            .map(|s| s.label(v.label.clone()).legend(move |(x, y)| {
                EmptyElement::at((x, y))
                    + PathElement::new(vec![(0, 0), (6, 0)], c.stroke_width(2))
                    + PathElement::new(vec![(11, 0), (17, 0)], c.stroke_width(2))
            })));
    }
    for c in curves {
        let colour = c.colour;
        let style = colour.stroke_width(2);
        let series = if c.dashed {
            q!(chart.draw_series(DashedLineSeries::new(c.points.clone(), 8, 5, style)))
        } else {
            q!(chart.draw_series(LineSeries::new(c.points.clone(), style)))
        };
        if !c.label.is_empty() {
            series.label(c.label.clone()).legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
            });
        }
    }
    if curves.iter().any(|c| !c.label.is_empty()) || !vlines.is_empty() {
        q!(chart
            .configure_series_labels()
            .position(legend)
            .label_font((FONT, 15))
            .background_style(WHITE.mix(0.85))
            .border_style(GREY)
            .draw());
    }
    Ok(())
}

fn svg(
    path: &Path,
    size: (u32, u32),
    draw: impl FnOnce(&Area<'_>) -> std::result::Result<(), String>,
) -> Result<()> {
    let e = draw_err(path);
    {
        let root = SVGBackend::new(path, size).into_drawing_area();
        root.fill(&WHITE).map_err(|x| e(x.to_string()))?;
        draw(&root).map_err(&e)?;
        root.present().map_err(|x| e(x.to_string()))?;
    }
    Ok(())
}

// ---------------------------------------------------------------- figures

const EPS1: &str = "axial strain ε1 [%]";

/// `q–ε1`.
fn q_eps1(path: &Path, name: &str, h: &[HistoryRow]) -> Result<()> {
    let pts = h.iter().map(|r| (100.0 * r.eps11, r.q / 1e3)).collect();
    svg(path, (W, H), |a| {
        line_chart(
            a,
            &format!("Deviatoric stress q against axial strain ({name})"),
            EPS1,
            "q = σ11 − σ22 [kPa]",
            &[Curve::new("", TOTAL, pts)],
            &[],
            SeriesLabelPosition::LowerRight,
        )
    })
}

/// `εv–ε1`.
fn epsv_eps1(path: &Path, name: &str, h: &[HistoryRow]) -> Result<()> {
    let pts = h
        .iter()
        .map(|r| (100.0 * r.eps11, 100.0 * r.eps_v))
        .collect();
    svg(path, (W, H), |a| {
        line_chart(
            a,
            &format!("Volumetric strain against axial strain ({name})"),
            EPS1,
            "εv = ε11 + ε22 [%] (contraction > 0)",
            &[Curve::new("", TOTAL, pts)],
            &[],
            SeriesLabelPosition::UpperRight,
        )
    })
}

/// The rate `dR/dε1` of a failure ratio, over windows of at least `width` in ε1.
fn rate(points: &[(f64, f64)], width: f64) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    let mut start = match points.first() {
        Some(&p) => p,
        None => return out,
    };
    for &(e, r) in &points[1..] {
        let de = e - start.0;
        if de.abs() >= width {
            out.push((0.5 * (e + start.0), (r - start.1) / de));
            start = (e, r);
        }
    }
    out
}

/// The failure ratio and rate by mode.
fn bond_failure(path: &Path, name: &str, h: &[HistoryRow]) -> Result<()> {
    let series = |f: &dyn Fn(&HistoryRow) -> f64| -> Vec<(f64, f64)> {
        h.iter().map(|r| (r.eps11, f(r))).collect()
    };
    let by_mode: [(&str, RGBColor, Points); 3] = [
        (
            "compression",
            COMPRESSION,
            series(&|r| r.failed_compression),
        ),
        ("traction", TRACTION, series(&|r| r.failed_traction)),
        ("shear", SHEAR, series(&|r| r.failed_shear)),
    ];
    let total = series(&|r| r.bond_failure_ratio);
    let (e0, e1) = span(h.iter().map(|r| r.eps11), 0.0);
    let width = (e1 - e0) / 80.0;
    let pct = |v: &[(f64, f64)]| {
        v.iter()
            .map(|p| (100.0 * p.0, 100.0 * p.1))
            .collect::<Vec<_>>()
    };
    let mut ratio = vec![Curve::new("all modes", TOTAL, pct(&total))];
    let mut rates = Vec::new();
    for (m, c, pts) in &by_mode {
        ratio.push(Curve::new(*m, *c, pct(pts)));
        let r: Vec<(f64, f64)> = rate(pts, width)
            .into_iter()
            .map(|(e, d)| (100.0 * e, d))
            .collect();
        rates.push(Curve::new(*m, *c, r));
    }
    svg(path, (2 * W, H), |a| {
        let (l, r) = a.split_horizontally(W);
        line_chart(
            &l,
            &format!("Bond failure ratio by mode ({name})"),
            EPS1,
            "bond failure ratio R [% of all bonds]",
            &ratio,
            &[],
            SeriesLabelPosition::UpperLeft,
        )?;
        line_chart(
            &r,
            "Bond failure rate dR/dε1 by mode",
            EPS1,
            "dR/dε1 [fraction of bonds per unit strain]",
            &rates,
            &[],
            SeriesLabelPosition::UpperRight,
        )
    })
}

/// One panel of the failure map.
fn failure_panel(
    area: &Area<'_>,
    title: &str,
    f: &[&FailureRow],
    x: (f64, f64),
) -> std::result::Result<(), String> {
    let mut chart = q!(ChartBuilder::on(area)
        .caption(title, (FONT, 22))
        .margin(12)
        .x_label_area_size(50)
        .y_label_area_size(70)
        .build_cartesian_2d(x.0..x.1, 0.0..180.0));
    q!(chart
        .configure_mesh()
        .x_desc("axial strain ε1 at failure [%]")
        .y_desc("cell orientation θ [deg]")
        .label_style((FONT, 15))
        .axis_desc_style((FONT, 17))
        .light_line_style(RGBColor(240, 240, 240))
        .bold_line_style(RGBColor(215, 215, 215))
        .y_labels(10)
        .x_labels(8)
        .x_label_formatter(&tick)
        .y_label_formatter(&tick)
        .draw());
    for m in FailureMode::ALL {
        let c = mode_colour(m);
        let pts: Vec<(f64, f64)> = f
            .iter()
            .filter(|r| r.mode == m)
            .map(|r| (100.0 * r.eps11, r.orientation_deg))
            .collect();
        if pts.is_empty() {
            continue;
        }
        // The first failure of each mode, as the paper's dotted lines.
        let first = pts.iter().map(|p| p.0).fold(f64::INFINITY, f64::min);
        q!(chart.draw_series(DashedLineSeries::new(
            vec![(first, 0.0), (first, 180.0)],
            3,
            4,
            c.stroke_width(1)
        )));
        let n = pts.len();
        q!(chart
            .draw_series(pts.into_iter().map(|p| Circle::new(p, 3, c.filled())))
            .map(|s| s
                .label(format!("{} ({n})", m.as_str()))
                .legend(move |(x, y)| Circle::new((x + 10, y), 4, c.filled()))));
    }
    if f.is_empty() {
        let style = TextStyle::from((FONT, 20).into_font()).color(&GREY);
        q!(chart.draw_series(std::iter::once(Text::new(
            "no failure of this bond",
            (x.0 + 0.35 * (x.1 - x.0), 90.0),
            style
        ))));
    } else {
        q!(chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .label_font((FONT, 15))
            .background_style(WHITE.mix(0.85))
            .border_style(GREY)
            .draw());
    }
    Ok(())
}

/// Orientation against the axial strain at failure, bond 1 and bond 2.
fn failure_map(path: &Path, name: &str, f: &[FailureRow], h: &[HistoryRow]) -> Result<()> {
    // The strain range of the failures (of the whole run when none failed),
    // so the points are spread over the panel.
    let x = if f.is_empty() {
        span0(h.iter().map(|r| 100.0 * r.eps11), 0.02)
    } else {
        span0(f.iter().map(|r| 100.0 * r.eps11), 0.06)
    };
    let b1: Vec<&FailureRow> = f.iter().filter(|r| r.contact == 1).collect();
    let b2: Vec<&FailureRow> = f.iter().filter(|r| r.contact == 2).collect();
    svg(path, (2 * W, H + 40), |a| {
        let a = q!(a.titled(
            &format!("Failure maps: axial strain at which each cell's bond fails ({name}); dashed: first failure of each mode"),
            (FONT, 20)
        ));
        let (l, r) = a.split_horizontally(W);
        failure_panel(&l, "Bond 1 (the four inclined contacts)", &b1, x)?;
        failure_panel(&r, "Bond 2 (the two axial contacts)", &b2, x)
    })
}

/// A tracked cell: forces against ε1, and contact 1 in the (Fn, Ft) plane.
fn cell_figure(
    path: &Path,
    theta: f64,
    rows: &[(f64, &CellRow)],
    failures: &[&FailureRow],
    lim: Option<Limits>,
) -> Result<()> {
    let kn = |v: f64| v / 1e3;
    // A collapsed cell carries no force: show the strains up to its collapse.
    let last_loaded = rows
        .iter()
        .rposition(|(_, c)| c.fn1 != 0.0 || c.ft1 != 0.0 || c.fn2 != 0.0);
    let (rows, collapsed) = match last_loaded {
        Some(i) if i + 2 < rows.len() => {
            let e_end = rows[rows.len() - 1].0;
            let e_col = rows[i + 1].0;
            let cut = (e_col + 0.25 * (e_col - rows[0].0)).min(e_end);
            let n = rows
                .iter()
                .position(|(e, _)| *e > cut)
                .unwrap_or(rows.len());
            (&rows[..n.max(i + 2)], Some(e_col))
        }
        _ => (rows, None),
    };
    let forces_title = match collapsed {
        Some(e) => format!(
            "Contact forces of the cell θ = {theta}° (no force after ε1 = {:.2} %)",
            100.0 * e
        ),
        None => format!("Contact forces of the cell θ = {theta}°"),
    };
    let forces = [
        Curve::new(
            "Fn1 (contact 1, normal)",
            COMPRESSION,
            rows.iter().map(|(e, c)| (100.0 * e, kn(c.fn1))).collect(),
        ),
        Curve::new(
            "Ft1 (contact 1, tangential)",
            SHEAR,
            rows.iter().map(|(e, c)| (100.0 * e, kn(c.ft1))).collect(),
        ),
        Curve::new(
            "Fn2 (contact 2, normal)",
            TRACTION,
            rows.iter().map(|(e, c)| (100.0 * e, kn(c.fn2))).collect(),
        ),
    ];
    // The path of contact 1 up to the last state that carries a force: the
    // jump to zero at a collapse is not a path through the plane.
    let loaded = last_loaded.map_or(rows.len(), |i| (i + 1).min(rows.len()));
    let path_pts: Vec<(f64, f64)> = rows[..loaded]
        .iter()
        .map(|(_, c)| (kn(c.fn1), kn(c.ft1)))
        .collect();
    let end_label = if collapsed.is_some() {
        "last loaded state, then the cell collapses"
    } else {
        "end"
    };
    // Dashed lines where this cell's bonds fail.
    let marks: Vec<VLine> = failures
        .iter()
        .map(|f| VLine {
            x: 100.0 * f.eps11,
            label: format!(
                "bond {} fails in {} (ε1 = {:.2} %)",
                f.contact,
                f.mode.as_str(),
                100.0 * f.eps11
            ),
            colour: mode_colour(f.mode),
        })
        .collect();
    svg(path, (2 * W, H + 40), |a| {
        let a = q!(a.titled(&format!("Cell θ = {theta}°"), (FONT, 24)));
        let (l, r) = a.split_horizontally(W);
        line_chart(
            &l,
            &forces_title,
            EPS1,
            "contact force [kN] (compression > 0)",
            &forces,
            &marks,
            SeriesLabelPosition::UpperRight,
        )?;
        force_plane(&r, theta, &path_pts, end_label, lim)
    })
}

/// Contact 1 in the (Fn, Ft) plane, with the bond-strength box and the Coulomb lines.
fn force_plane(
    area: &Area<'_>,
    theta: f64,
    pts: &[(f64, f64)],
    end_label: &str,
    lim: Option<Limits>,
) -> std::result::Result<(), String> {
    let fin = |v: Option<f64>| v.filter(|x| x.is_finite()).map(|x| x / 1e3);
    let (rnc, rnt, rs) = match lim {
        Some(l) => (fin(l.compression), fin(l.traction), fin(l.shear)),
        None => (None, None, None),
    };
    let mu = lim.map(|l| l.mu);
    let xs: Vec<f64> = pts
        .iter()
        .map(|p| p.0)
        .chain(rnc)
        .chain(rnt.map(|t| -t))
        .chain([0.0])
        .collect();
    let (x0, x1) = span(xs, 0.08);
    let mut ys: Vec<f64> = pts
        .iter()
        .map(|p| p.1)
        .chain(rs)
        .chain(rs.map(|s| -s))
        .collect();
    let ymax = ys.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    ys.push(-ymax);
    ys.push(ymax);
    let (y0, y1) = span(ys, 0.08);
    let mut chart = q!(ChartBuilder::on(area)
        .caption(
            format!("Contact 1 of the cell θ = {theta}° in the (Fn, Ft) plane"),
            (FONT, 22)
        )
        .margin(12)
        .x_label_area_size(50)
        .y_label_area_size(75)
        .build_cartesian_2d(x0..x1, y0..y1));
    q!(chart
        .configure_mesh()
        .x_desc("normal force Fn1 [kN] (compression > 0)")
        .y_desc("tangential force Ft1 [kN]")
        .label_style((FONT, 15))
        .axis_desc_style((FONT, 17))
        .light_line_style(RGBColor(235, 235, 235))
        .bold_line_style(RGBColor(210, 210, 210))
        .x_label_formatter(&tick)
        .y_label_formatter(&tick)
        .draw());
    // Axes through the origin.
    q!(chart.draw_series(LineSeries::new(
        vec![(x0, 0.0), (x1, 0.0)],
        GREY.stroke_width(1)
    )));
    q!(chart.draw_series(LineSeries::new(
        vec![(0.0, y0), (0.0, y1)],
        GREY.stroke_width(1)
    )));
    // The strength box: −Rnt ≤ Fn ≤ Rnc, |Ft| ≤ Rs; an infinite side is left open.
    if lim.is_some_and(|l| l.compression.is_some()) {
        let left = rnt.map(|t| -t).unwrap_or(x0);
        let right = rnc.unwrap_or(x1);
        let (bottom, top) = match rs {
            Some(s) => (-s, s),
            None => (y0, y1),
        };
        let box_colour = RGBColor(150, 60, 160);
        let mut edges: Vec<Vec<(f64, f64)>> = Vec::new();
        if rnc.is_some() {
            edges.push(vec![(right, bottom), (right, top)]);
        }
        if rnt.is_some() {
            edges.push(vec![(left, bottom), (left, top)]);
        }
        if rs.is_some() {
            edges.push(vec![(left, top), (right, top)]);
            edges.push(vec![(left, bottom), (right, bottom)]);
        }
        for (i, e) in edges.into_iter().enumerate() {
            let s =
                q!(chart.draw_series(DashedLineSeries::new(e, 8, 4, box_colour.stroke_width(2))));
            if i == 0 {
                s.label("bond strength: −Rnt ≤ Fn ≤ Rnc, |Ft| ≤ Rs")
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], box_colour.stroke_width(2))
                    });
            }
        }
    }
    // Coulomb lines Ft = ±μ Fn, Fn ≥ 0.
    if let Some(mu) = mu {
        let xe = x1.max(0.0);
        for (i, sign) in [1.0, -1.0].into_iter().enumerate() {
            let s = q!(chart.draw_series(LineSeries::new(
                vec![(0.0, 0.0), (xe, sign * mu * xe)],
                GREY.stroke_width(2)
            )));
            if i == 0 {
                s.label(format!("Coulomb: Ft = ±μ Fn, μ = {mu:.3}"))
                    .legend(|(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], GREY.stroke_width(2))
                    });
            }
        }
    }
    let c = TOTAL;
    q!(chart
        .draw_series(LineSeries::new(pts.to_vec(), c.stroke_width(2)))
        .map(|s| s
            .label("path of contact 1")
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2)))));
    if let (Some(&first), Some(&last)) = (pts.first(), pts.last()) {
        q!(chart
            .draw_series(std::iter::once(Circle::new(first, 5, TOTAL.filled())))
            .map(|s| s.label("start").legend(|(x, y)| Circle::new(
                (x + 10, y),
                4,
                TOTAL.filled()
            ))));
        q!(chart
            .draw_series(std::iter::once(Cross::new(
                last,
                6,
                COMPRESSION.stroke_width(2)
            )))
            .map(|s| s.label(end_label).legend(|(x, y)| Cross::new(
                (x + 10, y),
                5,
                COMPRESSION.stroke_width(2)
            ))));
    }
    q!(chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerLeft)
        .label_font((FONT, 15))
        .background_style(WHITE.mix(0.85))
        .border_style(GREY)
        .draw());
    Ok(())
}

/// The file name of a tracked cell's figure: `cell_053.5deg.svg`.
pub fn cell_file_name(theta: f64) -> String {
    let t = format!("{theta:.3}");
    let t = t.trim_end_matches('0').trim_end_matches('.');
    let (int, frac) = t.split_once('.').unwrap_or((t, ""));
    let int = format!("{:0>3}", int);
    if frac.is_empty() {
        format!("cell_{int}deg.svg")
    } else {
        format!("cell_{int}.{frac}deg.svg")
    }
}

/// Draw every figure of the run in `dir`; returns the files written.
pub fn plot_run(dir: &Path) -> Result<Vec<PathBuf>> {
    let run = read_run(dir)?;
    let (history, failures, cells) = (run.history, run.failures, run.cells);
    let lim = limits(dir);
    let name = hbond_io::scene::from_path(&dir.join("scene.yaml"), &[])
        .map(|s| s.name)
        .unwrap_or_else(|_| {
            dir.file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default()
        });
    let mut out = Vec::new();
    let mut emit = |file: &str, f: &dyn Fn(&Path) -> Result<()>| -> Result<()> {
        let p = dir.join(file);
        f(&p)?;
        out.push(p);
        Ok(())
    };
    emit("q_eps1.svg", &|p| q_eps1(p, &name, &history))?;
    emit("epsv_eps1.svg", &|p| epsv_eps1(p, &name, &history))?;
    emit("bond_failure.svg", &|p| bond_failure(p, &name, &history))?;
    emit("failure_map.svg", &|p| {
        failure_map(p, &name, &failures, &history)
    })?;
    // Tracked cells, joined with the history on the step for ε1.
    let eps: std::collections::HashMap<usize, f64> =
        history.iter().map(|r| (r.step, r.eps11)).collect();
    let mut thetas: Vec<f64> = Vec::new();
    for c in &cells {
        if !thetas.iter().any(|t| (t - c.orientation_deg).abs() < 1e-9) {
            thetas.push(c.orientation_deg);
        }
    }
    for theta in thetas {
        let rows: Vec<(f64, &CellRow)> = cells
            .iter()
            .filter(|c| (c.orientation_deg - theta).abs() < 1e-9)
            .filter_map(|c| eps.get(&c.step).map(|e| (*e, c)))
            .collect();
        let t = (theta * 1e3).round() / 1e3;
        let fails: Vec<&FailureRow> = failures
            .iter()
            .filter(|f| (f.orientation_deg - theta).abs() < 1e-6)
            .collect();
        emit(&cell_file_name(theta), &|p| {
            cell_figure(p, t, &rows, &fails, lim)
        })?;
    }
    Ok(out)
}

/// A row of `sweep.csv`, the columns the overlay uses.
#[derive(Clone, Debug, Deserialize)]
struct SweepRow {
    dir: String,
    label: String,
    status: SweepStatus,
}

/// A palette of distinct colours for overlaid curves.
fn palette(i: usize) -> RGBColor {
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

/// Overlay the `q–ε1` curves of the runs of the sweep in `dir`.
pub fn plot_sweep(dir: &Path) -> Result<Vec<PathBuf>> {
    let rows: Vec<SweepRow> = read_csv(&dir.join("sweep.csv"))?;
    let mut curves = Vec::new();
    for (i, r) in rows.iter().enumerate() {
        let h = dir.join(&r.dir).join("history.csv");
        let Ok(hist) = rows::read::<HistoryRow>(&h) else {
            continue;
        };
        let label = if r.status == SweepStatus::Completed {
            r.label.clone()
        } else {
            format!("{} ({})", r.label, r.status.as_str())
        };
        let mut c = Curve::new(
            label,
            palette(i),
            hist.iter().map(|h| (100.0 * h.eps11, h.q / 1e3)).collect(),
        );
        c.dashed = (10..20).contains(&i);
        curves.push(c);
    }
    let p = dir.join("sweep_q_eps1.svg");
    let name = dir
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    svg(&p, (W + 200, H + 100), |a| {
        line_chart(
            a,
            &format!("Deviatoric stress q against axial strain, sweep {name}"),
            EPS1,
            "q = σ11 − σ22 [kPa]",
            &curves,
            &[],
            SeriesLabelPosition::LowerRight,
        )
    })?;
    Ok(vec![p])
}

/// Draw the figures of a run directory or of a sweep directory.
pub fn plot_dir(dir: &Path) -> Result<Vec<PathBuf>> {
    if dir.join("sweep.csv").exists() {
        plot_sweep(dir)
    } else if dir.join("history.csv").exists() {
        plot_run(dir)
    } else {
        Err(PlotError::NotResults(dir.to_path_buf()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cell_file_names_sort_by_angle() {
        assert_eq!(cell_file_name(45.0), "cell_045deg.svg");
        assert_eq!(cell_file_name(53.5), "cell_053.5deg.svg");
        assert_eq!(cell_file_name(171.25), "cell_171.25deg.svg");
    }

    #[test]
    fn rate_of_a_linear_ratio_is_its_slope() {
        let pts: Vec<(f64, f64)> = (0..=100)
            .map(|i| (i as f64 * 1e-3, 2.0 * i as f64 * 1e-3))
            .collect();
        let r = rate(&pts, 0.01);
        assert!(!r.is_empty());
        assert!(r.iter().all(|p| (p.1 - 2.0).abs() < 1e-9), "{r:?}");
    }

    #[test]
    fn spans_are_never_empty() {
        assert_eq!(span([], 0.1), (0.0, 1.0));
        let (a, b) = span([2.0, 2.0], 0.1);
        assert!(a < 2.0 && b > 2.0);
        assert_eq!(span0([1.0, 3.0], 0.0), (0.0, 3.0));
    }
}
