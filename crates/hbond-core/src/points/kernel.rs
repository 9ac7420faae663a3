//! The cell increment of [`crate::cell::Cell::advance`], generic over the
//! number type, so that one code gives both the end-of-step state (with
//! `f64`) and its exact derivative with respect to the length increments
//! (with [`Dual`], forward-mode differentiation).
//!
//! Every operation on the values is the one of `cell.rs`, in the same order:
//! IEEE addition and multiplication are commutative, so `x * 2.0` is
//! `2.0 * x` bit for bit, and the values of the `Dual` instantiation equal
//! those of the `f64` one, which equal [`crate::cell::Cell::advance`]. The
//! tests pin this: `Points` equals `Model` bit for bit along bonded,
//! sliding and failing paths, with and without the tangent.
//!
//! The derivative follows every located event (docs/theory.md §9.1,
//! eq. (49)): the fraction `s` at which a limit is crossed depends on the
//! increment, and so do the lengths, angle and forces interpolated there. A
//! force snapped to a strength is a constant. The equilibrium corrections
//! (§5.6, eqs. (30)–(31)) are differentiated like the first pass.

use crate::cell::{Cell, Failures, EQUILIBRIUM_TOL, NO_FAILURES};
use crate::contact::{ContactLaw, ContactState, FailureMode, Slip};
use crate::params::Scheme;
use std::ops::{Add, Div, Mul, Neg, Sub};

/// A number the kernel computes with: `f64`, or a [`Dual`].
pub(crate) trait Num:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + Add<f64, Output = Self>
    + Sub<f64, Output = Self>
    + Mul<f64, Output = Self>
    + Div<f64, Output = Self>
{
    /// A constant.
    fn c(x: f64) -> Self;
    /// The value.
    fn v(self) -> f64;
    /// `(sin x, cos x)`.
    fn sin_cos(self) -> (Self, Self);
    /// `f64::max` on the values (NaN loses).
    fn max(self, o: Self) -> Self;
    /// `f64::min` on the values (NaN loses).
    fn min(self, o: Self) -> Self;
    /// Turn `(sin α, cos α)` by a small `d` (`|d| < 1e-2`), as
    /// [`Cell::turn_alpha`] does.
    fn turn(sa: Self, ca: Self, d: Self) -> (Self, Self);
}

/// The Taylor series of [`Cell::turn_alpha`]: `(sin d, cos d)`.
#[inline(always)]
fn small_sin_cos(d: f64) -> (f64, f64) {
    let d2 = d * d;
    let sd = d * (1.0 - d2 / 6.0 * (1.0 - d2 / 20.0 * (1.0 - d2 / 42.0)));
    let cd = 1.0 - d2 / 2.0 * (1.0 - d2 / 12.0 * (1.0 - d2 / 30.0 * (1.0 - d2 / 56.0)));
    (sd, cd)
}

impl Num for f64 {
    #[inline(always)]
    fn c(x: f64) -> Self {
        x
    }
    #[inline(always)]
    fn v(self) -> f64 {
        self
    }
    #[inline(always)]
    fn sin_cos(self) -> (Self, Self) {
        f64::sin_cos(self)
    }
    #[inline(always)]
    fn max(self, o: Self) -> Self {
        f64::max(self, o)
    }
    #[inline(always)]
    fn min(self, o: Self) -> Self {
        f64::min(self, o)
    }
    #[inline(always)]
    fn turn(s: Self, c: Self, d: Self) -> (Self, Self) {
        let (sd, cd) = small_sin_cos(d);
        (s * cd + c * sd, c * cd - s * sd)
    }
}

/// A value and its derivatives with respect to the two length increments
/// `(δl1, δl2)` of a cell.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Dual {
    /// The value.
    pub(crate) v: f64,
    /// `∂/∂δl1`, `∂/∂δl2`.
    pub(crate) d: [f64; 2],
}

impl Dual {
    /// The independent variable `k` (0: `δl1`, 1: `δl2`) of value `v`.
    #[inline(always)]
    pub(crate) fn var(v: f64, k: usize) -> Dual {
        let mut d = [0.0; 2];
        d[k] = 1.0;
        Dual { v, d }
    }
}

