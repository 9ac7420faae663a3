"""Plane-strain biaxial compression of a bonded specimen: finite elements
(scikit-fem) with an H-bond material point at every Gauss point
(``hbond.MaterialPoints``).

The specimen is ``width × height`` (1:2), meshed with bilinear quads and
2×2 Gauss points. The platens are rigid and smooth: the bottom is fixed
vertically (one node also horizontally), the top is displaced downward. The
confining pressure is a traction on the lateral faces. Every Gauss point is
first consolidated to that pressure (``MaterialPoints(pressure=...)``), so
the initial state is in equilibrium. Small strain.

Each load step is solved by a global Newton iteration on the force residual
with the consistent tangent of ``MaterialPoints.integrate``; the step is
cut when Newton does not converge or a material point fails (its
``step_factor``). A brittle cascade that no displacement balances at once
is relaxed: the jump is located, committed and the step solved again. With
``--fast`` (or ``relaxations=1``) a step gets one relaxation, and a step still
unbalanced after it is committed with its residual in ``response.csv``
(docs/fem.md, "Cost"). The material's convention is kept: compression positive,
components ``[11, 22, 12]`` with axis 1 vertical (the axial direction, as in
the ``biaxial`` stage) and axis 2 horizontal.

    python examples/fem/biaxial.py --nx 20 --ny 40 --fast --out fem-out

writes ``response.csv``, PNG figures and one progress line per step. Needs
the wheel's ``fem`` extra: ``pip install scikit-fem matplotlib``.
"""

from __future__ import annotations

import argparse
import csv
import math
import pathlib
import sys
import time
from dataclasses import dataclass, field
from typing import Dict, List, Optional, Sequence

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
import skfem

import hbond

#: Work conjugacy of the tensor components [11, 22, 12]: σ:ε = σ11 ε11 + σ22 ε22 + 2 σ12 ε12.
WORK = np.array([1.0, 1.0, 2.0])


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
class StepResult:
    """One converged load step."""

    step: int
    axial_strain: float
    axial_stress: float
    volumetric_strain: float
    bond_failure_ratio: float
    iterations: int
    cuts: int
    relaxations: int = 0
    residuals: List[float] = field(default_factory=list)
    #: Relative residual of the committed state at the end of the step: below
    #: the tolerance when the step is balanced, the out-of-balance force left
    #: to the next step when a relaxation budget ran out.
    residual: float = 0.0


# The material and opening angle this example and docs/fem.md were made
# with, written out so that they do not follow the defaults: the paper's
# calibration before the parameter search of docs/paper.md (ktp = ktb =
# 0.8 knp, α0 = 47°).
MATERIAL = {
    "radius": 1.0,
    "particle_stiffness": {"normal": 2.0e8, "tangential": 1.6e8},
    "friction_angle_deg": 30.0,
    "rotation_constraint": True,
    "bond": {
        "stiffness": {"normal": 2.0e8, "tangential": 1.6e8},
        "strength": {"compression": 5.0e5, "traction": 5.0e5, "shear": 6.0e5},
    },
}
OPENING_ANGLE_DEG = 47.0


