//! The loading driver: stages, mixed control and Newton (docs/theory.md
//! §9.3–9.6, eqs. (50)–(57)).
//!
//! Every step of a stage is controlled by three linear constraint rows
//! `Σ aᵢ σᵢ + Σ bᵢ εᵢ = c` over the components 11, 22, 12
//! ([`Constraint`], resolved by [`Stage::constraints`]). Strain control of a
//! component is the row `b = e_j` (a prescribed increment per step),
//! stress control the row `a = e_j` (a target ramped linearly over the
//! stage, eq. (50)); the proportional path, the isochoric `δε11 + δε22 = 0`
//! and a constant `p` are rows like any other. The kinematic rows (no stress
//! term) are eliminated first: they fix the strain increment up to the
//! free components. The unknown increments of those are found by Newton
//! iteration on the residual of the other rows (eqs. (52)–(56)), with the
//! analytical macro tangent (§9.7) of the latest trial state
//! ([`Model::trial_tangent`]) and Broyden updates. Under per-component
//! control every sum of the elimination reduces to the terms of the
//! component-wise scheme, in its order: such stages give the same results,
//! bit for bit, as a driver that fixes each component.
//!
//! The response is piecewise linear, and a brittle failure makes it jump.
//! When Newton fails, a single row with a stress term falls back to
//! bracketing (bisection–secant); an increment still unsolved is cut in
//! halves, up to `numerics.max_step_cuts` (§9.6). When the root lies in a jump
//! (a failure triggered by the iterate itself), the state past the failure
//! is committed and equilibrium is restored by relaxation increments with
//! the kinematic rows frozen: the failure cascade of the paper's
//! "massive traction failure" (§9.5). A stress that cannot be held (every cell
//! collapsed, a vanishing tangent, a load past the peak) stops the stage with
//! [`HbondError::StageFailed`]; the steps before are kept, and so is the
//! part of the failed step committed before it stopped (sub-increments of a
//! cut step, a relaxed jump), reported as a last, partial step. A
//! strain-controlled path has no such limit: when every cell has collapsed
//! it continues at exactly zero stress. A strain that would invert the
//! specimen (`I − ε` not positive definite, eq. (57),
//! [`crate::model::strain_admissible`]) stops the stage too.
//!
//! Each step's record carries its cycle and its normalised second-order
//! work ([`second_order_work`]); [`probe`] probes the response of a state
//! in every direction.

pub mod constraint;
pub mod probe;
mod system;

use crate::error::{HbondError, HoldFailure, Reason, Result, StageFailure};
use crate::model::Model;
use crate::params::Stage;
use crate::record::{FailureEvent, StepRecord};
pub use constraint::{Constraint, Rhs};
use system::{broyden, solve_block, System};

/// Receives the results as they are computed.
///
/// An observer that can fail (an output writer whose disk is full) says
/// how in its own [`Observer::Error`]: the driver stops at the first error
/// and returns it, untouched, as [`DriverError::Observer`]. An observer that
/// cannot fail takes [`std::convert::Infallible`].
pub trait Observer {
    /// Why the observer refused a record.
    type Error;

    /// Called after every step (and once for the initial state, step 0),
    /// with the failures committed during that step.
    fn on_step(
        &mut self,
        model: &Model,
        record: &StepRecord,
        failures: &[FailureEvent],
    ) -> std::result::Result<(), Self::Error>;

    /// Polled before every step; `true` stops the run with [`HbondError::Interrupted`].
    fn interrupted(&self) -> bool {
        false
    }

    /// Called after every step has been reported by [`Observer::on_step`],
    /// with what it takes to resume the run after that step
    /// ([`Driver::resume`]), and once more with `stopping = true` when an
    /// interruption stops the run. A checkpointing observer saves `state`
    /// with the model; the default does nothing.
    fn checkpoint(
        &mut self,
        _model: &Model,
        _state: &ResumePoint,
        _stopping: bool,
    ) -> std::result::Result<(), Self::Error> {
        Ok(())
    }
}