impl Add for Dual {
    type Output = Dual;
    #[inline(always)]
    fn add(self, o: Dual) -> Dual {
        Dual {
            v: self.v + o.v,
            d: [self.d[0] + o.d[0], self.d[1] + o.d[1]],
        }
    }
}
impl Sub for Dual {
    type Output = Dual;
    #[inline(always)]
    fn sub(self, o: Dual) -> Dual {
        Dual {
            v: self.v - o.v,
            d: [self.d[0] - o.d[0], self.d[1] - o.d[1]],
        }
    }
}
impl Mul for Dual {
    type Output = Dual;
    #[inline(always)]
    fn mul(self, o: Dual) -> Dual {
        Dual {
            v: self.v * o.v,
            d: [
                self.d[0] * o.v + self.v * o.d[0],
                self.d[1] * o.v + self.v * o.d[1],
            ],
        }
    }
}
impl Div for Dual {
    type Output = Dual;
    #[inline(always)]
    fn div(self, o: Dual) -> Dual {
        let v = self.v / o.v;
        let r = 1.0 / o.v;
        Dual {
            v,
            d: [(self.d[0] - v * o.d[0]) * r, (self.d[1] - v * o.d[1]) * r],
        }
    }
}
impl Neg for Dual {
    type Output = Dual;
    #[inline(always)]
    fn neg(self) -> Dual {
        Dual {
            v: -self.v,
            d: [-self.d[0], -self.d[1]],
        }
    }
}
impl Add<f64> for Dual {
    type Output = Dual;
    #[inline(always)]
    fn add(self, o: f64) -> Dual {
        Dual {
            v: self.v + o,
            d: self.d,
        }
    }
}
impl Sub<f64> for Dual {
    type Output = Dual;
    #[inline(always)]
    fn sub(self, o: f64) -> Dual {
        Dual {
            v: self.v - o,
            d: self.d,
        }
    }
}
impl Mul<f64> for Dual {
    type Output = Dual;
    #[inline(always)]
    fn mul(self, o: f64) -> Dual {
        Dual {
            v: self.v * o,
            d: [self.d[0] * o, self.d[1] * o],
        }
    }
}
impl Div<f64> for Dual {
    type Output = Dual;
    #[inline(always)]
    fn div(self, o: f64) -> Dual {
        Dual {
            v: self.v / o,
            d: [self.d[0] / o, self.d[1] / o],
        }
    }
}

impl Num for Dual {
    #[inline(always)]
    fn c(x: f64) -> Self {
        Dual { v: x, d: [0.0; 2] }
    }
    #[inline(always)]
    fn v(self) -> f64 {
        self.v
    }
    #[inline(always)]
    fn sin_cos(self) -> (Self, Self) {
        let (s, c) = self.v.sin_cos();
        (
            Dual {
                v: s,
                d: [self.d[0] * c, self.d[1] * c],
            },
            Dual {
                v: c,
                d: [-self.d[0] * s, -self.d[1] * s],
            },
        )
    }
    #[inline(always)]
    fn max(self, o: Self) -> Self {
        let v = self.v.max(o.v);
        if self.v.is_nan() || (o.v > self.v) {
            Dual { v, d: o.d }
        } else {
            Dual { v, d: self.d }
        }
    }
    #[inline(always)]
    fn min(self, o: Self) -> Self {
        let v = self.v.min(o.v);
        if self.v.is_nan() || (o.v < self.v) {
            Dual { v, d: o.d }
        } else {
            Dual { v, d: self.d }
        }
    }
    #[inline(always)]
    fn turn(s: Self, c: Self, d: Self) -> (Self, Self) {
        let (sd, cd) = small_sin_cos(d.v);
        let sv = s.v * cd + c.v * sd;
        let cv = c.v * cd - s.v * sd;
        // d(sin(α + δ)) = cos(α + δ) (dα + dδ); the Taylor series are sin δ
        // and cos δ to rounding.
        let mut ds = [0.0; 2];
        let mut dc = [0.0; 2];
        for k in 0..2 {
            ds[k] = s.d[k] * cd + c.d[k] * sd + cv * d.d[k];
            dc[k] = c.d[k] * cd - s.d[k] * sd - sv * d.d[k];
        }
        (Dual { v: sv, d: ds }, Dual { v: cv, d: dc })
    }
}

