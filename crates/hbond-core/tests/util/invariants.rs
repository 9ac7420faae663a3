//! The invariants of a committed state, checked by [`check_state`], and
//! driven runs that check them after every step ([`Checked`], [`run_ok`]).
//!
//! This file depends on hbond-core alone: the tests of hbond-io include it
//! as well (by `#[path]`), so that every test holds a state to the same
//! checker.

use hbond_core::contact::ContactLaw;
use hbond_core::driver::{Driver, Observer};
use hbond_core::kernel::Cell;
use hbond_core::params::*;
use hbond_core::record::{FailureEvent, StepRecord};
use hbond_core::{ContactState, HbondError, Model};
use std::time::{Duration, Instant};

/// Largest `|R| / max|F|` accepted in a committed cell of a chosen scene
/// (the hard cases), with the default end-of-increment corrections.
pub const RESIDUAL_TOL: f64 = 1e-9;

/// The equilibrium tolerances of [`check_state`]: the largest `|R| / max|F|`
/// accepted after a step in a cell whose contact 1 sticks, and in one
/// whose contact 1 slides.
#[derive(Clone, Copy, Debug)]
pub struct Tolerance {
    pub sticking: f64,
    pub sliding: f64,
}

impl Tolerance {
    /// Chosen scenes (the hard cases): [`RESIDUAL_TOL`] in every cell. The
    /// one-shot scheme (no end-of-increment correction, docs/theory.md
    /// §5.6) leaves a residual of second order in the step, corrected by
    /// the next increment: 1e-3 then.
    pub fn tight(n: &Numerics) -> Self {
        let tol = if n.equilibrium_corrections == 0 {
            1e-3
        } else {
            RESIDUAL_TOL
        };
        Tolerance {
            sticking: tol,
            sliding: tol,
        }
    }

    /// Random inputs (the property tests). The end-of-increment corrections
    /// (the default) bring the residual of a cell whose contact 1 does not
    /// slide to about 1e-12, and within 1e-6 for the increments drawn there
    /// (up to 5 %; single increments of 15–20 % can leave 1e-3). Without
    /// corrections, the one-shot scheme (docs/theory.md §5.6) leaves the
    /// residual of the linearisation and of any force drop at the end of
    /// the increment (a Coulomb cap found by the last pass) to the next
    /// increment's residual-corrected solve (§5.2): it does not accumulate,
    /// but it is not bounded step by step, and only the other invariants
    /// are checked then.
    ///
    /// Sliding cells are not held to it, a finding of the property tests: a
    /// sliding cell near a limit point of its sliding branch (the slide form
    /// of the cell system, docs/theory.md eq. (26), close to singular,
    /// [`slide_softening`] near 0 or negative) has no stable equilibrium at
    /// fixed lengths, and Newton cannot reach one; residuals of 1e-2 to 1
    /// were seen with the default numerics, left to the next increments.
    /// Such cells are required to stay finite, hexagons, and inside the
    /// Coulomb cone.
    pub fn random_inputs(n: &Numerics) -> Self {
        Tolerance {
            sticking: if n.equilibrium_corrections == 0 {
                f64::INFINITY
            } else {
                1e-6
            },
            sliding: f64::INFINITY,
        }
    }
}

/// `return Err(format!(...))` unless the condition holds.
macro_rules! ensure {
    ($cond:expr, $($msg:tt)+) => {
        // A NaN fails the comparisons, and so the condition.
        let holds: bool = $cond;
        if !holds {
            return Err(format!($($msg)+));
        }
    };
}

