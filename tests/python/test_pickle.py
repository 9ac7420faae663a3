"""Scenes and results pickle, so process pools and distributed executors can ship them."""

import concurrent.futures
import multiprocessing
import pickle

import numpy as np

import hbond


def assert_same_tables(a, b):
    assert list(a) == list(b)
    for k in a:
        assert a[k].dtype == b[k].dtype, k
        if a[k].dtype == object:
            assert list(a[k]) == list(b[k]), k
        else:
            assert a[k].tobytes() == b[k].tobytes(), k


def assert_same_result(a, b, same_run=True):
    assert_same_tables(a.history, b.history)
    assert_same_tables(a.failures, b.failures)
    assert_same_tables(a.cells, b.cells)
    sa, sb = a.summary, b.summary
    if not same_run:
        sa.pop("wall_time_s")
        sb.pop("wall_time_s")
    assert sa == sb
    assert a.scene == b.scene


def test_scene_pickle_round_trip(scene):
    s = hbond.Scene(scene)
    for protocol in range(2, pickle.HIGHEST_PROTOCOL + 1):
        again = pickle.loads(pickle.dumps(s, protocol=protocol))
        assert isinstance(again, hbond.Scene)
        assert again == s and again.to_dict() == s.to_dict() and again.to_yaml() == s.to_yaml()
    # Infinite strengths and a general stage survive too.
    general = hbond.Scene.builtin("general")
    assert pickle.loads(pickle.dumps(general)) == general
    unbounded = dict(scene)
    unbounded["material"] = dict(scene["material"], bond={"stiffness": {"normal": 1e8, "tangential": 1e8}, "strength": {"shear": 1e5, "compression": None}})
    s = hbond.Scene(unbounded)
    assert s.to_dict()["material"]["bond"]["strength"]["compression"] is None
    assert pickle.loads(pickle.dumps(s)) == s


def test_result_pickle_round_trip(scene, tmp_path):
    r = hbond.run(scene)
    assert len(r.failures["step"]) > 0
    again = pickle.loads(pickle.dumps(r))
    assert isinstance(again, hbond.Result)
    assert_same_result(r, again)
    r.save(tmp_path / "a")
    again.save(tmp_path / "b")
    # The same bytes, but for the directory each saved scene records.
    for name in ["history.csv", "failures.csv", "cells.csv", "summary.json", "scene.yaml"]:
        a = (tmp_path / "a" / name).read_text().replace(str(tmp_path / "a"), "D")
        b = (tmp_path / "b" / name).read_text().replace(str(tmp_path / "b"), "D")
        assert a == b, name


def test_process_pool_ships_scenes_and_results(scene):
    s = hbond.Scene(scene)
    ctx = multiprocessing.get_context("spawn")
    with concurrent.futures.ProcessPoolExecutor(max_workers=1, mp_context=ctx) as pool:
        remote = pool.submit(hbond.run, s).result(timeout=300)
    assert_same_result(remote, hbond.run(s), same_run=False)
    assert np.all(remote.history["sig22"][-10:] > 0)
