//! What a run reports: one [`StepRecord`] per step (a row of `history.csv`),
//! one [`FailureEvent`] per bond failure, and [`CellView`]s of single cells
//! (docs/theory.md §1, §4.4 and §7.5: eqs. (2), (10), (43)).

use crate::contact::{ContactState, FailureMode};
use serde::{Deserialize, Serialize};

/// The macroscopic state after one step (docs/theory.md §1 eq. (2), §7.5 eqs. (43)–(44)).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StepRecord {
    /// Index of the stage in the scene.
    pub stage: usize,
    /// Global step counter; 0 is the initial state.
    pub step: usize,
    /// Strain `[ε11, ε22, ε12]` (tensor components, compression positive).
    pub strain: [f64; 3],
    /// Stress `[σ11, σ22, σ12]` \[Pa\], compression positive.
    pub stress: [f64; 3],
    /// Mean stress `p = (σ11 + σ22)/2`.
    pub p: f64,
    /// Deviatoric stress `q = σ11 − σ22`.
    pub q: f64,
    /// Volumetric strain `εv = ε11 + ε22` (contraction positive).
    pub eps_v: f64,
    /// Bond failure ratio (paper eq. 13, docs/theory.md eq. (43)): weighted
    /// broken bonds over all bonds.
    pub bond_failure_ratio: f64,
    /// The ratio split by mode: compression, traction, shear.
    pub failed: [f64; 3],
    /// Weight fraction of the cells that are not collapsed.
    pub active_fraction: f64,
    /// Weight fraction of the cells whose contact 1 slides.
    pub sliding_fraction: f64,
    /// Newton iterations (cell-set evaluations) spent on this step.
    pub iterations: usize,
    /// The cycle of a cyclic stage (1, 2, …); 0 outside cyclic stages and
    /// for the initial state.
    #[serde(default)]
    pub cycle: usize,
    /// The normalised second-order work of the step, `Δσ:Δε / (|Δσ| |Δε|)`
    /// ([`crate::driver::second_order_work`]); 0 for the initial state and
    /// for a step without a change of strain or of stress.
    #[serde(default)]
    pub second_order_work: f64,
    /// The estimated discretization error of `q` in the orientations \[Pa\]
    /// (docs/theory.md §11, eq. (63)).
    #[serde(default)]
    pub q_error: f64,
    /// The estimated discretization error of `p` \[Pa\] (eq. (63)).
    #[serde(default)]
    pub p_error: f64,
    /// The standard error of `q` over the `k` replica sets \[Pa\]
    /// (docs/theory.md eq. (72a)); 0 without replicas.
    #[serde(default)]
    pub q_replica_se: f64,
    /// The standard error of `p` over the replica sets \[Pa\] (eq. (72a)).
    #[serde(default)]
    pub p_replica_se: f64,
}

/// One bond failure (docs/theory.md §4.4).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FailureEvent {
    /// Index of the stage in the scene.
    pub stage: usize,
    /// Global step in which it happened.
    pub step: usize,
    /// Orientation index `i` of the cell (`θ_i = iπ/N`).
    pub orientation_index: usize,
    /// Orientation `θ_i` \[deg\].
    pub orientation_deg: f64,
    /// The replica of the cell at its orientation (`fabric.cells_per_direction`,
    /// docs/theory.md §13.3); 0 without replicas.
    #[serde(default)]
    pub replica: usize,
    /// Contact 1 or 2.
    pub contact: u8,
    /// How the bond failed.
    pub mode: FailureMode,
    /// Macroscopic strain at the instant of failure, interpolated inside the step.
    pub strain: [f64; 3],
}

/// The state of one orientation, for `cells.csv` and the Python API.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CellView {
    /// Orientation index.
    pub orientation_index: usize,
    /// Replica `r` of the orientation (0 … `cells_per_direction − 1`).
    pub replica: usize,
    /// Whether bond 1 exists (docs/theory.md §13.2).
    pub bonded1: bool,
    /// Whether bond 2 exists.
    pub bonded2: bool,
    /// Drawn `Rnc` of bond 1 \[N\] (0 for a missing bond).
    pub rnc1: f64,
    /// Drawn `Rnt` of bond 1 \[N\].
    pub rnt1: f64,
    /// Drawn `Rs` of bond 1 \[N\].
    pub rs1: f64,
    /// Drawn `Rnc` of bond 2 \[N\].
    pub rnc2: f64,
    /// Drawn `Rnt` of bond 2 \[N\].
    pub rnt2: f64,
    /// Drawn `Rs` of bond 2 \[N\] (contact 2 carries no tangential force).
    pub rs2: f64,
    /// Orientation `θ` \[deg\].
    pub orientation_deg: f64,
    /// `d1` \[m\].
    pub d1: f64,
    /// `d2` \[m\].
    pub d2: f64,
    /// Opening angle \[deg\].
    pub alpha_deg: f64,
    /// `Fn1` \[N\].
    pub fn1: f64,
    /// `Ft1` \[N\].
    pub ft1: f64,
    /// `Fn2` \[N\].
    pub fn2: f64,
    /// State of contact 1.
    pub contact1: ContactState,
    /// State of contact 2.
    pub contact2: ContactState,
    /// Meso-strain `(l1_0 − l1)/l1_0` (docs/theory.md eq. (10)).
    pub eps_n: f64,
    /// Meso-strain `(l2_0 − l2)/l2_0` (docs/theory.md eq. (10)).
    pub eps_t: f64,
    /// Whether the cell is collapsed.
    pub collapsed: bool,
    /// Failure mode of bond 1, if failed.
    pub failed1: Option<FailureMode>,
    /// Failure mode of bond 2, if failed.
    pub failed2: Option<FailureMode>,
}
