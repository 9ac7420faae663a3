//! The loading driver: stages, mixed control and Newton (docs/theory.md
//! §9.3–9.6, eqs. (50)–(57)).
//!
//! A stage sets each component (11, 22, 12) either strain-controlled (a
//! prescribed increment per step) or stress-controlled (a target ramped
//! linearly over the stage, eq. (50)). For each step the unknown strain
//! increments of the stress-controlled components are found by Newton
//! iteration on the stress residual (eqs. (52)–(56)), with the analytical
//! macro tangent (§9.7) of the latest trial state ([`Model::trial_tangent`])
//! and Broyden updates.
//!
//! The response is piecewise linear, and a brittle failure makes it jump.
//! When Newton fails, a single stress-controlled component falls back to
//! bracketing (bisection–secant); an increment still unsolved is cut in
//! halves, up to `numerics.max_step_cuts` (§9.6). When the root lies in a jump
//! (a failure triggered by the iterate itself), the state past the failure
//! is committed and equilibrium is restored by relaxation increments at
//! frozen strain-controlled components: the failure cascade of the paper's
//! "massive traction failure" (§9.5). A stress that cannot be held (every cell
//! collapsed, a vanishing tangent) stops the stage with
//! [`HbondError::StageFailed`]; the steps before are kept, and so is the
//! part of the failed step committed before it stopped (sub-increments of a
//! cut step, a relaxed jump), reported as a last, partial step. A
//! strain-controlled path has no such limit: when every cell has collapsed
//! it continues at exactly zero stress. A strain that would invert the
//! specimen (`I − ε` not positive definite, eq. (57),
//! [`crate::model::strain_admissible`]) stops the stage too.

use crate::error::{HbondError, Result};
use crate::model::{Matrix3, Model};
use crate::params::{Control, Stage};
use crate::record::{FailureEvent, StepRecord};

/// Receives the results as they are computed.
pub trait Observer {
    /// Called after every step (and once for the initial state, step 0),
    /// with the failures committed during that step.
    fn on_step(
        &mut self,
        model: &Model,
        record: &StepRecord,
        failures: &[FailureEvent],
    ) -> Result<()>;

    /// Polled before every step; `true` stops the run with [`HbondError::Interrupted`].
    fn interrupted(&self) -> bool {
        false
    }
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
    fn on_step(&mut self, _m: &Model, r: &StepRecord, f: &[FailureEvent]) -> Result<()> {
        self.history.push(r.clone());
        self.failures.extend_from_slice(f);
        Ok(())
    }
}

/// Statistics of a run.
#[derive(Clone, Debug, Default, PartialEq)]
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
    /// No solution: the reason for the user.
    Lost(String),
}

/// Runs stages on a model.
pub struct Driver<'a> {
    model: &'a mut Model,
    step: usize,
    stats: RunStats,
    guess: [f64; 3],
}

const COMPONENT: [&str; 3] = ["sigma11", "sigma22", "sigma12"];

