//! Bond strength scatter, the bonded fraction, replicas and the elliptic
//! envelope (docs/theory.md §13): the draws against their CDFs, the limits
//! in which the new options must give the old results, determinism, and
//! the located failures on the elliptic envelope.

use crate::util::*;
use hbond_core::draws::{draw_bond, key_uniform};
use hbond_core::driver::{self, Recorder};
use hbond_core::kernel::{elliptic_crossing, elliptic_terms};
use hbond_core::params::*;
use hbond_core::{Model, Points};
use proptest::prelude::*;

fn run(m: Material, f: Fabric, n: Numerics, stages: &[Stage]) -> (Model, Recorder) {
    let mut model = Model::for_stages(m, f, n, stages).expect("valid");
    let mut rec = Recorder::default();
    if let Err(e) = driver::run(&mut model, stages, &mut rec) {
        panic!("run failed: {e}");
    }
    (model, rec)
}

/// The paper's material with a bond edited by `f`.
fn with_bond(f: impl FnOnce(&mut Bond)) -> Material {
    let mut m = material();
    f(m.bond.as_mut().expect("bonded"));
    m
}

/// The Kolmogorov–Smirnov statistic of `xs` against `cdf`, and its
/// asymptotic p-value (Kolmogorov's series with Stephens' correction).
fn ks(mut xs: Vec<f64>, cdf: impl Fn(f64) -> f64) -> (f64, f64) {
    xs.sort_by(f64::total_cmp);
    let n = xs.len() as f64;
    let mut d = 0.0f64;
    for (i, &x) in xs.iter().enumerate() {
        let f = cdf(x);
        d = d.max(f - i as f64 / n).max((i + 1) as f64 / n - f);
    }
    let l = (n.sqrt() + 0.12 + 0.11 / n.sqrt()) * d;
    let mut p = 0.0;
    for k in 1..200 {
        let k = k as f64;
        p += 2.0 * (-1f64).powf(k - 1.0) * (-2.0 * k * k * l * l).exp();
    }
    (d, p.clamp(0.0, 1.0))
}

/// 10⁴ draws of one strength of bond 1, over 10⁴ cells (orientation keys).
fn draws(b: &Bond, which: usize) -> Vec<f64> {
    (0..10_000u64)
        .map(|i| {
            let d = draw_bond(b, i, 0, 1);
            [d.rnc, d.rnt, d.rs][which]
        })
        .collect()
}

fn distributions() -> Vec<Distribution> {
    vec![
        Distribution::Weibull {
            scale: 5.0e5,
            modulus: 5.0,
        },
        Distribution::Weibull {
            scale: 5.0e5,
            modulus: 1.5,
        },
        Distribution::Lognormal {
            mean: 5.0e5,
            cov: 0.3,
        },
        Distribution::Normal {
            mean: 5.0e5,
            std: 1.0e5,
        },
        // Truncated in earnest: 31 % of the untruncated mass is negative.
        Distribution::Normal {
            mean: 1.0e5,
            std: 2.0e5,
        },
        Distribution::Uniform {
            min: 2.0e5,
            max: 8.0e5,
        },
    ]
}

/// Each drawn strength passes a KS test against its CDF (p > 0.01, 10⁴
/// cells, a fixed seed), in every mode and with both correlations.
#[test]
fn drawn_strengths_pass_a_kolmogorov_smirnov_test() {
    for d in distributions() {
        for (which, corr) in [
            (0, Correlation::Independent),
            (1, Correlation::Independent),
            (2, Correlation::Independent),
            (2, Correlation::Same),
        ] {
            let mut b = Bond {
                seed: 12345,
                correlation: corr,
                ..Bond::default()
            };
            let sc = &mut b.strength.scatter;
            *[&mut sc.compression, &mut sc.traction, &mut sc.shear][which] = Some(d);
            let xs = draws(&b, which);
            let (stat, p) = ks(xs, |x| d.cdf(x));
            eprintln!("{d:?} mode {which} {corr:?}: D = {stat:.4}, p = {p:.3}");
            assert!(p > 0.01, "{d:?}, mode {which}: D = {stat}, p = {p}");
        }
    }
}

