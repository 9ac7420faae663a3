//! The material point: a statistical set of cells under a homogeneous strain.
//!
//! [`Model`] holds the committed (begin-of-step) cells and a scratch set of
//! trial cells. [`Model::evaluate`] advances the trial cells from the
//! committed ones by a strain increment and homogenizes (docs/theory.md §7.4,
//! eqs. (41)–(42)):
//!
//! ```text
//! V = V0 det(I − ε),   σ = (1/V) Σ w_i (σV)_i
//! ```
//!
//! and, on request, the macro tangent `D = ∂σ/∂ε` (docs/theory.md §9.7,
//! eqs. (58)–(61)): each cell's
//! 3×3 system solved for unit strains, weighted, divided by `V`, with the
//! volume term `−σ ⊗ ∂V/∂ε / V`. [`Model::commit`] makes the trial the new
//! committed state. A Newton iteration therefore restarts from the begin
//! state and never clones the model. [`Model::record`] gives the reported
//! scalars (eq. (2)) and the bond failure ratio (§7.5, eq. (43)).
//!
//! With drawn bonds (a strength distribution or `material.bond.fraction <
//! 1`, docs/theory.md §13) the model holds each cell's [`Draws`]: its
//! strengths, passed to the kernel cell by cell, and whether each bond
//! exists (a missing bond's contact starts Broken). Without them the law's
//! strengths serve every cell, and nothing per cell is stored.

use crate::cell_arrays::{self, CellArrays, Sums};
use crate::contact::{ContactLaw, ContactState};
use crate::draws::Draws;
use crate::error::{HbondError, Reason, Result, StageFailure};
use crate::fabric::{cell_volume, Orientations};
use crate::kernel::{Cell, Limits};
use crate::params::{Fabric, Material, Numerics, Stage, Symmetry};
use crate::record::{CellView, FailureEvent, StepRecord};
use std::sync::Arc;

/// A 3×3 matrix over the components 11, 22, 12.
pub type Matrix3 = [[f64; 3]; 3];

/// True when `I − ε` is positive definite (docs/theory.md eq. (57)): the
/// volume `V = V0 det(I − ε)` of eq. (41) is positive and has stayed so along
/// any straight path from `ε = 0`. Beyond it (for example `ε11 ≥ 1` in
/// compression) the specimen would be inverted and the homogenized stress has
/// no meaning, although the cells' multiplicative kinematics (§2.2) would
/// still give finite lengths: the model's stress is then NaN, and the driver
/// stops the stage.
pub fn strain_admissible(e: &[f64; 3]) -> bool {
    let (a, b) = (1.0 - e[0], 1.0 - e[1]);
    a > 0.0 && a * b - e[2] * e[2] > 0.0
}

/// The H-bond material point.
#[derive(Clone)]
pub struct Model {
    material: Material,
    fabric: Fabric,
    numerics: Numerics,
    law: ContactLaw,
    orient: Orientations,
    draws: Option<Arc<Draws>>,
    state: CellArrays,
    trial: CellArrays,
    strain: [f64; 3],
    stress: [f64; 3],
    tangent: Option<Matrix3>,
    trial_de: [f64; 3],
    trial_stress: [f64; 3],
    trial_tangent: Option<Matrix3>,
    trial_sums: Sums,
    trial_valid: bool,
    v0: f64,
    l0: (f64, f64),
    #[cfg(feature = "parallel")]
    pool: Option<Arc<rayon::ThreadPool>>,
    parallel: bool,
    failures: Vec<FailureEvent>,
    label: (usize, usize),
    cell_updates: u64,
}

impl std::fmt::Debug for Model {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Model")
            .field("cells", &self.state.len())
            .field("mirrored", &self.orient.mirrored)
            .field("strain", &self.strain)
            .field("stress", &self.stress)
            .finish()
    }
}

impl Model {
    /// A model of every orientation (no mirror reduction), validated.
    pub fn new(material: Material, fabric: Fabric, numerics: Numerics) -> Result<Model> {
        Self::build(material, fabric, numerics, false)
    }