class Biaxial:
    """The specimen, its mesh, its material points and its loading.

    ``imperfection`` places a weak element: ``(x, y, factor)`` multiplies the
    bond strengths of the element containing the point ``(x, y)`` (in
    fractions of the width and height) by ``factor``. ``strength_field``
    gives a factor to every Gauss point instead (an array of ``n`` values).
    """

    def __init__(
        self,
        nx: int = 10,
        ny: int = 20,
        width: float = 1.0,
        height: float = 2.0,
        pressure: float = 1.0e5,
        directions: int = 90,
        material: Optional[dict] = None,
        numerics: Optional[dict] = None,
        consolidation_steps: int = 100,
        imperfection: Optional[Sequence[float]] = None,
        strength_field: Optional[np.ndarray] = None,
        tol: float = 1e-8,
        max_iterations: int = 30,
        max_cuts: int = 10,
        bisections: int = 12,
        relaxations: Optional[int] = None,
        early_cascade: Optional[bool] = None,
    ) -> None:
        self.nx, self.ny, self.width, self.height = nx, ny, width, height
        self.pressure = pressure
        self.tol, self.max_iterations, self.max_cuts = tol, max_iterations, max_cuts
        self.bisections = bisections  # to locate a jump between two iterates
        # Relaxations allowed per load step (None: as many as the cascade
        # needs, up to 256, so that every step ends balanced). With a budget,
        # Newton also stops at the first sign of a cascade, and a step whose
        # budget ran out commits its best iterate unbalanced: docs/fem.md.
        self.relaxations = relaxations
        # Stop Newton at the first sign of a cascade, to relax it at once,
        # rather than after 8 iterations without progress (default: with a
        # budget only; on the 6×12 mesh of the localization test it made
        # the band less distinct, docs/fem.md).
        self.early_cascade = relaxations is not None if early_cascade is None else early_cascade
        self.unbalanced = 0  # load steps that ended unbalanced (residual above tol)
        mesh = skfem.MeshQuad.init_tensor(np.linspace(0.0, width, nx + 1), np.linspace(0.0, height, ny + 1))
        # intorder 3: 2×2 Gauss points on a quad.
        basis = skfem.Basis(mesh, skfem.ElementVector(skfem.ElementQuad1()), intorder=3)
        self.mesh, self.basis = mesh, basis
        ne, nq = basis.nelems, basis.X.shape[1]
        assert nq == 4, nq
        self.ne, self.nq, self.n = ne, nq, ne * nq
        # B maps the element's 8 displacement dofs to the material's strain
        # [e11, e22, e12] = [e_yy, e_xx, e_xy], tension positive (the sign is
        # flipped for the material below).
        b = np.zeros((3, 8, ne, nq))
        for i in range(8):
            g = basis.basis[i][0].grad  # (component, derivative, element, point)
            b[0, i] = g[1, 1]
            b[1, i] = g[0, 0]
            b[2, i] = 0.5 * (g[0, 1] + g[1, 0])
        self.B = b
        self.dx = basis.dx  # quadrature weight × det J, (element, point)
        self.dofs = basis.element_dofs  # (8, element)
        self.ndofs = basis.N
        self.xq = basis.mapping.F(basis.X)  # Gauss point coordinates (2, element, point)
        p = mesh.p
        tiny = 1e-9 * max(width, height)
        bottom = np.where(np.abs(p[1]) < tiny)[0]
        top = np.where(np.abs(p[1] - height) < tiny)[0]
        left = np.where(np.abs(p[0]) < tiny)[0]
        right = np.where(np.abs(p[0] - width) < tiny)[0]
        corner = bottom[np.argmin(p[0, bottom])]
        nd = basis.nodal_dofs  # (2, node)
        self.top_y = nd[1, top]
        fixed = np.concatenate([nd[1, bottom], nd[1, top], [nd[0, corner]]])
        self.fixed = np.unique(fixed)
        self.free = np.setdiff1d(np.arange(self.ndofs), self.fixed)
        # The confining traction on the lateral faces, lumped on the nodes of
        # the linear edges: +p on the left face (inward), -p on the right.
        fext = np.zeros(self.ndofs)
        for nodes, sign in ((left, 1.0), (right, -1.0)):
            ys = p[1, nodes]
            order = np.argsort(ys)
            nodes, ys = nodes[order], ys[order]
            for a, b_, ya, yb in zip(nodes[:-1], nodes[1:], ys[:-1], ys[1:]):
                half = 0.5 * (yb - ya) * pressure * sign
                fext[nd[0, a]] += half
                fext[nd[0, b_]] += half
        self.fext = fext
        fabric = {"directions": directions, "opening_angle_deg": OPENING_ANGLE_DEG}
        self.points = hbond.MaterialPoints(
            self.n,
            material=MATERIAL if material is None else material,
            fabric=fabric,
            numerics=numerics,
            pressure=pressure,
            steps=consolidation_steps,
        )
        factors = np.ones(self.n)
        if strength_field is not None:
            factors = np.asarray(strength_field, dtype=float).copy()
        if imperfection is not None:
            fx, fy, f = imperfection
            e = self.element_at(fx * width, fy * height)
            factors[e * nq : (e + 1) * nq] *= f
            self.weak_element = e
        else:
            self.weak_element = None
        self.points.strength_factor = factors
        self.u = np.zeros(self.ndofs)
        self.delta = 0.0  # top platen displacement, downward positive
        self.gamma = np.zeros(self.n)  # accumulated shear strain per Gauss point
        self.gamma_at_peak = np.zeros(self.n)
        self.bands: Dict[int, Dict[str, Dict[str, float]]] = {}
        self.last_du: Optional[np.ndarray] = None
        self.last_dd = 0.0
        # The sparsity pattern, once.
        rows = np.repeat(self.dofs[:, None, :], 8, axis=1)
        cols = np.repeat(self.dofs[None, :, :], 8, axis=0)
        self._rows, self._cols = rows.ravel(), cols.ravel()

    def element_at(self, x: float, y: float) -> int:
        """The element containing ``(x, y)``."""
        c = self.mesh.p[:, self.mesh.t].mean(axis=1)
        return int(np.argmin((c[0] - x) ** 2 + (c[1] - y) ** 2))

    # ------------------------------------------------------------ assembly

    def strain_of(self, u: np.ndarray) -> np.ndarray:
        """The material's strain (compression positive) of ``u`` at every Gauss point, ``(n, 3)``."""
        ue = u[self.dofs]  # (8, element)
        eps = np.einsum("kieq,ie->eqk", self.B, ue)
        return -eps.reshape(self.n, 3)

    def internal_force(self, stress: np.ndarray) -> np.ndarray:
        """``f_int = ∫ Bᵀ W σ dV`` with the mechanics sign (tension positive)."""
        s = -stress.reshape(self.ne, self.nq, 3) * WORK
        fe = np.einsum("kieq,eqk,eq->ie", self.B, s, self.dx)
        f = np.zeros(self.ndofs)
        np.add.at(f, self.dofs, fe)
        return f

    def stiffness(self, tangent: np.ndarray) -> sp.csr_matrix:
        """``K = ∫ Bᵀ W D B dV``: the consistent tangent of the residual."""
        d = tangent.reshape(self.ne, self.nq, 3, 3) * WORK[None, None, :, None]
        db = np.einsum("eqkl,ljeq->kjeq", d, self.B)
        ke = np.einsum("kieq,kjeq,eq->ije", self.B, db, self.dx)
        return sp.csr_matrix((ke.ravel(), (self._rows, self._cols)), shape=(self.ndofs, self.ndofs))

    # ------------------------------------------------------------ solution

    def reference(self, f_int: np.ndarray) -> float:
        return max(np.linalg.norm(self.fext), np.linalg.norm(f_int[self.fixed]), 1e-30)

    def newton(self, dd: float) -> tuple:
        """Solve the step that moves the top platen down by ``dd`` from the
        committed state; return ``(du, iterations, residual history, stress,
        f_int)``. A correction that makes a material point fail is halved
        (up to 5 times) before the failure is passed on. Raises
        ``NotConverged`` or ``hbond.HbondError``."""
        base = np.zeros(self.ndofs)
        base[self.top_y] = -dd
        if self.last_du is not None and self.last_dd > 0.0:
            # Extrapolation of the last converged step.
            correction = np.zeros(self.ndofs)
            correction[self.free] = self.last_du[self.free] * (dd / self.last_dd)
        else:
            # Tangent predictor from the committed state.
            stress, d = self.points.integrate(np.zeros((self.n, 3)), tangent=True)
            self.points.revert()
            r = self.internal_force(stress) - self.fext
            k = self.stiffness(d)
            rhs = -(r[self.free] + k[self.free][:, self.fixed] @ base[self.fixed])
            correction = np.zeros(self.ndofs)
            correction[self.free] = spla.spsolve(k[self.free][:, self.free].tocsc(), rhs)
        du = base
        history: List[float] = []
        iterates: List[np.ndarray] = []
        events: List[int] = []
        budget = self.relaxations is not None
        early = self.early_cascade
        alphas = (1.0, 0.5, 0.25) if budget else (1.0, 0.5, 0.25, 0.125, 0.0625, 0.03125)
        res = math.inf
        best = (math.inf, None)
        for it in range(1, self.max_iterations + 1):
            # A backtracking line search on the residual: the full Newton
            # step first; halved when it does not reduce the residual (the
            # response is piecewise smooth: stick-slip and failures make kinks
            # on which a plain Newton iteration can cycle), or when it makes a
            # material point fail.
            failure, chosen = None, None
            for alpha in alphas:
                trial = du + alpha * correction
                try:
                    stress, d = self.points.integrate(self.strain_of(trial), tangent=True)
                except hbond.HbondError as e:
                    if e.point is None:
                        raise
                    failure = e
                    continue
                f_int = self.internal_force(stress)
                r = f_int - self.fext
                res_t = np.linalg.norm(r[self.free]) / self.reference(f_int)
                if chosen is None or res_t < chosen[0]:
                    chosen = (res_t, trial, stress, d, f_int, r, int(np.sum(self.points.trial_events)))
                if res_t <= (1.0 - 0.1 * alpha) * res or res_t <= self.tol:
                    break
            if chosen is None:
                raise failure  # type: ignore[misc]
            res, du, stress, d, f_int, r, ev = chosen
            if chosen[1] is not trial:
                # The best trial was not the last integrated: integrate it again.
                stress, d = self.points.integrate(self.strain_of(du), tangent=True)
            history.append(res)
            events.append(ev)
            iterates = (iterates + [du.copy()])[-2:]
            if res < best[0]:
                best = (res, du.copy())
            if res <= self.tol:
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
            k = self.stiffness(d)
            correction = np.zeros(self.ndofs)
            correction[self.free] = spla.spsolve(k[self.free][:, self.free].tocsc(), -r[self.free])
        self.points.revert()
        raise NotConverged(
            f"Newton did not converge: relative residuals {['%.1e' % x for x in history]}",
            iterates,
            history,
            best,
            events[-2:],
        )

    def events(self, du: np.ndarray) -> int:
        """Bond failures and collapses that the increment ``du`` sets off."""
        self.points.integrate(self.strain_of(du), tangent=False)
        n = int(np.sum(self.points.trial_events))
        self.points.revert()
        return n

    def relax(self, dd: float, iterates: Sequence[np.ndarray], events: Sequence[int] = ()) -> bool:
        """A brittle jump (docs/theory.md §9.5): no displacement balances the
        forces, and Newton oscillates between the two sides of the jump.
        As the mixed-control driver does, locate the jump between the two
        iterates (bisection on the number of events), commit the side past
        it, unbalanced, and let the next solve restore the equilibrium at
        that platen displacement (a relaxation, which may set off more
        failures: a cascade). ``False`` when both sides have the same events:
        the step is then cut instead. ``events`` are those of the two
        iterates when Newton counted them already."""
        a, b = iterates[0], iterates[1]
        ea, eb = events if len(events) == 2 else (self.events(a), self.events(b))
        if ea == eb:
            return False
        if ea > eb:
            a, b, ea, eb = b, a, eb, ea
        lo, hi = 0.0, 1.0
        for _ in range(self.bisections):
            mid = 0.5 * (lo + hi)
            if self.events(a + mid * (b - a)) >= eb:
                hi = mid
            else:
                lo = mid
        self.commit(a + hi * (b - a), dd)
        return True

    def first_events(self, dd: float, du: np.ndarray) -> np.ndarray:
        """Along the segment from the platen increment alone to ``du``, the
        point just past the first onset of new events (bisection), or ``du``
        when there is none."""
        base = np.zeros(self.ndofs)
        base[self.top_y] = -dd
        e0, e1 = self.events(base), self.events(du)
        if e1 <= e0:
            return du
        lo, hi = 0.0, 1.0
        for _ in range(self.bisections):
            mid = 0.5 * (lo + hi)
            if self.events(base + mid * (du - base)) > e0:
                hi = mid
            else:
                lo = mid
        return base + hi * (du - base)

    def commit(self, du: np.ndarray, dd: float) -> None:
        """Integrate ``du`` and commit it, balanced or not."""
        de = self.strain_of(du)
        self.points.integrate(de, tangent=False)
        self.points.update()
        self.gamma += np.sqrt((de[:, 0] - de[:, 1]) ** 2 + (2.0 * de[:, 2]) ** 2)
        self.u += du
        self.delta += dd
        if self.relaxations is not None and dd > 0.0:
            # With a budget, the next solve extrapolates this increment
            # instead of starting from the tangent predictor (one integration
            # with the tangent and one solve less per step: 116 s → 100 s for
            # the 20×40 run of docs/fem.md, median residual 8.2e-3 → 1.1e-2).
            self.last_du, self.last_dd = du, dd
        else:
            self.last_du = None
        self.f_int = self.internal_force(self.points.stress)

    def advance(self, target_delta: float) -> tuple:
        """Move the top platen to ``target_delta`` and balance the forces
        there, cutting the step as needed; return ``(iterations, cuts,
        relaxations, residual history of the last solve)``."""
        iterations, cuts, relaxations = 0, 0, 0
        nominal = target_delta - self.delta
        dd_try = nominal
        history: List[float] = []
        balanced = False
        while not balanced or self.delta < target_delta - 1e-12 * nominal:
            dd = max(0.0, min(dd_try, target_delta - self.delta))
            try:
                du, its, history, stress, f_int = self.newton(dd)
            except NotConverged as e:
                iterations += len(e.history)
                budget = self.relaxations is not None
                spent = budget and relaxations >= self.relaxations
                if not spent and len(e.iterates) == 2 and self.relax(dd, e.iterates, e.events):
                    relaxations += 1
                    if relaxations > 256:
                        raise NotConverged(f"a cascade of more than 256 relaxations (platen at {self.delta:.6e})")
                    balanced = False
                    continue
                if budget and e.best[1] is not None:
                    # The budget is spent (or the jump could not be located):
                    # commit the best iterate, unbalanced, and end the step;
                    # the next step balances the residual with its new load.
                    relaxations += 1
                    self.commit(e.best[1], dd)
                    history = e.history
                    balanced = True
                    if dd > 0.0:
                        dd_try = min(nominal, 2.0 * dd)
                    continue
                if dd <= nominal / 16 and e.best[1] is not None:
                    # Cutting does not help: a cascade of events that no
                    # displacement balances at once. Commit the best iterate,
                    # unbalanced, and solve again (a relaxation).
                    relaxations += 1
                    if relaxations > 256:
                        raise NotConverged(f"a cascade of more than 256 relaxations (platen at {self.delta:.6e})")
                    self.commit(self.first_events(dd, e.best[1]), dd)
                    balanced = False
                    continue
                factor = 0.5
            except hbond.HbondError as e:
                if e.point is None:
                    raise
                # The point's proposed factor, but at most a cut by 10: a
                # factor of 1e-6 (a wild Newton iterate that inverts a point)
                # says little about the load step.
                factor = max(0.1, min(0.5, e.step_factor))
            else:
                self.points.update()
                de = self.strain_of(du)
                self.gamma += np.sqrt((de[:, 0] - de[:, 1]) ** 2 + (2.0 * de[:, 2]) ** 2)
                self.u += du
                self.delta += dd
                if dd > 0.0:
                    self.last_du, self.last_dd = du, dd
                    # After a cut, the step grows back (doubling) to its
                    # nominal size: one cut to 1e-7 of the step once made
                    # the rest of the step take millions of sub-steps.
                    dd_try = min(nominal, 2.0 * dd)
                self.f_int = f_int
                iterations += its
                balanced = True
                continue
            cuts += 1
            if cuts > self.max_cuts:
                raise NotConverged(f"the step could not be solved with {self.max_cuts} cuts (platen at {self.delta:.6e})")
            dd_try = dd * factor
            self.last_du = None
        return iterations, cuts, relaxations, history

    # ------------------------------------------------------------ outputs

    def residual(self) -> float:
        """The relative residual of the committed state (the step's measure of equilibrium)."""
        r = self.f_int - self.fext
        return float(np.linalg.norm(r[self.free]) / self.reference(self.f_int))

    def axial_stress(self) -> float:
        """The mean axial stress on the top platen [Pa], compression positive."""
        return -float(np.sum(self.f_int[self.top_y])) / self.width

    def volume_average(self, v: np.ndarray) -> float:
        w = self.dx.ravel()
        return float(np.sum(v * w) / np.sum(w))

    def element_values(self, v: np.ndarray) -> np.ndarray:
        return v.reshape(self.ne, self.nq).mean(axis=1)

    def run(
        self,
        axial_strain: float = 0.02,
        steps: int = 200,
        out: Optional[pathlib.Path] = None,
        figure_steps: Sequence[int] = (),
        progress: bool = True,
    ) -> List[StepResult]:
        """Run ``steps`` load steps to ``axial_strain``. With ``out``,
        ``response.csv`` gets its row as each step is computed (flushed), so
        that a crash or a Ctrl-C keeps every step done, and the figure of the
        response is drawn from the steps done whatever ends the run."""
        rows: List[StepResult] = []
        self.f_int = self.internal_force(self.points.stress)
        e0 = self.points.strain.copy()
        t0 = time.perf_counter()
        response = ResponseWriter(out / "response.csv") if out is not None else None
        try:
            self._steps(axial_strain, steps, rows, e0, t0, response, out, figure_steps, progress)
        finally:
            self.wall_time = time.perf_counter() - t0
            if response is not None:
                response.close()
                if rows:
                    plot_response(out / "axial_stress.png", rows)
        return rows

    def _steps(self, axial_strain, steps, rows, e0, t0, response, out, figure_steps, progress) -> None:
        for k in range(1, steps + 1):
            its, cuts, relaxations, history = self.advance(axial_strain * self.height * k / steps)
            strain = self.points.strain - e0
            row = StepResult(
                step=k,
                axial_strain=self.delta / self.height,
                axial_stress=self.axial_stress(),
                volumetric_strain=self.volume_average(strain[:, 0] + strain[:, 1]),
                bond_failure_ratio=self.volume_average(self.points.failure_ratio),
                iterations=its,
                cuts=cuts,
                relaxations=relaxations,
                residuals=history,
                residual=self.residual(),
            )
            rows.append(row)
            if response is not None:
                response.write(row)
            if row.residual > self.tol:
                self.unbalanced += 1
            if row.axial_stress >= max(r.axial_stress for r in rows):
                self.gamma_at_peak = self.gamma.copy()
            if progress:
                print(
                    f"step {k:4d}/{steps}  axial strain {100 * row.axial_strain:6.3f} %  "
                    f"axial stress {row.axial_stress / 1e3:9.2f} kPa  eps_v {100 * row.volumetric_strain:+7.3f} %  "
                    f"bond failure {row.bond_failure_ratio:5.3f}  Newton {its:3d}  cuts {cuts}  relaxations {relaxations}  "
                    f"residual {row.residual:7.1e}  "
                    f"gamma max/median {self.gamma.max() / max(np.median(self.gamma), 1e-300):6.2f}  "
                    f"{time.perf_counter() - t0:7.1f} s",
                    flush=True,
                )
            if out is not None and k in figure_steps:
                self.figures(out, k)

    def band(self, fraction: float = 0.5, since_peak: bool = False, where: Optional[np.ndarray] = None) -> Dict[str, float]:
        """The shear band: the Gauss points whose accumulated shear strain is
        at least ``fraction`` of the largest, fitted by a line (principal axis,
        weighted by the strain), among the points of the mask ``where`` if
        given. Returns its inclination to the horizontal [deg], the ratio
        largest/median, the spread across the line and the band width (both
        in element sizes)."""
        g = self.gamma - self.gamma_at_peak if since_peak else self.gamma
        if not g.max() > 0.0:
            raise ValueError(
                "no shear strain since the peak: the step is at or before the peak so far"
                if since_peak
                else "no shear strain yet"
            )
        sel = g >= fraction * g.max()
        if where is not None:
            sel &= where
        x = self.xq[0].ravel()[sel]
        y = self.xq[1].ravel()[sel]
        w = g[sel]
        cx, cy = np.average(x, weights=w), np.average(y, weights=w)
        cov = np.cov(np.vstack([x - cx, y - cy]), aweights=w)
        vals, vecs = np.linalg.eigh(cov)
        v = vecs[:, 1]
        angle = math.degrees(math.atan2(abs(v[1]), abs(v[0])))
        nrm = np.array([-v[1], v[0]])
        dist = (x - cx) * nrm[0] + (y - cy) * nrm[1]
        h = self.width / self.nx
        return {
            "inclination_deg": angle,
            "max_over_median": float(g.max() / max(np.median(g), 1e-300)),
            "points": int(sel.sum()),
            "aspect": float(math.sqrt(vals[1] / max(vals[0], 1e-300))),
            "width_elements": float((dist.max() - dist.min()) / h),
            "width": float(dist.max() - dist.min()),
            "rms_distance_elements": float(math.sqrt(np.average(dist**2, weights=w)) / h),
        }

    def branches(self, fraction: float = 0.5, since_peak: bool = True) -> Dict[str, Dict[str, float]]:
        """The band as two branches: the Gauss points of :meth:`band` split
        at the abscissa of the largest strain, each side fitted by its own
        line. A wedge (two conjugate branches meeting under a platen) has one
        inclination per branch, which one line through both cannot give.
        Sides with fewer than 5 points, or whose points lie on one line of
        Gauss points (a column: no inclination to fit), are left out."""
        g = self.gamma - self.gamma_at_peak if since_peak else self.gamma
        x0 = self.xq[0].ravel()[int(np.argmax(g))]
        x = self.xq[0].ravel()
        out: Dict[str, Dict[str, float]] = {}
        for side, keep in (("left", x <= x0), ("right", x >= x0)):
            if np.count_nonzero(keep & (g >= fraction * g.max())) >= 5:
                b = self.band(fraction, since_peak, where=keep)
                if b["aspect"] < 1e3:
                    out[side] = b
        return out

    def past_peak(self) -> bool:
        """Whether some shear strain accumulated since the peak so far (a
        step at or before it has none: no band since the peak to fit)."""
        return bool((self.gamma - self.gamma_at_peak).max() > 0.0)

    def figures(self, out: pathlib.Path, step: int) -> None:
        """The fields of ``step``. At or before the peak (so far) there is no
        strain since the peak: its band and figure are skipped, and the
        accumulated strain (from the start) is drawn as at any step."""
        out.mkdir(parents=True, exist_ok=True)
        self.bands[step] = {"accumulated": self.band()} if self.gamma.max() > 0.0 else {}
        if self.past_peak():
            self.bands[step]["since_peak"] = self.band(since_peak=True)
            for side, b in self.branches().items():
                self.bands[step][f"since_peak_{side}_branch"] = b
        np.savez_compressed(
            out / f"fields_step{step:04d}.npz",
            x=self.xq[0].ravel(),
            y=self.xq[1].ravel(),
            gamma=self.gamma,
            gamma_at_peak=self.gamma_at_peak,
            failure_ratio=self.points.failure_ratio,
            u=self.u,
        )
        plot_field(out / f"shear_strain_step{step:04d}.png", self, self.element_values(self.gamma), f"accumulated shear strain\nstep {step}")
        if self.past_peak():
            plot_field(
                out / f"shear_strain_since_peak_step{step:04d}.png",
                self,
                self.element_values(self.gamma - self.gamma_at_peak),
                f"shear strain since the peak\nstep {step}",
            )
        plot_field(
            out / f"bond_failure_step{step:04d}.png",
            self,
            self.element_values(self.points.failure_ratio),
            f"bond failure ratio\nstep {step}",
        )