/// The KS test has power: the draws of one distribution fail against
/// another's CDF.
#[test]
fn the_kolmogorov_smirnov_test_rejects_the_wrong_cdf() {
    let d = Distribution::Weibull {
        scale: 5.0e5,
        modulus: 5.0,
    };
    let wrong = Distribution::Weibull {
        scale: 5.1e5,
        modulus: 5.0,
    };
    let mut b = Bond::default();
    b.strength.scatter.compression = Some(d);
    let (_, p) = ks(draws(&b, 0), |x| wrong.cdf(x));
    assert!(p < 1e-3, "p = {p}");
}

/// The truncated normal never gives a negative strength, even when most of
/// the untruncated mass is negative.
#[test]
fn the_truncated_normal_is_never_negative() {
    for mean in [1.0, 1.0e4, 1.0e5] {
        let d = Distribution::Normal { mean, std: 3.0e5 };
        let mut b = Bond::default();
        b.strength.scatter.traction = Some(d);
        let xs = draws(&b, 1);
        assert!(xs.iter().all(|&x| x >= 0.0), "mean {mean}");
        let (_, p) = ks(xs, |x| d.cdf(x));
        assert!(p > 0.01, "mean {mean}: p = {p}");
    }
}

/// With `correlation: same`, one quantile gives the three strengths: their
/// ranks agree.
#[test]
fn same_correlation_orders_the_three_strengths_alike() {
    let mut b = Bond {
        correlation: Correlation::Same,
        ..Bond::default()
    };
    b.strength.scatter.compression = Some(Distribution::Weibull {
        scale: 5.0e5,
        modulus: 5.0,
    });
    b.strength.scatter.traction = Some(Distribution::Lognormal {
        mean: 5.0e5,
        cov: 0.2,
    });
    b.strength.scatter.shear = Some(Distribution::Uniform {
        min: 1.0e5,
        max: 9.0e5,
    });
    let v: Vec<_> = (0..1000).map(|i| draw_bond(&b, i, 0, 1)).collect();
    for w in v.windows(2) {
        let (a, c) = (&w[0], &w[1]);
        let s = (c.rnc - a.rnc).signum();
        assert_eq!((c.rnt - a.rnt).signum(), s);
        assert_eq!((c.rs - a.rs).signum(), s);
    }
}

/// The fraction of bonds that exist is the probability asked for, and
/// bond 1 and bond 2 are drawn separately.
#[test]
fn the_bonded_fraction_is_drawn_per_bond() {
    let b = Bond {
        fraction: 0.3,
        seed: 9,
        ..Bond::default()
    };
    let n = 20_000u64;
    let (mut one, mut two, mut both) = (0, 0, 0);
    for i in 0..n {
        let (a, c) = (draw_bond(&b, i, 0, 1), draw_bond(&b, i, 0, 2));
        one += a.bonded as usize;
        two += c.bonded as usize;
        both += (a.bonded && c.bonded) as usize;
        if !a.bonded {
            assert_eq!((a.rnc, a.rnt, a.rs), (0.0, 0.0, 0.0));
        }
    }
    let f = |k: usize| k as f64 / n as f64;
    // 4 standard deviations of a binomial proportion.
    let tol = 4.0 * (0.3f64 * 0.7 / n as f64).sqrt();
    assert!((f(one) - 0.3).abs() < tol, "{}", f(one));
    assert!((f(two) - 0.3).abs() < tol, "{}", f(two));
    assert!((f(both) - 0.09).abs() < 4.0 * (0.09f64 * 0.91 / n as f64).sqrt());
}

/// The keyed uniforms are uniform, and independent of the neighbouring
/// key (the correlation of successive orientations is near 0).
#[test]
fn keyed_uniforms_are_uniform_and_uncorrelated() {
    let u: Vec<f64> = (0..10_000).map(|i| key_uniform(3, i, 0, 1, 0, 0)).collect();
    let (_, p) = ks(u.clone(), |x| x.clamp(0.0, 1.0));
    assert!(p > 0.01, "p = {p}");
    let m = u.iter().sum::<f64>() / u.len() as f64;
    let cov: f64 = u.windows(2).map(|w| (w[0] - m) * (w[1] - m)).sum::<f64>() / u.len() as f64;
    assert!(
        (cov / (1.0 / 12.0)).abs() < 0.04,
        "lag-1 correlation {}",
        cov * 12.0
    );
    // Replicas and bonds are other keys.
    assert_ne!(key_uniform(3, 5, 0, 1, 0, 0), key_uniform(3, 5, 1, 1, 0, 0));
    assert_ne!(key_uniform(3, 5, 0, 1, 0, 0), key_uniform(3, 5, 0, 2, 0, 0));
}