    /// A model for a list of stages: the mirror reduction θ ↔ π − θ is used
    /// when `numerics.symmetry` is `auto`, the fabric allows it and no stage
    /// imposes shear.
    pub fn for_stages(
        material: Material,
        fabric: Fabric,
        numerics: Numerics,
        stages: &[Stage],
    ) -> Result<Model> {
        let mirror =
            numerics.symmetry == Symmetry::Auto && stages.iter().all(Stage::imposes_no_shear);
        Self::build(material, fabric, numerics, mirror)
    }

    fn build(
        material: Material,
        fabric: Fabric,
        numerics: Numerics,
        mirror: bool,
    ) -> Result<Model> {
        material.validate()?;
        fabric.validate()?;
        numerics.validate()?;
        let law = ContactLaw::with_corrections(
            &material,
            numerics.scheme,
            numerics.max_events_per_step,
            numerics.recontact,
            numerics.equilibrium_corrections,
        );
        let orient = Orientations::new(&fabric, mirror);
        let alpha0 = fabric.opening_angle_deg.to_radians();
        let c0 = Cell::initial(&law, alpha0);
        let l0 = (c0.l1(), c0.l2());
        let total_w: f64 = orient.full_weight.iter().sum();
        let v0 = total_w * cell_volume(fabric.cell_volume, l0.0, l0.1, alpha0, material.radius);
        if !(v0 > 0.0 && v0.is_finite()) {
            return Err(HbondError::invalid(
                "fabric.cell_volume",
                format!("{:?}", fabric.cell_volume),
                Reason::Inconsistent(format!("gives a non-positive initial volume {v0:e}")),
            ));
        }
        let mut state = CellArrays::filled(orient.len(), c0);
        let draws = Draws::for_orientations(&material, &fabric, &orient).map(|d| {
            let broken = ContactState::Broken(crate::contact::Slip::Stick);
            for slot in 0..state.len() {
                if !d.bonded1[slot] {
                    state.c1[slot] = broken;
                }
                if !d.bonded2[slot] {
                    state.c2[slot] = broken;
                }
            }
            Arc::new(d)
        });
        #[cfg(feature = "parallel")]
        let pool = match numerics.threads {
            0 | 1 => None,
            _ if orient.len() < cell_arrays::PARALLEL_THRESHOLD => None,
            n => Some(Arc::new(
                rayon::ThreadPoolBuilder::new()
                    .num_threads(n)
                    .build()
                    .map_err(|e| HbondError::invalid("numerics.threads", n, e.to_string()))?,
            )),
        };
        // Below the work threshold the cells are advanced on the calling
        // thread: no pool, no fork-join.
        let parallel = numerics.threads != 1 && orient.len() >= cell_arrays::PARALLEL_THRESHOLD;
        let mut m = Model {
            trial: state.clone(),
            state,
            material,
            fabric,
            numerics,
            law,
            orient,
            draws,
            strain: [0.0; 3],
            stress: [0.0; 3],
            tangent: None,
            trial_de: [0.0; 3],
            trial_stress: [0.0; 3],
            trial_tangent: None,
            trial_sums: Sums::default(),
            trial_valid: false,
            v0,
            l0,
            #[cfg(feature = "parallel")]
            pool,
            parallel,
            failures: Vec::new(),
            label: (0, 0),
            cell_updates: 0,
        };
        let sums = cell_arrays::evaluate(&m.law, &m.orient, &m.state, false, false);
        m.stress = m.stress_of(&sums, &m.strain);
        Ok(m)
    }

