//! Figures of a run or a sweep, as SVG files next to the results.
//!
//! The figures are drawn from the files of a run directory, read back:
//! `history.csv`, `failures.csv`, `cells.csv` and `scene.yaml` (for the
//! bond strengths and the friction angle). A sweep directory (one with a
//! `sweep.csv`) gets the `q–ε1` curves of its runs overlaid. After an
//! isotropic consolidation, strains are measured from its end (the
//! `eps11_stage` of the loading stage, as the paper and the summary's
//! "from the start of stage" strain); otherwise from the unloaded state.
//! The drawing is the [`crate::chart`] layer's, the measurements the
//! [`crate::analysis`] module's.
//!
//! | file | what it shows |
//! | --- | --- |
//! | `q_eps1.svg` | deviatoric stress `q = σ11 − σ22` against the axial strain |
//! | `epsv_eps1.svg` | volumetric strain `εv = ε11 + ε22` against the axial strain |
//! | `bond_failure.svg` | the bond failure ratio and its rate `dR/dε1`, by mode |
//! | `failure_map.svg` | orientation θ against the axial strain at failure, bond 1 and bond 2 (paper Figs. 12, 16) |
//! | `sigma12_eps12.svg` | where a stage drives shear: the shear stress `σ12` against `ε12` |
//! | `cell_<θ>deg.svg` | a tracked cell: its contact forces, and contact 1 in the (Fn, Ft) plane (paper Figs. 19, 21) |
//! | `cycles.svg` | cyclic stages: the `q–ε1` loops coloured by cycle, and the bond failures per cycle |
//! | `p_q.svg` | a stress path (a `constant_p` stage): `q` against `p` |
//! | `second_order_work.svg` | the normalised second-order work of each step against ε1 (docs/theory.md §12, eq. (66)) |
//! | `sweep_q_eps1.svg` | a sweep: the `q–ε1` curve of every run |
//!
//! `hbond probe --plot` draws, next to `probe.csv` ([`plot_probe`]):
//!
//! | file | what it shows |
//! | --- | --- |
//! | `probe_envelope.svg` | the response envelope: `(dσ11, dσ22)` of strain probes, `(dε11, dε22)` of stress probes |
//! | `probe_w2.svg` | the second-order work `w2` against the probe direction ψ, its negative directions marked |

use crate::analysis::{self, CellPoint, Failure, Loading, Point};
use crate::chart::{
    self, curve, line, mark, mode_colour, span0, Area, Chart, Curve, DrawResult, Envelope,
    FailureMap, ForcePlane, Panel, BLUE, GREEN, INK, MODES, PURPLE, RED,
};
use hbond_core::driver::probe::ProbeControl;
use hbond_core::FailureMode;
use hbond_io::output::read_run;
use hbond_io::rows::{self, FailureRow, HistoryRow, ProbeRow, ReadError};
use hbond_io::sweep::SweepStatus;
use plotters::prelude::SeriesLabelPosition;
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

const W: u32 = 900;
const H: u32 = 600;
const EPS1: &str = "axial strain ε1 [%]";
const EPS1_LOADING: &str = "axial strain ε1 from the end of consolidation [%]";

/// The y range of a curve whose values differ by rounding alone: centred
/// on their mean, a span of `floor`, so that no axis shows noise as data.
fn y_range(values: impl Iterator<Item = f64>, floor: f64) -> Option<(f64, f64)> {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
    if !lo.is_finite() || hi - lo >= floor || floor <= 0.0 {
        return None;
    }
    let mid = 0.5 * (lo + hi);
    let mid = if mid.abs() < floor { 0.0 } else { mid };
    Some((mid - floor, mid + floor))
}