impl<'a> Driver<'a> {
    /// A driver on `model`, starting at global step 0.
    pub fn new(model: &'a mut Model) -> Self {
        Driver {
            model,
            step: 0,
            stats: RunStats::default(),
            guess: [0.0; 3],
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
    pub fn run(&mut self, stages: &[Stage], obs: &mut dyn Observer) -> Result<RunStats> {
        crate::params::validate_stages(stages)?;
        crate::params::validate_reachable(self.model.material(), stages)?;
        let rec = self.model.record(0, 0, 0);
        obs.on_step(self.model, &rec, &[])?;
        for (i, s) in stages.iter().enumerate() {
            self.run_stage(i, s, obs)?;
        }
        Ok(self.stats.clone())
    }

    /// Run one stage (index `index` in its scene).
    pub fn run_stage(&mut self, index: usize, stage: &Stage, obs: &mut dyn Observer) -> Result<()> {
        stage.validate(&format!("stages[{index}]"))?;
        let name = stage.display_name(index);
        let controls = stage.controls(self.model.stress());
        let n = stage.steps();
        self.guess = [0.0; 3];
        for k in 1..=n {
            if obs.interrupted() {
                return Err(HbondError::Interrupted {
                    stage: name,
                    step: self.step,
                });
            }
            let stop = |model: &Model, step: usize, reason: String| HbondError::StageFailed {
                stage: name.clone(),
                step,
                strain: model.strain(),
                reason,
            };
            self.step += 1;
            self.model.set_label(index, self.step);
            let logged = self.model.failures().len();
            let t0 = k as f64 - 1.0;
            let mut de = [0.0; 3];
            let mut stressed = [false; 3];
            let (mut tb, mut te) = ([0.0; 3], [0.0; 3]);
            for j in 0..3 {
                match controls[j] {
                    Control::Strain(e) => de[j] = e,
                    Control::Stress { start, end } => {
                        stressed[j] = true;
                        tb[j] = start + (end - start) * t0 / n as f64;
                        te[j] = start + (end - start) * k as f64 / n as f64;
                    }
                }
            }
            let begin = (self.model.strain(), self.model.stress());
            let iterations = match self.increment(&de, &stressed, &tb, &te, 0) {
                Ok(it) => it,
                Err(Failure::Lost(reason)) => {
                    let moved = (self.model.strain(), self.model.stress()) != begin
                        || self.model.failures().len() > logged;
                    if moved {
                        // Part of the step was committed (cut halves, a
                        // relaxed jump): report it, so that the history, the
                        // failure log and the message agree on the state reached.
                        let rec = self.model.record(index, self.step, 0);
                        let new = self.model.failures()[logged..].to_vec();
                        obs.on_step(self.model, &rec, &new)?;
                    } else {
                        self.step -= 1;
                    }
                    return Err(stop(self.model, self.step, reason));
                }
                Err(Failure::Jump(_)) => unreachable!("jumps are relaxed inside `increment`"),
            };
            self.stats.steps += 1;
            if stressed.iter().any(|s| *s) {
                self.stats.controlled_steps += 1;
                self.stats.newton_iterations += iterations;
                self.stats.max_iterations = self.stats.max_iterations.max(iterations);
            }
            let rec = self.model.record(index, self.step, iterations);
            if rec
                .stress
                .iter()
                .chain(rec.strain.iter())
                .any(|x| !x.is_finite())
            {
                return Err(stop(
                    self.model,
                    self.step,
                    "the state became non-finite".into(),
                ));
            }
            let new = self.model.failures()[logged..].to_vec();
            obs.on_step(self.model, &rec, &new)?;
        }
        Ok(())
    }

    /// Solve and commit one increment: strain increments `de` for the
    /// strain-controlled components, stress targets ramped from `tb` to `te`
    /// for the `stressed` ones. Returns the evaluations spent.
    fn increment(
        &mut self,
        de: &[f64; 3],
        stressed: &[bool; 3],
        tb: &[f64; 3],
        te: &[f64; 3],
        depth: usize,
    ) -> std::result::Result<usize, Failure> {
        match self.solve(de, stressed, te) {
            Ok(it) => Ok(it),
            Err(Failure::Lost(r)) => {
                if depth >= self.model.numerics().max_step_cuts {
                    return Err(Failure::Lost(r));
                }
                self.stats.cuts += 1;
                let half = [de[0] * 0.5, de[1] * 0.5, de[2] * 0.5];
                let mid = [
                    0.5 * (tb[0] + te[0]),
                    0.5 * (tb[1] + te[1]),
                    0.5 * (tb[2] + te[2]),
                ];
                let a = self.increment(&half, stressed, tb, &mid, depth + 1)?;
                let b = self.increment(&half, stressed, &mid, te, depth + 1)?;
                Ok(a + b)
            }
            Err(Failure::Jump(mut it)) => {
                // The jump's far side is committed: restore equilibrium at
                // frozen strain-controlled components.
                let frozen = [0.0; 3];
                for _ in 0..256 {
                    self.stats.relaxations += 1;
                    match self.solve(&frozen, stressed, te) {
                        Ok(k) => return Ok(it + k),
                        Err(Failure::Jump(k)) => it += k,
                        Err(Failure::Lost(r)) => return Err(Failure::Lost(r)),
                    }
                }
                Err(Failure::Lost(
                    "equilibrium could not be restored after 256 relaxations of a failure cascade"
                        .into(),
                ))
            }
        }
    }

    /// Newton, then bracketing, on the stress-controlled components.
    fn solve(
        &mut self,
        de: &[f64; 3],
        stressed: &[bool; 3],
        target: &[f64; 3],
    ) -> std::result::Result<usize, Failure> {
        let idx: Vec<usize> = (0..3).filter(|&j| stressed[j]).collect();
        if idx.is_empty() {
            let s = self.model.evaluate(*de, false);
            if s.iter().any(|x| !x.is_finite()) {
                let why = crate::model::non_finite_reason(&self.model.trial_strain());
                return Err(Failure::Lost(why));
            }
            // Under full strain control a specimen whose cells have all
            // collapsed carries exactly zero stress (docs/theory.md §6.1, §9.6): the path
            // goes on at σ = 0, and the cells re-form if their contacts close.
            self.model.commit();
            return Ok(1);
        }
        let numerics = self.model.numerics().clone();
        let sigma0 = self.model.stress();
        let scale = idx
            .iter()
            .map(|&j| target[j].abs())
            .chain(sigma0.iter().map(|x| x.abs()))
            .fold(0.0, f64::max)
            .max(1e-12 * self.model.material().particle_stiffness.normal);
        let tol = numerics.stress_tolerance * scale;
        let residual =
            |s: &[f64; 3]| -> Vec<f64> { idx.iter().map(|&j| s[j] - target[j]).collect() };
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
        let mut d = self.model.tangent();
        let mut fresh = true;
        let mut x: Vec<f64> = match solve_sub(&d, &idx, &rhs(&d, &idx, de, &sigma0, target)) {
            Some(v) if v.iter().all(|a| a.is_finite() && a.abs() < 0.5) => v,
            // When every cell has collapsed nothing resists a stress-controlled
            // component, and its strain is indeterminate: it is held (no
            // increment) rather than driven by the last increment, which ran
            // a tension test's lateral strain to −13. A target other than 0
            // cannot be reached then, and the stage stops.
            _ if all_collapsed(self.model) => vec![0.0; idx.len()],
            _ => idx.iter().map(|&j| self.guess[j]).collect(),
        };
        let compose = |x: &[f64]| {
            let mut d = *de;
            for (k, &j) in idx.iter().enumerate() {
                d[j] = x[k];
            }
            d
        };
        let mut evals = 0usize;
        let mut best: Option<(f64, Vec<f64>)> = None;
        let mut prev: Option<(Vec<f64>, Vec<f64>, f64)> = None;
        let mut refreshed = false;
        while evals < numerics.max_iterations {
            let s = self.model.evaluate(compose(&x), false);
            evals += 1;
            let r = residual(&s);
            let nr = norm(&r);
            if !nr.is_finite() {
                break;
            }
            if nr <= tol {
                self.accept(&idx, &x);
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
                            let _ = self.model.evaluate(compose(&xb), false);
                            evals += 1;
                            x = xb;
                        }
                    }
                    if let Some(t) = self.model.trial_tangent_now() {
                        d = t;
                        fresh = true;
                    }
                    let r = residual(&self.model.trial_stress());
                    let neg: Vec<f64> = r.iter().map(|v| -v).collect();
                    let Some(dx) =
                        solve_sub(&d, &idx, &neg).filter(|v| v.iter().all(|a| a.is_finite()))
                    else {
                        break;
                    };
                    prev = Some((x.clone(), r.clone(), norm(&r)));
                    x = x.iter().zip(&dx).map(|(a, b)| a + b).collect();
                    continue;
                }
                broyden(&mut d, &idx, xp, &x, rp, &r);
            }
            let neg: Vec<f64> = r.iter().map(|v| -v).collect();
            let dx = match solve_sub(&d, &idx, &neg) {
                Some(dx) if dx.iter().all(|v| v.is_finite()) => dx,
                _ if !fresh => match self.model.trial_tangent_now() {
                    Some(t) => {
                        d = t;
                        fresh = true;
                        match solve_sub(&d, &idx, &neg) {
                            Some(dx) if dx.iter().all(|v| v.is_finite()) => dx,
                            _ => break,
                        }
                    }
                    None => break,
                },
                _ => break,
            };
            prev = Some((x.clone(), r, nr));
            x = x.iter().zip(&dx).map(|(a, b)| a + b).collect();
        }
        if idx.len() == 1 {
            let start = best.map(|b| b.1[0]).unwrap_or(x[0]);
            return self.bracket(de, idx[0], target[idx[0]], tol, start, evals);
        }
        let reason = format!(
            "Newton on {} did not converge in {} iterations",
            idx.iter()
                .map(|&j| COMPONENT[j])
                .collect::<Vec<_>>()
                .join(", "),
            numerics.max_iterations
        );
        Err(Failure::Lost(reason))
    }

    fn accept(&mut self, idx: &[usize], x: &[f64]) {
        self.model.commit();
        for (k, &j) in idx.iter().enumerate() {
            self.guess[j] = x[k];
        }
    }

    /// Bracketing on one stress-controlled component `j`.
    fn bracket(
        &mut self,
        de: &[f64; 3],
        j: usize,
        target: f64,
        tol: f64,
        start: f64,
        mut evals: usize,
    ) -> std::result::Result<usize, Failure> {
        let f = |me: &mut Self, x: f64, evals: &mut usize| -> f64 {
            let mut d = *de;
            d[j] = x;
            *evals += 1;
            me.model.evaluate(d, false)[j] - target
        };
        let lost = |why: &str| {
            Failure::Lost(format!(
                "the stress {} = {target:.6e} Pa cannot be held: {why}",
                COMPONENT[j]
            ))
        };
        let x0 = start;
        let r0 = f(self, x0, &mut evals);
        if !r0.is_finite() {
            return Err(lost("the response is not finite"));
        }
        if r0.abs() <= tol {
            self.accept(&[j], &[x0]);
            return Ok(evals);
        }
        // The response stiffens with compression: search downwards for r0 > 0.
        let dir = if r0 > 0.0 { -1.0 } else { 1.0 };
        let scale = de.iter().fold(0.0f64, |a, v| a.max(v.abs())).max(1e-6);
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
                return Err(lost("the response is not finite"));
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
                "every cell has collapsed, so the specimen carries no stress"
            } else {
                "no strain increment within ±0.5 reaches it (has the specimen lost all its cells?)"
            }));
        }
        if rb.abs() <= tol {
            let _ = f(self, b, &mut evals);
            self.accept(&[j], &[b]);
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
                return Err(lost("the response is not finite"));
            }
            if rm.abs() <= tol {
                self.accept(&[j], &[m]);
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
            return Err(lost(
                "the response jumps across it without a bond failure or a collapse",
            ));
        }
        self.accept(&[j], &[x]);
        Err(Failure::Jump(evals))
    }
}

