//! Cells advanced [`LANES`] at a time: the common increment, with no event.
//!
//! Most increments of most cells cross no limit: a bonded or broken cell
//! solves its system once (twice when sliding, for the re-stick test of
//! docs/theory.md eq. (29)), moves, and restores its equilibrium in a few
//! corrections (eqs. (30)–(31)); a collapsed cell follows its lengths
//! (eq. (32)). Cells in the same discrete state (the states of their two
//! contacts, or collapsed) run these steps together, one cell per lane of
//! [`Lanes`], through the very functions of [`Cell`] that the one-cell path
//! calls ([`Cell::rows12`], [`Cell::row3`], [`Cell::trial_forces`],
//! [`Cell::for_each_limit`], [`Cell::residual`]). Each lane performs the
//! `f64` operations of its cell in the same order, so its result is the
//! one-cell result bit for bit. With the tangent (`Dual<Lanes>`), the first
//! pass takes the begin state as values, since it has no derivatives, and
//! only the increments and what follows from them carry derivatives
//! ([`crate::num::Over`]): the products by those zero derivatives are not
//! computed, so the values are still the one-cell values bit for bit, and
//! the derivatives too but for the sign of a zero.
//!
//! The path predicts that nothing happens, and checks it. A lane misses when
//! its cell meets anything else: a limit crossed inside the increment
//! (eq. (49)), a sliding contact that sticks again, a singular or
//! inside-out system, a turn of `α` beyond the Taylor range of
//! [`Cell::turn_alpha`], a correction that would cross a limit, or a
//! collapsed cell whose contacts may close (§6.2). A missed cell is left
//! untouched, and the caller advances it alone with [`Cell::advance_with`].
//! The elliptic envelope and the plain scheme always take the one-cell path.

use super::{form_of, Cell, Form, Limits, EQUILIBRIUM_TOL};
use crate::cell_arrays::CellChunk;
use crate::contact::{ContactLaw, ContactState, Slip};
use crate::num::{Arith, Dual, Lanes, Mask, Over, LANES};
use crate::params::{Envelope, Scheme};
use std::array::from_fn;
use std::f64::consts::PI;

/// The number types of the lanes: [`Lanes`] for the state, and
/// `Dual<Lanes>` for the state with its derivatives (the consistent
/// tangent, docs/theory.md eq. (58)).
pub(crate) trait Lane: Arith + Over<Lanes> {
    /// The values.
    fn value(self) -> Lanes;
    /// The independent variable `k` (0: `δl1`, 1: `δl2`) of values `v`.
    fn input(v: Lanes, k: usize) -> Self;
    /// `a` in the lanes of `m`, `b` in the others.
    fn select(m: &Mask, a: Self, b: Self) -> Self;
    /// Whether the type carries derivatives.
    const DUAL: bool;
    /// The derivatives with respect to `(δl1, δl2)` (zero for [`Lanes`]).
    fn derivatives(self) -> [Lanes; 2];
}

impl Lane for Lanes {
    #[inline(always)]
    fn select(m: &Mask, a: Self, b: Self) -> Self {
        m.select(a, b)
    }
    const DUAL: bool = false;
    #[inline(always)]
    fn derivatives(self) -> [Lanes; 2] {
        [Lanes::c(0.0); 2]
    }
    #[inline(always)]
    fn value(self) -> Lanes {
        self
    }
    #[inline(always)]
    fn input(v: Lanes, _: usize) -> Self {
        v
    }
}

impl Lane for Dual<Lanes> {
    #[inline(always)]
    fn select(m: &Mask, a: Self, b: Self) -> Self {
        Dual {
            v: Lanes::select(m, a.v, b.v),
            d: [
                Lanes::select(m, a.d[0], b.d[0]),
                Lanes::select(m, a.d[1], b.d[1]),
            ],
        }
    }
    const DUAL: bool = true;
    #[inline(always)]
    fn derivatives(self) -> [Lanes; 2] {
        self.d
    }
    #[inline(always)]
    fn value(self) -> Lanes {
        self.v
    }
    #[inline(always)]
    fn input(v: Lanes, k: usize) -> Self {
        Dual::var(v, k)
    }
}

/// The discrete states the lanes handle: contact 1 bonded, sticking or
/// sliding either way, times contact 2 bonded or broken; and collapsed.
const CLASSES: usize = 9;

/// The class of collapsed cells.
const COLLAPSED: usize = 8;

