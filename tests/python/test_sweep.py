"""`hbond.sweep`, `hbond.calibrate` and `hbond.ensemble` on local threads, and
`hbond.sweep` against the `hbond sweep` command.

The same functions on a Dask cluster are in test_distributed.py, with the
calibration of a noisy curve.
"""

import copy
import csv
import math
import signal
import subprocess
import sys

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


# -- an output directory: rows streamed as the runs finish, resumed ---------

#: The grid of the sweeps written to a directory, given as text as on the
#: command line, so that the runs' directories are named as `hbond sweep`
#: names them.
TEXT_GRID = {"material.bond.strength.shear": ["6e5", "8e5"], "fabric.opening_angle_deg": ["45", "47", "50"]}


def stop_after(n):
    """A progress callback that interrupts the sweep as its `n`-th run finishes, as Ctrl-C would."""
    def progress(done, total):
        if done == n:
            raise KeyboardInterrupt
    return progress


def test_issue26_11_rows_are_in_sweep_csv_as_the_runs_finish(tmp_path):
    out = tmp_path / "sw"
    seen = []

    def progress(done, total):
        seen.append((done, len(read_sweep_csv(out / "sweep.csv"))))

    df = hbond.sweep(small(shear_steps=30), GRID, out=out, progress=progress)
    assert seen == [(i, i) for i in range(1, 7)], "each row is in the file when its run is counted"
    rows = read_sweep_csv(out / "sweep.csv")
    assert [int(r["run"]) for r in rows] == list(range(6)), "rewritten in run order at the end"
    assert_cli_rows_equal(rows, df, list(GRID))
    assert [float(r["wall_time_s"]) for r in rows] == df["wall_time_s"].tolist()
    assert (out / "sweep.yaml").is_file()
    assert not [p for p in out.iterdir() if p.is_dir()], "no run directory without keep='result'"


def test_issue26_11_an_interrupted_sweep_resumes_running_only_the_missing_runs(tmp_path):
    s = small(shear_steps=40)
    whole = hbond.sweep(s, GRID)
    out = tmp_path / "sw"
    with pytest.raises(KeyboardInterrupt):
        hbond.sweep(s, GRID, out=out, progress=stop_after(2))
    kept = read_sweep_csv(out / "sweep.csv")
    assert len(kept) == 2, "the rows of the two runs that finished"

    calls = []
    df = hbond.sweep(s, GRID, out=out, resume=True, progress=lambda d, t: calls.append((d, t)))
    assert calls == [(3, 6), (4, 6), (5, 6), (6, 6)], "only the 4 missing runs ran"
    assert_frames_equal(df, whole)
    for r in kept:
        # A kept row is the one written, not a run made again.
        assert float(r["wall_time_s"]) == df["wall_time_s"][int(r["run"])]
    rows = read_sweep_csv(out / "sweep.csv")
    assert [int(r["run"]) for r in rows] == list(range(6))
    assert_cli_rows_equal(rows, df, list(GRID))

    # Resumed again, a finished sweep runs nothing and gives the same frame.
    calls.clear()
    again = hbond.sweep(s, GRID, out=out, resume=True, progress=lambda d, t: calls.append((d, t)))
    assert calls == []
    assert_frames_equal(again, whole)
    assert again["wall_time_s"].tolist() == df["wall_time_s"].tolist()


