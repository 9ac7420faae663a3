//! Event stepping of one cell (docs/theory.md §9.1, eq. (49)): the first
//! event of a pass, the state change it causes (§3.3, §4.2, §6), collapse
//! and recontact (§6.1–6.2), the equilibrium corrections (§5.6) and the
//! passes of one increment.

use super::*;

impl<T: Num> Cell<T> {
    /// The first event of the pass, as `(s, event)`, if any occurs in `[0, 1]`
    /// (docs/theory.md §9.1, eq. (49)): the earliest of [`Cell::for_each_limit`],
    /// the first listed on a tie.
    #[inline(always)]
    fn first_event(
        &self,
        law: &ContactLaw,
        lim: &Limits,
        form: Form,
        t: (T, T, T),
    ) -> Option<(T, Event)> {
        let (fn1t, ft1t, _) = t;
        let mut best = (T::c(f64::INFINITY), Event::Lose(1));
        if self.c1 == ContactState::Bonded && matches!(law.envelope, Envelope::Elliptic) {
            let s = crossing(
                (self.fn1, self.ft1),
                (fn1t, ft1t),
                lim.rnc1,
                lim.rnt1,
                lim.rs1,
            );
            if s.v() <= 1.0 {
                let fnv = self.fn1.v() + s.v() * (fn1t.v() - self.fn1.v());
                let ft = self.ft1.v() + s.v() * (ft1t.v() - self.ft1.v());
                let mode = elliptic_mode(fnv, ft, lim.rnc1, lim.rnt1, lim.rs1);
                best = (s, Event::Fail(1, mode));
            }
        }
        let lim_t = Limits {
            rnc1: T::c(lim.rnc1),
            rnt1: T::c(lim.rnt1),
            rs1: T::c(lim.rs1),
            rnc2: T::c(lim.rnc2),
            rnt2: T::c(lim.rnt2),
        };
        self.for_each_limit(law, &lim_t, form, t, |a0, a1, thr, e| {
            let s = up(a0, a1, thr);
            if s.v() < best.0.v() {
                best = (s, e);
            }
        });
        if best.0.v() <= 1.0 {
            Some(best)
        } else {
            None
        }
    }

    /// Collapse the cell: every force is 0 (docs/theory.md §6.1).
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

    /// Cap `Ft1` at the Coulomb limit after contact 1 became Broken (docs/theory.md eq. (19)).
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

