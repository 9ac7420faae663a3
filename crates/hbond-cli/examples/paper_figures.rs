//! The figures of the H-bond paper (issue 5): one SVG per paper figure, from
//! Fig. 9 to Fig. 21, drawn from the run directories of the paper scenes
//! (`examples/paper/*.yaml`), and the numbers `docs/paper.md` quotes.
//!
//! `./scripts/paper` runs the scenes and then this example:
//!
//! ```text
//! cargo run --release -p hbond-cli --example paper_figures -- RUNS FIGURES NUMBERS
//! ```
//!
//! - `RUNS`: a directory holding one run directory per scene, named after
//!   the scene file (`biaxial-bonded`, `biaxial-unbonded`, `biaxial-rs800`,
//!   `biaxial-rn800`, `proportional-lambda-0.8`, `-1.0`, `-1.2`);
//! - `FIGURES`: where `fig09.svg` … `fig21.svg` go;
//! - `NUMBERS`: a Markdown file with every number measured on the runs.
//!
//! Everywhere, the axial strain ε1 (and ε2, εv) is measured from the end of
//! the isotropic consolidation, as in the paper's curves, which start at
//! q = 0. The meso-strains εn, εt are measured from the unloaded cell.

use hbond_io::scene::{self, Scene};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use serde::Deserialize;
use std::collections::HashMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

// ------------------------------------------------------------------ data

#[derive(Clone, Debug, Deserialize)]
struct HistoryCsv {
    stage: String,
    step: usize,
    eps11: f64,
    eps22: f64,
    q: f64,
    eps_v: f64,
    bond_failure_ratio: f64,
    failed_compression: f64,
    failed_traction: f64,
    failed_shear: f64,
    active_fraction: f64,
}

#[derive(Clone, Debug, Deserialize)]
struct FailureCsv {
    orientation_deg: f64,
    contact: u8,
    mode: String,
    eps11: f64,
}

#[derive(Clone, Debug, Deserialize)]
struct CellCsv {
    step: usize,
    orientation_deg: f64,
    fn1: f64,
    ft1: f64,
    fn2: f64,
    contact1: String,
    contact2: String,
    eps_n: f64,
    eps_t: f64,
    collapsed: bool,
}

/// One step after the consolidation; strains in %, relative to its end.
#[derive(Clone, Copy, Debug)]
struct Pt {
    e1: f64,
    e2: f64,
    /// ε2 from the unloaded state (consolidation included) [%].
    e2_total: f64,
    ev: f64,
    /// q [kPa].
    q: f64,
    /// Failure ratio, all modes and by mode [fraction].
    r: f64,
    rc: f64,
    rt: f64,
    rs: f64,
    active: f64,
}

#[derive(Clone, Debug)]
struct Fail {
    theta: f64,
    contact: u8,
    mode: Mode,
    /// ε1 at failure [%].
    e1: f64,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
enum Mode {
    Compression,
    Traction,
    Shear,
}

impl Mode {
    fn parse(s: &str) -> Mode {
        match s {
            "compression" => Mode::Compression,
            "traction" => Mode::Traction,
            _ => Mode::Shear,
        }
    }
    fn name(self) -> &'static str {
        match self {
            Mode::Compression => "compression",
            Mode::Traction => "traction",
            Mode::Shear => "shear",
        }
    }
    fn letter(self) -> char {
        self.name().chars().next().unwrap_or('?')
    }
}

/// A tracked cell at one step.
#[derive(Clone, Debug)]
struct CellPt {
    e1: f64,
    fn1: f64,
    ft1: f64,
    fn2: f64,
    c1: String,
    c2: String,
    eps_n: f64,
    eps_t: f64,
    collapsed: bool,
}

struct Run {
    scene: Scene,
    h: Vec<Pt>,
    fails: Vec<Fail>,
    cells: HashMap<String, Vec<CellPt>>,
}

fn read<T: for<'de> Deserialize<'de>>(path: &Path) -> Result<Vec<T>, String> {
    let mut r = csv::Reader::from_path(path).map_err(|e| format!("{}: {e}", path.display()))?;
    r.deserialize()
        .map(|x| x.map_err(|e| format!("{}: {e}", path.display())))
        .collect()
}

fn key(theta: f64) -> String {
    format!("{:.3}", theta)
}

impl Run {
    fn load(dir: &Path) -> Result<Run, String> {
        let scene = scene::from_path(&dir.join("scene.yaml"), &[]).map_err(|e| e.to_string())?;
        let hist: Vec<HistoryCsv> = read(&dir.join("history.csv"))?;
        let first = hist
            .first()
            .ok_or_else(|| format!("{}: empty history", dir.display()))?;
        // The end of the first stage (the consolidation) is the origin.
        let base = hist
            .iter()
            .rposition(|r| r.stage == first.stage)
            .unwrap_or(0);
        let b = &hist[base];
        let (e0, e20, ev0) = (b.eps11, b.eps22, b.eps_v);
        let h: Vec<Pt> = hist[base..]
            .iter()
            .map(|r| Pt {
                e1: 100.0 * (r.eps11 - e0),
                e2: 100.0 * (r.eps22 - e20),
                e2_total: 100.0 * r.eps22,
                ev: 100.0 * (r.eps_v - ev0),
                q: r.q / 1e3,
                r: r.bond_failure_ratio,
                rc: r.failed_compression,
                rt: r.failed_traction,
                rs: r.failed_shear,
                active: r.active_fraction,
            })
            .collect();
        let by_step: HashMap<usize, f64> = hist
            .iter()
            .map(|r| (r.step, 100.0 * (r.eps11 - e0)))
            .collect();
        let fails = read::<FailureCsv>(&dir.join("failures.csv"))?
            .into_iter()
            .map(|f| Fail {
                theta: f.orientation_deg,
                contact: f.contact,
                mode: Mode::parse(&f.mode),
                e1: 100.0 * (f.eps11 - e0),
            })
            .collect();
        let mut cells: HashMap<String, Vec<CellPt>> = HashMap::new();
        if dir.join("cells.csv").exists() {
            for c in read::<CellCsv>(&dir.join("cells.csv"))? {
                let Some(&e1) = by_step.get(&c.step) else {
                    continue;
                };
                if c.step < hist[base].step {
                    continue;
                }
                cells
                    .entry(key(c.orientation_deg))
                    .or_default()
                    .push(CellPt {
                        e1,
                        fn1: c.fn1 / 1e3,
                        ft1: c.ft1 / 1e3,
                        fn2: c.fn2 / 1e3,
                        c1: c.contact1,
                        c2: c.contact2,
                        eps_n: 100.0 * c.eps_n,
                        eps_t: 100.0 * c.eps_t,
                        collapsed: c.collapsed,
                    });
            }
        }
        Ok(Run {
            scene,
            h,
            fails,
            cells,
        })
    }

    fn cell(&self, theta: f64) -> &[CellPt] {
        self.cells
            .get(&key(theta))
            .map(|v| v.as_slice())
            .unwrap_or(&[])
    }

    fn strengths(&self) -> Option<(f64, f64, f64)> {
        self.scene.material.bond.map(|b| {
            (
                b.strength.compression / 1e3,
                b.strength.traction / 1e3,
                b.strength.shear / 1e3,
            )
        })
    }

    fn mu(&self) -> f64 {
        self.scene.material.friction_angle_deg.to_radians().tan()
    }

    /// The first failure of `mode` (of `contact`, if given): ε1 [%].
    fn first(&self, mode: Mode, contact: Option<u8>) -> Option<f64> {
        self.fails
            .iter()
            .filter(|f| f.mode == mode && contact.is_none_or(|c| f.contact == c))
            .map(|f| f.e1)
            .reduce(f64::min)
    }

    /// The failures of the cell `theta`, in order.
    fn chronology(&self, theta: f64) -> Vec<&Fail> {
        let mut v: Vec<&Fail> = self
            .fails
            .iter()
            .filter(|f| (f.theta - theta).abs() < 1e-6)
            .collect();
        v.sort_by(|a, b| a.e1.total_cmp(&b.e1).then(a.contact.cmp(&b.contact)));
        v
    }

    /// Linear interpolation of a field at ε1 = `e`.
    fn at(&self, e: f64, f: impl Fn(&Pt) -> f64) -> f64 {
        interp(&self.h, e, f)
    }
}

fn interp(h: &[Pt], e: f64, f: impl Fn(&Pt) -> f64) -> f64 {
    for w in h.windows(2) {
        if w[1].e1 >= e {
            let d = w[1].e1 - w[0].e1;
            let t = if d.abs() < 1e-300 {
                1.0
            } else {
                (e - w[0].e1) / d
            };
            return f(&w[0]) + t * (f(&w[1]) - f(&w[0]));
        }
    }
    h.last().map(f).unwrap_or(0.0)
}

