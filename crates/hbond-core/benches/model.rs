//! Benchmarks: cell updates per second on one core, the whole
//! default scene, scaling with directions and threads, the mirror
//! reduction, the per-cell strengths and the replicas per direction.
//!
//! `cargo bench -p hbond-core` runs them all; `cargo bench -p hbond-core -- updates`
//! one group.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use hbond_core::driver::{self, Recorder};
use hbond_core::params::*;
use hbond_core::Model;
use std::hint::black_box;
use std::time::Duration;

fn paper_stages(shear_steps: usize, strain: f64) -> Vec<Stage> {
    vec![
        Stage::Isotropic {
            name: None,
            steps: 100,
            pressure: 1.0e5,
        },
        Stage::Biaxial {
            name: None,
            steps: shear_steps,
            lateral_stress: 1.0e5,
            axial_strain: strain,
        },
    ]
}

fn numerics(threads: usize, symmetry: Symmetry) -> Numerics {
    Numerics {
        threads,
        symmetry,
        ..Numerics::default()
    }
}

/// A bonded biaxial state with a mix of bonded, broken, sliding and collapsed cells.
fn biaxial_state(directions: usize, threads: usize) -> Model {
    let stages = paper_stages(150, 0.015);
    let f = Fabric {
        directions,
        ..Fabric::default()
    };
    let mut m = Model::for_stages(
        Material::default(),
        f,
        numerics(threads, Symmetry::Off),
        &stages,
    )
    .unwrap();
    driver::run(&mut m, &stages, &mut Recorder::default()).unwrap();
    m
}

/// Cell updates per second on one core: one evaluation of every cell.
fn updates(c: &mut Criterion) {
    let mut g = c.benchmark_group("updates");
    g.measurement_time(Duration::from_secs(3));
    for n in [360usize, 1440] {
        let mut m = biaxial_state(n, 1);
        let de = [1e-4, -4e-5, 0.0];
        g.throughput(Throughput::Elements(n as u64));
        g.bench_with_input(BenchmarkId::new("evaluate_1_thread", n), &n, |b, _| {
            b.iter(|| black_box(m.evaluate(black_box(de), false)))
        });
        g.bench_with_input(
            BenchmarkId::new("evaluate_with_tangent_1_thread", n),
            &n,
            |b, _| b.iter(|| black_box(m.evaluate(black_box(de), true))),
        );
    }
    g.finish();
}

fn run_scene(directions: usize, threads: usize, symmetry: Symmetry, stages: &[Stage]) -> f64 {
    let f = Fabric {
        directions,
        ..Fabric::default()
    };
    let mut m =
        Model::for_stages(Material::default(), f, numerics(threads, symmetry), stages).unwrap();
    let mut rec = Recorder::default();
    driver::run(&mut m, stages, &mut rec).unwrap();
    rec.history.last().unwrap().q
}

/// The default scene: 360 directions, 100 + 1000 steps.
fn default_scene(c: &mut Criterion) {
    let mut g = c.benchmark_group("default_scene");
    g.sample_size(10).measurement_time(Duration::from_secs(4));
    let stages = paper_stages(1000, 0.10);
    for (label, threads, sym) in [
        ("all_threads_mirror", 0, Symmetry::Auto),
        ("1_thread_mirror", 1, Symmetry::Auto),
        ("1_thread_full", 1, Symmetry::Off),
    ] {
        g.bench_function(label, |b| {
            b.iter(|| black_box(run_scene(360, threads, sym, &stages)))
        });
    }
    g.finish();
}

/// Scaling with directions (90 to 5760) and threads (1, 2), full set.
fn scaling(c: &mut Criterion) {
    let mut g = c.benchmark_group("scaling");
    g.sample_size(10).measurement_time(Duration::from_secs(2));
    let stages = paper_stages(100, 0.01);
    for n in [90usize, 360, 1440, 5760] {
        g.throughput(Throughput::Elements(n as u64));
        for threads in [1usize, 2] {
            g.bench_with_input(
                BenchmarkId::new(format!("{threads}_threads"), n),
                &n,
                |b, &n| b.iter(|| black_box(run_scene(n, threads, Symmetry::Off, &stages))),
            );
        }
    }
    g.finish();
}

/// Scaling with steps, 360 directions, one thread.
fn steps(c: &mut Criterion) {
    let mut g = c.benchmark_group("steps");
    g.sample_size(10).measurement_time(Duration::from_secs(2));
    for s in [250usize, 1000, 4000] {
        let stages = paper_stages(s, 0.04);
        g.throughput(Throughput::Elements(s as u64));
        g.bench_with_input(BenchmarkId::from_parameter(s), &s, |b, _| {
            b.iter(|| black_box(run_scene(360, 1, Symmetry::Off, &stages)))
        });
    }
    g.finish();
}

/// The mirror reduction against the full set, 1440 directions, one thread.
fn mirror(c: &mut Criterion) {
    let mut g = c.benchmark_group("mirror");
    g.sample_size(10).measurement_time(Duration::from_secs(3));
    let stages = paper_stages(200, 0.02);
    for (label, sym) in [("full", Symmetry::Off), ("mirror", Symmetry::Auto)] {
        g.bench_function(label, |b| {
            b.iter(|| black_box(run_scene(1440, 1, sym, &stages)))
        });
    }
    g.finish();
}

