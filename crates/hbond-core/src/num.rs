//! The number types of the cell kernel: `f64` for the state, and [`Dual`]
//! for the state together with its derivatives with respect to a cell's two
//! length increments (forward-mode differentiation).
//!
//! The kernel of [`crate::kernel`] is written once, generic over [`Num`]: the
//! `f64` instantiation advances a cell, the `Dual` instantiation advances it
//! and differentiates the whole increment, events included, which gives the
//! consistent tangent of docs/theory.md §9.7 (eq. (58)). The values of a
//! `Dual` computation are those of the `f64` one, operation by operation:
//! every arithmetic operation of `Dual` computes its value exactly as `f64`
//! does.

use std::ops::{Add, Div, Mul, Neg, Sub};

mod sealed {
    pub trait Sealed {}
    impl Sealed for f64 {}
    impl<T: super::Arith> Sealed for super::Dual<T> {}
    #[cfg(test)]
    impl Sealed for super::count::Flop {}
    impl Sealed for super::Lanes {}
}

/// The arithmetic every number type of the kernel has: `f64`, [`Dual`], and
/// the lanes [`Lanes`] of cells advanced together. The branch-free pieces of
/// the cell mechanics (the cell system, the trial forces, the residual, the
/// limit tests' operands) are written once over this trait.
pub trait Arith:
    sealed::Sealed
    + Copy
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
    /// Turn `(sin α, cos α)` by a small `d` (`|d| < 1e-2`), as
    /// [`crate::kernel::Cell::turn_alpha`] does.
    fn turn(sa: Self, ca: Self, d: Self) -> (Self, Self);
}

/// A number the kernel branches on: `f64`, or a [`Dual`] (its value).
pub trait Num: Arith {
    /// The value.
    fn v(self) -> f64;
    /// `(sin x, cos x)`.
    fn sin_cos(self) -> (Self, Self);
    /// `f64::max` on the values (NaN loses).
    fn max(self, o: Self) -> Self;
    /// `f64::min` on the values (NaN loses).
    fn min(self, o: Self) -> Self;
    /// The square root.
    fn sqrt(self) -> Self;
}

/// The Taylor series of [`crate::kernel::Cell::turn_alpha`]: `(sin d, cos d)`
/// to `d⁷` and `d⁸` (truncation below 1e-22 for `|d| < 1e-2`), nested in
/// Horner's form with the reciprocals of the integers as constants:
/// multiplications only, no division in the hot path.
#[inline(always)]
fn small_sin_cos<T: Arith>(d: T) -> (T, T) {
    const R: [f64; 7] = [
        1.0 / 6.0,
        1.0 / 20.0,
        1.0 / 42.0,
        1.0 / 12.0,
        1.0 / 30.0,
        1.0 / 56.0,
        0.5,
    ];
    let one = T::c(1.0);
    let d2 = d * d;
    let sd = d * (one - d2 * R[0] * (one - d2 * R[1] * (one - d2 * R[2])));
    let cd = one - d2 * R[6] * (one - d2 * R[3] * (one - d2 * R[4] * (one - d2 * R[5])));
    (sd, cd)
}

impl Arith for f64 {
    #[inline(always)]
    fn c(x: f64) -> Self {
        x
    }
    #[inline(always)]
    fn turn(s: Self, c: Self, d: Self) -> (Self, Self) {
        let (sd, cd) = small_sin_cos(d);
        (s * cd + c * sd, c * cd - s * sd)
    }
}

impl Num for f64 {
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
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
}

/// A value and its derivatives with respect to the two length increments
/// `(δl1, δl2)` of a cell; over [`Lanes`], one cell per lane.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dual<T = f64> {
    /// The value.
    pub v: T,
    /// `∂/∂δl1`, `∂/∂δl2`.
    pub d: [T; 2],
}

impl<T: Arith> Dual<T> {
    /// The independent variable `k` (0: `δl1`, 1: `δl2`) of value `v`.
    #[inline(always)]
    pub fn var(v: T, k: usize) -> Self {
        let mut d = [T::c(0.0); 2];
        d[k] = T::c(1.0);
        Dual { v, d }
    }
}

