"""hbond against the bonded-DEM references: calibrate on one test, predict the others (docs/dem.md).

    python examples/dem/study.py [--quick]

Reads the committed references (examples/dem/reference, made by
bonded_dem.py), so LAMMPS is not needed. It

1. fits hbond on the biaxial test at the middle pressure and predicts the
   two other pressures, the proportional path (lambda = -1) and the
   unbonded tests (the same parameters, no bond);
2. fits jointly on the three biaxial tests and the proportional path;
3. adds, one at a time, what hbond already offers against the scatter of
   DEM's bond forces: lognormal strengths on replica cells, a bonded
   fraction, the elliptic envelope (docs/theory.md §13);

and prints the tables of docs/dem.md, writes examples/dem/study.json (every
figure) and the figures docs/figures/dem-*.png. ``--quick`` shortens the
searches (a check of the script, not the study).
"""

from __future__ import annotations

import argparse
import copy
import json
import os
import pathlib
import time
from typing import Any, Dict, List, Optional, Tuple

import numpy as np

import hbond

HERE = pathlib.Path(__file__).resolve().parent
ROOT = HERE.parents[1]
REF = HERE / "reference"

#: The Pa of one DEM stress unit, and the metres of one DEM length unit (the
#: mean diameter; hbond's radius is half of it). docs/dem.md, "Units".
STRESS = 1.0e5
LENGTH = 2.0

#: The DEM's pressures and the tests fitted.
PRESSURES = (0.5, 1.0, 2.0)
BONDED = [f"biaxial-p{p:g}" for p in PRESSURES] + ["proportional-p1"]
UNBONDED = [f"unbonded-p{p:g}" for p in PRESSURES]

#: What is fitted, and within which bounds.
PARAMS = {
    "fabric.opening_angle_deg": (35.0, 65.0),
    "material.particle_stiffness.normal": (2.0e7, 2.0e9),
    "material.bond.stiffness.normal": (2.0e7, 2.0e9),
    "material.bond.strength.traction": (5.0e4, 4.0e6),
    "material.bond.strength.shear": (5.0e4, 4.0e6),
    # The DEM's disks roll freely, the H-cell's grains do not (docs/dem.md):
    # its friction angle is fitted, not taken from the DEM's.
    "material.friction_angle_deg": (5.0, 40.0),
}


def dem_meta(name: str) -> Dict[str, Any]:
    return json.loads((REF / f"{name}.json").read_text())


def dem_in_hbond_units() -> Dict[str, float]:
    """The DEM's micro-parameters in hbond's units (docs/dem.md, "Units")."""
    s = dem_meta("biaxial-p1")["specimen"]
    return {
        "material.radius": LENGTH / 2,
        "material.particle_stiffness.normal": s["kn"] * STRESS,
        "material.particle_stiffness.tangential": s["kt"] * STRESS,
        "material.friction_angle_deg": float(np.degrees(np.arctan(s["mu"]))),
        "material.bond.stiffness.normal": s["kr"] * STRESS,
        "material.bond.stiffness.tangential": s["ks"] * STRESS,
        "material.bond.strength.traction": s["fcr"] * STRESS * LENGTH,
        "material.bond.strength.shear": s["fcs"] * STRESS * LENGTH,
        "bond bending strength [N m/m]": s["tcb"] * STRESS * LENGTH ** 2,
    }


