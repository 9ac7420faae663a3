"""The package surface: docstrings, stubs, py.typed, pandas."""

import ast
import inspect
import pathlib
import sys

import pytest

import hbond

PUBLIC = ["DistributedMaterialPoints", "HbondError", "InvalidInput", "PointFailure", "MaterialPoints", "Model", "Result",
          "Scene", "default_scene", "run", "Calibration", "Ensemble", "calibrate", "dem_target", "ensemble", "sweep"]


def test_every_public_item_has_a_docstring():
    assert sorted(hbond.__all__) == sorted(PUBLIC + ["__version__"])
    assert hbond.__doc__
    for name in PUBLIC:
        obj = getattr(hbond, name)
        assert obj.__doc__ and len(obj.__doc__) > 40, name
        if inspect.isclass(obj) and obj is not hbond.HbondError:
            assert obj.__module__ == "hbond", name
            for attr, member in vars(obj).items():
                if not attr.startswith("_"):
                    assert member.__doc__, f"{name}.{attr}"
    assert "Result" in hbond.run.__doc__ and "GIL" in hbond.run.__doc__


def test_stubs_and_py_typed_are_installed_and_complete():
    pkg = pathlib.Path(hbond.__file__).parent
    assert (pkg / "py.typed").is_file()
    tree = ast.parse((pkg / "__init__.pyi").read_text())
    stubbed = {n.name: n for n in tree.body if isinstance(n, (ast.ClassDef, ast.FunctionDef))}
    for name in PUBLIC:
        assert name in stubbed, name
    for name, node in stubbed.items():
        if isinstance(node, ast.ClassDef):
            runtime = {a for a in dir(getattr(hbond, name)) if not a.startswith("_")} - set(dir(ValueError))
            # A class declares its own members and inherits those of its stubbed bases.
            declared = set()
            for c in [node] + [stubbed[b.id] for b in node.bases if isinstance(b, ast.Name) and b.id in stubbed]:
                declared |= {n.name for n in c.body if isinstance(n, ast.FunctionDef)}
                declared |= {n.target.id for n in c.body if isinstance(n, ast.AnnAssign)}
            assert runtime <= declared, f"{name}: not in the stub: {runtime - declared}"


def test_to_pandas(scene):
    pd = pytest.importorskip("pandas")
    frames = hbond.run(scene).to_pandas()
    assert list(frames) == ["history", "failures", "cells"]
    h = frames["history"]
    assert isinstance(h, pd.DataFrame) and list(h.columns)[:4] == ["stage", "step", "cycle", "eps11"]
    assert h["stage"].iloc[-1] == "shear"


def test_to_pandas_without_pandas_is_a_clear_import_error(scene, monkeypatch):
    r = hbond.run(scene)
    monkeypatch.setitem(sys.modules, "pandas", None)
    with pytest.raises(ImportError, match="pip install pandas"):
        r.to_pandas()


def test_scene_sources_agree(scene, tmp_path):
    s = hbond.Scene(scene)
    path = tmp_path / "s.yaml"
    path.write_text(s.to_yaml())
    assert hbond.Scene(path) == s
    assert hbond.Scene(str(path)) == s
    assert hbond.Scene(s.to_yaml()) == s
    assert hbond.Scene(s.to_dict()) == s
    assert hbond.Scene(None) == hbond.default_scene() == hbond.Scene.builtin(hbond.Scene.builtins()[0])


def test_a_built_in_name_is_a_scene_and_a_file_of_that_name_wins(tmp_path, monkeypatch):
    assert hbond.Scene("proportional") == hbond.Scene.builtin("proportional")
    monkeypatch.chdir(tmp_path)
    mine = hbond.Scene.builtin("general").to_yaml().replace("name: general", "name: mine")
    (tmp_path / "proportional").write_text(mine)
    assert hbond.Scene("proportional").to_dict()["name"] == "mine"


def test_save_refuses_another_runs_directory_unless_forced(scene, tmp_path):
    # Result.save follows the rule of `hbond run`: a directory that holds a
    # run's results (or figures) is refused, naming them; force=True
    # replaces them and touches no other file.
    r = hbond.run(scene)
    out = tmp_path / "run"
    r.save(out)
    history = (out / "history.csv").read_bytes()
    (out / "q_eps1.svg").write_text("<svg/>")
    (out / "notes.txt").write_text("mine")
    with pytest.raises(hbond.HbondError) as e:
        r.save(out)
    msg = str(e.value)
    assert str(out) in msg and "history.csv" in msg and "q_eps1.svg" in msg and "force=True" in msg
    assert (out / "history.csv").read_bytes() == history
    r.save(out, force=True)
    assert (out / "history.csv").read_bytes() == history
    assert not (out / "q_eps1.svg").exists()
    assert (out / "notes.txt").read_text() == "mine"
    # A directory with other files only, or none, is fine.
    other = tmp_path / "other"
    other.mkdir()
    (other / "notes.txt").write_text("mine")
    r.save(other)
    assert (other / "summary.json").exists()
