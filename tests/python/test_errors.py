"""Bad input raises `hbond.HbondError` (a ValueError) naming the field; its
subclasses `hbond.InvalidInput` and `hbond.PointFailure` say which kind."""

import math

import numpy as np
import pytest

import hbond


def stages():
    return [{"type": "isotropic", "pressure": 1e5, "steps": 2}]


@pytest.mark.parametrize(
    "scene, field, words",
    [
        ({"fabrik": {"directions": 90}, "stages": stages()}, "fabrik", ["unknown key", "did you mean `fabric`"]),
        ({"material": {"particle_stiffness": {"normal": -2e8, "tangential": 1e8}}, "stages": stages()},
         "material.particle_stiffness.normal", ["must be > 0"]),
        ({"material": {"radius": math.nan}, "stages": stages()}, "material.radius", ["NaN", "finite"]),
        ({"fabric": {"directions": "many"}, "stages": stages()}, "fabric.directions", ["invalid type"]),
        ({"stages": [{"type": "biaxial", "steps": 10, "lateral_stress": 1e5}]}, "stages[0]", ["axial_strain"]),
    ],
    ids=["unknown key", "negative stiffness", "NaN", "wrong type", "missing key"],
)
def test_bad_scene_names_the_field(scene, field, words):
    with pytest.raises(hbond.HbondError) as info:
        hbond.run(scene)
    msg = str(info.value)
    assert f"`{field}`" in msg, msg
    for w in words:
        assert w in msg, msg
    assert isinstance(info.value, ValueError)
    assert info.value.result is None


def test_yaml_errors_have_the_cli_message_with_line():
    with pytest.raises(hbond.HbondError, match=r"`fabric(\.directionz)?` \(line 1, column \d+\):.*`directionz`"):
        hbond.Scene("fabric: {directionz: 90}\nstages: []\n")


def test_missing_file_is_named(tmp_path):
    with pytest.raises(hbond.HbondError, match="nope.yaml"):
        hbond.run(str(tmp_path / "nope.yaml"))


def test_wrong_python_type_is_named():
    with pytest.raises(hbond.HbondError, match=r"`material.radius`.*Python object"):
        hbond.Scene({"material": {"radius": object()}, "stages": stages()})
    with pytest.raises(hbond.HbondError, match="not a scene"):
        hbond.run(42)


@pytest.mark.parametrize(
    "kwargs, field",
    [
        ({"material": {"bond": {"stiffness": {"normal": -1.0, "tangential": 1e8}, "strength": {}}}},
         "material.bond.stiffness.normal"),
        ({"fabric": {"opening_angle_deg": math.nan}}, "fabric.opening_angle_deg"),
        ({"numerics": {"threads": "two"}}, "numerics.threads"),
        ({"fabric": {"direction": 90}}, "fabric(\\.direction)?"),
    ],
)
def test_bad_model_arguments_name_the_field(kwargs, field):
    with pytest.raises(hbond.HbondError, match=f"`{field}`"):
        hbond.Model(**kwargs)


def test_bad_model_calls():
    m = hbond.Model(fabric={"directions": 90})
    with pytest.raises(hbond.HbondError, match="strain_increment"):
        m.strain_increment([1e-4, 0.0])
    with pytest.raises(hbond.HbondError, match=r"strain_increment\[1\].*finite"):
        m.strain_increment([1e-4, math.nan, 0.0])
    with pytest.raises(hbond.HbondError, match=r"`stage(\.steps)?`.*-3"):
        m.run_stage({"type": "isotropic", "pressure": 1e5, "steps": -3})
    with pytest.raises(hbond.HbondError, match=r"`stage(\.type)?`.*unknown value `triaxial`"):
        m.run_stage({"type": "triaxial", "steps": 3})
    assert m.strain.tolist() == [0.0, 0.0, 0.0]


def test_stage_that_cannot_be_held_keeps_the_partial_result():
    # Isotropic traction beyond what the bonds carry.
    scene = {
        "fabric": {"directions": 90},
        "stages": [{"name": "pull", "type": "isotropic", "pressure": -1e6, "steps": 20}],
    }
    with pytest.raises(hbond.HbondError, match="stage `pull` stopped") as info:
        hbond.run(scene)
    r = info.value.result
    assert isinstance(r, hbond.Result)
    assert r.summary["status"] == "failed" and r.summary["message"] == str(info.value)
    assert r.history["step"][0] == 0 and len(r.history["step"]) > 1
    assert r.history["sig11"][-1] < 0


def test_issue26_15_a_directory_as_a_scene_says_so(tmp_path):
    # Not "(no such file)": the directory exists; its scene file is named.
    for source in (str(tmp_path), tmp_path):
        with pytest.raises(hbond.HbondError) as e:
            hbond.Scene(source)
        msg = str(e.value)
        assert "is a directory" in msg and "scene.yaml" in msg and "no such file" not in msg


# The kinds of error, by type: `hbond.InvalidInput` names the field, and
# `hbond.PointFailure` the point and the factor on its step.