def scene(name: str, directions: int = 90, steps: int = 400) -> Dict[str, Any]:
    """hbond's scene of a DEM test, with the DEM's micro-parameters in hbond's units."""
    meta = dem_meta(name)
    t = meta["test"]
    dem = dem_in_hbond_units()
    p = t["pressure"] * STRESS
    stages: List[Dict[str, Any]] = [{"name": "consolidation", "type": "isotropic", "pressure": p, "steps": 50}]
    if t["path"] == "biaxial":
        stages.append({"name": "shear", "type": "biaxial", "lateral_stress": p,
                       "axial_strain": t["strain"], "steps": steps})
    else:
        stages.append({"name": "shear", "type": "proportional", "lambda": t["lam"],
                       "axial_strain": t["strain"], "steps": steps})
    bond = None
    if t["bonded"]:
        bond = {
            "stiffness": {"normal": dem["material.bond.stiffness.normal"],
                          "tangential": dem["material.bond.stiffness.tangential"]},
            # LAMMPS's bonds do not fail in compression.
            "strength": {"compression": 1.0e9, "traction": dem["material.bond.strength.traction"],
                         "shear": dem["material.bond.strength.shear"]},
        }
    return {
        "name": f"dem-{name}",
        "material": {
            "radius": dem["material.radius"],
            "particle_stiffness": {"normal": dem["material.particle_stiffness.normal"],
                                   "tangential": dem["material.particle_stiffness.tangential"]},
            "friction_angle_deg": dem["material.friction_angle_deg"],
            "rotation_constraint": True,
            "bond": bond,
        },
        "fabric": {"opening_angle_deg": 45.0, "directions": directions, "cell_volume": "hexagon"},
        "stages": stages,
        "output": {"every": 1},
    }


def target(name: str) -> Dict[str, np.ndarray]:
    return hbond.dem_target(REF / f"{name}.csv", STRESS, failure=dem_meta(name)["test"]["bonded"])


def put(d: Dict[str, Any], path: str, value: Any) -> None:
    """Set a dotted path of a scene dict (plain keys)."""
    *head, last = path.split(".")
    for k in head:
        d = d[k]
    d[last] = value


def with_params(s: Dict[str, Any], params: Dict[str, float]) -> Dict[str, Any]:
    s = copy.deepcopy(s)
    for k, v in params.items():
        if s["material"]["bond"] is None and k.startswith("material.bond."):
            continue
        put(s, k, v)
    return s


def run_curve(s: Dict[str, Any]) -> Dict[str, np.ndarray]:
    """The last stage's curve of a run: eps11, q, eps_v, failure (as hbond.calibrate compares them)."""
    r = hbond.run(s)
    h = r.history
    mine = np.flatnonzero(h["stage"] == "shear")
    i0 = mine[0]
    out = {"eps11": np.concatenate([[0.0], h["eps11_stage"][mine]])}
    for k, c in (("q", "q"), ("eps_v", "eps_v"), ("failure", "bond_failure_ratio")):
        out[k] = np.concatenate([[h[c][i0 - 1]], h[c][mine]])
    out["eps_v"] = out["eps_v"] - out["eps_v"][0]
    return out


def measures(t: Dict[str, np.ndarray], c: Dict[str, np.ndarray]) -> Dict[str, float]:
    """What an engineer reads, DEM and hbond: peak q and its strain, residual q, eps_v, failure at 1 %."""
    x = t["eps11"]
    m = {k: np.interp(x, c["eps11"], c[k]) for k in ("q", "eps_v", "failure")}
    late = x >= x[-1] - 0.005
    i, j = int(np.argmax(t["q"])), int(np.argmax(m["q"]))
    out = {
        "peak_q_dem": float(t["q"][i]), "peak_q_hbond": float(m["q"][j]),
        "peak_eps_dem": float(x[i]), "peak_eps_hbond": float(x[j]),
        "residual_q_dem": float(np.mean(t["q"][late])), "residual_q_hbond": float(np.mean(m["q"][late])),
        "eps_v_end_dem": float(t["eps_v"][-1]), "eps_v_end_hbond": float(m["eps_v"][-1]),
        "eps_v_rms": float(np.sqrt(np.mean((m["eps_v"] - t["eps_v"]) ** 2))),
        "q_rms_rel": float(np.sqrt(np.mean((m["q"] - t["q"]) ** 2)) / np.max(np.abs(t["q"]))),
    }
    if "failure" in t:
        out["failure_1pc_dem"] = float(np.interp(0.01, x, t["failure"]))
        out["failure_1pc_hbond"] = float(np.interp(0.01, c["eps11"], c["failure"]))
    return out


def predict(params: Dict[str, float], names: List[str], base: Optional[Dict[str, Any]] = None,
            directions: int = 90) -> Dict[str, Tuple[Dict[str, np.ndarray], Dict[str, float]]]:
    out = {}
    for n in names:
        s = scene(n, directions)
        if base is not None and s["material"]["bond"] is not None:
            s = base_variant(s, base)
        c = run_curve(with_params(s, params))
        out[n] = (c, measures(target(n), c))
    return out