// -------------------------------------------------------------- analysis

/// The first peak of q: the first local maximum followed by a fall of at
/// least `drop` (relative) before q rises above it again.
fn first_peak(h: &[Pt], drop: f64) -> Option<usize> {
    (1..h.len().saturating_sub(1)).find(|&i| {
        if !(h[i].q >= h[i - 1].q && h[i].q > h[i + 1].q) {
            return false;
        }
        let mut m = h[i].q;
        for p in &h[i + 1..] {
            if p.q > h[i].q {
                break;
            }
            m = m.min(p.q);
        }
        (h[i].q - m) / h[i].q > drop
    })
}

/// After the first peak `fp`: the trough and the second peak, the highest
/// point that rises at least 5 % above the lowest point before it.
fn second_peak(h: &[Pt], fp: usize) -> (usize, Option<usize>) {
    let mut m = fp;
    let mut best: Option<(usize, usize)> = None;
    for i in fp + 1..h.len() {
        if h[i].q < h[m].q {
            m = i;
        }
        if h[i].q > 1.05 * h[m].q && best.is_none_or(|(_, b)| h[i].q > h[b].q) {
            best = Some((m, i));
        }
    }
    match best {
        Some((t, p)) => (t, Some(p)),
        None => (
            (fp..h.len())
                .min_by(|&a, &b| h[a].q.total_cmp(&h[b].q))
                .unwrap_or(fp),
            None,
        ),
    }
}

fn argmax(h: &[Pt], f: impl Fn(&Pt) -> f64) -> usize {
    (0..h.len())
        .max_by(|&a, &b| f(&h[a]).total_cmp(&f(&h[b])))
        .unwrap_or(0)
}

/// The failure rate dR/dε1 (fractions, so dimensionless) over windows of
/// `width` [% of ε1], at the window mid-points.
fn rate(h: &[Pt], width: f64, f: impl Fn(&Pt) -> f64) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    let Some(mut s) = h.first() else { return out };
    for p in &h[1..] {
        let de = p.e1 - s.e1;
        if de >= width {
            out.push((0.5 * (p.e1 + s.e1), (f(p) - f(s)) / (de / 100.0)));
            s = p;
        }
    }
    out
}

/// The shape of a q–ε1 curve: "peak" (ends below 80 % of its maximum),
/// "plateau" (its second half changes by less than 10 % of the maximum),
/// else "increase".
fn shape(h: &[Pt]) -> &'static str {
    let mx = h.iter().map(|p| p.q).fold(f64::MIN, f64::max);
    let (qm, qe) = (h[h.len() / 2].q, h[h.len() - 1].q);
    if qe < 0.8 * mx {
        "peak then decrease"
    } else if (qe - qm).abs() < 0.1 * mx {
        "plateau"
    } else {
        "increase"
    }
}

/// The failure sequence of a cell as a short code: `2c 1s` = bond 2 in
/// compression, then bond 1 in shear.
fn code(ch: &[&Fail]) -> String {
    ch.iter()
        .map(|f| format!("{}{}", f.contact, f.mode.letter()))
        .collect::<Vec<_>>()
        .join(" ")
}

/// The failure sequence in words: "bond 2 compression, then bond 1 shear".
fn words(ch: &[&Fail]) -> String {
    ch.iter()
        .map(|f| format!("bond {} {}", f.contact, f.mode.name()))
        .collect::<Vec<_>>()
        .join(", then ")
}

/// The paper's domains (§3.4, Fig. 16b), from a cell's failure sequence.
fn domain(ch: &[&Fail]) -> (&'static str, String) {
    let b1 = ch.iter().find(|f| f.contact == 1);
    let b2 = ch.iter().find(|f| f.contact == 2);
    match (b1.map(|f| (f.mode, f.e1)), b2.map(|f| (f.mode, f.e1))) {
        (Some((Mode::Compression, _)), Some((Mode::Compression, _))) => {
            ("C", "C: bonds 1 and 2 in compression".into())
        }
        (Some((Mode::Compression, a)), Some((Mode::Traction, b))) if a <= b => {
            ("B", "B: bond 1 compression, then bond 2 traction".into())
        }
        (Some((Mode::Shear, _)), Some((Mode::Traction, _))) => {
            ("A", "A: bond 1 shear, bond 2 traction".into())
        }
        (None, Some((Mode::Traction, _))) => (
            "A'",
            "bond 2 traction only (domain A without the bond-1 shear)".into(),
        ),
        (None, None) => ("-", "no failure".into()),
        _ => (
            "other",
            format!("none of the paper's domains: {}", words(ch)),
        ),
    }
}

/// A band of orientations `[from, to)` [deg] with its domain key and label.
type Band = (f64, f64, &'static str, String);

/// The orientations `[lo, hi)` of a band: "12.0–40.5°", or "42.5°".
fn theta_range(lo: f64, hi: f64, step: f64) -> String {
    if hi - lo > 1.5 * step {
        format!("{lo:.1}–{:.1}°", hi - step)
    } else {
        format!("{lo:.1}°")
    }
}

/// A domain's key, its label and its orientation ranges.
type DomainKey = (&'static str, String, Vec<(f64, f64)>);

/// Bands of consecutive orientations in [0°, 180°) with the same domain.
fn bands(run: &Run) -> Vec<Band> {
    let n = run.scene.fabric.directions;
    let mut out: Vec<Band> = Vec::new();
    let step = 180.0 / n as f64;
    for i in 0..n {
        let th = i as f64 * step;
        let ch = run.chronology(th);
        let (k, label) = domain(&ch);
        match out.last_mut() {
            Some(b) if b.3 == label => b.1 = th + step,
            _ => out.push((th, th + step, k, label)),
        }
    }
    out
}

// ---------------------------------------------------------------- numbers

struct Numbers(String);

impl Numbers {
    fn section(&mut self, s: &str) {
        let _ = write!(self.0, "\n## {s}\n\n| quantity | value |\n| --- | --- |\n");
    }
    fn row(&mut self, k: &str, v: impl std::fmt::Display) {
        let _ = writeln!(self.0, "| {k} | {v} |");
    }
}

fn opt(v: Option<f64>, unit: &str) -> String {
    v.map(|x| format!("{x:.2} {unit}"))
        .unwrap_or_else(|| "none".into())
}

// ------------------------------------------------------------------ style

const FONT: &str = "sans-serif";
const BLACK_: RGBColor = RGBColor(20, 20, 20);
const GREY: RGBColor = RGBColor(130, 130, 130);
const LIGHT: RGBColor = RGBColor(200, 200, 200);
const BONDED: RGBColor = RGBColor(30, 30, 30);
const UNBONDED: RGBColor = RGBColor(120, 120, 120);
// Fig. 16's palette, used for the modes everywhere but Fig. 12.
const C_COMP: RGBColor = RGBColor(0, 110, 50);
const C_SHEAR: RGBColor = RGBColor(60, 160, 230);
const C_TRAC: RGBColor = RGBColor(215, 40, 40);
// Fig. 12's palette: compression red, traction blue.
const C12_COMP: RGBColor = RGBColor(215, 40, 40);
const C12_TRAC: RGBColor = RGBColor(30, 80, 200);
const BLUE: RGBColor = RGBColor(30, 90, 200);
const RED: RGBColor = RGBColor(200, 40, 40);
const GREEN: RGBColor = RGBColor(20, 140, 60);
const ORANGE: RGBColor = RGBColor(230, 130, 20);
const PURPLE: RGBColor = RGBColor(150, 60, 160);

fn mode_colour(m: Mode) -> RGBColor {
    match m {
        Mode::Compression => C_COMP,
        Mode::Traction => C_TRAC,
        Mode::Shear => C_SHEAR,
    }
}

type Area<'a> = DrawingArea<SVGBackend<'a>, Shift>;
type R = Result<(), String>;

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

macro_rules! t {
    ($e:expr) => {
        $e.map_err(|e| e.to_string())?
    };
}

#[derive(Clone)]
struct Curve {
    label: String,
    colour: RGBColor,
    pts: Vec<(f64, f64)>,
    dashed: bool,
    width: u32,
}

fn curve(label: impl Into<String>, colour: RGBColor, pts: Vec<(f64, f64)>) -> Curve {
    Curve {
        label: label.into(),
        colour,
        pts,
        dashed: false,
        width: 2,
    }
}

impl Curve {
    fn dashed(mut self) -> Self {
        self.dashed = true;
        self
    }
    fn thin(mut self) -> Self {
        self.width = 1;
        self
    }
}

/// A vertical (or horizontal) dashed marker line.
struct Line {
    at: f64,
    label: String,
    colour: RGBColor,
}

fn line(at: f64, label: impl Into<String>, colour: RGBColor) -> Line {
    Line {
        at,
        label: label.into(),
        colour,
    }
}

/// A labelled point.
struct Mark {
    x: f64,
    y: f64,
    text: String,
    colour: RGBColor,
}

fn mark(x: f64, y: f64, text: impl Into<String>, colour: RGBColor) -> Mark {
    Mark {
        x,
        y,
        text: text.into(),
        colour,
    }
}

/// A range holding every value, with a margin.
fn span(vals: impl IntoIterator<Item = f64>, margin: f64) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in vals {
        if v.is_finite() {
            lo = lo.min(v);
            hi = hi.max(v);
        }
    }
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    if hi - lo < 1e-9 {
        return (lo - 1.0, hi + 1.0);
    }
    let d = margin * (hi - lo);
    (lo - d, hi + d)
}

/// Keep the points with x in `x` (plus one on each side, for the lines to
/// reach the frame).
fn clip(pts: &[(f64, f64)], x: (f64, f64)) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    for (i, p) in pts.iter().enumerate() {
        let inside = p.0 >= x.0 && p.0 <= x.1;
        let next_in = pts.get(i + 1).is_some_and(|n| n.0 >= x.0 && n.0 <= x.1);
        let prev_in = i > 0 && pts[i - 1].0 >= x.0 && pts[i - 1].0 <= x.1;
        if inside || next_in || prev_in {
            out.push((p.0.clamp(x.0, x.1), p.1));
        }
    }
    out
}