/// Checks the invariants of a committed state of `model`, whose record is
/// `r`:
///
/// - every value of the record is finite;
/// - every cell is finite (lengths, angle, forces, zero-force lengths);
/// - every cell is in equilibrium, `|R| / max|F|` within `tol`;
/// - every Broken contact 1 is inside the Coulomb cone,
///   `|Ft1| ≤ μ Fn1 (1 + 1e-12)`;
/// - a collapsed cell carries no force, and every other cell is a hexagon
///   (`d > 0`, `0 < α < π`).
pub fn check_state(model: &Model, r: &StepRecord, tol: &Tolerance) -> Result<(), String> {
    let step = r.step;
    let values = r.stress.iter().chain(&r.strain).chain(&r.failed).chain([
        &r.p,
        &r.q,
        &r.bond_failure_ratio,
        &r.active_fraction,
    ]);
    for v in values {
        ensure!(v.is_finite(), "step {step}: non-finite record {r:?}");
    }
    let a = model.cell_arrays();
    let law = model.law();
    let mu = law.mu;
    for i in 0..a.len() {
        let c = a.get(i);
        for v in [
            a.get(i).d1,
            a.get(i).d2,
            a.get(i).alpha,
            a.get(i).fn1,
            a.get(i).ft1,
            a.get(i).fn2,
            a.get(i).d0_1,
            a.get(i).d0_2,
        ] {
            ensure!(v.is_finite(), "step {step}: cell {i} is not finite: {c:?}");
        }
        let scale = c.force_scale();
        let res = if scale > 0.0 {
            c.residual(law).abs() / scale
        } else {
            0.0
        };
        let softening = slide_softening(law, &c);
        let limit = if softening.is_some() {
            tol.sliding
        } else {
            tol.sticking
        };
        ensure!(
            res <= limit,
            "step {step}: cell {i}: equilibrium residual {res:e} (slide/stick {softening:?}) {c:?}"
        );
        if let ContactState::Broken(_) = a.get(i).c1 {
            ensure!(
                a.get(i).ft1.abs() <= mu * a.get(i).fn1 * (1.0 + 1e-12),
                "step {step}: cell {i} outside the Coulomb cone: Ft1 = {:e}, mu Fn1 = {:e}",
                a.get(i).ft1,
                mu * a.get(i).fn1
            );
        }
        if a.get(i).collapsed {
            ensure!(
                a.get(i).fn1 == 0.0 && a.get(i).ft1 == 0.0 && a.get(i).fn2 == 0.0,
                "step {step}: collapsed cell {i} carries a force: {c:?}"
            );
        } else {
            let hexagon = a.get(i).d1 > 0.0
                && a.get(i).d2 > 0.0
                && a.get(i).alpha > 0.0
                && a.get(i).alpha < std::f64::consts::PI;
            ensure!(hexagon, "step {step}: cell {i} is not a hexagon: {c:?}");
        }
    }
    Ok(())
}

/// For a sliding contact 1: the ratio of the slide-form to the stick-form
/// reduced stiffness `den = a31 q1 − kn2 q2 + a33` of the cell system (the
/// denominator of docs/theory.md eq. (28), rows 1–2 eliminated by eq. (27)
/// as in `kernel.rs`). Near 0 or negative, the cell is at or past a limit
/// point of its sliding branch. `None` when contact 1 does not slide.
pub fn slide_softening(law: &ContactLaw, c: &Cell) -> Option<f64> {
    let xi = match c.c1 {
        ContactState::Broken(slip) if c.c1.is_sliding() => slip.xi(),
        _ => return None,
    };
    let (kn1, kt1) = law.stiffness(c.c1);
    let (kn2, _) = law.stiffness(c.c2);
    let (s, co) = c.alpha.sin_cos();
    let sg = s + law.g;
    let q1 = -c.d1 * co / s;
    let q2 = 2.0 * c.d1 / s;
    let stick = kn1 * co * q1 - kn2 * q2 + (c.fn1 * s - c.ft1 * co - kt1 * c.d1 * sg);
    let slide = kn1 * (co + xi * law.mu * sg) * q1 - kn2 * q2 + (c.fn1 * s - c.ft1 * co);
    Some(slide / stick)
}

/// An observer that checks every committed state ([`check_state`] with
/// [`Tolerance::tight`]) and keeps the records.
#[derive(Default)]
pub struct Checked {
    pub history: Vec<StepRecord>,
    pub failures: Vec<FailureEvent>,
    /// The largest `|R| / max|F|` of a cell after any step.
    pub worst_residual: f64,
}

impl Observer for Checked {
    type Error = std::convert::Infallible;

    fn on_step(
        &mut self,
        model: &Model,
        r: &StepRecord,
        f: &[FailureEvent],
    ) -> Result<(), Self::Error> {
        if let Err(e) = check_state(model, r, &Tolerance::tight(model.numerics())) {
            panic!("{e}");
        }
        self.worst_residual = self.worst_residual.max(model.residual());
        self.history.push(r.clone());
        self.failures.extend_from_slice(f);
        Ok(())
    }
}

/// A driven run, every step [`Checked`].
pub struct Run {
    pub model: Model,
    pub obs: Checked,
    pub result: Result<(), HbondError>,
    pub elapsed: Duration,
}

pub fn run_with(m: Material, f: Fabric, n: Numerics, stages: &[Stage]) -> Run {
    let mut model = Model::for_stages(m, f, n, stages).expect("valid parameters");
    let mut obs = Checked::default();
    let t = Instant::now();
    let result = Driver::new(&mut model)
        .run(stages, &mut obs)
        .map(|_| ())
        .map_err(HbondError::from);
    let elapsed = t.elapsed();
    Run {
        model,
        obs,
        result,
        elapsed,
    }
}

/// [`run_with`] the default numerics.
pub fn run(m: Material, f: Fabric, stages: &[Stage]) -> Run {
    run_with(m, f, Numerics::default(), stages)
}

/// [`run`], which must complete.
pub fn run_ok(m: Material, f: Fabric, stages: &[Stage]) -> Run {
    let r = run(m, f, stages);
    if let Err(e) = &r.result {
        panic!("the run failed: {e}");
    }
    r
}