    /// The material.
    pub fn material(&self) -> &Material {
        &self.material
    }
    /// The fabric.
    pub fn fabric(&self) -> &Fabric {
        &self.fabric
    }
    /// The numerics.
    pub fn numerics(&self) -> &Numerics {
        &self.numerics
    }
    /// The contact law in use.
    pub fn law(&self) -> &ContactLaw {
        &self.law
    }
    /// The simulated orientations.
    pub fn orientations(&self) -> &Orientations {
        &self.orient
    }
    /// Committed cells (structure of arrays over the simulated orientations).
    pub fn cell_arrays(&self) -> &CellArrays {
        &self.state
    }
    /// Committed strain `[ε11, ε22, ε12]`.
    pub fn strain(&self) -> [f64; 3] {
        self.strain
    }
    /// Committed stress `[σ11, σ22, σ12]` \[Pa\].
    pub fn stress(&self) -> [f64; 3] {
        self.stress
    }
    /// Initial volume `V0 = Σ w V_cell`.
    pub fn initial_volume(&self) -> f64 {
        self.v0
    }
    /// Current volume `V0 det(I − ε)`.
    pub fn volume(&self) -> f64 {
        self.volume_at(&self.strain)
    }
    /// Cell updates performed so far (for benchmarks).
    pub fn cell_updates(&self) -> u64 {
        self.cell_updates
    }
    /// The failure log: every bond failure committed so far.
    pub fn failures(&self) -> &[FailureEvent] {
        &self.failures
    }
    /// Largest `|R|/max|F|` over the cells of the last evaluation (computed
    /// on demand: the hot path does not pay for it).
    pub fn trial_residual(&self) -> f64 {
        cell_arrays::max_residual(&self.law, &self.trial)
    }

    /// Largest `|R|/max|F|` over the committed cells.
    pub fn residual(&self) -> f64 {
        cell_arrays::max_residual(&self.law, &self.state)
    }
    /// Number of cells whose bonds failed in the last evaluation.
    pub fn trial_failures(&self) -> usize {
        self.trial_sums.failures
    }

    /// Number of cells with a bond failure or a collapse in the last
    /// evaluation: the events that make the response jump.
    pub fn trial_events(&self) -> usize {
        self.trial_sums.failures + self.trial_sums.collapses
    }
    /// Stress of the last evaluation.
    pub fn trial_stress(&self) -> [f64; 3] {
        self.trial_stress
    }

    /// Label the failures of the next commits with a stage index and a step.
    pub fn set_label(&mut self, stage: usize, step: usize) {
        self.label = (stage, step);
    }

    fn volume_at(&self, e: &[f64; 3]) -> f64 {
        self.v0 * ((1.0 - e[0]) * (1.0 - e[1]) - e[2] * e[2])
    }

    /// The homogenized stress at the total strain `e`: NaN when `e` is not
    /// [`strain_admissible`], which the driver refuses.
    fn stress_of(&self, sums: &Sums, e: &[f64; 3]) -> [f64; 3] {
        if !strain_admissible(e) {
            return [f64::NAN; 3];
        }
        let v = self.volume_at(e);
        let mut s = [
            sums.sigma_v[0] / v,
            sums.sigma_v[1] / v,
            sums.sigma_v[2] / v,
        ];
        if self.orient.mirrored {
            s[2] = 0.0;
        }
        s
    }

    fn tangent_of(&self, sums: &Sums, e: &[f64; 3], sigma: &[f64; 3]) -> Matrix3 {
        let v = self.volume_at(e);
        let dv = [
            -(1.0 - e[1]) * self.v0,
            -(1.0 - e[0]) * self.v0,
            -2.0 * e[2] * self.v0,
        ];
        let mut d = [[0.0; 3]; 3];
        for i in 0..3 {
            for j in 0..3 {
                d[i][j] = sums.tangent[i][j] / v - sigma[i] * dv[j] / v;
            }
        }
        if self.orient.mirrored {
            // The mirror halves' shear couplings cancel exactly.
            d[0][2] = 0.0;
            d[1][2] = 0.0;
            d[2][0] = 0.0;
            d[2][1] = 0.0;
        }
        d
    }

