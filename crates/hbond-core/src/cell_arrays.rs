//! Structure-of-arrays storage of the cells and their parallel update.
//!
//! Each field of [`Cell`] lives in its own array, indexed by the simulated
//! cell. An update reads the begin-of-step arrays and writes the trial
//! arrays (MTest's split of begin state and scratch), in fixed windows of
//! [`WINDOW`] cells (two chunks: the lanes of [`crate::kernel`] group the
//! cells of a whole window). Each chunk of [`CHUNK`] cells sums its cells'
//! weighted meso-stresses (and tangents) in order; the chunk sums are then
//! added in chunk order. The
//! arithmetic is therefore the same for any thread count, and the same with
//! the `parallel` feature on or off: results are bitwise reproducible
//! (docs/theory.md §10.13).
//!
//! Each cell's lengths follow the strain by docs/theory.md eqs. (6)–(8)
//! ([`length_increments`]); its meso-stress is rotated to the global frame
//! by eq. (40), and its tangent goes through the length derivatives of
//! eq. (59).

use crate::contact::{ContactLaw, ContactState, FailureMode};
use crate::fabric::Orientations;
use crate::kernel::{lanes, Cell, Failures, Limits, NO_FAILURES};
use crate::num::{Dual, Lanes};
use crate::params::Kinematics;
use serde::{Deserialize, Serialize};

/// Cells per sum: each chunk sums its cells in order, and the chunks are
/// summed in order (module docs).
pub const CHUNK: usize = 64;

/// Cells per work unit: two chunks, whose cells the lanes group together
/// (fewer part-filled groups), each still summed on its own.
pub const WINDOW: usize = 2 * CHUNK;

/// The sums of a window's chunks, in order: the first, and the second when
/// the window has more than [`CHUNK`] cells.
pub(crate) type WindowSums = (Sums, Option<Sums>);

/// Add the sums of a window to `total`, chunk by chunk.
#[inline]
pub(crate) fn add_window(total: &mut Sums, w: &WindowSums) {
    total.add(&w.0);
    if let Some(second) = &w.1 {
        total.add(second);
    }
}

/// Below this many cells an update runs on the calling thread: the rayon
/// fork-join would cost more than it saves.
pub const PARALLEL_THRESHOLD: usize = 512;