struct Chart<'a> {
    title: String,
    x_desc: &'a str,
    y_desc: &'a str,
    x: (f64, f64),
    y: Option<(f64, f64)>,
    curves: Vec<Curve>,
    vlines: Vec<Line>,
    hlines: Vec<Line>,
    marks: Vec<Mark>,
    legend: SeriesLabelPosition,
}

impl<'a> Chart<'a> {
    fn new(title: impl Into<String>, x_desc: &'a str, y_desc: &'a str, x: (f64, f64)) -> Self {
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
        }
    }

    fn draw(&self, area: &Area<'_>) -> R {
        let curves: Vec<Curve> = self
            .curves
            .iter()
            .map(|c| Curve {
                pts: clip(&c.pts, self.x),
                ..c.clone()
            })
            .collect();
        let y = self.y.unwrap_or_else(|| {
            let ys = curves
                .iter()
                .flat_map(|c| c.pts.iter().map(|p| p.1))
                .chain(self.hlines.iter().map(|l| l.at))
                .chain(self.marks.iter().map(|m| m.y));
            let (lo, hi) = span(ys, 0.06);
            (if lo > 0.0 && lo < 0.3 * hi { 0.0 } else { lo }, hi)
        });
        let mut chart = t!(ChartBuilder::on(area)
            .caption(&self.title, (FONT, 19))
            .margin(14)
            .x_label_area_size(48)
            .y_label_area_size(72)
            .build_cartesian_2d(self.x.0..self.x.1, y.0..y.1));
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
        for l in &self.vlines {
            let c = l.colour;
            let s = t!(chart.draw_series(DashedLineSeries::new(
                vec![(l.at, y.0), (l.at, y.1)],
                5,
                4,
                c.stroke_width(1)
            )));
            if !l.label.is_empty() {
                s.label(l.label.clone())
                    .legend(move |(x, y)| dashed_legend!(x, y, c));
            }
        }
        for l in &self.hlines {
            let c = l.colour;
            let s = t!(chart.draw_series(DashedLineSeries::new(
                vec![(self.x.0, l.at), (self.x.1, l.at)],
                5,
                4,
                c.stroke_width(1)
            )));
            if !l.label.is_empty() {
                s.label(l.label.clone())
                    .legend(move |(x, y)| dashed_legend!(x, y, c));
            }
        }
        for c in &curves {
            let colour = c.colour;
            let style = colour.stroke_width(c.width);
            let w = c.width;
            let s = if c.dashed {
                t!(chart.draw_series(DashedLineSeries::new(c.pts.clone(), 7, 4, style)))
            } else {
                t!(chart.draw_series(LineSeries::new(c.pts.clone(), style)))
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
            || self
                .vlines
                .iter()
                .chain(&self.hlines)
                .any(|l| !l.label.is_empty());
        if labelled {
            t!(chart
                .configure_series_labels()
                .position(self.legend.clone())
                .label_font((FONT, 14))
                .background_style(WHITE.mix(0.9))
                .border_style(GREY)
                .draw());
        }
        Ok(())
    }
}

/// A tick label with as many decimals as the axis span needs.
fn tick(v: f64, span: f64) -> String {
    let d = (-(span / 10.0).log10()).ceil().clamp(0.0, 4.0) as usize;
    let p = 10f64.powi(d as i32);
    format!("{:.*}", d, (v * p).round() / p + 0.0)
}

/// Write a figure: `size` in pixels, a title line, then `draw` on the rest.
fn figure(
    path: &Path,
    size: (u32, u32),
    title: &str,
    draw: impl FnOnce(&Area<'_>) -> R,
) -> Result<(), String> {
    {
        let root = SVGBackend::new(path, size).into_drawing_area();
        t!(root.fill(&WHITE));
        let area = t!(root.titled(title, (FONT, 22)));
        draw(&area)?;
        t!(root.present());
    }
    println!("wrote {}", path.display());
    Ok(())
}

fn series(h: &[Pt], f: impl Fn(&Pt) -> f64) -> Vec<(f64, f64)> {
    h.iter().map(|p| (p.e1, f(p))).collect()
}

const EPS1: &str = "axial strain ε1 [%] (from the end of consolidation)";

// ----------------------------------------------------------------- figures

struct Runs {
    b: Run,
    u: Run,
    rs: Run,
    rn: Run,
    lam: [(f64, Run); 3],
}

/// Fig. 9: q and εv, bonded against unbonded.
fn fig09(p: &Path, r: &Runs) -> Result<(), String> {
    let x = (0.0, r.b.h.last().map(|p| p.e1).unwrap_or(10.0));
    let fp = first_peak(&r.b.h, 0.03).unwrap_or(0);
    let (tr, p2) = second_peak(&r.b.h, fp);
    figure(
        p,
        (1700, 640),
        "Fig. 9: biaxial test, cemented (bonded) and uncemented (unbonded) specimens",
        |a| {
            let (l, rr) = a.split_horizontally(850);
            let mut c = Chart::new("(a) deviatoric stress", EPS1, "q = σ1 − σ2 [kPa]", x);
            c.curves
                .push(curve("bonded (cemented)", BONDED, series(&r.b.h, |p| p.q)));
            c.curves
                .push(curve("unbonded (reference)", UNBONDED, series(&r.u.h, |p| p.q)).dashed());
            let b = &r.b.h;
            c.marks.push(mark(
                b[fp].e1,
                b[fp].q,
                format!("  first peak {:.0} kPa at {:.2} %", b[fp].q, b[fp].e1),
                RED,
            ));
            c.marks.push(mark(
                b[tr].e1,
                b[tr].q,
                format!("  trough {:.0} kPa", b[tr].q),
                GREY,
            ));
            if let Some(p2) = p2 {
                c.marks.push(mark(
                    b[p2].e1,
                    b[p2].q,
                    format!("  second peak {:.0} kPa at {:.1} %", b[p2].q, b[p2].e1),
                    BLUE,
                ));
            }
            c.draw(&l)?;
            let mut c = Chart::new(
                "(b) volumetric strain",
                EPS1,
                "εv = ε1 + ε2 [%] (contraction > 0)",
                x,
            );
            c.curves
                .push(curve("bonded (cemented)", BONDED, series(&r.b.h, |p| p.ev)));
            c.curves
                .push(curve("unbonded (reference)", UNBONDED, series(&r.u.h, |p| p.ev)).dashed());
            c.legend = SeriesLabelPosition::LowerLeft;
            c.draw(&rr)
        },
    )
}

/// Fig. 10: the bond strengths.
fn fig10(p: &Path, r: &Runs) -> Result<(), String> {
    let x = (0.0, 5.0);
    figure(
        p,
        (1700, 640),
        "Fig. 10: biaxial test, bond strengths",
        |a| {
            let (l, rr) = a.split_horizontally(850);
            let mut c = Chart::new(
                "(a) shear strength Rs (Rnc = Rnt = 500 kN)",
                EPS1,
                "q = σ1 − σ2 [kPa]",
                x,
            );
            c.curves
                .push(curve("Rs = 600 kN", BONDED, series(&r.b.h, |p| p.q)));
            c.curves
                .push(curve("Rs = 800 kN", RED, series(&r.rs.h, |p| p.q)));
            c.curves.push(
                curve("unbonded", UNBONDED, series(&r.u.h, |p| p.q))
                    .dashed()
                    .thin(),
            );
            c.draw(&l)?;
            let mut c = Chart::new(
                "(b) compression and traction strengths Rnc = Rnt (Rs = 600 kN)",
                EPS1,
                "q = σ1 − σ2 [kPa]",
                x,
            );
            c.curves
                .push(curve("Rnc = Rnt = 500 kN", BONDED, series(&r.b.h, |p| p.q)));
            c.curves
                .push(curve("Rnc = Rnt = 800 kN", BLUE, series(&r.rn.h, |p| p.q)));
            c.curves.push(
                curve("unbonded", UNBONDED, series(&r.u.h, |p| p.q))
                    .dashed()
                    .thin(),
            );
            c.draw(&rr)
        },
    )
}

/// Fig. 11: the proportional strain paths.
fn fig11(p: &Path, r: &Runs) -> Result<(), String> {
    let x = (0.0, r.lam[0].1.h.last().map(|p| p.e1).unwrap_or(5.0));
    figure(
        p,
        (1000, 660),
        "Fig. 11: proportional strain paths dε2 = λ dε1 (cemented specimen)",
        |a| {
            let mut c = Chart::new("deviatoric stress", EPS1, "q = σ1 − σ2 [kPa]", x);
            let names = [
                "λ = −0.8 (contractant)",
                "λ = −1 (isochoric)",
                "λ = −1.2 (dilatant)",
            ];
            for (i, ((_, run), colour)) in r.lam.iter().zip([RED, BONDED, BLUE]).enumerate() {
                c.curves
                    .push(curve(names[i], colour, series(&run.h, |p| p.q)));
            }
            c.legend = SeriesLabelPosition::UpperLeft;
            c.draw(a)
        },
    )
}

/// One failure map: θ against ε1 at failure.
#[allow(clippy::too_many_arguments)]
fn map_panel(
    area: &Area<'_>,
    title: &str,
    fails: &[&Fail],
    colours: &[(Mode, RGBColor)],
    x: (f64, f64),
    vlines: &[(Mode, &str)],
    bands: &[Band],
    band_colours: &HashMap<String, RGBColor>,
) -> R {
    let mut chart = t!(ChartBuilder::on(area)
        .caption(title, (FONT, 19))
        .margin(14)
        .x_label_area_size(48)
        .y_label_area_size(72)
        .build_cartesian_2d(x.0..x.1, 0.0..180.0));
    for b in bands {
        let c = band_colours.get(&b.3).copied().unwrap_or(WHITE);
        t!(chart.draw_series(std::iter::once(Rectangle::new(
            [(x.0, b.0), (x.1, b.1)],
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
    for &(m, label) in vlines {
        let c = colours
            .iter()
            .find(|x| x.0 == m)
            .map(|x| x.1)
            .unwrap_or(GREY);
        if let Some(first) = fails
            .iter()
            .filter(|f| f.mode == m)
            .map(|f| f.e1)
            .reduce(f64::min)
        {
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
    for &(m, c) in colours {
        let pts: Vec<(f64, f64)> = fails
            .iter()
            .filter(|f| f.mode == m && f.e1 <= x.1)
            .map(|f| (f.e1, f.theta))
            .collect();
        let n = fails.iter().filter(|f| f.mode == m).count();
        if n == 0 {
            continue;
        }
        t!(chart
            .draw_series(pts.into_iter().map(|p| Circle::new(p, 3, c.filled())))
            .map(|s| s
                .label(format!("{} ({n} cells)", m.name()))
                .legend(move |(x, y)| Circle::new((x + 10, y), 4, c.filled()))));
    }
    if fails.is_empty() {
        let style = TextStyle::from((FONT, 18).into_font()).color(&GREY);
        t!(chart.draw_series(std::iter::once(Text::new(
            "no failure",
            (x.0 + 0.4 * (x.1 - x.0), 90.0),
            style
        ))));
    }
    t!(chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .label_font((FONT, 14))
        .background_style(WHITE.mix(0.9))
        .border_style(GREY)
        .draw());
    Ok(())
}

/// Fig. 12: bond 2 failure maps, the three λ.
fn fig12(p: &Path, r: &Runs) -> Result<(), String> {
    let x = (0.0, r.lam[0].1.h.last().map(|p| p.e1).unwrap_or(5.0));
    let colours = [(Mode::Compression, C12_COMP), (Mode::Traction, C12_TRAC)];
    figure(p, (1950, 640), "Fig. 12: bond 2 failure maps along the proportional strain paths (axial strain at which bond 2 of each H-cell fails)", |a| {
        let panels = a.split_evenly((1, 3));
        let names = ["(a) λ = −0.8 (contractant)", "(b) λ = −1 (isochoric)", "(c) λ = −1.2 (dilatant)"];
        for (i, (_, run)) in r.lam.iter().enumerate() {
            let f: Vec<&Fail> = run.fails.iter().filter(|f| f.contact == 2).collect();
            map_panel(&panels[i], names[i], &f, &colours, x, &[(Mode::Traction, "first traction")], &[], &HashMap::new())?;
        }
        Ok(())
    })
}

/// Fig. 13: q and the failure rate up to 4 %.
fn fig13(p: &Path, r: &Runs) -> Result<(), String> {
    let x = (0.0, 4.0);
    let b = &r.b.h;
    let fp = first_peak(b, 0.03).unwrap_or(0);
    let rt = rate(b, 0.02, |p| p.r);
    let (a_pts, b_pt) = rate_points(b);
    figure(
        p,
        (1700, 640),
        "Fig. 13: biaxial test of the cemented specimen up to ε1 = 4 %",
        |a| {
            let (l, rr) = a.split_horizontally(850);
            let mut c = Chart::new("(a) deviatoric stress", EPS1, "q = σ1 − σ2 [kPa]", x);
            c.curves.push(curve("bonded", BONDED, series(b, |p| p.q)));
            c.marks.push(mark(
                b[fp].e1,
                b[fp].q,
                format!(" peak {:.0} kPa at {:.2} %", b[fp].q, b[fp].e1),
                RED,
            ));
            for (a, n) in a_pts.iter().zip(A_NAMES) {
                c.vlines.push(line(
                    a.0,
                    format!("{n}: compression-failure burst ({:.2} %)", a.0),
                    C_COMP,
                ));
            }
            c.vlines.push(line(
                b_pt.0,
                format!("B: failure-rate peak ({:.2} %)", b_pt.0),
                RED,
            ));
            c.draw(&l)?;
            let mut c = Chart::new(
                "(b) bond failure rate (over Δε1 = 0.02 %)",
                EPS1,
                "rate dR/dε1 [–]",
                x,
            );
            c.curves.push(curve("all modes", BONDED, rt));
            c.curves
                .push(curve("compression", C_COMP, rate(b, 0.02, |p| p.rc)).thin());
            c.curves
                .push(curve("shear", C_SHEAR, rate(b, 0.02, |p| p.rs)).thin());
            c.curves
                .push(curve("traction", C_TRAC, rate(b, 0.02, |p| p.rt)).thin());
            for (a, n) in a_pts.iter().zip(A_NAMES) {
                c.marks.push(mark(a.0, a.1, format!(" {n}"), C_COMP));
            }
            c.marks.push(mark(b_pt.0, b_pt.1, " B", RED));
            c.vlines.push(line(
                b[fp].e1,
                format!("first stress peak ({:.2} %)", b[fp].e1),
                GREY,
            ));
            c.draw(&rr)
        },
    )
}

/// The peaks of the failure rate (0.02 % windows): B, the highest, and
/// before it the peaks A, A′ (local maxima above a quarter of B, at least
/// 0.1 % apart), in order of ε1.
fn rate_points(b: &[Pt]) -> (Vec<(f64, f64)>, (f64, f64)) {
    let rt = rate(b, 0.02, |p| p.r);
    let bi = (0..rt.len())
        .max_by(|&i, &j| rt[i].1.total_cmp(&rt[j].1))
        .unwrap_or(0);
    let bp = rt.get(bi).copied().unwrap_or((0.0, 0.0));
    let mut cand: Vec<(f64, f64)> = (1..rt.len().saturating_sub(1))
        .filter(|&i| rt[i].1 > rt[i - 1].1 && rt[i].1 >= rt[i + 1].1)
        .map(|i| rt[i])
        .filter(|p| p.0 < bp.0 - 0.03 && p.1 >= 0.25 * bp.1)
        .collect();
    cand.sort_by(|p, q| q.1.total_cmp(&p.1));
    let mut kept: Vec<(f64, f64)> = Vec::new();
    for c in cand {
        if kept.iter().all(|k| (k.0 - c.0).abs() >= 0.1) {
            kept.push(c);
        }
    }
    kept.truncate(2);
    kept.sort_by(|p, q| p.0.total_cmp(&q.0));
    (kept, bp)
}

const A_NAMES: [&str; 2] = ["A", "A′"];

/// Fig. 14: the failure ratio, and by mode.
fn fig14(p: &Path, r: &Runs, d: f64) -> Result<(), String> {
    let b = &r.b.h;
    let x = (0.0, b.last().map(|p| p.e1).unwrap_or(10.0));
    let (a_pts, b_pt) = rate_points(b);
    let pct = |f: fn(&Pt) -> f64| series(b, move |p| 100.0 * f(p));
    figure(
        p,
        (1700, 640),
        "Fig. 14: bond failure ratio R = nb/Nb along the biaxial test (cemented specimen)",
        |a| {
            let (l, rr) = a.split_horizontally(850);
            let mut c = Chart::new(
                "(a) failure ratio",
                EPS1,
                "bond failure ratio R [% of the bonds]",
                x,
            );
            c.curves.push(curve("all modes", BONDED, pct(|p| p.r)));
            let at = |e: f64| 100.0 * interp(b, e, |p| p.r);
            for (a, n) in a_pts.iter().zip(A_NAMES) {
                c.marks.push(mark(a.0, at(a.0), format!(" {n}"), C_COMP));
            }
            c.marks.push(mark(b_pt.0, at(b_pt.0), " B", RED));
            c.marks.push(mark(d, at(d), " D", BLUE));
            c.legend = SeriesLabelPosition::LowerRight;
            c.draw(&l)?;
            let mut c = Chart::new(
                "(b) failure ratio by mode",
                EPS1,
                "bond failure ratio [% of the bonds]",
                x,
            );
            c.curves.push(curve("compression", C_COMP, pct(|p| p.rc)));
            c.curves.push(curve("traction", C_TRAC, pct(|p| p.rt)));
            c.curves.push(curve("shear", C_SHEAR, pct(|p| p.rs)));
            c.vlines.push(line(b_pt.0, "B", RED));
            c.vlines.push(line(d, "D", BLUE));
            c.legend = SeriesLabelPosition::LowerRight;
            c.draw(&rr)
        },
    )
}

/// Fig. 15: εv and ε2.
fn fig15(p: &Path, r: &Runs, massive: f64) -> Result<(), String> {
    let x = (0.0, 4.0);
    figure(
        p,
        (1700, 640),
        "Fig. 15: volumetric and lateral strains along the biaxial test",
        |a| {
            let (l, rr) = a.split_horizontally(850);
            let mut c = Chart::new(
                "(a) volumetric strain",
                EPS1,
                "εv = ε1 + ε2 [%] (contraction > 0)",
                x,
            );
            c.curves
                .push(curve("cemented (bonded)", BONDED, series(&r.b.h, |p| p.ev)));
            c.curves
                .push(curve("uncemented (unbonded)", UNBONDED, series(&r.u.h, |p| p.ev)).dashed());
            c.vlines.push(line(
                massive,
                format!("failure-rate peak B ({massive:.2} %)"),
                RED,
            ));
            c.legend = SeriesLabelPosition::LowerLeft;
            c.draw(&l)?;
            let mut c = Chart::new("(b) lateral strain", EPS1, "ε2 [%] (compression > 0)", x);
            c.curves.push(curve(
                "cemented, from the end of consolidation",
                BONDED,
                series(&r.b.h, |p| p.e2),
            ));
            c.curves.push(
                curve(
                    "cemented, total (with consolidation)",
                    ORANGE,
                    series(&r.b.h, |p| p.e2_total),
                )
                .thin(),
            );
            c.curves.push(
                curve(
                    "uncemented, from the end of consolidation",
                    UNBONDED,
                    series(&r.u.h, |p| p.e2),
                )
                .dashed(),
            );
            c.vlines.push(line(massive, "B", RED));
            c.legend = SeriesLabelPosition::LowerLeft;
            c.draw(&rr)
        },
    )
}

/// A colour per domain label: the paper's domains have their own, the
/// other sequences take the next colour of a palette.
fn band_colours(bands: &[Band]) -> HashMap<String, RGBColor> {
    const OTHER: [RGBColor; 5] = [
        RGBColor(170, 200, 240),
        RGBColor(200, 200, 200),
        RGBColor(240, 180, 210),
        RGBColor(180, 230, 230),
        RGBColor(220, 220, 150),
    ];
    let mut m = HashMap::new();
    let mut i = 0;
    for b in bands {
        if m.contains_key(&b.3) {
            continue;
        }
        let c = match b.2 {
            "A" => RGBColor(255, 190, 110),
            "A'" => RGBColor(255, 230, 150),
            "B" => RGBColor(180, 150, 235),
            "C" => RGBColor(140, 220, 160),
            "-" => WHITE,
            _ => {
                i += 1;
                OTHER[(i - 1) % OTHER.len()]
            }
        };
        m.insert(b.3.clone(), c);
    }
    m
}

/// Fig. 16: bond 1 and bond 2 maps, with the domains.
fn fig16(p: &Path, r: &Runs) -> Result<(), String> {
    let x = (
        0.0,
        r.b.fails.iter().map(|f| f.e1).fold(1.0, f64::max) * 1.03,
    );
    let colours = [
        (Mode::Compression, C_COMP),
        (Mode::Shear, C_SHEAR),
        (Mode::Traction, C_TRAC),
    ];
    let bs = bands(&r.b);
    let bc = band_colours(&bs);
    figure(p, (1800, 790), "Fig. 16: bond failure maps along the biaxial test (ε1 at which the bond of each H-cell orientation fails)", |a| {
        let (top, bottom) = a.split_vertically(620);
        let (l, rr) = top.split_horizontally(900);
        let b1: Vec<&Fail> = r.b.fails.iter().filter(|f| f.contact == 1).collect();
        let b2: Vec<&Fail> = r.b.fails.iter().filter(|f| f.contact == 2).collect();
        let vl = [(Mode::Shear, "first shear"), (Mode::Traction, "first traction")];
        map_panel(&l, "(a) bond 1 (the four inclined contacts)", &b1, &colours, x, &vl, &bs, &bc)?;
        map_panel(&rr, "(b) bond 2 (the two contacts along the cell axis)", &b2, &colours, x, &vl, &bs, &bc)?;
        // The key of the shaded domains, with their orientation ranges.
        let mut seen: Vec<DomainKey> = Vec::new();
        for b in &bs {
            match seen.iter_mut().find(|s| s.1 == b.3) {
                Some(s) => s.2.push((b.0, b.1)),
                None => seen.push((b.2, b.3.clone(), vec![(b.0, b.1)])),
            }
        }
        let step = 180.0 / r.b.scene.fabric.directions as f64;
        t!(bottom.draw(&Text::new(
            "Shaded: H-cell orientations grouped by their failure sequence (the paper's domains A, B, C where they apply); \
             the map is symmetric about θ = 90°:",
            (40, 6),
            (FONT, 15)
        )));
        let rows = seen.len().div_ceil(2);
        for (i, (_, label, ranges)) in seen.iter().enumerate() {
            let (cx, cy) = (40 + (i / rows) as i32 * 880, 32 + (i % rows) as i32 * 24);
            let c = bc.get(label).copied().unwrap_or(WHITE);
            t!(bottom.draw(&Rectangle::new([(cx, cy), (cx + 26, cy + 16)], c.mix(0.7).filled())));
            t!(bottom.draw(&Rectangle::new([(cx, cy), (cx + 26, cy + 16)], GREY.stroke_width(1))));
            let rs: Vec<String> =
                ranges.iter().filter(|r| r.0 < 90.0).map(|r| theta_range(r.0, r.1, step)).collect();
            let text = format!("θ = {}: {label}", rs.join(", "));
            t!(bottom.draw(&Text::new(text, (cx + 34, cy + 1), (FONT, 15))));
        }
        Ok(())
    })
}

/// The state of a contact as drawn in Fig. 17.
fn state_colour(s: &str, collapsed: bool, mode: Option<Mode>) -> RGBColor {
    if collapsed {
        return BLACK_;
    }
    match s {
        "bonded" => LIGHT,
        "open" => WHITE,
        _ => mode.map(mode_colour).unwrap_or(GREY),
    }
}

/// Fig. 17: the chronology of bond 1 and bond 2 in the tracked cells.
fn fig17(p: &Path, r: &Runs, thetas: &[f64]) -> Result<(), String> {
    let last = thetas
        .iter()
        .flat_map(|&t| {
            r.b.chronology(t)
                .into_iter()
                .map(|f| f.e1)
                .collect::<Vec<_>>()
        })
        .fold(1.0, f64::max);
    let x = (
        0.0,
        (last * 1.2).min(r.b.h.last().map(|p| p.e1).unwrap_or(10.0)),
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
                let cells = r.b.cell(theta);
                let ch = r.b.chronology(theta);
                let mode_of = |c: u8| ch.iter().find(|f| f.contact == c).map(|f| f.mode);
                for c in [1u8, 2] {
                    let y = row(lane, c);
                    // Run-length segments of the state.
                    let mut segs: Vec<(f64, f64, RGBColor)> = Vec::new();
                    for w in cells.windows(2) {
                        let s = if c == 1 { &w[0].c1 } else { &w[0].c2 };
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
                        format!(
                            "bond {} fails in {} at ε1 = {:.2} %",
                            f.contact,
                            f.mode.name(),
                            f.e1
                        ),
                        (f.e1, y),
                        style
                    ))));
                }
            }
            let key = [
                ("intact (bonded)", LIGHT),
                ("broken in compression (contact kept)", C_COMP),
                ("broken in shear (contact kept)", C_SHEAR),
                ("broken in traction (contact open)", C_TRAC),
                ("cell collapsed (no stress)", BLACK_),
            ];
            for (i, (label, c)) in key.into_iter().enumerate() {
                let (cx, cy) = (170 + (i % 3) as i32 * 420, 14 + (i / 3) as i32 * 26);
                t!(bottom.draw(&Rectangle::new([(cx, cy), (cx + 26, cy + 16)], c.filled())));
                t!(bottom.draw(&Rectangle::new(
                    [(cx, cy), (cx + 26, cy + 16)],
                    GREY.stroke_width(1)
                )));
                t!(bottom.draw(&Text::new(label, (cx + 34, cy + 1), (FONT, 15))));
            }
            Ok(())
        },
    )
}

/// Figs. 18 and 20: the meso-strains of one cell.
fn fig_meso(p: &Path, r: &Runs, n: u32, theta: f64, massive: f64) -> Result<(), String> {
    let cells = r.b.cell(theta);
    let ch = r.b.chronology(theta);
    let last = ch.iter().map(|f| f.e1).fold(1.0, f64::max);
    let x = (0.0, (last * 1.4).max(2.0));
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
            for f in &ch {
                c.vlines.push(line(
                    f.e1,
                    format!(
                        "bond {} fails in {} ({:.2} %)",
                        f.contact,
                        f.mode.name(),
                        f.e1
                    ),
                    mode_colour(f.mode),
                ));
            }
            c.legend = SeriesLabelPosition::LowerLeft;
            c.draw(a)
        },
    )
}

/// Contact 1 of a cell in the (Fn, Ft) plane.
fn force_plane(area: &Area<'_>, title: &str, run: &Run, cells: &[CellPt], ch: &[&Fail]) -> R {
    let (rnc, rnt, rs) = run.strengths().unwrap_or((f64::NAN, f64::NAN, f64::NAN));
    let mu = run.mu();
    // The path while the cell carries stress; a collapsed cell has no force.
    let pts: Vec<(f64, f64)> = cells
        .iter()
        .take_while(|c| !c.collapsed)
        .map(|c| (c.fn1, c.ft1))
        .collect();
    let collapse = cells.iter().find(|c| c.collapsed).map(|c| c.e1);
    let (x0, x1) = span(pts.iter().map(|p| p.0).chain([rnc, -rnt, 0.0]), 0.08);
    let ym = pts
        .iter()
        .map(|p| p.1.abs())
        .chain([rs])
        .fold(0.0, f64::max)
        * 1.1;
    let mut chart = t!(ChartBuilder::on(area)
        .caption(title, (FONT, 19))
        .margin(14)
        .x_label_area_size(48)
        .y_label_area_size(72)
        .build_cartesian_2d(x0..x1, -ym..ym));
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
    if rnc.is_finite() {
        let bx = vec![(-rnt, -rs), (rnc, -rs), (rnc, rs), (-rnt, rs), (-rnt, -rs)];
        t!(chart
            .draw_series(DashedLineSeries::new(bx, 8, 4, PURPLE.stroke_width(2)))
            .map(|s| s
                .label(format!(
                    "bond strength box: −{rnt:.0} ≤ Fn ≤ {rnc:.0} kN, |Ft| ≤ {rs:.0} kN"
                ))
                .legend(|(x, y)| dashed_legend!(x, y, PURPLE))));
    }
    let xe = x1.max(0.0);
    for (i, s) in [1.0, -1.0].into_iter().enumerate() {
        let series = t!(chart.draw_series(LineSeries::new(
            vec![(0.0, 0.0), (xe, s * mu * xe)],
            ORANGE.stroke_width(2)
        )));
        if i == 0 {
            series
                .label(format!("Mohr–Coulomb: |Ft| = μ Fn, μ = tan φ = {mu:.3}"))
                .legend(|(x, y)| {
                    PathElement::new(vec![(x, y), (x + 22, y)], ORANGE.stroke_width(2))
                });
        }
    }
    t!(chart
        .draw_series(LineSeries::new(pts.clone(), BONDED.stroke_width(2)))
        .map(|s| s
            .label("path of contact 1 (Fn1, Ft1)")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 22, y)], BONDED.stroke_width(2)))));
    if let Some(&f) = pts.first() {
        t!(chart
            .draw_series(std::iter::once(Circle::new(f, 5, BONDED.filled())))
            .map(|s| s
                .label("start of the biaxial stage")
                .legend(|(x, y)| Circle::new((x + 10, y), 4, BONDED.filled()))));
    }
    if let (Some(e), Some(&l)) = (collapse, pts.last()) {
        t!(chart
            .draw_series(std::iter::once(Cross::new(l, 7, BLACK_.stroke_width(2))))
            .map(|s| s
                .label(format!(
                    "cell collapses (ε1 = {e:.2} %): all forces drop to 0"
                ))
                .legend(|(x, y)| Cross::new((x + 10, y), 5, BLACK_.stroke_width(2)))));
    }
    // The path at each failure of the cell.
    for f in ch {
        let Some(c) = cells
            .iter()
            .min_by(|a, b| (a.e1 - f.e1).abs().total_cmp(&(b.e1 - f.e1).abs()))
        else {
            continue;
        };
        // The last state before the failure.
        let before = cells.iter().rev().find(|c| c.e1 < f.e1 - 1e-9).unwrap_or(c);
        let col = mode_colour(f.mode);
        t!(chart
            .draw_series(std::iter::once(TriangleMarker::new(
                (before.fn1, before.ft1),
                8,
                col.filled()
            )))
            .map(|s| s
                .label(format!(
                    "bond {} fails in {} (ε1 = {:.2} %)",
                    f.contact,
                    f.mode.name(),
                    f.e1
                ))
                .legend(move |(x, y)| TriangleMarker::new((x + 10, y), 6, col.filled()))));
    }
    t!(chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerLeft)
        .label_font((FONT, 14))
        .background_style(WHITE.mix(0.9))
        .border_style(GREY)
        .draw());
    Ok(())
}

