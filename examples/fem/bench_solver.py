"""The linear solves of the finite-element example, direct against Krylov,
side by side on the same systems (docs/fem.md, "A faster solve").

    python examples/fem/bench_solver.py [biaxial.py options]

runs examples/fem/biaxial.py with the given options and the direct solver
(SciPy's SuperLU), and solves every system of its Newton iterations a second
time with :class:`hbond_fem.solver.KrylovSolver` (GMRES on the factors of an
earlier stiffness), alternately first. The run follows the direct solutions,
so both solvers see the same sequence of systems, the one a direct run
solves. At the end it prints the time of each solver over all systems, its
ratio, the Krylov solver's factorizations and GMRES iterations, and the
largest difference between the two solutions relative to the direct one.
"""

from __future__ import annotations

import sys
import time

import numpy as np

import hbond_fem.solver as solver
from hbond_fem.cli import main as fem_main


class Shadow:
    """``solver.solve`` replaced: each system solved by SuperLU and by a
    :class:`hbond_fem.solver.KrylovSolver`, timed, the direct solution returned."""

    def __init__(self) -> None:
        self.direct = solver.solve
        self.krylov = None
        self.times = {"direct": 0.0, "krylov": 0.0}
        self.systems = 0
        self.worst = 0.0

    def __call__(self, asm, k, rhs):
        if self.krylov is None:
            self.krylov = solver.KrylovSolver(ordering=asm.ordering)
        order = ("direct", "krylov") if self.systems % 2 == 0 else ("krylov", "direct")
        out = {}
        for name in order:
            t0 = time.perf_counter()
            out[name] = self.direct(asm, k, rhs) if name == "direct" else self.krylov.solve(k, rhs)
            self.times[name] += time.perf_counter() - t0
        self.systems += 1
        scale = float(np.linalg.norm(out["direct"]))
        if scale > 0.0:
            self.worst = max(self.worst, float(np.linalg.norm(out["krylov"] - out["direct"])) / scale)
        return out["direct"]


def main(argv=None) -> int:
    shadow = Shadow()
    solver.solve = shadow
    try:
        code = fem_main(argv)
    finally:
        solver.solve = shadow.direct
    k, d = shadow.krylov, shadow.times
    if k is None:
        print("no linear system was solved")
        return code
    print(
        f"{shadow.systems} systems: direct {d['direct']:.1f} s, krylov {d['krylov']:.1f} s "
        f"({d['direct'] / max(d['krylov'], 1e-12):.2f}× faster); krylov: {k.factorizations} factorizations, "
        f"{k.krylov_solves} GMRES solves ({k.krylov_iterations} iterations); largest difference "
        f"{shadow.worst:.1e} of the direct solution"
    )
    return code


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