macro_rules! soa {
    (
        $(#[$m:meta])* $name:ident, $chunk:ident {
            $($(#[$fm:meta])* $f:ident : $t:ty),* $(,)?
        }
        $(#[$xm:meta])* $x:ident : $xt:ty = $xd:expr
    ) => {
        $(#[$m])*
        #[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
        pub struct $name {
            $($(#[$fm])* pub(crate) $f: Vec<$t>,)*
            $(#[$xm])* pub(crate) $x: Vec<$xt>,
        }

        /// Mutable views of one chunk of every array.
        pub(crate) struct $chunk<'a> {
            $(pub(crate) $f: &'a mut [$t],)*
            pub(crate) $x: &'a mut [$xt],
        }

        impl $name {
            /// Number of cells.
            pub fn len(&self) -> usize {
                self.d1.len()
            }

            /// True when there is no cell.
            pub fn is_empty(&self) -> bool {
                self.d1.is_empty()
            }

            pub(crate) fn chunks_mut(&mut self, size: usize) -> Vec<$chunk<'_>> {
                let n = self.len().div_ceil(size);
                $(let mut $f = self.$f.chunks_mut(size);)*
                let mut $x = self.$x.chunks_mut(size);
                (0..n)
                    .map(|_| $chunk {
                        $($f: $f.next().expect("equal lengths"),)*
                        $x: $x.next().expect("equal lengths"),
                    })
                    .collect()
            }

            /// Every array as one chunk.
            pub(crate) fn as_chunk(&mut self) -> $chunk<'_> {
                $chunk { $($f: &mut self.$f,)* $x: &mut self.$x }
            }

            fn push(&mut self, c: Cell) {
                $(self.$f.push(c.$f);)*
                self.$x.push($xd);
            }

            /// Load the cells `start..start + buf.len()` into `buf`, field by
            /// field (each a streaming copy).
            #[inline(always)]
            pub(crate) fn load(&self, start: usize, buf: &mut [Cell]) {
                let r = start..start + buf.len();
                $(
                    for (c, v) in buf.iter_mut().zip(&self.$f[r.clone()]) {
                        c.$f = *v;
                    }
                )*
            }
        }

        impl $chunk<'_> {
            /// The cells `off..off + len` of the chunk, every array sliced
            /// to the one length `len`: an index checked against one array
            /// is then checked for all (the kernel's loops index them all).
            #[inline(always)]
            pub(crate) fn window(&mut self, off: usize, len: usize) -> $chunk<'_> {
                $chunk {
                    $($f: &mut self.$f[off..off + len],)*
                    $x: &mut self.$x[off..off + len],
                }
            }

            /// Copy the cells `start..start + len` of `src` to
            /// `off..off + len`, field by field.
            #[inline(always)]
            pub(crate) fn copy_from(&mut self, off: usize, src: &$name, start: usize, len: usize) {
                $(self.$f[off..off + len].copy_from_slice(&src.$f[start..start + len]);)*
            }

            /// Cell `i` of the chunk, as plain data.
            #[inline(always)]
            pub(crate) fn get(&self, i: usize) -> Cell {
                Cell { $($f: self.$f[i],)* }
            }

            /// Store `buf` and its failures at `off..off + buf.len()`, field
            /// by field.
            #[inline(always)]
            pub(crate) fn store(&mut self, off: usize, buf: &[Cell], x: &[$xt]) {
                let r = off..off + buf.len();
                $(
                    for (v, c) in self.$f[r.clone()].iter_mut().zip(buf) {
                        *v = c.$f;
                    }
                )*
                self.$x[r].copy_from_slice(&x[..buf.len()]);
            }

            /// Store cell `c` and its failures `x` at `j`.
            #[inline(always)]
            pub(crate) fn set(&mut self, j: usize, c: &Cell, x: $xt) {
                self.store(j, std::slice::from_ref(c), &[x]);
            }
        }
    };
}

soa!(
    /// Every cell's state, one array per field of [`Cell`], plus the
    /// failures of the last update.
    CellArrays, CellChunk {
        /// `d1` \[m\].
        d1: f64,
        /// `d2` \[m\].
        d2: f64,
        /// `α` \[rad\].
        alpha: f64,
        /// `sin α`.
        sa: f64,
        /// `cos α`.
        ca: f64,
        /// `Fn1` \[N\].
        fn1: f64,
        /// `Ft1` \[N\].
        ft1: f64,
        /// `Fn2` \[N\].
        fn2: f64,
        /// Zero-force length of contact 1 \[m\].
        d0_1: f64,
        /// Zero-force length of contact 2 \[m\].
        d0_2: f64,
        /// State of contact 1.
        c1: ContactState,
        /// State of contact 2.
        c2: ContactState,
        /// Collapsed flag.
        collapsed: bool,
        /// Failure mode of bond 1.
        failed1: Option<FailureMode>,
        /// Failure mode of bond 2.
        failed2: Option<FailureMode>,
    }
    /// Fractions of the last increment at which the bonds failed (negative: none).
    fails: Failures = NO_FAILURES
);

/// A placeholder cell for the buffers of [`advance_range`] (every field is
/// overwritten by [`CellArrays::load`]).
const BLANK: Cell = Cell {
    d1: 0.0,
    d2: 0.0,
    alpha: 0.0,
    sa: 0.0,
    ca: 0.0,
    fn1: 0.0,
    ft1: 0.0,
    fn2: 0.0,
    d0_1: 0.0,
    d0_2: 0.0,
    c1: ContactState::Open,
    c2: ContactState::Open,
    collapsed: true,
    failed1: None,
    failed2: None,
};

impl CellChunk<'_> {
    /// The arrays of the cells' numbers, as the fields of a [`Cell`] (whose
    /// states are placeholders).
    #[inline(always)]
    pub(crate) fn numbers(&self) -> Cell<&[f64]> {
        Cell {
            d1: &*self.d1,
            d2: &*self.d2,
            alpha: &*self.alpha,
            sa: &*self.sa,
            ca: &*self.ca,
            fn1: &*self.fn1,
            ft1: &*self.ft1,
            fn2: &*self.fn2,
            d0_1: &*self.d0_1,
            d0_2: &*self.d0_2,
            ..BLANK.map(|_| &[][..])
        }
    }
}

impl CellArrays {
    /// `n` copies of one cell.
    pub(crate) fn filled(n: usize, c: Cell) -> Self {
        let mut a = CellArrays::default();
        for _ in 0..n {
            a.push(c);
        }
        a
    }

    /// Cell `i`, as plain data.
    #[inline(always)]
    pub fn get(&self, i: usize) -> Cell {
        let mut c = [BLANK];
        self.load(i, &mut c);
        c[0]
    }

    /// Every cell in order, as plain data.
    pub fn iter(&self) -> impl Iterator<Item = Cell> + '_ {
        (0..self.len()).map(|i| self.get(i))
    }
}

/// Weighted sums over the cells of one update.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Sums {
    /// `Σ w (σV)` in the global frame: 11, 22, 12.
    pub sigma_v: [f64; 3],
    /// `Σ w ∂(σV)/∂ε`, rows 11, 22, 12; columns ε11, ε22, ε12.
    pub tangent: [[f64; 3]; 3],
    /// Cells with a bond failure in this update.
    pub failures: usize,
    /// Cells that collapsed in this update.
    pub collapses: usize,
}

