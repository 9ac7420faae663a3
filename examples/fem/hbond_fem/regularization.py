"""The mesh-objectivity study of the regularization (docs/fem.md,
"Regularization"), from the outputs of examples/fem/biaxial.py.

    python examples/fem/regularization.py OUT DIR:LABEL:NX:NY[:SKEW:JITTER] ... [--step 60] [--since S] [--after 0.0085]

For each run directory: the band of shear strain since the peak at
``--step`` (its saved fields), or with ``--since S`` the band of the shear
strain between the saved steps ``S`` and ``--step`` (the band that is
active then, without the diffuse strain of the drop; the points above a
third of the largest that are joined to it, :func:`band_through_largest`,
so that a parallel band is left out), fitted by one line (:func:`hbond_fem.post.fit_band`),
its width from the profile of the strain across that line
(:func:`band_width`), and the load–displacement curve; printed as a
Markdown table with every run's largest relative difference from the
first run's curve after its peak, and from the axial strain ``--after``
on (past the drop, where a shift of the drop in strain does not count),
and the axial strain of each run's drop (:func:`hbond_fem.step_size.drop_strain`,
with the mean stress from ``--after`` on as the residual) beside the
first run's: how far the cliff moved. Draws ``OUT/shear_since_peak.png`` (the fields
side by side, on one colour scale) and ``OUT/axial_stress.png``.
"""

from __future__ import annotations

import argparse
import pathlib
from typing import Dict, Optional, Sequence

import numpy as np

from .loading import Biaxial
from .post import fit_band, read_response
from .step_size import drop_strain


def band_width(
    x: np.ndarray,
    y: np.ndarray,
    g: np.ndarray,
    fit: Dict[str, float],
    centre: np.ndarray,
    core: float = 0.5,
    bin_size: float = 0.02,
    band: Optional[np.ndarray] = None,
) -> float:
    """The full width at half maximum [m] of the shear strain ``g`` across
    the band line ``fit`` (its inclination, through ``centre``): the Gauss
    points whose projection along the line lies in its central ``core``
    fraction (the ends and crossings left out) are binned by their distance
    to the line (``bin_size`` [m]); the profile is the mean of each bin, its
    baseline the median of ``g``. ``nan`` when the profile does not fall
    below half its height on both sides. ``band``: the points of the band
    (default: those above half the largest ``g``)."""
    t = np.radians(fit["inclination_deg"])
    # fit_band gives |angle|: orient the line along the principal axis of the points.
    sel = g >= 0.5 * g.max() if band is None else band
    c = np.cov(np.vstack([x[sel], y[sel]]), aweights=g[sel])
    if c[0, 1] < 0.0:
        t = -t
    along = (x - centre[0]) * np.cos(t) + (y - centre[1]) * np.sin(t)
    across = -(x - centre[0]) * np.sin(t) + (y - centre[1]) * np.cos(t)
    lo, hi = np.quantile(along[sel], [0.5 - core / 2, 0.5 + core / 2])
    keep = (along >= lo) & (along <= hi)
    d, v = across[keep], g[keep]
    edges = np.arange(d.min(), d.max() + bin_size, bin_size)
    idx = np.digitize(d, edges)
    prof = np.array([v[idx == i].mean() if np.any(idx == i) else np.nan for i in range(1, len(edges))])
    mid = 0.5 * (edges[1:] + edges[:-1])
    ok = np.isfinite(prof)
    prof, mid = prof[ok], mid[ok]
    base = float(np.median(g))
    k = int(np.argmax(prof))
    half = base + 0.5 * (prof[k] - base)
    below = prof < half
    left = np.nonzero(below[:k])[0]
    right = np.nonzero(below[k:])[0]
    if not len(left) or not len(right):
        return float("nan")
    i, j = left[-1], k + right[0]
    # Linear interpolation of the two crossings.
    xl = mid[i] + (half - prof[i]) * (mid[i + 1] - mid[i]) / (prof[i + 1] - prof[i])
    xr = mid[j - 1] + (half - prof[j - 1]) * (mid[j] - mid[j - 1]) / (prof[j] - prof[j - 1])
    return float(xr - xl)



