"""The calibration example of docs/distributed.md: hide three parameters in
a synthetic test run by hbond, add 1 % noise to q, recover them with
hbond.calibrate on a 2-worker LocalCluster, and plot the target, the fit
and the starting guess to docs/figures/distributed-calibration.png.

    .venv/bin/python docs/figures/distributed_calibration.py
"""

import pathlib

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from dask.distributed import Client, LocalCluster  # noqa: E402

import hbond  # noqa: E402

HIDDEN = {
    "fabric.opening_angle_deg": 45.5,
    "material.bond.strength.shear": 5.0e5,
    "material.particle_stiffness.normal": 2.5e8,
}
BOUNDS = {
    "fabric.opening_angle_deg": (42.0, 54.0),
    "material.bond.strength.shear": (3e5, 1e6),
    "material.particle_stiffness.normal": (1.2e8, 3.2e8),
}


def scene():
    s = hbond.default_scene().to_dict()
    s["fabric"]["directions"] = 180
    s["stages"][0]["steps"] = 20
    s["stages"][1].update(axial_strain=0.04, steps=200)
    s["output"] = {"every": 1, "track_orientations_deg": []}
    return s


def curve(s, params):
    """The shear stage of `s` run with `params`: eps11 from its start, q, eps_v."""
    df = hbond.sweep(s, {tuple(params): [tuple(params.values())]}, keep="result")
    h = df["result"][0].history
    shear = h["stage"] == "shear"
    start = np.flatnonzero(shear)[0] - 1
    return h["eps11_stage"][shear], h["q"][shear], h["eps_v"][shear] - h["eps_v"][start]


def main():
    s = scene()
    eps11, q, eps_v = curve(s, HIDDEN)
    rng = np.random.default_rng(7)
    target = {"eps11": eps11, "q": q * (1 + 0.01 * rng.standard_normal(q.size)), "eps_v": eps_v}
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0") as cluster, \
            Client(cluster) as client:
        cal = hbond.calibrate(s, target, BOUNDS, client=client, method="differential_evolution")
    print(f"{cal.runs} runs in {cal.wall_time_s:.1f} s, objective {cal.objective:.3e}: {cal.message}")
    for k, v in HIDDEN.items():
        print(f"  {k:36} hidden {v:11.5g}  found {cal.params[k]:11.5g}  error {100 * (cal.params[k] / v - 1):+.3f} %")
    guess = {k: (lo + hi) / 2 for k, (lo, hi) in BOUNDS.items()}
    g11, gq, gv = curve(s, guess)
    fig, (a, b) = plt.subplots(1, 2, figsize=(10, 4.2), constrained_layout=True)
    c = cal.curve
    a.plot(100 * c["eps11"], c["q"] / 1e3, ".", ms=3, color="0.45", label="target: hidden parameters, 1 % noise")
    a.plot(100 * g11, gq / 1e3, "--", color="tab:orange", lw=1.2, label="start: the middle of the bounds")
    a.plot(100 * c["eps11"], c["q_fit"] / 1e3, color="tab:blue", lw=1.6, label="fit")
    a.set(xlabel="axial strain ε1 from the end of consolidation [%]", ylabel="q = σ11 − σ22 [kPa]",
          title="Deviatoric stress")
    a.legend(fontsize=8, loc="lower right")
    b.plot(100 * c["eps11"], 100 * c["eps_v"], ".", ms=3, color="0.45", label="target (no noise)")
    b.plot(100 * g11, 100 * gv, "--", color="tab:orange", lw=1.2, label="start")
    b.plot(100 * c["eps11"], 100 * c["eps_v_fit"], color="tab:blue", lw=1.6, label="fit")
    b.set(xlabel="axial strain ε1 from the end of consolidation [%]", ylabel="εv from the end of consolidation [%]",
          title="Volumetric strain (contraction positive)")
    b.legend(fontsize=8, loc="lower left")
    names = {"fabric.opening_angle_deg": "opening angle α0 [°]", "material.bond.strength.shear": "bond shear strength Rs [N]",
             "material.particle_stiffness.normal": "particle stiffness knp [N/m]"}
    lines = [f"{names[k]}: hidden {v:.4g}, found {cal.params[k]:.5g} ({100 * (cal.params[k] / v - 1):+.2f} %)"
             for k, v in HIDDEN.items()]
    a.set_ylim(0, 1.08 * max(c["q"].max(), gq.max()) / 1e3)
    lo, hi = 100 * min(c["eps_v"].min(), gv.min()), 100 * max(c["eps_v"].max(), gv.max())
    b.set_ylim(lo - 0.05 * (hi - lo), hi + 0.35 * (hi - lo))  # room for the box above the curves
    b.text(0.98, 0.97, "\n".join(lines), transform=b.transAxes, ha="right", va="top", fontsize=7.5,
           bbox={"facecolor": "white", "edgecolor": "0.8"})
    fig.suptitle(f"hbond.calibrate (differential evolution on a 2-worker LocalCluster, {cal.runs} runs)", fontsize=10)
    out = pathlib.Path(__file__).with_name("distributed-calibration.png")
    fig.savefig(out, dpi=110)
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