    /// Advance trial cells from the committed state by `de` and return the
    /// trial stress. With `tangent`, the macro tangent of the trial state is
    /// computed too ([`Model::trial_tangent`]).
    pub fn evaluate(&mut self, de: [f64; 3], tangent: bool) -> [f64; 3] {
        let parallel = self.parallel;
        let law = self.law;
        let kin = self.numerics.kinematics;
        let (orient, state, trial) = (&self.orient, &self.state, &mut self.trial);
        let limits = self.draws.as_deref().map(|d| d.limits.as_slice());
        let u = cell_arrays::Update {
            law: &law,
            limits,
            factor: 1.0,
            kin,
            orient,
            de,
            tangent: if tangent {
                cell_arrays::Tangent::Trial
            } else {
                cell_arrays::Tangent::None
            },
        };
        let mut run = move || cell_arrays::update(&u, state, trial, parallel);
        #[cfg(feature = "parallel")]
        let sums = match &self.pool {
            Some(pool) => pool.install(run),
            None => run(),
        };
        #[cfg(not(feature = "parallel"))]
        let sums = run();
        self.cell_updates += self.state.len() as u64;
        let e = [
            self.strain[0] + de[0],
            self.strain[1] + de[1],
            self.strain[2] + de[2],
        ];
        self.trial_stress = self.stress_of(&sums, &e);
        self.trial_tangent = tangent.then(|| self.tangent_of(&sums, &e, &self.trial_stress));
        self.trial_sums = sums;
        self.trial_de = de;
        self.trial_valid = true;
        self.trial_stress
    }

    /// True when an evaluation has not been committed or discarded yet.
    pub fn has_trial(&self) -> bool {
        self.trial_valid
    }

    /// Discard the trial state of the last evaluation; the committed state
    /// is unchanged ([`crate::contract::Integrator::revert`]).
    pub fn discard_trial(&mut self) {
        self.trial_valid = false;
    }

    /// The trial stress and, when asked for, the trial tangent.
    pub(crate) fn trial_parts(&self) -> (&[f64; 3], Option<&Matrix3>) {
        (&self.trial_stress, self.trial_tangent.as_ref())
    }

    /// Total strain of the last evaluation: the committed strain plus its increment.
    pub fn trial_strain(&self) -> [f64; 3] {
        [
            self.strain[0] + self.trial_de[0],
            self.strain[1] + self.trial_de[1],
            self.strain[2] + self.trial_de[2],
        ]
    }

    /// Sums (with tangents) of the trial or the committed cells, in parallel
    /// when the model is.
    fn sum_cells(&self, trial: bool) -> Sums {
        let cells = if trial { &self.trial } else { &self.state };
        let parallel = self.parallel;
        let run = || cell_arrays::evaluate(&self.law, &self.orient, cells, true, parallel);
        #[cfg(feature = "parallel")]
        if let Some(pool) = &self.pool {
            return pool.install(run);
        }
        run()
    }

    /// Tangent of the last evaluation, when it was asked for.
    pub fn trial_tangent(&self) -> Option<Matrix3> {
        self.trial_tangent
    }

    /// Tangent of the trial state of the last evaluation, computed now if
    /// the evaluation did not ask for it.
    pub fn trial_tangent_now(&mut self) -> Option<Matrix3> {
        if !self.trial_valid {
            return None;
        }
        if self.trial_tangent.is_none() {
            let sums = self.sum_cells(true);
            let e = [
                self.strain[0] + self.trial_de[0],
                self.strain[1] + self.trial_de[1],
                self.strain[2] + self.trial_de[2],
            ];
            self.trial_tangent = Some(self.tangent_of(&sums, &e, &self.trial_stress));
        }
        self.trial_tangent
    }

    /// Make the last evaluation the committed state, and log its failures.
    /// Without an evaluation to commit it does nothing: [`Model::has_trial`]
    /// tells, and [`crate::contract::Integrator::update`] returns it.
    pub fn commit(&mut self) {
        if !self.trial_valid {
            return;
        }
        std::mem::swap(&mut self.state, &mut self.trial);
        let de = self.trial_de;
        let begin = self.strain;
        for (e, d) in self.strain.iter_mut().zip(de) {
            *e += d;
        }
        self.stress = self.trial_stress;
        self.tangent = self.trial_tangent;
        self.trial_valid = false;
        if self.trial_sums.failures > 0 {
            self.log_failures(begin, de);
        }
    }

