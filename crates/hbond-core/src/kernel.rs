//! The one-cell kernel: an H-cell's state, its residual-corrected 3×3
//! system, its bond limits and event stepping.
//!
//! # Mechanics (docs/theory.md §2–6, §9.1)
//!
//! Sections and equation numbers below are those of `docs/theory.md`.
//!
//! A cell of six grains has two contact types: contact 1 (four contacts,
//! branch length `d1`, inclined by `α` from the cell axis `n`, forces `Fn1`,
//! `Ft1`) and contact 2 (two contacts, length `d2` along `n`, force `Fn2`).
//! Its lengths are `l1 = d2 + 2 d1 cos α` and `l2 = 2 d1 sin α` (eq. (4)).
//!
//! An increment imposes `δl1`, `δl2` (§2.2, eqs. (7)–(8)). The unknowns
//! `x = (δd1, δd2, δα)` solve the cell system (§5.3, eq. (24))
//!
//! ```text
//! 2 cos α δd1 + δd2 − 2 d1 sin α δα = δl1
//! 2 sin α δd1       + 2 d1 cos α δα = δl2
//! a31 δd1 − kn2 δd2 + a33 δα        = b3
//! ```
//!
//! where rows 1–2 are the compatibility relations (eq. (9)) and row 3 is the
//! linearised, residual-corrected equilibrium of grain 2,
//! `R = Fn2 − Fn1 cos α − Ft1 (sin α + g)` (§5.1–5.2, eqs. (22)–(23)), in its
//! stick form (`a31 = kn1 cos α`, `a33 = Fn1 sin α − Ft1 cos α − kt1 d1 (sin α + g)`,
//! `b3 = −R`, eq. (25)) or its slide form (`Ft1 + δFt1 = ξ μ (Fn1 + δFn1)`,
//! eq. (26)). Rows 1–2 are eliminated by hand (eqs. (27)–(28)), so a solve
//! is a handful of flops. After the increment, up to
//! `numerics.equilibrium_corrections` Newton passes at fixed lengths restore
//! the equilibrium (§5.6, eqs. (30)–(31)).
//!
//! Within an increment the linearised response is linear, so the first
//! event (a bond reaching a strength, the Coulomb limit, a Broken contact's
//! force reaching 0, a collapsed cell's contacts closing) is located by
//! linear interpolation (§9.1, eq. (49)); the cell advances to it, changes
//! state (§3.3, §4.2, §6, eqs. (18)–(19), (33)–(34)) and solves again for
//! the rest ([`Scheme::Event`]). [`Scheme::Plain`] applies the whole
//! increment, then tests the limits (§9.2). A collapsed cell follows its
//! lengths with `δα = 0` (§6.1, eq. (32)); its stress, with the secondary
//! contacts, is eq. (39) (§6.3, §7.3).

//!
//! # One kernel, two number types
//!
//! The kernel is written once, generic over [`Num`]: `Cell<f64>` (the
//! default, [`Cell`]) advances a cell, and `Cell<Dual>` advances it and
//! differentiates the whole increment with respect to `(δl1, δl2)`, which
//! gives the consistent tangent of docs/theory.md §9.7 (eq. (58)). The
//! derivative follows every located event (eq. (49)): the fraction `s` at
//! which a limit is crossed depends on the increment, and so do the lengths,
//! angle and forces interpolated there; a force snapped to a strength is a
//! constant. The values of `Cell<Dual>` are those of `Cell<f64>` bit for bit.
//!
//! Where each concern lives: this module holds one cell's state and its
//! system; `limits` its bonds' strengths and the failure envelopes
//! ([`Limits`], eqs. (17), (73)); `events` the event stepping of one
//! increment (eq. (49), §6, §5.6);
//! [`crate::cell_arrays`] stores the cells as structure-of-arrays and advances
//! them chunk by chunk (eqs. (6)–(8), (40), (58)–(59)), for [`crate::Model`]
//! and [`crate::Points`] alike; [`crate::num`] holds the number types.
//! The branch-free pieces (the cell system, the trial forces, the residual,
//! the list of limits of eq. (49)) are written over [`Arith`], so that
//! `lanes` runs them on several cells at once for the increments that meet
//! no event, and falls back to [`Cell::advance_with`] for the others; a
//! lane's result is the one-cell result bit for bit, its derivatives but for
//! the sign of a zero (docs/theory.md §9.1).