    /// Apply a state change (docs/theory.md §3.3, §4.2: eqs. (18)–(19)).
    /// `snap` sets the force exactly to the limit
    /// that was reached (event scheme). Returns the contact whose bond failed.
    #[inline]
    fn apply(&mut self, law: &ContactLaw, lim: &Limits, ev: Event, snap: bool) -> Option<u8> {
        match ev {
            Event::Fail(k, mode) => {
                // On the elliptic envelope the located point is the failure
                // force itself (eq. (76)): contact 1 is not snapped.
                let elliptic1 = k == 1 && matches!(law.envelope, Envelope::Elliptic);
                let snap = snap && !elliptic1;
                #[cfg(test)]
                if elliptic1 {
                    let f = [self.fn1.v(), self.ft1.v(), lim.rnc1, lim.rnt1, lim.rs1];
                    ELLIPTIC_LOG.with(|l| l.borrow_mut().push(f));
                }
                let rnc = if k == 1 { lim.rnc1 } else { lim.rnc2 };
                let (fnk, d, d0, state, failed) = if k == 1 {
                    (
                        &mut self.fn1,
                        self.d1,
                        &mut self.d0_1,
                        &mut self.c1,
                        &mut self.failed1,
                    )
                } else {
                    (
                        &mut self.fn2,
                        self.d2,
                        &mut self.d0_2,
                        &mut self.c2,
                        &mut self.failed2,
                    )
                };
                *failed = Some(mode);
                match mode {
                    FailureMode::Compression => {
                        if snap {
                            *fnk = T::c(rnc);
                        }
                        *d0 = d + *fnk / law.kn_broken;
                        *state = ContactState::Broken(Slip::Stick);
                        if k == 1 {
                            self.coulomb_cap(law);
                        }
                    }
                    FailureMode::Traction => {
                        *d0 = T::c(2.0 * law.radius);
                        *state = ContactState::Open;
                        self.collapse();
                    }
                    FailureMode::Shear => {
                        if snap {
                            self.ft1 = if self.ft1.v() >= 0.0 {
                                T::c(lim.rs1)
                            } else {
                                T::c(-lim.rs1)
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

    /// The limits tested on the end state (plain scheme, or the last pass of
    /// the event scheme). `before` are the forces at the start of the pass,
    /// to interpolate the failure fraction for the record.
    #[allow(clippy::too_many_arguments)]
    fn settle(
        &mut self,
        law: &ContactLaw,
        lim: &Limits,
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
            let elliptic = matches!(law.envelope, Envelope::Elliptic);
            let outside = |f: f64, t: f64| {
                let (n, s) = elliptic_terms(f, t, lim.rnc1, lim.rnt1, lim.rs1);
                n + s >= 1.0
            };
            let ev = match self.c1 {
                ContactState::Bonded if elliptic && outside(fn1, ft1) => {
                    let s = elliptic_crossing(
                        (before.0, before.1),
                        (fn1, ft1),
                        lim.rnc1,
                        lim.rnt1,
                        lim.rs1,
                    );
                    let mode = elliptic_mode(fn1, ft1, lim.rnc1, lim.rnt1, lim.rs1);
                    Some((s, Event::Fail(1, mode)))
                }
                ContactState::Bonded if elliptic => None,
                ContactState::Bonded if fn1 >= lim.rnc1 => Some((
                    upf(before.0, fn1, lim.rnc1),
                    Event::Fail(1, FailureMode::Compression),
                )),
                ContactState::Bonded if fn1 <= -lim.rnt1 => Some((
                    downf(before.0, fn1, -lim.rnt1),
                    Event::Fail(1, FailureMode::Traction),
                )),
                ContactState::Bonded if ft1.abs() >= lim.rs1 => {
                    let s = upf(before.1.abs(), ft1.abs(), lim.rs1);
                    Some((s, Event::Fail(1, FailureMode::Shear)))
                }
                ContactState::Broken(_) if fn1 < 0.0 => Some((1.0, Event::Lose(1))),
                ContactState::Broken(Slip::Stick) if ft1.abs() > law.mu * fn1 => {
                    Some((1.0, Event::Coulomb(if ft1 > 0.0 { 1.0 } else { -1.0 })))
                }
                _ => None,
            };
            let ev = ev.or(match self.c2 {
                ContactState::Bonded if fn2 >= lim.rnc2 => Some((
                    upf(before.2, fn2, lim.rnc2),
                    Event::Fail(2, FailureMode::Compression),
                )),
                ContactState::Bonded if fn2 <= -lim.rnt2 => Some((
                    downf(before.2, fn2, -lim.rnt2),
                    Event::Fail(2, FailureMode::Traction),
                )),
                ContactState::Broken(_) if fn2 < 0.0 => Some((1.0, Event::Lose(2))),
                _ => None,
            });
            let Some((s, ev)) = ev else { return };
            if let Some(k) = self.apply(law, lim, ev, false) {
                let s = if s.is_finite() { s } else { 1.0 };
                fails[k as usize - 1] = done + s * span;
            }
        }
    }

    /// Zero-force length used by the re-contact test: `2r` for a Bonded
    /// contact (docs/theory.md eq. (33)).
    #[inline(always)]
    fn closing_length(law: &ContactLaw, state: ContactState, d0: T) -> T {
        if state == ContactState::Bonded {
            T::c(2.0 * law.radius)
        } else {
            d0
        }
    }

    /// Fraction of the pass at which both contacts are closed, if they are.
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

    /// Re-form a collapsed cell (docs/theory.md §6.2, eq. (34)): Open contacts
    /// become Broken, every force starts from 0 and `d0 = d` for both contacts.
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

    /// Advance the cell by the length increments `(δl1, δl2)` (docs/theory.md
    /// §9.1). Returns the fractions of the increment at which its bonds
    /// failed.
    ///
    /// After the increment, the equilibrium is restored at fixed `(l1, l2)`
    /// by up to `law.corrections` Newton passes on `R` (each the same
    /// residual-corrected solve, with `δl = 0`), until
    /// `|R| ≤ 1e-12 max|F|` (docs/theory.md §5.6, eqs. (30)–(31), and §10.1).
    /// With `corrections = 0` this is exactly the one-shot scheme of
    /// docs/theory.md §5.2 (eq. (23)), whose residual is corrected by the next
    /// increment instead.
    #[cfg(test)]
    pub(crate) fn advance(&mut self, law: &ContactLaw, dl1: T, dl2: T) -> Failures {
        self.advance_with(law, &Limits::uniform(law), dl1, dl2)
    }

    /// [`Cell::advance`] with the cell's own bond strengths `lim`
    /// (docs/theory.md §13).
    #[inline(always)]
    pub(crate) fn advance_with(
        &mut self,
        law: &ContactLaw,
        lim: &Limits,
        dl1: T,
        dl2: T,
    ) -> Failures {
        let mut fails = NO_FAILURES;
        self.passes(law, lim, dl1, dl2, &mut fails, false);
        for _ in 0..law.corrections {
            if self.collapsed
                || self.residual(law).v().abs() <= EQUILIBRIUM_TOL * self.force_scale()
            {
                break;
            }
            let (kept, kept_fails) = (*self, fails);
            if !self.correct(law, lim) {
                self.passes(law, lim, T::c(0.0), T::c(0.0), &mut fails, true);
            }
            // Near a limit point of a sliding cell (the slide-form system
            // close to singular) Newton at fixed `(l1, l2)` can diverge: one
            // correction turned α by radians and d1 negative, and the next
            // ones "converged" on that inside-out cell. Such a correction is
            // undone, and the residual left to the next increment
            // (docs/theory.md §5.2, §10.1).
            if !self.admissible() {
                (*self, fails) = (kept, kept_fails);
                break;
            }
        }
        fails
    }

    /// A geometry that is a hexagon: positive branch lengths, `0 < α < π`.
    #[inline]
    fn admissible(&self) -> bool {
        self.collapsed
            || (self.d1.v() > 0.0
                && self.d2.v() > 0.0
                && self.alpha.v() > 0.0
                && self.alpha.v() < std::f64::consts::PI)
    }

    /// One equilibrium correction at fixed `(l1, l2)` when it crosses no
    /// limit (the common case); `false` leaves the cell unchanged for the
    /// general event loop (docs/theory.md eq. (30)).
    #[inline(always)]
    fn correct(&mut self, law: &ContactLaw, lim: &Limits) -> bool {
        let form = form_of(self.c1);
        let k = self.stiffness(law);
        let rows = self.rows12_fixed();
        let Some(x) = self.solve_row3(law, k, form, &rows, true) else {
            return false;
        };
        let trial = self.trial_forces(law, k, form, &x);
        if self.first_event(law, lim, form, trial).is_some() {
            return false;
        }
        self.d1 = self.d1 + x.dd1;
        self.d2 = self.d2 + x.dd2;
        self.turn_alpha(x.da);
        (self.fn1, self.ft1, self.fn2) = trial;
        true
    }

    /// The event loop of one increment. In a `correction`, failures are
    /// recorded at the end of the increment and sliding is not reconsidered.
    fn passes(
        &mut self,
        law: &ContactLaw,
        lim: &Limits,
        dl1: T,
        dl2: T,
        fails: &mut Failures,
        correction: bool,
    ) {
        let mut done = T::c(0.0); // fraction of the increment consumed
        let mut collapsed_here = false;
        let event_scheme = matches!(law.scheme, Scheme::Event);
        let mut pass = 0usize;
        let at = |done: f64| if correction { 1.0 } else { done };
        loop {
            let last = !event_scheme || pass >= law.max_events;
            pass += 1;
            let span = T::c(1.0) - done;
            let (pl1, pl2) = (span * dl1, span * dl2);
            if self.collapsed {
                let (dd1, dd2) = self.collapsed_increment(pl1, pl2);
                // A collapsed cell follows the lengths without resistance, and
                // can be squeezed until d ≤ 0: it re-forms only as a hexagon.
                let hexagon = |c: &Self, s: &T| {
                    c.d1.v() + s.v() * dd1.v() > 0.0 && c.d2.v() + s.v() * dd2.v() > 0.0
                };
                if law.recontact && !last {
                    if let Some(s) = self
                        .recontact_fraction(law, dd1, dd2)
                        .filter(|s| hexagon(self, s))
                    {
                        // A cell that collapsed in this increment may not re-form
                        // at the very instant it collapsed (no chattering).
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
            // A nearly singular system (a cell close to a mechanism, for
            // example sliding near a limit point) can give a solution that
            // turns the cell inside out (d ≤ 0, or α outside (0, π)): the
            // linearised step has no meaning, and the cell is treated as the
            // mechanism it nearly is. (A correction is undone instead, in
            // `advance_with`.)
            let inside_out = !correction
                && solved.as_ref().is_some_and(|(_, x)| {
                    let a = self.alpha.v() + x.da.v();
                    self.d1.v() + x.dd1.v() <= 0.0
                        || self.d2.v() + x.dd2.v() <= 0.0
                        || a <= 0.0
                        || a >= std::f64::consts::PI
                });
            let Some((form, x)) = solved.filter(|_| !inside_out) else {
                // A singular cell system is a mechanism: the cell vanishes.
                let (dd1, dd2) = self.collapsed_increment(pl1, pl2);
                self.d1 = self.d1 + dd1;
                self.d2 = self.d2 + dd2;
                self.collapse();
                return;
            };
            let before = (self.fn1, self.ft1, self.fn2);
            let trial = self.trial_forces(law, self.stiffness(law), form, &x);
            // The limits are tested on the end state only when an event may
            // sit exactly at its end (s = 1), or when the cap is reached.
            let mut at_end = last;
            if !last {
                if let Some((s, ev)) = self.first_event(law, lim, form, trial) {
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
                        if let Some(k) = self.apply(law, lim, ev, true) {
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
                self.settle(law, lim, b, d, sp, fails);
            }
            return;
        }
    }
}