    fn log_failures(&mut self, begin: [f64; 3], de: [f64; 3]) {
        let start = self.failures.len();
        let n = self.orient.n;
        for slot in 0..self.state.len() {
            let f = self.state.fails[slot];
            if f[0] < 0.0 && f[1] < 0.0 {
                continue;
            }
            let idx = self.orient.index[slot];
            let replica = self.orient.replica[slot];
            let partner = Orientations::partner_of(n, idx);
            for (k, frac) in f.iter().enumerate() {
                if *frac < 0.0 {
                    continue;
                }
                let mode = if k == 0 {
                    self.state.failed1[slot]
                } else {
                    self.state.failed2[slot]
                };
                let Some(mode) = mode else { continue };
                let strain = [
                    begin[0] + frac * de[0],
                    begin[1] + frac * de[1],
                    begin[2] + frac * de[2],
                ];
                let mut push = |i: usize| {
                    self.failures.push(FailureEvent {
                        stage: self.label.0,
                        step: self.label.1,
                        orientation_index: i,
                        orientation_deg: self.orient.theta_deg(i),
                        replica,
                        contact: k as u8 + 1,
                        mode,
                        strain,
                    })
                };
                push(idx);
                if self.orient.mirrored && partner != idx {
                    push(partner);
                }
            }
        }
        // Chronological, then by orientation and contact: the same order with or
        // without the mirror reduction.
        let frac = |e: &FailureEvent| {
            let d = de.iter().map(|x| x.abs()).fold(0.0, f64::max);
            if d == 0.0 {
                0.0
            } else {
                let k = (0..3)
                    .max_by(|&a, &b| de[a].abs().total_cmp(&de[b].abs()))
                    .unwrap_or(0);
                (e.strain[k] - begin[k]) / de[k]
            }
        };
        self.failures[start..].sort_by(|a, b| {
            frac(a)
                .total_cmp(&frac(b))
                .then(a.orientation_index.cmp(&b.orientation_index))
                .then(a.replica.cmp(&b.replica))
                .then(a.contact.cmp(&b.contact))
        });
    }

    /// Advance by a strain increment under full strain control and return the stress.
    pub fn strain_increment(&mut self, de: [f64; 3]) -> Result<[f64; 3]> {
        for (k, v) in de.iter().enumerate() {
            if !v.is_finite() {
                return Err(HbondError::invalid(
                    format!("strain_increment[{k}]"),
                    v,
                    Reason::NotFinite,
                ));
            }
            if v.abs() >= 0.5 {
                return Err(HbondError::invalid(
                    format!("strain_increment[{k}]"),
                    v,
                    Reason::OutOfRange("an increment must lie in (−0.5, 0.5)".into()),
                ));
            }
        }
        let s = self.evaluate(de, true);
        if s.iter().any(|x| !x.is_finite()) {
            self.trial_valid = false;
            return Err(HbondError::StageFailed {
                stage: "strain_increment".into(),
                step: self.label.1,
                strain: self.strain,
                reason: StageFailure::of_strain(&self.trial_strain()),
            });
        }
        self.commit();
        Ok(s)
    }

    /// The macro tangent `∂σ/∂ε` of the committed state (rows σ11, σ22, σ12;
    /// columns ε11, ε22, ε12): the operator the mixed-control Newton uses.
    pub fn tangent(&mut self) -> Matrix3 {
        if let Some(t) = self.tangent {
            return t;
        }
        let sums = self.sum_cells(false);
        let t = self.tangent_of(&sums, &self.strain, &self.stress);
        self.tangent = Some(t);
        t
    }

    /// Probe the response in `directions` directions of the (11, 22) plane
    /// with increments of magnitude `size`, each from a copy of the state,
    /// by the mixed-control driver ([`crate::driver::probe::probe`]). The
    /// model is unchanged.
    pub fn probe(
        &self,
        directions: usize,
        size: f64,
        control: crate::driver::probe::ProbeControl,
    ) -> Result<Vec<crate::driver::probe::Probe>> {
        crate::driver::probe::probe(self, directions, size, control)
    }