/// The form of row 3 of the cell system.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Form {
    Stick,
    Slide(f64),
}

/// An event located inside a pass.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Event {
    Fail(u8, FailureMode),
    Coulomb(f64),
    Lose(u8),
}

/// Solution `(δd1, δd2, δα)` of the 3×3 system.
#[derive(Clone, Copy, Debug)]
struct Inc<T> {
    dd1: T,
    dd2: T,
    da: T,
}

/// `cell.rs`'s `up`, on values.
#[inline(always)]
fn upf(a0: f64, a1: f64, thr: f64) -> f64 {
    if a1 >= thr && a0 <= thr && a1 > a0 {
        ((thr - a0) / (a1 - a0)).clamp(0.0, 1.0)
    } else {
        f64::INFINITY
    }
}

#[inline(always)]
fn downf(a0: f64, a1: f64, thr: f64) -> f64 {
    upf(-a0, -a1, -thr)
}

/// Fraction `s ∈ [0, 1]` at which `a0 + s (a1 − a0)` reaches `thr` going up
/// (docs/theory.md eq. (49)), with its derivative.
#[inline(always)]
fn up<T: Num>(a0: T, a1: T, thr: f64) -> T {
    let (x0, x1) = (a0.v(), a1.v());
    if x1 >= thr && x0 <= thr && x1 > x0 {
        let s = (T::c(thr) - a0) / (a1 - a0);
        // f64::clamp(0, 1).
        if s.v() < 0.0 {
            T::c(0.0)
        } else if s.v() > 1.0 {
            T::c(1.0)
        } else {
            s
        }
    } else {
        T::c(f64::INFINITY)
    }
}

#[inline(always)]
fn down<T: Num>(a0: T, a1: T, thr: f64) -> T {
    up(-a0, -a1, -thr)
}

/// A cell over the number type `T`: the fields of [`Cell`].
#[derive(Clone, Copy, Debug)]
pub(crate) struct GCell<T> {
    d1: T,
    d2: T,
    alpha: T,
    sa: T,
    ca: T,
    fn1: T,
    ft1: T,
    fn2: T,
    d0_1: T,
    d0_2: T,
    c1: ContactState,
    c2: ContactState,
    collapsed: bool,
    failed1: Option<FailureMode>,
    failed2: Option<FailureMode>,
}

impl<T: Num> GCell<T> {
    /// The cell `c`, every derivative zero.
    #[inline(always)]
    pub(crate) fn from_cell(c: &Cell) -> Self {
        GCell {
            d1: T::c(c.d1),
            d2: T::c(c.d2),
            alpha: T::c(c.alpha),
            sa: T::c(c.sa),
            ca: T::c(c.ca),
            fn1: T::c(c.fn1),
            ft1: T::c(c.ft1),
            fn2: T::c(c.fn2),
            d0_1: T::c(c.d0_1),
            d0_2: T::c(c.d0_2),
            c1: c.c1,
            c2: c.c2,
            collapsed: c.collapsed,
            failed1: c.failed1,
            failed2: c.failed2,
        }
    }

    /// The values, as a [`Cell`].
    #[inline(always)]
    pub(crate) fn value(&self) -> Cell {
        Cell {
            d1: self.d1.v(),
            d2: self.d2.v(),
            alpha: self.alpha.v(),
            sa: self.sa.v(),
            ca: self.ca.v(),
            fn1: self.fn1.v(),
            ft1: self.ft1.v(),
            fn2: self.fn2.v(),
            d0_1: self.d0_1.v(),
            d0_2: self.d0_2.v(),
            c1: self.c1,
            c2: self.c2,
            collapsed: self.collapsed,
            failed1: self.failed1,
            failed2: self.failed2,
        }
    }

    #[inline(always)]
    fn set_alpha(&mut self, a: T) {
        self.alpha = a;
        (self.sa, self.ca) = a.sin_cos();
    }