def band_through_largest(x: np.ndarray, y: np.ndarray, g: np.ndarray, h: float, fraction: float = 0.3) -> np.ndarray:
    """The Gauss points of the band through the largest ``g``: those whose
    ``g`` is at least ``fraction`` of the largest and that are joined to the
    largest by a chain of such points, each within ``h`` (the element size)
    of the next. A parallel band elsewhere is left out of the fit. The
    default is a third, not a half: the largest strain is often a hot spot
    where the band meets a platen, and above half of it the chain would
    stop there."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components
    from scipy.spatial import cKDTree

    idx = np.nonzero(g >= fraction * g.max())[0]
    pairs = cKDTree(np.column_stack([x[idx], y[idx]])).query_pairs(h, output_type="ndarray")
    n = len(idx)
    graph = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(n, n)) if len(pairs) else coo_matrix((n, n))
    _, label = connected_components(graph, directed=False)
    top = int(np.nonzero(idx == int(np.argmax(g)))[0][0])
    mask = np.zeros(len(g), dtype=bool)
    mask[idx[label == label[top]]] = True
    return mask


def width_text(width: float, digits: int) -> str:
    """A band width [m] for a table or a title, or "no band" when none was
    measured (a zone that spans the specimen has no half-maximum edges)."""
    return f"{width:.{digits}f} m" if np.isfinite(width) else "no band"

def main(argv: Optional[Sequence[str]] = None) -> int:
    """The command line of ``examples/fem/regularization.py`` (this module's docstring)."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("out", type=pathlib.Path)
    ap.add_argument("runs", nargs="+", help="DIR:LABEL:NX:NY[:SKEW:JITTER]")
    ap.add_argument("--step", type=int, default=60)
    ap.add_argument("--since", type=int, default=None, help="measure the shear strain since this saved step, not since the peak")
    ap.add_argument(
        "--after", type=float, default=0.0085, help="axial strain from which the curves are compared past the drop (default 0.85 %%)"
    )
    a = ap.parse_args(argv)
    a.out.mkdir(parents=True, exist_ok=True)
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.collections import PolyCollection

    runs = []
    for run in a.runs:
        parts = run.split(":")
        d, label, nx, ny = pathlib.Path(parts[0]), parts[1], int(parts[2]), int(parts[3])
        skew, jitter = (float(parts[4]), float(parts[5])) if len(parts) > 4 else (0.0, 0.0)
        spec = Biaxial(nx=nx, ny=ny, directions=6, consolidation_steps=1, mesh_skew=skew, mesh_jitter=jitter)
        f = np.load(d / f"fields_step{a.step:04d}.npz")
        if a.since is None:
            g = f["gamma"] - f["gamma_at_peak"]
        else:
            if a.since >= a.step:
                ap.error(f"--since {a.since}: must be before --step {a.step}")
            g = f["gamma"] - np.load(d / f"fields_step{a.since:04d}.npz")["gamma"]
        x, y = f["x"], f["y"]
        h = spec.width / nx
        # Since a saved step, the band through the largest strain alone.
        sel = g >= 0.5 * g.max() if a.since is None else band_through_largest(x, y, g, h)
        fit = fit_band(x, y, g, h, where=sel)
        centre = np.array([np.average(x[sel], weights=g[sel]), np.average(y[sel], weights=g[sel])])
        width = band_width(x, y, g, fit, centre, band=sel)
        r = read_response(d / "response.csv")
        spec.u = f["u"]
        runs.append(dict(label=label, spec=spec, g=g, fit=fit, width=width, r=r))
    ref = runs[0]["r"]
    peak = int(np.argmax(ref["axial_stress"]))

    def drop(r: Dict[str, np.ndarray]) -> float:
        late = r["axial_strain"] >= a.after - 1e-12
        return drop_strain(r["axial_strain"], r["axial_stress"], float(r["axial_stress"][late].mean()) if late.any() else 0.0)

    ref_drop = drop(ref)
    print(
        "| run | inclination | aspect | largest / median | width (FWHM) | peak | drop at ε1 (from the first run's) | largest difference from the first run: "
        f"after the peak / from {100 * a.after:g} % |"
    )
    print("| --- | --- | --- | --- | --- | --- | --- | --- |")
    for run in runs:
        r, b = run["r"], run["fit"]
        n = min(len(r["axial_stress"]), len(ref["axial_stress"]))
        after = slice(peak + 1, n)
        diff = np.abs(r["axial_stress"][after] - ref["axial_stress"][after]) / ref["axial_stress"][after]
        late = ref["axial_strain"][peak + 1 : n] >= a.after - 1e-12
        print(
            f"| {run['label']} | {b['inclination_deg']:.1f}° | {b['aspect']:.1f} | {b['max_over_median']:.1f} | "
            f"{width_text(run['width'], 3)} | {r['axial_stress'].max() / 1e3:.1f} kPa at {100 * r['axial_strain'][int(np.argmax(r['axial_stress']))]:.2f} % | "
            f"{100 * drop(r):.2f} % ({100 * (drop(r) - ref_drop):+.2f} %) | "
            f"{100 * diff.max():.1f} % / {100 * diff[late].max():.1f} % |"
        )
    vmax = max(float(np.max(run["spec"].element_values(run["g"]))) for run in runs)
    fig, axes = plt.subplots(1, len(runs), figsize=(2.3 * len(runs) + 0.8, 4.6), dpi=110, squeeze=False)
    for ax, run in zip(axes[0], runs):
        spec = run["spec"]
        p = spec.mesh.p + spec.u[spec.basis.nodal_dofs]
        polys = p[:, spec.mesh.t].transpose(2, 1, 0)
        pc = PolyCollection(polys, array=spec.element_values(run["g"]), cmap="viridis", edgecolors="face", linewidths=0.2)
        pc.set_clim(0.0, vmax)
        ax.add_collection(pc)
        ax.set_xlim(p[0].min() - 0.02, p[0].max() + 0.02)
        ax.set_ylim(p[1].min() - 0.02, p[1].max() + 0.02)
        ax.set_aspect("equal")
        b = run["fit"]
        ax.set_title(f"{run['label']}\n{b['inclination_deg']:.1f}°, FWHM {width_text(run['width'], 2)}", fontsize=8, loc="left")
        ax.tick_params(labelsize=7)
        if ax is not axes[0][0]:
            ax.set_yticklabels([])
    fig.colorbar(pc, ax=list(axes[0]), shrink=0.8, label=f"shear strain since the peak, step {a.step}" if a.since is None else f"shear strain from step {a.since} to {a.step}")
    fig.savefig(a.out / "shear_since_peak.png", bbox_inches="tight")
    plt.close(fig)
    fig, (ax, zoom) = plt.subplots(1, 2, figsize=(9.0, 4.0), dpi=110)
    for run in runs:
        r = run["r"]
        for axis in (ax, zoom):
            axis.plot(100 * r["axial_strain"], r["axial_stress"] / 1e3, "-", lw=1.2, label=run["label"])
    late = ref["axial_strain"] >= a.after - 1e-12
    level = ref["axial_stress"][late].mean() / 1e3
    zoom.set_xlim(100 * a.after - 0.05, 100 * ref["axial_strain"][-1] + 0.02)
    zoom.set_ylim(0.9 * level, 1.1 * level)
    zoom.axhspan(0.98 * level, 1.02 * level, color="0.85", zorder=0, label=f"± 2 % of the first run's mean from {100 * a.after:g} %")
    zoom.set_title(f"from {100 * a.after:g} % axial strain", fontsize=9, loc="left")
    for axis in (ax, zoom):
        axis.set_xlabel("axial strain [%]")
        axis.grid(alpha=0.3)
    ax.set_ylabel("mean axial stress on the top platen [kPa]")
    ax.legend(fontsize=7)
    zoom.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(a.out / "axial_stress.png")
    plt.close(fig)
    return 0