/// Figs. 19 and 21: the contact forces of one cell and its (Fn1, Ft1) path.
fn fig_forces(p: &Path, r: &Runs, n: u32, theta: f64) -> Result<(), String> {
    let cells = r.b.cell(theta);
    let ch = r.b.chronology(theta);
    let last = ch.iter().map(|f| f.e1).fold(1.0, f64::max);
    let x = (0.0, (last * 1.4).max(2.0));
    let (rnc, rnt, _) = r.b.strengths().unwrap_or((f64::NAN, f64::NAN, f64::NAN));
    let title_a = if n == 21 {
        format!("(a) contact forces, bond 2 normal force Fn2 in blue (θ = {theta}°)")
    } else {
        format!("(a) contact forces (θ = {theta}°)")
    };
    figure(
        p,
        (1800, 680),
        &format!("Fig. {n}: contact forces of the H-cell θ = {theta}° along the biaxial test"),
        |a| {
            let (l, rr) = a.split_horizontally(900);
            let mut c = Chart::new(
                title_a.clone(),
                EPS1,
                "contact force [kN] (compression > 0)",
                x,
            );
            c.curves.push(curve(
                "Fn1 (bond 1, normal)",
                RED,
                cells.iter().map(|c| (c.e1, c.fn1)).collect(),
            ));
            c.curves.push(curve(
                "Ft1 (bond 1, tangential)",
                GREEN,
                cells.iter().map(|c| (c.e1, c.ft1)).collect(),
            ));
            c.curves.push(curve(
                "Fn2 (bond 2, normal)",
                BLUE,
                cells.iter().map(|c| (c.e1, c.fn2)).collect(),
            ));
            if rnc.is_finite() {
                c.hlines
                    .push(line(rnc, format!("Rnc = {rnc:.0} kN"), PURPLE));
                c.hlines
                    .push(line(-rnt, format!("−Rnt = −{rnt:.0} kN"), PURPLE));
            }
            for f in &ch {
                c.vlines.push(line(
                    f.e1,
                    format!(
                        "bond {} fails in {} ({:.2} %)",
                        f.contact,
                        f.mode.name(),
                        f.e1
                    ),
                    mode_colour(f.mode),
                ));
            }
            c.legend = SeriesLabelPosition::LowerLeft;
            c.draw(&l)?;
            force_plane(
                &rr,
                &format!("(b) bond 1 in the Mohr–Coulomb plane (θ = {theta}°)"),
                &r.b,
                cells,
                &ch,
            )
        },
    )
}

