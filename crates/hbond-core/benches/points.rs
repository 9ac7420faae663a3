//! Benchmarks of `Points::integrate` with the consistent tangent: 1,024
//! material points × 90 directions in a mixed state (bonded, sliding,
//! broken and collapsed cells), on 1 and 2 threads, beside
//! `Model::evaluate` with its trial tangent on the same cells.
//!
//! `cargo bench -p hbond-core --bench points`. Criterion reports each as
//! cell updates per second (elements); compare the lines of one run, the
//! machine being shared.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use hbond_core::driver::{self, Recorder};
use hbond_core::params::*;
use hbond_core::{Model, Points};
use std::hint::black_box;
use std::time::Duration;

const POINTS: usize = 1024;
const DIRECTIONS: usize = 90;

fn numerics(threads: usize) -> Numerics {
    Numerics {
        threads,
        ..Numerics::default()
    }
}

/// The increment of point `i` at step `k`: a biaxial compression with a
/// lateral strain and a shear that vary from point to point, as in a
/// localizing specimen.
fn increment(i: usize, k: usize) -> [f64; 3] {
    let x = i as f64 / POINTS as f64;
    let _ = k;
    [
        1.0e-4 * (0.6 + 0.8 * x),
        -3.0e-5 - 4.0e-5 * x,
        2.0e-5 * (x - 0.5),
    ]
}

/// 1,024 points consolidated to 100 kPa, then 120 steps along their paths
/// with strength factors spread over ±20 %: bonded, sliding and broken
/// cells mixed, some points past their peak.
fn mixed_points(threads: usize) -> Points {
    let mut m = Model::new(
        Material::default(),
        Fabric {
            directions: DIRECTIONS,
            ..Fabric::default()
        },
        numerics(threads),
    )
    .unwrap();
    driver::run(
        &mut m,
        &[Stage::Isotropic {
            name: None,
            steps: 20,
            pressure: 1.0e5,
        }],
        &mut Recorder::default(),
    )
    .unwrap();
    let mut p = Points::from_model(&m, POINTS).unwrap();
    let f: Vec<f64> = (0..POINTS)
        .map(|i| 0.8 + 0.4 * ((i * 7919) % POINTS) as f64 / POINTS as f64)
        .collect();
    p.set_strength_factors(&f).unwrap();
    for k in 0..120 {
        let de: Vec<[f64; 3]> = (0..POINTS).map(|i| increment(i, k)).collect();
        p.integrate(&de, false).unwrap();
        p.update();
    }
    p
}

fn describe(p: &Points) {
    let (mut bonded, mut sliding, mut broken, mut collapsed, mut total) = (0usize, 0, 0, 0, 0);
    for i in 0..p.len() {
        let a = p.cell_arrays(i);
        for k in 0..a.len() {
            total += 1;
            if a.get(k).collapsed {
                collapsed += 1;
            } else if a.get(k).c1.is_sliding() {
                sliding += 1;
            } else if a.get(k).failed1.is_some() || a.get(k).failed2.is_some() {
                broken += 1;
            } else {
                bonded += 1;
            }
        }
    }
    let pc = |x: usize| 100.0 * x as f64 / total as f64;
    eprintln!(
        "cells: {:.0} % bonded, {:.0} % sliding, {:.0} % broken (not sliding), {:.0} % collapsed",
        pc(bonded),
        pc(sliding),
        pc(broken),
        pc(collapsed)
    );
}

fn integrate(c: &mut Criterion) {
    let mut g = c.benchmark_group("points");
    g.measurement_time(Duration::from_secs(8));
    g.sample_size(20);
    g.throughput(Throughput::Elements((POINTS * DIRECTIONS) as u64));
    let de: Vec<[f64; 3]> = (0..POINTS).map(|i| increment(i, 120)).collect();
    for threads in [1usize, 2] {
        let mut p = mixed_points(threads);
        if threads == 1 {
            describe(&p);
        }
        // Stress only first, so that the two measures with the tangent, on
        // 1 and 2 threads, follow each other: their ratio is the figure, and
        // this shared machine drifts over the seconds between measures.
        if threads == 1 {
            g.bench_with_input(
                BenchmarkId::new("integrate_stress_only", threads),
                &threads,
                |b, _| b.iter(|| black_box(p.integrate(black_box(&de), false).unwrap().stress[0])),
            );
        }
        g.bench_with_input(
            BenchmarkId::new("integrate_tangent", threads),
            &threads,
            |b, _| b.iter(|| black_box(p.integrate(black_box(&de), true).unwrap().stress[0])),
        );
    }
    // The same cells through Model::evaluate (one point at a time), for the
    // ratio: a model per point would be the alternative without Points.
    let mut m = Model::new(
        Material::default(),
        Fabric {
            directions: DIRECTIONS,
            ..Fabric::default()
        },
        numerics(1),
    )
    .unwrap();
    driver::run(
        &mut m,
        &[Stage::Isotropic {
            name: None,
            steps: 20,
            pressure: 1.0e5,
        }],
        &mut Recorder::default(),
    )
    .unwrap();
    for k in 0..120 {
        m.strain_increment(increment(POINTS / 2, k)).unwrap();
    }
    g.throughput(Throughput::Elements(DIRECTIONS as u64));
    let d = increment(POINTS / 2, 120);
    g.bench_function("model_evaluate_trial_tangent_1", |b| {
        b.iter(|| black_box(m.evaluate(black_box(d), true)))
    });
    g.finish();
}

criterion_group!(benches, integrate);
criterion_main!(benches);