impl Sums {
    pub(crate) fn add(&mut self, o: &Sums) {
        for k in 0..3 {
            self.sigma_v[k] += o.sigma_v[k];
            for j in 0..3 {
                self.tangent[k][j] += o.tangent[k][j];
            }
        }
        self.failures += o.failures;
        self.collapses += o.collapses;
    }
}

/// Length increments `(δl1, δl2)` of a cell for the strain increment `de`
/// (docs/theory.md §2.2, eqs. (6)–(8)).
#[inline(always)]
pub fn length_increments(
    kin: Kinematics,
    l1: f64,
    l2: f64,
    c: f64,
    s: f64,
    de: &[f64; 3],
) -> (f64, f64) {
    let en = de[0] * c * c + de[1] * s * s + 2.0 * de[2] * c * s;
    let et = de[0] * s * s + de[1] * c * c - 2.0 * de[2] * c * s;
    match kin {
        Kinematics::Euler => (-l1 * en, -l2 * et),
        Kinematics::Exponential => (l1 * (-en).exp_m1(), l2 * (-et).exp_m1()),
    }
}

/// Add one cell's `(σV)` in its frame, weight `w`, orientation `(c, s)`, to
/// the sums (eq. (40)); with `t = (M, g1, g2)`, its tangent too (eq. (59)):
/// `M = ∂((σV)nn, (σV)tt)/∂(δl1, δl2)`, and `∂δl1/∂Δε = g1 (cc, ss, 2cs)`,
/// `∂δl2/∂Δε = g2 (ss, cc, −2cs)`.
#[inline(always)]
fn accumulate(
    sums: &mut Sums,
    (nn, tt): (f64, f64),
    w: f64,
    c: f64,
    s: f64,
    t: Option<([[f64; 2]; 2], f64, f64)>,
) {
    let (cc, ss, cs) = (c * c, s * s, c * s);
    sums.sigma_v[0] += w * (nn * cc + tt * ss);
    sums.sigma_v[1] += w * (nn * ss + tt * cc);
    sums.sigma_v[2] += w * ((nn - tt) * cs);
    let Some((m, g1, g2)) = t else { return };
    let kn = [g1 * cc, g1 * ss, 2.0 * g1 * cs];
    let kt = [g2 * ss, g2 * cc, -2.0 * g2 * cs];
    for j in 0..3 {
        let dnn = m[0][0] * kn[j] + m[0][1] * kt[j];
        let dtt = m[1][0] * kn[j] + m[1][1] * kt[j];
        sums.tangent[0][j] += w * (dnn * cc + dtt * ss);
        sums.tangent[1][j] += w * (dnn * ss + dtt * cc);
        sums.tangent[2][j] += w * ((dnn - dtt) * cs);
    }
}