fn stress_history(r: &Recorder) -> Vec<[f64; 3]> {
    r.history.iter().map(|h| h.stress).collect()
}

fn max_rel_diff(a: &Recorder, b: &Recorder) -> f64 {
    assert_eq!(a.history.len(), b.history.len());
    let scale = a
        .history
        .iter()
        .map(|h| h.q.abs().max(h.p.abs()))
        .fold(0.0, f64::max);
    a.history
        .iter()
        .zip(&b.history)
        .flat_map(|(x, y)| (0..3).map(move |k| (x.stress[k] - y.stress[k]).abs()))
        .fold(0.0, f64::max)
        / scale
}

/// The paper's biaxial test on 90 directions, to 2 % axial strain.
fn test_path() -> Vec<Stage> {
    biaxial_test(200, 0.02)
}

/// A Weibull modulus of 10⁶ (each scale set so that the mean is the
/// paper's strength) gives the deterministic run within 1e-6.
#[test]
fn a_huge_weibull_modulus_gives_the_deterministic_run() {
    let m = 1.0e6;
    let weibull = |r: f64| {
        Some(Distribution::Weibull {
            scale: r / statrs::function::gamma::gamma(1.0 + 1.0 / m),
            modulus: m,
        })
    };
    let drawn = with_bond(|b| {
        b.strength.scatter = Scatter {
            compression: weibull(5.0e5),
            traction: weibull(5.0e5),
            shear: weibull(6.0e5),
        };
    });
    let stages = test_path();
    let (_, a) = run(material(), fabric(90), Numerics::default(), &stages);
    let (md, b) = run(drawn, fabric(90), Numerics::default(), &stages);
    let spread = md
        .cells()
        .iter()
        .map(|c| (c.rnc1 / 5.0e5 - 1.0).abs())
        .fold(0.0, f64::max);
    assert!(
        spread > 0.0 && spread < 2e-5,
        "the strengths are drawn: {spread}"
    );
    assert!(a.failures.len() > 50);
    let d = max_rel_diff(&a, &b);
    eprintln!("m = 1e6 vs fixed strengths: max |Δσ| / max(|q|, |p|) = {d:.3e}");
    assert!(d < 1e-6, "{d}");
}

/// Fraction 0 is the unbonded specimen, bit for bit.
#[test]
fn fraction_zero_is_the_unbonded_specimen() {
    let stages = test_path();
    let none = with_bond(|b| b.fraction = 0.0);
    let (m, a) = run(none, fabric(90), Numerics::default(), &stages);
    let (_, b) = run(unbonded(), fabric(90), Numerics::default(), &stages);
    assert_eq!(stress_history(&a), stress_history(&b));
    assert!(a.failures.is_empty());
    assert!(m
        .cells()
        .iter()
        .all(|c| !c.bonded1 && !c.bonded2 && c.rnc1 == 0.0));
}

/// Fraction 1 without scatter is today's run bit for bit; so is a
/// degenerate distribution (every draw the fixed strength), which goes
/// through the per-cell strengths of the kernel.
#[test]
fn fraction_one_without_scatter_is_todays_run_bit_for_bit() {
    let stages = test_path();
    let (_, today) = run(material(), fabric(90), Numerics::default(), &stages);
    let explicit = with_bond(|b| {
        b.fraction = 1.0;
        b.seed = 77;
    });
    let (m, a) = run(explicit, fabric(90), Numerics::default(), &stages);
    assert!(m.draws().is_none(), "nothing drawn");
    let degenerate = with_bond(|b| {
        b.strength.scatter = Scatter {
            compression: Some(Distribution::Uniform {
                min: 5.0e5,
                max: 5.0e5,
            }),
            traction: Some(Distribution::Normal {
                mean: 5.0e5,
                std: 0.0,
            }),
            shear: Some(Distribution::Uniform {
                min: 6.0e5,
                max: 6.0e5,
            }),
        };
    });
    let (m, b) = run(degenerate, fabric(90), Numerics::default(), &stages);
    assert!(m.draws().is_some(), "per-cell strengths");
    assert_eq!(stress_history(&today), stress_history(&a));
    assert_eq!(stress_history(&today), stress_history(&b));
    assert_eq!(today.failures, b.failures);
    assert!(today.failures.len() > 50);
}