// ------------------------------------------------------------------ main

fn main() {
    if let Err(e) = run() {
        eprintln!("paper_figures: {e}");
        std::process::exit(2);
    }
}

fn run() -> Result<(), String> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.len() != 3 {
        return Err("usage: paper_figures RUNS FIGURES NUMBERS".into());
    }
    let runs = PathBuf::from(&args[0]);
    let out = PathBuf::from(&args[1]);
    std::fs::create_dir_all(&out).map_err(|e| format!("{}: {e}", out.display()))?;
    let load = |n: &str| Run::load(&runs.join(n)).map_err(|e| format!("{n}: {e}"));
    let r = Runs {
        b: load("biaxial-bonded")?,
        u: load("biaxial-unbonded")?,
        rs: load("biaxial-rs800")?,
        rn: load("biaxial-rn800")?,
        lam: [
            (-0.8, load("proportional-lambda-0.8")?),
            (-1.0, load("proportional-lambda-1.0")?),
            (-1.2, load("proportional-lambda-1.2")?),
        ],
    };
    let num = numbers(&r);
    let (_, b_pt) = rate_points(&r.b.h);
    let d = end_of_regime(&r.b.h);
    let tracked = [45.0, 47.0, 49.0, 53.0, 55.0, 71.0];
    fig09(&out.join("fig09.svg"), &r)?;
    fig10(&out.join("fig10.svg"), &r)?;
    fig11(&out.join("fig11.svg"), &r)?;
    fig12(&out.join("fig12.svg"), &r)?;
    fig13(&out.join("fig13.svg"), &r)?;
    fig14(&out.join("fig14.svg"), &r, d)?;
    fig15(&out.join("fig15.svg"), &r, b_pt.0)?;
    fig16(&out.join("fig16.svg"), &r)?;
    fig17(&out.join("fig17.svg"), &r, &tracked)?;
    fig_meso(&out.join("fig18.svg"), &r, 18, 53.5, b_pt.0)?;
    fig_forces(&out.join("fig19.svg"), &r, 19, 53.5)?;
    fig_meso(&out.join("fig20.svg"), &r, 20, 49.0, b_pt.0)?;
    fig_forces(&out.join("fig21.svg"), &r, 21, 49.0)?;
    let np = PathBuf::from(&args[2]);
    std::fs::write(&np, num.0).map_err(|e| format!("{}: {e}", np.display()))?;
    println!("wrote {}", np.display());
    Ok(())
}