    #[inline(always)]
    fn turn_alpha(&mut self, d: T) {
        if d.v().abs() < 1e-2 {
            (self.sa, self.ca) = T::turn(self.sa, self.ca, d);
            self.alpha = self.alpha + d;
        } else {
            self.set_alpha(self.alpha + d);
        }
    }

    #[inline(always)]
    fn l1(&self) -> T {
        self.d2 + self.d1 * 2.0 * self.ca
    }

    #[inline(always)]
    fn l2(&self) -> T {
        self.d1 * 2.0 * self.sa
    }

    #[inline(always)]
    fn residual(&self, law: &ContactLaw) -> T {
        if self.collapsed {
            return T::c(0.0);
        }
        let (s, c) = (self.sa, self.ca);
        self.fn2 - self.fn1 * c - self.ft1 * (s + law.g)
    }

    #[inline(always)]
    fn force_scale(&self) -> f64 {
        self.fn1
            .v()
            .abs()
            .max(self.ft1.v().abs())
            .max(self.fn2.v().abs())
    }

    /// `((σV)nn, (σV)tt)` of [`Cell::sigma_v`] (docs/theory.md eqs. (35), (39)).
    #[inline(always)]
    pub(crate) fn sigma_v(&self, law: &ContactLaw) -> (T, T) {
        let (mut nn, mut tt) = (T::c(0.0), T::c(0.0));
        if !self.collapsed {
            let (s, c) = (self.sa, self.ca);
            nn = self.d1 * 4.0 * (self.fn1 * c * c + self.ft1 * s * c) + self.fn2 * 2.0 * self.d2;
            tt = self.d1 * 4.0 * (self.fn1 * s * s - self.ft1 * s * c);
        }
        let two_r = 2.0 * law.radius;
        let (l1, l2) = (self.l1(), self.l2());
        if l1.v() < two_r {
            nn = nn + (T::c(two_r) - l1) * law.kn_broken * l1;
        }
        if l2.v() < two_r {
            tt = tt + (T::c(two_r) - l2) * (2.0 * law.kn_broken) * l2;
        }
        (nn, tt)
    }

    #[inline(always)]
    fn stiffness(&self, law: &ContactLaw) -> (f64, f64, f64) {
        let (kn1, kt1) = law.stiffness(self.c1);
        let (kn2, _) = law.stiffness(self.c2);
        (kn1, kt1, kn2)
    }

    #[inline(always)]
    fn solve(
        &self,
        law: &ContactLaw,
        form: Form,
        dl1: T,
        dl2: T,
        corrected: bool,
    ) -> Option<Inc<T>> {
        let (kn1, kt1, kn2) = self.stiffness(law);
        let (s, c) = (self.sa, self.ca);
        let sg = s + law.g;
        let (a31, a33, mut b3) = match form {
            Form::Stick => (
                c * kn1,
                self.fn1 * s - self.ft1 * c - self.d1 * kt1 * sg,
                T::c(0.0),
            ),
            Form::Slide(xi) => {
                let extra = sg * (self.fn1 * (xi * law.mu) - self.ft1);
                (
                    (c + sg * (xi * law.mu)) * kn1,
                    self.fn1 * s - self.ft1 * c,
                    extra,
                )
            }
        };
        if !corrected {
            b3 = T::c(0.0);
        } else {
            b3 = b3 - self.residual(law);
        }
        let inv_s = T::c(1.0) / s;
        let p1 = dl2 * 0.5 * inv_s;
        let q1 = -self.d1 * c * inv_s;
        let p2 = dl1 - c * 2.0 * p1;
        let q2 = self.d1 * 2.0 * inv_s;
        let den = a31 * q1 - q2 * kn2 + a33;
        if den.v() == 0.0 || !den.v().is_finite() {
            return None;
        }
        let da = (b3 - a31 * p1 + p2 * kn2) / den;
        Some(Inc {
            dd1: p1 + q1 * da,
            dd2: p2 + q2 * da,
            da,
        })
    }

