//! Unit tests of one cell against hand-derived solutions.
#![allow(clippy::needless_range_loop, clippy::field_reassign_with_default)]

use super::*;
use crate::params::{Material, Scheme};
use approx::assert_relative_eq;

fn law() -> ContactLaw {
    ContactLaw::new(&Material::default(), Scheme::Event, 16, true)
}

fn alpha0() -> f64 {
    40f64.to_radians()
}

/// A single bonded cell under a pure strain along its axis (θ = 0, δε11 = e):
/// `δl1 = −l1 e`, `δl2 = 0`. By hand, from rows 2, 1 and 3 of §5 with zero
/// initial forces:
///
/// ```text
/// δα  = −sin α δd1 / (d1 cos α)
/// δd2 = δl1 − 2 δd1 / cos α
/// δd1 = kn δl1 cos α / (kn cos²α + 2 kn + kt sin α (sin α + g))
/// ```
#[test]
fn pure_axial_strain_matches_hand_solution() {
    for g in [true, false] {
        let mut m = Material::default();
        m.rotation_constraint = g;
        // No end-of-increment correction: the one-shot linear solve of §5.
        let law = ContactLaw::with_corrections(&m, Scheme::Event, 16, true, 0);
        let a = alpha0();
        let mut cell = Cell::initial(&law, a);
        let e = 1e-4;
        let dl1 = -cell.l1() * e;
        let f = cell.advance(&law, dl1, 0.0);
        assert_eq!(f, NO_FAILURES);
        let (kn, kt) = (law.kn_bonded, law.kt_bonded);
        let (s, c) = a.sin_cos();
        let gf = if g { 1.0 } else { 0.0 };
        let d = 2.0;
        let dd1 = kn * dl1 * c / (kn * c * c + 2.0 * kn + kt * s * (s + gf));
        let dd2 = dl1 - 2.0 * dd1 / c;
        let da = -s * dd1 / (d * c);
        assert_relative_eq!(cell.d1, d + dd1, max_relative = 1e-14);
        assert_relative_eq!(cell.d2, d + dd2, max_relative = 1e-14);
        assert_relative_eq!(cell.alpha, a + da, max_relative = 1e-14);
        assert_relative_eq!(cell.fn1, -kn * dd1, max_relative = 1e-12);
        assert_relative_eq!(cell.fn2, -kn * dd2, max_relative = 1e-12);
        assert_relative_eq!(cell.ft1, kt * d * da, max_relative = 1e-12);
        // Compression along the axis loads both contacts in compression.
        assert!(cell.fn1 > 0.0 && cell.fn2 > 0.0);
        // The linearised equilibrium holds exactly; the total residual is second order.
        let r_lin = -kn * dd2 - (-kn * dd1) * c - kt * d * da * (s + gf);
        assert!(r_lin.abs() < 1e-9 * cell.force_scale(), "{r_lin}");
        // The total residual left by the one-shot solve is of the order of the
        // increment; the end-of-increment corrections remove it.
        let one_shot = cell.residual(&law).abs() / cell.force_scale();
        assert!(one_shot > 1e-9 && one_shot < 1e-3, "{one_shot}");
        let mut corrected = Cell::initial(&law, a);
        let law3 = ContactLaw::with_corrections(&m, Scheme::Event, 16, true, 3);
        corrected.advance(&law3, dl1, 0.0);
        assert!(corrected.residual(&law3).abs() <= EQUILIBRIUM_TOL * corrected.force_scale());
        assert_relative_eq!(corrected.l1(), cell.l1(), max_relative = 1e-12);
        assert_relative_eq!(corrected.l2(), cell.l2(), max_relative = 1e-12);
    }
}

/// Under a pure transverse strain (δl2 only) the hand solution is, from row 2,
/// `δd1 = (δl2 − 2 d1 cos α δα) / (2 sin α)`; check the whole solve against
/// a direct 3×3 elimination with nalgebra.
#[test]
fn solve_matches_dense_lu() {
    let law = law();
    let mut cell = Cell::initial(&law, alpha0());
    // A prestressed state first.
    cell.advance(&law, -cell.l1() * 2e-4, -cell.l2() * 1e-4);
    let (kn1, kt1, kn2) = cell.stiffness(&law);
    let (s, c) = cell.alpha.sin_cos();
    let sg = s + law.g;
    let a = nalgebra::Matrix3::new(
        2.0 * c,
        1.0,
        -2.0 * cell.d1 * s,
        2.0 * s,
        0.0,
        2.0 * cell.d1 * c,
        kn1 * c,
        -kn2,
        cell.fn1 * s - cell.ft1 * c - kt1 * cell.d1 * sg,
    );
    let (dl1, dl2) = (-3e-4, 2e-4);
    let b = nalgebra::Vector3::new(dl1, dl2, -cell.residual(&law));
    let x = a.lu().solve(&b).unwrap();
    let y = cell.solve(&law, Form::Stick, dl1, dl2, true).unwrap();
    assert_relative_eq!(y.dd1, x[0], max_relative = 1e-10);
    assert_relative_eq!(y.dd2, x[1], max_relative = 1e-10);
    assert_relative_eq!(y.da, x[2], max_relative = 1e-10);
}