/// k = 8 replicas without scatter equal k = 1 to 1e-12.
#[test]
fn replicas_without_scatter_equal_one_cell() {
    let stages = test_path();
    let (_, one) = run(material(), fabric(90), Numerics::default(), &stages);
    let f8 = Fabric {
        cells_per_direction: 8,
        ..fabric(90)
    };
    let (m, eight) = run(material(), f8, Numerics::default(), &stages);
    assert_eq!(m.cells().len(), 90 * 8);
    assert_eq!(
        m.cell_arrays().len(),
        46 * 8,
        "mirror halves, 8 replicas each"
    );
    let d = max_rel_diff(&one, &eight);
    eprintln!("k = 8 vs k = 1: {d:.3e}");
    assert!(d < 1e-12, "{d}");
    for (a, b) in one.history.iter().zip(&eight.history) {
        assert!((a.bond_failure_ratio - b.bond_failure_ratio).abs() < 1e-12);
        assert!((a.q_error - b.q_error).abs() <= 1e-9 * a.q.abs().max(1.0));
    }
    // The replica sets are alike, and their stresses are the model's.
    let reps = m.replica_stress();
    assert_eq!(reps.len(), 8);
    for r in &reps {
        for (x, y) in r.iter().zip(m.stress()).take(2) {
            approx::assert_relative_eq!(*x, y, max_relative = 1e-12);
        }
    }
}

/// A scattered specimen: Weibull m = 5 on the three strengths, 75 %
/// bonded, `k` replicas.
fn scattered(seed: u64) -> Material {
    let w = |r: f64| {
        Some(Distribution::Weibull {
            scale: r / statrs::function::gamma::gamma(1.2),
            modulus: 5.0,
        })
    };
    with_bond(|b| {
        b.seed = seed;
        b.fraction = 0.75;
        b.strength.scatter = Scatter {
            compression: w(5.0e5),
            traction: w(5.0e5),
            shear: w(6.0e5),
        };
    })
}

/// The same seed gives identical results, another seed different ones;
/// 1, 2 and 4 threads give identical results (720 cells, above the
/// parallel threshold), and so do the mirror reduction on and off.
#[test]
fn draws_are_deterministic_across_seeds_threads_and_symmetry() {
    let stages = biaxial_test(80, 0.02);
    let f = Fabric {
        cells_per_direction: 8,
        ..fabric(90)
    };
    let threads = |t: usize| Numerics {
        threads: t,
        ..Numerics::default()
    };
    let (m1, a) = run(scattered(1), f.clone(), threads(1), &stages);
    let (_, b) = run(scattered(1), f.clone(), threads(2), &stages);
    let (_, c) = run(scattered(1), f.clone(), threads(4), &stages);
    let (_, d) = run(scattered(2), f.clone(), threads(2), &stages);
    let off = Numerics {
        symmetry: Symmetry::Off,
        ..threads(2)
    };
    let (m_off, e) = run(scattered(1), f.clone(), off, &stages);
    assert!(!m_off.orientations().mirrored && m1.orientations().mirrored);
    assert_eq!(stress_history(&a), stress_history(&b));
    assert_eq!(stress_history(&a), stress_history(&c));
    assert_eq!(a.failures, c.failures);
    assert_ne!(stress_history(&a), stress_history(&d));
    // The mirror reduction sums a pair's weights first, so the two agree to
    // rounding (σ12 is summed, not set to 0, with the reduction off): the
    // draws themselves are identical.
    let d_sym = max_rel_diff(&a, &e);
    assert!(d_sym < 1e-10, "mirror reduction on and off: {d_sym}");
    let strengths = |m: &Model| -> Vec<_> {
        m.cells()
            .iter()
            .map(|c| (c.bonded1, c.bonded2, c.rnc1, c.rnt1, c.rs1, c.rnc2, c.rnt2))
            .collect()
    };
    assert_eq!(strengths(&m1), strengths(&m_off));
    let cells = m1.cells();
    let bonded = cells.iter().filter(|c| c.bonded1).count() as f64 / cells.len() as f64;
    assert!((bonded - 0.75).abs() < 0.1, "{bonded}");
    assert!(cells.iter().any(|c| c.replica == 7));
    // Replicas of one orientation draw differently.
    assert_ne!(cells[0].rnc1, cells[1].rnc1);
}

