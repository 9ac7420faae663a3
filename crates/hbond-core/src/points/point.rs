//! One material point of [`super::Points`]: its contact law, its committed
//! and trial cells, the integration of one increment through the cell
//! kernel, and the search of a jump along a path of increments
//! (docs/theory.md §9.1, §9.7).
use super::failure::{check_increment, Failed};
use super::{FailureKind, JumpEdge};
use crate::cell_arrays::{self, add_window, CellArrays, Sums, Tangent, Update, WINDOW};
use crate::contact::ContactLaw;
use crate::fabric::Orientations;
use crate::model::Matrix3;
use crate::params::{Kinematics, Material, Numerics};

/// One material point: its own contact law (the strengths scaled by its
/// factor), its committed and trial cells and its strain and stress.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Point {
    pub(crate) law: ContactLaw,
    pub(crate) factor: f64,
    pub(crate) state: CellArrays,
    pub(crate) trial: CellArrays,
    pub(crate) strain: [f64; 3],
    pub(crate) stress: [f64; 3],
    pub(super) trial_de: [f64; 3],
    pub(super) trial_stress: [f64; 3],
    pub(super) trial_events: usize,
    pub(super) failed: Option<Failed>,
}

/// The law of `base` with its three bond strengths times `f`.
pub(super) fn scaled(base: &ContactLaw, f: f64) -> ContactLaw {
    let mut law = *base;
    if f != 1.0 {
        law.rnc *= f;
        law.rnt *= f;
        law.rs *= f;
    }
    law
}

/// The contact law of a validated material and numerics, as [`Model`] builds it.
pub(super) fn law_of(material: &Material, numerics: &Numerics) -> ContactLaw {
    ContactLaw::with_corrections(
        material,
        numerics.scheme,
        numerics.max_events_per_step,
        numerics.recontact,
        numerics.equilibrium_corrections,
    )
}

/// What one point's integration shares with the others.
#[derive(Clone, Copy)]
pub(super) struct Shared<'a> {
    pub(super) kin: Kinematics,
    pub(super) orient: &'a Orientations,
    pub(super) limits: Option<&'a [crate::kernel::Limits]>,
    pub(super) v0: f64,
}

/// What every cell of this point's integration shares.
pub(super) fn update<'a>(
    law: &'a ContactLaw,
    factor: f64,
    sh: Shared<'a>,
    de: &[f64; 3],
    tangent: bool,
) -> Update<'a> {
    Update {
        law,
        limits: sh.limits,
        factor,
        kin: sh.kin,
        orient: sh.orient,
        de: *de,
        tangent: if tangent {
            Tangent::Consistent
        } else {
            Tangent::None
        },
    }
}

/// The cells of this point spread over the threads, chunk by chunk.
#[cfg(feature = "parallel")]
pub(super) fn integrate_parallel(
    u: &Update<'_>,
    begin: &CellArrays,
    trial: &mut CellArrays,
) -> Sums {
    use rayon::prelude::*;
    let chunks = trial.chunks_mut(WINDOW);
    let min = chunks
        .len()
        .div_ceil(4 * rayon::current_num_threads())
        .max(1);
    let partial: Vec<cell_arrays::WindowSums> = chunks
        .into_par_iter()
        .enumerate()
        .with_min_len(min)
        .map(|(k, mut ch)| {
            let len = ch.d1.len();
            cell_arrays::advance_range(u, begin, &mut ch, 0, k * WINDOW, len)
        })
        .collect();
    let mut total = Sums::default();
    for p in &partial {
        add_window(&mut total, p);
    }
    total
}

#[cfg(not(feature = "parallel"))]
pub(super) fn integrate_parallel(_u: &Update<'_>, _b: &CellArrays, _t: &mut CellArrays) -> Sums {
    unreachable!("cell parallelism needs the `parallel` feature")
}

impl Point {
    pub(super) fn new(
        law: ContactLaw,
        cells: CellArrays,
        strain: [f64; 3],
        stress: [f64; 3],
    ) -> Point {
        Point {
            law,
            factor: 1.0,
            trial: cells.clone(),
            state: cells,
            strain,
            stress,
            trial_de: [0.0; 3],
            trial_stress: [0.0; 3],
            trial_events: 0,
            failed: None,
        }
    }

    pub(super) fn fail(&mut self, kind: FailureKind, message: String, step_factor: f64) {
        self.failed = Some(Failed {
            kind,
            message,
            step_factor,
        });
    }

    /// Check the increment; `false` (with the failure set) when it is refused.
    pub(super) fn check(&mut self, de: &[f64; 3]) -> bool {
        match check_increment(&self.strain, de) {
            Ok(()) => true,
            Err(f) => {
                self.failed = Some(f);
                false
            }
        }
    }