/// Write the SVG figure `path`, drawn by `draw`.
fn svg(path: &Path, size: (u32, u32), draw: impl FnOnce(&Area<'_>) -> DrawResult) -> Result<()> {
    chart::svg(path, size, draw).map_err(|message| PlotError::Draw {
        path: path.to_path_buf(),
        message,
    })
}

/// Two panels side by side, each `W` wide, below a title line if given.
fn pair(
    path: &Path,
    size: (u32, u32),
    title: Option<&str>,
    left: &dyn Panel,
    right: &dyn Panel,
) -> Result<()> {
    chart::side_by_side(path, size, title, W, left, right).map_err(|message| PlotError::Draw {
        path: path.to_path_buf(),
        message,
    })
}

/// `(ε1, f)` of every step.
fn series(h: &[Point], f: impl Fn(&Point) -> f64) -> Vec<(f64, f64)> {
    h.iter().map(|p| (p.e1, f(p))).collect()
}

/// The ε1 range of the steps.
fn strain_range(h: &[Point]) -> (f64, f64) {
    span0(h.iter().map(|p| p.e1), 0.02)
}

/// One curve against ε1; `floor` is the smallest y span drawn (a curve
/// flatter than that is drawn flat, not as rounding noise).
fn single(
    path: &Path,
    title: String,
    (x_desc, y_desc): (&str, &str),
    h: &[Point],
    f: impl Fn(&Point) -> f64,
    floor: f64,
) -> Result<()> {
    let mut c = Chart::new(title, x_desc, y_desc, strain_range(h));
    c.y = y_range(h.iter().map(&f), floor);
    c.curves.push(curve("", INK, series(h, f)));
    svg(path, (W, H), |a| c.draw(a))
}

/// `q` against ε1, with the shaded band `q ± q_error` of the run's own
/// estimate of its discretization error in the orientations
/// (docs/theory.md §11). `rows` are the history rows of the points `h`.
fn q_figure(
    path: &Path,
    title: String,
    x_desc: &str,
    h: &[Point],
    rows: &[HistoryRow],
    floor: f64,
) -> Result<()> {
    let mut c = Chart::new(title, x_desc, "q = σ11 − σ22 [kPa]", strain_range(h));
    c.y = y_range(h.iter().map(|p| p.q), floor);
    let band: Vec<(f64, f64, f64)> = h
        .iter()
        .zip(rows)
        .map(|(p, r)| (p.e1, p.q - r.q_error / 1e3, p.q + r.q_error / 1e3))
        .collect();
    if band.iter().any(|b| b.2 > b.1) {
        c.bands.push(chart::Band {
            label: "q ± q_error (estimated direction error)".into(),
            colour: chart::BLUE,
            points: band,
        });
        c.curves.push(curve("q", INK, series(h, |p| p.q)));
        c.legend = SeriesLabelPosition::UpperRight;
    } else {
        c.curves.push(curve("", INK, series(h, |p| p.q)));
    }
    svg(path, (W, H), |a| c.draw(a))
}

/// The failure ratio and rate by mode.
fn bond_failure(path: &Path, name: &str, x_desc: &str, h: &[Point]) -> Result<()> {
    let x = strain_range(h);
    let (e0, e1) = chart::span(h.iter().map(|p| p.e1), 0.0);
    let width = ((e1 - e0) / 80.0).max(1e-9);
    let mut ratio = Chart::new(
        format!("Bond failure ratio by mode ({name})"),
        x_desc,
        "bond failure ratio R [% of all bonds]",
        x,
    );
    ratio
        .curves
        .push(curve("all modes", INK, series(h, |p| 100.0 * p.ratio)));
    ratio.legend = SeriesLabelPosition::UpperLeft;
    let mut rates = Chart::new(
        "Bond failure rate dR/dε1 by mode",
        x_desc,
        "dR/dε1 [% of all bonds per % of ε1]",
        x,
    );
    for m in FailureMode::ALL {
        let c = mode_colour(m);
        ratio
            .curves
            .push(curve(m.as_str(), c, series(h, |p| 100.0 * p.failed(m))));
        // dR/dε1 of the fractions is the rate in % of all bonds per % of ε1
        // (`analysis::rate` takes ε1 in % and divides by it as a fraction).
        let r = analysis::rate(h, width, |p| p.failed(m));
        rates.curves.push(curve(
            m.as_str(),
            c,
            r.iter().map(analysis::Rate::point).collect(),
        ));
    }
    pair(path, (2 * W, H), None, &ratio, &rates)
}

/// Orientation against the axial strain at failure, bond 1 and bond 2; the
/// dashed lines are at the first failure of each mode in the loading
/// (`first`: ε1 [%] of the earliest failure of each mode and bond).
fn failure_map(
    path: &Path,
    name: &str,
    l: &Loading,
    first: &[(u8, FailureMode, f64)],
) -> Result<()> {
    // The strain range of the failures (of the whole run when none failed),
    // so the points are spread over the panel.
    let x = if l.failures.is_empty() {
        strain_range(&l.points)
    } else {
        span0(l.failures.iter().map(|f| f.e1), 0.06)
    };
    let panel = |title, contact: u8| FailureMap {
        title,
        failures: l
            .failures
            .iter()
            .filter(|f| f.contact == contact)
            .map(|f| (f.e1, f.theta, f.mode))
            .collect(),
        colours: MODES.pairs(&FailureMode::ALL),
        x,
        first_lines: FailureMode::ALL
            .iter()
            .map(|&m| (m, format!("first {}", m.as_str())))
            .collect(),
        first_at: first
            .iter()
            .filter(|f| f.0 == contact)
            .map(|f| (f.1, f.2))
            .collect(),
        bands: Vec::new(),
    };
    let b1 = panel("Bond 1 (the four inclined contacts)", 1);
    let b2 = panel("Bond 2 (the two axial contacts)", 2);
    let title = format!("Failure maps: axial strain at which each cell's bond fails ({name}); dashed: first failure of each mode");
    pair(path, (2 * W, H + 40), Some(&title), &b1, &b2)
}

/// A tracked cell: forces against ε1, and contact 1 in the (Fn, Ft) plane.
fn cell_figure(
    path: &Path,
    theta: f64,
    cell: &[CellPoint],
    failures: &[&Failure],
    envelope: Envelope,
) -> Result<()> {
    // A collapsed cell carries no force: show the strains up to its collapse.
    let last_loaded = cell
        .iter()
        .rposition(|c| c.fn1 != 0.0 || c.ft1 != 0.0 || c.fn2 != 0.0);
    let (cell, collapsed) = match last_loaded {
        Some(i) if i + 2 < cell.len() => {
            let e_end = cell[cell.len() - 1].e1;
            let e_col = cell[i + 1].e1;
            let cut = (e_col + 0.25 * (e_col - cell[0].e1)).min(e_end);
            let n = cell.iter().position(|c| c.e1 > cut).unwrap_or(cell.len());
            (&cell[..n.max(i + 2)], Some(e_col))
        }
        _ => (cell, None),
    };
    let forces_title = match collapsed {
        Some(e) => {
            format!("Contact forces of the cell θ = {theta}° (no force after ε1 = {e:.2} %)")
        }
        None => format!("Contact forces of the cell θ = {theta}°"),
    };
    let along = |f: fn(&CellPoint) -> f64| cell.iter().map(|c| (c.e1, f(c))).collect();
    let mut forces = Chart::new(
        forces_title,
        EPS1,
        "contact force [kN] (compression > 0)",
        span0(cell.iter().map(|c| c.e1), 0.02),
    );
    forces.curves = vec![
        curve("Fn1 (contact 1, normal)", RED, along(|c| c.fn1)),
        curve("Ft1 (contact 1, tangential)", GREEN, along(|c| c.ft1)),
        curve("Fn2 (contact 2, normal)", BLUE, along(|c| c.fn2)),
    ];
    let (rnc, rnt, _) = envelope.strengths();
    if rnc.is_finite() {
        forces
            .hlines
            .push(line(rnc, format!("Rnc = {rnc:.0} kN"), PURPLE));
    }
    if rnt.is_finite() {
        forces
            .hlines
            .push(line(-rnt, format!("−Rnt = −{rnt:.0} kN"), PURPLE));
    }
    let fails_text = |f: &Failure| {
        format!(
            "bond {} fails in {} (ε1 = {:.2} %)",
            f.contact,
            f.mode.as_str(),
            f.e1
        )
    };
    // Dashed lines where this cell's bonds fail.
    forces.vlines = failures
        .iter()
        .map(|f| line(f.e1, fails_text(f), mode_colour(f.mode)))
        .collect();
    // The path of contact 1 up to the last state that carries a force: the
    // jump to zero at a collapse is not a path through the plane.
    let loaded = last_loaded.map_or(cell.len(), |i| (i + 1).min(cell.len()));
    let plane = ForcePlane {
        title: format!("Contact 1 of the cell θ = {theta}° in the (Fn, Ft) plane"),
        path: cell[..loaded].iter().map(|c| (c.fn1, c.ft1)).collect(),
        envelope,
        coulomb_label: format!("Coulomb: Ft = ±μ Fn, μ = {:.3}", envelope.mu),
        path_label: "path of contact 1".into(),
        start_label: "start".into(),
        end_label: Some(
            if collapsed.is_some() {
                "last loaded state, then the cell collapses"
            } else {
                "end"
            }
            .into(),
        ),
        failures: failures
            .iter()
            .filter_map(|f| {
                let s = analysis::state_before(&cell[..loaded], f.e1)?;
                Some(mark(s.fn1, s.ft1, fails_text(f), mode_colour(f.mode)))
            })
            .collect(),
    };
    let title = format!("Cell θ = {theta}°");
    pair(path, (2 * W, H + 40), Some(&title), &forces, &plane)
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

/// The history row that ends the isotropic consolidation of a run whose
/// scene starts with one and goes on: its strains are plotted from there,
/// the strain from the start of the loading stage that `hbond run` and
/// `hbond sweep` lead with.
fn consolidation_base(
    scene: Option<&hbond_io::scene::Scene>,
    history: &[HistoryRow],
) -> Option<usize> {
    let consolidated = scene.is_some_and(|s| {
        s.stages.len() > 1 && matches!(s.stages[0], hbond_core::params::Stage::Isotropic { .. })
    });
    consolidated
        .then(|| analysis::consolidation_end(history))
        .flatten()
}

/// Draw every figure of the run in `dir`; returns the files written.
pub fn plot_run(dir: &Path) -> Result<Vec<PathBuf>> {
    let run = read_run(dir)?;
    let scene = hbond_io::scene::from_path(&dir.join("scene.yaml"), &[]).ok();
    // After an isotropic consolidation, strains from its end.
    let base = consolidation_base(scene.as_ref(), &run.history);
    let (l, x_desc, origin) = match base.and_then(|b| {
        Loading::after_consolidation(&run.history, &run.failures, &run.cells).map(|l| (l, b))
    }) {
        Some((l, b)) => (l, EPS1_LOADING, run.history[b].eps11),
        None => (
            Loading::from_start(&run.history, &run.failures, &run.cells),
            EPS1,
            0.0,
        ),
    };
    let first = first_failures(&run.failures, &run.history, origin);
    // The history rows of the loading's points.
    let h_base = base
        .filter(|_| l.points.len() < run.history.len())
        .unwrap_or(0);
    // The stress scale: a curve flatter than 1e-9 of it is rounding noise.
    let scale = run
        .history
        .iter()
        .map(|r| r.sig11.abs().max(r.sig22.abs()).max(r.sig12.abs()))
        .fold(0.0f64, f64::max);
    let floor_kpa = 1e-9 * scale / 1e3;
    let stress_path = scene.as_ref().is_some_and(|s| {
        s.stages
            .iter()
            .any(|st| matches!(st, hbond_core::params::Stage::ConstantP { .. }))
    });
    let bonded = scene.as_ref().is_none_or(|s| s.material.bond.is_some());
    let drives_shear = run.history.iter().any(|r| r.eps12 != 0.0)
        || scene
            .as_ref()
            .is_some_and(|s| s.stages.iter().any(|st| !st.imposes_no_shear()));
    // Without a scene, no strength box and no Coulomb lines.
    let envelope = scene.as_ref().map_or(
        Envelope {
            strength: None,
            mu: f64::NAN,
        },
        |s| Envelope::of(&s.material),
    );
    let name = scene.map(|s| s.name).unwrap_or_else(|| {
        dir.file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default()
    });
    let h = &l.points;
    let mut out = Vec::new();
    let mut emit = |file: &str, f: &dyn Fn(&Path) -> Result<()>| -> Result<()> {
        let p = dir.join(file);
        f(&p)?;
        out.push(p);
        Ok(())
    };
    emit("q_eps1.svg", &|p| {
        let title = format!("Deviatoric stress q against axial strain ({name})");
        q_figure(p, title, x_desc, h, &run.history[h_base..], floor_kpa)
    })?;
    emit("epsv_eps1.svg", &|p| {
        let title = format!("Volumetric strain against axial strain ({name})");
        single(
            p,
            title,
            (x_desc, "εv = ε11 + ε22 [%] (contraction > 0)"),
            h,
            |p| p.ev,
            1e-12,
        )
    })?;
    if drives_shear {
        emit("sigma12_eps12.svg", &|p| shear(p, &name, &run.history))?;
    }
    emit("bond_failure.svg", &|p| bond_failure(p, &name, x_desc, h))?;
    emit("failure_map.svg", &|p| failure_map(p, &name, &l, &first))?;
    if run.history.iter().any(|r| r.cycle > 0) {
        emit("cycles.svg", &|p| {
            cycles(p, &name, &run.history, &run.failures, bonded)
        })?;
    }
    if stress_path {
        emit("p_q.svg", &|p| p_q(p, &name, &run.history))?;
    }
    emit("second_order_work.svg", &|p| {
        second_order_work(p, &name, x_desc, h, &run.history[h_base..])
    })?;
    for c in &l.cells {
        let t = (c.theta * 1e3).round() / 1e3;
        let fails = l.chronology(c.theta);
        emit(&cell_file_name(c.theta), &|p| {
            cell_figure(p, t, &c.points, &fails, envelope)
        })?;
    }
    Ok(out)
}

/// The `q–ε1` loops of the cyclic stages, coloured by cycle (ε1 from the
/// start of each row's stage), and the bond failures of each cycle
/// (`failures.csv` rows dated by the `cycle` of their step in the history).
fn cycles(
    path: &Path,
    name: &str,
    h: &[HistoryRow],
    failures: &[FailureRow],
    bonded: bool,
) -> Result<()> {
    let n = h.iter().map(|r| r.cycle).max().unwrap_or(0);
    let mut loops = Chart::new(
        format!("q against ε1, by cycle ({name})"),
        "axial strain ε1 from the start of the stage [%]",
        "q = σ11 − σ22 [kPa]",
        span0(
            h.iter()
                .filter(|r| r.cycle > 0)
                .map(|r| 100.0 * r.eps11_stage),
            0.04,
        ),
    );
    for c in 1..=n {
        // From the last state of the cycle before, so the loops join.
        let first = h.iter().position(|r| r.cycle == c);
        let Some(first) = first else { continue };
        let start = first.saturating_sub(1);
        let pts: Vec<(f64, f64)> = h[start..]
            .iter()
            .enumerate()
            .take_while(|(i, r)| r.cycle == c || *i == 0)
            .map(|(_, r)| {
                // The row before the cycle's first may belong to another
                // stage: measure it as the cycle's own stage does.
                let e = if r.cycle == c || r.stage == h[first].stage {
                    r.eps11_stage
                } else {
                    h[first].eps11_stage - (h[first].eps11 - r.eps11)
                };
                (100.0 * e, r.q / 1e3)
            })
            .collect();
        loops
            .curves
            .push(curve(format!("cycle {c}"), chart::palette(c - 1), pts));
    }
    loops.legend = SeriesLabelPosition::UpperLeft;
    let per_cycle: Vec<usize> = (1..=n)
        .map(|c| {
            failures
                .iter()
                .filter(|f| h.iter().find(|r| r.step == f.step).map(|r| r.cycle) == Some(c))
                .count()
        })
        .collect();
    let mut counts = Chart::new(
        if bonded {
            "Bond failures per cycle"
        } else {
            "Bond failures per cycle (unbonded: no bond to fail)"
        },
        "cycle",
        "bond failures in the cycle (failures.csv rows)",
        (0.5, n as f64 + 0.5),
    );
    let top = per_cycle.iter().copied().max().unwrap_or(0).max(1) as f64;
    counts.y = Some((0.0, 1.15 * top));
    // A bar per cycle, in the colour of its loop.
    counts.curves = per_cycle
        .iter()
        .enumerate()
        .map(|(i, &k)| {
            let x = (i + 1) as f64;
            let mut bar = curve("", chart::palette(i), vec![(x, 0.0), (x, k as f64)]);
            bar.width = (500 / (n as u32).max(1)).clamp(4, 40);
            bar
        })
        .collect();
    counts.marks = per_cycle
        .iter()
        .enumerate()
        .map(|(i, &k)| mark((i + 1) as f64, k as f64, format!(" {k}"), chart::palette(i)))
        .collect();
    let title = format!("Cyclic loading ({name}): loops and bond failures by cycle");
    pair(path, (2 * W, H + 40), Some(&title), &loops, &counts)
}

/// The stress path: `q` against `p`, the whole run.
fn p_q(path: &Path, name: &str, h: &[HistoryRow]) -> Result<()> {
    let pts: Vec<(f64, f64)> = h.iter().map(|r| (r.p / 1e3, r.q / 1e3)).collect();
    let mut c = Chart::new(
        format!("Stress path: q against p ({name})"),
        "mean stress p = (σ11 + σ22)/2 [kPa]",
        "q = σ11 − σ22 [kPa]",
        span0(pts.iter().map(|p| p.0), 0.06),
    );
    // Room right of the path for the labels of its peak and end.
    c.x.1 += 0.25 * (c.x.1 - c.x.0);
    if let Some(&(p, q)) = pts.iter().max_by(|a, b| a.1.total_cmp(&b.1)) {
        c.marks
            .push(mark(p, q, format!(" largest q: {q:.1} kPa"), BLUE));
    }
    if let Some(&(p, q)) = pts.last() {
        c.marks.push(mark(p, q, " end", RED));
    }
    c.curves.push(curve("", INK, pts));
    svg(path, (W, H), |a| c.draw(a))
}

/// The normalised second-order work of each step against ε1 (the first
/// row, the initial state, has none). `rows` are the history rows of `h`.
fn second_order_work(
    path: &Path,
    name: &str,
    x_desc: &str,
    h: &[Point],
    rows: &[HistoryRow],
) -> Result<()> {
    let pts: Vec<(f64, f64)> = h
        .iter()
        .zip(rows)
        .filter(|(_, r)| r.step > 0)
        .map(|(p, r)| (p.e1, r.second_order_work))
        .collect();
    let neg = pts.iter().filter(|p| p.1 < 0.0).count();
    let mut c = Chart::new(
        format!("Second-order work of each step ({name}; {neg} steps with w2 < 0)"),
        x_desc,
        "w2 = Δσ:Δε / (|Δσ| |Δε|)",
        strain_range(h),
    );
    c.y = Some((
        pts.iter().map(|p| p.1).fold(0.0f64, f64::min).max(-1.0) - 0.05,
        1.05,
    ));
    c.curves.push(curve("", INK, pts));
    svg(path, (W, H), |a| c.draw(a))
}

/// The figures of a probe, next to its `probe.csv` in `dir`: the response
/// envelope and `w2` against the direction ψ; returns the files written.
pub fn plot_probe(
    dir: &Path,
    rows: &[ProbeRow],
    control: ProbeControl,
    state: &str,
) -> Result<Vec<PathBuf>> {
    let ok: Vec<&ProbeRow> = rows.iter().filter(|r| r.ok).collect();
    let strain = matches!(control, ProbeControl::Strain);
    let response = |r: &ProbeRow| {
        if strain {
            (r.ds11 / 1e3, r.ds22 / 1e3)
        } else {
            (1e6 * r.de11, 1e6 * r.de22)
        }
    };
    let (x_desc, y_desc) = if strain {
        ("dσ11 [kPa]", "dσ22 [kPa]")
    } else {
        ("dε11 [1e-6]", "dε22 [1e-6]")
    };
    let mut pts: Vec<(f64, f64)> = ok.iter().map(|r| response(r)).collect();
    if let Some(&p0) = pts.first() {
        pts.push(p0);
    }
    let what = if strain {
        "stress responses of strain probes"
    } else {
        "strain responses of stress probes"
    };
    let negative: Vec<&&ProbeRow> = ok.iter().filter(|r| r.w2 < 0.0).collect();
    let mut env = Chart::new(
        format!("Response envelope: {what} ({state})"),
        x_desc,
        y_desc,
        span0(pts.iter().map(|p| p.0), 0.08),
    );
    env.curves.push(curve("response to the probes", INK, pts));
    env.marks.push(mark(0.0, 0.0, " probed state", GREY_MARK));
    env.marks.extend(negative.iter().map(|r| {
        let (x, y) = response(r);
        mark(x, y, "", RED)
    }));
    if !negative.is_empty() {
        env.curves
            .push(curve("red: directions with w2 < 0", RED, Vec::new()));
    }
    // Where the directions ψ = 0°, 90°, 180°, 270° land, to read the envelope by.
    for r in ok.iter().filter(|r| (r.angle_deg % 90.0).abs() < 1e-9) {
        let (x, y) = response(r);
        env.marks
            .push(mark(x, y, format!(" ψ = {}°", r.angle_deg), chart::BLUE));
    }
    env.legend = SeriesLabelPosition::LowerLeft;
    let p_env = dir.join("probe_envelope.svg");
    svg(&p_env, (W, H + 100), |a| env.draw(a))?;

    let mut w: Vec<(f64, f64)> = ok.iter().map(|r| (r.angle_deg, r.w2)).collect();
    // The directions go round: ψ = 360° is ψ = 0°.
    if let Some(first) = ok.first().filter(|r| r.angle_deg == 0.0) {
        w.push((360.0, first.w2));
    }
    let range = if negative.is_empty() {
        "none".to_string()
    } else {
        format!("{} of {} directions", negative.len(), ok.len())
    };
    let mut wc = Chart::new(
        format!("Second-order work against the probe direction ({state}); w2 < 0: {range}"),
        "probe direction ψ [deg] (0: dε11 or dσ11 alone)",
        "w2 = dσ:dε / (|dσ| |dε|)",
        (0.0, 360.0),
    );
    // Room above w2 = 1 for the legend, below the lowest point for its mark.
    wc.y = Some((
        w.iter().map(|p| p.1).fold(0.0f64, f64::min).max(-1.0) - 0.1,
        1.35,
    ));
    wc.curves.push(curve("w2", INK, w));
    wc.hlines.push(line(0.0, "w2 = 0", GREY_MARK));
    wc.marks = negative
        .iter()
        .map(|r| mark(r.angle_deg, r.w2, "", RED))
        .collect();
    if !negative.is_empty() {
        wc.curves
            .push(curve("red: directions with w2 < 0", RED, Vec::new()));
    }
    wc.legend = SeriesLabelPosition::UpperRight;
    let p_w = dir.join("probe_w2.svg");
    svg(&p_w, (W + 200, H), |a| wc.draw(a))?;
    Ok(vec![p_env, p_w])
}

const GREY_MARK: plotters::style::RGBColor = chart::GREY;

/// The shear stress against the shear strain, for a stage that drives shear.
fn shear(path: &Path, name: &str, h: &[HistoryRow]) -> Result<()> {
    let noise = |r: &HistoryRow| r.sig11.abs().max(r.sig22.abs());
    let pts: Vec<(f64, f64)> = h.iter().map(|r| (100.0 * r.eps12, r.sig12 / 1e3)).collect();
    let mut c = Chart::new(
        format!("Shear stress against shear strain ({name})"),
        "shear strain ε12 [%] (tensor component)",
        "σ12 [kPa]",
        span0(pts.iter().map(|p| p.0), 0.02),
    );
    let scale = h.iter().map(noise).fold(0.0f64, f64::max);
    c.y = y_range(pts.iter().map(|p| p.1), 1e-9 * scale / 1e3);
    c.curves.push(curve("", INK, pts));
    svg(path, (W, H), |a| c.draw(a))
}

/// The ε1 of the first failure of each mode and bond in the loading, in %
/// from `origin` (the ε11 the figures measure from): the failure of the
/// earliest step, and within that step the first along the step's strain
/// increment (the smallest ε11 where ε11 grows in the step, the largest
/// where it falls).
fn first_failures(
    failures: &[FailureRow],
    history: &[HistoryRow],
    origin: f64,
) -> Vec<(u8, FailureMode, f64)> {
    let rising = |step: usize| {
        let before = history.iter().rev().find(|r| r.step < step);
        let after = history.iter().find(|r| r.step >= step);
        match (before, after) {
            (Some(b), Some(a)) => a.eps11 >= b.eps11,
            _ => true,
        }
    };
    let mut out = Vec::new();
    for contact in [1u8, 2] {
        for m in FailureMode::ALL {
            let of = || {
                failures
                    .iter()
                    .filter(|f| f.contact == contact && f.mode == m)
            };
            let Some(step) = of().map(|f| f.step).min() else {
                continue;
            };
            let in_step = of().filter(|f| f.step == step).map(|f| f.eps11);
            let e = if rising(step) {
                in_step.fold(f64::INFINITY, f64::min)
            } else {
                in_step.fold(f64::NEG_INFINITY, f64::max)
            };
            out.push((contact, m, 100.0 * (e - origin)));
        }
    }
    out
}

/// A row of `sweep.csv`, the columns the overlay uses.
#[derive(Clone, Debug, Deserialize)]
struct SweepRow {
    dir: String,
    label: String,
    status: SweepStatus,
}

/// Overlay the `q–ε1` curves of the runs of the sweep in `dir`.
pub fn plot_sweep(dir: &Path) -> Result<Vec<PathBuf>> {
    let rows: Vec<SweepRow> = read_csv(&dir.join("sweep.csv"))?;
    // The runs with a history, and whether each has a consolidation to
    // measure its strain from (as the runs' own figures do).
    let mut runs = Vec::new();
    for (i, r) in rows.iter().enumerate() {
        let run_dir = dir.join(&r.dir);
        let Ok(hist) = rows::read::<HistoryRow>(&run_dir.join("history.csv")) else {
            continue;
        };
        let scene = hbond_io::scene::from_path(&run_dir.join("scene.yaml"), &[]).ok();
        let base = consolidation_base(scene.as_ref(), &hist);
        runs.push((i, r, hist, base));
    }
    // One origin for every curve: the end of the consolidation when every
    // run has one, else the unloaded state.
    let from_loading = !runs.is_empty() && runs.iter().all(|r| r.3.is_some());
    let mut curves: Vec<Curve> = Vec::new();
    for (i, r, hist, _) in &runs {
        let label = if r.status == SweepStatus::Completed {
            r.label.clone()
        } else {
            format!("{} ({})", r.label, r.status.as_str())
        };
        let h = if from_loading {
            Loading::after_consolidation(hist, &[], &[])
        } else {
            None
        }
        .unwrap_or_else(|| Loading::from_start(hist, &[], &[]))
        .points;
        let c = curve(label, chart::palette(*i), series(&h, |p| p.q));
        curves.push(if (10..20).contains(i) { c.dashed() } else { c });
    }
    let p = dir.join("sweep_q_eps1.svg");
    let name = dir
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let mut c = Chart::new(
        format!("Deviatoric stress q against axial strain, sweep {name}"),
        if from_loading { EPS1_LOADING } else { EPS1 },
        "q = σ11 − σ22 [kPa]",
        span0(
            curves.iter().flat_map(|c| c.points.iter().map(|p| p.0)),
            0.02,
        ),
    );
    c.curves = curves;
    c.legend = SeriesLabelPosition::LowerRight;
    svg(&p, (W + 200, H + 100), |a| c.draw(a))?;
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
}