/// The most cells one call advances: a chunk of [`crate::cell_arrays`].
const MAX_CELLS: usize = crate::cell_arrays::WINDOW;

/// Whether the lane path serves the law: the event scheme, with events
/// located (`max_events ≥ 1`).
#[inline(always)]
pub(crate) fn applies(law: &ContactLaw) -> bool {
    matches!(law.scheme, Scheme::Event) && law.max_events >= 1
}

/// The contact states of a non-collapsed class.
#[inline(always)]
fn states(class: usize) -> (ContactState, ContactState) {
    let c1 = match class / 2 {
        0 => ContactState::Bonded,
        1 => ContactState::Broken(Slip::Stick),
        2 => ContactState::Broken(Slip::Positive),
        _ => ContactState::Broken(Slip::Negative),
    };
    let c2 = if class % 2 == 0 {
        ContactState::Bonded
    } else {
        ContactState::Broken(Slip::Stick)
    };
    (c1, c2)
}

/// The class of a cell, or `None` for the one-cell path.
#[inline(always)]
fn class(law: &ContactLaw, collapsed: bool, c1: ContactState, c2: ContactState) -> Option<usize> {
    if collapsed {
        return Some(COLLAPSED);
    }
    let a = match c1 {
        ContactState::Bonded if matches!(law.envelope, Envelope::Elliptic) => return None,
        ContactState::Bonded => 0,
        ContactState::Broken(Slip::Stick) => 1,
        ContactState::Broken(Slip::Positive) => 2,
        ContactState::Broken(Slip::Negative) => 3,
        ContactState::Open => return None,
    };
    let b = match c2 {
        ContactState::Bonded => 0,
        ContactState::Broken(Slip::Stick) => 1,
        _ => return None,
    };
    Some(2 * a + b)
}

/// The output of [`advance`] for each cell it advances: `(σV)nn, (σV)tt`
/// in the cell frame, with the secondary contacts (docs/theory.md eqs. (35),
/// (39)), and with `Dual<Lanes>` their derivatives with respect to
/// `(δl1, δl2)` (rows nn, tt; columns δl1, δl2; eq. (58)).
pub(crate) struct Out<'a> {
    /// Per cell: `((σV)nn, (σV)tt)`.
    pub(crate) sigma_v: &'a mut [(f64, f64)],
    /// Per cell: the derivatives, written with `Dual<Lanes>` only.
    pub(crate) dsigma: &'a mut [[[f64; 2]; 2]],
}

/// Advance the cells of the window `cells` (of `dl.len()` cells, as its
/// every array and `done`) that the lanes can, in place, by the length
/// increments `dl`, with strengths
/// `lim(j)`, over the number type `L`. `done[j]` is set for each cell
/// advanced (with no bond failure and no collapse), and `out` takes its
/// meso-stress; the others are left as they were.
#[inline(always)]
pub(crate) fn advance<L: Lane>(
    law: &ContactLaw,
    lim: impl Fn(usize) -> Limits,
    cells: &mut CellChunk<'_>,
    dl: &[(f64, f64)],
    done: &mut [bool],
    out: &mut Out<'_>,
) {
    let n = dl.len();
    assert!(n <= MAX_CELLS && done.len() == n && cells.d1.len() == n);
    let mut members = [[0u8; MAX_CELLS]; CLASSES];
    let mut count = [0usize; CLASSES];
    for j in 0..n {
        if let Some(k) = class(law, cells.collapsed[j], cells.c1[j], cells.c2[j]) {
            members[k][count[k]] = j as u8;
            count[k] += 1;
        }
    }
    for k in 0..CLASSES {
        for group in members[k][..count[k]].chunks(LANES) {
            // A short group repeats its last cell; the copies are not stored.
            let ix: [usize; LANES] = from_fn(|l| group[l.min(group.len() - 1)] as usize);
            let dl1 = L::input(Lanes(from_fn(|l| dl[ix[l]].0)), 0);
            let dl2 = L::input(Lanes(from_fn(|l| dl[ix[l]].1)), 1);
            let mut c0 = gather(cells, &ix);
            let (c, ok) = if k == COLLAPSED {
                c0.collapsed = true;
                let mut c = c0.map(L::from);
                let cl = |state: &[ContactState], d0: &[f64]| {
                    Lanes(from_fn(|l| {
                        if state[ix[l]] == ContactState::Bonded {
                            2.0 * law.radius
                        } else {
                            d0[ix[l]]
                        }
                    }))
                };
                let cl1 = cl(cells.c1, cells.d0_1);
                let cl2 = cl(cells.c2, cells.d0_2);
                let ok = collapsed(law, &mut c, (cl1, cl2), dl1, dl2);
                (c, ok)
            } else {
                (c0.c1, c0.c2) = states(k);
                let l: [Limits; LANES] = from_fn(|l| lim(ix[l]));
                let lanes = Limits {
                    rnc1: Lanes(l.map(|x| x.rnc1)),
                    rnt1: Lanes(l.map(|x| x.rnt1)),
                    rs1: Lanes(l.map(|x| x.rs1)),
                    rnc2: Lanes(l.map(|x| x.rnc2)),
                    rnt2: Lanes(l.map(|x| x.rnt2)),
                };
                bonded_or_broken(law, &lanes, &c0, dl1, dl2)
            };
            let (nn, tt) = c.contact_sigma_v();
            let (nn, tt) = secondary(law, nn, tt, c.l1(), c.l2());
            let (nnv, ttv) = (nn.value().0, tt.value().0);
            let (dnn, dtt) = (nn.derivatives(), tt.derivatives());
            for (l, &j) in ix.iter().enumerate().take(group.len()) {
                if ok.get(l) {
                    scatter(&c, l, cells, j);
                    out.sigma_v[j] = (nnv[l], ttv[l]);
                    if L::DUAL {
                        out.dsigma[j] = [[dnn[0].0[l], dnn[1].0[l]], [dtt[0].0[l], dtt[1].0[l]]];
                    }
                    done[j] = true;
                }
            }
        }
    }
}