    /// Integrate this point from `s0` by `de` into its trial state.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn integrate(
        &mut self,
        sh: Shared<'_>,
        de: &[f64; 3],
        tangent: bool,
        s_out: &mut [f64; 3],
        t_out: &mut Matrix3,
        cell_parallel: bool,
    ) {
        self.failed = None;
        if !self.check(de) {
            return;
        }
        let u = update(&self.law, self.factor, sh, de, tangent);
        let total = if cell_parallel {
            integrate_parallel(&u, &self.state, &mut self.trial)
        } else {
            // Window by window, summed chunk by chunk as the threads would sum them.
            let n = self.state.len();
            let mut out = self.trial.as_chunk();
            let mut total = Sums::default();
            for start in (0..n).step_by(WINDOW) {
                let len = WINDOW.min(n - start);
                let w = cell_arrays::advance_range(&u, &self.state, &mut out, start, start, len);
                add_window(&mut total, &w);
            }
            total
        };
        let e = [
            self.strain[0] + de[0],
            self.strain[1] + de[1],
            self.strain[2] + de[2],
        ];
        let v = sh.v0 * ((1.0 - e[0]) * (1.0 - e[1]) - e[2] * e[2]);
        let s = [
            total.sigma_v[0] / v,
            total.sigma_v[1] / v,
            total.sigma_v[2] / v,
        ];
        if s.iter().any(|x| !x.is_finite()) {
            self.fail(
                FailureKind::NonFiniteStress,
                "the strain increment gives a non-finite stress".into(),
                0.5,
            );
            return;
        }
        self.trial_de = *de;
        self.trial_stress = s;
        self.trial_events = total.failures + total.collapses;
        *s_out = s;
        if tangent {
            // docs/theory.md eq. (58): ∂V/∂ε = −V0 (1 − ε22, 1 − ε11, 2ε12).
            let dv = [
                -(1.0 - e[1]) * sh.v0,
                -(1.0 - e[0]) * sh.v0,
                -2.0 * e[2] * sh.v0,
            ];
            for i in 0..3 {
                for j in 0..3 {
                    t_out[i][j] = total.tangent[i][j] / v - s[i] * dv[j] / v;
                }
            }
        }
    }

    pub(super) fn commit(&mut self) {
        std::mem::swap(&mut self.state, &mut self.trial);
        for (e, d) in self.strain.iter_mut().zip(self.trial_de) {
            *e += d;
        }
        self.stress = self.trial_stress;
    }

    /// The events (cells with a bond failure or a collapse) that the
    /// increment `de` sets off from `s0`, or why it cannot be integrated.
    pub(super) fn events_of(
        &mut self,
        sh: Shared<'_>,
        de: &[f64; 3],
        count: &mut u64,
    ) -> Result<usize, Failed> {
        *count += 1;
        let (mut s, mut t) = ([0.0; 3], [[0.0; 3]; 3]);
        self.integrate(sh, de, false, &mut s, &mut t, false);
        match self.failed.take() {
            Some(f) => Err(f),
            None => Ok(self.trial_events),
        }
    }

    /// [`Points::locate_jump`] for this point, and the integrations it
    /// took; its trial cells are overwritten, its `trial_events` kept.
    pub(super) fn locate_jump(
        &mut self,
        sh: Shared<'_>,
        to: &[f64; 3],
        start: Option<&[f64; 3]>,
        bisections: u32,
        edge: JumpEdge,
    ) -> (Result<Option<f64>, Failed>, u64) {
        let kept = (self.trial_de, self.trial_stress, self.trial_events);
        let mut count = 0;
        let found = self.search_jump(sh, to, start, bisections, edge, &mut count);
        (self.trial_de, self.trial_stress, self.trial_events) = kept;
        self.failed = None;
        (found, count)
    }

    pub(super) fn search_jump(
        &mut self,
        sh: Shared<'_>,
        to: &[f64; 3],
        start: Option<&[f64; 3]>,
        bisections: u32,
        edge: JumpEdge,
        count: &mut u64,
    ) -> Result<Option<f64>, Failed> {
        let at = |s: f64| -> [f64; 3] {
            match start {
                None => [s * to[0], s * to[1], s * to[2]],
                Some(a) => [
                    a[0] + s * (to[0] - a[0]),
                    a[1] + s * (to[1] - a[1]),
                    a[2] + s * (to[2] - a[2]),
                ],
            }
        };
        let e0 = match start {
            None => 0,
            Some(a) => self.events_of(sh, a, count)?,
        };
        let e1 = self.events_of(sh, to, count)?;
        if e1 <= e0 {
            return Ok(None);
        }
        let past = |e: usize| match edge {
            JumpEdge::First => e > e0,
            JumpEdge::Last => e >= e1,
        };
        let (mut lo, mut hi) = (0.0f64, 1.0f64);
        if start.is_none() {
            // From `s0`, the cells located their failures inside the
            // increment (docs/theory.md eq. (49)): the earliest (or the
            // latest) is the first guess, checked on both sides (a collapse
            // has no fraction, and under the exponential kinematics of
            // eq. (8) the fraction of the length increments is not quite
            // that of the strain increment).
            let fractions = self.trial.fails.iter().flatten().copied();
            let inside = fractions.filter(|f| *f > 0.0 && *f < 1.0);
            let guess = match edge {
                JumpEdge::First => inside.fold(f64::INFINITY, f64::min),
                JumpEdge::Last => inside.fold(f64::NEG_INFINITY, f64::max),
            };
            if guess.is_finite() {
                for m in [guess * (1.0 - 1e-6), (guess * (1.0 + 1e-6)).min(1.0)] {
                    if m > lo && m < hi {
                        if past(self.events_of(sh, &at(m), count)?) {
                            hi = m;
                        } else {
                            lo = m;
                        }
                    }
                }
            }
        }
        let width = 0.5f64.powi(bisections.min(1100) as i32);
        while hi - lo > width {
            let mid = 0.5 * (lo + hi);
            if mid <= lo || mid >= hi {
                break;
            }
            if past(self.events_of(sh, &at(mid), count)?) {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        Ok(Some(hi))
    }
}