/// The tangent an update computes alongside the stress.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Tangent {
    /// The stress only.
    None,
    /// The tangent of the trial state, eqs. (59)–(61) at the end of the step
    /// ([`crate::Model::evaluate`]).
    Trial,
    /// The consistent tangent `∂σ1/∂Δε` at fixed begin-of-step state, by
    /// forward-mode differentiation through the whole increment (eq. (58),
    /// [`crate::Points::integrate`]).
    Consistent,
}

/// What every cell of one update shares.
#[derive(Clone, Copy)]
pub(crate) struct Update<'a> {
    /// The contact law (for a material point, its strengths scaled).
    pub(crate) law: &'a ContactLaw,
    /// Each simulated cell's own bond strengths (docs/theory.md §13), or the
    /// law's for every cell.
    pub(crate) limits: Option<&'a [Limits]>,
    /// The factor on `limits` (a material point's strength factor).
    pub(crate) factor: f64,
    /// The kinematics of eqs. (6)–(8).
    pub(crate) kin: Kinematics,
    /// The simulated orientations.
    pub(crate) orient: &'a Orientations,
    /// The strain increment `[Δε11, Δε22, Δε12]`.
    pub(crate) de: [f64; 3],
    /// The tangent asked for.
    pub(crate) tangent: Tangent,
}

/// Advance the cells `start..start + len` (a window, `len ≤ WINDOW`) of
/// `begin` by the update's strain increment into `out` at `off..off + len`,
/// and sum them in order, chunk by chunk: the stress by eq. (40), the
/// tangent by eq. (59) (module docs). The one loop over cells of
/// [`crate::Model`] and [`crate::Points`].
///
/// On x86-64 processors with AVX2 the same code is compiled a second time
/// for them, and chosen at run time: the lanes of [`crate::num::Lanes`] then
/// fill the 256-bit registers. The arithmetic is the same IEEE arithmetic
/// (nothing is fused), so the results are the same bit for bit.
#[inline]
pub(crate) fn advance_range(
    u: &Update<'_>,
    begin: &CellArrays,
    out: &mut CellChunk<'_>,
    off: usize,
    start: usize,
    len: usize,
) -> WindowSums {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the processor has AVX2, checked just above.
        return unsafe { advance_range_avx2(u, begin, out, off, start, len) };
    }
    advance_range_any(u, begin, out, off, start, len)
}

/// [`advance_range`] compiled for AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn advance_range_avx2(
    u: &Update<'_>,
    begin: &CellArrays,
    out: &mut CellChunk<'_>,
    off: usize,
    start: usize,
    len: usize,
) -> WindowSums {
    advance_range_any(u, begin, out, off, start, len)
}