/// The lengths, angle and forces of the cells at `at` of the chunk, one
/// per lane (values: the begin state has no derivatives).
#[inline(always)]
fn gather(cells: &CellChunk<'_>, at: &[usize; LANES]) -> Cell<Lanes> {
    let mut c = cells.numbers().map(|f| Lanes(from_fn(|l| f[at[l]])));
    // The caller sets the class's states.
    c.collapsed = false;
    c
}

/// Store the values of lane `l` of `c` into cell `i` of the chunk: the
/// fields an increment without an event changes.
#[inline(always)]
fn scatter<L: Lane>(c: &Cell<L>, l: usize, cells: &mut CellChunk<'_>, i: usize) {
    let v = |x: L| x.value().0[l];
    cells.d1[i] = v(c.d1);
    cells.d2[i] = v(c.d2);
    if !c.collapsed {
        cells.alpha[i] = v(c.alpha);
        cells.sa[i] = v(c.sa);
        cells.ca[i] = v(c.ca);
        cells.fn1[i] = v(c.fn1);
        cells.ft1[i] = v(c.ft1);
        cells.fn2[i] = v(c.fn2);
    }
}

/// [`super::secondary_sigma_v`] lane by lane: the secondary contacts added in the
/// lanes whose length is below `2r` (docs/theory.md eq. (39)), by the same
/// operations.
#[inline(always)]
fn secondary<L: Lane>(law: &ContactLaw, nn: L, tt: L, l1: L, l2: L) -> (L, L) {
    let two_r = 2.0 * law.radius;
    let below = |x: L| Mask::cmp(x.value(), Lanes::c(two_r), |a, b| a < b);
    let nn_s = nn + (L::c(two_r) - l1) * law.kn_broken * l1;
    let tt_s = tt + (L::c(two_r) - l2) * (2.0 * law.kn_broken) * l2;
    (
        L::select(&below(l1), nn_s, nn),
        L::select(&below(l2), tt_s, tt),
    )
}

/// Lanes whose row-3 denominator makes the system singular.
#[allow(clippy::eq_op)]
#[inline(always)]
fn singular<L: Lane>(den: L) -> Mask {
    // `d == 0 || !d.is_finite()`, with `is_finite` as `d − d == 0` (false
    // for an infinity and a NaN): vector compares, where `|d| < ∞` became a
    // test of the bits lane by lane.
    let d = den.value();
    Mask::cmp(d, Lanes::c(0.0), |a, b| a == b)
        .or(Mask::cmp(d - d, Lanes::c(0.0), |a, b| a == b).not())
}

