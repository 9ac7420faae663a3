"""`hbond.calibrate` on several tests at once: the joint form, weights, the
uncertainty of the parameters, and its bad input.

The single form is tested in test_sweep.py and test_distributed.py.
"""

import copy

import numpy as np
import pytest

import hbond

pd = pytest.importorskip("pandas", reason="hbond.calibrate returns DataFrames: pip install hbond[distributed]")
pytest.importorskip("scipy", reason="hbond.calibrate needs scipy: pip install hbond[distributed]")

#: The parameters hidden in the targets, and the bounds of the search.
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


def at_pressure(pressure, directions=90, steps=100, strain=0.03):
    """The default scene, consolidated to ``pressure`` and sheared at that lateral stress."""
    s = copy.deepcopy(hbond.default_scene().to_dict())
    s["fabric"]["directions"] = directions
    s["stages"][0].update(steps=20, pressure=pressure)
    s["stages"][1].update(steps=steps, axial_strain=strain, lateral_stress=pressure)
    s["output"].pop("dir", None)
    return s


def hidden(scene, truth=TRUTH):
    """The curve of ``scene`` with ``truth`` set: a target with q, eps_v, failure and p."""
    df = hbond.sweep(scene, {k: [v] for k, v in truth.items()}, keep="result")
    h = df["result"][0].history
    mine = h["stage"] == "shear"
    i0 = int(np.flatnonzero(mine)[0])
    return {
        "eps11": h["eps11_stage"][mine],
        "q": h["q"][mine],
        "eps_v": h["eps_v"][mine] - h["eps_v"][i0 - 1],
        "failure": h["bond_failure_ratio"][mine],
        "p": h["p"][mine],
    }


def test_joint_calibration_recovers_hbond_s_own_parameters_at_two_pressures():
    scenes = [at_pressure(1e5), at_pressure(2e5)]
    tests = [(s, hidden(s)) for s in scenes]
    assert np.max(tests[1][1]["q"]) > 1.1 * np.max(tests[0][1]["q"]), "the pressures differ in strength"
    cal = hbond.calibrate(tests, params=BOUNDS, x0={"fabric.opening_angle_deg": 45.0})
    err = {k: abs(cal.params[k] / v - 1) for k, v in TRUTH.items()}
    assert max(err.values()) < 0.005, err
    assert cal.success, cal.message
    # The failure fraction moves in steps of one cell's bonds, so the fit
    # stops within a step or two of it.
    assert cal.objective < 1e-4
    assert len(cal.curves) == 2 and len(cal.results) == 2 and len(cal.errors) == 2
    assert cal.curve is cal.curves[0] and cal.result is cal.results[0]
    for (_, t), c, e in zip(tests, cal.curves, cal.errors):
        assert list(c.columns) == ["eps11", "q", "eps_v", "failure", "q_fit", "eps_v_fit", "failure_fit"]
        assert e["failure_rms"] < 0.01
        assert e["q_rms"] < 0.01 and abs(e["peak_q_error"]) < 5e-3 and e["peak_eps11_error"] == 0.0
    # Each run of the joint fit ran both tests.
    assert cal.runs % 2 == 0
    # The curves pin every parameter down to a small fraction of its value.
    for k, v in TRUTH.items():
        assert 0 < cal.uncertainty[k] < 0.01 * v, cal.uncertainty


def test_the_uncertainty_brackets_the_truth_on_a_noisy_target():
    s = at_pressure(1e5)
    t = hidden(s)
    rng = np.random.default_rng(7)
    t["q"] = t["q"] * (1 + 0.01 * rng.standard_normal(t["q"].size))
    params = {k: BOUNDS[k] for k in ("fabric.opening_angle_deg", "material.particle_stiffness.normal")}
    cal = hbond.calibrate([(s, t)], params=params, weights={"failure": 0.0})
    for k in params:
        sigma = cal.uncertainty[k]
        assert 0 < sigma < 0.05 * TRUTH[k], (k, sigma)
        assert abs(cal.params[k] - TRUTH[k]) < 4 * sigma, (k, cal.params[k], sigma)
    c = cal.correlation
    assert c.shape == (2, 2) and np.allclose(np.diag(c), 1.0) and abs(c[0, 1]) <= 1.0


