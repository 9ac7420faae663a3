"""MaterialPoints.locate_jump and DistributedMaterialPoints.locate_jump: the
location of each point's brittle jump along a path of increments
(docs/theory.md §9.5), which the finite-element example (hbond_fem.cascade)
relaxes."""

import numpy as np
import pytest

import hbond

N = 7
FABRIC = {"directions": 30}


def points():
    mp = hbond.MaterialPoints(N, fabric=FABRIC, pressure=1e5, steps=20)
    mp.strength_factor = [1.0, 0.8, 1.3, 0.9, 1.1, 1.0, 0.7]
    return mp


def growing():
    """One increment per point, growing from point to point: the first set
    off no event, the last several."""
    k = 0.2 + 0.7 * np.arange(N)
    return np.stack([2e-3 * k, -6e-4 * k, 1e-4 * k], axis=1)


def events(mp, de):
    mp.integrate(de, tangent=False)
    ev = np.array(mp.trial_events)
    mp.revert()
    return ev


def test_locate_jump_gives_the_fraction_just_past_each_points_first_event():
    mp = points()
    de = growing()
    counts = events(mp, de)
    assert counts[0] == 0 and counts[-1] > 1, counts
    before = mp.to_bytes()
    b = 30
    s = mp.locate_jump(de, bisections=b)
    assert s.shape == (N,) and s.dtype == np.float64
    assert np.array_equal(np.isnan(s), counts == 0), (s, counts)
    assert mp.to_bytes() == before, "the committed state is untouched"
    assert np.array_equal(mp.trial_events, counts), "trial_events are those of the last integrate"
    with pytest.raises(hbond.HbondError, match="nothing to update"):
        mp.update()
    hit = ~np.isnan(s)
    assert np.all((s[hit] > 0) & (s[hit] <= 1))
    # Each point's event is set off at s and not 2**-b before.
    past = events(mp, np.where(hit[:, None], s[:, None] * de, 0.0))
    before_it = events(mp, np.where(hit[:, None], (s - 0.5**b)[:, None] * de, 0.0))
    assert np.all(past[hit] > 0), past
    assert np.all(before_it == 0), before_it
    # The larger the increment, the sooner its first event.
    assert np.all(np.diff(s[hit]) < 0), s


def test_locate_jump_between_two_increments_is_a_bisection_of_each_point():
    # The two sides of an oscillating global Newton iteration: each point is
    # bisected on its own, exactly as the caller would do with integrate and
    # trial_events (here every point at once, each at its own fraction).
    mp = points()
    to = growing()
    start = to * np.array([0.6, 0.5, 0.0])
    b = 12
    s = mp.locate_jump(to, start=start, bisections=b)
    e0, e1 = events(mp, start), events(mp, to)
    lo, hi = np.zeros(N), np.ones(N)
    for _ in range(b):
        mid = 0.5 * (lo + hi)
        more = events(mp, start + mid[:, None] * (to - start)) > e0
        hi = np.where(more, mid, hi)
        lo = np.where(more, lo, mid)
    expect = np.where(e1 > e0, hi, np.nan)
    assert np.sum(e1 > e0) >= 3
    assert np.array_equal(s, expect, equal_nan=True), (s, expect)
    # edge="last": just past the whole jump, every event of `to` reached.
    last = mp.locate_jump(to, start=start, bisections=b, edge="last")
    lo, hi = np.zeros(N), np.ones(N)
    for _ in range(b):
        mid = 0.5 * (lo + hi)
        done = events(mp, start + mid[:, None] * (to - start)) >= e1
        hi = np.where(done, mid, hi)
        lo = np.where(done, lo, mid)
    assert np.array_equal(last, np.where(e1 > e0, hi, np.nan), equal_nan=True), last
    assert np.any(last > s), "a point whose jump is several events"


def test_locate_jump_refuses_bad_input_by_name():
    mp = points()
    de = growing()
    with pytest.raises(hbond.HbondError, match=r"`to`: expected an \(7, 3\) float array, got shape \(6, 3\)"):
        mp.locate_jump(de[:6])
    with pytest.raises(hbond.HbondError, match=r"`start`: expected an \(7, 3\) float array, got shape \(7,\)"):
        mp.locate_jump(de, start=np.zeros(7))
    bad = de.copy()
    bad[4, 1] = np.nan
    with pytest.raises(hbond.HbondError, match=r"invalid value for `start\[4, 1\]`: NaN") as e:
        mp.locate_jump(de, start=bad)
    assert e.value.point == 4
    with pytest.raises(hbond.HbondError, match='invalid value for `edge`: "middle": expected "first" or "last"'):
        mp.locate_jump(de, edge="middle")
    for b in (-1, 65):
        with pytest.raises(hbond.HbondError, match=f"invalid value for `bisections`: {b}: must lie between 0 and 64"):
            mp.locate_jump(de, bisections=b)
    big = de.copy()
    big[5] = [0.7, 0.0, 0.0]
    with pytest.raises(hbond.HbondError, match="material point 5") as e:
        mp.locate_jump(big)
    assert e.value.point == 5 and 0 < e.value.step_factor < 1


def test_distributed_locate_jump_equals_the_local_one_bit_for_bit():
    distributed = pytest.importorskip("distributed", reason="needs distributed: pip install hbond[distributed]")
    de = growing()
    start = de * np.array([0.6, 0.5, 0.0])
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
                                  silence_logs=50) as cluster, distributed.Client(cluster) as client:
        d = hbond.DistributedMaterialPoints(client, N, fabric=FABRIC, pressure=1e5, steps=20, partitions=3)
        m = points()
        d.strength_factor = m.strength_factor
        for pts in (m, d):
            # A committed step first (the distributed commit is deferred to
            # the next call, here locate_jump itself).
            pts.integrate(0.3 * de)
            pts.update()
        for kw in ({}, {"start": start, "bisections": 12}, {"start": start, "edge": "last"}, {"edge": "last"}):
            a, b = m.locate_jump(de, **kw), d.locate_jump(de, **kw)
            assert np.array_equal(a.view(np.uint64), b.view(np.uint64)), (a, b)
            assert np.sum(~np.isnan(a)) >= 3
        assert np.array_equal(m.trial_events, d.trial_events)
        for name in ("stress", "strain", "failure_ratio", "active_fraction"):
            assert np.array_equal(getattr(m, name), getattr(d, name)), name
        with pytest.raises(hbond.HbondError, match="nothing to update"):
            d.update()
        big = de.copy()
        big[5] = [0.7, 0.0, 0.0]
        with pytest.raises(hbond.HbondError, match="material point 5") as e:
            d.locate_jump(big)
        assert e.value.point == 5 and 0 < e.value.step_factor < 1
        with pytest.raises(hbond.HbondError, match=r"`to`: expected an \(7, 3\) float array"):
            d.locate_jump(de[:6])
        with pytest.raises(hbond.HbondError, match="invalid value for `bisections`: 65"):
            d.locate_jump(de, bisections=65)