/// D: the end of the shear-and-traction regime, where the failure ratio
/// has reached 95 % of its final value.
fn end_of_regime(h: &[Pt]) -> f64 {
    let fin = h.last().map(|p| p.r).unwrap_or(0.0);
    h.iter()
        .find(|p| p.r >= 0.95 * fin)
        .map(|p| p.e1)
        .unwrap_or(0.0)
}

/// The step-wise change of ε2 per unit ε1 around `e` against its median before.
fn jump(h: &[Pt], e: f64, f: impl Fn(&Pt) -> f64) -> (f64, f64) {
    let slopes: Vec<(f64, f64)> = h
        .windows(2)
        .map(|w| (w[1].e1, (f(&w[1]) - f(&w[0])) / (w[1].e1 - w[0].e1)))
        .collect();
    let at = slopes
        .iter()
        .filter(|s| (s.0 - e).abs() <= 0.015)
        .map(|s| s.1.abs())
        .fold(0.0, f64::max);
    let mut before: Vec<f64> = slopes
        .iter()
        .filter(|s| s.0 < e - 0.1 && s.0 > 0.05)
        .map(|s| s.1.abs())
        .collect();
    before.sort_by(f64::total_cmp);
    let med = before.get(before.len() / 2).copied().unwrap_or(f64::NAN);
    (at, med)
}