/// Central finite differences of `σV` through `advance`.
fn fd_tangent(law: &ContactLaw, cell: &Cell, h: f64) -> [[f64; 2]; 2] {
    let mut m = [[0.0; 2]; 2];
    for j in 0..2 {
        let (mut p, mut q) = (*cell, *cell);
        let (a, b) = if j == 0 { (h, 0.0) } else { (0.0, h) };
        p.advance(law, a, b);
        q.advance(law, -a, -b);
        let (pn, pt) = p.sigma_v(law);
        let (qn, qt) = q.sigma_v(law);
        m[0][j] = (pn - qn) / (2.0 * h);
        m[1][j] = (pt - qt) / (2.0 * h);
    }
    m
}

fn assert_tangent_close(a: [[f64; 2]; 2], b: [[f64; 2]; 2], tol: f64) {
    let scale = a.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
    for i in 0..2 {
        for j in 0..2 {
            assert!(
                (a[i][j] - b[i][j]).abs() <= tol * scale,
                "entry {i}{j}: analytic {} vs fd {}",
                a[i][j],
                b[i][j]
            );
        }
    }
}

/// The linearised 3×3 increment (the local tangent) against a finite
/// difference of the cell update, in a bonded state.
#[test]
fn local_tangent_matches_finite_difference_bonded() {
    let law = law();
    let mut cell = Cell::initial(&law, alpha0());
    cell.advance(&law, -cell.l1() * 1e-3, cell.l2() * 2e-4);
    assert_eq!(cell.c1, ContactState::Bonded);
    let fd = fd_tangent(&law, &cell, 1e-8);
    assert_tangent_close(cell.local_tangent(&law), fd, 1e-6);
}

/// The same in a sliding state (slide form of row 3).
#[test]
fn local_tangent_matches_finite_difference_sliding() {
    let mut m = Material::default();
    m.bond = None;
    let law = ContactLaw::new(&m, Scheme::Event, 16, true);
    let mut cell = Cell::initial(&law, alpha0());
    // Compress, then shear the cell until contact 1 slides.
    cell.advance(&law, -cell.l1() * 2e-3, -cell.l2() * 2e-3);
    for _ in 0..200 {
        if cell.c1.is_sliding() {
            break;
        }
        cell.advance(&law, -cell.l1() * 1e-4, cell.l2() * 1e-4);
    }
    assert!(cell.c1.is_sliding(), "{:?}", cell.c1);
    // Keep loading in the same direction so the FD stays on the slide branch.
    let fd = {
        let h = 1e-9;
        let mut m = [[0.0; 2]; 2];
        let dir = (-cell.l1() * 1e-4, cell.l2() * 1e-4);
        let base = {
            let mut b = cell;
            b.advance(&law, dir.0 * 1e-3, dir.1 * 1e-3);
            b
        };
        for j in 0..2 {
            let (mut p, mut q) = (base, base);
            let (a, b) = if j == 0 { (h, 0.0) } else { (0.0, h) };
            p.advance(&law, dir.0 * 1e-3 + a, dir.1 * 1e-3 + b);
            q.advance(&law, dir.0 * 1e-3 - a, dir.1 * 1e-3 - b);
            let ((pn, pt), (qn, qt)) = (p.sigma_v(&law), q.sigma_v(&law));
            m[0][j] = (pn - qn) / (2.0 * h);
            m[1][j] = (pt - qt) / (2.0 * h);
        }
        (base, m)
    };
    let (base, m) = fd;
    assert!(base.c1.is_sliding());
    assert_tangent_close(base.local_tangent(&law), m, 1e-4);
}

