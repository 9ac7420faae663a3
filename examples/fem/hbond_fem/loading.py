"""The biaxial test: the specimen's material points and the load-step loop."""

from __future__ import annotations

import math
import pathlib
import time
from typing import Any, Dict, List, Optional, Sequence

import numpy as np

import hbond

from . import cascade, post
from .assembly import Assembly
from .gradient import SecondGradient, check_internal_length
from .mesh import Specimen
from .post import ResponseWriter, StepResult
from .solver import LINEAR_SOLVERS, KrylovSolver, NewtonOptions, NotConverged, newton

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
    """The specimen (:class:`hbond_fem.mesh.Specimen`), its material points
    and its loading.

    ``imperfection`` places a weak element: ``(x, y, factor)`` multiplies the
    bond strengths of the element containing the point ``(x, y)`` (in
    fractions of the width and height) by ``factor``; with
    ``imperfection_radius`` [m], the Gauss points within that distance of
    the point instead (a weak zone of one size on every mesh, as a
    comparison of meshes needs). ``strength_field``
    gives a factor to every Gauss point instead (an array of ``n`` values).

    With a ``dask.distributed`` ``client``, the Gauss points are
    ``hbond.DistributedMaterialPoints`` on its workers (``partitions`` of
    them, by default one per worker) instead of one local
    ``hbond.MaterialPoints``: the same results bit for bit (docs/distributed.md).

    ``internal_length`` [m] regularizes the localization: a second-gradient
    medium with that internal length (:mod:`hbond_fem.gradient`, docs/fem.md,
    "Regularization"); at 0 (the default) there is none and the code is that
    of the plain example. ``mesh_skew`` and ``mesh_jitter`` distort the mesh
    (:class:`hbond_fem.mesh.Specimen`). ``linear_solver`` is ``"direct"``
    (SciPy's SuperLU at every Newton iteration, the default) or
    ``"krylov"`` (:class:`hbond_fem.solver.KrylovSolver`: GMRES preconditioned
    by the factors of an earlier stiffness; docs/fem.md, "A faster solve").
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
        client: Optional[Any] = None,
        partitions: Optional[int] = None,
        internal_length: float = 0.0,
        mesh_skew: float = 0.0,
        mesh_jitter: float = 0.0,
        imperfection_radius: Optional[float] = None,
        linear_solver: str = "direct",
    ) -> None:
        if linear_solver not in LINEAR_SOLVERS:
            raise ValueError(f"linear_solver {linear_solver!r}: must be one of {', '.join(LINEAR_SOLVERS)}")
        self.internal_length = check_internal_length(internal_length, width, height)
        self.specimen = spec = Specimen(nx, ny, width, height, pressure, skew=mesh_skew, jitter=mesh_jitter)
        self.asm = Assembly(spec)
        self.nx, self.ny, self.width, self.height = nx, ny, width, height
        self.pressure = pressure
        self.mesh, self.basis, self.xq = spec.mesh, spec.basis, spec.xq
        self.ne, self.nq, self.n = spec.ne, spec.nq, spec.n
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
        fabric = {"directions": directions, "opening_angle_deg": OPENING_ANGLE_DEG}
        kw = dict(
            material=MATERIAL if material is None else material,
            fabric=fabric,
            numerics=numerics,
            pressure=pressure,
            steps=consolidation_steps,
        )
        if client is None:
            if partitions is not None:
                raise ValueError(f"partitions={partitions!r}: partitions are those of a Dask client, and none is given")
            self.points = hbond.MaterialPoints(self.n, **kw)
        else:
            self.points = hbond.DistributedMaterialPoints(client, self.n, partitions=partitions, **kw)
        factors = np.ones(self.n)
        if strength_field is not None:
            factors = np.asarray(strength_field, dtype=float).copy()
        if imperfection is not None:
            fx, fy, f = imperfection
            e = spec.element_at(fx * width, fy * height)
            self.weak_element = e
            if imperfection_radius is None:
                factors[e * self.nq : (e + 1) * self.nq] *= f
            else:
                if not (math.isfinite(imperfection_radius) and imperfection_radius > 0.0):
                    raise ValueError(f"imperfection_radius {imperfection_radius!r}: must be a positive, finite length [m]")
                r2 = (self.xq[0].ravel() - fx * width) ** 2 + (self.xq[1].ravel() - fy * height) ** 2
                inside = r2 <= imperfection_radius**2
                if not inside.any():
                    raise ValueError(f"imperfection_radius {imperfection_radius!r}: no Gauss point within it; at least one element size")
                factors[inside] *= f
        else:
            self.weak_element = None
        self.points.strength_factor = factors
        self.shear_modulus = None
        if self.internal_length > 0.0:
            # The reference modulus of D = G ℓ²: the shear modulus of the
            # consolidated points (dσ12 = 2G dε12), from their tangent.
            _, d = self.points.integrate(np.zeros((self.n, 3)), tangent=True)
            self.points.revert()
            self.shear_modulus = float(np.mean(d[:, 2, 2]) / 2.0)
            self.asm = SecondGradient(spec, self.internal_length, self.shear_modulus)
        self.linear_solver = linear_solver
        if linear_solver == "krylov":
            self.asm.linear_solver = KrylovSolver(ordering=self.asm.ordering)
        self.u = np.zeros(self.asm.ndofs)
        self.delta = 0.0  # top platen displacement, downward positive
        self.gamma = np.zeros(self.n)  # accumulated shear strain per Gauss point
        self.gamma_at_peak = np.zeros(self.n)
        self.bands: Dict[int, Dict[str, Dict[str, float]]] = {}
        self.last_du: Optional[np.ndarray] = None
        self.last_dd = 0.0

    def element_at(self, x: float, y: float) -> int:
        """The element containing ``(x, y)``."""
        return self.specimen.element_at(x, y)

    def element_values(self, v: np.ndarray) -> np.ndarray:
        """A value per Gauss point averaged per element."""
        return self.specimen.element_values(v)

    def volume_average(self, v: np.ndarray) -> float:
        """The volume average of a value per Gauss point."""
        return self.specimen.volume_average(v)

    # ------------------------------------------------------------ solution

    def newton(self, dd: float) -> tuple:
        """:func:`hbond_fem.solver.newton` of the platen step ``dd`` from the committed state."""
        options = NewtonOptions(self.tol, self.max_iterations, self.relaxations is not None, self.early_cascade)
        return newton(self.points, self.asm, dd, options, self.last_du, self.last_dd, self.u if self.regularized else None)

    @property
    def regularized(self) -> bool:
        """Whether the localization is regularized (an internal length above 0)."""
        return self.internal_length > 0.0

    def commit(self, du: np.ndarray, dd: float) -> None:
        """Integrate ``du`` and commit it, balanced or not."""
        de = self.asm.strain_of(du)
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
        self.f_int = self.asm.internal_force(self.points.stress, self.u)

    def advance(self, target_delta: float) -> tuple:
        """Move the top platen to ``target_delta`` and balance the forces
        there, cutting the step as needed; return ``(iterations, cuts,
        relaxations, residual history of the last solve)``. A brittle jump
        is relaxed by :mod:`hbond_fem.cascade`."""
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
                past = None
                if not spent and len(e.iterates) == 2:
                    past = cascade.relax(self.points, self.asm, e.iterates, self.bisections, e.events)
                if past is not None:
                    self.commit(past, dd)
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
                    self.commit(cascade.first_events(self.points, self.asm, dd, e.best[1], self.bisections), dd)
                    balanced = False
                    continue
                factor = 0.5
            except hbond.PointFailure as e:
                # The point's proposed factor, but at most a cut by 10: a
                # factor of 1e-6 (a wild Newton iterate that inverts a point)
                # says little about the load step.
                factor = max(0.1, min(0.5, e.step_factor))
            else:
                self.points.update()
                de = self.asm.strain_of(du)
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
        return self.asm.relative_residual(self.f_int)

    def axial_stress(self) -> float:
        """The mean axial stress on the top platen [Pa], compression positive."""
        return -float(np.sum(self.f_int[self.specimen.top_y])) / self.width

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
        self.f_int = self.asm.internal_force(self.points.stress, self.u)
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
                    post.plot_response(out / "axial_stress.png", rows)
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
        given (:func:`hbond_fem.post.fit_band`). Returns its inclination to
        the horizontal [deg], the ratio largest/median, the spread across the
        line and the band width (both in element sizes)."""
        g = self.gamma - self.gamma_at_peak if since_peak else self.gamma
        if not g.max() > 0.0:
            raise ValueError(
                "no shear strain since the peak: the step is at or before the peak so far"
                if since_peak
                else "no shear strain yet"
            )
        return post.fit_band(self.xq[0].ravel(), self.xq[1].ravel(), g, self.width / self.nx, fraction, where)

    def branches(self, fraction: float = 0.5, since_peak: bool = True) -> Dict[str, Dict[str, float]]:
        """The band as two branches: the Gauss points of :meth:`band` split
        at the abscissa of the largest strain, each side fitted by its own
        line. A wedge (two conjugate branches meeting under a platen) has one
        inclination per branch, which one line through both cannot give.
        Sides with fewer than 5 points, or whose points lie on one line of
        Gauss points (a column: no inclination to fit), are left out."""
        g = self.gamma - self.gamma_at_peak if since_peak else self.gamma
        return post.fit_branches(self.xq[0].ravel(), self.xq[1].ravel(), g, self.width / self.nx, fraction)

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
        plot_field = post.plot_field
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
