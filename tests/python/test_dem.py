"""The committed bonded-DEM references (examples/dem/reference) and hbond fitted on them.

Needs neither LAMMPS nor MPI: the references are the CSVs the driver
wrote. The figures asserted here are those docs/dem.md states.
"""

import json
import sys

import numpy as np
import pytest

import hbond
from conftest import ROOT

pd = pytest.importorskip("pandas", reason="hbond.dem_target reads CSVs with pandas: pip install hbond[distributed]")
pytest.importorskip("scipy", reason="hbond.calibrate needs scipy: pip install hbond[distributed]")

REF = ROOT / "examples" / "dem" / "reference"
sys.path.insert(0, str(ROOT / "examples" / "dem"))
import study  # noqa: E402

TESTS = ["biaxial-p0.5", "biaxial-p1", "biaxial-p2", "proportional-p1",
         "unbonded-p0.5", "unbonded-p1", "unbonded-p2", "rate-half-p1"]


def meta(name):
    return json.loads((REF / f"{name}.json").read_text())


def test_every_reference_has_its_rows_seed_and_command():
    for name in TESTS:
        m = meta(name)
        assert m["specimen"]["seed"] == 1 and m["specimen"]["disks"] == 1000
        assert m["command"].startswith("python examples/dem/bonded_dem.py --disks 1000 --seed 1")
        assert m["bonds"] == (m["contacts"] if m["test"]["bonded"] else 0) and m["contacts"] > 1000
        d = pd.read_csv(REF / f"{name}.csv")
        rows = round(m["test"]["strain"] / m["test"]["every"]) + 1
        assert len(d) == rows, name
        # A row every 0.05 % of strain, to the step.
        assert np.allclose(np.diff(d["eps11"]), m["test"]["every"], rtol=2e-3), name
        assert np.allclose(d["q"], d["sigma11"] - d["sigma22"], atol=1e-7)
        assert np.allclose(d["eps_v"], d["eps11"] + d["eps22"], atol=1e-8)


def test_the_references_are_quasi_static():
    for name in TESTS:
        m = meta(name)
        c = m["checks"]
        assert c["inertial_number_max"] < 2e-4, name
        assert c["ke_ratio_max"] < 0.1, (name, c)
        assert c["force_ratio_max"] < 0.2, (name, c)
        assert c["bond_force_at_creation"] < 0.01, (name, c)
        d = pd.read_csv(REF / f"{name}.csv")
        p = m["test"]["pressure"]
        if m["test"]["path"] == "biaxial":
            # The lateral stress is held (the servo's error, a few % at the bursts of failures).
            err = np.abs(d["sigma22"].to_numpy()[1:] / p - 1)
            assert np.max(err) < 0.05 and np.mean(err) < 0.01, (name, np.max(err), np.mean(err))
        else:
            assert np.max(np.abs(d["eps_v"])) < 1e-9


def test_half_the_rate_changes_the_curve_little():
    full = pd.read_csv(REF / "biaxial-p1.csv")
    half = pd.read_csv(REF / "rate-half-p1.csv")
    n = len(half)
    assert np.allclose(full["eps11"][:n], half["eps11"], rtol=2e-3)
    peak_full, peak_half = full["q"][:n].max(), half["q"].max()
    assert abs(peak_half / peak_full - 1) < RATE_PEAK, (peak_full, peak_half)
    rms = np.sqrt(np.mean((full["q"][:n].to_numpy() - half["q"].to_numpy()) ** 2)) / peak_full
    assert rms < RATE_RMS, rms


def test_dem_target_converts_stresses_and_names_what_is_missing(tmp_path):
    t = hbond.dem_target(REF / "biaxial-p1.csv", 1e5)
    d = pd.read_csv(REF / "biaxial-p1.csv")
    assert set(t) == {"eps11", "q", "eps_v", "p", "failure"}
    assert np.array_equal(t["q"], d["q"].to_numpy() * 1e5)
    assert np.array_equal(t["failure"], d["broken_fraction"].to_numpy())
    unbonded = hbond.dem_target(REF / "unbonded-p1.csv", 1e5, failure=False)
    assert "failure" not in unbonded
    d.drop(columns=["eps_v"]).to_csv(tmp_path / "no_ev.csv", index=False)
    with pytest.raises(hbond.HbondError, match=r"dem_target: no column `eps_v`; a DEM test needs `eps11`, `q`, "
                                               r"`eps_v`, `p`, `broken_fraction`"):
        hbond.dem_target(tmp_path / "no_ev.csv", 1e5)
    with pytest.raises(hbond.HbondError, match=r"dem_target: no column `broken_fraction`"):
        hbond.dem_target(d.drop(columns=["broken_fraction"]), 1e5)
    for bad in (0, -1e5, float("nan"), "1e5", True):
        with pytest.raises(hbond.HbondError, match=r"stress_scale: .* is not a positive number"):
            hbond.dem_target(d, bad)
    with pytest.raises(hbond.HbondError, match=r"dem_target: cannot read `.*missing.csv`"):
        hbond.dem_target(tmp_path / "missing.csv", 1e5)
    percent = d.assign(eps11=100 * d["eps11"])
    with pytest.raises(hbond.HbondError, match=r"dem_target: column `eps11` reaches 4\.0008: inconsistent units"):
        hbond.dem_target(percent, 1e5)


def test_a_dem_curve_left_in_dem_units_is_refused():
    raw = pd.read_csv(REF / "biaxial-p1.csv").rename(columns={"broken_fraction": "failure"})
    with pytest.raises(hbond.HbondError, match=r"target: its mean stress `p` at the first row is 0.99.* "
                                               r"pressure of 100000 Pa: inconsistent units"):
        hbond.calibrate(study.scene("biaxial-p1"), raw, {"fabric.opening_angle_deg": (40, 50)})


#: The rate check of docs/dem.md: the peak and the rms of q, biaxial-p1 at half the rate.
RATE_PEAK = 0.05
RATE_RMS = 0.08


def test_the_fit_on_one_test_reaches_the_error_docs_dem_md_states():
    cal = study.fit(["biaxial-p1"], study.PARAMS, quick=False)
    e = cal.errors[0]
    assert e["q_rms"] <= STATED["q_rms"], e
    assert abs(e["peak_q_error"]) <= STATED["peak_q_error"], e
    assert e["eps_v_rms"] <= STATED["eps_v_rms"], e
    assert e["failure_rms"] <= STATED["failure_rms"], e
    # The peak comes out low, not high: hbond misses the DEM's brittle spike.
    assert e["peak_q_error"] < 0
    # The uncertainty of every parameter is finite and below a tenth of it.
    for k, v in cal.params.items():
        assert 0 < cal.uncertainty[k] < 0.1 * v, (k, v, cal.uncertainty[k])


#: docs/dem.md, "One test fitted": the errors of the fit on biaxial-p1 (rounded up).
STATED = {"q_rms": 0.11, "peak_q_error": 0.34, "eps_v_rms": 0.07, "failure_rms": 0.08}