/// Compression failure keeps the force and sets `d0 = d + Fn/kn'`; unloading
/// then follows `kn'` to zero force at `d0 < 2r` (paper Appendix A).
#[test]
fn compression_failure_is_force_continuous_with_residual_length() {
    let law = law();
    let mut cell = Cell::initial(&law, alpha0());
    let mut failed = None;
    for _ in 0..1000 {
        let before = cell;
        let f = cell.advance(&law, -cell.l1() * 1e-3, 0.0);
        if f[1] >= 0.0 {
            failed = Some((before, f[1]));
            break;
        }
    }
    let (before, frac) = failed.expect("bond 2 fails in compression");
    assert_eq!(cell.failed2, Some(FailureMode::Compression));
    assert_eq!(cell.c2, ContactState::Broken(Slip::Stick));
    // Residual length: d0 = d + Rnc/kn' at the instant of failure, and d0 < 2r.
    let mut at = before;
    let law0 = ContactLaw {
        corrections: 0,
        ..law
    };
    at.advance(&law0, -before.l1() * 1e-3 * frac, 0.0);
    assert_relative_eq!(
        cell.d0_2,
        at.d2 + law.rnc / law.kn_broken,
        max_relative = 1e-9
    );
    assert!(cell.d0_2 < 2.0 * law.radius);
    // Force continuity: after the failure the force follows kn' from Rnc,
    // Fn2 = kn' (d0 − d2).
    assert_relative_eq!(
        cell.fn2,
        law.kn_broken * (cell.d0_2 - cell.d2),
        max_relative = 1e-9
    );
    assert!(
        cell.fn2 > law.rnc,
        "still loaded in compression: {}",
        cell.fn2
    );
}

/// With the event scheme a located failure happens at its strength: the
/// force just before the recorded fraction equals the strength to 1e-9.
#[test]
fn located_failures_occur_at_the_strength() {
    let law = law();
    let law0 = ContactLaw {
        corrections: 0,
        ..law
    };
    let mut checked = 0;
    for k in 0..36 {
        let theta = k as f64 * 5f64.to_radians();
        let (ct, st) = theta.sin_cos();
        let mut cell = Cell::initial(&law, alpha0());
        // A biaxial-like path: axial compression, lateral extension, big steps.
        let de = [2e-4, -1.2e-4, 0.0];
        for _ in 0..400 {
            let before = cell;
            let (dl1, dl2) = crate::cell_arrays::length_increments(
                crate::params::Kinematics::Euler,
                cell.l1(),
                cell.l2(),
                st,
                ct,
                &de,
            );
            let f = cell.advance(&law, dl1, dl2);
            for (c, frac) in f.iter().enumerate() {
                if *frac < 0.0 {
                    continue;
                }
                // Replay the linearised pass up to the recorded fraction (the
                // begin state is in equilibrium, so the replay is the same pass).
                let mut probe = before;
                let s = frac * (1.0 - 1e-12);
                probe.advance(&law0, s * dl1, s * dl2);
                let mode = if c == 0 { cell.failed1 } else { cell.failed2 }.unwrap();
                let (force, strength) = match (c, mode) {
                    (_, FailureMode::Compression) => {
                        (if c == 0 { probe.fn1 } else { probe.fn2 }, law.rnc)
                    }
                    (_, FailureMode::Traction) => {
                        (-(if c == 0 { probe.fn1 } else { probe.fn2 }), law.rnt)
                    }
                    (_, FailureMode::Shear) => (probe.ft1.abs(), law.rs),
                };
                assert!(
                    ((force - strength) / strength).abs() < 1e-9,
                    "θ={k}·5°, contact {}, {mode:?}: force {force} vs strength {strength}",
                    c + 1
                );
                checked += 1;
            }
            if cell.collapsed {
                break;
            }
        }
    }
    assert!(checked > 20, "only {checked} failures checked");
}

/// Traction failure opens the contact and collapses the cell: every force is 0.
#[test]
fn traction_failure_collapses_the_cell() {
    let law = law();
    let mut cell = Cell::initial(&law, alpha0());
    let mut f = NO_FAILURES;
    for _ in 0..2000 {
        f = cell.advance(&law, cell.l1() * 1e-4, 0.0);
        if cell.collapsed {
            break;
        }
    }
    assert!(cell.collapsed);
    assert!(f[0] >= 0.0 || f[1] >= 0.0);
    assert!(
        cell.failed1 == Some(FailureMode::Traction) || cell.failed2 == Some(FailureMode::Traction)
    );
    assert_eq!((cell.fn1, cell.ft1, cell.fn2), (0.0, 0.0, 0.0));
    assert_eq!(cell.sigma_v(&law), (0.0, 0.0));
    // Re-contact when compressed back in both directions (a collapsed cell
    // keeps α, so d1 only shortens when l2 does): the cell re-forms.
    for _ in 0..4000 {
        cell.advance(&law, -cell.l1() * 1e-4, -cell.l2() * 1e-4);
        if !cell.collapsed {
            break;
        }
    }
    assert!(!cell.collapsed, "the cell re-forms under compression");
    assert!(cell.c1 != ContactState::Open && cell.c2 != ContactState::Open);
}

