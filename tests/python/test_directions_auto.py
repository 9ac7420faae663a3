"""`fabric.directions: "auto"` from Python (docs/theory.md §11.1): `hbond.run`
and `hbond.Scene` run the pilot and the run at the count it chose;
`Scene.choose_directions` gives the choice alone; `hbond.Model` chooses on the
`pilot` stages it is given and refuses `auto` without them; sweeps record each run's count; bad targets raise
`HbondError` naming the field, the value and the reason."""

import pickle
import warnings

import pytest

import hbond

PROPORTIONAL = {
    "fabric": {"directions": "auto"},
    "stages": [
        {"type": "isotropic", "pressure": 1.0e5, "steps": 20},
        {"type": "proportional", "lambda": -1.0, "axial_strain": 0.02, "steps": 100},
    ],
}


def with_fabric(**fabric):
    s = dict(PROPORTIONAL)
    s["fabric"] = fabric
    return s


def test_run_chooses_the_count_and_the_summary_says_why():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        r = hbond.run(PROPORTIONAL)
    c = r.summary["directions_choice"]
    n = c["directions"]
    assert n % 4 == 0 and n >= c["pilot_directions"] == 90
    assert c["target"] == 0.01 and c["run_estimate"] <= 0.01
    assert "pilot at 90 directions" in c["reason"]
    assert r.scene.to_dict()["fabric"]["directions"] == n
    # The run at that count, bit for bit.
    plain = hbond.run(with_fabric(directions=n))
    assert (r.history["q"] == plain.history["q"]).all()
    assert "directions_choice" not in plain.summary


def test_scene_keeps_auto_through_dict_yaml_and_pickle():
    s = hbond.Scene(with_fabric(directions="auto", error=0.02))
    d = s.to_dict()["fabric"]
    assert d["directions"] == "auto" and d["error"] == 0.02
    assert hbond.Scene(s.to_dict()) == s
    assert hbond.Scene(s.to_yaml()) == s
    assert pickle.loads(pickle.dumps(s)) == s
    assert "directions='auto'" in repr(s)
    c = s.choose_directions()
    assert c["target"] == 0.02 and c["directions"] >= 90
    assert hbond.run(s).summary["directions_choice"]["directions"] == c["directions"]
    assert hbond.Scene(with_fabric(directions=90)).choose_directions() is None


def test_model_chooses_its_count_on_the_pilot_path_it_is_given():
    # Without a path to pilot on, `auto` is refused, naming `pilot`.
    with pytest.raises(hbond.HbondError, match=r"`fabric.directions`: `auto` is invalid here: hbond.Model without `pilot="):
        hbond.Model(fabric={"directions": "auto"})
    with pytest.raises(hbond.HbondError, match="no loading path"):
        hbond.MaterialPoints(2, fabric={"directions": "auto"})
    # With the stages it will follow, the count is the one the scene's
    # pilot chooses, and the model then follows them as the run does.
    n = hbond.Scene(PROPORTIONAL).choose_directions()["directions"]
    m = hbond.Model(fabric={"directions": "auto"}, pilot=PROPORTIONAL["stages"])
    assert m.fabric["directions"] == n
    assert hbond.Model(fabric={"directions": n}).fabric["directions"] == n
    # Bad pilots are argument errors naming `pilot`.
    with pytest.raises(hbond.HbondError, match="`pilot`: the list is empty"):
        hbond.Model(fabric={"directions": "auto"}, pilot=[])
    with pytest.raises(hbond.HbondError, match="`pilot`: expected a list of stage dicts"):
        hbond.Model(fabric={"directions": "auto"}, pilot={"type": "isotropic"})
    with pytest.raises(hbond.HbondError, match="`pilot`: only with `fabric.directions: auto`"):
        hbond.Model(fabric={"directions": 90}, pilot=PROPORTIONAL["stages"])
    with pytest.raises(hbond.HbondError, match="stage"):
        hbond.Model(fabric={"directions": "auto"}, pilot=[{"type": "isotropic", "pressure": "high"}])


def test_a_sweep_records_the_count_of_each_run():
    df = hbond.sweep(PROPORTIONAL, {"material.bond.strength.shear": [3e5, 9e5]})
    assert "directions" in df.columns
    for shear, n in zip(df["material.bond.strength.shear"], df["directions"]):
        s = dict(PROPORTIONAL, material={"bond": {"strength": {"shear": shear}}})
        assert hbond.Scene(s).choose_directions()["directions"] == n


@pytest.mark.parametrize(
    "error, message",
    [
        (0, r"`fabric.error`: 0 is invalid: must be a number in \(0, 1\)"),
        (0.0, r"`fabric.error`: 0 is invalid"),
        (-0.1, r"-0.1 is invalid"),
        (1, r"`fabric.error`: 1 is invalid"),
        (2.5, r"2.5 is invalid"),
        (float("nan"), r"NaN is invalid"),
        (float("inf"), r"inf is invalid"),
        ("tiny", r"`tiny` is not a number"),
        ("0.01", r"`'0.01'` is not a number"),
        (None, r"`fabric.error`: needs a value"),
        ([0.01], r"a list is not a number"),
    ],
)
def test_bad_targets_name_the_field_the_value_and_the_reason(error, message):
    with pytest.raises(hbond.HbondError, match=message):
        hbond.Scene(with_fabric(directions="auto", error=error))


def test_a_target_with_a_count_is_refused():
    with pytest.raises(hbond.HbondError, match=r"`fabric.error`: 0.02 is the target error of `fabric.directions: auto`, but `fabric.directions` is 180"):
        hbond.Scene(with_fabric(directions=180, error=0.02))
    with pytest.raises(hbond.HbondError, match=r"left out \(so 360\)"):
        hbond.run(with_fabric(error=0.02))
    # A sweep that gives a count where the scene has `auto` and a target.
    with pytest.raises(hbond.HbondError, match=r"run 1 \(directions=180\).*fabric.error"):
        hbond.sweep(with_fabric(directions="auto", error=0.02), {"fabric.directions": ["auto", 180]})