/// The cost of the run's own error estimate (docs/theory.md §11), side by
/// side with what a step of the default scene costs: the estimate is one
/// pass over the committed cells per step, an evaluation one cell update
/// per cell, and a stress-controlled step takes about three evaluations.
/// `cargo bench -p hbond-core -- direction_error`.
fn direction_error(c: &mut Criterion) {
    let mut g = c.benchmark_group("direction_error");
    g.measurement_time(Duration::from_secs(3));
    let stages = paper_stages(150, 0.015);
    let f = Fabric {
        directions: 360,
        ..Fabric::default()
    };
    let mut m =
        Model::for_stages(Material::default(), f, numerics(1, Symmetry::Auto), &stages).unwrap();
    driver::run(&mut m, &stages, &mut Recorder::default()).unwrap();
    let de = [1e-4, -4e-5, 0.0];
    g.bench_function("stress_error_360", |b| {
        b.iter(|| black_box(m.stress_error()))
    });
    g.bench_function("evaluate_360", |b| {
        b.iter(|| black_box(m.evaluate(black_box(de), false)))
    });
    g.bench_function("record_360", |b| b.iter(|| black_box(m.record(1, 1, 3))));
    g.finish();
}

/// The paper's material with every strength drawn from a degenerate
/// distribution (each draw the paper's strength): the same states as
/// [`Material::default`], through the kernel's per-cell strengths.
fn per_cell_material() -> Material {
    let mut m = Material::default();
    let b = m.bond.as_mut().unwrap();
    let fixed = |x: f64| Some(Distribution::Uniform { min: x, max: x });
    b.strength.scatter = Scatter {
        compression: fixed(5.0e5),
        traction: fixed(5.0e5),
        shear: fixed(6.0e5),
    };
    m
}

/// The cost of the per-cell strengths (docs/theory.md §13): one evaluation
/// of the same biaxial state with the law's strengths and with per-cell
/// strengths of the same values, one thread.
fn per_cell_strengths(c: &mut Criterion) {
    let mut g = c.benchmark_group("per_cell_strengths");
    g.measurement_time(Duration::from_secs(3));
    let stages = paper_stages(150, 0.015);
    let n = 1440;
    for (label, material) in [
        ("uniform", Material::default()),
        ("per_cell", per_cell_material()),
    ] {
        let f = Fabric {
            directions: n,
            ..Fabric::default()
        };
        let mut m = Model::for_stages(material, f, numerics(1, Symmetry::Off), &stages).unwrap();
        driver::run(&mut m, &stages, &mut Recorder::default()).unwrap();
        let de = [1e-4, -4e-5, 0.0];
        g.throughput(Throughput::Elements(n as u64));
        g.bench_function(label, |b| {
            b.iter(|| black_box(m.evaluate(black_box(de), false)))
        });
    }
    g.finish();
}

/// Replicas per direction: the paper's test to 2 % on 360 directions, one
/// thread, with k = 1, 2, 4, 8 cells per direction (fixed strengths), and
/// Weibull m = 5 strengths at k = 4. Throughput is in cells, so a cost
/// linear in k shows as a constant throughput.
fn replicas(c: &mut Criterion) {
    let mut g = c.benchmark_group("replicas");
    g.sample_size(10).measurement_time(Duration::from_secs(3));
    let stages = paper_stages(200, 0.02);
    let weibull = {
        let mut m = Material::default();
        let b = m.bond.as_mut().unwrap();
        let w = |r: f64| {
            Some(Distribution::Weibull {
                scale: r / 0.918_168_742_399_760_4,
                modulus: 5.0,
            })
        };
        b.strength.scatter = Scatter {
            compression: w(5.0e5),
            traction: w(5.0e5),
            shear: w(6.0e5),
        };
        m
    };
    let cases = [
        ("fixed", 1usize, Material::default()),
        ("fixed", 2, Material::default()),
        ("fixed", 4, Material::default()),
        ("fixed", 8, Material::default()),
        ("weibull_m5", 4, weibull),
    ];
    for (label, k, material) in cases {
        let f = Fabric {
            directions: 360,
            cells_per_direction: k,
            ..Fabric::default()
        };
        g.throughput(Throughput::Elements((181 * k) as u64));
        g.bench_with_input(BenchmarkId::new(label, k), &k, |b, _| {
            b.iter(|| {
                let mut m = Model::for_stages(
                    material.clone(),
                    f.clone(),
                    numerics(1, Symmetry::Auto),
                    &stages,
                )
                .unwrap();
                let mut rec = Recorder::default();
                driver::run(&mut m, &stages, &mut rec).unwrap();
                black_box(rec.history.last().unwrap().q)
            })
        });
    }
    g.finish();
}

criterion_group!(
    benches,
    updates,
    default_scene,
    scaling,
    steps,
    mirror,
    direction_error,
    per_cell_strengths,
    replicas
);
criterion_main!(benches);