/// Why a run of the driver stopped: the model's error, or the observer's.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DriverError<E> {
    /// The model stopped: an invalid stage, a stage that cannot be held,
    /// an interruption.
    #[error(transparent)]
    Model(#[from] HbondError),
    /// The observer refused a record (its own error, as it gave it).
    #[error(transparent)]
    Observer(E),
}

impl<E> DriverError<E> {
    /// The model's error, if it is one.
    pub fn model(&self) -> Option<&HbondError> {
        match self {
            DriverError::Model(e) => Some(e),
            DriverError::Observer(_) => None,
        }
    }
}

/// The driver's errors with an observer that cannot fail are the model's.
impl From<DriverError<std::convert::Infallible>> for HbondError {
    fn from(e: DriverError<std::convert::Infallible>) -> Self {
        match e {
            DriverError::Model(e) => e,
            DriverError::Observer(never) => match never {},
        }
    }
}

/// The result of a run of the driver with an observer whose error is `E`.
pub type DriverResult<T, E> = std::result::Result<T, DriverError<E>>;

/// Where a run stands after a step: with the committed [`Model`], all the
/// driver needs to continue as if it had never stopped ([`Driver::resume`]).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ResumePoint {
    /// The stage being run (index in the scene).
    pub stage: usize,
    /// Steps of that stage done.
    pub done: usize,
    /// The stress at the start of the stage (the origin of its ramps, eq. (50)).
    pub start: [f64; 3],
    /// The global step counter.
    pub step: usize,
    /// Statistics so far.
    pub stats: RunStats,
    /// The last converged increment of each component: the Newton guess.
    pub guess: [f64; 3],
}

/// An observer that keeps everything in memory.
#[derive(Clone, Debug, Default)]
pub struct Recorder {
    /// Every step record.
    pub history: Vec<StepRecord>,
    /// Every failure.
    pub failures: Vec<FailureEvent>,
}

impl Observer for Recorder {
    type Error = std::convert::Infallible;

    fn on_step(
        &mut self,
        _m: &Model,
        r: &StepRecord,
        f: &[FailureEvent],
    ) -> std::result::Result<(), Self::Error> {
        self.history.push(r.clone());
        self.failures.extend_from_slice(f);
        Ok(())
    }
}

/// Statistics of a run.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RunStats {
    /// Steps run.
    pub steps: usize,
    /// Evaluations of the cell set spent in stress-controlled steps.
    pub newton_iterations: usize,
    /// Stress-controlled steps.
    pub controlled_steps: usize,
    /// Most evaluations in one step.
    pub max_iterations: usize,
    /// Step halvings.
    pub cuts: usize,
    /// Relaxation increments after a jump.
    pub relaxations: usize,
}

impl RunStats {
    /// Mean evaluations per stress-controlled step.
    pub fn mean_iterations(&self) -> f64 {
        if self.controlled_steps == 0 {
            0.0
        } else {
            self.newton_iterations as f64 / self.controlled_steps as f64
        }
    }
}

/// Why an increment could not be solved.
enum Failure {
    /// The root lies in a jump; carries the evaluations spent.
    Jump(usize),
    /// No solution, and why.
    Lost(StageFailure),
}

/// The most relaxation increments after a jump before the stage stops
/// (docs/theory.md §9.5).
const MAX_RELAXATIONS: usize = 256;

/// Runs stages on a model.
pub struct Driver<'a> {
    model: &'a mut Model,
    step: usize,
    stats: RunStats,
    guess: [f64; 3],
    /// The stress scale `S` of eq. (56) in place of the step's own: a
    /// probe's, whose targets are far smaller than the stress.
    scale: Option<f64>,
}

impl<'a> Driver<'a> {
    /// A driver on `model`, starting at global step 0.
    pub fn new(model: &'a mut Model) -> Self {
        Driver {
            model,
            step: 0,
            stats: RunStats::default(),
            guess: [0.0; 3],
            scale: None,
        }
    }

    /// Statistics so far.
    pub fn stats(&self) -> &RunStats {
        &self.stats
    }

