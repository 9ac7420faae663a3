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
    the mixed-control driver does, locate the jump between them and return
    the increment just past it, to be committed unbalanced: the next solve
    restores the equilibrium at that platen displacement (a relaxation,
    which may set off more failures: a cascade). ``None`` when both sides
    have the same events: the step is then cut instead. ``counts`` are the
    events of the two iterates when Newton counted them already.

    The library locates the jump (``MaterialPoints.locate_jump``: each
    point's whole jump along the path from the side with fewer events to
    the other, ``edge="last"``, bisected ``bisections`` times); the
    increment returned is past the jump of every point, the largest of
    their fractions."""
    a, b = iterates[0], iterates[1]
    ea, eb = counts if len(counts) == 2 else (events(points, asm, a), events(points, asm, b))
    if ea == eb:
        return None
    if ea > eb:
        a, b, ea, eb = b, a, eb, ea
    s = points.locate_jump(asm.strain_of(b), start=asm.strain_of(a), bisections=bisections, edge="last")
    if np.isnan(s).all():
        return None
    t = float(np.nanmax(s))
    return a + t * (b - a)


def first_events(points: "hbond.MaterialPoints", asm: Assembly, dd: float, du: np.ndarray, bisections: int) -> np.ndarray:
    """Along the segment from the platen increment ``dd`` alone to ``du``,
    the point just past the first onset of new events, or ``du`` when there
    is none: the smallest of the points' fractions that
    ``MaterialPoints.locate_jump`` gives (``bisections`` halvings)."""
    base = asm.platen(dd)
    s = points.locate_jump(asm.strain_of(du), start=asm.strain_of(base), bisections=bisections, edge="first")
    if np.isnan(s).all():
        return du
    t = float(np.nanmin(s))
    return base + t * (du - base)