/// Broyden's rank-one update of the block `idx × idx` of `d` from the step
/// `x0 → x1` and the residuals `r0 → r1`.
fn broyden(d: &mut Matrix3, idx: &[usize], x0: &[f64], x1: &[f64], r0: &[f64], r1: &[f64]) {
    let n = idx.len();
    let dx: Vec<f64> = (0..n).map(|k| x1[k] - x0[k]).collect();
    let dr: Vec<f64> = (0..n).map(|k| r1[k] - r0[k]).collect();
    let dd: f64 = dx.iter().map(|v| v * v).sum();
    if dd == 0.0 || !dd.is_finite() {
        return;
    }
    let mut u = vec![0.0; n];
    for a in 0..n {
        let jdx: f64 = (0..n).map(|b| d[idx[a]][idx[b]] * dx[b]).sum();
        u[a] = (dr[a] - jdx) / dd;
    }
    for a in 0..n {
        for b in 0..n {
            let v = d[idx[a]][idx[b]] + u[a] * dx[b];
            if v.is_finite() {
                d[idx[a]][idx[b]] = v;
            }
        }
    }
}

/// True when every cell of the committed state is collapsed (and no
/// secondary contact carries stress either: the stress is exactly zero).
fn all_collapsed(model: &Model) -> bool {
    model.active_fraction() == 0.0 && model.stress() == [0.0; 3]
}

