//! The texts of a run for the user: its summary at the end
//! ([`summary_text`]) and where a resumed run goes on from
//! ([`resume_line`]), with their numbers ([`num`]).

use hbond_core::FailureMode;
use std::path::Path;

/// The summary printed at the end of a run.
pub fn summary_text(s: &hbond_io::output::Summary, dir: &Path) -> String {
    let f = &s.failures;
    let mut t = format!("{}: {}\n", s.name, s.status);
    let de = &s.direction_error;
    let what = if s.peak.q < 0.0 {
        "extreme q"
    } else {
        "peak q    "
    };
    if de.q_negligible {
        t.push_str(&format!(
            "  peak q      none: |q| stays under {} % of the peak |p| (at most {:.1e} Pa)\n",
            num(100.0 * hbond_io::output::Q_NEGLIGIBLE, 1),
            s.peak.q.abs()
        ));
    } else {
        t.push_str(&format!(
            "  {what}  {} kPa at ε1 = {} % from the start of stage `{}` ({} % total, step {})\n",
            num(s.peak.q / 1e3, 1),
            num(100.0 * s.peak.eps11_stage, 4),
            s.peak.stage,
            num(100.0 * s.peak.eps11, 4),
            s.peak.step
        ));
    }
    t.push_str(&format!(
        "  failures    {} bond failure events: compression {}, traction {}, shear {} \
         (bond 1, the 4 inclined contacts of a cell: {}/{}/{}; bond 2, its 2 axial contacts: {}/{}/{})\n",
        f.total,
        f.by_mode(FailureMode::Compression),
        f.by_mode(FailureMode::Traction),
        f.by_mode(FailureMode::Shear),
        f.contact1.compression,
        f.contact1.traction,
        f.contact1.shear,
        f.contact2.compression,
        f.contact2.traction,
        f.contact2.shear,
    ));
    if let Some(last) = &s.final_state {
        t.push_str(&format!(
            "  final       q = {} kPa, ε1 = {} % total; bond failure ratio {} % \
             (of all contacts, weighted: a cell counts its 4 inclined and 2 axial contacts)\n",
            num(last.q / 1e3, 1),
            num(100.0 * last.strain[0], 4),
            num(100.0 * last.bond_failure_ratio, 2)
        ));
        t.push_str(&format!(
            "  active      {} % of the cells (weighted)\n",
            num(100.0 * last.active_fraction, 2)
        ));
    }
    let marked = if de.unreliable_steps > 0 {
        format!(
            "; {} of {} steps marked unreliable, column q_error_reliable",
            de.unreliable_steps, s.steps
        )
    } else {
        String::new()
    };
    let (relative, of) = if de.q_negligible {
        (de.relative_to_peak_p, "peak |p|, q being negligible")
    } else {
        (de.relative_to_peak_q, "peak q")
    };
    t.push_str(&format!(
        "  direction error ≈ {} % of {of} (the run's estimate of its error in the orientations, column q_error{marked})\n",
        num(100.0 * relative, 2)
    ));
    if let Some(c) = &s.directions_choice {
        t.push_str(&format!(
            "  directions  {} chosen by `auto` for a target of {} %: {}\n",
            c.directions,
            num(100.0 * c.target, 2),
            c.reason
        ));
    }
    t.push_str(&format!(
        "  wall time   {:.3} s ({} steps)\n",
        s.wall_time_s, s.steps
    ));
    t.push_str(&format!(
        "  results in  {} (history.csv, failures.csv, cells.csv, summary.json, scene.yaml)\n",
        dir.display()
    ));
    t
}

/// A number with `digits` decimals, `0` for zero, and no sign when it
/// rounds to zero (round-off of −1e-14 is `0.0`, not `-0.0`).
pub fn num(x: f64, digits: usize) -> String {
    if x == 0.0 {
        return "0".into();
    }
    let t = format!("{x:.digits$}");
    match t.strip_prefix('-') {
        Some(abs) if abs.chars().all(|c| c == '0' || c == '.') => abs.to_string(),
        _ => t,
    }
}

/// `resuming DIR after step 600 of 1100: stage 2 `shear`, its step 500 of
/// 1000, at ε1 = 0.0500 % from the start of the stage (0.1234 % total)`.
pub fn resume_line(at: &hbond_io::run::ResumeFrom, dir: &Path) -> String {
    let stage = if at.stage_done == 0 {
        format!(
            "at the start of stage {} `{}` ({} steps), at ε1 = {} % total",
            at.stage_number,
            at.stage,
            at.stage_steps,
            num(100.0 * at.eps11, 4)
        )
    } else {
        format!(
            "stage {} `{}`, its step {} of {}, at ε1 = {} % from the start of the stage ({} % total)",
            at.stage_number,
            at.stage,
            at.stage_done,
            at.stage_steps,
            num(100.0 * at.eps11_stage, 4),
            num(100.0 * at.eps11, 4)
        )
    };
    format!(
        "resuming {} after step {} of {}: {stage}\n",
        dir.display(),
        at.step,
        at.total_steps
    )
}
