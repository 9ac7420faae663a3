"""The global Newton iteration of one load step, with a backtracking line search."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import List, Optional, Sequence

import numpy as np
import scipy.sparse.linalg as spla

import hbond

from .assembly import Assembly


class NotConverged(Exception):
    """The global Newton iteration did not converge; ``iterates`` holds its
    last two displacement increments (the two sides of a brittle jump when
    it oscillates) and ``events`` their numbers of events."""

    def __init__(
        self,
        message: str,
        iterates: Sequence[np.ndarray] = (),
        history: Sequence[float] = (),
        best: tuple = (math.inf, None),
        events: Sequence[int] = (),
    ) -> None:
        super().__init__(message)
        self.iterates = list(iterates)
        self.history = list(history)
        self.best = best
        self.events = list(events)


@dataclass
class NewtonOptions:
    """How :func:`newton` iterates."""

    #: Relative residual tolerance.
    tol: float = 1e-8
    #: Iterations per solve.
    max_iterations: int = 30
    #: A relaxation budget per load step is set: a shorter line search.
    budget: bool = False
    #: Stop at the first sign of a brittle cascade (docs/fem.md, "Cost").
    early_cascade: bool = False


def solve(asm: Assembly, k, rhs: np.ndarray) -> np.ndarray:
    """``k⁻¹ rhs`` by SciPy's SuperLU, with the column ordering that the
    assembly asks for (``asm.ordering``; SuperLU's default when ``None``)."""
    if asm.ordering is None:
        return spla.spsolve(k, rhs)
    return spla.spsolve(k, rhs, permc_spec=asm.ordering)


def newton(
    points: "hbond.MaterialPoints",
    asm: Assembly,
    dd: float,
    options: NewtonOptions,
    last_du: Optional[np.ndarray] = None,
    last_dd: float = 0.0,
    u0: Optional[np.ndarray] = None,
) -> tuple:
    """Solve the step that moves the top platen down by ``dd`` from the
    committed state of ``points``; return ``(du, iterations, residual
    history, stress, f_int)``, with the trial state of ``du`` integrated (not
    committed). The first iterate extrapolates ``last_du`` (the increment of
    a platen step ``last_dd``) when given, else it is the tangent predictor.
    ``u0`` is the committed total of the unknowns, which a regularization's
    terms depend on (:class:`hbond_fem.gradient.SecondGradient`); the plain
    assembly ignores it.
    The line search halves a correction that does not reduce the residual
    or that makes a material point fail before the failure is passed on.
    Raises :class:`NotConverged` (the points reverted), ``hbond.PointFailure``
    (a point that failed at every trial of the line search) or another
    ``hbond.HbondError``."""
    n, free, fixed = asm.specimen.n, asm.free, asm.fixed
    ndofs = asm.ndofs
    base = asm.platen(dd)
    total = (lambda du: du) if u0 is None else (lambda du: u0 + du)
    if last_du is not None and last_dd > 0.0:
        # Extrapolation of the last converged step.
        correction = np.zeros(ndofs)
        correction[free] = last_du[free] * (dd / last_dd)
    else:
        # Tangent predictor from the committed state.
        stress, d = points.integrate(np.zeros((n, 3)), tangent=True)
        points.revert()
        r = asm.internal_force(stress, u0) - asm.fext
        k = asm.stiffness(d)
        rhs = -(r[free] + k[free][:, fixed] @ base[fixed])
        correction = np.zeros(ndofs)
        correction[free] = solve(asm, k[free][:, free].tocsc(), rhs)
    du = base
    history: List[float] = []
    iterates: List[np.ndarray] = []
    events: List[int] = []
    early = options.early_cascade
    alphas = (1.0, 0.5, 0.25) if options.budget else (1.0, 0.5, 0.25, 0.125, 0.0625, 0.03125)
    res = math.inf
    best = (math.inf, None)
    for it in range(1, options.max_iterations + 1):
        # A backtracking line search on the residual: the full Newton
        # step first; halved when it does not reduce the residual (the
        # response is piecewise smooth: stick-slip and failures make kinks
        # on which a plain Newton iteration can cycle), or when it makes a
        # material point fail.
        failure, chosen = None, None
        for alpha in alphas:
            trial = du + alpha * correction
            try:
                stress, d = points.integrate(asm.strain_of(trial), tangent=True)
            except hbond.PointFailure as e:
                failure = e
                continue
            f_int = asm.internal_force(stress, total(trial))
            r = f_int - asm.fext
            res_t = np.linalg.norm(r[free]) / asm.reference(f_int)
            if chosen is None or res_t < chosen[0]:
                chosen = (res_t, trial, stress, d, f_int, r, int(np.sum(points.trial_events)))
            if res_t <= (1.0 - 0.1 * alpha) * res or res_t <= options.tol:
                break
        if chosen is None:
            raise failure  # type: ignore[misc]
        res, du, stress, d, f_int, r, ev = chosen
        if chosen[1] is not trial:
            # The best trial was not the last integrated: integrate it again.
            stress, d = points.integrate(asm.strain_of(du), tangent=True)
        history.append(res)
        events.append(ev)
        iterates = (iterates + [du.copy()])[-2:]
        if res < best[0]:
            best = (res, du.copy())
        if res <= options.tol:
            return du, it, history, stress, f_int
        if not np.isfinite(res):
            break
        # No progress in 8 iterations: Newton is cycling.
        if it > 8 and min(history[-8:]) > best[0]:
            break
        # A cascade is recognised at once: the events changed at each of
        # the last two iterations and the residual did not halve.
        if early and it >= 3 and res > 0.5 * history[-2] and events[-1] != events[-2] != events[-3]:
            break
        k = asm.stiffness(d)
        correction = np.zeros(ndofs)
        correction[free] = solve(asm, k[free][:, free].tocsc(), -r[free])
    points.revert()
    raise NotConverged(
        f"Newton did not converge: relative residuals {['%.1e' % x for x in history]}",
        iterates,
        history,
        best,
        events[-2:],
    )
