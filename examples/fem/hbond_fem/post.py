"""The outputs: ``response.csv``, the band fits, the figures and the closing summary."""

from __future__ import annotations

import csv
import math
import pathlib
from dataclasses import dataclass, field
from typing import Dict, List, Optional, Sequence

import numpy as np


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
    """``rows`` as ``response.csv`` at ``path``."""
    w = ResponseWriter(path)
    try:
        for r in rows:
            w.write(r)
    finally:
        w.close()


def read_response(path: pathlib.Path) -> Dict[str, np.ndarray]:
    """A ``response.csv``, one array per column."""
    with open(path) as f:
        rows = list(csv.DictReader(f))
    return {k: np.array([float(r[k]) for r in rows]) for k in rows[0]}


def fit_band(x: np.ndarray, y: np.ndarray, g: np.ndarray, h: float, fraction: float = 0.5, where: Optional[np.ndarray] = None) -> Dict[str, float]:
    """The shear band of the shear strain ``g`` at the Gauss points ``(x, y)``:
    the points whose ``g`` is at least ``fraction`` of the largest (among the
    mask ``where`` if given), fitted by a line (principal axis, weighted by
    the strain). Returns its inclination to the horizontal [deg], the ratio
    largest/median, the spread across the line and the band width (in
    element sizes ``h`` and in metres). ``g`` must have a positive largest value."""
    sel = g >= fraction * g.max()
    if where is not None:
        sel &= where
    x = x[sel]
    y = y[sel]
    w = g[sel]
    cx, cy = np.average(x, weights=w), np.average(y, weights=w)
    cov = np.cov(np.vstack([x - cx, y - cy]), aweights=w)
    vals, vecs = np.linalg.eigh(cov)
    v = vecs[:, 1]
    angle = math.degrees(math.atan2(abs(v[1]), abs(v[0])))
    nrm = np.array([-v[1], v[0]])
    dist = (x - cx) * nrm[0] + (y - cy) * nrm[1]
    return {
        "inclination_deg": angle,
        "max_over_median": float(g.max() / max(np.median(g), 1e-300)),
        "points": int(sel.sum()),
        "aspect": float(math.sqrt(vals[1] / max(vals[0], 1e-300))),
        "width_elements": float((dist.max() - dist.min()) / h),
        "width": float(dist.max() - dist.min()),
        "rms_distance_elements": float(math.sqrt(np.average(dist**2, weights=w)) / h),
    }


def fit_branches(x: np.ndarray, y: np.ndarray, g: np.ndarray, h: float, fraction: float = 0.5) -> Dict[str, Dict[str, float]]:
    """The band of :func:`fit_band` as two branches: the points split at the
    abscissa of the largest ``g``, each side fitted by its own line (keys
    ``"left"``, ``"right"``). Sides with fewer than 5 points, or whose points
    lie on one line (a column: no inclination to fit), are left out."""
    x0 = x[int(np.argmax(g))]
    out: Dict[str, Dict[str, float]] = {}
    for side, keep in (("left", x <= x0), ("right", x >= x0)):
        if np.count_nonzero(keep & (g >= fraction * g.max())) >= 5:
            b = fit_band(x, y, g, h, fraction, where=keep)
            if b["aspect"] < 1e3:
                out[side] = b
    return out


def plot_field(path: pathlib.Path, spec, values: np.ndarray, title: str) -> None:
    """``values`` per element on the mesh of ``spec`` (a :class:`hbond_fem.Biaxial`)
    deformed by its displacement ``spec.u``, as a PNG."""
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
    """The mean axial stress on the top platen against the axial strain, as a PNG."""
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