    /// The macroscopic record of the committed state.
    pub fn record(&self, stage: usize, step: usize, iterations: usize) -> StepRecord {
        let (mut total_w, mut active, mut sliding) = (0.0, 0.0, 0.0);
        let mut failed = [0.0; 3];
        let a = &self.state;
        for i in 0..a.len() {
            let w = self.orient.weight[i];
            total_w += w;
            if !a.collapsed[i] {
                active += w;
            }
            if a.c1[i].is_sliding() {
                sliding += w;
            }
            if let Some(m) = a.failed1[i] {
                failed[m.index()] += 4.0 * w;
            }
            if let Some(m) = a.failed2[i] {
                failed[m.index()] += 2.0 * w;
            }
        }
        for f in &mut failed {
            *f /= 6.0 * total_w;
        }
        let (s, e) = (self.stress, self.strain);
        let (q_error, p_error) = self.stress_error();
        let (q_replica_se, p_replica_se) = self.replica_error();
        StepRecord {
            stage,
            step,
            strain: e,
            stress: s,
            p: 0.5 * (s[0] + s[1]),
            q: s[0] - s[1],
            eps_v: e[0] + e[1],
            bond_failure_ratio: failed.iter().sum(),
            failed,
            active_fraction: active / total_w,
            sliding_fraction: sliding / total_w,
            iterations,
            cycle: 0,
            second_order_work: 0.0,
            q_error,
            p_error,
            q_replica_se,
            p_replica_se,
        }
    }

    /// The standard error `(s_q, s_p)` \[Pa\] of the committed `q` and `p`
    /// over the replica sets (docs/theory.md eq. (72a)): the spread of the
    /// `k` independent draws of the specimen, over `√k`. Zero without
    /// replicas (`fabric.cells_per_direction = 1`), at no cost then.
    pub fn replica_error(&self) -> (f64, f64) {
        if self.orient.replicas < 2 {
            return (0.0, 0.0);
        }
        crate::direction_error::replica_error(&self.replica_stress())
    }

    /// The estimated discretization error `(e_q, e_p)` \[Pa\] of the
    /// committed stress in the orientations: half the difference of the
    /// even and odd halves of the orientation rule (docs/theory.md §11,
    /// eqs. (62)–(63)).
    pub fn stress_error(&self) -> (f64, f64) {
        crate::direction_error::stress_error(
            &self.law,
            &self.orient,
            &self.orient.halves,
            &self.state,
            self.volume_at(&self.strain),
        )
    }

    /// Weight fraction of cells that carry stress.
    pub fn active_fraction(&self) -> f64 {
        let a = &self.state;
        let (mut t, mut w) = (0.0, 0.0);
        for i in 0..a.len() {
            t += self.orient.weight[i];
            if !a.collapsed[i] {
                w += self.orient.weight[i];
            }
        }
        w / t
    }

    /// Index of the orientation nearest to `deg` (taken modulo 180°).
    pub fn nearest_orientation(&self, deg: f64) -> usize {
        let n = self.orient.n;
        let x = deg.rem_euclid(180.0) / 180.0 * n as f64;
        (x.round() as usize) % n
    }

    /// The stress `[σ11, σ22, σ12]` \[Pa\] of each replica set alone
    /// (docs/theory.md §13.3; one entry without replicas), for a standard
    /// error over the replicas ([`crate::direction_error::replica_stress`]).
    pub fn replica_stress(&self) -> Vec<[f64; 3]> {
        crate::direction_error::replica_stress(
            &self.law,
            &self.orient,
            &self.state,
            self.volume_at(&self.strain),
        )
    }

    /// The drawn bonds of the cells, when they are drawn (docs/theory.md §13).
    pub fn draws(&self) -> Option<&Draws> {
        self.draws.as_deref()
    }

