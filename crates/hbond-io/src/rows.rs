//! One typed row per output file: [`HistoryRow`] (`history.csv`),
//! [`FailureRow`] (`failures.csv`), [`CellRow`] (`cells.csv`) and
//! [`ProbeRow`] (`probe.csv`, written by `hbond probe`).
//!
//! Each row type is declared once, by [`row!`](crate::rows), and that one
//! declaration gives its fields, its column list ([`Row::COLUMNS`], the
//! field names in order) and the kind of each column ([`Row::KINDS`]). The
//! CSV writer, the readers of `hbond plot` and the paper code (through
//! serde), and the Python column dicts (through [`Row::values`]) all use
//! it, so a column cannot be added to one of them and forgotten in another.
//!
//! Values are written in Rust's shortest round-trip `Display` form, so a
//! value read back is bit-identical to the one computed. A non-finite value
//! is refused with an error naming the file, the column, the step and the
//! cell. Reading a CSV whose failure mode or contact state is not one of
//! the known names is an error, never a default.

use crate::output::OutputError;
use hbond_core::driver::probe::{Probe, ProbeStatus};
use hbond_core::record::{CellView, FailureEvent, StepRecord};
use hbond_core::{ContactState, FailureMode};
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The kind of a column: how it is written and how it becomes an array.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// Text (a stage name, a mode, a contact state).
    Text,
    /// A whole number.
    Int,
    /// A float.
    Float,
    /// A boolean.
    Bool,
}

/// One value of a row.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Value<'a> {
    /// Text.
    Text(&'a str),
    /// A whole number.
    Int(u64),
    /// A float.
    Float(f64),
    /// A boolean.
    Bool(bool),
}

impl Value<'_> {
    /// The CSV field: floats in their shortest round-trip form.
    pub fn to_field(self) -> String {
        match self {
            Value::Text(s) => s.to_string(),
            Value::Int(i) => i.to_string(),
            Value::Float(x) => x.to_string(),
            Value::Bool(b) => b.to_string(),
        }
    }
}

/// A field type of a row.
pub trait Column {
    /// Its kind.
    const KIND: Kind;
    /// Whether a float value must be finite (an infinite [`Limit`] may be
    /// written).
    const FINITE: bool = true;
    /// Its value.
    fn value(&self) -> Value<'_>;
}

impl Column for f64 {
    const KIND: Kind = Kind::Float;
    fn value(&self) -> Value<'_> {
        Value::Float(*self)
    }
}

impl Column for usize {
    const KIND: Kind = Kind::Int;
    fn value(&self) -> Value<'_> {
        Value::Int(*self as u64)
    }
}

impl Column for u8 {
    const KIND: Kind = Kind::Int;
    fn value(&self) -> Value<'_> {
        Value::Int(u64::from(*self))
    }
}

/// A bond strength \[N\] in a row: `inf` for a bond that never fails in
/// that mode, which a CSV writes as `inf` and reads back.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(transparent)]
pub struct Limit(pub f64);

impl Column for Limit {
    const KIND: Kind = Kind::Float;
    const FINITE: bool = false;
    fn value(&self) -> Value<'_> {
        Value::Float(self.0)
    }
}

impl Column for bool {
    const KIND: Kind = Kind::Bool;
    fn value(&self) -> Value<'_> {
        Value::Bool(*self)
    }
}

impl Column for String {
    const KIND: Kind = Kind::Text;
    fn value(&self) -> Value<'_> {
        Value::Text(self)
    }
}

impl Column for FailureMode {
    const KIND: Kind = Kind::Text;
    fn value(&self) -> Value<'_> {
        Value::Text(self.as_str())
    }
}

impl Column for ProbeStatus {
    const KIND: Kind = Kind::Text;
    fn value(&self) -> Value<'_> {
        Value::Text(self.as_str())
    }
}

impl Column for ContactLabel {
    const KIND: Kind = Kind::Text;
    fn value(&self) -> Value<'_> {
        Value::Text(self.as_str())
    }
}