    /// The global step counter.
    pub fn step(&self) -> usize {
        self.step
    }

    /// Run every stage, reporting the initial state first.
    pub fn run<E>(
        &mut self,
        stages: &[Stage],
        obs: &mut dyn Observer<Error = E>,
    ) -> DriverResult<RunStats, E> {
        self.start(stages, obs)?;
        for (i, s) in stages.iter().enumerate() {
            self.run_stage(i, s, obs)?;
        }
        Ok(self.stats.clone())
    }

    /// Check `stages` and report the initial state (step 0), as [`Driver::run`]
    /// does before its first stage.
    pub fn start<E>(
        &mut self,
        stages: &[Stage],
        obs: &mut dyn Observer<Error = E>,
    ) -> DriverResult<(), E> {
        crate::params::validate_stages(stages)?;
        crate::params::validate_reachable(self.model.material(), stages)?;
        let rec = self.model.record(0, 0, 0);
        obs.on_step(self.model, &rec, &[])
            .map_err(DriverError::Observer)
    }

    /// Run one stage (index `index` in its scene).
    pub fn run_stage<E>(
        &mut self,
        index: usize,
        stage: &Stage,
        obs: &mut dyn Observer<Error = E>,
    ) -> DriverResult<(), E> {
        self.run_stage_until(index, stage, stage.steps(), obs)
    }

    /// Continue a run of `stages` from `at` (reported by
    /// [`Observer::checkpoint`]), on the model committed at that point: the
    /// steps that follow are those of a run never stopped, bit for bit. The
    /// state at `at` itself is not reported again.
    pub fn resume<E>(
        &mut self,
        stages: &[Stage],
        at: &ResumePoint,
        obs: &mut dyn Observer<Error = E>,
    ) -> DriverResult<RunStats, E> {
        crate::params::validate_stages(stages)?;
        let Some(stage) = stages.get(at.stage) else {
            return Err(HbondError::invalid(
                "resume.stage",
                at.stage,
                Reason::Inconsistent(format!("the scene has {} stages", stages.len())),
            )
            .into());
        };
        if at.done > stage.steps() {
            return Err(HbondError::invalid(
                "resume.done",
                at.done,
                Reason::Inconsistent(format!(
                    "stage {} has {} steps",
                    at.stage + 1,
                    stage.steps()
                )),
            )
            .into());
        }
        self.step = at.step;
        self.stats = at.stats.clone();
        self.guess = at.guess;
        self.stage_steps(at.stage, stage, at.done + 1, stage.steps(), at.start, obs)?;
        for (i, s) in stages.iter().enumerate().skip(at.stage + 1) {
            self.run_stage(i, s, obs)?;
        }
        Ok(self.stats.clone())
    }

    /// Run the first `steps` steps of one stage (all of them if `steps` is
    /// larger), with the increments of the whole stage: the state reached is
    /// the state of [`Driver::run_stage`] at that step.
    pub fn run_stage_until<E>(
        &mut self,
        index: usize,
        stage: &Stage,
        steps: usize,
        obs: &mut dyn Observer<Error = E>,
    ) -> DriverResult<(), E> {
        stage.validate(&format!("stages[{index}]"))?;
        let start = self.model.stress();
        self.guess = [0.0; 3];
        self.stage_steps(index, stage, 1, stage.steps().min(steps), start, obs)
    }