/// A snapshot of a scattered model restores its draws and continues bit
/// for bit.
#[test]
fn a_snapshot_keeps_the_draws() {
    let f = Fabric {
        cells_per_direction: 3,
        ..fabric(30)
    };
    let mut m = with_bond(|b| b.envelope = Envelope::Elliptic);
    m.bond.as_mut().unwrap().strength = scattered(4).bond.unwrap().strength;
    let mut a = Model::new(m, f, Numerics::default()).unwrap();
    for _ in 0..20 {
        a.strain_increment([2e-4, -1e-4, 5e-5]).unwrap();
    }
    let mut b = Model::from_bytes(&a.to_bytes()).unwrap();
    assert_eq!(a.cells(), b.cells());
    for _ in 0..20 {
        assert_eq!(
            a.strain_increment([2e-4, -1e-4, 0.0]).unwrap(),
            b.strain_increment([2e-4, -1e-4, 0.0]).unwrap()
        );
    }
}

/// Points (the finite-element material points) run every option of
/// `Model`, through the one kernel: drawn strengths, partial bonding, the
/// elliptic envelope and replicas. Along a path with shear, a point equals
/// a `Model` bit for bit, and its consistent tangent equals centred finite
/// differences of `integrate` wherever no event enters the perturbation.
#[test]
fn points_with_scatter_envelope_and_replicas_equal_model() {
    let mut m = scattered(11);
    m.bond.as_mut().unwrap().envelope = Envelope::Elliptic;
    let f = Fabric {
        cells_per_direction: 2,
        ..fabric(24)
    };
    let n = Numerics {
        threads: 1,
        ..Numerics::default()
    };
    let mut model = Model::new(m.clone(), f.clone(), n.clone()).unwrap();
    let mut pts = Points::new(m, f, n, 2).unwrap();
    let h = 1e-8;
    let (mut clean, mut worst, mut failed, mut sliding) = (0, 0.0f64, false, false);
    for k in 0..160 {
        let de = [1e-4, -3e-5, if k >= 40 { 2e-5 } else { 0.0 }];
        let s = model.strain_increment(de).unwrap();
        let tangent = k % 3 == 0;
        let r = pts.integrate(&[de; 2], tangent).unwrap();
        let d = r.tangent.map(|t| t[0]);
        for i in 0..2 {
            assert_eq!(
                r.stress[i].map(f64::to_bits),
                s.map(f64::to_bits),
                "step {k}"
            );
        }
        if let Some(d) = d {
            // The discrete state after de ± h in every direction.
            let base = pts.clone();
            let discrete = |x: [f64; 3]| {
                let mut p = base.clone();
                p.integrate(&[x; 2], false).unwrap();
                p.update();
                let a = p.cell_arrays(0);
                (0..a.len())
                    .map(|i| {
                        (
                            a.get(i).c1,
                            a.get(i).c2,
                            a.get(i).collapsed,
                            a.get(i).failed1,
                            a.get(i).failed2,
                        )
                    })
                    .collect::<Vec<_>>()
            };
            let mut fd = [[0.0; 3]; 3];
            let mut states = Vec::new();
            for j in 0..3 {
                let (mut a, mut b) = (de, de);
                a[j] += h;
                b[j] -= h;
                let sp = pts.integrate(&[a; 2], false).unwrap().stress[0];
                let sm = pts.integrate(&[b; 2], false).unwrap().stress[0];
                for i in 0..3 {
                    fd[i][j] = (sp[i] - sm[i]) / (2.0 * h);
                }
                states.push(discrete(a));
                states.push(discrete(b));
            }
            if states.iter().all(|x| *x == states[0]) {
                let scale = d.iter().flatten().fold(0.0f64, |m, x| m.max(x.abs()));
                let mut err = 0.0f64;
                for i in 0..3 {
                    for j in 0..3 {
                        err = err.max((d[i][j] - fd[i][j]).abs() / scale);
                    }
                }
                worst = worst.max(err);
                clean += 1;
            }
            pts.integrate(&[de; 2], false).unwrap();
        }
        assert!(pts.update());
        assert!(
            pts.cell_arrays(0) == model.cell_arrays(),
            "cells at step {k}"
        );
        let a = pts.cell_arrays(0);
        failed |= a.iter().any(|c| c.failed1.is_some());
        sliding |= a.iter().any(|c| c.c1.is_sliding());
    }
    assert!(failed && sliding, "the path must break bonds and slide");
    println!("{clean} clean tangent steps, largest relative error {worst:.2e}");
    assert!(clean >= 10, "{clean}");
    assert!(worst < 1e-5, "{worst:e}");
}

