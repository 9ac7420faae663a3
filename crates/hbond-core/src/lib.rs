//! # hbond-core: the H-bond model of cemented granular materials
//!
//! A granular assembly is a statistical set of hexagonal cells of six
//! grains, one per orientation (Liu, Nicot, Wautier & Darve, *Multiscale
//! investigation of bonded granular materials: the H-bond model*). Bonds
//! between grains fail in compression, traction or shear; a broken contact
//! becomes frictional, and an opened contact makes its cell vanish. The
//! macroscopic stress is the homogenized sum of the cells' stresses.
//!
//! The formulation is `docs/theory.md`; module docs cite its sections and
//! equations:
//!
//! - [`params`]: validated parameters and loading stages (§9.3; every
//!   option and its default, §10);
//! - [`contact`]: contact states, failure modes and the contact law
//!   (§3–4, eqs. (11)–(21));
//! - [`kernel`]: the one-cell kernel: a cell's state, its 3×3 system,
//!   its bond limits and event stepping (§2, §5–6, §9.1, eqs. (4)–(9),
//!   (22)–(35), (39), (49));
//! - `cell_arrays` (private; [`CellArrays`]): the structure-of-arrays store
//!   of the cells and their chunked, parallel update (§2.2, §7.3, §9.7,
//!   §10.13, eqs. (6)–(8), (40), (59));
//! - [`fabric`]: orientations, weights and volumes (§7.1–7.2, §8,
//!   eqs. (36)–(38), (45)–(48));
//! - [`model`]: the material point, homogenization and the macro tangent
//!   (§7.4–7.5, §9.7, eqs. (41)–(43), (57)–(58));
//! - [`driver`]: stages, mixed control and Newton (§9.3–9.6, eqs. (50)–(57));
//! - [`record`]: histories, failure events and cell views (§1, §4.4, §7.5,
//!   eqs. (2), (10), (43));
//! - [`points`]: batched material points for a finite-element code, with
//!   the consistent tangent (§9.7, eqs. (7)–(8), (49), (58)–(59));
//! - [`draws`]: the per-cell draws of the bond strengths, partial
//!   cementation and replicas (§13, eqs. (67)–(72));
//! - [`direction_error`]: the estimate of the error of the orientation
//!   integral, by its two interleaved halves (§7.6, eqs. (62)–(64));
//! - [`contract`]: the MGIS contract that [`Model`] and [`Points`] share;
//! - [`snapshot`]: [`Model`] and [`Points`] to bytes and back.
//!
//! The crate has no I/O: results reach the caller through an
//! [`driver::Observer`].
//!
//! ```
//! use hbond_core::{driver::{self, Recorder}, params::*, Model};
//!
//! let stages = vec![
//!     Stage::Isotropic { name: None, steps: 20, pressure: 1.0e5 },
//!     Stage::Biaxial { name: None, steps: 200, lateral_stress: 1.0e5, axial_strain: 0.02 },
//! ];
//! let fabric = Fabric { directions: 90, ..Fabric::default() };
//! let mut model = Model::for_stages(Material::default(), fabric, Numerics::default(), &stages)?;
//! let mut rec = Recorder::default();
//! driver::run(&mut model, &stages, &mut rec)?;
//! let last = rec.history.last().unwrap();
//! assert!((last.stress[1] - 1.0e5).abs() < 1e-2);          // σ22 held
//! assert!(!model.failures().is_empty());                    // bonds broke
//! println!("q = {:.0} Pa after {} failures", last.q, model.failures().len());
//! # Ok::<(), hbond_core::HbondError>(())
//! ```

#![warn(missing_docs)]

mod cell_arrays;
pub mod contact;
pub mod contract;
pub mod direction_error;
pub mod draws;
pub mod driver;
pub mod error;
pub mod fabric;
pub mod kernel;
pub mod model;
mod num;
pub mod params;
pub mod points;
pub mod record;
pub mod snapshot;

pub use cell_arrays::CellArrays;
pub use contact::{ContactState, FailureMode, Slip};
pub use contract::Integrator;
pub use error::{HbondError, Result};
pub use model::Model;
pub use points::{FailureKind, Integration, JumpEdge, PointFailure, Points};
pub use snapshot::SnapshotError;