    #[inline(always)]
    fn choose_and_solve(
        &mut self,
        law: &ContactLaw,
        dl1: T,
        dl2: T,
        restick: bool,
    ) -> Option<(Form, Inc<T>)> {
        if let ContactState::Broken(slip @ (Slip::Positive | Slip::Negative)) = self.c1 {
            let xi = slip.xi();
            if !restick {
                return Some((
                    Form::Slide(xi),
                    self.solve(law, Form::Slide(xi), dl1, dl2, true)?,
                ));
            }
            let stick = self.solve(law, Form::Stick, dl1, dl2, true)?;
            let dft = law.kt_broken * self.d1.v() * stick.da.v();
            if xi * dft < 0.0 {
                self.c1 = ContactState::Broken(Slip::Stick);
                return Some((Form::Stick, stick));
            }
            let slide = self.solve(law, Form::Slide(xi), dl1, dl2, true)?;
            return Some((Form::Slide(xi), slide));
        }
        let x = self.solve(law, Form::Stick, dl1, dl2, true)?;
        Some((Form::Stick, x))
    }

    #[inline(always)]
    fn trial_forces(&self, law: &ContactLaw, form: Form, x: &Inc<T>) -> (T, T, T) {
        let (kn1, kt1, kn2) = self.stiffness(law);
        let fn1 = self.fn1 - x.dd1 * kn1;
        let fn2 = self.fn2 - x.dd2 * kn2;
        let ft1 = match form {
            Form::Stick => self.ft1 + self.d1 * kt1 * x.da,
            Form::Slide(xi) => fn1 * (xi * law.mu),
        };
        (fn1, ft1, fn2)
    }

    #[inline(always)]
    fn first_event(&self, law: &ContactLaw, form: Form, t: (T, T, T)) -> Option<(T, Event)> {
        let (fn1t, ft1t, fn2t) = t;
        let mut best = (T::c(f64::INFINITY), Event::Lose(1));
        let mut consider = |s: T, e: Event| {
            if s.v() < best.0.v() {
                best = (s, e);
            }
        };
        match self.c1 {
            ContactState::Bonded => {
                consider(
                    up(self.fn1, fn1t, law.rnc),
                    Event::Fail(1, FailureMode::Compression),
                );
                consider(
                    down(self.fn1, fn1t, -law.rnt),
                    Event::Fail(1, FailureMode::Traction),
                );
                consider(
                    up(self.ft1, ft1t, law.rs),
                    Event::Fail(1, FailureMode::Shear),
                );
                consider(
                    down(self.ft1, ft1t, -law.rs),
                    Event::Fail(1, FailureMode::Shear),
                );
            }
            ContactState::Broken(_) => {
                consider(down(self.fn1, fn1t, 0.0), Event::Lose(1));
                if form == Form::Stick {
                    let mu = law.mu;
                    consider(
                        up(self.ft1 - self.fn1 * mu, ft1t - fn1t * mu, 0.0),
                        Event::Coulomb(1.0),
                    );
                    consider(
                        up(-self.ft1 - self.fn1 * mu, -ft1t - fn1t * mu, 0.0),
                        Event::Coulomb(-1.0),
                    );
                }
            }
            ContactState::Open => {}
        }
        match self.c2 {
            ContactState::Bonded => {
                consider(
                    up(self.fn2, fn2t, law.rnc),
                    Event::Fail(2, FailureMode::Compression),
                );
                consider(
                    down(self.fn2, fn2t, -law.rnt),
                    Event::Fail(2, FailureMode::Traction),
                );
            }
            ContactState::Broken(_) => consider(down(self.fn2, fn2t, 0.0), Event::Lose(2)),
            ContactState::Open => {}
        }
        if best.0.v() <= 1.0 {
            Some(best)
        } else {
            None
        }
    }

    #[inline]
    fn collapse(&mut self) {
        self.collapsed = true;
        self.fn1 = T::c(0.0);
        self.ft1 = T::c(0.0);
        self.fn2 = T::c(0.0);
        if self.c1.is_sliding() {
            self.c1 = ContactState::Broken(Slip::Stick);
        }
    }

    #[inline]
    fn coulomb_cap(&mut self, law: &ContactLaw) {
        let limit = self.fn1 * law.mu;
        if self.ft1.v().abs() > limit.v() {
            let xi = if self.ft1.v() > 0.0 { 1.0 } else { -1.0 };
            self.ft1 = limit * xi;
            self.c1 = ContactState::Broken(if xi > 0.0 {
                Slip::Positive
            } else {
                Slip::Negative
            });
        }
    }

