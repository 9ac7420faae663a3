"""Speed against equilibrium: one specimen solved with every step balanced
(as many relaxations as each cascade needs) and with relaxation budgets per
load step, whose steps may end unbalanced (docs/fem.md, "Cost").

    python examples/fem/cascade.py --nx 10 --ny 20 --directions 30 --strain 0.01 --steps 50 --out cascade

prints a Markdown table (wall time, unbalanced steps and their residuals,
the peak, the strain of the post-peak drop, the residual stress and the
band) and draws ``axial_stress_budgets.png``.
"""

from __future__ import annotations

import argparse
import pathlib
import sys
import time
from typing import List, Optional, Sequence

import numpy as np

from .loading import Biaxial


def solve(a: argparse.Namespace, relaxations: Optional[int]) -> dict:
    spec = Biaxial(
        nx=a.nx,
        ny=a.ny,
        directions=a.directions,
        imperfection=(0.05, 0.3, 0.9),
        relaxations=relaxations,
        bisections=a.bisections if relaxations is not None else 12,
        max_iterations=a.max_iterations if relaxations is not None else 30,
    )
    t0 = time.perf_counter()
    rows = spec.run(a.strain, a.steps, progress=False)
    wall = time.perf_counter() - t0
    name = "balanced" if relaxations is None else f"{relaxations} relaxation(s) per step"
    print(f"{name}: {wall:.1f} s", file=sys.stderr, flush=True)
    res = np.array([r.residual for r in rows])
    return {
        "relaxations": relaxations,
        "wall": wall,
        "rows": rows,
        "stress": np.array([r.axial_stress for r in rows]),
        "strain": np.array([r.axial_strain for r in rows]),
        "unbalanced": spec.unbalanced,
        "residual_median": float(np.median(res[res > a.tol])) if np.any(res > a.tol) else 0.0,
        "residual_max": float(res.max()),
        "band": spec.band(since_peak=True),
    }


def drop_strain(r: dict) -> float:
    """The axial strain at which the stress, past its peak, first falls below
    the middle of the peak and the mean of the last 10 steps."""
    s, e = r["stress"], r["strain"]
    k = int(np.argmax(s))
    mid = 0.5 * (s[k] + s[-10:].mean())
    after = np.nonzero(s[k:] < mid)[0]
    return float(e[k + after[0]]) if len(after) else float("nan")


def main(argv: Optional[Sequence[str]] = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--nx", type=int, default=10)
    ap.add_argument("--ny", type=int, default=20)
    ap.add_argument("--directions", type=int, default=30)
    ap.add_argument("--strain", type=float, default=0.01)
    ap.add_argument("--steps", type=int, default=50)
    ap.add_argument("--budgets", type=int, nargs="*", default=[0, 1, 2])
    ap.add_argument("--bisections", type=int, default=4)
    ap.add_argument("--max-iterations", type=int, default=8)
    ap.add_argument("--tol", type=float, default=1e-8)
    ap.add_argument("--out", type=pathlib.Path, default=pathlib.Path("cascade"))
    a = ap.parse_args(argv)
    runs: List[dict] = [solve(a, None)] + [solve(a, b) for b in a.budgets]
    print(f"{a.nx}×{a.ny} elements, {a.directions} directions, {100 * a.strain:g} % in {a.steps} steps\n")
    print(
        "| relaxations per step | wall time | unbalanced steps | median / largest residual | peak | drop at ε1 | "
        "residual stress (last 10 steps) | band since the peak |"
    )
    print("| --- | --- | --- | --- | --- | --- | --- | --- |")
    for r in runs:
        name = "as needed (balanced)" if r["relaxations"] is None else str(r["relaxations"])
        b = r["band"]
        print(
            f"| {name} | {r['wall']:.1f} s | {r['unbalanced']} of {a.steps} | {r['residual_median']:.1e} / {r['residual_max']:.1e} "
            f"| {r['stress'].max() / 1e3:.1f} kPa | {100 * drop_strain(r):.2f} % | {r['stress'][-10:].mean() / 1e3:.1f} kPa "
            f"| {b['inclination_deg']:.1f}°, max/median {b['max_over_median']:.1f} |"
        )
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5.5, 4.0), dpi=110)
    for r in runs:
        label = "every step balanced" if r["relaxations"] is None else f"{r['relaxations']} relaxation(s) per step"
        ax.plot(100 * r["strain"], r["stress"] / 1e3, "-" if r["relaxations"] is None else "--", label=label)
    ax.set_xlabel("axial strain [%]")
    ax.set_ylabel("mean axial stress [kPa]")
    ax.set_ylim(bottom=0.0, top=1.1 * max(r["stress"].max() for r in runs) / 1e3)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(f"{a.nx}×{a.ny} elements, {a.directions} directions", fontsize=9, loc="left")
    fig.tight_layout()
    a.out.mkdir(parents=True, exist_ok=True)
    fig.savefig(a.out / "axial_stress_budgets.png")
    print(f"\nfigure: {a.out / 'axial_stress_budgets.png'}")
    return 0

