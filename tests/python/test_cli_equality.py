"""`hbond.run` against the `hbond run` command, on the default scene."""

import csv
import json
import subprocess

import numpy as np

import hbond


def read_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], rows[1:]


def assert_table_equals_csv(table, path):
    """Every column, bit for bit: floats compared by their bits, text and integers exactly."""
    header, rows = read_csv(path)
    assert list(table) == header, f"{path.name}: columns differ"
    for k, name in enumerate(header):
        col = [r[k] for r in rows]
        a = table[name]
        assert a.ndim == 1 and len(a) == len(col), f"{path.name}:{name}: {len(a)} rows, the CLI wrote {len(col)}"
        if a.dtype == object:
            assert list(a) == col, f"{path.name}:{name}"
        elif a.dtype == bool:
            assert a.tolist() == [c == "true" for c in col], f"{path.name}:{name}"
        elif a.dtype.kind == "i":
            assert a.tolist() == [int(c) for c in col], f"{path.name}:{name}"
        else:
            assert a.dtype == np.float64
            b = np.array([float(c) for c in col], dtype=np.float64)
            differ = np.flatnonzero(a.view(np.uint64) != b.view(np.uint64))
            assert differ.size == 0, f"{path.name}:{name} differs at rows {differ[:5]}: {a[differ[:5]]} vs {b[differ[:5]]}"


def test_run_default_scene_is_bit_for_bit_the_cli_history(cli, tmp_path):
    out = tmp_path / "cli"
    subprocess.run([str(cli), "run", "-o", str(out), "--quiet"], check=True, timeout=600)
    r = hbond.run()
    assert r.summary["status"] == "completed"
    assert len(r.history["step"]) == 1101
    assert_table_equals_csv(r.history, out / "history.csv")
    assert_table_equals_csv(r.failures, out / "failures.csv")
    assert_table_equals_csv(r.cells, out / "cells.csv")
    assert len(r.failures["step"]) > 0 and len(r.cells["step"]) > 0


def test_save_writes_the_cli_files(cli, tmp_path, scene):
    path = tmp_path / "scene.yaml"
    path.write_text(hbond.Scene(scene).to_yaml())
    subprocess.run([str(cli), "run", str(path), "-o", str(tmp_path / "cli"), "--quiet"], check=True, timeout=600)
    r = hbond.run(path)
    r.save(tmp_path / "py")
    for name in ["history.csv", "failures.csv", "cells.csv"]:
        assert (tmp_path / "py" / name).read_bytes() == (tmp_path / "cli" / name).read_bytes(), name
    # Each saved scene records its own directory, and is otherwise the same.
    py_scene = (tmp_path / "py" / "scene.yaml").read_text()
    cli_scene = (tmp_path / "cli" / "scene.yaml").read_text()
    assert f"dir: {tmp_path / 'py'}" in py_scene and f"dir: {tmp_path / 'cli'}" in cli_scene
    assert py_scene.replace(str(tmp_path / "py"), "D") == cli_scene.replace(str(tmp_path / "cli"), "D")
    a = json.loads((tmp_path / "py" / "summary.json").read_text())
    b = json.loads((tmp_path / "cli" / "summary.json").read_text())
    a.pop("wall_time_s")
    b.pop("wall_time_s")
    assert a["scene"]["output"].pop("dir") == str(tmp_path / "py")
    assert b["scene"]["output"].pop("dir") == str(tmp_path / "cli")
    assert a == b