impl<T: Arith> Add for Dual<T> {
    type Output = Self;
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        Dual {
            v: self.v + o.v,
            d: [self.d[0] + o.d[0], self.d[1] + o.d[1]],
        }
    }
}
impl<T: Arith> Sub for Dual<T> {
    type Output = Self;
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        Dual {
            v: self.v - o.v,
            d: [self.d[0] - o.d[0], self.d[1] - o.d[1]],
        }
    }
}
impl<T: Arith> Mul for Dual<T> {
    type Output = Self;
    #[inline(always)]
    fn mul(self, o: Self) -> Self {
        Dual {
            v: self.v * o.v,
            d: [
                self.d[0] * o.v + self.v * o.d[0],
                self.d[1] * o.v + self.v * o.d[1],
            ],
        }
    }
}
impl<T: Arith> Div for Dual<T> {
    type Output = Self;
    #[inline(always)]
    fn div(self, o: Self) -> Self {
        let v = self.v / o.v;
        let r = T::c(1.0) / o.v;
        Dual {
            v,
            d: [(self.d[0] - v * o.d[0]) * r, (self.d[1] - v * o.d[1]) * r],
        }
    }
}
impl<T: Arith> Neg for Dual<T> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        Dual {
            v: -self.v,
            d: [-self.d[0], -self.d[1]],
        }
    }
}
/// `Dual` with a constant operand `o` (no derivatives) on the right: the
/// derivatives are moved (`+`, `−`) or scaled (`×`) by `o`.
macro_rules! dual_by_constant {
    ([$($g:tt)*] $t:ty, $rhs:ty) => {
        impl<$($g)*> Add<$rhs> for Dual<$t> {
            type Output = Self;
            #[inline(always)]
            fn add(self, o: $rhs) -> Self {
                Dual { v: self.v + o, d: self.d }
            }
        }
        impl<$($g)*> Sub<$rhs> for Dual<$t> {
            type Output = Self;
            #[inline(always)]
            fn sub(self, o: $rhs) -> Self {
                Dual { v: self.v - o, d: self.d }
            }
        }
        impl<$($g)*> Mul<$rhs> for Dual<$t> {
            type Output = Self;
            #[inline(always)]
            fn mul(self, o: $rhs) -> Self {
                Dual { v: self.v * o, d: [self.d[0] * o, self.d[1] * o] }
            }
        }
    };
}
dual_by_constant!([T: Arith] T, f64);
dual_by_constant!([] Lanes, Lanes);

impl<T: Arith> Div<f64> for Dual<T> {
    type Output = Self;
    #[inline(always)]
    fn div(self, o: f64) -> Self {
        Dual {
            v: self.v / o,
            d: [self.d[0] / o, self.d[1] / o],
        }
    }
}

impl<T: Num> Num for Dual<T> {
    #[inline(always)]
    fn v(self) -> f64 {
        self.v.v()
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
        if self.v.v().is_nan() || (o.v.v() > self.v.v()) {
            Dual { v, d: o.d }
        } else {
            Dual { v, d: self.d }
        }
    }
    #[inline(always)]
    fn min(self, o: Self) -> Self {
        let v = self.v.min(o.v);
        if self.v.v().is_nan() || (o.v.v() < self.v.v()) {
            Dual { v, d: o.d }
        } else {
            Dual { v, d: self.d }
        }
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        let v = self.v.sqrt();
        let r = T::c(0.5) / v;
        Dual {
            v,
            d: [self.d[0] * r, self.d[1] * r],
        }
    }
}

impl<T: Arith> Arith for Dual<T> {
    #[inline(always)]
    fn c(x: f64) -> Self {
        Dual {
            v: T::c(x),
            d: [T::c(0.0); 2],
        }
    }
    #[inline(always)]
    fn turn(s: Self, c: Self, d: Self) -> (Self, Self) {
        let (sd, cd) = small_sin_cos(d.v);
        let sv = s.v * cd + c.v * sd;
        let cv = c.v * cd - s.v * sd;
        // d(sin(α + δ)) = cos(α + δ) (dα + dδ); the Taylor series are sin δ
        // and cos δ to rounding.
        let ds = std::array::from_fn(|k| s.d[k] * cd + c.d[k] * sd + cv * d.d[k]);
        let dc = std::array::from_fn(|k| c.d[k] * cd - s.d[k] * sd - sv * d.d[k]);
        (Dual { v: sv, d: ds }, Dual { v: cv, d: dc })
    }
}

