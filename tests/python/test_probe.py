"""`hbond.Model.probe`: the response of a state in every direction of the
(11, 22) plane, and its normalised second-order work."""

import numpy as np
import pytest

import hbond

# Every parameter is written out, so the tests do not follow the default scene.
BONDED = dict(
    material={
        "radius": 1.0,
        "particle_stiffness": {"normal": 2.0e8, "tangential": 1.6e8},
        "friction_angle_deg": 30.0,
        "rotation_constraint": True,
        "bond": {
            "stiffness": {"normal": 2.0e8, "tangential": 1.6e8},
            "strength": {"compression": 5.0e5, "traction": 5.0e5, "shear": 6.0e5},
        },
    },
    fabric={"directions": 90, "opening_angle_deg": 47.0},
)
ISOTROPIC = {"type": "isotropic", "pressure": 1.0e5, "steps": 20}
COLUMNS = [
    "angle_deg",
    "de11",
    "de22",
    "de12",
    "ds11",
    "ds22",
    "ds12",
    "w2",
    "ok",
    "status",
    "failures",
    "incremental",
]


@pytest.fixture
def consolidated():
    m = hbond.Model(**BONDED)
    m.run_stage(ISOTROPIC)
    return m


def test_strain_probes_of_an_elastic_state_follow_the_tangent(consolidated):
    p = consolidated.probe(directions=36, size=1e-9)
    assert sorted(p) == sorted(COLUMNS)
    assert all(len(v) == 36 for v in p.values())
    assert p["ok"].dtype == np.bool_ and p["ok"].all()
    np.testing.assert_allclose(p["angle_deg"], np.arange(36) * 10.0)
    psi = np.radians(p["angle_deg"])
    np.testing.assert_allclose(p["de11"], 1e-9 * np.cos(psi), rtol=0, atol=1e-15)
    np.testing.assert_allclose(p["de22"], 1e-9 * np.sin(psi), rtol=0, atol=1e-15)
    assert (p["de12"] == 0).all()
    de = np.stack([p["de11"], p["de22"], p["de12"]])
    ds = np.stack([p["ds11"], p["ds22"], p["ds12"]])
    want = consolidated.tangent() @ de
    err = np.linalg.norm(ds - want, axis=0) / np.linalg.norm(want, axis=0)
    assert err.max() < 1e-8
    assert (p["w2"] > 0).all()
    # w2 is the cosine of the angle between the increments (shear counted twice).
    metric = np.array([1.0, 1.0, 2.0])[:, None]
    w2 = (ds * de * metric).sum(0) / np.sqrt((ds * ds * metric).sum(0) * (de * de * metric).sum(0))
    np.testing.assert_allclose(p["w2"], w2, rtol=0, atol=1e-12)


def test_stress_probes_hold_the_stress_increment(consolidated):
    p = consolidated.probe(directions=12, size=100.0, control="stress")
    psi = np.radians(p["angle_deg"])
    assert p["ok"].all()
    np.testing.assert_allclose(p["ds11"], 100.0 * np.cos(psi), rtol=0, atol=1e-6)
    np.testing.assert_allclose(p["ds22"], 100.0 * np.sin(psi), rtol=0, atol=1e-6)
    assert (p["w2"] > 0).all()


def test_probing_leaves_the_model_unchanged(consolidated):
    m = consolidated
    m.run_stage({"type": "biaxial", "lateral_stress": 1.0e5, "axial_strain": 0.012, "steps": 60})
    before = (m.strain.copy(), m.stress.copy(), m.tangent().copy(), m.cells())
    m.probe(directions=24, size=1e-3)
    m.probe(directions=24, size=1e5, control="stress")
    assert (m.strain == before[0]).all() and (m.stress == before[1]).all()
    assert (m.tangent() == before[2]).all()
    after = m.cells()
    for k, v in before[3].items():
        assert (np.asarray(after[k]) == np.asarray(v)).all(), k


def test_past_the_peak_some_stress_probes_cannot_be_held(consolidated):
    m = consolidated
    m.run_stage({"type": "biaxial", "lateral_stress": 1.0e5, "axial_strain": 0.016, "steps": 80})
    p = m.probe(directions=36, size=1e6, control="stress")
    lost = ~p["ok"]
    assert 0 < lost.sum() < 36
    assert (p["status"][lost] != "held").all()
    for k in COLUMNS[1:8]:
        assert (p[k][lost] == 0).all(), k
        assert np.isfinite(p[k]).all(), k


def test_stress_probes_default_to_a_fraction_of_the_mean_stress(consolidated):
    p = consolidated.probe(directions=4, control="stress")
    size = 1e-4 * 0.5 * (consolidated.stress[0] + consolidated.stress[1])
    assert p["ok"].all() and list(p["status"]) == ["held"] * 4
    np.testing.assert_allclose(p["ds11"][0], size, rtol=1e-6)
    np.testing.assert_allclose(p["ds22"][1], size, rtol=1e-6)
    np.testing.assert_allclose(consolidated.probe(directions=4)["de11"][0], 1e-5, rtol=1e-9)


def test_axial_unloading_past_the_peak_is_held_at_every_size(consolidated):
    m = consolidated
    m.run_stage({"type": "biaxial", "lateral_stress": 1.0e5, "axial_strain": 0.016, "steps": 80})
    per_pa = []
    for size in [10.0, 100.0, 1e3, 1e4]:
        p = m.probe(directions=2, size=size, control="stress")
        assert p["angle_deg"][1] == 180.0
        assert p["ok"][1] and p["status"][1] == "held", (size, p)
        assert p["incremental"][1] and p["failures"][1] == 0
        np.testing.assert_allclose(p["ds11"][1], -size, rtol=1e-6)
        per_pa.append(p["de11"][1] / size)
    assert per_pa[0] < 0
    np.testing.assert_allclose(per_pa, per_pa[0], rtol=1e-3)


@pytest.mark.parametrize(
    "kwargs, field",
    [
        ({"directions": 0}, "directions"),
        ({"size": -1e-5}, "size"),
        ({"size": float("nan")}, "size"),
        ({"control": "shear"}, "control"),
    ],
)
def test_bad_arguments_name_the_argument(consolidated, kwargs, field):
    with pytest.raises(hbond.HbondError, match=f"`{field}`"):
        consolidated.probe(**kwargs)
