"""The material-point API: `hbond.Model`."""

import numpy as np
import pytest

import hbond

# An unbonded specimen whose biaxial path slides (up to 93 % of the cells)
# without any cell collapsing up to 0.8 % axial strain: the response is
# smooth enough for a plain Newton loop.
# Every parameter is written out, so the tests do not follow the default scene.
PARTICLES = {"radius": 1.0, "particle_stiffness": {"normal": 2.0e8, "tangential": 1.0e8}, "rotation_constraint": True}
SLIDING = dict(
    material=dict(PARTICLES, friction_angle_deg=20.0, bond=None),
    fabric={"directions": 90, "opening_angle_deg": 50.0},
)
BONDED = dict(
    material=dict(
        PARTICLES,
        friction_angle_deg=30.0,
        bond={
            "stiffness": {"normal": 2.0e8, "tangential": 1.0e8},
            "strength": {"compression": 5.0e5, "traction": 5.0e5, "shear": 6.0e5},
        },
    ),
    fabric={"directions": 90, "opening_angle_deg": 40.0},
)
ISOTROPIC = {"type": "isotropic", "pressure": 1.0e5, "steps": 20}


def newton_biaxial(model, lateral_stress, axial_strain, steps, tol=1e-10, max_iterations=10):
    """A biaxial stage by hand: strain-controlled e11, Newton on e22 holding s22
    (ramped from its current value as the built-in stage does), e12 = 0."""
    d11 = axial_strain / steps
    start = model.stress[1]
    rows = []
    for k in range(1, steps + 1):
        target = start + (lateral_stress - start) * k / steps
        d = model.tangent()
        x = (target - model.stress[1] - d[1, 0] * d11) / d[1, 1]  # predictor
        for _ in range(max_iterations):
            trial = model.copy()
            s = trial.strain_increment([d11, x, 0.0])
            r = s[1] - target
            if abs(r) <= tol * abs(target):
                break
            x -= r / trial.tangent()[1, 1]
        else:
            pytest.fail(f"Newton on tangent() did not converge at step {k}: residual {r} Pa")
        model = trial
        rows.append(np.concatenate([model.strain, model.stress]))
    return np.array(rows)


@pytest.mark.parametrize(
    "kind, params, axial_strain, steps",
    [
        ("bonded, elastic", BONDED, 0.002, 20),
        ("unbonded, sliding", SLIDING, 0.008, 40),
    ],
)
def test_newton_on_tangent_matches_builtin_biaxial(kind, params, axial_strain, steps):
    model = hbond.Model(**params)
    model.run_stage(ISOTROPIC)
    reference = model.copy()
    h = reference.run_stage(
        {"type": "biaxial", "lateral_stress": 1.0e5, "axial_strain": axial_strain, "steps": steps}
    )
    assert list(h["step"]) == list(range(1, steps + 1))
    if kind.endswith("sliding"):
        assert h["sliding_fraction"].max() > 0.5 and h["active_fraction"].min() == 1.0
    else:
        assert h["sliding_fraction"].max() == 0.0 and h["bond_failure_ratio"].max() == 0.0
    by_hand = newton_biaxial(model, 1.0e5, axial_strain, steps)
    builtin = np.stack([h[c] for c in ["eps11", "eps22", "eps12", "sig11", "sig22", "sig12"]], axis=1)
    strain_scale = np.abs(builtin[:, :3]).max()
    stress_scale = np.abs(builtin[:, 3:]).max()
    np.testing.assert_allclose(by_hand[:, :3], builtin[:, :3], rtol=1e-6, atol=1e-6 * strain_scale)
    np.testing.assert_allclose(by_hand[:, 3:], builtin[:, 3:], rtol=1e-6, atol=1e-6 * stress_scale)
    np.testing.assert_allclose(reference.stress, by_hand[-1, 3:], rtol=1e-6, atol=1e-6 * stress_scale)


def test_tangent_matches_finite_differences_elastic():
    model = hbond.Model(**BONDED)
    model.run_stage(ISOTROPIC)
    assert set(model.cells()["contact1"]) == {"bonded"}
    t = model.tangent()
    assert t.shape == (3, 3) and t.dtype == np.float64
    h = 1e-7
    fd = np.empty((3, 3))
    for j in range(3):
        e = np.zeros(3)
        e[j] = h
        fd[:, j] = (model.copy().strain_increment(e) - model.copy().strain_increment(-e)) / (2 * h)
    np.testing.assert_allclose(fd, t, rtol=0, atol=1e-5 * np.abs(t).max())
    # The probes were made on copies: the model did not move.
    assert model.strain.tolist() == model.copy().strain.tolist()