use crate::contact::{ContactLaw, ContactState, FailureMode, Slip};
use crate::num::{Arith, Num, Over};
use crate::params::{Envelope, Scheme};

mod events;
mod limits;

#[cfg(test)]
use limits::ELLIPTIC_LOG;
use limits::{clamp01, crossing};
pub use limits::{elliptic_crossing, elliptic_mode, elliptic_terms, Limits};

/// The state of one cell, over the number type `T` (module docs). Plain
/// data: the structure-of-arrays [`crate::cell_arrays::CellArrays`] stores each
/// field in its own array, and the kernel loads one cell into this struct,
/// advances it and stores it back.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cell<T = f64> {
    /// Branch length of contact 1 \[m\].
    pub d1: T,
    /// Branch length of contact 2 \[m\].
    pub d2: T,
    /// Opening angle `α` \[rad\].
    pub alpha: T,
    /// `sin α`, kept with `α` (the kernel's hot path avoids recomputing it).
    pub sa: T,
    /// `cos α`.
    pub ca: T,
    /// Normal force of contact 1 \[N\], compression positive.
    pub fn1: T,
    /// Tangential force of contact 1 \[N\].
    pub ft1: T,
    /// Normal force of contact 2 \[N\].
    pub fn2: T,
    /// Zero-force length of contact 1 when Broken or Open \[m\].
    pub d0_1: T,
    /// Zero-force length of contact 2 when Broken or Open \[m\].
    pub d0_2: T,
    /// State of contact 1.
    pub c1: ContactState,
    /// State of contact 2 (never sliding).
    pub c2: ContactState,
    /// The cell has an Open contact and carries no stress (docs/theory.md §6.1).
    pub collapsed: bool,
    /// How bond 1 failed, if it did.
    pub failed1: Option<FailureMode>,
    /// How bond 2 failed, if it did.
    pub failed2: Option<FailureMode>,
}

/// What happened to a cell's bonds during one increment: the fraction of the
/// increment at which bond 1 and bond 2 failed, or a negative value.
pub type Failures = [f64; 2];

/// No failure in this increment.
pub const NO_FAILURES: Failures = [-1.0, -1.0];

/// Relative equilibrium tolerance `|R| / max|F|` of the end-of-increment
/// corrections (docs/theory.md eq. (31)).
pub const EQUILIBRIUM_TOL: f64 = 1e-12;

/// Solution `(δd1, δd2, δα)` of the 3×3 system.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Increment<T = f64> {
    /// `δd1`.
    pub dd1: T,
    /// `δd2`.
    pub dd2: T,
    /// `δα`.
    pub da: T,
}

/// Rows 1–2 of the cell system solved for `δd1 = p1 + q1 δα`,
/// `δd2 = p2 + q2 δα` (docs/theory.md eqs. (27)–(28)); `p` is `None` at
/// fixed lengths, where `p1 = p2 = 0`. `q1`, `q2` are of the state's number
/// type `T`, `p1`, `p2` of the increments' `U` ([`Over`]).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Rows<T, U = T> {
    /// `(p1, p2)`.
    pub(crate) p: Option<(U, U)>,
    /// `q1`.
    pub(crate) q1: T,
    /// `q2`.
    pub(crate) q2: T,
}

/// `(kn1, kt1, kn2)`: the stiffnesses of the contacts in their states
/// (docs/theory.md eqs. (11)–(12)).
pub(crate) type Stiffness = (f64, f64, f64);