/// Lanes whose turn of `α` is beyond the Taylor range of [`Cell::turn_alpha`].
#[inline(always)]
fn wide_turn<L: Lane>(da: L) -> Mask {
    Mask::cmp(da.value().abs(), Lanes::c(1e-2), |a, b| a >= b)
}

/// [`super::crosses`] lane by lane.
#[inline(always)]
fn crosses_lanes(x0: Lanes, x1: Lanes, thr: Lanes) -> Mask {
    Mask::cmp(x1, thr, |a, b| a >= b)
        .and(Mask::cmp(x0, thr, |a, b| a <= b))
        .and(Mask::cmp(x1, x0, |a, b| a > b))
}

/// Lanes whose geometry `(d1, d2, α)` is a hexagon: positive branch
/// lengths, `0 < α < π`.
#[inline(always)]
fn hexagon(d1: Lanes, d2: Lanes, a: Lanes) -> Mask {
    let zero = Lanes::c(0.0);
    Mask::cmp(d1, zero, |x, y| x > y)
        .and(Mask::cmp(d2, zero, |x, y| x > y))
        .and(Mask::cmp(a, zero, |x, y| x > y))
        .and(Mask::cmp(a, Lanes::c(PI), |x, y| x < y))
}

/// Lanes whose pass from `c` to the trial forces `t` reaches a limit (on
/// values).
#[inline(always)]
fn crossed(
    c: &Cell<Lanes>,
    law: &ContactLaw,
    lim: &Limits<Lanes>,
    form: Form,
    t: (Lanes, Lanes, Lanes),
) -> Mask {
    let mut m = Mask::NONE;
    c.for_each_limit(law, lim, form, t, |a0, a1, thr, _| {
        m = m.or(crosses_lanes(a0, a1, thr));
    });
    m
}

/// The values of the trial forces `t`.
#[inline(always)]
fn force_values<L: Lane>(t: (L, L, L)) -> (Lanes, Lanes, Lanes) {
    (t.0.value(), t.1.value(), t.2.value())
}

/// `c` moved by the increment `x` of its system, with the forces `t`:
/// the update of a pass that meets no event.
#[inline(always)]
fn moved<T: Arith, U: Lane + Over<T>>(
    c: &Cell<T>,
    x: &super::Increment<U>,
    t: (U, U, U),
) -> Cell<U> {
    let (sa, ca) = U::turn(U::from(c.sa), U::from(c.ca), x.da);
    Cell {
        d1: x.dd1 + c.d1,
        d2: x.dd2 + c.d2,
        alpha: x.da + c.alpha,
        sa,
        ca,
        fn1: t.0,
        ft1: t.1,
        fn2: t.2,
        d0_1: U::from(c.d0_1),
        d0_2: U::from(c.d0_2),
        c1: c.c1,
        c2: c.c2,
        collapsed: c.collapsed,
        failed1: c.failed1,
        failed2: c.failed2,
    }
}

