//! `hbond probe`: the response of a scene's state to small strain or
//! stress increments in every direction of the (11, 22) plane, written to
//! `probe.csv` with its second-order work, and its figures.

use super::{load, out, Fail};
use clap::Args;
use hbond_core::driver::probe::{ProbeControl, ProbeStatus};
use hbond_figures::plot;
use hbond_io::probe::{probe_scene, write_probe, ProbeRequest, ProbeResult};
use hbond_io::rows::Row;
use hbond_io::scene;
use std::path::{Path, PathBuf};

/// The arguments of `hbond probe`.
#[derive(Args)]
pub struct ProbeArgs {
    /// The scene file (YAML) or a built-in scene's name.
    scene: PathBuf,
    /// The stage to probe at the end of: its name, or its number from 1.
    #[arg(long, value_name = "STAGE")]
    after: String,
    /// Probe at this step of the stage (from 1) instead of its last.
    #[arg(long, value_name = "N")]
    step: Option<usize>,
    /// Number of directions ψ = 360° i / N.
    #[arg(long, value_name = "N", default_value_t = 36)]
    directions: usize,
    /// Magnitude of a probe: a strain, or a stress in Pa with --control stress [default:
    /// 1e-5 for strain probes, 1e-4 |p| Pa for stress probes, p the mean stress probed].
    #[arg(long, value_name = "SIZE", allow_hyphen_values = true)]
    size: Option<f64>,
    /// strain: dε = size (cos ψ, sin ψ, 0); stress: dσ = size (cos ψ, sin ψ) [Pa], σ12 held.
    #[arg(long, value_name = "strain|stress", default_value = "strain", value_parser = parse_probe_control)]
    control: ProbeControl,
    /// Output directory (default: the scene's `output.dir`, or hbond-out/NAME).
    #[arg(short, long, value_name = "DIR")]
    output: Option<PathBuf>,
    /// Override a scalar of the scene by its dotted path.
    #[arg(long = "set", value_name = "KEY=VALUE", value_parser = scene::parse_assignment)]
    set: Vec<(String, String)>,
    /// Print nothing but errors.
    #[arg(short, long)]
    quiet: bool,
    /// Also draw probe_envelope.svg (the response envelope) and probe_w2.svg (w2 against ψ).
    #[arg(long)]
    plot: bool,
    /// Replace an earlier probe's probe.csv and figures in the output directory.
    #[arg(long)]
    force: bool,
}

/// The files `hbond probe` writes: `probe.csv` and its figures.
const PROBE_FILES: [&str; 3] = [
    hbond_io::rows::ProbeRow::FILE,
    "probe_envelope.svg",
    "probe_w2.svg",
];

/// `--control`: `strain` or `stress`.
fn parse_probe_control(s: &str) -> Result<ProbeControl, String> {
    s.parse().map_err(|e: hbond_core::HbondError| e.to_string())
}

/// `hbond probe`.
pub fn probe(a: ProbeArgs) -> Result<(), Fail> {
    let req = ProbeRequest {
        after: a.after,
        step: a.step,
        directions: a.directions,
        size: a.size,
        control: a.control,
    };
    let s = load(Some(&a.scene), &a.set)?;
    let dir = a.output.unwrap_or_else(|| s.output_dir());
    // An earlier probe's files: refused, or removed with --force (its
    // figures too, which a probe without --plot would leave stale).
    let earlier: Vec<&str> = PROBE_FILES
        .iter()
        .copied()
        .filter(|f| dir.join(f).exists())
        .collect();
    if !earlier.is_empty() && !a.force {
        return Err(Fail::new(format!(
            "{} holds an earlier probe ({}); give another directory with -o DIR, \
             or --force to replace it",
            dir.display(),
            earlier.join(", ")
        )));
    }
    let p = probe_scene(&s, &req).map_err(|e| Fail::new(e.to_string()))?;
    hbond_io::output::remove_files(&dir, earlier).map_err(|e| Fail::new(e.to_string()))?;
    let path = write_probe(&dir, &p.rows).map_err(|e| Fail::new(e.to_string()))?;
    let figures = if a.plot {
        let state = format!(
            "{}, stage `{}` step {}, q = {:.1} kPa",
            s.name,
            p.stage,
            p.stage_step,
            p.record.q / 1e3
        );
        plot::plot_probe(&dir, &p.rows, req.control, &state)
            .map_err(|e| Fail::new(e.to_string()))?
    } else {
        Vec::new()
    };
    if !a.quiet {
        report(&p, &req, &path, &figures)?;
    }
    Ok(())
}

