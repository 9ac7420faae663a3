"""The step-size study of ``--fast`` against a balanced run (docs/fem.md,
"The step-size study of --fast"), from the outputs of examples/fem/biaxial.py.

    python examples/fem/step_size.py OUT DIR:LABEL:STEP ... [--nx 10 --ny 20]

The first run is the reference (the balanced one). For each run: the peak
of the mean axial stress and its strain, the strain of the drop (where
the stress, past its peak, first falls below the middle of the peak and
the residual stress), the residual stress (the mean over the last tenth
of the axial strain), the band of shear strain since the peak at ``STEP``
(its saved fields: one line, :func:`hbond_fem.post.fit_band`, and two
branches split at the largest strain, :func:`hbond_fem.post.fit_branches`,
which a wedge under a platen needs), the steps that ended
out of balance and the median of their residuals; with the differences
from the reference. Printed as a Markdown table; draws
``OUT/axial_stress_steps.png`` and ``OUT/shear_since_peak_steps.png`` (the
fields of the runs side by side).
"""

from __future__ import annotations

import argparse
import pathlib
from typing import Dict, List, Optional, Sequence

import numpy as np

from .post import fit_band, fit_branches, read_response


def drop_strain(strain: np.ndarray, stress: np.ndarray, residual: float) -> float:
    """The axial strain at which the stress, past its peak, first falls below
    the middle of the peak and ``residual``; NaN when it does not."""
    k = int(np.argmax(stress))
    mid = 0.5 * (stress[k] + residual)
    after = np.nonzero(stress[k:] < mid)[0]
    return float(strain[k + after[0]]) if len(after) else float("nan")


def measure(d: pathlib.Path, step: int, h: float, tol: float) -> Dict[str, float]:
    """The figures of one run directory ``d`` (module docstring)."""
    r = read_response(d / "response.csv")
    e, s = r["axial_strain"], r["axial_stress"]
    tail = e >= e[-1] - 0.1 * (e[-1] - e[0]) - 1e-12
    residual = float(s[tail].mean())
    k = int(np.argmax(s))
    f = np.load(d / f"fields_step{step:04d}.npz")
    g = f["gamma"] - f["gamma_at_peak"]
    band = fit_band(f["x"], f["y"], g, h)
    branches = fit_branches(f["x"], f["y"], g, h)
    res = r["residual"]
    out = res > tol
    return {
        "steps": len(s),
        "peak": float(s[k]),
        "peak_strain": float(e[k]),
        "drop": drop_strain(e, s, residual),
        "residual": residual,
        "inclination": band["inclination_deg"],
        "max_over_median": band["max_over_median"],
        "branches": {side: b["inclination_deg"] for side, b in branches.items()},
        "unbalanced": int(out.sum()),
        "residual_median": float(np.median(res[out])) if out.any() else 0.0,
        "strain": e,
        "stress": s,
        "x": f["x"],
        "y": f["y"],
        "g": g,
    }


def table(runs: List[Dict[str, float]], labels: Sequence[str]) -> str:
    """The Markdown table of the module docstring, differences from ``runs[0]``."""
    ref = runs[0]
    lines = [
        "| run | load steps | out of balance (median residual) | peak | drop at ε1 | residual stress | band since the peak: one line | its branches (left / right) |",
        "| --- | ---: | --- | --- | --- | --- | --- | --- |",
    ]
    for label, r in zip(labels, runs):
        first = r is ref

        def rel(key: str) -> str:
            return "" if first else f" ({100 * (r[key] - ref[key]) / ref[key]:+.1f} %)"

        drop = f"{100 * r['drop']:.2f} %" + ("" if first else f" ({100 * (r['drop'] - ref['drop']):+.2f} %)")
        incl = f"{r['inclination']:.1f}°" + ("" if first else f" ({r['inclination'] - ref['inclination']:+.1f}°)")
        sides = r["branches"]
        branches = " / ".join(f"{sides[k]:.1f}°" if k in sides else "—" for k in ("left", "right"))
        lines.append(
            f"| {label} | {r['steps']} | {r['unbalanced']} ({r['residual_median']:.1e}) | "
            f"{r['peak'] / 1e3:.1f} kPa at {100 * r['peak_strain']:.2f} %{rel('peak')} | {drop} | "
            f"{r['residual'] / 1e3:.1f} kPa{rel('residual')} | {incl}, max/median {r['max_over_median']:.1f} | {branches} |"
        )
    return "\n".join(lines)


def main(argv: Optional[Sequence[str]] = None) -> int:
    """The command line of ``examples/fem/step_size.py`` (this module's docstring)."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("out", type=pathlib.Path)
    ap.add_argument("runs", nargs="+", help="DIR:LABEL:STEP (STEP: the step of the saved fields, the last)")
    ap.add_argument("--nx", type=int, default=10, help="elements across the 1 m width (for the band's element size)")
    ap.add_argument("--tol", type=float, default=1e-8, help="the residual tolerance of the runs")
    a = ap.parse_args(argv)
    labels, runs = [], []
    for run in a.runs:
        d, label, step = run.rsplit(":", 2)
        labels.append(label)
        runs.append(measure(pathlib.Path(d), int(step), 1.0 / a.nx, a.tol))
    print(table(runs, labels))
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.0, 4.0), dpi=110)
    for label, r in zip(labels, runs):
        ax.plot(100 * r["strain"], r["stress"] / 1e3, "-" if r is runs[0] else "--", lw=1.2, label=label)
    ax.set_xlabel("axial strain [%]")
    ax.set_ylabel("mean axial stress on the top platen [kPa]")
    ax.set_ylim(bottom=0.0)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    a.out.mkdir(parents=True, exist_ok=True)
    fig.savefig(a.out / "axial_stress_steps.png")
    plt.close(fig)
    # The shear strain since the peak at each run's last step, interpolated
    # between its Gauss points, on one scale.
    vmax = max(float(r["g"].max()) for r in runs)
    fig, axes = plt.subplots(1, len(runs), figsize=(2.3 * len(runs) + 0.8, 4.6), dpi=110, squeeze=False)
    for ax, label, r in zip(axes[0], labels, runs):
        sc = ax.tripcolor(r["x"], r["y"], r["g"], shading="gouraud", cmap="viridis", vmin=0.0, vmax=vmax)
        ax.set_aspect("equal")
        ax.set_title(f"{label}\n{r['inclination']:.1f}°", fontsize=8, loc="left")
        ax.tick_params(labelsize=7)
        if ax is not axes[0][0]:
            ax.set_yticklabels([])
    fig.colorbar(sc, ax=list(axes[0]), shrink=0.8, label="shear strain since the peak, last step")
    fig.savefig(a.out / "shear_since_peak_steps.png", bbox_inches="tight")
    plt.close(fig)
    return 0