/// A number type `Self` that combines with numbers of type `T` into itself:
/// `T` itself, or `Dual<Lanes>` over [`Lanes`]. The cell system's first
/// pass (docs/theory.md eqs. (24)–(28)) takes the state as `T` and the
/// length increments as `Self`: over `Dual<Lanes>`, only what depends on
/// the increments carries derivatives (the begin state has none).
///
/// Over a `T` value `a` (no derivatives), `Dual` operations compute the
/// terms of the `Dual`–`Dual` operation whose derivative factors are not
/// those zeros: the values are the same bit for bit, and the derivatives
/// too, but for the sign of a zero.
pub trait Over<T>:
    Arith
    + Add<T, Output = Self>
    + Sub<T, Output = Self>
    + Mul<T, Output = Self>
    + Div<T, Output = Self>
    + From<T>
{
}

impl<T, U> Over<T> for U where
    U: Arith
        + Add<T, Output = U>
        + Sub<T, Output = U>
        + Mul<T, Output = U>
        + Div<T, Output = U>
        + From<T>
{
}

impl From<Lanes> for Dual<Lanes> {
    #[inline(always)]
    fn from(v: Lanes) -> Self {
        Dual {
            v,
            d: [Lanes::c(0.0); 2],
        }
    }
}

impl Div<Lanes> for Dual<Lanes> {
    type Output = Self;
    /// As [`Dual`] division, `(d − v · 0) / o` computed as `d · (1 / o)`.
    #[inline(always)]
    fn div(self, o: Lanes) -> Self {
        let r = Lanes::c(1.0) / o;
        Dual {
            v: self.v / o,
            d: [self.d[0] * r, self.d[1] * r],
        }
    }
}

/// The number of cells a [`Lanes`] value holds.
pub const LANES: usize = 4;

/// One value per cell of [`LANES`] cells advanced together, operation by
/// operation: every operation is the `f64` operation on each lane, so a lane
/// computes exactly what [`f64`] computes for its cell (no fused
/// multiply-add: Rust never contracts). The compiler maps the lanes onto the
/// vector registers of the target (crate::cell_arrays's lane path).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Lanes(pub [f64; LANES]);

/// One flag per lane, each all ones or all zeros: the layout of a vector
/// comparison, so that the compiler keeps the lanes' tests in vector
/// registers (compare, and, or, blend) instead of testing lane by lane.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Mask(pub [u64; LANES]);

// `Mask::any` and `Mask::all` are written for four lanes.
const _: () = assert!(LANES == 4);

impl Mask {
    /// No lane set.
    pub const NONE: Mask = Mask([0; LANES]);

    /// The lanes `l` for which `f(l)` holds.
    #[inline(always)]
    pub fn from_fn(f: impl Fn(usize) -> bool) -> Mask {
        Mask(std::array::from_fn(|l| if f(l) { u64::MAX } else { 0 }))
    }

    /// The lanes where `f(a, b)` holds, lane by lane.
    #[inline(always)]
    pub fn cmp(a: Lanes, b: Lanes, f: impl Fn(f64, f64) -> bool) -> Mask {
        Mask::from_fn(|l| f(a.0[l], b.0[l]))
    }

    /// Whether lane `l` is set.
    #[inline(always)]
    pub fn get(self, l: usize) -> bool {
        self.0[l] != 0
    }

    /// `self | o`.
    #[inline(always)]
    pub fn or(self, o: Mask) -> Mask {
        Mask(std::array::from_fn(|l| self.0[l] | o.0[l]))
    }

    /// `self & o`.
    #[inline(always)]
    pub fn and(self, o: Mask) -> Mask {
        Mask(std::array::from_fn(|l| self.0[l] & o.0[l]))
    }

    /// `self & !o`.
    #[inline(always)]
    pub fn and_not(self, o: Mask) -> Mask {
        Mask(std::array::from_fn(|l| self.0[l] & !o.0[l]))
    }

    /// `!self`.
    #[inline(always)]
    pub fn not(self) -> Mask {
        Mask(self.0.map(|x| !x))
    }

    /// Whether any lane is set.
    #[inline(always)]
    pub fn any(self) -> bool {
        (self.0[0] | self.0[1] | self.0[2] | self.0[3]) != 0
    }

    /// Whether every lane is set.
    #[inline(always)]
    pub fn all(self) -> bool {
        (self.0[0] & self.0[1] & self.0[2] & self.0[3]) == u64::MAX
    }

