"""hbond.MaterialPoints: batched material points for a finite-element code
(the MGIS contract), and pickling of Model and MaterialPoints."""

import copy
import pickle

import numpy as np
import pytest

import hbond

FABRIC = {"directions": 30}


def points(n=4, **kw):
    kw.setdefault("fabric", FABRIC)
    return hbond.MaterialPoints(n, **kw)


def increments(n, scale=1.0):
    return np.array([[1e-4 * scale * (1 + 0.1 * i), -2e-5 * scale, 1e-5 * scale * i] for i in range(n)])


def test_shapes_and_the_tangent():
    mp = points(5, pressure=1e5, steps=10)
    assert len(mp) == 5
    assert mp.stress.shape == (5, 3) and mp.strain.shape == (5, 3)
    assert mp.failure_ratio.shape == (5,) and mp.active_fraction.shape == (5,) and mp.volume.shape == (5,)
    np.testing.assert_allclose(mp.stress[:, :2], 1e5, rtol=1e-6)
    stress, d = mp.integrate(increments(5))
    assert stress.shape == (5, 3) and stress.dtype == np.float64
    assert d.shape == (5, 3, 3)
    s2, none = mp.integrate(increments(5), tangent=False)
    assert none is None
    assert np.array_equal(stress, s2)
    # The consistent tangent: centred differences of integrate from s0.
    de, h = increments(5), 1e-8
    for j in range(3):
        dp, dm = de.copy(), de.copy()
        dp[:, j] += h
        dm[:, j] -= h
        fd = (mp.integrate(dp, tangent=False)[0] - mp.integrate(dm, tangent=False)[0]) / (2 * h)
        np.testing.assert_allclose(d[:, :, j], fd, rtol=1e-5, atol=1e-5 * np.abs(d).max())


def test_read_only_state_arrays():
    mp = points()
    for name in ["stress", "strain", "failure_ratio", "active_fraction", "volume"]:
        a = getattr(mp, name)
        with pytest.raises(ValueError):
            a[0] = 1.0


def test_update_and_revert():
    mp = points(3, pressure=1e5, steps=10)
    s0, e0 = mp.stress.copy(), mp.strain.copy()
    first, _ = mp.integrate(increments(3))
    mp.integrate(increments(3, scale=5.0))
    mp.revert()
    assert np.array_equal(mp.stress, s0) and np.array_equal(mp.strain, e0)
    with pytest.raises(hbond.HbondError, match="nothing to update"):
        mp.update()
    again, _ = mp.integrate(increments(3))
    assert np.array_equal(first, again)
    mp.update()
    assert np.array_equal(mp.stress, first)
    np.testing.assert_array_equal(mp.strain, e0 + increments(3))
    with pytest.raises(hbond.HbondError):
        mp.update()


def test_equal_to_model_strain_increments():
    m = hbond.Model(fabric=FABRIC)
    m.run_stage({"type": "isotropic", "pressure": 1e5, "steps": 10})
    mp = points(2, pressure=1e5, steps=10)
    assert np.array_equal(mp.stress[0], m.stress)
    for k in range(150):
        de = np.array([2e-4, -6e-5, 1e-5])
        s = m.strain_increment(de)
        stress, _ = mp.integrate(np.tile(de, (2, 1)))
        assert np.array_equal(stress[1], s), k
        mp.update()
    assert mp.failure_ratio[0] > 0


def test_a_failing_point_raises_with_its_index_and_a_step_factor():
    mp = points(4, pressure=1e5, steps=10)
    before = mp.to_bytes()
    de = increments(4)
    de[2] = [0.7, 0.0, 0.0]
    with pytest.raises(hbond.HbondError) as e:
        mp.integrate(de)
    assert e.value.point == 2 and e.value.step_factor == pytest.approx(0.45 / 0.7)
    assert "material point 2" in str(e.value)
    assert mp.to_bytes() == before
    # The error of a parameter has no point.
    with pytest.raises(hbond.HbondError) as e:
        hbond.MaterialPoints(2, fabric={"directions": 0})
    assert e.value.point is None and e.value.step_factor is None
    with pytest.raises(hbond.HbondError, match="shape"):
        mp.integrate(np.zeros((3, 3)))
    with pytest.raises(hbond.HbondError, match="pressure"):
        hbond.MaterialPoints(2, pressure=-1.0)


def test_strength_factor():
    mp = points(2, pressure=1e5, steps=10)
    np.testing.assert_array_equal(mp.strength_factor, [1.0, 1.0])
    mp.strength_factor = [1.0, 0.7]
    np.testing.assert_array_equal(mp.strength_factor, [1.0, 0.7])
    for bad in ([1.0], [1.0, 0.0], [1.0, np.inf]):
        with pytest.raises(hbond.HbondError):
            mp.strength_factor = bad
    first = [None, None]
    for k in range(200):
        mp.integrate(np.tile([1e-4, -2e-5, 0.0], (2, 1)), tangent=False)
        mp.update()
        for i in range(2):
            if first[i] is None and mp.failure_ratio[i] > 0:
                first[i] = k
    assert first[1] < first[0]
    # The factor is part of the state that is saved.
    again = pickle.loads(pickle.dumps(mp))
    np.testing.assert_array_equal(again.strength_factor, [1.0, 0.7])