/// A bonded or broken class: the first pass of [`Cell::advance_with`] with
/// no event, then its equilibrium corrections. The first pass takes the
/// begin state `c0` as values and the increments as `L` ([`Over`]).
/// Returns the cells and the lanes that hit.
#[inline(always)]
fn bonded_or_broken<L: Lane>(
    law: &ContactLaw,
    lim: &Limits<Lanes>,
    c0: &Cell<Lanes>,
    dl1: L,
    dl2: L,
) -> (Cell<L>, Mask) {
    let k = c0.stiffness(law);
    let form = form_of(c0.c1);
    let rows = c0.rows12(dl1, dl2);
    let mut miss = Mask::NONE;
    if let Form::Slide(xi) = form {
        // The re-stick test of eq. (29) on the stick solution.
        let stick = c0.row3(law, k, Form::Stick, &rows, true);
        let x = Cell::increment(&rows, stick);
        let dft = Lanes::c(law.kt_broken) * c0.d1 * x.da.value();
        miss = singular(stick.0).or(Mask::cmp(dft * xi, Lanes::c(0.0), |a, b| a < b));
    }
    let sol = c0.row3(law, k, form, &rows, true);
    let x = Cell::increment(&rows, sol);
    let a = c0.alpha + x.da.value();
    let (d1, d2) = (c0.d1 + x.dd1.value(), c0.d2 + x.dd2.value());
    let zero = Lanes::c(0.0);
    let inside_out = Mask::cmp(d1, zero, |x, y| x <= y)
        .or(Mask::cmp(d2, zero, |x, y| x <= y))
        .or(Mask::cmp(a, zero, |x, y| x <= y))
        .or(Mask::cmp(a, Lanes::c(PI), |x, y| x >= y));
    let t = c0.trial_forces(law, k, form, &x);
    miss = miss.or(singular(sol.0)).or(inside_out);
    miss = miss
        .or(crossed(c0, law, lim, form, force_values(t)))
        .or(wide_turn(x.da));
    let mut c = moved(c0, &x, t);

    let mut active = miss.not();
    for _ in 0..law.corrections {
        let r = c.residual(law).value().abs();
        let f = |x: L| x.value().abs();
        let scale = f(c.fn1).max(f(c.ft1)).max(f(c.fn2));
        // Converged lanes stop: `|R| ≤ tol max|F|` (a NaN goes on, as alone).
        active = active.and_not(Mask::cmp(r, scale * EQUILIBRIUM_TOL, |a, b| a <= b));
        if !active.any() {
            break;
        }
        let rows = c.rows12_fixed();
        let sol = c.row3(law, k, form, &rows, true);
        let x = Cell::increment(&rows, sol);
        let t = c.trial_forces(law, k, form, &x);
        let fails = singular(sol.0)
            .or(crossed(&c.map(L::value), law, lim, form, force_values(t)))
            .or(wide_turn(x.da));
        let next = moved(&c, &x, t);
        // A lane whose correction fails takes the one-cell path's general
        // event loop; one whose correction is inadmissible undoes it and
        // stops; the others move.
        miss = miss.or(active.and(fails));
        let accept = active.and_not(fails).and(hexagon(
            next.d1.value(),
            next.d2.value(),
            next.alpha.value(),
        ));
        active = accept;
        if accept.all() {
            // Every lane moves: the whole correction.
            (c.d1, c.d2, c.alpha, c.sa, c.ca) = (next.d1, next.d2, next.alpha, next.sa, next.ca);
            (c.fn1, c.ft1, c.fn2) = (next.fn1, next.ft1, next.fn2);
        } else {
            // Blended, lane by lane.
            c.d1 = L::select(&accept, next.d1, c.d1);
            c.d2 = L::select(&accept, next.d2, c.d2);
            c.alpha = L::select(&accept, next.alpha, c.alpha);
            c.sa = L::select(&accept, next.sa, c.sa);
            c.ca = L::select(&accept, next.ca, c.ca);
            c.fn1 = L::select(&accept, next.fn1, c.fn1);
            c.ft1 = L::select(&accept, next.ft1, c.ft1);
            c.fn2 = L::select(&accept, next.fn2, c.fn2);
        }
    }
    (c, miss.not())
}

