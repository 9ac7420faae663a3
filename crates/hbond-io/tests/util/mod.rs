//! Shared by the test modules of hbond-io: a temporary directory
//! ([`Sandbox`]), scene builders, and the invariant checker of the tests of
//! hbond-core.

use hbond_core::params::*;
use hbond_io::scene::{self, Scene};
use std::path::{Path, PathBuf};

/// The invariant checker and the checked runs of the tests of hbond-core:
/// one checker for the runs of both crates. Only the checked run is used
/// here.
#[allow(dead_code)]
#[path = "../../../hbond-core/tests/util/invariants.rs"]
mod invariants;

pub use invariants::run_ok;

/// A fresh temporary directory, removed with its contents when dropped.
pub struct Sandbox {
    dir: tempfile::TempDir,
}

impl Sandbox {
    pub fn new() -> Self {
        Sandbox {
            dir: tempfile::tempdir().expect("a temporary directory"),
        }
    }

    pub fn path(&self) -> &Path {
        self.dir.path()
    }

    /// A path inside the sandbox (which need not exist).
    pub fn join(&self, rel: &str) -> PathBuf {
        self.path().join(rel)
    }
}

/// The scene of a YAML text, which must be valid.
pub fn scene(yaml: &str) -> Scene {
    scene::from_str(yaml).unwrap_or_else(|e| panic!("an invalid scene: {e}\n{yaml}"))
}

/// A fabric with `n` orientations, every value written out (`α0 = 40°`)
/// so that the tests do not follow the defaults.
pub fn fabric(n: usize) -> Fabric {
    Fabric {
        directions: n,
        opening_angle_deg: 40.0,
        ..Fabric::default()
    }
}

/// An isotropic stage to `pressure` in `steps` steps.
pub fn iso(pressure: f64, steps: usize) -> Stage {
    Stage::Isotropic {
        name: None,
        steps,
        pressure,
    }
}