    /// Steps `first..=last` of a stage that started at stress `start`.
    #[allow(clippy::too_many_arguments)]
    fn stage_steps<E>(
        &mut self,
        index: usize,
        stage: &Stage,
        first: usize,
        last: usize,
        start: [f64; 3],
        obs: &mut dyn Observer<Error = E>,
    ) -> DriverResult<(), E> {
        let name = stage.display_name(index);
        let point = |me: &Self, done: usize| ResumePoint {
            stage: index,
            done,
            start,
            step: me.step,
            stats: me.stats.clone(),
            guess: me.guess,
        };
        for k in first..=last {
            if obs.interrupted() {
                obs.checkpoint(self.model, &point(self, k - 1), true)
                    .map_err(DriverError::Observer)?;
                return Err(HbondError::Interrupted {
                    stage: name,
                    step: self.step,
                }
                .into());
            }
            let stop = |model: &Model, step: usize, reason: StageFailure| {
                DriverError::Model(HbondError::StageFailed {
                    stage: name.clone(),
                    step,
                    strain: model.strain(),
                    reason,
                })
            };
            self.step += 1;
            self.model.set_label(index, self.step);
            let logged = self.model.failures().len();
            let rows = stage.constraints(k, start);
            let begin = (self.model.strain(), self.model.stress());
            let iterations = match self.increment(&rows, 0) {
                Ok(it) => it,
                Err(Failure::Lost(reason)) => {
                    let moved = (self.model.strain(), self.model.stress()) != begin
                        || self.model.failures().len() > logged;
                    if moved {
                        // Part of the step was committed (cut halves, a
                        // relaxed jump): report it, so that the history, the
                        // failure log and the message agree on the state reached.
                        let rec = self.record(index, stage.cycle(k), begin, 0);
                        let new = self.model.failures()[logged..].to_vec();
                        obs.on_step(self.model, &rec, &new)
                            .map_err(DriverError::Observer)?;
                    } else {
                        self.step -= 1;
                    }
                    return Err(stop(self.model, self.step, reason));
                }
                Err(Failure::Jump(_)) => unreachable!("jumps are relaxed inside `increment`"),
            };
            self.stats.steps += 1;
            if rows.iter().any(|r| !r.is_kinematic()) {
                self.stats.controlled_steps += 1;
                self.stats.newton_iterations += iterations;
                self.stats.max_iterations = self.stats.max_iterations.max(iterations);
            }
            let rec = self.record(index, stage.cycle(k), begin, iterations);
            if rec
                .stress
                .iter()
                .chain(rec.strain.iter())
                .any(|x| !x.is_finite())
            {
                return Err(stop(self.model, self.step, StageFailure::NonFiniteState));
            }
            let new = self.model.failures()[logged..].to_vec();
            obs.on_step(self.model, &rec, &new)
                .map_err(DriverError::Observer)?;
            obs.checkpoint(self.model, &point(self, k), false)
                .map_err(DriverError::Observer)?;
        }
        Ok(())
    }