/// Every bad parameter gives an error naming its field.
#[test]
fn bad_parameters_name_their_field() {
    let bad = |d: Distribution| with_bond(|b| b.strength.scatter.shear = Some(d));
    let cases = vec![
        (
            bad(Distribution::Weibull {
                scale: 1.0,
                modulus: 0.0,
            }),
            "material.bond.strength.shear.modulus",
        ),
        (
            bad(Distribution::Weibull {
                scale: -1.0,
                modulus: 2.0,
            }),
            "material.bond.strength.shear.scale",
        ),
        (
            bad(Distribution::Lognormal {
                mean: 1.0,
                cov: 0.0,
            }),
            "material.bond.strength.shear.cov",
        ),
        (
            bad(Distribution::Normal {
                mean: 1.0,
                std: -1.0,
            }),
            "material.bond.strength.shear.std",
        ),
        (
            bad(Distribution::Uniform { min: 2.0, max: 1.0 }),
            "material.bond.strength.shear.min",
        ),
        (with_bond(|b| b.fraction = 1.01), "material.bond.fraction"),
        (
            with_bond(|b| b.fraction = f64::NAN),
            "material.bond.fraction",
        ),
    ];
    for (m, field) in cases {
        let e = Model::new(m, fabric(12), Numerics::default()).unwrap_err();
        assert!(e.to_string().contains(field), "{field}: {e}");
    }
    let f = Fabric {
        cells_per_direction: 0,
        ..fabric(12)
    };
    let e = Model::new(material(), f, Numerics::default()).unwrap_err();
    assert!(e.to_string().contains("fabric.cells_per_direction"), "{e}");
}

// ------------------------------------------------------ elliptic envelope

fn envelope(f: f64, t: f64, rnc: f64, rnt: f64, rs: f64) -> f64 {
    let (n, s) = elliptic_terms(f, t, rnc, rnt, rs);
    n + s
}

proptest! {
    /// The located crossing of any straight force path that starts inside
    /// the envelope and ends outside lies on the envelope to 1e-9, and no
    /// earlier point of the path is outside.
    #[test]
    fn the_located_crossing_is_on_the_envelope(
        f0 in -0.99f64..0.99, t0 in -0.99f64..0.99,
        f1 in -3.0f64..3.0, t1 in -3.0f64..3.0,
        rnc in 0.2f64..5.0, rnt in 0.2f64..5.0, rs in 0.2f64..5.0,
    ) {
        let a = (f0 * rnc.min(rnt) * (1.0 - t0.abs()).sqrt(), t0 * rs);
        prop_assume!(envelope(a.0, a.1, rnc, rnt, rs) < 1.0);
        let b = (f1 * rnc.max(rnt), t1 * rs);
        let s = elliptic_crossing(a, b, rnc, rnt, rs);
        let end = envelope(b.0, b.1, rnc, rnt, rs);
        if end >= 1.0 {
            prop_assert!((0.0..=1.0).contains(&s), "s = {s}");
        }
        if s.is_finite() {
            let p = (a.0 + s * (b.0 - a.0), a.1 + s * (b.1 - a.1));
            let g = envelope(p.0, p.1, rnc, rnt, rs);
            prop_assert!((g - 1.0).abs() < 1e-9, "g = {g} at s = {s}");
            for k in 0..100 {
                let q = s * k as f64 / 100.0;
                let p = (a.0 + q * (b.0 - a.0), a.1 + q * (b.1 - a.1));
                prop_assert!(envelope(p.0, p.1, rnc, rnt, rs) < 1.0 + 1e-12);
            }
        } else {
            prop_assert!(end < 1.0);
        }
    }
}