def base_variant(s: Dict[str, Any], variant: Dict[str, Any]) -> Dict[str, Any]:
    s = copy.deepcopy(s)
    for k, v in variant.items():
        put(s, k, copy.deepcopy(v))
    return s


def fit(names: List[str], params: Dict[str, Tuple[float, float]], quick: bool, variant: Optional[Dict[str, Any]] = None,
        x0: Optional[Dict[str, float]] = None, directions: int = 90, maxiter: int = 25,
        popsize: int = 10) -> hbond.Calibration:
    tests = []
    for n in names:
        s = scene(n, directions)
        if variant is not None:
            s = base_variant(s, variant)
        tests.append((s, target(n)))
    if x0 is not None:
        return hbond.calibrate(tests, params=params, x0=x0, options={"max_nfev": 20 if quick else 60})
    return hbond.calibrate(tests, params=params, method="differential_evolution", seed=1,
                           options={"maxiter": 3 if quick else maxiter, "popsize": 6 if quick else popsize})


def pct(a: float, b: float) -> str:
    return f"{100 * (a / b - 1):+.0f} %"


def table(rows: Dict[str, Dict[str, float]], fitted: List[str]) -> str:
    """The error table: a row per test."""
    out = ["| test | role | peak q DEM → hbond [kPa] | peak ε₁ DEM → hbond [%] | residual q DEM → hbond [kPa] "
           "| εv at 4 % DEM → hbond [%] | εv rms [%] | failure at 1 % DEM → hbond |",
           "| --- | --- | ---: | ---: | ---: | ---: | ---: | ---: |"]
    for n, m in rows.items():
        fail = (f"{m['failure_1pc_dem']:.2f} → {m['failure_1pc_hbond']:.2f}" if "failure_1pc_dem" in m else "–")
        out.append(
            f"| {n} | {'fitted' if n in fitted else 'predicted'} "
            f"| {m['peak_q_dem'] / 1e3:.0f} → {m['peak_q_hbond'] / 1e3:.0f} ({pct(m['peak_q_hbond'], m['peak_q_dem'])}) "
            f"| {100 * m['peak_eps_dem']:.2f} → {100 * m['peak_eps_hbond']:.2f} "
            f"| {m['residual_q_dem'] / 1e3:.0f} → {m['residual_q_hbond'] / 1e3:.0f} ({pct(m['residual_q_hbond'], m['residual_q_dem'])}) "
            f"| {100 * m['eps_v_end_dem']:.2f} → {100 * m['eps_v_end_hbond']:.2f} "
            f"| {100 * m['eps_v_rms']:.2f} | {fail} |")
    return "\n".join(out)