    /// The state of orientation `i` of the full set (its first replica).
    pub fn cell(&self, i: usize) -> CellView {
        self.cell_replica(i, 0)
    }

    /// The state of replica `r` of orientation `i`.
    ///
    /// # Panics
    /// If `r` is not below `fabric.cells_per_direction`.
    pub fn cell_replica(&self, i: usize, r: usize) -> CellView {
        assert!(
            r < self.orient.replicas,
            "replica {r} of {}",
            self.orient.replicas
        );
        let slot = self.orient.slot_of_replica(i, r);
        let c = self.state.get(slot);
        let (bonded1, bonded2, lim, rs2) = match &self.draws {
            Some(d) => (
                d.bonded1[slot],
                d.bonded2[slot],
                d.limits[slot],
                d.rs2[slot],
            ),
            None => (
                self.law.bonded,
                self.law.bonded,
                Limits::uniform(&self.law),
                self.law.rs,
            ),
        };
        let or0 = |b: bool, v: f64| if b { v } else { 0.0 };
        CellView {
            orientation_index: i,
            replica: r,
            bonded1,
            bonded2,
            rnc1: or0(bonded1, lim.rnc1),
            rnt1: or0(bonded1, lim.rnt1),
            rs1: or0(bonded1, lim.rs1),
            rnc2: or0(bonded2, lim.rnc2),
            rnt2: or0(bonded2, lim.rnt2),
            rs2: or0(bonded2, rs2),
            orientation_deg: self.orient.theta_deg(i),
            d1: c.d1,
            d2: c.d2,
            alpha_deg: c.alpha.to_degrees(),
            fn1: c.fn1,
            ft1: c.ft1,
            fn2: c.fn2,
            contact1: c.c1,
            contact2: c.c2,
            eps_n: (self.l0.0 - c.l1()) / self.l0.0,
            eps_t: (self.l0.1 - c.l2()) / self.l0.1,
            collapsed: c.collapsed,
            failed1: c.failed1,
            failed2: c.failed2,
        }
    }

    /// Every cell of the full set: each orientation, each of its replicas.
    pub fn cells(&self) -> Vec<CellView> {
        (0..self.orient.n)
            .flat_map(|i| (0..self.orient.replicas).map(move |r| (i, r)))
            .map(|(i, r)| self.cell_replica(i, r))
            .collect()
    }

    /// Number of cells whose contact is in `state` (simulated cells only).
    pub fn count_contacts(&self, contact: u8, state: ContactState) -> usize {
        let v = if contact == 1 {
            &self.state.c1
        } else {
            &self.state.c2
        };
        v.iter().filter(|s| **s == state).count()
    }
}

/// The parts of a model that a snapshot carries (`crate::snapshot`).
impl Model {
    /// The cached committed tangent and the failure label.
    pub(crate) fn snapshot_extra(&self) -> (Option<Matrix3>, (usize, usize)) {
        (self.tangent, self.label)
    }

    /// A model rebuilt from a snapshot's parts: validated as [`Model::new`]
    /// validates, then given the committed state. The trial is empty.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn restore(
        material: Material,
        fabric: Fabric,
        numerics: Numerics,
        mirror: bool,
        state: CellArrays,
        strain: [f64; 3],
        stress: [f64; 3],
        tangent: Option<Matrix3>,
        failures: Vec<FailureEvent>,
        label: (usize, usize),
        cell_updates: u64,
    ) -> Result<Model> {
        let mut m = Self::build(material, fabric, numerics, mirror)?;
        if m.orient.mirrored != mirror || state.len() != m.state.len() {
            return Err(HbondError::invalid(
                "cells",
                format!("{} cells", state.len()),
                Reason::Inconsistent(format!(
                    "the fabric has {} simulated orientations",
                    m.state.len()
                )),
            ));
        }
        m.trial = state.clone();
        m.state = state;
        m.strain = strain;
        m.stress = stress;
        m.tangent = tangent;
        m.failures = failures;
        m.label = label;
        m.cell_updates = cell_updates;
        Ok(m)
    }
}