/// Right-hand side of the predictor: `(target − σ)_c − D_cs de_s`.
fn rhs(d: &Matrix3, idx: &[usize], de: &[f64; 3], sigma: &[f64; 3], target: &[f64; 3]) -> Vec<f64> {
    idx.iter()
        .map(|&i| {
            let mut v = target[i] - sigma[i];
            for j in 0..3 {
                if !idx.contains(&j) {
                    v -= d[i][j] * de[j];
                }
            }
            v
        })
        .collect()
}

/// Solve `D[idx, idx] x = b` (up to 3×3), `None` when singular.
fn solve_sub(d: &Matrix3, idx: &[usize], b: &[f64]) -> Option<Vec<f64>> {
    let n = idx.len();
    let a = nalgebra::DMatrix::from_fn(n, n, |r, c| d[idx[r]][idx[c]]);
    let scale = a.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    if scale == 0.0 || !scale.is_finite() {
        return None;
    }
    let lu = a.lu();
    let det = lu.determinant();
    if det.abs() <= 1e-13 * scale.powi(n as i32) {
        return None;
    }
    let x = lu.solve(&nalgebra::DVector::from_column_slice(b))?;
    Some(x.iter().copied().collect())
}

/// Run `stages` on a model built for them, reporting to `obs`.
pub fn run(model: &mut Model, stages: &[Stage], obs: &mut dyn Observer) -> Result<RunStats> {
    Driver::new(model).run(stages, obs)
}