RESPONSE_COLUMNS = [
    "step",
    "axial_strain",
    "axial_stress",
    "volumetric_strain",
    "bond_failure_ratio",
    "newton_iterations",
    "step_cuts",
    "relaxations",
    "residual",
]


class ResponseWriter:
    """``response.csv``, one row per load step, written and flushed as each
    step is computed."""

    def __init__(self, path: pathlib.Path) -> None:
        path.parent.mkdir(parents=True, exist_ok=True)
        self._file = open(path, "w", newline="")
        self._csv = csv.writer(self._file)
        self._csv.writerow(RESPONSE_COLUMNS)
        self._file.flush()

    def write(self, r: StepResult) -> None:
        self._csv.writerow(
            [r.step, repr(r.axial_strain), repr(r.axial_stress), repr(r.volumetric_strain), repr(r.bond_failure_ratio), r.iterations, r.cuts, r.relaxations, repr(r.residual)]
        )
        self._file.flush()

    def close(self) -> None:
        self._file.close()


def write_csv(path: pathlib.Path, rows: Sequence[StepResult]) -> None:
    w = ResponseWriter(path)
    try:
        for r in rows:
            w.write(r)
    finally:
        w.close()


def plot_field(path: pathlib.Path, spec: Biaxial, values: np.ndarray, title: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.collections import PolyCollection

    p = spec.mesh.p + spec.u[spec.basis.nodal_dofs]
    polys = p[:, spec.mesh.t].transpose(2, 1, 0)  # (element, corner, xy)
    fig, ax = plt.subplots(figsize=(3.6, 6.0), dpi=110)
    pc = PolyCollection(polys, array=values, cmap="viridis", edgecolors="face", linewidths=0.2)
    ax.add_collection(pc)
    ax.set_xlim(p[0].min() - 0.02, p[0].max() + 0.02)
    ax.set_ylim(p[1].min() - 0.02, p[1].max() + 0.02)
    ax.set_aspect("equal")
    ax.set_title(title, fontsize=9, loc="left")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    fig.colorbar(pc, ax=ax, shrink=0.8)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    plt.close(fig)


def plot_response(path: pathlib.Path, rows: Sequence[StepResult], reference: Optional[Dict[str, np.ndarray]] = None) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5.5, 4.0), dpi=110)
    ea = np.array([r.axial_strain for r in rows])
    sa = np.array([r.axial_stress for r in rows])
    ax.plot(100 * ea, sa / 1e3, "-", label="finite elements, top platen")
    if reference is not None:
        ax.plot(100 * reference["axial_strain"], reference["axial_stress"] / 1e3, "--", label="one material point")
    ax.set_xlabel("axial strain [%]")
    ax.set_ylabel("mean axial stress [kPa]")
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    plt.close(fig)