    /// The record of the step just committed, which began at `(strain, stress)`.
    fn record(
        &self,
        index: usize,
        cycle: usize,
        begin: ([f64; 3], [f64; 3]),
        iterations: usize,
    ) -> StepRecord {
        let mut rec = self.model.record(index, self.step, iterations);
        let delta = |a: [f64; 3], b: [f64; 3]| [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
        rec.cycle = cycle;
        rec.second_order_work =
            second_order_work(delta(rec.stress, begin.1), delta(rec.strain, begin.0));
        rec
    }

    /// Solve and commit one increment under the constraint rows `rows`.
    /// Returns the evaluations spent.
    fn increment(
        &mut self,
        rows: &[Constraint; 3],
        depth: usize,
    ) -> std::result::Result<usize, Failure> {
        match self.solve(rows) {
            Ok(it) => Ok(it),
            Err(Failure::Lost(r)) => {
                if depth >= self.model.numerics().max_step_cuts {
                    return Err(Failure::Lost(r));
                }
                self.stats.cuts += 1;
                let a = self.increment(&rows.map(|c| c.half(false)), depth + 1)?;
                let b = self.increment(&rows.map(|c| c.half(true)), depth + 1)?;
                Ok(a + b)
            }
            Err(Failure::Jump(mut it)) => {
                // The jump's far side is committed: restore equilibrium with
                // the kinematic rows frozen.
                let frozen = rows.map(|c| c.frozen());
                for _ in 0..MAX_RELAXATIONS {
                    self.stats.relaxations += 1;
                    match self.solve(&frozen) {
                        Ok(k) => return Ok(it + k),
                        Err(Failure::Jump(k)) => it += k,
                        Err(Failure::Lost(r)) => return Err(Failure::Lost(r)),
                    }
                }
                Err(Failure::Lost(StageFailure::CascadeNotRelaxed {
                    relaxations: MAX_RELAXATIONS,
                }))
            }
        }
    }

    /// Newton, then bracketing, on the rows with a stress term, the
    /// kinematic rows eliminated.
    fn solve(&mut self, rows: &[Constraint; 3]) -> std::result::Result<usize, Failure> {
        let sigma0 = self.model.stress();
        let eps0 = self.model.strain();
        let sys = System::new(rows, &sigma0, &eps0).map_err(Failure::Lost)?;
        if sys.statics.is_empty() {
            let s = self.model.evaluate(sys.base, false);
            if s.iter().any(|x| !x.is_finite()) {
                let why = StageFailure::of_strain(&self.model.trial_strain());
                return Err(Failure::Lost(why));
            }
            // Under full strain control a specimen whose cells have all
            // collapsed carries exactly zero stress (docs/theory.md §6.1, §9.6): the path
            // goes on at σ = 0, and the cells re-form if their contacts close.
            self.model.commit();
            return Ok(1);
        }
        let numerics = self.model.numerics().clone();
        let n = sys.free.len();
        let scale = self.scale.unwrap_or_else(|| {
            sys.targets
                .iter()
                .map(|t| t.abs())
                .chain(sigma0.iter().map(|x| x.abs()))
                .fold(0.0, f64::max)
                .max(1e-12 * self.model.material().particle_stiffness.normal)
        });
        let tol = numerics.stress_tolerance * scale;
        // `f64::max` ignores NaN: a non-finite residual must never pass for converged.
        let norm = |r: &[f64]| {
            r.iter().fold(0.0f64, |a, x| {
                if x.is_finite() {
                    a.max(x.abs())
                } else {
                    f64::INFINITY
                }
            })
        };

        // Newton with the analytical tangent of the begin state as Jacobian
        // (its predictor leaves a residual of second order in the step),
        // improved by secant (Broyden) updates while it contracts, and
        // recomputed on the trial state when it does not. The response is
        // piecewise linear, so the secant Jacobian is usually exact.
        let tangent = self.model.tangent();
        let mut d = sys.jacobian(&tangent);
        let mut x: Vec<f64> = match solve_block(&d, n, &sys.predictor(&tangent, &sigma0, &eps0)) {
            Some(v) if v.iter().all(|a| a.is_finite() && a.abs() < 0.5) => v,
            // When every cell has collapsed nothing resists a stress-controlled
            // component, and its strain is indeterminate: it is held (no
            // increment) rather than driven by the last increment, which ran
            // a tension test's lateral strain to −13. A target other than 0
            // cannot be reached then, and the stage stops.
            _ if all_collapsed(self.model) => vec![0.0; n],
            _ => sys.free.iter().map(|&j| self.guess[j]).collect(),
        };
        let mut evals = 0usize;
        let mut best: Option<(f64, Vec<f64>)> = None;
        let mut prev: Option<(Vec<f64>, Vec<f64>, f64)> = None;
        let mut refreshed = false;
        while evals < numerics.max_iterations {
            let de = sys.compose(&x);
            let s = self.model.evaluate(de, false);
            evals += 1;
            let r = sys.residual(&s, &eps0, &de);
            let nr = norm(&r);
            if !nr.is_finite() {
                break;
            }
            if nr <= tol {
                self.accept(&sys.free, &x);
                return Ok(evals);
            }
            if best.as_ref().is_none_or(|b| nr < b.0) {
                best = Some((nr, x.clone()));
            }
            if let Some((xp, rp, np)) = &prev {
                if nr > 0.5 * np && !refreshed {
                    // Poor contraction: restart from the best iterate with the
                    // analytical tangent of its trial state.
                    refreshed = true;
                    if let Some((_, xb)) = best.clone() {
                        if xb != x {
                            let _ = self.model.evaluate(sys.compose(&xb), false);
                            evals += 1;
                            x = xb;
                        }
                    }
                    if let Some(t) = self.model.trial_tangent_now() {
                        d = sys.jacobian(&t);
                    }
                    let r = sys.residual(&self.model.trial_stress(), &eps0, &sys.compose(&x));
                    let neg: Vec<f64> = r.iter().map(|v| -v).collect();
                    let Some(dx) =
                        solve_block(&d, n, &neg).filter(|v| v.iter().all(|a| a.is_finite()))
                    else {
                        break;
                    };
                    prev = Some((x.clone(), r.clone(), norm(&r)));
                    x = x.iter().zip(&dx).map(|(a, b)| a + b).collect();
                    continue;
                }
                broyden(&mut d, n, xp, &x, rp, &r);
            }
            let neg: Vec<f64> = r.iter().map(|v| -v).collect();
            let dx = match solve_block(&d, n, &neg) {
                Some(dx) if dx.iter().all(|v| v.is_finite()) => dx,
                _ => break,
            };
            prev = Some((x.clone(), r, nr));
            x = x.iter().zip(&dx).map(|(a, b)| a + b).collect();
        }
        if n == 1 {
            let start = best.map(|b| b.1[0]).unwrap_or(x[0]);
            return self.bracket(&sys, &eps0, tol, start, evals);
        }
        let reason = StageFailure::NotHeldTogether {
            targets: sys
                .statics
                .iter()
                .map(Constraint::label)
                .zip(sys.targets.iter().copied())
                .collect(),
            iterations: numerics.max_iterations,
        };
        Err(Failure::Lost(reason))
    }

    fn accept(&mut self, free: &[usize], x: &[f64]) {
        self.model.commit();
        for (k, &j) in free.iter().enumerate() {
            self.guess[j] = x[k];
        }
    }

    /// Bracketing on the one row with a stress term, over the one free
    /// strain component.
    fn bracket(
        &mut self,
        sys: &System,
        eps0: &[f64; 3],
        tol: f64,
        start: f64,
        mut evals: usize,
    ) -> std::result::Result<usize, Failure> {
        let target = sys.targets[0];
        let f = |me: &mut Self, x: f64, evals: &mut usize| -> f64 {
            let de = sys.compose(&[x]);
            *evals += 1;
            let s = me.model.evaluate(de, false);
            sys.residual_of(0, &s, eps0, &de)
        };
        let lost = |cause: HoldFailure| {
            Failure::Lost(StageFailure::NotHeld {
                label: sys.statics[0].label(),
                target,
                cause,
            })
        };
        let free = [sys.free[0]];
        let x0 = start;
        let r0 = f(self, x0, &mut evals);
        if !r0.is_finite() {
            return Err(lost(HoldFailure::NonFiniteResponse));
        }
        if r0.abs() <= tol {
            self.accept(&free, &[x0]);
            return Ok(evals);
        }
        // The response stiffens with compression: search downwards for r0 > 0.
        let dir = if r0 > 0.0 { -1.0 } else { 1.0 };
        let scale = sys
            .base
            .iter()
            .fold(0.0f64, |a, v| a.max(v.abs()))
            .max(1e-6);
        let mut h = 1e-3 * scale;
        let (mut a, mut ra) = (x0, r0);
        let (mut b, mut rb) = (x0, r0);
        let mut found = false;
        for _ in 0..80 {
            b = x0 + dir * h;
            if b.abs() >= 0.5 {
                break;
            }
            rb = f(self, b, &mut evals);
            if !rb.is_finite() {
                return Err(lost(HoldFailure::NonFiniteResponse));
            }
            if rb.signum() != r0.signum() || rb.abs() <= tol {
                found = true;
                break;
            }
            a = b;
            ra = rb;
            h *= 2.0;
        }
        if !found {
            return Err(lost(if all_collapsed(self.model) {
                HoldFailure::Collapsed
            } else {
                HoldFailure::OutOfReach
            }));
        }
        if rb.abs() <= tol {
            let _ = f(self, b, &mut evals);
            self.accept(&free, &[b]);
            return Ok(evals);
        }
        // Illinois regula falsi with a bisection safeguard.
        let mut side = 0i8;
        for it in 0..200 {
            let width = (b - a).abs();
            if width <= 4.0 * f64::EPSILON * a.abs().max(b.abs()).max(1e-300) {
                break;
            }
            let mut m = (a * rb - b * ra) / (rb - ra);
            if !m.is_finite() || it % 4 == 3 || (m - a) * (m - b) >= 0.0 {
                m = 0.5 * (a + b);
            }
            let rm = f(self, m, &mut evals);
            if !rm.is_finite() {
                return Err(lost(HoldFailure::NonFiniteResponse));
            }
            if rm.abs() <= tol {
                self.accept(&free, &[m]);
                return Ok(evals);
            }
            if rm.signum() == ra.signum() {
                a = m;
                ra = rm;
                if side == -1 {
                    rb *= 0.5;
                }
                side = -1;
            } else {
                b = m;
                rb = rm;
                if side == 1 {
                    ra *= 0.5;
                }
                side = 1;
            }
        }
        // The bracket closed on a jump: commit the side past the events
        // (bond failures, collapses).
        let fa = {
            let _ = f(self, a, &mut evals);
            self.model.trial_events()
        };
        let _ = f(self, b, &mut evals);
        let fb = self.model.trial_events();
        let x = if fa > fb {
            let _ = f(self, a, &mut evals);
            a
        } else {
            b
        };
        if fa == fb {
            return Err(lost(HoldFailure::Jump));
        }
        self.accept(&free, &[x]);
        Err(Failure::Jump(evals))
    }
}

/// The normalised second-order work of an increment, `Δσ:Δε / (|Δσ| |Δε|)`
/// with the tensor contraction `Δσ11 Δε11 + Δσ22 Δε22 + 2 Δσ12 Δε12` and
/// the norms of the same metric: the cosine of the angle between the
/// stress and the strain increments, in [−1, 1]. It is 0 for an increment
/// without a change of strain or of stress (or a non-finite one). A value
/// ≤ 0 marks a direction in which the material can lose stability
/// (Hill's condition).
pub fn second_order_work(ds: [f64; 3], de: [f64; 3]) -> f64 {
    let inner = |a: &[f64; 3], b: &[f64; 3]| a[0] * b[0] + a[1] * b[1] + 2.0 * a[2] * b[2];
    let (ns, ne) = (inner(&ds, &ds).sqrt(), inner(&de, &de).sqrt());
    let w = inner(&ds, &de) / (ns * ne);
    if ns > 0.0 && ne > 0.0 && w.is_finite() {
        w
    } else {
        0.0
    }
}

/// True when every cell of the committed state is collapsed (and no
/// secondary contact carries stress either: the stress is exactly zero).
fn all_collapsed(model: &Model) -> bool {
    model.active_fraction() == 0.0 && model.stress() == [0.0; 3]
}

impl Model {
    /// Consolidate isotropically to `pressure` \[Pa\] in `steps` equal
    /// steps (the `isotropic` stage, named `consolidation`): how
    /// `hbond.MaterialPoints` and the C interface start their points. A
    /// pressure of 0 does nothing.
    pub fn consolidate(&mut self, pressure: f64, steps: usize) -> Result<()> {
        if pressure == 0.0 {
            return Ok(());
        }
        let stage = Stage::Isotropic {
            name: Some("consolidation".into()),
            steps,
            pressure,
        };
        stage.validate("consolidation")?;
        Ok(Driver::new(self).run_stage(0, &stage, &mut Recorder::default())?)
    }
}

/// Run `stages` on a model built for them, reporting to `obs`.
pub fn run<E>(
    model: &mut Model,
    stages: &[Stage],
    obs: &mut dyn Observer<Error = E>,
) -> DriverResult<RunStats, E> {
    Driver::new(model).run(stages, obs)
}

#[cfg(test)]
mod tests;