def test_issue26_11_a_killed_sweep_keeps_its_runs_and_resumes_with_their_results(tmp_path):
    s = small(shear_steps=40)
    path = tmp_path / "small.yaml"
    path.write_text(hbond.Scene(s).to_yaml())
    out = tmp_path / "sw"
    # The process is killed (SIGKILL: nothing cleaned up) as its third run is counted.
    script = (
        "import os, signal, sys, hbond\n"
        "def die(done, total):\n"
        "    if done == 3:\n"
        "        os.kill(os.getpid(), signal.SIGKILL)\n"
        f"hbond.sweep(sys.argv[1], {TEXT_GRID!r}, out=sys.argv[2], keep='result', progress=die)\n"
    )
    p = subprocess.run([sys.executable, "-c", script, str(path), str(out)], timeout=300)
    assert p.returncode == -signal.SIGKILL
    kept = read_sweep_csv(out / "sweep.csv")
    assert len(kept) == 3
    for r in kept:
        assert (out / r["dir"] / "history.csv").is_file() and (out / r["dir"] / "summary.json").is_file()

    calls = []
    df = hbond.sweep(path, TEXT_GRID, out=out, keep="result", resume=True,
                     progress=lambda d, t: calls.append(d))
    assert calls == [4, 5, 6]
    whole = hbond.sweep(path, TEXT_GRID, keep="result")
    assert_frames_equal(df, whole)
    for a, b in zip(df["result"], whole["result"]):
        for table in ("history", "failures", "cells"):
            ta, tb = getattr(a, table), getattr(b, table)
            assert list(ta) == list(tb)
            for c in ta:
                if ta[c].dtype == object:
                    assert ta[c].tolist() == tb[c].tolist(), (table, c)
                else:
                    assert ta[c].tobytes() == tb[c].tobytes(), (table, c)
        assert a.scene.to_yaml() == b.scene.to_yaml()
        assert a.summary["peak"] == b.summary["peak"] and a.summary["failures"] == b.summary["failures"]


def test_issue26_11_the_directory_is_that_of_the_cli_sweep_and_python_resumes_a_cli_sweep(cli, tmp_path):
    s = small(shear_steps=30)
    path = tmp_path / "small.yaml"
    path.write_text(hbond.Scene(s).to_yaml())
    cli_grid = [f"--set={k}={','.join(v)}" for k, v in TEXT_GRID.items()]
    subprocess.run([str(cli), "sweep", str(path), "-o", str(tmp_path / "c"), "--quiet", *cli_grid],
                   check=True, timeout=300)
    df = hbond.sweep(path, TEXT_GRID, out=tmp_path / "p", keep="result")
    c, p = tmp_path / "c", tmp_path / "p"
    assert sorted(x.name for x in c.iterdir()) == sorted(x.name for x in p.iterdir())
    assert (c / "sweep.yaml").read_text() == (p / "sweep.yaml").read_text()
    for r in read_sweep_csv(p / "sweep.csv"):
        name = r["dir"]
        for f in ("history.csv", "failures.csv", "scene.yaml"):
            assert (c / name / f).read_bytes() == (p / name / f).read_bytes(), (name, f)

    # The CLI's sweep, cut to its first two rows as if killed, resumes in Python.
    lines = (c / "sweep.csv").read_text().splitlines(keepends=True)
    (c / "sweep.csv").write_text("".join(lines[:3]))
    calls = []
    again = hbond.sweep(path, TEXT_GRID, out=c, keep="result", resume=True, progress=lambda d, t: calls.append(d))
    assert calls == [3, 4, 5, 6]
    assert_frames_equal(again, df)


