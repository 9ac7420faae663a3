"""The figures of docs/fem.md, from the outputs of examples/fem/biaxial.py.

    python examples/fem/figures.py OUT RUN[:LABEL:NX:NY:STEP] ... [--directions 30]

For each run directory: the fields of ``fields_stepSTEP.npz`` on the
deformed mesh (accumulated shear strain, shear strain since the peak, bond
failure ratio), and one figure of every run's axial-stress curve beside one
material point (``hbond.Model``, a ``biaxial`` stage on the same strain
steps).
"""

from __future__ import annotations

import argparse
import pathlib
from typing import Optional, Sequence

import numpy as np

import hbond

from .loading import MATERIAL, OPENING_ANGLE_DEG, Biaxial
from .post import plot_field, read_response


def main(argv: Optional[Sequence[str]] = None) -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("out", type=pathlib.Path)
    ap.add_argument("runs", nargs="+", help="DIR:LABEL:NX:NY:STEP")
    ap.add_argument("--directions", type=int, default=30)
    a = ap.parse_args(argv)
    a.out.mkdir(parents=True, exist_ok=True)
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5.5, 4.0), dpi=110)
    last = None
    for run in a.runs:
        d, label, nx, ny, step = run.split(":")
        d = pathlib.Path(d)
        r = read_response(d / "response.csv")
        last = r
        ax.plot(100 * r["axial_strain"], r["axial_stress"] / 1e3, "-", label=f"finite elements, {label}")
        spec = Biaxial(nx=int(nx), ny=int(ny), directions=a.directions, consolidation_steps=100)
        f = np.load(d / f"fields_step{int(step):04d}.npz")
        spec.u = f["u"]
        spec.gamma, spec.gamma_at_peak = f["gamma"], f["gamma_at_peak"]
        fits = {"one line": spec.band(since_peak=True), **{f"{k} branch": v for k, v in spec.branches().items()}}
        for name, b in fits.items():
            print(
                f"{label}, step {step}, since the peak, {name}: {b['inclination_deg']:.1f}° to the horizontal, "
                f"largest/median {b['max_over_median']:.1f}, aspect {b['aspect']:.1f}, "
                f"rms distance to the line {b['rms_distance_elements']:.2f} elements ({b['rms_distance_elements'] * spec.width / spec.nx:.3f} m)"
            )
        print(f"{label}, step {step}, accumulated: largest/median {spec.band()['max_over_median']:.1f}")
        tag = label.replace("×", "x").replace(" ", "")
        ev = spec.element_values
        plot_field(a.out / f"{tag}_shear_strain.png", spec, ev(f["gamma"]), f"{label}: accumulated shear strain\nstep {step}")
        plot_field(
            a.out / f"{tag}_shear_since_peak.png",
            spec,
            ev(f["gamma"] - f["gamma_at_peak"]),
            f"{label}: shear strain since the peak\nstep {step}",
        )
        plot_field(a.out / f"{tag}_bond_failure.png", spec, ev(f["failure_ratio"]), f"{label}: bond failure ratio\nstep {step}")
    assert last is not None
    steps = len(last["step"])
    # The example's own material and opening angle (not the defaults).
    m = hbond.Model(material=MATERIAL, fabric={"directions": a.directions, "opening_angle_deg": OPENING_ANGLE_DEG})
    m.run_stage({"type": "isotropic", "pressure": 1e5, "steps": 100})
    h = m.run_stage({"type": "biaxial", "lateral_stress": 1e5, "axial_strain": float(last["axial_strain"][-1]), "steps": steps})
    ax.plot(100 * h["eps11_stage"], h["sig11"] / 1e3, "k--", lw=1, label="one material point")
    ax.set_xlabel("axial strain [%]")
    ax.set_ylabel("mean axial stress on the top platen [kPa]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(a.out / "axial_stress.png")
    return 0