    #[inline]
    fn apply(&mut self, law: &ContactLaw, ev: Event, snap: bool) -> Option<u8> {
        match ev {
            Event::Fail(k, mode) => {
                if k == 1 {
                    self.failed1 = Some(mode);
                } else {
                    self.failed2 = Some(mode);
                }
                match mode {
                    FailureMode::Compression => {
                        if k == 1 {
                            if snap {
                                self.fn1 = T::c(law.rnc);
                            }
                            self.d0_1 = self.d1 + self.fn1 / law.kn_broken;
                            self.c1 = ContactState::Broken(Slip::Stick);
                            self.coulomb_cap(law);
                        } else {
                            if snap {
                                self.fn2 = T::c(law.rnc);
                            }
                            self.d0_2 = self.d2 + self.fn2 / law.kn_broken;
                            self.c2 = ContactState::Broken(Slip::Stick);
                        }
                    }
                    FailureMode::Traction => {
                        if k == 1 {
                            self.d0_1 = T::c(2.0 * law.radius);
                            self.c1 = ContactState::Open;
                        } else {
                            self.d0_2 = T::c(2.0 * law.radius);
                            self.c2 = ContactState::Open;
                        }
                        self.collapse();
                    }
                    FailureMode::Shear => {
                        if snap {
                            self.ft1 = if self.ft1.v() >= 0.0 {
                                T::c(law.rs)
                            } else {
                                T::c(-law.rs)
                            };
                        }
                        if self.fn1.v() > 0.0 {
                            self.d0_1 = self.d1 + self.fn1 / law.kn_broken;
                            self.c1 = ContactState::Broken(Slip::Stick);
                            self.coulomb_cap(law);
                        } else {
                            self.d0_1 = T::c(2.0 * law.radius);
                            self.c1 = ContactState::Open;
                            self.collapse();
                        }
                    }
                }
                Some(k)
            }
            Event::Coulomb(xi) => {
                self.ft1 = self.fn1 * (xi * law.mu);
                self.c1 = ContactState::Broken(if xi > 0.0 {
                    Slip::Positive
                } else {
                    Slip::Negative
                });
                None
            }
            Event::Lose(k) => {
                if k == 1 {
                    self.c1 = ContactState::Open;
                } else {
                    self.c2 = ContactState::Open;
                }
                self.collapse();
                None
            }
        }
    }

    /// `cell.rs`'s `settle`.
    fn settle(
        &mut self,
        law: &ContactLaw,
        before: (f64, f64, f64),
        done: f64,
        span: f64,
        fails: &mut Failures,
    ) {
        for _ in 0..4 {
            if self.collapsed {
                return;
            }
            let (fn1, ft1, fn2) = (self.fn1.v(), self.ft1.v(), self.fn2.v());
            let ev = match self.c1 {
                ContactState::Bonded if fn1 >= law.rnc => Some((
                    upf(before.0, fn1, law.rnc),
                    Event::Fail(1, FailureMode::Compression),
                )),
                ContactState::Bonded if fn1 <= -law.rnt => Some((
                    downf(before.0, fn1, -law.rnt),
                    Event::Fail(1, FailureMode::Traction),
                )),
                ContactState::Bonded if ft1.abs() >= law.rs => {
                    let s = upf(before.1.abs(), ft1.abs(), law.rs);
                    Some((s, Event::Fail(1, FailureMode::Shear)))
                }
                ContactState::Broken(_) if fn1 < 0.0 => Some((1.0, Event::Lose(1))),
                ContactState::Broken(Slip::Stick) if ft1.abs() > law.mu * fn1 => {
                    Some((1.0, Event::Coulomb(if ft1 > 0.0 { 1.0 } else { -1.0 })))
                }
                _ => None,
            };
            let ev = ev.or(match self.c2 {
                ContactState::Bonded if fn2 >= law.rnc => Some((
                    upf(before.2, fn2, law.rnc),
                    Event::Fail(2, FailureMode::Compression),
                )),
                ContactState::Bonded if fn2 <= -law.rnt => Some((
                    downf(before.2, fn2, -law.rnt),
                    Event::Fail(2, FailureMode::Traction),
                )),
                ContactState::Broken(_) if fn2 < 0.0 => Some((1.0, Event::Lose(2))),
                _ => None,
            });
            let Some((s, ev)) = ev else { return };
            if let Some(k) = self.apply(law, ev, false) {
                let s = if s.is_finite() { s } else { 1.0 };
                fails[k as usize - 1] = done + s * span;
            }
        }
    }

