"""Shared fixtures of the Python tests of the hbond wheel.

The tests import the installed wheel (``./scripts/python-tests`` builds it
with maturin and installs it into ``.venv``), never the source tree.
"""

import copy
import os
import pathlib

import pytest

import hbond

ROOT = pathlib.Path(__file__).resolve().parents[2]


def small_scene(directions=90, shear_steps=100, axial_strain=0.02, name="small"):
    """The default scene on fewer orientations and steps: fast, with failures."""
    s = hbond.default_scene().to_dict()
    s = copy.deepcopy(s)
    s["name"] = name
    s["fabric"]["directions"] = directions
    s["stages"][0]["steps"] = 20
    s["stages"][1]["steps"] = shear_steps
    s["stages"][1]["axial_strain"] = axial_strain
    s["output"].pop("dir", None)
    return s


@pytest.fixture
def scene():
    return small_scene()


@pytest.fixture(scope="session")
def cli():
    """The `hbond` binary: $HBOND_CLI, else target/release/hbond (built by scripts/python-tests)."""
    env = os.environ.get("HBOND_CLI")
    if env:
        path = pathlib.Path(env)
    else:
        target = pathlib.Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
        if not target.is_absolute():
            target = ROOT / target
        path = target / "release" / "hbond"
    if not path.is_file():
        pytest.fail(f"the hbond CLI is not built at {path}: run `cargo build --release -p hbond-cli` or set HBOND_CLI")
    return path