def test_the_cli_resumes_a_python_sweep_when_the_values_are_the_same_text(cli, tmp_path):
    s = small(shear_steps=30)
    path = tmp_path / "small.yaml"
    path.write_text(hbond.Scene(s).to_yaml())
    p = tmp_path / "p"
    # Integers are written as the command has them typed.
    hbond.sweep(path, {"fabric.opening_angle_deg": [45, 47, 50]}, out=p, keep="result")
    full = read_sweep_csv(p / "sweep.csv")
    lines = (p / "sweep.csv").read_text().splitlines(keepends=True)
    (p / "sweep.csv").write_text("".join(lines[:2]) + lines[2][:15])  # killed while writing run 1
    r = subprocess.run([str(cli), "sweep", str(path), "-o", str(p), "--resume",
                        "--set=fabric.opening_angle_deg=45,47,50"], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert "resuming the sweep in" in r.stderr and "1 of 3 runs finished before, 2 to run" in r.stderr
    resumed = read_sweep_csv(p / "sweep.csv")
    assert resumed[0] == full[0], "run 0 was not run again"
    strip = lambda rows: [{k: v for k, v in x.items() if k != "wall_time_s"} for x in rows]
    assert strip(resumed) == strip(full)

    # A Python float is written `600000.0`: the command's `6e5` is another sweep.
    f = tmp_path / "f"
    hbond.sweep(path, {"material.bond.strength.shear": [6e5, 8e5]}, out=f, keep="result")
    before = (f / "sweep.csv").read_bytes()
    r = subprocess.run([str(cli), "sweep", str(path), "-o", str(f), "--resume",
                        "--set=material.bond.strength.shear=6e5,8e5"], capture_output=True, text=True, timeout=300)
    assert r.returncode == 2
    assert "`material.bond.strength.shear`: the values are 600000.0, 800000.0 there, 6e5, 8e5 now" in r.stderr
    assert (f / "sweep.csv").read_bytes() == before


def test_issue26_11_an_existing_sweep_is_refused_without_force_or_resume(tmp_path):
    s = small(shear_steps=20)
    out = tmp_path / "sw"
    hbond.sweep(s, GRID, out=out, keep="result")
    before = (out / "sweep.csv").read_bytes()
    with pytest.raises(hbond.HbondError, match=r"sw holds a sweep \(sweep\.csv, sweep\.yaml, 000_.*resume=True.*force=True"):
        hbond.sweep(s, GRID, out=out)
    assert (out / "sweep.csv").read_bytes() == before, "nothing touched"
    with pytest.raises(hbond.HbondError, match=r"force=True and resume=True: give one"):
        hbond.sweep(s, GRID, out=out, force=True, resume=True)

    mine = out / "notes.txt"
    mine.write_text("mine")
    df = hbond.sweep(s, {"fabric.opening_angle_deg": [46]}, out=out, force=True)
    assert len(read_sweep_csv(out / "sweep.csv")) == 1 and len(df) == 1
    assert mine.read_text() == "mine", "force removes the sweep's files and no other"
    assert not [p for p in out.iterdir() if p.is_dir()], "the old runs' directories are gone"

    run = tmp_path / "run"
    hbond.run(s).save(run)
    with pytest.raises(hbond.HbondError, match=r"run holds the results of another run \(history\.csv"):
        hbond.sweep(s, GRID, out=run)

    afile = tmp_path / "a-file"
    afile.write_text("x")
    with pytest.raises(hbond.HbondError, match=r"out: .*a-file is a file, not a directory"):
        hbond.sweep(s, GRID, out=afile)
    with pytest.raises(hbond.HbondError, match=r"out: .*a-file is a file, not a directory"):
        hbond.sweep(s, GRID, out=afile, resume=True)


def test_issue26_11_resume_refuses_another_grid_or_scene_naming_what_differs(tmp_path):
    s = small(shear_steps=20)
    out = tmp_path / "sw"
    hbond.sweep(s, GRID, out=out)
    before = (out / "sweep.csv").read_bytes()
    other = dict(GRID, **{"fabric.opening_angle_deg": [45, 48]})
    with pytest.raises(hbond.HbondError, match=r"cannot resume the sweep in .*sw: `fabric\.opening_angle_deg`: "
                                               r"the values are 45, 47, 50 there, 45, 48 now"):
        hbond.sweep(s, other, out=out, resume=True)
    with pytest.raises(hbond.HbondError, match=r"the swept keys are `material\.bond\.strength\.shear`, "
                                               r"`fabric\.opening_angle_deg` there, `fabric\.opening_angle_deg` now"):
        hbond.sweep(s, {"fabric.opening_angle_deg": [45, 47, 50]}, out=out, resume=True)
    with pytest.raises(hbond.HbondError, match=r"the scene differs at `stages\[1\]\.steps`: 20 there, 21 now"):
        hbond.sweep(small(shear_steps=21), GRID, out=out, resume=True)
    assert (out / "sweep.csv").read_bytes() == before, "a refused resume touches nothing"
