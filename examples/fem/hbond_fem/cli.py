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
import contextlib
import math
import pathlib
import sys
from typing import Any, Iterator, Optional, Sequence

from . import post
from .gradient import check_internal_length
from .loading import Biaxial
from .solver import LINEAR_SOLVERS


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
    ap.add_argument(
        "--weak-radius",
        type=float,
        default=None,
        metavar="R",
        help="the weak zone: the Gauss points within R [m] of --weak-at (default: the one element there)",
    )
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
    ap.add_argument(
        "--internal-length",
        type=float,
        default=0.0,
        metavar="L",
        help="internal length [m] of a second-gradient regularization of the localization "
        "(docs/fem.md, \"Regularization\"; default 0: none)",
    )
    ap.add_argument(
        "--mesh-skew", type=float, default=0.0, help="lean of the mesh's vertical lines in its middle (a slope; about 0.3 at most)"
    )
    ap.add_argument(
        "--mesh-jitter", type=float, default=0.0, help="pseudo-random moves of the interior nodes, in element sizes (below 0.25)"
    )
    ap.add_argument(
        "--linear-solver",
        choices=LINEAR_SOLVERS,
        default="direct",
        help="Newton's linear solves: SuperLU at every iteration (direct, the default) or GMRES preconditioned by "
        "the factors of an earlier stiffness (krylov; docs/fem.md, \"A faster solve\")",
    )
    ap.add_argument("--figures", type=int, nargs="*", default=None, help="steps with figures (default: a few)")
    ap.add_argument("--out", type=pathlib.Path, default=pathlib.Path("fem-out"))
    where = ap.add_mutually_exclusive_group()
    where.add_argument(
        "--workers",
        type=int,
        default=None,
        metavar="N",
        help="integrate the points on a dask.distributed LocalCluster of N worker processes "
        "(hbond.DistributedMaterialPoints; the same response.csv as without)",
    )
    where.add_argument(
        "--scheduler",
        default=None,
        metavar="ADDRESS",
        help="integrate the points on the workers of the Dask scheduler at ADDRESS (e.g. tcp://10.0.0.1:8786)",
    )
    ap.add_argument(
        "--partitions", type=int, default=None, help="partitions of the points with --workers or --scheduler (default: one per worker)"
    )
    a = ap.parse_args(argv)
    if a.workers is not None and a.workers < 1:
        ap.error(f"--workers {a.workers}: must be 1 or more")
    if a.partitions is not None and a.workers is None and a.scheduler is None:
        ap.error("--partitions: needs --workers or --scheduler")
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
    try:
        # The specimen of the example is 1 m × 2 m (hbond_fem.Biaxial's defaults).
        check_internal_length(a.internal_length, 1.0, 2.0, name="--internal-length")
    except ValueError as e:
        ap.error(str(e))
    if a.weak_radius is not None and not (math.isfinite(a.weak_radius) and a.weak_radius > 0.0):
        ap.error(f"--weak-radius {a.weak_radius}: must be a positive, finite length [m]")
    with dask_client(a.workers, a.scheduler) as client:
        return _run(a, imperfection, client)


@contextlib.contextmanager
def dask_client(workers: Optional[int], scheduler: Optional[str]) -> Iterator[Optional[Any]]:
    """A ``dask.distributed`` client on a new ``LocalCluster`` of ``workers``
    one-thread worker processes, or on the scheduler at ``scheduler``; ``None``
    (the points stay in this process) with neither. Closed on exit."""
    if workers is None and scheduler is None:
        yield None
        return
    try:
        from dask.distributed import Client, LocalCluster
    except ImportError:
        raise SystemExit("--workers and --scheduler need dask.distributed: pip install 'hbond[distributed]'") from None
    if scheduler is not None:
        with Client(scheduler) as client:
            n = len(client.scheduler_info()["workers"])
            print(f"Dask scheduler {scheduler}: {n} worker{'s' if n != 1 else ''}", flush=True)
            yield client
        return
    with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        with Client(cluster) as client:
            print(f"Dask LocalCluster of {workers} worker process{'es' if workers != 1 else ''} ({cluster.scheduler_address})", flush=True)
            yield client


def _run(a: argparse.Namespace, imperfection, client: Optional[Any]) -> int:
    spec = Biaxial(
        client=client,
        partitions=a.partitions,
        nx=a.nx,
        ny=a.ny,
        directions=a.directions,
        pressure=a.pressure,
        imperfection=imperfection,
        tol=a.tol,
        relaxations=a.relaxations,
        bisections=a.bisections,
        max_iterations=a.max_iterations,
        internal_length=a.internal_length,
        mesh_skew=a.mesh_skew,
        mesh_jitter=a.mesh_jitter,
        imperfection_radius=a.weak_radius,
        linear_solver=a.linear_solver,
    )
    figs = a.figures if a.figures is not None else sorted({a.steps // 2, 3 * a.steps // 4, a.steps})
    print(f"{spec.ne} elements × 4 Gauss points = {spec.n} material points × {a.directions} directions", flush=True)
    if spec.regularized:
        h = spec.specimen.element_size()
        print(
            f"second gradient: internal length {spec.internal_length:g} m = {spec.internal_length / h:.2g} elements, "
            f"G = {spec.shear_modulus / 1e6:.4g} MPa, D = G ℓ² = {spec.asm.second_gradient_modulus:.4g} N, "
            f"{spec.asm.ndofs} unknowns ({spec.specimen.ndofs} displacements)",
            flush=True,
        )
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
    krylov = spec.asm.linear_solver
    if krylov is not None:
        print(
            f"linear solves: {krylov.factorizations} factorizations, {krylov.krylov_solves} GMRES solves "
            f"({krylov.krylov_iterations} iterations) on the factors of an earlier stiffness"
        )
    print(f"done in {spec.wall_time:.1f} s: {post.balance_summary(rows, spec.tol)}")
    return 0