    #[inline(always)]
    fn collapsed_increment(&self, dl1: T, dl2: T) -> (T, T) {
        let (s, c) = (self.sa, self.ca);
        let dd1 = dl2 * 0.5 / s;
        (dd1, dl1 - c * 2.0 * dd1)
    }

    #[inline(always)]
    fn closing_length(law: &ContactLaw, state: ContactState, d0: T) -> T {
        if state == ContactState::Bonded {
            T::c(2.0 * law.radius)
        } else {
            d0
        }
    }

    #[inline(always)]
    fn recontact_fraction(&self, law: &ContactLaw, dd1: T, dd2: T) -> Option<T> {
        let mut a = T::c(0.0);
        let mut b = T::c(1.0);
        for (d, dd, d0) in [
            (self.d1, dd1, Self::closing_length(law, self.c1, self.d0_1)),
            (self.d2, dd2, Self::closing_length(law, self.c2, self.d0_2)),
        ] {
            if dd.v() == 0.0 {
                if d.v() > d0.v() {
                    return None;
                }
            } else {
                let sk = (d0 - d) / dd;
                if dd.v() < 0.0 {
                    a = a.max(sk);
                } else {
                    b = b.min(sk);
                }
            }
        }
        if a.v() <= b.v() && a.v() <= 1.0 && b.v() >= 0.0 {
            Some(a.max(T::c(0.0)))
        } else {
            None
        }
    }

    #[inline]
    fn reform(&mut self) {
        self.collapsed = false;
        if self.c1 == ContactState::Open {
            self.c1 = ContactState::Broken(Slip::Stick);
        }
        if self.c2 == ContactState::Open {
            self.c2 = ContactState::Broken(Slip::Stick);
        }
        self.fn1 = T::c(0.0);
        self.ft1 = T::c(0.0);
        self.fn2 = T::c(0.0);
        self.d0_1 = self.d1;
        self.d0_2 = self.d2;
    }

    /// [`Cell::advance`]: the increment `(δl1, δl2)`, then the equilibrium
    /// corrections. Returns the failure fractions.
    pub(crate) fn advance(&mut self, law: &ContactLaw, dl1: T, dl2: T) -> Failures {
        let mut fails = NO_FAILURES;
        self.passes(law, dl1, dl2, &mut fails, false);
        for _ in 0..law.corrections {
            if self.collapsed
                || self.residual(law).v().abs() <= EQUILIBRIUM_TOL * self.force_scale()
            {
                break;
            }
            let (kept, kept_fails) = (*self, fails);
            if !self.correct(law) {
                self.passes(law, T::c(0.0), T::c(0.0), &mut fails, true);
            }
            if !self.admissible() {
                (*self, fails) = (kept, kept_fails);
                break;
            }
        }
        fails
    }

    #[inline]
    fn admissible(&self) -> bool {
        self.collapsed
            || (self.d1.v() > 0.0
                && self.d2.v() > 0.0
                && self.alpha.v() > 0.0
                && self.alpha.v() < std::f64::consts::PI)
    }

    #[inline(always)]
    fn correct(&mut self, law: &ContactLaw) -> bool {
        let form = match self.c1 {
            ContactState::Broken(slip @ (Slip::Positive | Slip::Negative)) => {
                Form::Slide(slip.xi())
            }
            _ => Form::Stick,
        };
        let Some(x) = self.solve(law, form, T::c(0.0), T::c(0.0), true) else {
            return false;
        };
        let trial = self.trial_forces(law, form, &x);
        if self.first_event(law, form, trial).is_some() {
            return false;
        }
        self.d1 = self.d1 + x.dd1;
        self.d2 = self.d2 + x.dd2;
        self.turn_alpha(x.da);
        (self.fn1, self.ft1, self.fn2) = trial;
        true
    }