/// The failure ratio at ε1 = `e`, and by mode.
fn at_modes(b: &[Pt], e: f64) -> String {
    let p = |f: fn(&Pt) -> f64| 100.0 * interp(b, e, f);
    format!(
        "R = {:.1} % (c {:.1}, t {:.1}, s {:.1})",
        p(|x| x.r),
        p(|x| x.rc),
        p(|x| x.rt),
        p(|x| x.rs)
    )
}

fn numbers(r: &Runs) -> Numbers {
    let mut n = Numbers(String::from(
        "# Numbers measured on the paper runs\n\nWritten by `./scripts/paper` \
         (`crates/hbond-cli/examples/paper_figures.rs`); `docs/paper.md` quotes them. \
         Strains in %, from the end of the consolidation; stresses in kPa.\n",
    ));
    let b = &r.b.h;
    let u = &r.u.h;
    let fp = first_peak(b, 0.03).unwrap_or(0);
    let (tr, p2) = second_peak(b, fp);
    let up = argmax(u, |p| p.q);
    n.section("Fig. 9: bonded against unbonded");
    n.row(
        "bonded first peak q, ε1",
        format!("{:.0} kPa at {:.2} %", b[fp].q, b[fp].e1),
    );
    n.row(
        "unbonded q at the same ε1",
        format!("{:.0} kPa", r.u.at(b[fp].e1, |p| p.q)),
    );
    n.row(
        "bonded trough after the first peak",
        format!("{:.0} kPa at {:.2} %", b[tr].q, b[tr].e1),
    );
    n.row(
        "bonded relative drop first peak → trough",
        format!("{:.0} %", 100.0 * (b[fp].q - b[tr].q) / b[fp].q),
    );
    match p2 {
        Some(p2) => {
            n.row(
                "bonded second peak",
                format!("{:.0} kPa at {:.2} %", b[p2].q, b[p2].e1),
            );
            n.row(
                "bonded drop second peak → end",
                format!("{:.0} %", 100.0 * (b[p2].q - b[b.len() - 1].q) / b[p2].q),
            );
        }
        None => n.row("bonded second peak", "none"),
    }
    n.row(
        "unbonded peak",
        format!("{:.0} kPa at {:.2} %", u[up].q, u[up].e1),
    );
    let ue = u[u.len() - 1];
    n.row(
        "unbonded relative drop peak → end",
        format!(
            "{:.0} % (q = {:.0} kPa at {:.1} %)",
            100.0 * (u[up].q - ue.q) / u[up].q,
            ue.q,
            ue.e1
        ),
    );
    n.row(
        "bonded / unbonded q at the end",
        format!("{:.2}", b[b.len() - 1].q / ue.q),
    );
    for e in [2.0, 3.0, 5.0] {
        n.row(
            &format!("bonded / unbonded q at {e} %"),
            format!("{:.2}", r.b.at(e, |p| p.q) / r.u.at(e, |p| p.q)),
        );
    }
    let bc = argmax(b, |p| p.ev);
    let uc = argmax(u, |p| p.ev);
    n.row(
        "bonded max contraction εv",
        format!("{:.2} % at {:.2} %", b[bc].ev, b[bc].e1),
    );
    n.row(
        "unbonded max contraction εv",
        format!("{:.2} % at {:.2} %", u[uc].ev, u[uc].e1),
    );
    n.row(
        "εv at the end: bonded, unbonded",
        format!("{:.2} %, {:.2} %", b[b.len() - 1].ev, ue.ev),
    );
    let sigma = |q: f64| ((q / 2.0) / (100.0 + q / 2.0)).asin().to_degrees();
    n.row(
        "mobilised friction angle at the unbonded peak",
        format!("{:.1}°", sigma(u[up].q)),
    );

    n.section("Fig. 10: bond strengths");
    for (name, run) in [
        ("Rs = 600, Rn = 500", &r.b),
        ("Rs = 800", &r.rs),
        ("Rnc = Rnt = 800", &r.rn),
    ] {
        let h = &run.h;
        let p = first_peak(h, 0.03).unwrap_or(0);
        n.row(
            &format!("{name}: first peak"),
            format!("{:.0} kPa at {:.2} %", h[p].q, h[p].e1),
        );
        n.row(
            &format!("{name}: first compression, shear, traction"),
            format!(
                "{}, {}, {}",
                opt(run.first(Mode::Compression, None), "%"),
                opt(run.first(Mode::Shear, None), "%"),
                opt(run.first(Mode::Traction, None), "%")
            ),
        );
        n.row(
            &format!("{name}: q / unbonded q at 3 %, at 10 %"),
            format!(
                "{:.2}, {:.2}",
                run.at(3.0, |p| p.q) / r.u.at(3.0, |p| p.q),
                h[h.len() - 1].q / ue.q
            ),
        );
    }

    n.section("Figs. 11–12: proportional strain paths");
    for (l, run) in &r.lam {
        let h = &run.h;
        let m = argmax(h, |p| p.q);
        n.row(
            &format!("λ = {l}: q at 0.5, 1, 2.5, 5 %"),
            format!(
                "{:.0}, {:.0}, {:.0}, {:.0} kPa",
                run.at(0.5, |p| p.q),
                run.at(1.0, |p| p.q),
                run.at(2.5, |p| p.q),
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
        n.row(&format!("λ = {l}: shape"), shape(h));
        let c2 = run.first(Mode::Compression, Some(2));
        let t2 = run.first(Mode::Traction, Some(2));
        n.row(
            &format!("λ = {l}: first bond-2 compression, traction"),
            format!("{}, {}", opt(c2, "%"), opt(t2, "%")),
        );
        let before = run
            .fails
            .iter()
            .filter(|f| f.mode == Mode::Compression && t2.is_none_or(|t| f.e1 < t))
            .count();
        n.row(
            &format!("λ = {l}: compression failures before the first traction failure"),
            before,
        );
        n.row(
            &format!("λ = {l}: failure ratio at the end"),
            format!("{:.2}", h[h.len() - 1].r),
        );
        n.row(
            &format!("λ = {l}: active (not collapsed) cells at the end"),
            format!("{:.2}", h[h.len() - 1].active),
        );
    }

    n.section("Figs. 13–14: failure rate and ratio");
    let (a_pts, b_pt) = rate_points(b);
    let per_step = rate(b, 1e-9, |p| p.r);
    let ps = per_step
        .iter()
        .max_by(|x, y| x.1.total_cmp(&y.1))
        .copied()
        .unwrap_or((0.0, 0.0));
    n.row(
        "first compression, shear, traction failure",
        format!(
            "{}, {}, {}",
            opt(r.b.first(Mode::Compression, None), "%"),
            opt(r.b.first(Mode::Shear, None), "%"),
            opt(r.b.first(Mode::Traction, None), "%")
        ),
    );
    n.row(
        "first failure of bond 1 by mode (c, s, t)",
        format!(
            "{}, {}, {}",
            opt(r.b.first(Mode::Compression, Some(1)), "%"),
            opt(r.b.first(Mode::Shear, Some(1)), "%"),
            opt(r.b.first(Mode::Traction, Some(1)), "%")
        ),
    );
    n.row(
        "first failure of bond 2 by mode (c, t)",
        format!(
            "{}, {}",
            opt(r.b.first(Mode::Compression, Some(2)), "%"),
            opt(r.b.first(Mode::Traction, Some(2)), "%")
        ),
    );
    n.row(
        "per-step failure-rate peak",
        format!(
            "{:.1} at ε1 = {:.3} % (stress peak at {:.2} %)",
            ps.1, ps.0, b[fp].e1
        ),
    );
    for (a, nm) in a_pts.iter().zip(A_NAMES) {
        n.row(
            &format!("point {nm} (rate peak before B, 0.02 % windows)"),
            format!("rate {:.1} at {:.2} %: {}", a.1, a.0, at_modes(b, a.0)),
        );
    }
    n.row(
        "point B (rate peak, 0.02 % windows)",
        format!("rate {:.1} at {:.2} %", b_pt.1, b_pt.0),
    );
    let rt = rate(b, 0.02, |p| p.r);
    let after = rt
        .iter()
        .filter(|p| p.0 > b_pt.0 + 0.1 && p.0 < b_pt.0 + 0.3)
        .map(|p| p.1)
        .fold(0.0, f64::max);
    n.row("max rate 0.1–0.3 % after B", format!("{after:.1}"));
    let at = |e: f64| at_modes(b, e);
    n.row("ratio at the stress peak", at(b[fp].e1));
    n.row("ratio 0.05 % after the stress peak", at(b[fp].e1 + 0.05));
    n.row("ratio 0.2 % after the stress peak", at(b[fp].e1 + 0.2));
    let d = end_of_regime(b);
    n.row(
        "point D (95 % of the final ratio)",
        format!("{d:.2} %: {}", at(d)),
    );
    n.row("ratio at the end", at(b[b.len() - 1].e1));
    n.row(
        "active (not collapsed) cells at the peak, 0.2 % later, at the end",
        format!(
            "{:.2}, {:.2}, {:.2}",
            b[fp].active,
            r.b.at(b[fp].e1 + 0.2, |p| p.active),
            b[b.len() - 1].active
        ),
    );

    n.section("Fig. 15: volumetric and lateral strains");
    let (j2, m2) = jump(b, b_pt.0, |p| p.e2);
    let (jv, mv) = jump(b, b_pt.0, |p| p.ev);
    n.row(
        "\\|dε2/dε1\\| at B, median before",
        format!("{j2:.1}, {m2:.2}"),
    );
    n.row(
        "\\|dεv/dε1\\| at B, median before",
        format!("{jv:.1}, {mv:.2}"),
    );
    let z = b.iter().find(|p| p.e2_total < 0.0).map(|p| p.e1);
    n.row(
        "total ε2 (with consolidation) at the start, turns negative at",
        format!("{:.3} %, {}", b[0].e2_total, opt(z, "%")),
    );

    n.section("Fig. 16: domains (bond maps)");
    for (lo, hi, k, label) in bands(&r.b) {
        if lo < 90.0 {
            n.row(
                &format!(
                    "θ = {}",
                    theta_range(lo, hi, 180.0 / r.b.scene.fabric.directions as f64)
                ),
                format!("{k}: {label}"),
            );
        }
    }

    n.section("Fig. 17: chronology of the tracked cells");
    for t in [45.0, 47.0, 49.0, 53.0, 53.5, 55.0, 71.0] {
        let ch = r.b.chronology(t);
        let s: Vec<String> = ch
            .iter()
            .map(|f| format!("bond {} {} at {:.2} %", f.contact, f.mode.name(), f.e1))
            .collect();
        let collapsed = r.b.cell(t).iter().find(|c| c.collapsed).map(|c| c.e1);
        n.row(
            &format!("θ = {t}°"),
            format!(
                "{} (cell collapses at {})",
                if s.is_empty() {
                    "no failure".into()
                } else {
                    s.join(", then ")
                },
                opt(collapsed, "%")
            ),
        );
    }

    n.section("Figs. 17–21: the tracked cells");
    for t in [45.0, 47.0, 49.0, 53.0, 53.5, 55.0, 71.0] {
        let c = r.b.cell(t);
        if c.is_empty() {
            continue;
        }
        let active: Vec<&CellPt> = c.iter().filter(|c| !c.collapsed).collect();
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
            .find(|c| c.c1 == "sliding" && !c.collapsed)
            .map(|c| c.e1);
        n.row(
            &format!("{t}°: contact 1 slides (Coulomb limit) from"),
            opt(slid, "%"),
        );
        let ch = r.b.chronology(t);
        n.row(&format!("{t}°: failures"), code(&ch));
    }
    n
}