def test_the_single_form_and_a_joint_form_of_one_test_agree():
    s = at_pressure(1e5)
    t = {k: v for k, v in hidden(s).items() if k in ("eps11", "q", "eps_v")}
    params = {"fabric.opening_angle_deg": (42.0, 52.0)}
    one = hbond.calibrate(s, t, params)
    joint = hbond.calibrate([(s, t)], params=params)
    # Positionally, the bounds may follow the list of tests.
    positional = hbond.calibrate([(s, t)], params)
    assert one.params == joint.params == positional.params
    assert one.objective == joint.objective
    assert abs(one.params["fabric.opening_angle_deg"] - 47.0) < 1e-3


def test_weights_choose_what_is_fitted():
    s = at_pressure(1e5)
    t = hidden(s)
    # A target whose eps_v is wrong: with eps_v weighted out the fit ignores it.
    t_bad = dict(t, eps_v=t["eps_v"] + 0.01)
    params = {"fabric.opening_angle_deg": (42.0, 52.0)}
    blind = hbond.calibrate([(s, t_bad)], params=params, weights={"eps_v": 0.0})
    assert abs(blind.params["fabric.opening_angle_deg"] - 47.0) < 1e-3
    seeing = hbond.calibrate([(s, t_bad)], params=params)
    assert abs(seeing.params["fabric.opening_angle_deg"] - 47.0) > 1e-2
    assert seeing.errors[0]["eps_v_rms"] > 0.1


def test_bad_joint_input_is_an_hbond_error_naming_it():
    s = at_pressure(1e5, directions=30, steps=20)
    t = {"eps11": [0.0, 0.001, 0.002], "q": [0.0, 1e5, 2e5]}
    b = {"fabric.opening_angle_deg": (40, 50)}
    with pytest.raises(hbond.HbondError, match=r"tests: empty"):
        hbond.calibrate([], params=b)
    with pytest.raises(hbond.HbondError, match=r"tests\[1\]: has 3 items; each test is a \(scene, target\) pair"):
        hbond.calibrate([(s, t), (s, t, t)], params=b)
    with pytest.raises(hbond.HbondError, match=r"tests\[0\]: has 1 items"):
        hbond.calibrate([(s,)], params=b)
    with pytest.raises(hbond.HbondError, match=r"tests: a list of 2 scenes and a list of 1 targets; give one list of "
                                               r"\(scene, target\) pairs.*: the lists differ in length"):
        hbond.calibrate([s, s], [t], b)
    with pytest.raises(hbond.HbondError, match=r"tests: a list of 2 scenes and a list of 2 targets"):
        hbond.calibrate([s, s], [t, t], b)
    with pytest.raises(hbond.HbondError, match=r"target: give the targets inside `tests`"):
        hbond.calibrate([(s, t)], t, b)
    with pytest.raises(hbond.HbondError, match=r"weights: 1 dicts of weights for 2 tests"):
        hbond.calibrate([(s, t), (s, t)], params=b, weights=[{"q": 1}])
    with pytest.raises(hbond.HbondError, match=r"weights\[0\]: `tau` is not one of q, eps_v, failure"):
        hbond.calibrate([(s, t)], params=b, weights={"tau": 1})
    with pytest.raises(hbond.HbondError, match=r"weights\[0\]: `q` = -1 must be a finite number >= 0"):
        hbond.calibrate([(s, t)], params=b, weights={"q": -1})
    with pytest.raises(hbond.HbondError, match=r"every weight .* is 0"):
        hbond.calibrate([(s, t)], params=b, weights={"q": 0})
    with pytest.raises(hbond.HbondError, match=r"tests\[1\] target: no column `q`"):
        hbond.calibrate([(s, t), (s, {"eps11": [0, 1e-3]})], params=b)
    with pytest.raises(hbond.HbondError, match=r"tests\[0\] target: column `eps_v` has 2 rows, `eps11` has 3"):
        hbond.calibrate([(s, dict(t, eps_v=[0.0, 1e-4]))], params=b)