def figure(path: pathlib.Path, title: str, curves: Dict[str, Dict[str, np.ndarray]], fitted: List[str]) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(1, 3, figsize=(15, 4.6))
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for k, (n, c) in enumerate(curves.items()):
        t = target(n)
        col = colors[k % len(colors)]
        tag = "fitted" if n in fitted else "predicted"
        ax[0].plot(100 * t["eps11"], t["q"] / 1e3, color=col, lw=1.2, label=f"{n} DEM")
        ax[0].plot(100 * c["eps11"], c["q"] / 1e3, color=col, lw=1.8, ls="--", label=f"hbond ({tag})")
        ax[1].plot(100 * t["eps11"], 100 * t["eps_v"], color=col, lw=1.2)
        ax[1].plot(100 * c["eps11"], 100 * c["eps_v"], color=col, lw=1.8, ls="--")
        if "failure" in t:
            ax[2].plot(100 * t["eps11"], t["failure"], color=col, lw=1.2)
            ax[2].plot(100 * c["eps11"], c["failure"], color=col, lw=1.8, ls="--")
    ax[0].set_ylabel("q [kPa]")
    ax[1].set_ylabel("εv [%] (contraction > 0)")
    ax[2].set_ylabel("broken-bond fraction")
    if not any("failure" in target(n) for n in curves):
        ax[2].set_visible(False)
    for a in ax:
        a.set_xlabel("ε₁ from the start of the shear [%]")
        a.grid(alpha=0.3)
    ax[0].legend(fontsize=7, ncol=2)
    fig.suptitle(title + "  (solid: DEM, dashed: hbond)")
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def peak_figure(path: pathlib.Path, rows: Dict[str, Dict[str, Dict[str, float]]]) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(9.6, 4.6))
    ps = [p * STRESS / 1e3 for p in PRESSURES]
    bi = [f"biaxial-p{p:g}" for p in PRESSURES]
    un = UNBONDED
    single, joint = rows["single"], rows["joint"]
    ax.plot(ps, [single[n]["peak_q_dem"] / 1e3 for n in bi], "ko-", label="DEM bonded")
    ax.plot(ps, [single[n]["peak_q_dem"] / 1e3 for n in un], "ks-", mfc="none", label="DEM unbonded")
    ax.plot(ps, [single[n]["peak_q_hbond"] / 1e3 for n in bi], "C0o--", label="hbond, fit on 100 kPa")
    ax.plot(ps, [joint[n]["peak_q_hbond"] / 1e3 for n in bi], "C1o--", label="hbond, joint fit")
    ax.plot(ps, [single[n]["peak_q_hbond"] / 1e3 for n in un], "C0s:", mfc="none", label="hbond unbonded (fit on 100 kPa)")
    ax.plot(ps, [joint[n]["peak_q_hbond"] / 1e3 for n in un], "C1s:", mfc="none", label="hbond unbonded (joint fit)")
    ax.set_xlabel("confining pressure [kPa]")
    ax.set_ylabel("peak q [kPa]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.02, 1.0))
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def draw(study: Dict[str, Any], figs: pathlib.Path) -> None:
    """The figures of docs/dem.md from the fitted parameters of a study (the runs are redone: 14 runs)."""
    curves, rows = {}, {}
    for key in ("single", "joint"):
        pr = predict(study[key]["params"], BONDED + UNBONDED)
        curves[key] = {n: c for n, (c, _) in pr.items()}
        rows[key] = {n: m for n, (_, m) in pr.items()}
    figure(figs / "dem-single.png", "hbond fitted on the biaxial test at 100 kPa, the others predicted",
           {n: curves["single"][n] for n in BONDED}, ["biaxial-p1"])
    figure(figs / "dem-joint.png", "hbond fitted jointly on the three biaxial tests and the proportional path",
           {n: curves["joint"][n] for n in BONDED}, BONDED)
    figure(figs / "dem-unbonded.png", "unbonded: hbond (bond: null, the joint fit's other parameters) predicted",
           {n: curves["joint"][n] for n in UNBONDED}, [])
    peak_figure(figs / "dem-peak.png", rows)


def timed_runs(s: Dict[str, Any], rounds: int = 7) -> float:
    """The median wall time of one hbond run of ``s`` [s]."""
    ts = []
    for _ in range(rounds):
        t0 = time.perf_counter()
        hbond.run(s)
        ts.append(time.perf_counter() - t0)
    return float(np.median(ts))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="short searches: a check of the script")
    ap.add_argument("--figures", default=str(ROOT / "docs" / "figures"))
    ap.add_argument("--out", default=str(HERE / "study.json"))
    ap.add_argument("--figures-from", metavar="JSON",
                    help="only redraw the figures from the parameters of an earlier study.json")
    a = ap.parse_args()
    figs = pathlib.Path(a.figures)
    if a.figures_from:
        draw(json.loads(pathlib.Path(a.figures_from).read_text()), figs)
        return 0
    study: Dict[str, Any] = {"dem_in_hbond_units": dem_in_hbond_units()}
    rows: Dict[str, Dict[str, Dict[str, float]]] = {}
    curves: Dict[str, Dict[str, Dict[str, np.ndarray]]] = {}
    fits: Dict[str, hbond.Calibration] = {}

    # 1. One test, then prediction.
    fits["single"] = fit(["biaxial-p1"], PARAMS, a.quick)
    # 2. All the bonded tests at once.
    fits["joint"] = fit(BONDED, PARAMS, a.quick)
    for key, cal in fits.items():
        pr = predict(cal.params, BONDED + UNBONDED)
        rows[key] = {n: m for n, (_, m) in pr.items()}
        curves[key] = {n: c for n, (c, _) in pr.items()}
        fitted = ["biaxial-p1"] if key == "single" else BONDED
        study[key] = {"params": cal.params, "uncertainty": cal.uncertainty, "objective": cal.objective,
                      "runs": cal.runs, "wall_time_s": cal.wall_time_s, "errors": cal.errors,
                      "measures": rows[key]}
        print(f"\n## {key}: {cal.runs} runs, {cal.wall_time_s:.1f} s, objective {cal.objective:.4g}")
        for k, v in cal.params.items():
            print(f"  {k:40s} {v:12.5g} ± {cal.uncertainty[k]:.3g}")
        print(table(rows[key], fitted))
    draw(study, figs)

    # What the joint fit costs each test, against fitting that test alone.
    alone = {}
    for n in BONDED:
        cal = fit([n], PARAMS, a.quick) if n != "biaxial-p1" else fits["single"]
        alone[n] = {"objective": cal.objective, "errors": cal.errors[0], "params": cal.params}
    study["alone"] = alone
    print("\n## the joint fit against each test alone (q rms over the DEM's peak)")
    for k, n in enumerate(BONDED):
        print(f"| {n} | {100 * alone[n]['errors']['q_rms']:.1f} % | {100 * fits['joint'].errors[k]['q_rms']:.1f} % "
              f"| {100 * alone[n]['errors']['peak_q_error']:+.1f} % | {100 * fits['joint'].errors[k]['peak_q_error']:+.1f} % |")

    # 3. What hbond already has, each added to the joint fit (started from it).
    j = fits["joint"].params
    variants = {
        "lognormal strengths, 4 replicas": (
            {"fabric.cells_per_direction": 4,
             "material.bond.strength.traction": {"distribution": "lognormal", "mean": j["material.bond.strength.traction"], "cov": 0.5},
             "material.bond.strength.shear": {"distribution": "lognormal", "mean": j["material.bond.strength.shear"], "cov": 0.5}},
            {**{k: v for k, v in PARAMS.items() if not k.startswith("material.bond.strength")},
             "material.bond.strength.traction.mean": PARAMS["material.bond.strength.traction"],
             "material.bond.strength.shear.mean": PARAMS["material.bond.strength.shear"],
             "material.bond.strength.traction.cov": (0.05, 1.5),
             "material.bond.strength.shear.cov": (0.05, 1.5)}),
        "bonded fraction": ({"material.bond.fraction": 0.8},
                            {**PARAMS, "material.bond.fraction": (0.2, 1.0)}),
        "elliptic envelope": ({"material.bond.envelope": "elliptic"}, PARAMS),
    }
    study["variants"] = {}
    print("\n## variants of the joint fit")
    for name, (variant, params) in variants.items():
        cal = fit(BONDED, params, a.quick, variant=variant, maxiter=15, popsize=6)
        study["variants"][name] = {"params": cal.params, "uncertainty": cal.uncertainty, "objective": cal.objective,
                                   "runs": cal.runs, "wall_time_s": cal.wall_time_s, "errors": cal.errors}
        print(f"  {name}: objective {cal.objective:.4g} (joint {fits['joint'].objective:.4g}), {cal.runs} runs, "
              f"{cal.wall_time_s:.1f} s; q rms " + ", ".join(f"{100 * e['q_rms']:.1f} %" for e in cal.errors)
              + "; peak " + ", ".join(f"{100 * e['peak_q_error']:+.1f} %" for e in cal.errors))
        for k, v in cal.params.items():
            print(f"    {k:44s} {v:12.5g} ± {cal.uncertainty[k]:.3g}")

    # Cost.
    s = with_params(scene("biaxial-p1"), fits["joint"].params)
    study["cost"] = {
        "hbond_run_s": timed_runs(s),
        "dem": {n: {k: dem_meta(n)[k] for k in ("seconds_compaction", "seconds_shear")} for n in BONDED + UNBONDED},
    }
    print("\n## cost", json.dumps(study["cost"], indent=1))
    pathlib.Path(a.out).write_text(json.dumps(study, indent=1, default=float))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