/// A row of an output file.
pub trait Row: Serialize + DeserializeOwned + Clone {
    /// The file, e.g. `history.csv`.
    const FILE: &'static str;
    /// The columns, in order: the field names.
    const COLUMNS: &'static [&'static str];
    /// The kind of each column.
    const KINDS: &'static [Kind];
    /// Whether each column's floats must be finite.
    const FINITE: &'static [bool];
    /// The values, in the order of [`Row::COLUMNS`].
    fn values(&self) -> Vec<Value<'_>>;
    /// The global step of the row, for error messages.
    fn step(&self) -> usize;
    /// The cell orientation \[deg\] of the row, for error messages.
    fn orientation(&self) -> Option<f64> {
        None
    }

    /// The CSV record, refusing a non-finite value.
    fn record(&self) -> Result<Vec<String>, OutputError> {
        let values = self.values();
        let mut out = Vec::with_capacity(values.len());
        for (k, v) in values.into_iter().enumerate() {
            if let Value::Float(x) = v {
                if !x.is_finite() && (Self::FINITE[k] || x.is_nan() || x < 0.0) {
                    return Err(OutputError::NonFinite {
                        file: Self::FILE,
                        column: Self::COLUMNS[k],
                        step: self.step(),
                        cell: self.orientation(),
                        value: x,
                    });
                }
            }
            out.push(v.to_field());
        }
        Ok(out)
    }
}

