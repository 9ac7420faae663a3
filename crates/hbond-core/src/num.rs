//! The number types of the cell kernel: `f64` for the state, and [`Dual`]
//! for the state together with its derivatives with respect to a cell's two
//! length increments (forward-mode differentiation).
//!
//! The kernel of [`crate::cell`] is written once, generic over [`Num`]: the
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
    impl Sealed for super::Dual {}
}

/// A number the kernel computes with: `f64`, or a [`Dual`].
pub trait Num:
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
    /// The value.
    fn v(self) -> f64;
    /// `(sin x, cos x)`.
    fn sin_cos(self) -> (Self, Self);
    /// `f64::max` on the values (NaN loses).
    fn max(self, o: Self) -> Self;
    /// `f64::min` on the values (NaN loses).
    fn min(self, o: Self) -> Self;
    /// Turn `(sin α, cos α)` by a small `d` (`|d| < 1e-2`), as
    /// [`crate::cell::Cell::turn_alpha`] does.
    fn turn(sa: Self, ca: Self, d: Self) -> (Self, Self);
    /// The square root.
    fn sqrt(self) -> Self;
}

/// The Taylor series of [`crate::cell::Cell::turn_alpha`]: `(sin d, cos d)`
/// to `d⁷` and `d⁸` (truncation below 1e-22 for `|d| < 1e-2`), nested in
/// Horner's form with the reciprocals of the integers as constants:
/// multiplications only, no division in the hot path.
#[inline(always)]
fn small_sin_cos(d: f64) -> (f64, f64) {
    const R: [f64; 7] = [
        1.0 / 6.0,
        1.0 / 20.0,
        1.0 / 42.0,
        1.0 / 12.0,
        1.0 / 30.0,
        1.0 / 56.0,
        0.5,
    ];
    let d2 = d * d;
    let sd = d * (1.0 - d2 * R[0] * (1.0 - d2 * R[1] * (1.0 - d2 * R[2])));
    let cd = 1.0 - d2 * R[6] * (1.0 - d2 * R[3] * (1.0 - d2 * R[4] * (1.0 - d2 * R[5])));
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
    #[inline(always)]
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
}

/// A value and its derivatives with respect to the two length increments
/// `(δl1, δl2)` of a cell.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dual {
    /// The value.
    pub v: f64,
    /// `∂/∂δl1`, `∂/∂δl2`.
    pub d: [f64; 2],
}

impl Dual {
    /// The independent variable `k` (0: `δl1`, 1: `δl2`) of value `v`.
    #[inline(always)]
    pub fn var(v: f64, k: usize) -> Dual {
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
    #[inline(always)]
    fn sqrt(self) -> Self {
        let v = self.v.sqrt();
        let r = 0.5 / v;
        Dual {
            v,
            d: [self.d[0] * r, self.d[1] * r],
        }
    }
}
