//! Probing a state of a scene, for `hbond probe`: run the scene up to a
//! stage (and a step of it), probe the response there in every direction
//! of the (11, 22) plane ([`hbond_core::driver::probe`]) and write
//! `probe.csv` ([`ProbeRow`]).
//!
//! The state probed is the state `hbond run` reaches at that step: the
//! same model (mirror reduction included) and the same driver.

use crate::output::{write_rows, OutputError};
use crate::rows::ProbeRow;
use crate::scene::{Scene, SceneError};
use hbond_core::driver::probe::{ProbeControl, MAX_DIRECTIONS};
use hbond_core::driver::{Driver, Observer};
use hbond_core::record::{FailureEvent, StepRecord};
use hbond_core::{HbondError, Model};
use std::path::{Path, PathBuf};

/// What to probe, and where: the arguments of `hbond probe`.
#[derive(Clone, Debug, PartialEq)]
pub struct ProbeRequest {
    /// The stage to run up to (`--after`): its name, or its number from 1.
    pub after: String,
    /// The step of that stage to stop at (`--step`, from 1); `None`: its last step.
    pub step: Option<usize>,
    /// Number of directions `ψ_i = 360° i / directions` (`--directions`).
    pub directions: usize,
    /// Magnitude of a probe (`--size`): a strain, or a stress \[Pa\];
    /// `None`: [`hbond_core::driver::probe::default_size`] of the state
    /// probed (`1e-5`, or `1e-4 |p|` Pa for stress probes).
    pub size: Option<f64>,
    /// Strain or stress probes (`--control`).
    pub control: ProbeControl,
}

impl ProbeRequest {
    /// Probes after the stage `after`: 36 strain probes of the default size
    /// (1e-5) at its last step.
    pub fn after(after: impl Into<String>) -> Self {
        ProbeRequest {
            after: after.into(),
            step: None,
            directions: 36,
            size: None,
            control: ProbeControl::Strain,
        }
    }
}

/// The probes of one state of a scene.
#[derive(Clone, Debug, PartialEq)]
pub struct ProbeResult {
    /// The name of the stage probed.
    pub stage: String,
    /// Its index in the scene.
    pub stage_index: usize,
    /// The step of the stage probed, from 1.
    pub stage_step: usize,
    /// The state probed (its global step, strain and stress).
    pub record: StepRecord,
    /// The size of the probes: [`ProbeRequest::size`], or its default.
    pub size: f64,
    /// True when the size is the default of the state.
    pub default_size: bool,
    /// One row per direction.
    pub rows: Vec<ProbeRow>,
}

