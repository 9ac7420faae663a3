//! Build a model in code, drive the paper's bonded biaxial test, and read the
//! stress and the failure log.
//!
//! Run with `cargo run --release -p hbond-core --example biaxial`.

use hbond_core::driver::{self, Recorder};
use hbond_core::params::{Fabric, Material, Numerics, Stage};
use hbond_core::{FailureMode, Model};

fn main() -> Result<(), hbond_core::HbondError> {
    let stages = vec![
        Stage::Isotropic {
            name: Some("consolidation".into()),
            steps: 100,
            pressure: 1.0e5,
        },
        Stage::Biaxial {
            name: Some("shear".into()),
            steps: 1000,
            lateral_stress: 1.0e5,
            axial_strain: 0.10,
        },
    ];
    let mut model = Model::for_stages(
        Material::default(),
        Fabric::default(),
        Numerics::default(),
        &stages,
    )?;
    let mut rec = Recorder::default();
    let t = std::time::Instant::now();
    let stats = driver::run(&mut model, &stages, &mut rec)?;
    let wall = t.elapsed();

    let peak = rec
        .history
        .iter()
        .max_by(|a, b| a.q.total_cmp(&b.q))
        .expect("a history");
    println!(
        "peak q = {:.4e} Pa at eps11 = {:.4}%",
        peak.q,
        100.0 * peak.strain[0]
    );
    let last = rec.history.last().expect("a history");
    println!(
        "final: eps11 = {:.4}%, q = {:.4e} Pa, eps_v = {:.4}%, active = {:.3}",
        100.0 * last.strain[0],
        last.q,
        100.0 * last.eps_v,
        last.active_fraction
    );
    for mode in FailureMode::ALL {
        let n = model.failures().iter().filter(|f| f.mode == mode).count();
        let first = model.failures().iter().find(|f| f.mode == mode);
        match first {
            Some(f) => println!(
                "{:>12}: {n:5} failures, first at eps11 = {:.4}% (theta = {:.1} deg, contact {})",
                mode.as_str(),
                100.0 * f.strain[0],
                f.orientation_deg,
                f.contact
            ),
            None => println!("{:>12}: none", mode.as_str()),
        }
    }
    println!(
        "{} cell updates; {} steps in {:.1} ms; Newton: mean {:.2}, max {} evaluations per controlled step; {} cuts, {} relaxations",
        model.cell_updates(),
        stats.steps,
        wall.as_secs_f64() * 1e3,
        stats.mean_iterations(),
        stats.max_iterations,
        stats.cuts,
        stats.relaxations
    );
    Ok(())
}