/// The form of row 3 of the cell system.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Form {
    Stick,
    Slide(f64),
}

/// An event located inside a pass.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Event {
    Fail(u8, FailureMode),
    Coulomb(f64),
    Lose(u8),
}

/// Fraction `s ∈ [0, 1]` at which `a0 + s (a1 − a0)` reaches `thr` going
/// up (docs/theory.md eq. (49)), with its derivative; infinity when it
/// does not.
#[inline(always)]
fn up<T: Num>(a0: T, a1: T, thr: T) -> T {
    let (x0, x1) = (a0.v(), a1.v());
    if crosses(x0, x1, thr.v()) {
        clamp01((thr - a0) / (a1 - a0))
    } else {
        T::c(f64::INFINITY)
    }
}

/// True when `x0 → x1` reaches `thr` going up within the pass: the
/// condition under which [`up`] is a fraction in `[0, 1]`.
#[inline(always)]
pub(crate) fn crosses(x0: f64, x1: f64, thr: f64) -> bool {
    x1 >= thr && x0 <= thr && x1 > x0
}

/// [`up`] on values: the fraction recorded for a failure found at the end
/// of a pass (its derivative is not used).
#[inline(always)]
fn upf(a0: f64, a1: f64, thr: f64) -> f64 {
    up(a0, a1, thr)
}

#[inline(always)]
fn downf(a0: f64, a1: f64, thr: f64) -> f64 {
    up(-a0, -a1, -thr)
}

/// The form of row 3 for a cell whose contact 1 is in state `c1`.
#[inline(always)]
pub(crate) fn form_of(c1: ContactState) -> Form {
    match c1 {
        ContactState::Broken(slip @ (Slip::Positive | Slip::Negative)) => Form::Slide(slip.xi()),
        _ => Form::Stick,
    }
}

/// `(nn, tt)` of [`Cell::contact_sigma_v`] with the secondary contacts of
/// a cell of lengths `(l1, l2)` added (docs/theory.md eq. (39)): a length
/// below `2r` brings its two grains into an unbonded contact.
#[inline(always)]
pub(crate) fn secondary_sigma_v<T: Num>(
    law: &ContactLaw,
    mut nn: T,
    mut tt: T,
    l1: T,
    l2: T,
) -> (T, T) {
    let two_r = 2.0 * law.radius;
    if l1.v() < two_r {
        nn = nn + (T::c(two_r) - l1) * law.kn_broken * l1;
    }
    if l2.v() < two_r {
        tt = tt + (T::c(two_r) - l2) * (2.0 * law.kn_broken) * l2;
    }
    (nn, tt)
}

impl Cell<f64> {
    /// The initial cell: `d1 = d2 = 2r`, `α = α0`, no force (docs/theory.md eq. (5)).
    pub(crate) fn initial(law: &ContactLaw, alpha0: f64) -> Cell {
        let two_r = 2.0 * law.radius;
        let state = if law.bonded {
            ContactState::Bonded
        } else {
            ContactState::Broken(Slip::Stick)
        };
        Cell {
            d1: two_r,
            d2: two_r,
            alpha: alpha0,
            sa: alpha0.sin(),
            ca: alpha0.cos(),
            fn1: 0.0,
            ft1: 0.0,
            fn2: 0.0,
            d0_1: two_r,
            d0_2: two_r,
            c1: state,
            c2: state,
            collapsed: false,
            failed1: None,
            failed2: None,
        }
    }