def balance_summary(rows: Sequence[StepResult], tol: float) -> str:
    """What the load steps ``rows`` committed out of balance, in one line:
    how many steps ended with a residual above ``tol`` (a relaxation budget
    spent: their residual is in ``response.csv``), the largest residual at
    the end of a step and its step, and the brittle cascades relaxed on the
    way (every relaxation commits a state out of balance; without a budget,
    the same step solves again and ends balanced)."""
    if not rows:
        return "no load step done"
    n = len(rows)
    worst = max(rows, key=lambda r: r.residual)
    ended = sum(1 for r in rows if r.residual > tol)
    relaxed = [r for r in rows if r.relaxations > 0]
    commits = sum(r.relaxations for r in rows)
    steps = f"{n} load step{'s' if n != 1 else ''}"
    if ended == 0:
        balance = f"{steps}, every one ended balanced (largest residual {worst.residual:.1e} at step {worst.step}, tolerance {tol:.0e})"
    else:
        balance = (
            f"{steps}, {ended} of them ended out of balance (the relaxation budget spent): "
            f"largest residual {worst.residual:.1e} at step {worst.step} against the tolerance {tol:.0e} "
            f"(column residual of response.csv)"
        )
    if not relaxed:
        return f"{balance}; no brittle cascade to relax"
    many = len(relaxed) != 1
    rebalanced = ", then balanced again within the step" if ended == 0 else ""
    return (
        f"{balance}; {len(relaxed)} step{'s' if many else ''} relaxed a brittle cascade, committing "
        f"{commits} state{'s' if commits != 1 else ''} out of balance on the way{rebalanced}"
    )