/// On a strain-controlled path, elliptic failure strains agree within
/// 2e-6 between 100 and 10,000 steps (event location on the curved
/// envelope).
#[test]
fn elliptic_failure_strains_converge_with_event_location() {
    let stages = |n| {
        vec![Stage::Proportional {
            name: None,
            steps: n,
            lambda: -1.0,
            axial_strain: 0.02,
        }]
    };
    let m = with_bond(|b| b.envelope = Envelope::Elliptic);
    let (_, coarse) = run(m.clone(), fabric(90), Numerics::default(), &stages(100));
    let (_, fine) = run(m, fabric(90), Numerics::default(), &stages(10000));
    assert!(coarse.failures.len() > 50, "{}", coarse.failures.len());
    let worst = largest_failure_strain_difference(&coarse.failures, &fine.failures);
    eprintln!("elliptic: largest failure-strain difference, 100 vs 10000 steps: {worst:.3e}");
    assert!(worst < 2e-6, "{worst}");
}

/// The elliptic envelope lies inside the independent limits (it touches
/// them on the axes), so the first bond fails no later than with the
/// independent limits.
#[test]
fn the_elliptic_envelope_fails_no_later_than_the_independent_limits() {
    let stages = test_path();
    let (_, ind) = run(material(), fabric(90), Numerics::default(), &stages);
    let m = with_bond(|b| b.envelope = Envelope::Elliptic);
    let (_, ell) = run(m, fabric(90), Numerics::default(), &stages);
    let first = |r: &Recorder| r.failures.first().map(|f| f.strain[0]).unwrap();
    assert!(
        first(&ell) <= first(&ind),
        "{} {}",
        first(&ell),
        first(&ind)
    );
    assert!(ell.failures.len() > 50);
}

/// With scatter, the replica sets differ, their mean is the model's
/// stress, and the even/odd error estimate stays finite: what a standard
/// error over the replicas needs (docs/theory.md §13.3).
#[test]
fn replica_stresses_average_to_the_model_stress() {
    let stages = biaxial_test(60, 0.008);
    let f = Fabric {
        cells_per_direction: 6,
        ..fabric(60)
    };
    let (m, rec) = run(scattered(5), f, Numerics::default(), &stages);
    let reps = m.replica_stress();
    assert_eq!(reps.len(), 6);
    for k in 0..2 {
        let mean = reps.iter().map(|r| r[k]).sum::<f64>() / 6.0;
        approx::assert_relative_eq!(mean, m.stress()[k], max_relative = 1e-12);
    }
    let q: Vec<f64> = reps.iter().map(|r| r[0] - r[1]).collect();
    let spread =
        q.iter().cloned().fold(f64::MIN, f64::max) - q.iter().cloned().fold(f64::MAX, f64::min);
    assert!(
        spread > 1e-3 * m.stress()[0].abs(),
        "the replicas differ: {q:?}"
    );
    let last = rec.history.last().unwrap();
    assert!(last.q_error.is_finite() && last.q_error > 0.0);
}

/// With replicas, each failure names the replica whose bond failed: that
/// cell's bond is failed in that mode, and the failures spread over every
/// replica.
#[test]
fn failures_name_their_replica() {
    let k = 4;
    let f = Fabric {
        directions: 36,
        cells_per_direction: k,
        ..Fabric::default()
    };
    let (m, rec) = run(scattered(3), f, Numerics::default(), &test_path());
    assert!(rec.failures.len() > 20, "{} failures", rec.failures.len());
    let mut seen = vec![false; k];
    for e in &rec.failures {
        assert!(e.replica < k, "{e:?}");
        seen[e.replica] = true;
        let c = m.cell_replica(e.orientation_index, e.replica);
        let failed = if e.contact == 1 { c.failed1 } else { c.failed2 };
        assert_eq!(failed, Some(e.mode), "{e:?}");
    }
    assert!(seen.iter().all(|&s| s), "replicas with failures: {seen:?}");
}