/// [`advance_range`] for any target.
#[inline(always)]
fn advance_range_any(
    u: &Update<'_>,
    begin: &CellArrays,
    out: &mut CellChunk<'_>,
    off: usize,
    start: usize,
    len: usize,
) -> WindowSums {
    assert!(len <= WINDOW, "a window has at most WINDOW cells");
    let mut sums = [Sums::default(); 2];
    let law = u.law;
    // The window's cells, each array of length `len` (one index check for all).
    let mut out = out.window(off, len);
    out.copy_from(0, begin, start, len);
    let lims = u.limits.map(|l| &l[start..start + len]);
    let uniform = Limits::uniform(law);
    let o = u.orient;
    let (cos, sin, weight) = (
        &o.cos[start..start + len],
        &o.sin[start..start + len],
        &o.weight[start..start + len],
    );
    let lim = |j: usize| match lims {
        Some(l) => l[j].scaled(u.factor),
        None => uniform,
    };
    // Cell::l1 and Cell::l2 (eq. (4)) of the begin state, on the arrays.
    let r = start..start + len;
    let (d1, d2, sa, ca) = (
        &begin.d1[r.clone()],
        &begin.d2[r.clone()],
        &begin.sa[r.clone()],
        &begin.ca[r],
    );
    let lengths = |j: usize| (d2[j] + d1[j] * 2.0 * ca[j], d1[j] * 2.0 * sa[j]);
    // The begin lengths, kept for the tangent's factors below.
    let (mut l, mut dl) = ([(0.0, 0.0); WINDOW], [(0.0, 0.0); WINDOW]);
    for j in 0..len {
        let (l1, l2) = lengths(j);
        l[j] = (l1, l2);
        dl[j] = length_increments(u.kin, l1, l2, cos[j], sin[j], &u.de);
    }
    // The cells whose increment meets no event, a few at a time and in
    // place (crate::kernel::lanes); the others one by one below.
    let mut laned = [false; WINDOW];
    let mut dsigma = [[[0.0; 2]; 2]; WINDOW];
    let mut sigma_v = [(0.0, 0.0); WINDOW];
    if lanes::applies(law) {
        let (dl, laned) = (&dl[..len], &mut laned[..len]);
        let mut res = lanes::Out {
            sigma_v: &mut sigma_v[..len],
            dsigma: &mut dsigma[..len],
        };
        if u.tangent == Tangent::Consistent {
            lanes::advance::<Dual<Lanes>>(law, lim, &mut out, dl, laned, &mut res);
        } else {
            lanes::advance::<Lanes>(law, lim, &mut out, dl, laned, &mut res);
        }
    }
    for j in 0..len {
        let (c, s, w) = (cos[j], sin[j], weight[j]);
        let sums = &mut sums[j / CHUNK];
        let ((l1, l2), (dl1, dl2)) = (l[j], dl[j]);
        let (sv, m) = if laned[j] {
            out.fails[j] = NO_FAILURES;
            (sigma_v[j], dsigma[j])
        } else {
            let mut cell = out.get(j);
            let was_collapsed = cell.collapsed;
            let lim = lim(j);
            let (f, m) = if u.tangent == Tangent::Consistent {
                let mut g = Cell::<Dual>::lift(&cell);
                let f = g.advance_with(law, &lim, Dual::var(dl1, 0), Dual::var(dl2, 1));
                let (nn, tt) = g.sigma_v(law);
                cell = g.value();
                (f, [[nn.d[0], nn.d[1]], [tt.d[0], tt.d[1]]])
            } else {
                (cell.advance_with(law, &lim, dl1, dl2), [[0.0; 2]; 2])
            };
            if f[0] >= 0.0 || f[1] >= 0.0 {
                sums.failures += 1;
            }
            if cell.collapsed && !was_collapsed {
                sums.collapses += 1;
            }
            out.set(j, &cell, f);
            (cell.sigma_v(law), m)
        };
        // `M = ∂(σV)/∂(δl1, δl2)` and the factors `g` of `∂(δl1, δl2)/∂Δε`.
        let t = match u.tangent {
            Tangent::None => None,
            // Eq. (59) at the end state.
            Tangent::Trial => {
                let cell = out.get(j);
                Some((cell.local_tangent(law), -cell.l1(), -cell.l2()))
            }
            // The derivative of eq. (7) (lengths at the start) or eq. (8).
            Tangent::Consistent => Some(match u.kin {
                Kinematics::Euler => (m, -l1, -l2),
                Kinematics::Exponential => {
                    let de = &u.de;
                    let en = de[0] * c * c + de[1] * s * s + 2.0 * de[2] * c * s;
                    let et = de[0] * s * s + de[1] * c * c - 2.0 * de[2] * c * s;
                    (m, -l1 * (-en).exp(), -l2 * (-et).exp())
                }
            }),
        };
        accumulate(sums, sv, w, c, s, t);
    }
    (sums[0], (len > CHUNK).then_some(sums[1]))
}