    /// Local tangent `∂((σV)nn, (σV)tt)/∂(l1, l2)` of the current state,
    /// with the secondary contacts (docs/theory.md §9.7, eqs. (60)–(61)).
    /// Rows: nn, tt; columns: l1, l2.
    pub(crate) fn local_tangent(&self, law: &ContactLaw) -> [[f64; 2]; 2] {
        let mut m = [[0.0; 2]; 2];
        if !self.collapsed {
            let form = form_of(self.c1);
            let (kn1, kt1, kn2) = self.stiffness(law);
            let (s, c) = (self.sa, self.ca);
            for (j, (dl1, dl2)) in [(1.0, 0.0), (0.0, 1.0)].into_iter().enumerate() {
                let Some(x) = self.solve(law, form, dl1, dl2, false) else {
                    continue;
                };
                let dfn1 = -kn1 * x.dd1;
                let dfn2 = -kn2 * x.dd2;
                let dft1 = match form {
                    Form::Stick => kt1 * self.d1 * x.da,
                    Form::Slide(xi) => xi * law.mu * dfn1,
                };
                let (f1, t1) = (self.fn1, self.ft1);
                let cc = c * c - s * s;
                m[0][j] = 4.0 * x.dd1 * (f1 * c * c + t1 * s * c)
                    + 4.0
                        * self.d1
                        * (dfn1 * c * c + dft1 * s * c + (-2.0 * f1 * s * c + t1 * cc) * x.da)
                    + 2.0 * dfn2 * self.d2
                    + 2.0 * self.fn2 * x.dd2;
                m[1][j] = 4.0 * x.dd1 * (f1 * s * s - t1 * s * c)
                    + 4.0
                        * self.d1
                        * (dfn1 * s * s - dft1 * s * c + (2.0 * f1 * s * c - t1 * cc) * x.da);
            }
        }
        let two_r = 2.0 * law.radius;
        let (l1, l2) = (self.l1(), self.l2());
        if l1 < two_r {
            m[0][0] += law.kn_broken * (two_r - 2.0 * l1);
        }
        if l2 < two_r {
            m[1][1] += 2.0 * law.kn_broken * (two_r - 2.0 * l2);
        }
        m
    }
}

/// The branch-free mechanics of a cell, over every number type of the
/// kernel, the lanes of [`crate::num::Lanes`] included.
impl<T: Arith> Cell<T> {
    /// Cell length along `n`: `l1 = d2 + 2 d1 cos α` (docs/theory.md eq. (4)).
    #[inline(always)]
    pub fn l1(&self) -> T {
        self.d2 + self.d1 * 2.0 * self.ca
    }

    /// Cell length along `t`: `l2 = 2 d1 sin α` (docs/theory.md eq. (4)).
    #[inline(always)]
    pub fn l2(&self) -> T {
        self.d1 * 2.0 * self.sa
    }

    /// Equilibrium residual `R = Fn2 − Fn1 cos α − Ft1 (sin α + g)`
    /// (docs/theory.md eq. (22)).
    #[inline(always)]
    pub fn residual(&self, law: &ContactLaw) -> T {
        if self.collapsed {
            return T::c(0.0);
        }
        let (s, c) = (self.sa, self.ca);
        self.fn2 - self.fn1 * c - self.ft1 * (s + law.g)
    }

    #[inline(always)]
    pub(crate) fn stiffness(&self, law: &ContactLaw) -> Stiffness {
        let (kn1, kt1) = law.stiffness(self.c1);
        let (kn2, _) = law.stiffness(self.c2);
        (kn1, kt1, kn2)
    }

    /// Rows 1–2 of the system solved for `δd1 = p1 + q1 δα` and
    /// `δd2 = p2 + q2 δα` (eqs. (27)–(28)), shared by both forms of row 3.
    #[inline(always)]
    pub(crate) fn rows12<U: Over<T>>(&self, dl1: U, dl2: U) -> Rows<T, U> {
        let (s, c) = (self.sa, self.ca);
        let inv_s = T::c(1.0) / s;
        let p1 = dl2 * 0.5 * inv_s;
        let q1 = -self.d1 * c * inv_s;
        let p2 = dl1 - p1 * (c * 2.0);
        let q2 = self.d1 * 2.0 * inv_s;
        Rows {
            p: Some((p1, p2)),
            q1,
            q2,
        }
    }