    /// `a` in the set lanes, `b` in the others.
    #[inline(always)]
    pub fn select(self, a: Lanes, b: Lanes) -> Lanes {
        Lanes(std::array::from_fn(|l| {
            f64::from_bits((a.0[l].to_bits() & self.0[l]) | (b.0[l].to_bits() & !self.0[l]))
        }))
    }
}

macro_rules! lanes_op {
    ($tr:ident, $f:ident, $op:tt) => {
        impl $tr for Lanes {
            type Output = Lanes;
            #[inline(always)]
            fn $f(self, o: Lanes) -> Lanes {
                Lanes(std::array::from_fn(|k| self.0[k] $op o.0[k]))
            }
        }
        impl $tr<f64> for Lanes {
            type Output = Lanes;
            #[inline(always)]
            fn $f(self, o: f64) -> Lanes {
                Lanes(std::array::from_fn(|k| self.0[k] $op o))
            }
        }
    };
}
lanes_op!(Add, add, +);
lanes_op!(Sub, sub, -);
lanes_op!(Mul, mul, *);
lanes_op!(Div, div, /);

impl Neg for Lanes {
    type Output = Lanes;
    #[inline(always)]
    fn neg(self) -> Lanes {
        Lanes(self.0.map(|x| -x))
    }
}

impl Arith for Lanes {
    #[inline(always)]
    fn c(x: f64) -> Self {
        Lanes([x; LANES])
    }
    #[inline(always)]
    fn turn(s: Self, c: Self, d: Self) -> (Self, Self) {
        let (sd, cd) = small_sin_cos(d);
        (s * cd + c * sd, c * cd - s * sd)
    }
}

impl Lanes {
    /// `|x|` lane by lane.
    #[inline(always)]
    pub fn abs(self) -> Lanes {
        Lanes(self.0.map(f64::abs))
    }

    /// `f64::max` lane by lane.
    #[inline(always)]
    pub fn max(self, o: Lanes) -> Lanes {
        Lanes(std::array::from_fn(|k| self.0[k].max(o.0[k])))
    }
}

/// A number that counts the floating-point operations done on it (tests:
/// the operations per cell update of docs/theory.md §9.1).
#[cfg(test)]
pub(crate) mod count {
    use super::{small_sin_cos, Arith, Num};
    use std::ops::{Add, Div, Mul, Neg, Sub};

    thread_local! {
        /// Additions, subtractions, multiplications, divisions and square
        /// roots so far (a sine and cosine count one each).
        pub(crate) static OPS: std::cell::Cell<u64> = const { std::cell::Cell::new(0) };
    }

    fn tick() {
        OPS.with(|o| o.set(o.get() + 1));
    }

    /// An `f64` whose operations are counted in [`OPS`].
    #[derive(Clone, Copy, Debug, PartialEq)]
    pub(crate) struct Flop(pub(crate) f64);

    macro_rules! counted {
        ($tr:ident, $f:ident, $op:tt) => {
            impl $tr for Flop {
                type Output = Flop;
                fn $f(self, o: Flop) -> Flop {
                    tick();
                    Flop(self.0 $op o.0)
                }
            }
            impl $tr<f64> for Flop {
                type Output = Flop;
                fn $f(self, o: f64) -> Flop {
                    tick();
                    Flop(self.0 $op o)
                }
            }
        };
    }
    counted!(Add, add, +);
    counted!(Sub, sub, -);
    counted!(Mul, mul, *);
    counted!(Div, div, /);

    impl Neg for Flop {
        type Output = Flop;
        fn neg(self) -> Flop {
            Flop(-self.0)
        }
    }

    impl Arith for Flop {
        fn c(x: f64) -> Self {
            Flop(x)
        }
        fn turn(s: Self, c: Self, d: Self) -> (Self, Self) {
            let (sd, cd) = small_sin_cos(d);
            (s * cd + c * sd, c * cd - s * sd)
        }
    }

    impl Num for Flop {
        fn v(self) -> f64 {
            self.0
        }
        fn sin_cos(self) -> (Self, Self) {
            tick();
            tick();
            let (s, c) = self.0.sin_cos();
            (Flop(s), Flop(c))
        }
        fn max(self, o: Self) -> Self {
            Flop(self.0.max(o.0))
        }
        fn min(self, o: Self) -> Self {
            Flop(self.0.min(o.0))
        }
        fn sqrt(self) -> Self {
            tick();
            Flop(self.0.sqrt())
        }
    }
}