/// Advance every cell from `begin` by the update into `out`, chunk by chunk
/// (in parallel with `parallel`), and sum the chunks in order.
pub(crate) fn update(
    u: &Update<'_>,
    begin: &CellArrays,
    out: &mut CellArrays,
    parallel: bool,
) -> Sums {
    let work = |(k, mut ch): (usize, CellChunk<'_>)| -> WindowSums {
        let len = ch.d1.len();
        advance_range(u, begin, &mut ch, 0, k * WINDOW, len)
    };
    let windows = out.chunks_mut(WINDOW);
    let partial: Vec<WindowSums> =
        run_chunks(windows, work, parallel && begin.len() >= PARALLEL_THRESHOLD);
    let mut total = Sums::default();
    for p in &partial {
        add_window(&mut total, p);
    }
    total
}

/// The sums of the current state of `cells`, without advancing, with the
/// tangent of the state (eq. (59)) when asked for, in the chunks and order
/// of [`update`].
pub fn evaluate(
    law: &ContactLaw,
    orient: &Orientations,
    cells: &CellArrays,
    tangent: bool,
    parallel: bool,
) -> Sums {
    let work = |k: usize| -> Sums {
        let mut sums = Sums::default();
        let start = k * CHUNK;
        let len = CHUNK.min(cells.len() - start);
        let mut buf = [BLANK; CHUNK];
        let buf = &mut buf[..len];
        cells.load(start, buf);
        for (j, cell) in buf.iter().enumerate() {
            let (c, s, wt) = (
                orient.cos[start + j],
                orient.sin[start + j],
                orient.weight[start + j],
            );
            let t = tangent.then(|| (cell.local_tangent(law), -cell.l1(), -cell.l2()));
            accumulate(&mut sums, cell.sigma_v(law), wt, c, s, t);
        }
        sums
    };
    let n = cells.len().div_ceil(CHUNK);
    let partial = map_indices(n, work, parallel && cells.len() >= PARALLEL_THRESHOLD);
    let mut total = Sums::default();
    for p in &partial {
        total.add(p);
    }
    total
}

/// Largest `|R| / max|F|` over the cells (0 for cells without force; NaN
/// when a cell is not finite, which `f64::max` alone would hide).
pub fn max_residual(law: &ContactLaw, cells: &CellArrays) -> f64 {
    (0..cells.len())
        .map(|i| {
            let c = cells.get(i);
            let scale = c.force_scale();
            if scale > 0.0 {
                c.residual(law).abs() / scale
            } else {
                0.0
            }
        })
        .fold(0.0, |m: f64, r| {
            if m.is_nan() || r.is_nan() {
                f64::NAN
            } else {
                m.max(r)
            }
        })
}

#[cfg(feature = "parallel")]
fn map_indices<F>(n: usize, work: F, parallel: bool) -> Vec<Sums>
where
    F: Fn(usize) -> Sums + Sync + Send,
{
    use rayon::prelude::*;
    if parallel {
        let min = n.div_ceil(4 * rayon::current_num_threads()).max(1);
        (0..n).into_par_iter().with_min_len(min).map(work).collect()
    } else {
        (0..n).map(work).collect()
    }
}

#[cfg(not(feature = "parallel"))]
fn map_indices<F>(n: usize, work: F, _parallel: bool) -> Vec<Sums>
where
    F: Fn(usize) -> Sums,
{
    (0..n).map(work).collect()
}

#[cfg(feature = "parallel")]
fn run_chunks<'a, F, R>(chunks: Vec<CellChunk<'a>>, work: F, parallel: bool) -> Vec<R>
where
    F: Fn((usize, CellChunk<'a>)) -> R + Sync + Send,
    R: Send,
{
    use rayon::prelude::*;
    if parallel {
        // A few tasks per thread: enough to balance, few enough to be cheap.
        let min = chunks
            .len()
            .div_ceil(4 * rayon::current_num_threads())
            .max(1);
        chunks
            .into_par_iter()
            .enumerate()
            .with_min_len(min)
            .map(work)
            .collect()
    } else {
        chunks.into_iter().enumerate().map(work).collect()
    }
}

#[cfg(not(feature = "parallel"))]
fn run_chunks<'a, F, R>(chunks: Vec<CellChunk<'a>>, work: F, _parallel: bool) -> Vec<R>
where
    F: Fn((usize, CellChunk<'a>)) -> R,
{
    chunks.into_iter().enumerate().map(work).collect()
}