/// Why a probe could not be made.
#[derive(Debug, thiserror::Error)]
pub enum ProbeError {
    /// An argument is invalid; `flag` names it (`--after`, `--step`,
    /// `--directions`, `--size`, `--control`).
    #[error("`{flag}`: {message}")]
    Argument {
        /// The argument, as a flag of `hbond probe`.
        flag: &'static str,
        /// What is wrong.
        message: String,
    },
    /// The scene is invalid.
    #[error("invalid scene: {0}")]
    Scene(#[from] SceneError),
    /// The scene stopped before the state to probe.
    #[error("the scene stopped before the state to probe: {0}")]
    Run(HbondError),
    /// `probe.csv` could not be written.
    #[error(transparent)]
    Output(#[from] OutputError),
}

fn argument(flag: &'static str, message: impl Into<String>) -> ProbeError {
    ProbeError::Argument {
        flag,
        message: message.into(),
    }
}

/// The index of the stage `after` names: a stage name, or else a number
/// from 1.
pub fn stage_index(scene: &Scene, after: &str) -> Result<usize, ProbeError> {
    let names = scene.stage_names();
    if let Some(i) = names.iter().position(|n| n == after) {
        return Ok(i);
    }
    if let Ok(k) = after.parse::<usize>() {
        if (1..=names.len()).contains(&k) {
            return Ok(k - 1);
        }
    }
    let hint = crate::scene::suggest(after, names.iter().map(String::as_str))
        .map(|s| format!("did you mean `{s}`? "))
        .unwrap_or_default();
    Err(argument(
        "--after",
        format!(
            "`{after}` names no stage of the scene: {hint}(its stages: {}, or a number from 1 to {})",
            names
                .iter()
                .map(|n| format!("`{n}`"))
                .collect::<Vec<_>>()
                .join(", "),
            names.len()
        ),
    ))
}

/// Keeps the last record.
#[derive(Default)]
struct Last(Option<StepRecord>);

impl Observer for Last {
    type Error = std::convert::Infallible;

    fn on_step(
        &mut self,
        _: &Model,
        r: &StepRecord,
        _: &[FailureEvent],
    ) -> Result<(), Self::Error> {
        self.0 = Some(r.clone());
        Ok(())
    }
}

/// Run `scene` up to the stage and step of `req` and probe the state
/// reached. Every argument is checked before the run.
pub fn probe_scene(scene: &Scene, req: &ProbeRequest) -> Result<ProbeResult, ProbeError> {
    crate::scene::validate(scene)?;
    let index = stage_index(scene, &req.after)?;
    let stage = &scene.stages[index];
    let total = stage.steps();
    let steps = match req.step {
        None => total,
        Some(k) if (1..=total).contains(&k) => k,
        Some(k) => {
            return Err(argument(
                "--step",
                format!(
                    "{k} is invalid: stage `{}` has steps 1 to {total}",
                    stage.display_name(index)
                ),
            ))
        }
    };
    if req.directions == 0 || req.directions > MAX_DIRECTIONS {
        return Err(argument(
            "--directions",
            format!(
                "{} is invalid: must lie in [1, {MAX_DIRECTIONS}]",
                req.directions
            ),
        ));
    }
    if let Some(size) = req.size {
        if !(size.is_finite() && size > 0.0) {
            return Err(argument(
                "--size",
                format!("{size} is invalid: must be a finite number > 0"),
            ));
        }
        if req.control == ProbeControl::Strain && size >= 0.5 {
            return Err(argument(
                "--size",
                format!("{size} is invalid: a strain probe must lie in (0, 0.5)"),
            ));
        }
    }
    // `fabric.directions: auto`: the count a run of the scene would choose.
    let (scene, _) = crate::directions::resolve(scene, None, None).map_err(|e| match e {
        crate::run::RunError::Scene(s) => ProbeError::Scene(s),
        crate::run::RunError::Model(m) => ProbeError::Run(m),
        crate::run::RunError::Output(o) => ProbeError::Output(o),
        crate::run::RunError::Resume { dir, reason } => ProbeError::Output(OutputError::Io {
            path: dir,
            source: std::io::Error::other(reason),
        }),
    })?;
    let scene = &scene;
    let mut model = Model::for_stages(
        scene.material.clone(),
        scene.fabric.clone(),
        scene.numerics.clone(),
        &scene.stages,
    )
    .map_err(SceneError::from)?;
    let mut last = Last::default();
    {
        let mut d = Driver::new(&mut model);
        d.start(&scene.stages, &mut last)
            .map_err(|e| ProbeError::Run(e.into()))?;
        for (i, s) in scene.stages[..index].iter().enumerate() {
            d.run_stage(i, s, &mut last)
                .map_err(|e| ProbeError::Run(e.into()))?;
        }
        d.run_stage_until(index, stage, steps, &mut last)
            .map_err(|e| ProbeError::Run(e.into()))?;
    }
    let record = last.0.unwrap_or_else(|| model.record(index, 0, 0));
    let size = req
        .size
        .unwrap_or_else(|| hbond_core::driver::probe::default_size(&model, req.control));
    let probes = model
        .probe(req.directions, size, req.control)
        .map_err(|e| match e {
            HbondError::InvalidParameter { field, reason, .. } => argument(
                if field == "size" {
                    "--size"
                } else {
                    "--directions"
                },
                reason,
            ),
            other => ProbeError::Run(other),
        })?;
    Ok(ProbeResult {
        stage: stage.display_name(index),
        stage_index: index,
        stage_step: steps,
        record,
        size,
        default_size: req.size.is_none(),
        rows: probes.iter().map(ProbeRow::new).collect(),
    })
}

/// Write `probe.csv` into `dir` (created if need be); returns its path.
pub fn write_probe(dir: &Path, rows: &[ProbeRow]) -> Result<PathBuf, OutputError> {
    write_rows(dir, rows)
}
