"""Brittle jumps and cascades (docs/theory.md §9.5): where no displacement
balances the forces, the jump is located, the side past it committed out of
balance, and the next solve restores the equilibrium (a relaxation)."""

from __future__ import annotations

from typing import Optional, Sequence

import numpy as np

import hbond

from .assembly import Assembly


def events(points: "hbond.MaterialPoints", asm: Assembly, du: np.ndarray) -> int:
    """Bond failures and collapses that the increment ``du`` sets off (the points reverted after)."""
    points.integrate(asm.strain_of(du), tangent=False)
    n = int(np.sum(points.trial_events))
    points.revert()
    return n


def relax(
    points: "hbond.MaterialPoints",
    asm: Assembly,
    iterates: Sequence[np.ndarray],
    bisections: int,
    counts: Sequence[int] = (),
) -> Optional[np.ndarray]:
    """A brittle jump: no displacement balances the forces, and Newton
    oscillates between the two sides of the jump, the two ``iterates``. As
    the mixed-control driver does, locate the jump between them (bisection
    on the number of events, ``bisections`` times) and return the increment
    just past it, to be committed unbalanced: the next solve restores the
    equilibrium at that platen displacement (a relaxation, which may set
    off more failures: a cascade). ``None`` when both sides have the same
    events: the step is then cut instead. ``counts`` are the events of the
    two iterates when Newton counted them already."""
    a, b = iterates[0], iterates[1]
    ea, eb = counts if len(counts) == 2 else (events(points, asm, a), events(points, asm, b))
    if ea == eb:
        return None
    if ea > eb:
        a, b, ea, eb = b, a, eb, ea
    lo, hi = 0.0, 1.0
    for _ in range(bisections):
        mid = 0.5 * (lo + hi)
        if events(points, asm, a + mid * (b - a)) >= eb:
            hi = mid
        else:
            lo = mid
    return a + hi * (b - a)


def first_events(points: "hbond.MaterialPoints", asm: Assembly, dd: float, du: np.ndarray, bisections: int) -> np.ndarray:
    """Along the segment from the platen increment ``dd`` alone to ``du``,
    the point just past the first onset of new events (bisection,
    ``bisections`` times), or ``du`` when there is none."""
    base = asm.specimen.platen(dd)
    e0, e1 = events(points, asm, base), events(points, asm, du)
    if e1 <= e0:
        return du
    lo, hi = 0.0, 1.0
    for _ in range(bisections):
        mid = 0.5 * (lo + hi)
        if events(points, asm, base + mid * (du - base)) > e0:
            hi = mid
        else:
            lo = mid
    return base + hi * (du - base)