/// Declare a row type: the struct, its serde derives, and its [`Row`]
/// implementation (file, columns, kinds and values) from the one field list.
/// A row has a `step` field, unless it is declared `without step` (a probe
/// row, which belongs to no step of a run).
macro_rules! row {
    (@step $s:ident) => { $s.step };
    (@step $s:ident step) => { 0 };
    (
        $(#[$meta:meta])*
        pub struct $name:ident in $file:literal $(, located by $orient:ident)? $(, without $nostep:ident)? {
            $( $(#[$fmeta:meta])* pub $field:ident : $ty:ty, )*
        }
    ) => {
        $(#[$meta])*
        #[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
        #[serde(deny_unknown_fields)]
        pub struct $name {
            $( $(#[$fmeta])* pub $field: $ty, )*
        }

        impl Row for $name {
            const FILE: &'static str = $file;
            const COLUMNS: &'static [&'static str] = &[$( stringify!($field) ),*];
            const KINDS: &'static [Kind] = &[$( <$ty as Column>::KIND ),*];
            const FINITE: &'static [bool] = &[$( <$ty as Column>::FINITE ),*];
            fn values(&self) -> Vec<Value<'_>> {
                vec![$( Column::value(&self.$field) ),*]
            }
            fn step(&self) -> usize {
                row!(@step self $($nostep)?)
            }
            $(fn orientation(&self) -> Option<f64> {
                Some(self.$orient)
            })?
        }
    };
}

row! {
    /// A row of `history.csv`: the macroscopic state after one output step
    /// (docs/theory.md §7).
    pub struct HistoryRow in "history.csv" {
        /// The stage's name.
        pub stage: String,
        /// Global step counter; 0 is the initial state.
        pub step: usize,
        /// The cycle of a cyclic stage (1, 2, …); 0 outside cyclic stages.
        pub cycle: usize,
        /// Axial strain ε11 (compression positive).
        pub eps11: f64,
        /// Lateral strain ε22.
        pub eps22: f64,
        /// Tensor shear strain ε12.
        pub eps12: f64,
        /// ε11 measured from the start of the row's own stage (for a
        /// loading stage after a consolidation: from the end of the
        /// consolidation, as the paper measures it).
        pub eps11_stage: f64,
        /// Axial stress σ11 \[Pa\].
        pub sig11: f64,
        /// Lateral stress σ22 \[Pa\].
        pub sig22: f64,
        /// Shear stress σ12 \[Pa\].
        pub sig12: f64,
        /// Mean stress `p = (σ11 + σ22)/2` \[Pa\].
        pub p: f64,
        /// Deviatoric stress `q = σ11 − σ22` \[Pa\].
        pub q: f64,
        /// The estimated discretization error of `q` in the orientations
        /// \[Pa\]: half the difference of the even and odd halves of the
        /// orientation rule (docs/theory.md §11, eq. (63)).
        pub q_error: f64,
        /// The estimated discretization error of `p` \[Pa\] (eq. (63)).
        pub p_error: f64,
        /// False where `q_error` is likely to understate the error: it
        /// has dipped below 0.3 of its largest value over the last 20
        /// steps of the stage, as the two halves cross (docs/theory.md
        /// §11, eq. (63a)).
        pub q_error_reliable: bool,
        /// The standard error of `q` over the `k` replica sets \[Pa\]
        /// (`fabric.cells_per_direction`, docs/theory.md eq. (72a)); 0
        /// without replicas.
        pub q_replica_se: f64,
        /// The standard error of `p` over the replica sets \[Pa\].
        pub p_replica_se: f64,
        /// Volumetric strain `εv = ε11 + ε22` (contraction positive).
        pub eps_v: f64,
        /// Weighted broken bonds over all bonds (paper eq. 13).
        pub bond_failure_ratio: f64,
        /// The part of the ratio failed in compression.
        pub failed_compression: f64,
        /// The part failed in traction.
        pub failed_traction: f64,
        /// The part failed in shear.
        pub failed_shear: f64,
        /// Weight fraction of the cells that are not collapsed.
        pub active_fraction: f64,
        /// Weight fraction of the cells whose contact 1 slides.
        pub sliding_fraction: f64,
        /// The normalised second-order work of the step, `Δσ:Δε / (|Δσ|
        /// |Δε|)` (tensor contraction, shear counted twice); 0 for the
        /// initial state and a step without a change of strain or stress.
        pub second_order_work: f64,
        /// Newton iterations (cell-set evaluations) of the step.
        pub iterations: usize,
    }
}

row! {
    /// A row of `failures.csv`: one bond failure.
    pub struct FailureRow in "failures.csv", located by orientation_deg {
        /// The stage's name.
        pub stage: String,
        /// Global step in which it happened.
        pub step: usize,
        /// Orientation θ of the cell \[deg\].
        pub orientation_deg: f64,
        /// The cell's replica at its orientation (`fabric.cells_per_direction`);
        /// 0 without replicas.
        pub replica: usize,
        /// 1 (the four inclined contacts) or 2 (the two axial contacts).
        pub contact: u8,
        /// How the bond failed.
        pub mode: FailureMode,
        /// ε11 at the instant of failure, interpolated inside the step.
        pub eps11: f64,
        /// ε22 at the instant of failure.
        pub eps22: f64,
        /// ε12 at the instant of failure.
        pub eps12: f64,
    }
}

row! {
    /// A row of `cells.csv`: one tracked cell at one output step.
    pub struct CellRow in "cells.csv", located by orientation_deg {
        /// The stage's name.
        pub stage: String,
        /// Global step.
        pub step: usize,
        /// The cell's actual orientation θ \[deg\].
        pub orientation_deg: f64,
        /// The replica of the orientation (0 … `cells_per_direction − 1`).
        pub replica: usize,
        /// Branch length of contact 1 \[m\].
        pub d1: f64,
        /// Branch length of contact 2 \[m\].
        pub d2: f64,
        /// Opening angle α \[deg\].
        pub alpha_deg: f64,
        /// Normal force of contact 1 \[N\].
        pub fn1: f64,
        /// Tangential force of contact 1 \[N\].
        pub ft1: f64,
        /// Normal force of contact 2 \[N\].
        pub fn2: f64,
        /// State of contact 1.
        pub contact1: ContactLabel,
        /// State of contact 2.
        pub contact2: ContactLabel,
        /// Meso-strain `(l1_0 − l1)/l1_0`.
        pub eps_n: f64,
        /// Meso-strain `(l2_0 − l2)/l2_0`.
        pub eps_t: f64,
        /// Whether the cell has collapsed.
        pub collapsed: bool,
        /// Whether bond 1 exists (docs/theory.md §13.2).
        pub bonded1: bool,
        /// Whether bond 2 exists.
        pub bonded2: bool,
        /// Drawn `Rnc` of bond 1 \[N\] (0 for a missing bond, `inf` for
        /// a bond that never fails this way).
        pub rnc1: Limit,
        /// Drawn `Rnt` of bond 1 \[N\].
        pub rnt1: Limit,
        /// Drawn `Rs` of bond 1 \[N\].
        pub rs1: Limit,
        /// Drawn `Rnc` of bond 2 \[N\].
        pub rnc2: Limit,
        /// Drawn `Rnt` of bond 2 \[N\].
        pub rnt2: Limit,
        /// Drawn `Rs` of bond 2 \[N\] (contact 2 carries no tangential force).
        pub rs2: Limit,
    }
}

row! {
    /// A row of `probe.csv`: the response of a state to one probe
    /// direction ([`hbond_core::driver::probe`]).
    pub struct ProbeRow in "probe.csv", without step {
        /// The direction ψ in the (11, 22) plane \[deg\], from axis 11.
        pub angle_deg: f64,
        /// Strain increment dε11.
        pub de11: f64,
        /// Strain increment dε22.
        pub de22: f64,
        /// Strain increment dε12.
        pub de12: f64,
        /// Stress increment dσ11 \[Pa\].
        pub ds11: f64,
        /// Stress increment dσ22 \[Pa\].
        pub ds22: f64,
        /// Stress increment dσ12 \[Pa\].
        pub ds12: f64,
        /// The normalised second-order work `dσ:dε / (|dσ| |dε|)`.
        pub w2: f64,
        /// False when the increment could not be held; the increments and
        /// `w2` are then 0, and `status` says why.
        pub ok: bool,
        /// `held`; or why not: `unreachable` (no strain increment gives
        /// that stress direction: the state cannot be controlled in it),
        /// `jump` (the stress direction lies in a jump of the response),
        /// `unsolved` ([`hbond_core::driver::probe::ProbeStatus`]).
        pub status: ProbeStatus,
        /// Bond failures the probe triggered.
        pub failures: usize,
        /// True when the response is the incremental one (no bond failed,
        /// no cell collapsed or re-formed, a stress probe's strain within
        /// twice its incremental bound); false: take a smaller probe.
        pub incremental: bool,
    }
}

impl ProbeRow {
    /// The row of one probe direction.
    pub fn new(p: &Probe) -> Self {
        ProbeRow {
            angle_deg: p.angle_deg,
            de11: p.strain[0],
            de22: p.strain[1],
            de12: p.strain[2],
            ds11: p.stress[0],
            ds22: p.stress[1],
            ds12: p.stress[2],
            w2: p.second_order_work,
            ok: p.ok,
            status: p.status,
            failures: p.failures,
            incremental: p.incremental,
        }
    }
}

impl HistoryRow {
    /// The row of a step record in the stage named `stage`, which started
    /// at the axial strain `stage_origin`.
    pub fn new(stage: &str, r: &StepRecord, stage_origin: f64) -> Self {
        HistoryRow {
            stage: stage.to_string(),
            step: r.step,
            cycle: r.cycle,
            eps11: r.strain[0],
            eps22: r.strain[1],
            eps12: r.strain[2],
            eps11_stage: r.strain[0] - stage_origin,
            sig11: r.stress[0],
            sig22: r.stress[1],
            sig12: r.stress[2],
            p: r.p,
            q: r.q,
            q_error: r.q_error,
            p_error: r.p_error,
            q_error_reliable: true,
            q_replica_se: r.q_replica_se,
            p_replica_se: r.p_replica_se,
            eps_v: r.eps_v,
            bond_failure_ratio: r.bond_failure_ratio,
            failed_compression: r.failed[0],
            failed_traction: r.failed[1],
            failed_shear: r.failed[2],
            active_fraction: r.active_fraction,
            sliding_fraction: r.sliding_fraction,
            second_order_work: r.second_order_work,
            iterations: r.iterations,
        }
    }

    /// The strain `[ε11, ε22, ε12]`.
    pub fn strain(&self) -> [f64; 3] {
        [self.eps11, self.eps22, self.eps12]
    }

    /// The stress `[σ11, σ22, σ12]` \[Pa\].
    pub fn stress(&self) -> [f64; 3] {
        [self.sig11, self.sig22, self.sig12]
    }

    /// The failure ratio of `mode`.
    pub fn failed(&self, mode: FailureMode) -> f64 {
        match mode {
            FailureMode::Compression => self.failed_compression,
            FailureMode::Traction => self.failed_traction,
            FailureMode::Shear => self.failed_shear,
        }
    }
}

impl FailureRow {
    /// The row of a failure event in the stage named `stage`.
    pub fn new(stage: &str, f: &FailureEvent) -> Self {
        FailureRow {
            stage: stage.to_string(),
            step: f.step,
            orientation_deg: f.orientation_deg,
            replica: f.replica,
            contact: f.contact,
            mode: f.mode,
            eps11: f.strain[0],
            eps22: f.strain[1],
            eps12: f.strain[2],
        }
    }
}

impl CellRow {
    /// The row of a cell at global step `step` of the stage named `stage`.
    pub fn new(stage: &str, step: usize, c: &CellView) -> Self {
        CellRow {
            stage: stage.to_string(),
            step,
            orientation_deg: c.orientation_deg,
            replica: c.replica,
            d1: c.d1,
            d2: c.d2,
            alpha_deg: c.alpha_deg,
            fn1: c.fn1,
            ft1: c.ft1,
            fn2: c.fn2,
            contact1: c.contact1.into(),
            contact2: c.contact2.into(),
            eps_n: c.eps_n,
            eps_t: c.eps_t,
            collapsed: c.collapsed,
            bonded1: c.bonded1,
            bonded2: c.bonded2,
            rnc1: Limit(c.rnc1),
            rnt1: Limit(c.rnt1),
            rs1: Limit(c.rs1),
            rnc2: Limit(c.rnc2),
            rnt2: Limit(c.rnt2),
            rs2: Limit(c.rs2),
        }
    }
}

/// The state of a contact as `cells.csv` names it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ContactLabel {
    /// An intact bond.
    Bonded,
    /// A broken (or never bonded) contact that sticks.
    Broken,
    /// A broken contact sliding at the Coulomb limit.
    Sliding,
    /// No contact.
    Open,
}

impl ContactLabel {
    /// `bonded`, `broken`, `sliding` or `open`.
    pub fn as_str(self) -> &'static str {
        match self {
            ContactLabel::Bonded => "bonded",
            ContactLabel::Broken => "broken",
            ContactLabel::Sliding => "sliding",
            ContactLabel::Open => "open",
        }
    }
}

impl From<ContactState> for ContactLabel {
    fn from(s: ContactState) -> Self {
        match s {
            ContactState::Bonded => ContactLabel::Bonded,
            ContactState::Open => ContactLabel::Open,
            s if s.is_sliding() => ContactLabel::Sliding,
            ContactState::Broken(_) => ContactLabel::Broken,
        }
    }
}

/// A CSV file could not be read.
#[derive(Debug, thiserror::Error)]
#[error("cannot read {}: {message}", path.display())]
pub struct ReadError {
    /// The file.
    pub path: std::path::PathBuf,
    /// Why (a missing file, a row that does not parse, an unknown mode).
    pub message: String,
}

/// Read every row of an output file.
pub fn read<R: Row>(path: &Path) -> Result<Vec<R>, ReadError> {
    let err = |message: String| ReadError {
        path: path.to_path_buf(),
        message,
    };
    let mut r = csv::Reader::from_path(path).map_err(|e| err(e.to_string()))?;
    let header = r.headers().map_err(|e| err(e.to_string()))?;
    if header.iter().ne(R::COLUMNS.iter().copied()) {
        return Err(err(format!(
            "the columns are {:?}, expected {:?}",
            header.iter().collect::<Vec<_>>(),
            R::COLUMNS
        )));
    }
    r.deserialize()
        .map(|row| row.map_err(|e| err(e.to_string())))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn columns_are_the_field_names_in_order() {
        assert_eq!(
            FailureRow::COLUMNS,
            [
                "stage",
                "step",
                "orientation_deg",
                "replica",
                "contact",
                "mode",
                "eps11",
                "eps22",
                "eps12"
            ]
        );
        assert_eq!(HistoryRow::COLUMNS.len(), HistoryRow::KINDS.len());
        assert_eq!(CellRow::KINDS[10], Kind::Text);
        let tail = &CellRow::COLUMNS[CellRow::COLUMNS.len() - 8..];
        assert_eq!(
            tail,
            ["bonded1", "bonded2", "rnc1", "rnt1", "rs1", "rnc2", "rnt2", "rs2"]
        );
        assert_eq!(CellRow::COLUMNS[3], "replica");
    }

    /// An unbreakable bond's strength is written as `inf` and read back;
    /// a NaN strength, or any non-finite force, is still refused.
    #[test]
    fn an_infinite_strength_is_written_and_a_nan_refused() {
        let m = hbond_core::Model::new(
            hbond_core::params::Material::default(),
            hbond_core::params::Fabric {
                directions: 4,
                ..Default::default()
            },
            hbond_core::params::Numerics::default(),
        )
        .unwrap();
        let mut row = CellRow::new("s", 0, &m.cell(0));
        row.rs2 = Limit(f64::INFINITY);
        let rec = row.record().unwrap();
        assert_eq!(rec[CellRow::COLUMNS.len() - 1], "inf");
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("cells.csv");
        let text = format!("{}\n{}\n", CellRow::COLUMNS.join(","), rec.join(","));
        std::fs::write(&p, text).unwrap();
        let back = read::<CellRow>(&p).unwrap();
        assert_eq!(back, vec![row.clone()]);
        row.rnc1 = Limit(f64::NAN);
        assert!(row.record().is_err());
        row.rnc1 = Limit(1.0);
        row.fn1 = f64::INFINITY;
        assert!(row.record().is_err());
    }

    #[test]
    fn an_unknown_mode_is_an_error() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("failures.csv");
        std::fs::write(
            &p,
            "stage,step,orientation_deg,replica,contact,mode,eps11,eps22,eps12\ns,1,0,0,1,bending,0,0,0\n",
        )
        .unwrap();
        let e = read::<FailureRow>(&p).unwrap_err();
        assert!(e.message.contains("bending"), "{e}");
    }

    #[test]
    fn a_row_round_trips_bit_for_bit() {
        let row = FailureRow {
            stage: "shear".into(),
            step: 3,
            orientation_deg: 0.1 + 0.2,
            replica: 7,
            contact: 2,
            mode: FailureMode::Shear,
            eps11: 1e-300,
            eps22: -1.0 / 3.0,
            eps12: 1e20,
        };
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("failures.csv");
        let mut w = csv::Writer::from_path(&p).unwrap();
        w.write_record(FailureRow::COLUMNS).unwrap();
        w.write_record(row.record().unwrap()).unwrap();
        drop(w);
        assert_eq!(read::<FailureRow>(&p).unwrap(), vec![row]);
    }

    #[test]
    fn a_non_finite_value_is_refused_with_its_column() {
        let mut row = FailureRow::new(
            "s",
            &FailureEvent {
                stage: 0,
                step: 7,
                orientation_index: 0,
                orientation_deg: 30.0,
                replica: 0,
                contact: 1,
                mode: FailureMode::Traction,
                strain: [0.0; 3],
            },
        );
        row.eps22 = f64::NAN;
        let e = row.record().unwrap_err().to_string();
        assert!(e.contains("eps22") && e.contains("step 7"), "{e}");
    }
}