    /// [`Cell::rows12`] at fixed lengths (`δl1 = δl2 = 0`, an equilibrium
    /// correction of eq. (30)): `p1 = p2 = 0`, and the terms they would
    /// enter are not computed.
    #[inline(always)]
    pub(crate) fn rows12_fixed(&self) -> Rows<T> {
        let (s, c) = (self.sa, self.ca);
        let inv_s = T::c(1.0) / s;
        Rows {
            p: None,
            q1: -self.d1 * c * inv_s,
            q2: self.d1 * 2.0 * inv_s,
        }
    }

    /// Row 3 in its `form` (eqs. (25)–(26)) with rows 1–2 eliminated, as
    /// `(den, num)` with `δα = num / den` ([`Cell::increment`]).
    #[inline(always)]
    pub(crate) fn row3<U: Over<T>>(
        &self,
        law: &ContactLaw,
        (kn1, kt1, kn2): Stiffness,
        form: Form,
        rows: &Rows<T, U>,
        corrected: bool,
    ) -> (T, U) {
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
        let den = a31 * rows.q1 - rows.q2 * kn2 + a33;
        // `b3 − a31 p1 + p2 kn2`, with the terms of the increments first.
        let num = match rows.p {
            Some((p1, p2)) => -(p1 * a31) + b3 + p2 * kn2,
            None => U::from(b3),
        };
        (den, num)
    }

    /// The solution of the system from rows 1–2 and row 3's `(den, num)`:
    /// `δα = num / den` (meaningless where `den` is 0 or not finite).
    #[inline(always)]
    pub(crate) fn increment<U: Over<T>>(rows: &Rows<T, U>, (den, num): (T, U)) -> Increment<U> {
        let da = num / den;
        let (dd1, dd2) = (da * rows.q1, da * rows.q2);
        match rows.p {
            Some((p1, p2)) => Increment {
                dd1: p1 + dd1,
                dd2: p2 + dd2,
                da,
            },
            None => Increment { dd1, dd2, da },
        }
    }

    /// The trial forces `(Fn1, Ft1, Fn2)` at the end of the pass (docs/theory.md eq. (13)).
    #[inline(always)]
    pub(crate) fn trial_forces<U: Over<T>>(
        &self,
        law: &ContactLaw,
        (kn1, kt1, kn2): Stiffness,
        form: Form,
        x: &Increment<U>,
    ) -> (U, U, U) {
        // `F − k δd` and `Ft1 + kt1 d1 δα`, with the terms of the increments first.
        let fn1 = -(x.dd1 * kn1) + self.fn1;
        let fn2 = -(x.dd2 * kn2) + self.fn2;
        let ft1 = match form {
            Form::Stick => x.da * (self.d1 * kt1) + self.ft1,
            Form::Slide(xi) => fn1 * (xi * law.mu),
        };
        (fn1, ft1, fn2)
    }