    /// The event loop of one increment (`cell.rs`'s `passes`).
    fn passes(&mut self, law: &ContactLaw, dl1: T, dl2: T, fails: &mut Failures, correction: bool) {
        let mut done = T::c(0.0);
        let mut collapsed_here = false;
        let event_scheme = law.scheme == Scheme::Event;
        let mut pass = 0usize;
        let at = |done: f64| if correction { 1.0 } else { done };
        loop {
            let last = !event_scheme || pass >= law.max_events;
            pass += 1;
            let span = T::c(1.0) - done;
            let (pl1, pl2) = (span * dl1, span * dl2);
            if self.collapsed {
                let (dd1, dd2) = self.collapsed_increment(pl1, pl2);
                let hexagon = |c: &Self, s: &T| {
                    c.d1.v() + s.v() * dd1.v() > 0.0 && c.d2.v() + s.v() * dd2.v() > 0.0
                };
                if law.recontact && !last {
                    if let Some(s) = self
                        .recontact_fraction(law, dd1, dd2)
                        .filter(|s| hexagon(self, s))
                    {
                        if s.v() > 0.0 || !collapsed_here {
                            self.d1 = self.d1 + s * dd1;
                            self.d2 = self.d2 + s * dd2;
                            self.reform();
                            if s.v() >= 1.0 {
                                return;
                            }
                            done = done + s * span;
                            continue;
                        }
                    }
                }
                self.d1 = self.d1 + dd1;
                self.d2 = self.d2 + dd2;
                if law.recontact
                    && last
                    && !collapsed_here
                    && self.d1.v() > 0.0
                    && self.d2.v() > 0.0
                    && self.recontact_fraction(law, T::c(0.0), T::c(0.0)).is_some()
                {
                    self.reform();
                }
                return;
            }
            let solved = self.choose_and_solve(law, pl1, pl2, !correction);
            let inside_out = !correction
                && solved.as_ref().is_some_and(|(_, x)| {
                    let a = self.alpha.v() + x.da.v();
                    self.d1.v() + x.dd1.v() <= 0.0
                        || self.d2.v() + x.dd2.v() <= 0.0
                        || a <= 0.0
                        || a >= std::f64::consts::PI
                });
            let Some((form, x)) = solved.filter(|_| !inside_out) else {
                let (dd1, dd2) = self.collapsed_increment(pl1, pl2);
                self.d1 = self.d1 + dd1;
                self.d2 = self.d2 + dd2;
                self.collapse();
                return;
            };
            let before = (self.fn1, self.ft1, self.fn2);
            let trial = self.trial_forces(law, form, &x);
            let mut at_end = last;
            if !last {
                if let Some((s, ev)) = self.first_event(law, form, trial) {
                    at_end = true;
                    if s.v() < 1.0 {
                        self.d1 = self.d1 + s * x.dd1;
                        self.d2 = self.d2 + s * x.dd2;
                        self.turn_alpha(s * x.da);
                        self.fn1 = self.fn1 + s * (trial.0 - before.0);
                        self.ft1 = match form {
                            Form::Stick => self.ft1 + s * (trial.1 - before.1),
                            Form::Slide(xi) => self.fn1 * (xi * law.mu),
                        };
                        self.fn2 = self.fn2 + s * (trial.2 - before.2);
                        let was_collapsed = self.collapsed;
                        if let Some(k) = self.apply(law, ev, true) {
                            fails[k as usize - 1] = at(done.v() + s.v() * span.v());
                        }
                        collapsed_here |= self.collapsed && !was_collapsed;
                        done = done + s * span;
                        continue;
                    }
                }
            }
            self.d1 = self.d1 + x.dd1;
            self.d2 = self.d2 + x.dd2;
            self.turn_alpha(x.da);
            self.fn1 = trial.0;
            self.ft1 = trial.1;
            self.fn2 = trial.2;
            if at_end {
                let (d, sp) = if correction {
                    (1.0, 0.0)
                } else {
                    (done.v(), span.v())
                };
                let b = (before.0.v(), before.1.v(), before.2.v());
                self.settle(law, b, d, sp, fails);
            }
            return;
        }
    }
}
