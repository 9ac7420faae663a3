"""The linear solves of the finite-element example, direct against Krylov,
side by side on the same systems (docs/fem.md, "A faster solve").

    python examples/fem/bench_solver.py [--krylov MAX:REFACTOR ...] [biaxial.py options]

runs examples/fem/biaxial.py with the given options and the direct solver
(SciPy's SuperLU), and solves every system of its Newton iterations again
with one :class:`hbond_fem.solver.KrylovSolver` (GMRES on the factors of an
earlier stiffness) per setting of ``--krylov`` (its ``max_iterations`` and
``refactor_after``; default ``40:20``, the solver's defaults), the solvers in
turn first. The run follows the direct solutions, so every solver sees the
same sequence of systems, the one a direct run solves. At the end it prints,
for each Krylov setting, its time over all systems against the direct
solver's, its factorizations and GMRES iterations, and the largest
difference between its solutions and the direct ones, relative to the
direct ones.
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np

import hbond_fem.solver as solver
from hbond_fem.cli import main as fem_main


def setting(text: str) -> tuple:
    """``MAX:REFACTOR`` as two positive integers."""
    try:
        a, b = (int(v) for v in text.split(":"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"--krylov {text!r}: expected MAX:REFACTOR, two integers such as 40:20")
    if a < 1 or b < 1:
        raise argparse.ArgumentTypeError(f"--krylov {text!r}: both numbers must be 1 or more")
    return a, b


class Shadow:
    """``solver.solve`` replaced: each system solved by SuperLU and by one
    :class:`hbond_fem.solver.KrylovSolver` per setting, timed, the direct
    solution returned."""

    def __init__(self, settings) -> None:
        self.direct = solver.solve
        self.settings = list(settings)
        self.krylov = None
        self.names = ["direct"] + [f"{a}:{b}" for a, b in self.settings]
        self.times = dict.fromkeys(self.names, 0.0)
        self.worst = dict.fromkeys(self.names[1:], 0.0)
        self.systems = 0

    def __call__(self, asm, k, rhs):
        if self.krylov is None:
            self.krylov = {
                f"{a}:{b}": solver.KrylovSolver(ordering=asm.ordering, max_iterations=a, refactor_after=b)
                for a, b in self.settings
            }
        turn = self.systems % len(self.names)
        order = self.names[turn:] + self.names[:turn]
        out = {}
        for name in order:
            t0 = time.perf_counter()
            out[name] = self.direct(asm, k, rhs) if name == "direct" else self.krylov[name].solve(k, rhs)
            self.times[name] += time.perf_counter() - t0
        self.systems += 1
        scale = float(np.linalg.norm(out["direct"]))
        if scale > 0.0:
            for name in self.worst:
                diff = float(np.linalg.norm(out[name] - out["direct"])) / scale
                self.worst[name] = max(self.worst[name], diff)
        return out["direct"]


def main(argv=None) -> int:
    p = argparse.ArgumentParser(add_help=False)
    p.add_argument("--krylov", type=setting, nargs="+", default=[(40, 20)])
    own, rest = p.parse_known_args(argv)
    shadow = Shadow(own.krylov)
    solver.solve = shadow
    try:
        code = fem_main(rest)
    finally:
        solver.solve = shadow.direct
    if shadow.krylov is None:
        print("no linear system was solved")
        return code
    d = shadow.times["direct"]
    print(f"{shadow.systems} systems: direct {d:.1f} s")
    for name, k in shadow.krylov.items():
        t = shadow.times[name]
        print(
            f"krylov {name} (max_iterations:refactor_after): {t:.1f} s ({d / max(t, 1e-12):.2f}× faster); "
            f"{k.factorizations} factorizations, {k.krylov_solves} GMRES solves ({k.krylov_iterations} "
            f"iterations); largest difference {shadow.worst[name]:.1e} of the direct solution"
        )
    return code


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