    /// Every limit the pass can reach, in the order of precedence of
    /// [`Cell::first_event`], each as an upward crossing of `thr` by
    /// `a0 → a1` (a downward one is passed negated): `f(a0, a1, thr, event)`
    /// (docs/theory.md §9.1, eq. (49)). The elliptic envelope of a bonded
    /// contact 1 is left to the caller ([`crossing`]). `t` are the trial
    /// forces `(Fn1, Ft1, Fn2)` at the end of the pass.
    #[inline(always)]
    pub(crate) fn for_each_limit(
        &self,
        law: &ContactLaw,
        lim: &Limits<T>,
        form: Form,
        t: (T, T, T),
        mut f: impl FnMut(T, T, T, Event),
    ) {
        let (fn1t, ft1t, fn2t) = t;
        let zero = T::c(0.0);
        match self.c1 {
            ContactState::Bonded if matches!(law.envelope, Envelope::Elliptic) => {}
            ContactState::Bonded => {
                let shear = Event::Fail(1, FailureMode::Shear);
                f(
                    self.fn1,
                    fn1t,
                    lim.rnc1,
                    Event::Fail(1, FailureMode::Compression),
                );
                f(
                    -self.fn1,
                    -fn1t,
                    lim.rnt1,
                    Event::Fail(1, FailureMode::Traction),
                );
                f(self.ft1, ft1t, lim.rs1, shear);
                f(-self.ft1, -ft1t, lim.rs1, shear);
            }
            ContactState::Broken(_) => {
                f(-self.fn1, -fn1t, -zero, Event::Lose(1));
                if matches!(form, Form::Stick) {
                    let mu = law.mu;
                    let (a, b) = (self.ft1 - self.fn1 * mu, ft1t - fn1t * mu);
                    f(a, b, zero, Event::Coulomb(1.0));
                    let (a, b) = (-self.ft1 - self.fn1 * mu, -ft1t - fn1t * mu);
                    f(a, b, zero, Event::Coulomb(-1.0));
                }
            }
            ContactState::Open => {}
        }
        match self.c2 {
            ContactState::Bonded => {
                f(
                    self.fn2,
                    fn2t,
                    lim.rnc2,
                    Event::Fail(2, FailureMode::Compression),
                );
                f(
                    -self.fn2,
                    -fn2t,
                    lim.rnt2,
                    Event::Fail(2, FailureMode::Traction),
                );
            }
            ContactState::Broken(_) => f(-self.fn2, -fn2t, -zero, Event::Lose(2)),
            ContactState::Open => {}
        }
    }

    /// `((σV)nn, (σV)tt)` of the cell's own contacts (docs/theory.md
    /// eq. (35)), zero for a collapsed cell: [`Cell::sigma_v`] without the
    /// secondary contacts.
    #[inline(always)]
    pub(crate) fn contact_sigma_v(&self) -> (T, T) {
        if self.collapsed {
            return (T::c(0.0), T::c(0.0));
        }
        let (s, c) = (self.sa, self.ca);
        let nn = self.d1 * 4.0 * (self.fn1 * c * c + self.ft1 * s * c) + self.fn2 * 2.0 * self.d2;
        let tt = self.d1 * 4.0 * (self.fn1 * s * s - self.ft1 * s * c);
        (nn, tt)
    }

    /// Kinematics of a collapsed cell: the geometry follows `δl1`, `δl2` with
    /// `δα = 0` (docs/theory.md eq. (32)).
    #[inline(always)]
    pub(crate) fn collapsed_increment<U: Over<T>>(&self, dl1: U, dl2: U) -> (U, U) {
        let (s, c) = (self.sa, self.ca);
        let dd1 = dl2 * 0.5 / s;
        (dd1, dl1 - dd1 * (c * 2.0))
    }
}

impl<T: Copy> Cell<T> {
    /// The cell with `f` applied to each of its numbers (lengths, angle and
    /// its sine and cosine, forces, zero-force lengths), its states kept.
    #[inline(always)]
    pub(crate) fn map<U>(&self, f: impl Fn(T) -> U) -> Cell<U> {
        Cell {
            d1: f(self.d1),
            d2: f(self.d2),
            alpha: f(self.alpha),
            sa: f(self.sa),
            ca: f(self.ca),
            fn1: f(self.fn1),
            ft1: f(self.ft1),
            fn2: f(self.fn2),
            d0_1: f(self.d0_1),
            d0_2: f(self.d0_2),
            c1: self.c1,
            c2: self.c2,
            collapsed: self.collapsed,
            failed1: self.failed1,
            failed2: self.failed2,
        }
    }
}

impl<T: Num> Cell<T> {
    /// The cell `c` over the number type `T`, every derivative zero.
    #[inline(always)]
    pub(crate) fn lift(c: &Cell) -> Self {
        c.map(T::c)
    }

    /// The values, as a [`Cell`].
    #[inline(always)]
    pub(crate) fn value(&self) -> Cell {
        self.map(T::v)
    }

