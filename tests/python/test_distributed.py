"""`hbond.sweep`, `hbond.calibrate` and `hbond.ensemble` on a Dask cluster of
two worker processes: the same results as on local threads and as the CLI,
bit for bit, also when a worker is killed mid-sweep."""

import os
import signal
import subprocess

import numpy as np
import pytest

import hbond

pytest.importorskip("pandas", reason="hbond.sweep needs pandas: pip install hbond[distributed]")
pytest.importorskip("dask", reason="the Dask tests need dask: pip install hbond[distributed]")
distributed = pytest.importorskip("distributed", reason="the Dask tests need distributed: pip install hbond[distributed]")

from test_sweep import (  # noqa: E402
    BOUNDS, CLI_GRID, GRID, TRUTH, assert_cli_rows_equal, assert_frames_equal, hidden_target, read_sweep_csv,
    relative_errors, small)


def local_cluster():
    return distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                    dashboard_address=":0", silence_logs=40)


@pytest.fixture(scope="module")
def client():
    with local_cluster() as cluster, distributed.Client(cluster) as c:
        yield c


def test_a_2x3_sweep_on_the_cluster_is_the_local_and_the_cli_sweep(client, cli, tmp_path):
    on_cluster = hbond.sweep(small(), GRID, client=client, keep="result")
    local = hbond.sweep(small(), GRID, keep="result")
    assert len(on_cluster) == 6 and (on_cluster["status"] == "completed").all()
    assert_frames_equal(on_cluster, local)
    for a, b in zip(on_cluster["result"], local["result"]):
        for name in ("history", "failures"):
            ta, tb = getattr(a, name), getattr(b, name)
            for k in ta:
                assert (list(ta[k]) if ta[k].dtype == object else ta[k].tobytes()) == \
                       (list(tb[k]) if tb[k].dtype == object else tb[k].tobytes()), f"{name}.{k}"
    path = tmp_path / "small.yaml"
    path.write_text(hbond.Scene(small()).to_yaml())
    subprocess.run([str(cli), "sweep", str(path), "-o", str(tmp_path / "sw"), "--quiet", *CLI_GRID],
                   check=True, timeout=300)
    assert_cli_rows_equal(read_sweep_csv(tmp_path / "sw" / "sweep.csv"), on_cluster, list(GRID))


def test_a_failing_run_on_the_cluster_is_a_row_and_the_others_go_on(client):
    grid = {"stages[1].lateral_stress": [1e5, -5e4, 2e5]}
    df = hbond.sweep(small(shear_steps=20), grid, client=client)
    assert df["status"].tolist() == ["completed", "failed", "completed"]
    assert "cannot be held" in df["message"][1]
    assert_frames_equal(df, hbond.sweep(small(shear_steps=20), grid))


def test_a_sweep_on_the_cluster_streams_its_rows_and_runs_and_resumes(client, tmp_path):
    out = tmp_path / "sw"
    seen = []

    def stop(done, total):
        seen.append(len(read_sweep_csv(out / "sweep.csv")))
        if done == 2:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        hbond.sweep(small(), GRID, client=client, keep="result", out=out, progress=stop)
    assert seen == [1, 2], "the client writes each row as its run comes back"
    kept = read_sweep_csv(out / "sweep.csv")
    assert len(kept) == 2 and all((out / r["dir"] / "history.csv").is_file() for r in kept)
    calls = []
    df = hbond.sweep(small(), GRID, client=client, keep="result", out=out, resume=True,
                     progress=lambda d, t: calls.append(d))
    assert calls == [3, 4, 5, 6]
    local = hbond.sweep(small(), GRID, keep="result")
    assert_frames_equal(df, local)
    for a, b in zip(df["result"], local["result"]):
        assert a.history["q"].tobytes() == b.history["q"].tobytes()


def test_a_worker_killed_mid_sweep_changes_nothing():
    # Runs of some tens of milliseconds, so that the sweep is still going
    # when the first rows are in.
    scene = small(directions=360, shear_steps=200)
    grid = {"fabric.opening_angle_deg": list(np.linspace(44.0, 50.0, 32))}
    killed = []
    with local_cluster() as cluster, distributed.Client(cluster) as client:
        pids = client.run(os.getpid)

        def kill_one(done, total):
            if killed or done < 3:
                return
            busy = [w for w, keys in client.processing().items() if keys]
            if not busy:
                return  # between two tasks: kill at the next run
            killed.append((done, total, pids[busy[0]]))
            os.kill(pids[busy[0]], signal.SIGKILL)

        on_cluster = hbond.sweep(scene, grid, client=client, progress=kill_one)
        assert killed and killed[0][0] < killed[0][1], "the worker was killed before the end"
        assert killed[0][2] not in client.run(os.getpid).values(), "the killed worker is gone"
    local = hbond.sweep(scene, grid)
    assert len(on_cluster) == 32 and (on_cluster["status"] == "completed").all()
    assert_frames_equal(on_cluster, local)


def test_calibration_with_one_percent_noise_on_q_through_the_client_is_within_three_percent(client):
    # Each generation of differential evolution is run as tasks of the client.
    pytest.importorskip("scipy", reason="hbond.calibrate needs scipy: pip install hbond[distributed]")
    s = small()
    target = hidden_target(s)
    rng = np.random.default_rng(1)
    noisy = {"eps11": target["eps11"], "q": target["q"] * (1 + 0.01 * rng.standard_normal(target["q"].size))}
    cal = hbond.calibrate(s, noisy, BOUNDS, client=client, method="differential_evolution",
                          options={"maxiter": 20})
    err = relative_errors(cal, TRUTH)
    assert max(err.values()) < 0.03, err
    assert list(cal.curve.columns) == ["eps11", "q", "q_fit"]


def test_an_ensemble_on_the_cluster_is_the_local_ensemble(client):
    s = small()
    angles = [44.0, 45.5, 47.0, 48.5, 50.0]
    a = hbond.ensemble(s, angles, client=client, key="fabric.opening_angle_deg")
    b = hbond.ensemble(s, angles, key="fabric.opening_angle_deg")
    assert_frames_equal(a.curves, b.curves)
    assert_frames_equal(a.runs, b.runs)