def main(argv: Optional[Sequence[str]] = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--nx", type=int, default=10, help="elements across the width")
    ap.add_argument("--ny", type=int, default=20, help="elements along the height")
    ap.add_argument("--directions", type=int, default=90, help="cell orientations per Gauss point")
    ap.add_argument("--pressure", type=float, default=1.0e5, help="confining pressure [Pa]")
    ap.add_argument("--strain", type=float, default=0.02, help="final axial strain")
    ap.add_argument("--steps", type=int, default=200, help="load steps")
    ap.add_argument("--imperfection", type=float, default=0.9, help="strength factor of the weak element (1: none)")
    ap.add_argument("--weak-at", type=float, nargs=2, default=(0.05, 0.3), metavar=("X", "Y"), help="the weak element, as fractions of width and height")
    ap.add_argument("--tol", type=float, default=1e-8, help="relative residual tolerance")
    ap.add_argument(
        "--relaxations",
        type=int,
        default=None,
        help="relaxations allowed per load step; past them the step is committed unbalanced "
        "(default: as many as the cascade needs, every step balanced; docs/fem.md)",
    )
    ap.add_argument(
        "--bisections", type=int, default=None, help="bisections to locate a brittle jump between two iterates (default 12; 4 with --fast)"
    )
    ap.add_argument("--max-iterations", type=int, default=None, help="Newton iterations per solve (default 30; 8 with --fast)")
    ap.add_argument(
        "--fast",
        action="store_true",
        help="the fast setting of docs/fem.md: --relaxations 1 --bisections 4 --max-iterations 8, "
        "each unless given (cascading steps end unbalanced, their residual in response.csv)",
    )
    ap.add_argument("--figures", type=int, nargs="*", default=None, help="steps with figures (default: a few)")
    ap.add_argument("--out", type=pathlib.Path, default=pathlib.Path("fem-out"))
    a = ap.parse_args(argv)
    imperfection = None if a.imperfection == 1.0 else (a.weak_at[0], a.weak_at[1], a.imperfection)
    # --fast fills in what was not given explicitly.
    fast = {"relaxations": 1, "bisections": 4, "max_iterations": 8} if a.fast else {"bisections": 12, "max_iterations": 30}
    for key, value in fast.items():
        if getattr(a, key) is None:
            setattr(a, key, value)
    if a.relaxations is not None and a.relaxations < 0:
        ap.error(f"--relaxations {a.relaxations}: must be 0 or more")
    if a.bisections < 1:
        ap.error(f"--bisections {a.bisections}: must be 1 or more")
    if a.max_iterations < 1:
        ap.error(f"--max-iterations {a.max_iterations}: must be 1 or more")
    spec = Biaxial(
        nx=a.nx,
        ny=a.ny,
        directions=a.directions,
        pressure=a.pressure,
        imperfection=imperfection,
        tol=a.tol,
        relaxations=a.relaxations,
        bisections=a.bisections,
        max_iterations=a.max_iterations,
    )
    figs = a.figures if a.figures is not None else sorted({a.steps // 2, 3 * a.steps // 4, a.steps})
    print(f"{spec.ne} elements × 4 Gauss points = {spec.n} material points × {a.directions} directions", flush=True)
    try:
        rows = spec.run(a.strain, a.steps, out=a.out, figure_steps=figs)
    except KeyboardInterrupt:
        print(f"interrupted: {a.out / 'response.csv'} keeps the steps done", file=sys.stderr)
        return 130
    for step, bands in sorted(spec.bands.items()):
        if "since_peak" not in bands:
            print(f"step {step}: at or before the peak so far, no shear strain since the peak (its figure skipped)")
        for kind, b in bands.items():
            print(
                f"step {step}, shear strain {kind.replace('_', ' ')}: band inclination {b['inclination_deg']:.1f}° to the "
                f"horizontal, max/median {b['max_over_median']:.1f}, aspect {b['aspect']:.1f}, "
                f"width {b['width_elements']:.1f} elements ({b['width']:.3f} m)"
            )
    print(f"done in {spec.wall_time:.1f} s: {balance_summary(rows, spec.tol)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