def test_trial_events_count_failures():
    mp = points(1, pressure=1e5, steps=10)
    assert mp.trial_events.tolist() == [0]
    for _ in range(100):
        mp.integrate([[1e-4, -2e-5, 0.0]], tangent=False)
        if mp.trial_events[0] > 0:
            break
        mp.update()
    assert mp.trial_events[0] > 0


def test_pickle_model_and_material_points():
    m = hbond.Model(fabric=FABRIC)
    m.run_stage({"type": "isotropic", "pressure": 1e5, "steps": 10})
    for _ in range(40):
        m.strain_increment([2e-4, -5e-5, 1e-5])
    for protocol in range(2, pickle.HIGHEST_PROTOCOL + 1):
        again = pickle.loads(pickle.dumps(m, protocol=protocol))
        assert isinstance(again, hbond.Model)
        assert np.array_equal(again.stress, m.stress) and np.array_equal(again.strain, m.strain)
        assert again.cells()["fn1"].tobytes() == m.cells()["fn1"].tobytes()
    b = m.copy()
    again = pickle.loads(pickle.dumps(m))
    for _ in range(20):
        assert np.array_equal(again.strain_increment([2e-4, -5e-5, 1e-5]), b.strain_increment([2e-4, -5e-5, 1e-5]))
    # Default stage names continue the count.
    rows = again.run_stage({"type": "isotropic", "pressure": 1e5, "steps": 2})
    assert rows["stage"][0] == "stage2"

    mp = points(3, pressure=1e5, steps=10)
    mp.integrate(increments(3))
    mp.update()
    mp.integrate(increments(3, 2.0))  # a pending trial is not pickled
    again = pickle.loads(pickle.dumps(mp))
    assert isinstance(again, hbond.MaterialPoints)
    assert np.array_equal(again.stress, mp.stress)
    with pytest.raises(hbond.HbondError):
        again.update()
    mp.revert()
    x, dx = mp.integrate(increments(3))
    y, dy = again.integrate(increments(3))
    assert np.array_equal(x, y) and np.array_equal(dx, dy)
    c = copy.deepcopy(mp)
    assert np.array_equal(c.stress, mp.stress)


def test_bytes_are_checked():
    mp = points(2)
    b = mp.to_bytes()
    assert b[:8] == b"HBONDSNP"
    assert np.array_equal(hbond.MaterialPoints.from_bytes(b).stress, mp.stress)
    for bad, what in [
        (b[:-3], "truncated"),
        (b[:9] + b"\x09\x00" + b[11:], "version"),
        (b[:40] + bytes([b[40] ^ 1]) + b[41:], "checksum"),
        (b"garbage" * 5, "not an hbond snapshot"),
    ]:
        with pytest.raises(hbond.HbondError, match=what):
            hbond.MaterialPoints.from_bytes(bad)
    with pytest.raises(hbond.HbondError, match="Model"):
        hbond.MaterialPoints.from_bytes(hbond.Model(fabric=FABRIC).to_bytes())
    with pytest.raises(hbond.HbondError, match="material points"):
        hbond.Model.from_bytes(b)


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_a_non_finite_increment_is_an_argument_error_without_a_step_factor(bad):
    # Cutting the step cannot make a NaN finite: the error names the
    # component, and proposes no step factor for a step-cutting loop.
    mp = points(4, pressure=1e5, steps=10)
    before = mp.to_bytes()
    de = increments(4)
    de[2, 1] = bad
    with pytest.raises(ValueError) as e:
        mp.integrate(de)
    assert isinstance(e.value, hbond.HbondError)
    assert e.value.point == 2 and e.value.step_factor is None
    msg = str(e.value)
    assert "`de[2, 1]`" in msg and "must be finite" in msg
    assert "step factor" not in msg
    assert mp.to_bytes() == before
    with pytest.raises(hbond.HbondError, match="nothing to update"):
        mp.update()


def test_too_many_points_raise_instead_of_aborting():
    # 10**9 points of 4 cells need over a terabyte: refused, naming `n`.
    with pytest.raises((MemoryError, hbond.HbondError)) as e:
        hbond.MaterialPoints(10**9, fabric={"directions": 4})
    msg = str(e.value)
    assert "`n`" in msg and "1000000000" in msg and "memory" in msg
    with pytest.raises((MemoryError, hbond.HbondError), match="`n`"):
        hbond.MaterialPoints(2**62, fabric={"directions": 4})
    assert len(hbond.MaterialPoints(1000, fabric={"directions": 4})) == 1000
