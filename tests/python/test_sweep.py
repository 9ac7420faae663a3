"""`hbond.sweep`, `hbond.calibrate` and `hbond.ensemble` on local threads, and
`hbond.sweep` against the `hbond sweep` command.

The same functions on a Dask cluster are in test_distributed.py, with the
calibration of a noisy curve.
"""

import copy
import csv
import math
import subprocess

import numpy as np
import pytest

import hbond

pd = pytest.importorskip("pandas", reason="hbond.sweep returns a pandas DataFrame: pip install hbond[distributed]")

GRID = {"material.bond.strength.shear": [6e5, 8e5], "fabric.opening_angle_deg": [45, 47, 50]}
CLI_GRID = ["--set", "material.bond.strength.shear=6e5,8e5", "--set", "fabric.opening_angle_deg=45,47,50"]

#: The parameters hidden in the synthetic targets of the calibrations.
TRUTH = {
    "fabric.opening_angle_deg": 47.0,
    "material.bond.strength.shear": 6e5,
    "material.particle_stiffness.normal": 2e8,
}
BOUNDS = {
    "fabric.opening_angle_deg": (42.0, 52.0),
    "material.bond.strength.shear": (4e5, 8e5),
    "material.particle_stiffness.normal": (1.5e8, 2.6e8),
}


def small(directions=90, shear_steps=100, axial_strain=0.03):
    """The default scene on 90 directions and 120 steps: a few milliseconds a run."""
    s = copy.deepcopy(hbond.default_scene().to_dict())
    s["name"] = "small"
    s["fabric"]["directions"] = directions
    s["stages"][0]["steps"] = 20
    s["stages"][1]["steps"] = shear_steps
    s["stages"][1]["axial_strain"] = axial_strain
    s["output"].pop("dir", None)
    s["output"]["track_orientations_deg"] = []
    return s


def hidden_target(scene, params=TRUTH):
    """The curve of the shear stage of `scene` run with `params`: a synthetic measurement."""
    s = copy.deepcopy(scene)
    s["fabric"]["opening_angle_deg"] = params["fabric.opening_angle_deg"]
    s["material"]["bond"]["strength"]["shear"] = params["material.bond.strength.shear"]
    s["material"]["particle_stiffness"]["normal"] = params["material.particle_stiffness.normal"]
    h = hbond.run(s).history
    shear = h["stage"] == "shear"
    start = np.flatnonzero(shear)[0] - 1
    return {
        "eps11": h["eps11_stage"][shear],
        "q": h["q"][shear],
        "eps_v": h["eps_v"][shear] - h["eps_v"][start],
    }


def bits(a):
    return np.asarray(a, dtype=np.float64).view(np.uint64)


def assert_frames_equal(a, b):
    """Every column but the wall time, floats by their bits."""
    assert list(a.columns) == list(b.columns)
    for c in a.columns:
        if c in ("wall_time_s", "result"):
            continue
        if a[c].dtype == np.float64:
            assert (bits(a[c]) == bits(b[c])).all(), c
        else:
            assert a[c].tolist() == b[c].tolist(), c


def test_a_sweep_is_one_row_per_run_in_product_order():
    df = hbond.sweep(small(), GRID)
    assert list(df.columns[:4]) == ["run", "label", "material.bond.strength.shear", "fabric.opening_angle_deg"]
    for c in ["status", "peak_q", "peak_eps11", "peak_eps11_stage", "final_q", "final_eps_v",
              "failed_compression", "failed_traction", "failed_shear", "message"]:
        assert c in df.columns, c
    assert df["run"].tolist() == list(range(6))
    assert df["material.bond.strength.shear"].tolist() == [6e5] * 3 + [8e5] * 3
    assert df["fabric.opening_angle_deg"].tolist() == [45, 47, 50] * 2
    assert (df["status"] == "completed").all() and (df["message"] == "").all()
    assert (df["peak_q"] > 1e5).all() and (df["failures_total"] > 0).all()
    # The strongest bonds carry the most at the same opening angle.
    assert df["peak_q"][4] > df["peak_q"][1]


def test_a_sweep_without_a_client_gives_the_serial_runs_bit_for_bit():
    df = hbond.sweep(small(), GRID, keep="result")
    for _, row in df.iterrows():
        s = small()
        s["material"]["bond"]["strength"]["shear"] = row["material.bond.strength.shear"]
        s["fabric"]["opening_angle_deg"] = row["fabric.opening_angle_deg"]
        alone = hbond.run(s)
        assert row["result"].history["q"].tobytes() == alone.history["q"].tobytes()
        assert bits(row["peak_q"]) == bits(alone.summary["peak"]["q"])
        assert row["failures_total"] == alone.summary["failures"]["total"]