def test_bad_joint_input_is_an_invalid_input_with_its_field():
    s = at_pressure(1e5, directions=30, steps=20)
    t = {"eps11": [0.0, 0.001, 0.002], "q": [0.0, 1e5, 2e5]}
    b = {"fabric.opening_angle_deg": (40, 50)}
    cases = [
        (lambda: hbond.calibrate([(s, t)], params=b, weights={"tau": 1}), "weights[0]"),
        (lambda: hbond.calibrate([(s, t), (s, {"eps11": [0, 1e-3]})], params=b), "tests[1].target"),
        (lambda: hbond.calibrate(s, {"eps11": [0, 1e-3]}, b), "target"),
        (lambda: hbond.calibrate([(s, t)], params={"fabric.opening_angle_deg": (50, 40)}), "fabric.opening_angle_deg"),
        (lambda: hbond.calibrate([], params=b), "tests"),
        (lambda: hbond.dem_target({"eps11": [0.0]}, 1e5), "data"),
        (lambda: hbond.dem_target({"eps11": [0.0]}, -1.0), "stress_scale"),
    ]
    for call, field in cases:
        with pytest.raises(hbond.InvalidInput) as e:
            call()
        assert isinstance(e.value, hbond.HbondError) and e.value.field == field, (field, e.value)


def test_targets_in_other_units_are_refused_naming_both_figures():
    s = at_pressure(1e5, directions=30, steps=20)
    b = {"fabric.opening_angle_deg": (40, 50)}
    # Stresses in DEM units (a pressure of 1, not 1e5 Pa).
    dem_units = {"eps11": [0.0, 0.001, 0.002], "q": [0.0, 1.0, 2.0], "p": [1.0, 1.3, 1.6]}
    with pytest.raises(hbond.HbondError, match=r"target: its mean stress `p` at the first row is 1 "
                                               r"while the scene starts its last stage at a pressure of 100000 Pa: "
                                               r"inconsistent units"):
        hbond.calibrate(s, dem_units, b)
    # Without p the deviator gives it away.
    with pytest.raises(hbond.HbondError, match=r"tests\[0\] target: a tenth of its largest \|q\| is 0.2 .* inconsistent units"):
        hbond.calibrate([(s, {k: dem_units[k] for k in ("eps11", "q")})], params=b)
    # In kPa.
    with pytest.raises(hbond.HbondError, match=r"is 100 while .* 100000 Pa: inconsistent units"):
        hbond.calibrate(s, dict(dem_units, p=[100.0, 130.0, 160.0]), b)
    # Strains in percent.
    with pytest.raises(hbond.HbondError, match=r"column `eps11` reaches 2: inconsistent units; strains are fractions"):
        hbond.calibrate(s, {"eps11": [0.0, 1.0, 2.0], "q": [0.0, 1e5, 2e5]}, b)
    with pytest.raises(hbond.HbondError, match=r"column `failure` leaves \[0, 1\]"):
        hbond.calibrate(s, {"eps11": [0.0, 0.001], "q": [0.0, 1e5], "failure": [0.0, 12.0]}, b)


def test_the_joint_fit_runs_on_a_dask_client_with_the_same_result():
    distributed = pytest.importorskip("distributed", reason="the Dask path needs pip install hbond[distributed]")
    scenes = [at_pressure(1e5), at_pressure(2e5)]
    tests = [(s, hidden(s)) for s in scenes]
    params = {"fabric.opening_angle_deg": (42.0, 52.0)}
    local = hbond.calibrate(tests, params=params)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster, distributed.Client(cluster) as client:
        remote = hbond.calibrate(tests, params=params, client=client)
    assert remote.params == local.params and remote.objective == local.objective
    assert remote.runs == local.runs


def test_an_isochoric_target_is_not_fitted_over_its_rounding():
    # lambda = -1: eps_v is 0 to rounding in the target and in every run.
    s = at_pressure(1e5)
    s["stages"][1] = {"name": "shear", "type": "proportional", "lambda": -1.0, "axial_strain": 0.02, "steps": 100}
    t = hidden(s)
    assert np.max(np.abs(t["eps_v"])) < 1e-9
    params = {"fabric.opening_angle_deg": (42.0, 52.0)}
    cal = hbond.calibrate([(s, t)], params=params, x0={"fabric.opening_angle_deg": 45.0})
    assert abs(cal.params["fabric.opening_angle_deg"] - 47.0) < 1e-3
    assert cal.errors[0]["eps_v_rms"] < 1e-4, cal.errors