    /// Set `α` and its sine and cosine.
    #[inline(always)]
    pub(crate) fn set_alpha(&mut self, a: T) {
        self.alpha = a;
        (self.sa, self.ca) = a.sin_cos();
    }

    /// Turn `α` by `δ`, updating its sine and cosine by the addition
    /// formulas (a Taylor series for small `δ`: exact to rounding for
    /// `|δ| < 1e-2`, and no call to `sin_cos` in the hot path).
    #[inline(always)]
    pub(crate) fn turn_alpha(&mut self, d: T) {
        if d.v().abs() < 1e-2 {
            (self.sa, self.ca) = T::turn(self.sa, self.ca, d);
            self.alpha = self.alpha + d;
        } else {
            self.set_alpha(self.alpha + d);
        }
    }

    /// The largest force magnitude of the cell, the scale of its residual.
    #[inline(always)]
    pub fn force_scale(&self) -> f64 {
        self.fn1
            .v()
            .abs()
            .max(self.ft1.v().abs())
            .max(self.fn2.v().abs())
    }

    /// Meso-stress times volume in the cell frame, `((σV)nn, (σV)tt)`, with
    /// the secondary contacts (docs/theory.md eqs. (35), (39)).
    #[inline(always)]
    pub fn sigma_v(&self, law: &ContactLaw) -> (T, T) {
        let (nn, tt) = self.contact_sigma_v();
        secondary_sigma_v(law, nn, tt, self.l1(), self.l2())
    }

    /// Solve the 3×3 system for `(δl1, δl2)`, with the right-hand side of row
    /// 3 corrected by the residual when `corrected` is set. `None` when the
    /// system is singular (a mechanism). docs/theory.md eqs. (24)–(28).
    #[inline(always)]
    fn solve(
        &self,
        law: &ContactLaw,
        form: Form,
        dl1: T,
        dl2: T,
        corrected: bool,
    ) -> Option<Increment<T>> {
        let rows = self.rows12(dl1, dl2);
        self.solve_row3(law, self.stiffness(law), form, &rows, corrected)
    }

    /// [`Cell::row3`] solved; `None` when the system is singular.
    #[inline(always)]
    fn solve_row3(
        &self,
        law: &ContactLaw,
        k: Stiffness,
        form: Form,
        rows: &Rows<T>,
        corrected: bool,
    ) -> Option<Increment<T>> {
        let (den, num) = self.row3(law, k, form, rows, corrected);
        if den.v() == 0.0 || !den.v().is_finite() {
            return None;
        }
        Some(Self::increment(rows, (den, num)))
    }

    /// The form of row 3 for the next pass, and the solution. A sliding
    /// contact sticks again when the elastic trial reverses (docs/theory.md
    /// §5.5, eq. (29)).
    #[inline(always)]
    fn choose_and_solve(
        &mut self,
        law: &ContactLaw,
        dl1: T,
        dl2: T,
        restick: bool,
    ) -> Option<(Form, Increment<T>)> {
        let rows = self.rows12(dl1, dl2);
        // A sliding contact that sticks again keeps its stiffness (Broken).
        let k = self.stiffness(law);
        if let ContactState::Broken(slip @ (Slip::Positive | Slip::Negative)) = self.c1 {
            let xi = slip.xi();
            if restick {
                let stick = self.solve_row3(law, k, Form::Stick, &rows, true)?;
                let dft = law.kt_broken * self.d1.v() * stick.da.v();
                if xi * dft < 0.0 {
                    self.c1 = ContactState::Broken(Slip::Stick);
                    return Some((Form::Stick, stick));
                }
            }
            let slide = self.solve_row3(law, k, Form::Slide(xi), &rows, true)?;
            return Some((Form::Slide(xi), slide));
        }
        let x = self.solve_row3(law, k, Form::Stick, &rows, true)?;
        Some((Form::Stick, x))
    }
}

pub(crate) mod lanes;

#[cfg(test)]
mod tests;