def test_linked_paths_move_together_as_one_axis():
    links = ("stages[0].pressure", "stages[1].lateral_stress")
    df = hbond.sweep(small(shear_steps=30), {"material.bond.strength.shear": [6e5, 8e5],
                                              links: [1e5, (2e5, 2.5e5)]}, keep="result")
    assert len(df) == 4, "2 × 2 runs, not 2 × 2 × 2"
    assert df["stages[0].pressure"].tolist() == [1e5, 2e5] * 2
    assert df["stages[1].lateral_stress"].tolist() == [1e5, 2.5e5] * 2
    for _, row in df.iterrows():
        stages = row["result"].scene.to_dict()["stages"]
        assert stages[0]["pressure"] == row["stages[0].pressure"]
        assert stages[1]["lateral_stress"] == row["stages[1].lateral_stress"]
    assert "pressure=200000.0, lateral_stress=250000.0" in df["label"][1]


def test_a_failing_run_is_a_row_and_the_others_go_on():
    # A lateral stress in tension cannot be held once the bonds break.
    df = hbond.sweep(small(shear_steps=20), {"stages[1].lateral_stress": [1e5, -5e4]})
    assert df["status"].tolist() == ["completed", "failed"]
    assert "cannot be held" in df["message"][1]
    assert df["peak_q"][1] > 0 and df["steps"][1] < df["steps"][0]


def test_progress_is_reported_as_runs_finish():
    seen = []
    hbond.sweep(small(shear_steps=20), {"fabric.opening_angle_deg": [45, 46, 47]},
                progress=lambda done, total: seen.append((done, total)))
    assert seen == [(1, 3), (2, 3), (3, 3)]