/// The Coulomb limit holds on a Broken contact, and a reversal re-sticks it.
#[test]
fn sliding_and_resticking() {
    let mut m = Material::default();
    m.bond = None;
    let law = ContactLaw::new(&m, Scheme::Event, 16, true);
    let mut cell = Cell::initial(&law, alpha0());
    cell.advance(&law, -cell.l1() * 2e-3, -cell.l2() * 2e-3);
    let mut slid = false;
    for _ in 0..300 {
        cell.advance(&law, -cell.l1() * 1e-4, cell.l2() * 1e-4);
        assert!(cell.ft1.abs() <= law.mu * cell.fn1 * (1.0 + 1e-12) + 1e-300);
        slid |= cell.c1.is_sliding();
        if slid {
            break;
        }
    }
    assert!(slid);
    cell.advance(&law, cell.l1() * 1e-5, -cell.l2() * 1e-5);
    assert_eq!(
        cell.c1,
        ContactState::Broken(Slip::Stick),
        "reversal re-sticks"
    );
}

/// The plain scheme converges to the event scheme as the step shrinks.
#[test]
fn plain_scheme_converges_to_event_scheme() {
    let ev = law();
    let mut pl = ev;
    pl.scheme = Scheme::Plain;
    let total = 4e-3;
    let run = |law: &ContactLaw, n: usize| {
        let mut c = Cell::initial(law, alpha0());
        for _ in 0..n {
            c.advance(
                law,
                -c.l1() * total / n as f64,
                c.l2() * 0.6 * total / n as f64,
            );
        }
        c
    };
    let reference = run(&ev, 4000);
    let err = |n: usize| {
        let c = run(&pl, n);
        (c.fn1 - reference.fn1)
            .abs()
            .max((c.fn2 - reference.fn2).abs())
    };
    let (e1, e2) = (err(40), err(4000));
    assert!(
        e2 < e1 || e1 == 0.0,
        "plain error grows with refinement: {e1} -> {e2}"
    );
    assert!(e2 < 1e-3 * law().rnc, "{e2}");
}

/// The secondary contacts add stress when `l2 < 2r`.
#[test]
fn secondary_contact_engages_under_transverse_compression() {
    let law = law();
    let mut cell = Cell::initial(&law, 31f64.to_radians());
    let before = cell.l2();
    assert!(before > 2.0);
    let mut engaged = false;
    for _ in 0..400 {
        cell.advance(&law, 0.0, -cell.l2() * 1e-3);
        if cell.l2() < 2.0 * law.radius {
            engaged = true;
            let (_, tt) = cell.sigma_v(&law);
            let secondary = 2.0 * law.kn_broken * (2.0 - cell.l2()) * cell.l2();
            let base = if cell.collapsed {
                0.0
            } else {
                4.0 * cell.d1
                    * (cell.fn1 * cell.alpha.sin().powi(2)
                        - cell.ft1 * cell.alpha.sin() * cell.alpha.cos())
            };
            assert_relative_eq!(tt, base + secondary, max_relative = 1e-12);
            break;
        }
    }
    assert!(engaged);
}

/// Every failure the kernel locates on the elliptic envelope has its force
/// on the envelope to 1e-9 (docs/theory.md eq. (76)): the kernel logs the
/// force at each located failure (in unit tests only), along biaxial and
/// shear paths of drawn strengths, mixing the three modes.
#[test]
fn located_elliptic_failures_are_on_the_envelope() {
    use crate::params::{Distribution, Envelope, Fabric, Numerics};
    ELLIPTIC_LOG.with(|l| l.borrow_mut().clear());
    let mut m = Material::default();
    let b = m.bond.as_mut().unwrap();
    b.envelope = Envelope::Elliptic;
    b.strength.scatter.shear = Some(Distribution::Uniform {
        min: 2.0e5,
        max: 9.0e5,
    });
    b.strength.scatter.traction = Some(Distribution::Uniform {
        min: 1.0e5,
        max: 6.0e5,
    });
    let fabric = Fabric {
        directions: 60,
        cells_per_direction: 2,
        ..Fabric::default()
    };
    let n = Numerics {
        threads: 1,
        ..Numerics::default()
    };
    let mut modes = [0usize; 3];
    for de in [[1e-4, -5e-5, 0.0], [-1e-4, 2e-4, 0.0], [2e-5, 0.0, 1e-4]] {
        let mut model = crate::Model::new(m.clone(), fabric.clone(), n.clone()).unwrap();
        for _ in 0..200 {
            if model.strain_increment(de).is_err() {
                break;
            }
        }
        for f in model.failures() {
            modes[f.mode.index()] += 1;
        }
    }
    let log = ELLIPTIC_LOG.with(|l| l.borrow().clone());
    assert!(log.len() > 100, "{} located failures", log.len());
    assert!(modes.iter().all(|&k| k > 0), "every mode: {modes:?}");
    let mut worst = 0.0f64;
    for [f, t, rnc, rnt, rs] in log {
        let (a, b) = elliptic_terms(f, t, rnc, rnt, rs);
        worst = worst.max((a + b - 1.0).abs());
    }
    eprintln!("largest |g − 1| at a located elliptic failure: {worst:.2e}");
    assert!(worst < 1e-9, "{worst}");
}