/// What a probe found, for the user: the directions with w2 <= 0, those
/// that cannot be held (and why), those not incremental, and the files.
fn report(
    p: &ProbeResult,
    req: &ProbeRequest,
    path: &Path,
    figures: &[PathBuf],
) -> Result<(), Fail> {
    let list = |keep: &dyn Fn(&hbond_io::rows::ProbeRow) -> bool| -> Vec<String> {
        p.rows
            .iter()
            .filter(|r| keep(r))
            .map(|r| format!("{}°", r.angle_deg))
            .collect()
    };
    let none_or = |v: Vec<String>| {
        if v.is_empty() {
            "none".to_string()
        } else {
            v.join(", ")
        }
    };
    let neg = list(&|r| r.ok && r.w2 <= 0.0);
    let all_lost = list(&|r| !r.ok);
    let mut lost = if all_lost.is_empty() {
        "none".to_string()
    } else {
        format!(
            "{} ({} of {})",
            all_lost.join(", "),
            all_lost.len(),
            p.rows.len()
        )
    };
    for (status, why) in [
        (
            ProbeStatus::Unreachable,
            "no strain increment gives that stress direction: the state cannot be \
             controlled in it (a loss of controllability, not a numerical failure)",
        ),
        (
            ProbeStatus::Jump,
            "the stress direction lies in a jump of the response, at a strain direction \
             where a cell switches between sliding and sticking",
        ),
        (ProbeStatus::Unsolved, "not solved"),
    ] {
        let dirs = list(&|r| r.status == status);
        if !dirs.is_empty() {
            lost.push_str(&format!("\n  {}: {why}", dirs.join(", ")));
        }
    }
    let beyond: Vec<String> = p
        .rows
        .iter()
        .filter(|r| r.ok && !r.incremental)
        .map(|r| {
            let de = (r.de11 * r.de11 + r.de22 * r.de22 + 2.0 * r.de12 * r.de12).sqrt();
            format!(
                "{}° (|dε| = {:.2e}, {} bond failures)",
                r.angle_deg, de, r.failures
            )
        })
        .collect();
    let beyond = if beyond.is_empty() {
        "none".to_string()
    } else {
        format!(
            "{}\n  (the probe crossed a bond failure or a cell collapse: its response is not the \
             incremental one and grows faster than the probe; take a smaller --size)",
            beyond.join(", ")
        )
    };
    let unit = match req.control {
        ProbeControl::Strain => "",
        ProbeControl::Stress => " Pa",
    };
    let default = match (p.default_size, req.control) {
        (false, _) => String::new(),
        (true, ProbeControl::Strain) => " (the default)".into(),
        (true, ProbeControl::Stress) => format!(
            " (the default: 1e-4 of the mean stress p = {:.4e} Pa)",
            0.5 * (p.record.stress[0] + p.record.stress[1])
        ),
    };
    out(&format!(
        "probed stage `{}` at its step {} (global step {}, q = {:.4e} Pa): {} {} probes of {}{unit}{default}\n\
         w2 <= 0 in: {}\ncannot be held in: {lost}\nnot incremental in: {beyond}\nwrote {}\n",
        p.stage,
        p.stage_step,
        p.record.step,
        p.record.q,
        p.rows.len(),
        req.control.as_str(),
        if (0.01..1e6).contains(&p.size) {
            format!("{}", (p.size * 1e3).round() / 1e3)
        } else {
            format!("{:e}", p.size)
        },
        none_or(neg),
        path.display()
    ))?;
    for f in figures {
        out(&format!("wrote {}\n", f.display()))?;
    }
    Ok(())
}