def read_sweep_csv(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def assert_cli_rows_equal(cli_rows, df, keys):
    assert len(cli_rows) == len(df)
    columns = hbond._hbond._sweep_columns()
    for r, (_, row) in zip(cli_rows, df.iterrows()):
        assert int(r["run"]) == row["run"]
        for k in keys:
            assert float(r[k]) == row[k], k
        for c in columns:
            if c == "wall_time_s":
                continue
            v = row[c]
            if isinstance(v, str):
                assert r[c] == v, c
            elif isinstance(v, (int, np.integer)):
                assert int(r[c]) == v, c
            else:
                cli = float(r[c]) if r[c] else math.nan
                assert bits(cli) == bits(v), f"run {r['run']} {c}: {r[c]} vs {v!r}"


def test_the_cli_sweep_gives_the_rows_of_hbond_sweep(cli, tmp_path):
    path = tmp_path / "small.yaml"
    path.write_text(hbond.Scene(small()).to_yaml())
    link = ["--link", "stages[0].pressure,stages[1].lateral_stress=1e5,2e5"]
    subprocess.run([str(cli), "sweep", str(path), "-o", str(tmp_path / "sw"), "--quiet", *CLI_GRID, *link],
                   check=True, timeout=300)
    grid = dict(GRID)
    grid[("stages[0].pressure", "stages[1].lateral_stress")] = [1e5, 2e5]
    df = hbond.sweep(path, grid)
    assert len(df) == 12
    assert_cli_rows_equal(read_sweep_csv(tmp_path / "sw" / "sweep.csv"), df, list(grid)[:2])


def test_bad_input_is_an_hbond_error_naming_the_key():
    s = small()
    with pytest.raises(hbond.HbondError, match=r"`material\.bond\.strength\.shaer`.*did you mean `shear`"):
        hbond.sweep(s, {"material.bond.strength.shaer": [6e5, 8e5]})
    with pytest.raises(hbond.HbondError, match=r"grid: empty"):
        hbond.sweep(s, {})
    with pytest.raises(hbond.HbondError, match=r"`fabric\.opening_angle_deg`: no values"):
        hbond.sweep(s, {"fabric.opening_angle_deg": []})
    with pytest.raises(hbond.HbondError, match=r"`fabric\.opening_angle_deg`: 47 is not a list"):
        hbond.sweep(s, {"fabric.opening_angle_deg": 47})
    with pytest.raises(hbond.HbondError, match=r"(?s)1 of 2 combinations.*run 1 \(opening_angle_deg=95\).*`fabric\.opening_angle_deg`: 95 is invalid"):
        hbond.sweep(s, {"fabric.opening_angle_deg": [45, 95]})
    with pytest.raises(hbond.HbondError, match=r"keep: `everything`"):
        hbond.sweep(s, GRID, keep="everything")
    with pytest.raises(hbond.HbondError, match=r"2 values for 3 keys"):
        hbond.sweep(s, {("a", "b", "c"): [(1, 2)]})
    with pytest.raises(hbond.HbondError, match=r"`ensemble`|seeds"):
        hbond.ensemble(s, [])


def test_bad_calibration_input_is_an_hbond_error_naming_the_key():
    pytest.importorskip("scipy", reason="hbond.calibrate needs scipy: pip install hbond[distributed]")
    s = small()
    target = {"eps11": [0.001, 0.002], "q": [1e5, 2e5]}
    with pytest.raises(hbond.HbondError, match=r"`fabric\.opening_angel_deg`.*did you mean `opening_angle_deg`"):
        hbond.calibrate(s, target, {"fabric.opening_angel_deg": (40, 50)})
    with pytest.raises(hbond.HbondError, match=r"`fabric\.opening_angle_deg`: the bounds \(50\.0, 45\.0\).*low must be below high"):
        hbond.calibrate(s, target, {"fabric.opening_angle_deg": (50, 45)})
    with pytest.raises(hbond.HbondError, match=r"`fabric\.opening_angle_deg`: the bounds \(45\.0, 45\.0\)"):
        hbond.calibrate(s, target, {"fabric.opening_angle_deg": (45, 45)})
    with pytest.raises(hbond.HbondError, match=r"target: no column `eps11`"):
        hbond.calibrate(s, {"strain": [0.001, 0.002], "q": [1e5, 2e5]}, {"fabric.opening_angle_deg": (40, 50)})
    with pytest.raises(hbond.HbondError, match=r"target: no column `eps11`"):
        hbond.calibrate(s, pd.DataFrame({"q": [1e5, 2e5]}), {"fabric.opening_angle_deg": (40, 50)})
    with pytest.raises(hbond.HbondError, match=r"method: `newton`"):
        hbond.calibrate(s, target, {"fabric.opening_angle_deg": (40, 50)}, method="newton")
    with pytest.raises(hbond.HbondError, match=r"params: give a dict"):
        hbond.calibrate(s, target, {})


def relative_errors(cal, truth):
    return {k: abs(cal.params[k] / v - 1) for k, v in truth.items()}


def test_calibration_recovers_hidden_parameters_from_a_noise_free_curve():
    pytest.importorskip("scipy", reason="hbond.calibrate needs scipy: pip install hbond[distributed]")
    s = small()
    target = hidden_target(s)
    cal = hbond.calibrate(s, pd.DataFrame(target), BOUNDS, method="differential_evolution",
                          options={"maxiter": 20})
    err = relative_errors(cal, TRUTH)
    assert max(err.values()) < 0.005, err
    assert cal.objective < 1e-8 and cal.runs > 100 and cal.wall_time_s > 0
    assert list(cal.curve.columns) == ["eps11", "q", "eps_v", "q_fit", "eps_v_fit"]
    assert np.allclose(cal.curve["q_fit"], target["q"], rtol=1e-6, atol=1.0)
    assert isinstance(cal.result, hbond.Result) and cal.result.summary["status"] == "completed"


def test_least_squares_fits_with_the_jacobian_columns_in_parallel():
    pytest.importorskip("scipy", reason="hbond.calibrate needs scipy: pip install hbond[distributed]")
    s = small()
    target = hidden_target(s)
    params = {k: BOUNDS[k] for k in ("fabric.opening_angle_deg", "material.particle_stiffness.normal")}
    cal = hbond.calibrate(s, target, params)
    err = relative_errors(cal, {k: TRUTH[k] for k in params})
    assert max(err.values()) < 0.005, err
    assert cal.method == "least_squares" and cal.success, cal.message
    assert cal.runs < 100


def test_ensemble_quantiles_are_ordered_and_a_single_seed_is_the_run():
    s = small()
    angles = [44.0, 45.0, 46.0, 47.0, 48.0, 49.0, 50.0]
    ens = hbond.ensemble(s, angles, key="fabric.opening_angle_deg")
    c = ens.curves
    assert list(c.columns) == ["eps11", "q_mean", "q_p05", "q_p50", "q_p95",
                               "eps_v_mean", "eps_v_p05", "eps_v_p50", "eps_v_p95"]
    assert ens.completed == 7 and len(ens.runs) == 7 and "result" not in ens.runs.columns
    for v in ("q", "eps_v"):
        assert (c[f"{v}_p05"] <= c[f"{v}_p50"]).all() and (c[f"{v}_p50"] <= c[f"{v}_p95"]).all()
        assert (c[f"{v}_p05"] <= c[f"{v}_mean"]).all() and (c[f"{v}_mean"] <= c[f"{v}_p95"]).all()
    assert (c["q_p95"] > c["q_p05"]).any(), "the angles scatter the curves"
    assert c["eps11"].iloc[0] == 0 and c["eps11"].is_monotonic_increasing

    own = hbond.Scene(s).to_dict()["fabric"]["opening_angle_deg"]
    one = hbond.ensemble(s, [own], key="fabric.opening_angle_deg")
    h = hbond.run(s).history
    shear = h["stage"] == "shear"
    q = np.concatenate([[h["q"][np.flatnonzero(shear)[0] - 1]], h["q"][shear]])
    for col in ("q_mean", "q_p05", "q_p50", "q_p95"):
        assert bits(one.curves[col]).tolist() == bits(q).tolist(), col
    assert one.curves["eps11"].iloc[1:].tolist() == h["eps11_stage"][shear].tolist()


def test_the_default_ensemble_key_is_the_bond_seed():
    s = small()
    if "seed" in (s["material"]["bond"] or {}):
        ens = hbond.ensemble(s, [1, 2, 3])
        assert ens.completed == 3 and (ens.curves["q_p05"] <= ens.curves["q_p95"]).all()
    else:
        # Until the bonds have a strength scatter, the key is refused by name.
        with pytest.raises(hbond.HbondError, match=r"`material\.bond\.seed`"):
            hbond.ensemble(s, [1, 2, 3])