def test_tangent_matches_finite_differences_sliding():
    model = hbond.Model(**SLIDING)
    model.run_stage(ISOTROPIC)
    model.run_stage({"type": "biaxial", "lateral_stress": 1.0e5, "axial_strain": 0.006, "steps": 30})
    before = model.cells()
    assert (before["contact1"] == "sliding").sum() > 45
    t = model.tangent()
    s0 = model.stress
    # The tangent is the one of the current branch (sliding contacts keep
    # sliding): probe along three independent loading directions, each of
    # which keeps every contact in its state, and recover the full matrix.
    directions = np.array([[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [1.0, -0.3, 0.05]]).T
    h = 1e-7
    responses = np.empty((3, 3))
    for k in range(3):
        probe = model.copy()
        responses[:, k] = (probe.strain_increment(h * directions[:, k]) - s0) / h
        assert list(probe.cells()["contact1"]) == list(before["contact1"]), "the probe left the branch"
    fd = responses @ np.linalg.inv(directions)
    np.testing.assert_allclose(fd, t, rtol=0, atol=1e-5 * np.abs(t).max())


def test_model_defaults_are_the_default_scene():
    m = hbond.Model()
    d = hbond.default_scene().to_dict()
    assert m.material == d["material"] and m.fabric == d["fabric"] and m.numerics == d["numerics"]
    assert m.stress.tolist() == [0.0, 0.0, 0.0] and m.strain.tolist() == [0.0, 0.0, 0.0]


def test_strain_increment_returns_the_stress_and_copy_is_independent():
    m = hbond.Model(fabric={"directions": 90})
    s = m.strain_increment(np.array([1e-4, 1e-4, 0.0]))
    assert isinstance(s, np.ndarray) and s.shape == (3,)
    assert s.tolist() == m.stress.tolist() and s[0] > 0
    c = m.copy()
    c.strain_increment([1e-4, 0.0, 0.0])
    assert m.strain.tolist() == [1e-4, 1e-4, 0.0]
    assert c.strain[0] == pytest.approx(2e-4)


def test_cells_per_orientation():
    m = hbond.Model(fabric={"directions": 90})
    m.run_stage(ISOTROPIC)
    c = m.cells()
    for key in ["orientation_deg", "d1", "d2", "alpha_deg", "fn1", "ft1", "fn2", "contact1", "contact2", "collapsed"]:
        assert len(c[key]) == 90, key
    assert c["orientation_deg"][1] == pytest.approx(2.0)
    assert c["collapsed"].dtype == bool and not c["collapsed"].any()
    assert set(c["contact1"]) == {"bonded"} and all(f is None for f in c["failed1"])


def test_cells_list_every_replica_with_its_drawn_bonds():
    """`Model.cells()` lists every cell, each replica included, with the
    drawn strengths (docs/theory.md §13)."""
    bond = dict(BONDED["material"]["bond"])
    bond["strength"] = {
        "compression": {"distribution": "weibull", "scale": 5.0e5, "modulus": 5.0},
        "traction": {"distribution": "lognormal", "mean": 5.0e5, "cov": 0.3},
        "shear": 6.0e5,
    }
    bond["fraction"] = 0.5
    bond["seed"] = 3
    material = dict(BONDED["material"], bond=bond)
    m = hbond.Model(material=material, fabric={"directions": 30, "cells_per_direction": 4})
    m.run_stage(ISOTROPIC)
    c = m.cells()
    assert len(c["replica"]) == 120
    assert sorted(set(c["replica"].tolist())) == [0, 1, 2, 3]
    assert c["bonded1"].dtype == bool and 0 < c["bonded1"].sum() < 120
    missing = ~c["bonded1"]
    assert (c["rnc1"][missing] == 0).all() and (c["rs1"][missing] == 0).all()
    present = c["bonded1"]
    assert (c["rs1"][present] == 6.0e5).all()
    # Mirror images (θ and 180° − θ) draw alike (docs/theory.md §13.3); the
    # orientations 0 … 15 of 30 each draw their own.
    half = present & (c["orientation_index"] <= 15)
    assert len(set(c["rnc1"][half].tolist())) == half.sum(), "drawn per cell"
    mirror = c["orientation_index"] == 29
    assert (c["rnc1"][mirror] == c["rnc1"][c["orientation_index"] == 1]).all()
    assert all(s == "broken" for s in np.asarray(c["contact1"])[missing])
    # Another seed draws other bonds; the same seed the same ones.
    again = hbond.Model(material=material, fabric={"directions": 30, "cells_per_direction": 4})
    assert again.cells()["rnc1"].tobytes() == hbond.Model(material=material, fabric={"directions": 30, "cells_per_direction": 4}).cells()["rnc1"].tobytes()
    bond2 = dict(bond, seed=4)
    other = hbond.Model(material=dict(material, bond=bond2), fabric={"directions": 30, "cells_per_direction": 4})
    assert other.cells()["rnc1"].tobytes() != again.cells()["rnc1"].tobytes()


def test_one_set_of_defaults_at_every_entry_point():
    """A key left out takes the paper's default, whichever entry point
    parses it: Model(), Model with a partial section, Scene, run."""
    full = hbond.Model()
    partial = hbond.Model(fabric={"directions": 90}, material={"radius": 1.0})
    assert partial.fabric == dict(full.fabric, directions=90)
    assert partial.fabric["opening_angle_deg"] == 45.0
    assert partial.material == full.material
    assert partial.material["particle_stiffness"]["tangential"] == 2.4e8
    assert partial.material["bond"]["stiffness"]["tangential"] == 2.4e8
    scene = hbond.Scene({"stages": [ISOTROPIC]}).to_dict()
    assert scene["material"] == full.material and scene["fabric"] == full.fabric
    assert hbond.default_scene().to_dict()["material"] == full.material
    # Unbonded is said explicitly.
    assert hbond.Model(material={"bond": None}).material["bond"] is None


def test_a_model_shared_by_threads_serialises_its_calls():
    """Reading a model while another thread drives it waits for the lock:
    no `RuntimeError: Already borrowed`, and the results are those of the
    calls run one after the other."""
    import threading

    m = hbond.Model(fabric={"directions": 90})
    m.run_stage(ISOTROPIC)
    errors, reads = [], []

    def drive():
        try:
            m.run_stage({"type": "biaxial", "lateral_stress": 1e5, "axial_strain": 0.01, "steps": 200})
        except Exception as e:  # noqa: BLE001 - collected and asserted below
            errors.append(e)

    def read():
        try:
            for _ in range(200):
                reads.append(m.stress.copy())
        except Exception as e:  # noqa: BLE001
            errors.append(e)

    threads = [threading.Thread(target=drive), threading.Thread(target=read)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors, errors
    assert len(reads) == 200
    serial = hbond.Model(fabric={"directions": 90})
    serial.run_stage(ISOTROPIC)
    serial.run_stage({"type": "biaxial", "lateral_stress": 1e5, "axial_strain": 0.01, "steps": 200})
    assert np.array_equal(m.stress, serial.stress)


def test_one_stiffness_given_keeps_the_other_default():
    # A key left out at any level takes its default: here one of the two
    # stiffnesses of the particles and of the bond.
    m = hbond.Model(material={"particle_stiffness": {"normal": 3.0e8}, "bond": {"stiffness": {"tangential": 1.0e8}}},
                    fabric={"directions": 30})
    assert m.material["particle_stiffness"] == {"normal": 3.0e8, "tangential": 2.4e8}
    assert m.material["bond"]["stiffness"] == {"normal": 2.0e8, "tangential": 1.0e8}
    s = hbond.Scene({"material": {"particle_stiffness": {"tangential": 3.0e8}},
                     "stages": [{"type": "isotropic", "pressure": 1e5, "steps": 5}]})
    assert s.to_dict()["material"]["particle_stiffness"] == {"normal": 2.0e8, "tangential": 3.0e8}
    mp = hbond.MaterialPoints(2, material={"bond": {"stiffness": {"normal": 3.0e8}}}, fabric={"directions": 30})
    assert mp.material["bond"]["stiffness"] == {"normal": 3.0e8, "tangential": 2.4e8}