/// The collapsed class: the lengths followed with `δα = 0` (eq. (32)),
/// where the contacts cannot close in the increment (§6.2). `cl` are the
/// closing lengths of the two contacts. Returns the lanes that hit.
#[inline(always)]
fn collapsed<L: Lane>(
    law: &ContactLaw,
    c: &mut Cell<L>,
    (cl1, cl2): (Lanes, Lanes),
    dl1: L,
    dl2: L,
) -> Mask {
    let (dd1, dd2) = c.collapsed_increment(dl1, dl2);
    let (d1, d2) = (c.d1.value(), c.d2.value());
    let (dd1v, dd2v) = (dd1.value(), dd2.value());
    // Apart at both ends of the increment, by a margin far above rounding:
    // the re-contact fraction of that contact is then outside [0, 1].
    let apart = |d: Lanes, dd: Lanes, cl: Lanes| {
        let margin = cl * 1e-9;
        Mask::cmp(d - cl, margin, |x, y| x > y).and(Mask::cmp((d + dd) - cl, margin, |x, y| x > y))
    };
    let ok = if law.recontact {
        apart(d1, dd1v, cl1).or(apart(d2, dd2v, cl2))
    } else {
        Mask::not(Mask::NONE)
    };
    c.d1 = c.d1 + dd1;
    c.d2 = c.d2 + dd2;
    ok
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cell_arrays::CellArrays;
    use crate::driver::{self, Recorder};
    use crate::params::{Fabric, Material, Numerics, Stage, Symmetry};
    use crate::Model;
    use proptest::prelude::*;

    /// The cells of a bonded biaxial test past its peak: bonded, sticking,
    /// sliding both ways and collapsed cells, with their law.
    fn mixed() -> (ContactLaw, Vec<Cell>) {
        let stages = [
            Stage::Isotropic {
                name: None,
                steps: 20,
                pressure: 1.0e5,
            },
            Stage::Biaxial {
                name: None,
                steps: 120,
                lateral_stress: 1.0e5,
                axial_strain: 0.03,
            },
        ];
        let fabric = Fabric {
            directions: 180,
            ..Fabric::default()
        };
        let n = Numerics {
            symmetry: Symmetry::Off,
            threads: 1,
            ..Numerics::default()
        };
        let mut m = Model::for_stages(Material::default(), fabric, n, &stages).unwrap();
        driver::run(&mut m, &stages, &mut Recorder::default()).unwrap();
        let a = m.cell_arrays();
        (*m.law(), (0..a.len()).map(|i| a.get(i)).collect())
    }

    /// Each cell advanced alone, and through the lanes where they take it:
    /// the same bits, the same derivatives. Returns the count of cells the
    /// lanes advanced.
    fn compare(law: &ContactLaw, cells: &[Cell], dl: &[(f64, f64)], lims: &[Limits]) -> usize {
        let mut hits = 0;
        for (k, chunk) in cells.chunks(MAX_CELLS).enumerate() {
            let at = k * MAX_CELLS;
            let dl = &dl[at..at + chunk.len()];
            let lim = |j: usize| lims[at + j];
            let arrays = |cells: &[Cell]| {
                let mut a = CellArrays::filled(cells.len(), cells[0]);
                let mut ch = a.as_chunk();
                for (i, c) in cells.iter().enumerate() {
                    ch.set(i, c, crate::kernel::NO_FAILURES);
                }
                a
            };
            let n = chunk.len();
            let mut sv = vec![(0.0, 0.0); n];
            let mut sv_d = vec![(0.0, 0.0); n];
            let mut dsigma = vec![[[0.0; 2]; 2]; n];
            let mut unused = vec![[[0.0; 2]; 2]; n];
            let mut a = arrays(chunk);
            let mut done = vec![false; n];
            let mut out = Out {
                sigma_v: &mut sv,
                dsigma: &mut unused,
            };
            advance::<Lanes>(law, lim, &mut a.as_chunk(), dl, &mut done, &mut out);
            let lanes: Vec<Cell> = a.iter().collect();
            let mut a = arrays(chunk);
            let mut done_d = vec![false; n];
            let mut out = Out {
                sigma_v: &mut sv_d,
                dsigma: &mut dsigma,
            };
            advance::<Dual<Lanes>>(law, lim, &mut a.as_chunk(), dl, &mut done_d, &mut out);
            let duals: Vec<Cell> = a.iter().collect();
            assert_eq!(
                done, done_d,
                "the same cells take the lanes with the tangent"
            );
            for j in 0..chunk.len() {
                let mut one = chunk[j];
                let f = one.advance_with(law, &lim(j), dl[j].0, dl[j].1);
                let mut g = Cell::<Dual>::lift(&chunk[j]);
                let (x, y) = (Dual::var(dl[j].0, 0), Dual::var(dl[j].1, 1));
                g.advance_with(law, &lim(j), x, y);
                let (nn, tt) = g.sigma_v(law);
                if done[j] {
                    hits += 1;
                    assert_eq!(f, crate::kernel::NO_FAILURES);
                    assert_eq!(lanes[j], one, "cell {}", at + j);
                    assert_eq!(duals[j], one, "cell {} (tangent)", at + j);
                    let want = [[nn.d[0], nn.d[1]], [tt.d[0], tt.d[1]]];
                    assert_eq!(dsigma[j], want, "derivatives of cell {}", at + j);
                    assert_eq!(sv[j], one.sigma_v(law), "stress of cell {}", at + j);
                    assert_eq!(sv_d[j], (nn.v, tt.v), "stress of cell {} (tangent)", at + j);
                } else {
                    assert_eq!(lanes[j], chunk[j], "a missed cell is left as it was");
                    assert_eq!(duals[j], chunk[j]);
                }
            }
        }
        hits
    }

    /// The singular test of the lanes is the one-cell test
    /// (`d == 0 || !d.is_finite()`) on zeros, infinities, NaN and the
    /// smallest and largest numbers.
    #[test]
    fn singular_lanes_are_zero_infinite_or_nan() {
        let cases = [
            0.0,
            -0.0,
            1.0,
            -2.5,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
            f64::MIN_POSITIVE,
            5e-324,
            f64::MAX,
            f64::MIN,
        ];
        for w in cases.windows(LANES) {
            let m = singular(Lanes(from_fn(|l| w[l])));
            for (l, &d) in w.iter().enumerate() {
                assert_eq!(m.get(l), d == 0.0 || !d.is_finite(), "{d}");
            }
        }
    }

    #[test]
    fn lanes_are_the_one_cell_kernel_bit_for_bit() {
        let (law, cells) = mixed();
        let states = |f: fn(&Cell) -> bool| cells.iter().filter(|c| f(c)).count();
        assert!(states(|c| c.collapsed) > 0);
        assert!(states(|c| !c.collapsed && c.c1.is_sliding()) > 0);
        assert!(states(|c| !c.collapsed && c.c1 == ContactState::Bonded) > 0);
        let lims = vec![Limits::uniform(&law); cells.len()];
        for scale in [1e-9, 1e-7, 1e-5, 1e-4] {
            let dl: Vec<(f64, f64)> = (0..cells.len())
                .map(|i| {
                    let x = (i as f64 * 0.618).fract() - 0.5;
                    (-scale * (1.0 + x), scale * (0.5 - x))
                })
                .collect();
            let hits = compare(&law, &cells, &dl, &lims);
            assert!(
                hits > cells.len() / 4,
                "{hits} of {} cells in lanes",
                cells.len()
            );
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(24))]
        /// Any increments and drawn strengths: the lanes give the one-cell
        /// result wherever they take a cell.
        #[test]
        fn lanes_agree_for_any_increment(
            a in -1e-4f64..1e-4,
            b in -1e-4f64..1e-4,
            spread in 0.0f64..1.0,
            seed in 0u64..1000,
        ) {
            let (law, cells) = mixed_cached();
            let dl: Vec<(f64, f64)> = (0..cells.len())
                .map(|i| {
                    let x = ((i as u64 * 2654435761 + seed) % 1000) as f64 / 1000.0 - 0.5;
                    (a * (1.0 + spread * x), b * (1.0 - spread * x))
                })
                .collect();
            // Strengths that differ from cell to cell, as drawn ones do.
            let lims: Vec<Limits> = (0..cells.len())
                .map(|i| {
                    let f = 0.3 + ((i as u64 * 40503 + seed) % 1000) as f64 / 700.0;
                    Limits::uniform(&law).scaled(f)
                })
                .collect();
            compare(&law, cells, &dl, &lims);
        }
    }

    /// The floating-point operations of one cell update (the one-cell path,
    /// whose operations the lanes repeat), on the cells of [`mixed`]: the
    /// figure docs/theory.md §9.1 gives. Printed with `--nocapture`.
    #[test]
    fn operations_per_cell_update() {
        use crate::num::count::{Flop, OPS};
        let (law, cells) = mixed_cached();
        let lim = Limits::uniform(&law);
        let count = |f: &dyn Fn(&Cell)| {
            OPS.with(|o| o.set(0));
            cells.iter().for_each(f);
            OPS.with(|o| o.get()) as f64 / cells.len() as f64
        };
        let (a, b) = (-2e-6, 1e-6);
        let stress = count(&|c: &Cell| {
            let mut g = Cell::<Flop>::lift(c);
            g.advance_with(&law, &lim, Flop(a), Flop(b));
            g.sigma_v(&law);
        });
        let tangent = count(&|c: &Cell| {
            let mut g = Cell::<Dual<Flop>>::lift(c);
            let (x, y) = (Dual::var(Flop(a), 0), Dual::var(Flop(b), 1));
            g.advance_with(&law, &lim, x, y);
            g.sigma_v(&law);
        });
        println!(
            "operations per cell update: {stress:.0} (stress), {tangent:.0} (with the tangent)"
        );
        assert!((50.0..400.0).contains(&stress), "{stress}");
        assert!((2.0 * stress..6.0 * stress).contains(&tangent), "{tangent}");
    }

    fn mixed_cached() -> (ContactLaw, &'static [Cell]) {
        use std::sync::OnceLock;
        static CELLS: OnceLock<(ContactLaw, Vec<Cell>)> = OnceLock::new();
        let (law, cells) = CELLS.get_or_init(mixed);
        (*law, cells)
    }
}
