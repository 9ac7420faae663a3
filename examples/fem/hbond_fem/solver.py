"""The global Newton iteration of one load step, with a backtracking line search, and its linear solvers: SuperLU at every iteration, or GMRES on the factors of an earlier stiffness (:class:`KrylovSolver`)."""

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


#: The linear solvers of ``--linear-solver`` (docs/fem.md, "A faster solve").
LINEAR_SOLVERS = ("direct", "krylov")


class KrylovSolver:
    """GMRES preconditioned by the LU factors of an earlier stiffness
    (docs/fem.md, "A faster solve").

    A load step changes the stiffness where material points soften, fail or
    slide: a change of low rank against the factored matrix, which GMRES
    resolves in a few iterations, each costing one product with the matrix
    and one pair of triangular solves, where a factorization costs 30 to 80
    of them (40×80 and 80×160 with the second-gradient term). The factors are
    renewed when GMRES does not reach ``rtol`` within ``max_iterations`` (the
    solve is then repeated with the new factors) or needed more than
    ``refactor_after`` iterations (for the next solve). Each solution is
    checked against the true residual ``|k x − rhs| ≤ rtol |rhs|``, so that
    Newton sees a solve as exact as the direct one to ``rtol``: the
    iteration counts and the converged states are those of the direct solver
    up to the tolerances, not bit for bit."""

    def __init__(
        self,
        ordering: Optional[str] = None,
        rtol: float = 1e-10,
        max_iterations: int = 40,
        refactor_after: int = 20,
    ) -> None:
        if not (0.0 < rtol < 1.0):
            raise ValueError(f"rtol {rtol!r}: must lie in (0, 1)")
        if max_iterations < 1 or refactor_after < 1:
            raise ValueError(f"max_iterations {max_iterations!r}, refactor_after {refactor_after!r}: must be 1 or more")
        self.ordering, self.rtol = ordering, float(rtol)
        self.max_iterations, self.refactor_after = int(max_iterations), int(refactor_after)
        self._lu = None
        self._stale = False
        #: Factorizations done, GMRES solves accepted, and their iterations.
        self.factorizations = 0
        self.krylov_solves = 0
        self.krylov_iterations = 0

    def _factor(self, k) -> None:
        options = {} if self.ordering is None else {"permc_spec": self.ordering}
        self._lu = spla.splu(k, **options)
        self._stale = False
        self.factorizations += 1

    def solve(self, k, rhs: np.ndarray) -> np.ndarray:
        """``k⁻¹ rhs`` to the relative residual ``rtol`` (``k`` a CSC matrix)."""
        if self._lu is not None and not self._stale and self._lu.shape == k.shape:
            x, its = self._gmres(k, rhs)
            if x is not None:
                self.krylov_solves += 1
                self.krylov_iterations += its
                self._stale = its > self.refactor_after
                return x
        self._factor(k)
        return self._lu.solve(rhs)

    def _gmres(self, k, rhs: np.ndarray) -> tuple:
        """GMRES with the current factors; ``(x, iterations)``, or ``(None,
        iterations)`` when the true residual misses ``rtol``."""
        norm = float(np.linalg.norm(rhs))
        if norm == 0.0:
            return np.zeros_like(rhs), 0
        lu = self._lu
        m = spla.LinearOperator(k.shape, matvec=lu.solve, dtype=float)
        count = [0]

        def tick(_):
            count[0] += 1

        x, info = spla.gmres(
            k,
            rhs,
            x0=lu.solve(rhs),
            M=m,
            rtol=0.1 * self.rtol,
            atol=0.0,
            restart=self.max_iterations,
            maxiter=1,
            callback=tick,
            callback_type="pr_norm",
        )
        ok = info >= 0 and np.all(np.isfinite(x)) and np.linalg.norm(k @ x - rhs) <= self.rtol * norm
        return (x if ok else None), count[0]


def solve(asm: Assembly, k, rhs: np.ndarray) -> np.ndarray:
    """``k⁻¹ rhs`` by the assembly's linear solver: SciPy's SuperLU with
    the column ordering that the assembly asks for (``asm.ordering``;
    SuperLU's default when ``None``), or ``asm.linear_solver`` when it is a
    :class:`KrylovSolver`."""
    krylov = getattr(asm, "linear_solver", None)
    if krylov is not None:
        return krylov.solve(k, rhs)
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