@pytest.mark.parametrize(
    "scene, field",
    [
        ({"material": {"particle_stiffness": {"normal": -2e8, "tangential": 1e8}}, "stages": stages()},
         "material.particle_stiffness.normal"),
        ({"fabric": {"directions": 1}, "stages": stages()}, "fabric.directions"),
        ({"stages": [{"type": "isotropic", "pressure": 1e5, "steps": 0}]}, "stages[0].steps"),
        ({"fabrik": {"directions": 90}, "stages": stages()}, "fabrik"),
    ],
    ids=["a parameter", "a count", "a stage", "an unknown key"],
)
def test_invalid_input_carries_the_field(scene, field):
    with pytest.raises(hbond.InvalidInput) as info:
        hbond.run(scene)
    e = info.value
    assert isinstance(e, hbond.HbondError) and isinstance(e, ValueError)
    assert not isinstance(e, hbond.PointFailure)
    assert e.field == field, str(e)
    assert f"`{field}`" in str(e)
    assert e.result is None


def test_a_scene_argument_that_is_no_scene_is_invalid_input(tmp_path):
    # A directory, a missing file, a value of another type, an unknown
    # built-in scene: each names the argument it came in.
    cases = [(lambda: hbond.Scene(str(tmp_path)), "scene", "is a directory"),
             (lambda: hbond.Scene(str(tmp_path / "missing.yaml")), "scene", "missing.yaml"),
             (lambda: hbond.Scene(42), "scene", "a Python int is not a scene"),
             (lambda: hbond.Scene.builtin("paper-biaxial-bonde"), "name", "did you mean `paper-biaxial-bonded`")]
    for make, field, says in cases:
        with pytest.raises(hbond.InvalidInput) as info:
            make()
        assert info.value.field == field, str(info.value)
        assert says in str(info.value)


def test_a_sweep_axis_that_is_malformed_is_invalid_input():
    with pytest.raises(hbond.InvalidInput) as info:
        hbond.sweep("paper-biaxial-bonded", {"material.bond": [{"a": 1}]})
    assert info.value.field == "material.bond"
    assert "a mapping is not a sweep value" in str(info.value)


def test_invalid_model_and_point_arguments_are_invalid_input():
    with pytest.raises(hbond.InvalidInput) as info:
        hbond.Model(fabric={"opening_angle_deg": math.nan})
    assert info.value.field == "fabric.opening_angle_deg"
    with pytest.raises(hbond.InvalidInput) as info:
        hbond.MaterialPoints(0)
    assert info.value.field == "n"
    mp = hbond.MaterialPoints(3, fabric={"directions": 12})
    with pytest.raises(hbond.InvalidInput) as info:
        mp.integrate(np.zeros((2, 3)))
    assert info.value.field == "de" and "got shape (2, 3)" in str(info.value)
    with pytest.raises(hbond.InvalidInput) as info:
        mp.strength_factor = np.array([1.0, -1.0, 1.0])
    assert info.value.field == "strength_factor[1]", str(info.value)


def test_a_point_that_fails_raises_point_failure_with_its_point_and_factor():
    mp = hbond.MaterialPoints(4, fabric={"directions": 12}, pressure=1e5, steps=5)
    before = mp.stress.copy()
    de = np.tile([1e-4, -2e-5, 0.0], (4, 1))
    de[2, 0] = 0.7
    with pytest.raises(hbond.PointFailure) as info:
        mp.integrate(de)
    e = info.value
    assert isinstance(e, hbond.HbondError) and not isinstance(e, hbond.InvalidInput)
    assert e.point == 2
    assert e.step_factor == pytest.approx(0.45 / 0.7)
    assert str(e).startswith("material point 2:")
    # Nothing is corrupted: the committed state is the one before, and the
    # step cut by the proposed factor goes through.
    np.testing.assert_array_equal(mp.stress, before)
    mp.integrate(e.step_factor * de)
    mp.update()


def test_a_non_finite_increment_is_invalid_input_not_a_point_failure():
    # No cut of the step makes a NaN finite: an argument error naming the
    # component, which a step-cutting loop that catches PointFailure passes on.
    mp = hbond.MaterialPoints(3, fabric={"directions": 12})
    de = np.zeros((3, 3))
    de[1, 2] = math.nan
    with pytest.raises(hbond.InvalidInput) as info:
        mp.integrate(de)
    e = info.value
    assert not isinstance(e, hbond.PointFailure)
    assert e.field == "de[1, 2]"
    assert (e.point, e.step_factor) == (1, None)
    assert "invalid value for `de[1, 2]`: NaN" in str(e)


def test_a_stage_that_cannot_be_held_is_neither_invalid_input_nor_point_failure():
    scene = {
        "fabric": {"directions": 90},
        "stages": [{"name": "pull", "type": "isotropic", "pressure": -1e6, "steps": 20}],
    }
    with pytest.raises(hbond.HbondError) as info:
        hbond.run(scene)
    e = info.value
    assert type(e) is hbond.HbondError, type(e)
    assert "stage `pull` stopped" in str(e) and e.result is not None
