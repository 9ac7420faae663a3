//! The kernel's speed in one process, for side-by-side comparisons of two
//! builds (criterion's `cargo bench -p hbond-core` gives the figures; this
//! command is for pairing two binaries run in turn on a noisy machine).
//!
//! `cargo run --release -p hbond-core --example kernel_speed [REPEATS [POINTS]]`
//!
//! It builds the mixed batch of `benches/points.rs` (1,024 points × 90
//! directions: bonded, sliding, broken and collapsed cells) and the bonded
//! biaxial state of `benches/model.rs` (360 directions), then prints, for
//! each measure, the best of `REPEATS` timings in cell updates per second,
//! and the batch with the tangent on 2 threads over 1 (each batch built and
//! timed alone, the best timings a few seconds apart: the machine's drift
//! between criterion's separate measurements does not enter the ratio).
//! With fewer `POINTS` (spread over the same paths), it suits
//! `valgrind --tool=callgrind --collect-atstart=no
//! --toggle-collect='kernel_speed::measure*'`, whose instruction counts
//! per measure are repeatable where timings are not.

use hbond_core::driver::{self, Recorder};
use hbond_core::params::*;
use hbond_core::{Model, Points};
use std::hint::black_box;
use std::time::Instant;

const DIRECTIONS: usize = 90;

fn increment(i: usize, points: usize) -> [f64; 3] {
    let x = i as f64 / points as f64;
    [
        1.0e-4 * (0.6 + 0.8 * x),
        -3.0e-5 - 4.0e-5 * x,
        2.0e-5 * (x - 0.5),
    ]
}

fn numerics(threads: usize) -> Numerics {
    Numerics {
        threads,
        ..Numerics::default()
    }
}

fn mixed_points(points: usize, threads: usize) -> Points {
    let fabric = Fabric {
        directions: DIRECTIONS,
        ..Fabric::default()
    };
    let mut m = Model::new(Material::default(), fabric, numerics(threads)).unwrap();
    let iso = [Stage::Isotropic {
        name: None,
        steps: 20,
        pressure: 1.0e5,
    }];
    driver::run(&mut m, &iso, &mut Recorder::default()).unwrap();
    let mut p = Points::from_model(&m, points).unwrap();
    let f: Vec<f64> = (0..points)
        .map(|i| 0.8 + 0.4 * ((i * 7919) % points) as f64 / points as f64)
        .collect();
    p.set_strength_factors(&f).unwrap();
    let de: Vec<[f64; 3]> = (0..points).map(|i| increment(i, points)).collect();
    for _ in 0..120 {
        p.integrate(&de, false).unwrap();
        p.update();
    }
    p
}

fn biaxial_model(directions: usize) -> Model {
    let stages = vec![
        Stage::Isotropic {
            name: None,
            steps: 100,
            pressure: 1.0e5,
        },
        Stage::Biaxial {
            name: None,
            steps: 150,
            lateral_stress: 1.0e5,
            axial_strain: 0.015,
        },
    ];
    let fabric = Fabric {
        directions,
        ..Fabric::default()
    };
    let n = Numerics {
        symmetry: Symmetry::Off,
        ..numerics(1)
    };
    let mut m = Model::for_stages(Material::default(), fabric, n, &stages).unwrap();
    driver::run(&mut m, &stages, &mut Recorder::default()).unwrap();
    m
}

/// The best of `repeats` timings of `f`, each of `inner` calls, in cell
/// updates per second.
fn rate(repeats: usize, inner: usize, cells: usize, mut f: impl FnMut()) -> f64 {
    let mut best = f64::INFINITY;
    for _ in 0..repeats {
        let t = Instant::now();
        for _ in 0..inner {
            f();
        }
        best = best.min(t.elapsed().as_secs_f64());
    }
    (inner * cells) as f64 / best
}

#[inline(never)]
fn measure_tangent(repeats: usize, p: &mut Points, de: &[[f64; 3]]) -> f64 {
    let cells = p.len() * p.cells_per_point();
    rate(repeats, 2, cells, || {
        black_box(p.integrate(black_box(de), true).unwrap().stress[0]);
    })
}

#[inline(never)]
fn measure_stress(repeats: usize, p: &mut Points, de: &[[f64; 3]]) -> f64 {
    let cells = p.len() * p.cells_per_point();
    rate(repeats, 2, cells, || {
        black_box(p.integrate(black_box(de), false).unwrap().stress[0]);
    })
}

#[inline(never)]
fn measure_evaluate(repeats: usize, m: &mut Model) -> f64 {
    let d = [1e-4, -4e-5, 0.0];
    rate(repeats, 200, m.cell_arrays().len(), || {
        black_box(m.evaluate(black_box(d), false));
    })
}

fn main() {
    let arg = |k: usize, default: usize| {
        std::env::args()
            .nth(k)
            .map(|a| a.parse().expect("REPEATS and POINTS: whole numbers"))
            .unwrap_or(default)
    };
    let (repeats, points) = (arg(1, 10), arg(2, 1024));
    let mut p = mixed_points(points, 1);
    let de: Vec<[f64; 3]> = (0..points).map(|i| increment(i, points)).collect();
    let tangent = measure_tangent(repeats, &mut p, &de);
    let stress = measure_stress(repeats, &mut p, &de);
    drop(p);
    // The same batch on 2 threads, built after the first is dropped (one
    // batch in memory at a time, as in the criterion benchmark).
    let mut p = mixed_points(points, 2);
    let tangent_2 = measure_tangent(repeats, &mut p, &de);
    drop(p);
    let mut m = biaxial_model(360);
    let evaluate = measure_evaluate(repeats, &mut m);
    println!("points_tangent {:.3} M/s", tangent / 1e6);
    println!("points_stress_only {:.3} M/s", stress / 1e6);
    println!("points_tangent_2_threads {:.3} M/s", tangent_2 / 1e6);
    println!("2_threads_over_1 {:.3}", tangent_2 / tangent);
    println!("model_evaluate_360 {:.3} M/s", evaluate / 1e6);
}
