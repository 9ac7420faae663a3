//! The strengths of a cell's bonds and the failure envelopes: the
//! independent limits of docs/theory.md eq. (17) and the elliptic envelope
//! of §13.4 (eq. (73)), with the crossing of the ellipse inside a pass
//! (eq. (49)).

use crate::contact::{ContactLaw, FailureMode};
use crate::num::Num;

/// The strengths of one cell's two bonds \[N\] (docs/theory.md §4.1 and
/// §13). The four inclined contacts of a cell are images of one another
/// by the cell's symmetry, so they share bond 1's strengths; the two axial
/// contacts share bond 2's. Contact 2 carries no tangential force, so bond
/// 2 has no shear limit here.
/// Over the kernel's lanes (crate::cell_arrays), one strength per lane.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Limits<T = f64> {
    /// `Rnc` of bond 1.
    pub rnc1: T,
    /// `Rnt` of bond 1.
    pub rnt1: T,
    /// `Rs` of bond 1.
    pub rs1: T,
    /// `Rnc` of bond 2.
    pub rnc2: T,
    /// `Rnt` of bond 2.
    pub rnt2: T,
}

impl Limits {
    /// The strengths of the law, the same for every cell.
    #[inline(always)]
    pub fn uniform(law: &ContactLaw) -> Limits {
        Limits {
            rnc1: law.rnc,
            rnt1: law.rnt,
            rs1: law.rs,
            rnc2: law.rnc,
            rnt2: law.rnt,
        }
    }

    /// Every strength times `f` (a material point's strength factor); `f = 1`
    /// returns the limits unchanged.
    #[inline(always)]
    pub fn scaled(self, f: f64) -> Limits {
        if f == 1.0 {
            return self;
        }
        Limits {
            rnc1: self.rnc1 * f,
            rnt1: self.rnt1 * f,
            rs1: self.rs1 * f,
            rnc2: self.rnc2 * f,
            rnt2: self.rnt2 * f,
        }
    }
}

/// The two terms `((Fn/Rn)², (Ft/Rs)²)` of the elliptic envelope
/// (docs/theory.md eq. (73)), with `Rn = Rnc` for `Fn ≥ 0` and `Rnt` for
/// `Fn < 0`. A zero force gives a zero term, even against a zero strength.
#[inline]
pub fn elliptic_terms(fnv: f64, ft: f64, rnc: f64, rnt: f64, rs: f64) -> (f64, f64) {
    let rn = if fnv >= 0.0 { rnc } else { rnt };
    let n = if fnv == 0.0 { 0.0 } else { (fnv / rn).powi(2) };
    let t = if ft == 0.0 { 0.0 } else { (ft / rs).powi(2) };
    (n, t)
}

/// The failure mode on the elliptic envelope (docs/theory.md eq. (74)):
/// shear when the shear term is the larger, otherwise compression or
/// traction by the sign of `Fn`.
#[inline]
pub fn elliptic_mode(fnv: f64, ft: f64, rnc: f64, rnt: f64, rs: f64) -> FailureMode {
    let (n, t) = elliptic_terms(fnv, ft, rnc, rnt, rs);
    if t > n {
        FailureMode::Shear
    } else if fnv >= 0.0 {
        FailureMode::Compression
    } else {
        FailureMode::Traction
    }
}

/// The first fraction `s ∈ [0, 1]` at which the straight path from
/// `(Fn, Ft) = a` to `b` leaves the elliptic envelope (docs/theory.md
/// eqs. (75)–(76)), or infinity. The path is split where `Fn` changes
/// sign (the envelope changes its normal semi-axis there); on each piece
/// the envelope function is a quadratic in `s`, whose exit root is taken
/// in the cancellation-free form. A start on or beyond the envelope that
/// moves outward fails at once.
pub fn elliptic_crossing(a: (f64, f64), b: (f64, f64), rnc: f64, rnt: f64, rs: f64) -> f64 {
    crossing(a, b, rnc, rnt, rs)
}

/// [`elliptic_crossing`] over the kernel's number type: with [`crate::num::Dual`]
/// the fraction carries its derivative.
#[inline]
pub(super) fn crossing<T: Num>(a: (T, T), b: (T, T), rnc: f64, rnt: f64, rs: f64) -> T {
    let (dn, dt) = (b.0 - a.0, b.1 - a.1);
    let split = if (a.0.v() < 0.0) != (b.0.v() < 0.0) && dn.v() != 0.0 {
        clamp01(-a.0 / dn)
    } else {
        T::c(1.0)
    };
    let inv2 = |r: f64| 1.0 / (r * r);
    for (sa, sb) in [(T::c(0.0), split), (split, T::c(1.0))] {
        if sb.v() < sa.v() || (sa.v() > 0.0 && sb.v() <= sa.v()) {
            continue;
        }
        let fa = a.0 + sa * dn;
        let ta = a.1 + sa * dt;
        let fm = a.0.v() + 0.5 * (sa.v() + sb.v()) * dn.v();
        let rn = if fm >= 0.0 { rnc } else { rnt };
        // A zero strength fails as soon as its force is not zero.
        if (rn == 0.0 && fm != 0.0) || (rs == 0.0 && (ta.v() != 0.0 || dt.v() != 0.0)) {
            return sa;
        }
        let (in2, is2) = (inv2(rn), inv2(rs));
        let qa = dn * dn * in2 + dt * dt * is2;
        let qb = (fa * dn * in2 + ta * dt * is2) * 2.0;
        let qc = fa * fa * in2 + ta * ta * is2 - 1.0;
        if qc.v() >= 0.0 {
            if qb.v() > 0.0 {
                return sa;
            }
            continue;
        }
        if qa.v() <= 0.0 {
            continue;
        }
        let root = (qb * qb - qa * 4.0 * qc).sqrt();
        let t = if qb.v() >= 0.0 {
            -qc * 2.0 / (qb + root)
        } else {
            (root - qb) / (qa * 2.0)
        };
        if t.v() <= (sb - sa).v() {
            return clamp01(sa + t);
        }
    }
    T::c(f64::INFINITY)
}

/// `f64::clamp(x, 0, 1)` on the value; the derivative of a clamped value is 0.
#[inline(always)]
pub(super) fn clamp01<T: Num>(s: T) -> T {
    if s.v() < 0.0 {
        T::c(0.0)
    } else if s.v() > 1.0 {
        T::c(1.0)
    } else {
        s
    }
}

#[cfg(test)]
thread_local! {
    /// Every elliptic failure located by the kernel: `(Fn, Ft, Rnc, Rnt, Rs)`
    /// at the instant of failure (unit tests only).
    pub(crate) static ELLIPTIC_LOG: std::cell::RefCell<Vec<[f64; 5]>> =
        const { std::cell::RefCell::new(Vec::new()) };
}
