"""`hbond.DistributedMaterialPoints` on a Dask cluster of two worker
processes: the results of the local `hbond.MaterialPoints`, bit for bit,
also when a worker is killed (SIGKILL) between two calls or during one;
a lost scheduler named; bad input refused; pickling."""

import copy
import os
import pathlib
import pickle
import signal
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

import hbond

distributed = pytest.importorskip("distributed", reason="the Dask tests need distributed: pip install hbond[distributed]")

KW = {"fabric": {"directions": 12}, "pressure": 1e5, "steps": 10}
N = 7
FACTORS = [1.0, 0.8, 1.3, 0.9, 1.1, 1.0, 0.7]
ARRAYS = ("stress", "strain", "volume", "failure_ratio", "active_fraction", "strength_factor", "trial_events")


@pytest.fixture(scope="module")
def cluster():
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=":0", silence_logs=50) as c:
        yield c


@pytest.fixture(scope="module")
def client(cluster):
    with distributed.Client(cluster) as c:
        yield c


@pytest.fixture
def two_workers(client):
    """Both workers up (a killed one is restarted by its nanny), before and after."""
    client.wait_for_workers(2, timeout=60)
    yield client
    client.wait_for_workers(2, timeout=60)


def increment(k, n=N):
    """A biaxial step with shear, a little different at every point: enough
    over the path to break bonds in every point but not all of them."""
    return np.array([[5e-4 * (1 + 0.05 * i), -1.6e-4, 6e-5 * (i % 3)] for i in range(n)]) * (1 + 0.01 * k)


def same(a, b):
    if a is None or b is None:
        return a is b
    return a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()


def assert_same_state(d, m):
    for name in ARRAYS:
        assert same(getattr(d, name), getattr(m, name)), name


class Both:
    """The distributed and the local points, driven together, every result compared bit for bit."""

    def __init__(self, d, m):
        self.d, self.m = d, m

    def integrate(self, de, tangent=True):
        a, b = self.d.integrate(de, tangent), self.m.integrate(de, tangent)
        assert same(a[0], b[0]) and same(a[1], b[1])
        assert same(self.d.trial_events, self.m.trial_events)
        return a

    def fails(self, de):
        with pytest.raises(hbond.HbondError) as local:
            self.m.integrate(de)
        with pytest.raises(hbond.HbondError) as dist:
            self.d.integrate(de)
        assert type(dist.value) is type(local.value)
        assert str(dist.value) == str(local.value)
        assert (dist.value.point, dist.value.step_factor) == (local.value.point, local.value.step_factor)
        assert same(self.d.trial_events, self.m.trial_events)
        for p in (self.d, self.m):
            with pytest.raises(hbond.HbondError, match="nothing to update"):
                p.update()
        return dist.value

    def update(self):
        self.d.update()
        self.m.update()

    def step(self, k, tangent=True):
        """A load step as a Newton iteration makes it: a first try, then the increment itself, committed."""
        self.integrate(0.5 * increment(k), tangent)
        self.integrate(increment(k), tangent)
        self.update()


def pair(client, n=N, **kw):
    d = hbond.DistributedMaterialPoints(client, n, **KW, **kw)
    m = hbond.MaterialPoints(n, **KW)
    d.strength_factor = FACTORS[:n] if n == N else np.linspace(0.7, 1.3, n)
    m.strength_factor = FACTORS[:n] if n == N else np.linspace(0.7, 1.3, n)
    return Both(d, m)


def test_a_path_with_failures_a_revert_and_a_cut_step_is_the_local_path_bit_for_bit(client):
    both = pair(client, partitions=3, snapshot_every=4)
    d, m = both.d, both.m
    assert [(a, b) for a, b, _ in d.layout] == [(0, 2), (2, 4), (4, 7)]
    assert len({w for _, _, w in d.layout}) == 2
    assert_same_state(d, m)
    for k in range(12):
        both.step(k, tangent=k % 3 != 2)
        if k == 5:
            # A trial discarded: the committed state is unchanged.
            both.integrate(3 * increment(k))
            d.revert()
            m.revert()
            assert_same_state(d, m)
        if k == 8:
            # A cut step: too large an increment at point 5 (partition 2),
            # then one at point 3 (partition 1) before it too.
            de = increment(k)
            de[5, 0] = 0.7
            e = both.fails(de)
            assert e.point == 5 and e.step_factor == pytest.approx(0.45 / 0.7)
            de[3, 1] = -0.6
            assert both.fails(de).point == 3
            both.integrate(e.step_factor * increment(k))
            # A non-finite increment is an argument error: no step factor,
            # and the trial is kept.
            de = increment(k)
            de[6, 2] = -np.inf
            with pytest.raises(hbond.HbondError) as local:
                m.integrate(de)
            with pytest.raises(hbond.HbondError) as dist:
                d.integrate(de)
            assert str(dist.value) == str(local.value)
            assert (dist.value.point, dist.value.step_factor) == (6, None) == (local.value.point, None)
            both.update()
        assert_same_state(d, m)
    assert 0 < d.failure_ratio.min() and d.failure_ratio.max() < 1
    assert d.recoveries == []


def test_a_worker_killed_between_two_calls_changes_nothing(two_workers):
    client = two_workers
    both = pair(client, partitions=3, snapshot_every=3)
    d, m = both.d, both.m
    pids = client.run(os.getpid)
    for k in range(4):
        both.step(k)
    # Killed between two commits: partitions 0 and 2 live on it.
    victim = d.layout[0][2]
    os.kill(pids[victim], signal.SIGKILL)
    both.step(4)
    assert [r.call for r in d.recoveries] == ["integrate", "integrate"]
    assert {r.partition for r in d.recoveries} == {0, 2} and {r.lost for r in d.recoveries} == {victim}
    # Killed between an integration and its commit (which update() defers
    # to the next call): the trial is rebuilt too, and committed.
    both.integrate(increment(5))
    survivor = d.layout[1][2]
    held = [k for k, (_, _, w) in enumerate(d.layout) if w == survivor]
    os.kill(pids[survivor], signal.SIGKILL)
    both.update()
    assert_same_state(d, m)
    assert [(r.call, r.partition) for r in d.recoveries][2:] == [("state", k) for k in held]
    # At the next snapshot the partitions spread over the two workers again.
    client.wait_for_workers(2, timeout=60)
    for k in range(6, 10):
        both.step(k)
    assert len({w for _, _, w in d.layout}) == 2
    assert_same_state(d, m)
    assert d.failure_ratio.max() > 0


def _slow(method, seconds, after):
    """On a worker: make the partitions' `method` take `seconds` more, before or after its work."""
    import time

    import hbond._points_dist as pd

    original = getattr(pd._Partition, method)

    def slow(self, *args):
        if not after:
            time.sleep(seconds)
        out = original(self, *args)
        if after:
            time.sleep(seconds)
        return out

    setattr(pd._Partition, method, slow)


def test_a_worker_killed_during_a_call_changes_nothing(two_workers):
    client = two_workers
    both = pair(client, partitions=3, snapshot_every=2)
    d, m = both.d, both.m
    for k in range(3):
        both.step(k)
    pids = client.run(os.getpid)

    def kill_during(call, victim, after):
        # The victim's partitions take a second more, so that the kill lands in the call.
        client.run(_slow, call, 1.0, after, workers=[victim])
        out = {}
        t = threading.Thread(target=lambda: out.setdefault("r", getattr(d, call)(*args)))
        t.start()
        time.sleep(0.4)
        assert t.is_alive()
        os.kill(pids[victim], signal.SIGKILL)
        t.join(60)
        assert not t.is_alive()
        return out["r"]

    # During an integration, before the victim's partitions integrate.
    args = (increment(3),)
    stress, tangent = kill_during("integrate", d.layout[0][2], after=False)
    s, t = m.integrate(increment(3))
    assert same(stress, s) and same(tangent, t)
    assert same(d.trial_events, m.trial_events)
    assert {r.call for r in d.recoveries} == {"integrate"} and len(d.recoveries) == 2
    m.update()
    d.update()
    # The next snapshot spreads the partitions over both workers again.
    client.wait_for_workers(2, timeout=60)
    both.step(4)
    both.step(5)
    assert len({w for _, _, w in d.layout}) == 2
    # During an integration that carries the last commit, after the
    # victim's partitions committed and integrated and before they answered.
    pids = client.run(os.getpid)
    victim = d.layout[1][2]
    held = [k for k, (_, _, w) in enumerate(d.layout) if w == victim]
    both.integrate(increment(6))
    both.update()
    args = (increment(7),)
    stress, tangent = kill_during("integrate", victim, after=True)
    s, t = m.integrate(increment(7))
    assert same(stress, s) and same(tangent, t)
    assert [(r.call, r.partition) for r in d.recoveries][2:] == [("integrate", k) for k in held]
    both.update()
    assert_same_state(d, m)
    both.step(8)
    assert_same_state(d, m)


class _Interrupting:
    """An actor handle whose `integrate` is interrupted (Ctrl-C) before it is sent."""

    def __init__(self, actor):
        self.actor = actor

    def __getattr__(self, name):
        if name == "integrate":
            raise KeyboardInterrupt
        return getattr(self.actor, name)


def test_an_interrupted_call_is_completed_not_repeated(client):
    both = pair(client, partitions=3)
    d, m = both.d, both.m
    for k in range(3):
        both.step(k)
    # Ctrl-C after partitions 0 and 1 got the call (and the commit it
    # carries), before partition 2 did: the next use completes it on
    # partition 2 only, as the local call, which ran whole.
    both.integrate(increment(3))
    both.update()
    handle = d._parts[2].actor
    d._parts[2].actor = _Interrupting(handle)
    with pytest.raises(KeyboardInterrupt):
        d.integrate(increment(4))
    d._parts[2].actor = handle
    m.integrate(increment(4))
    assert same(d.trial_events, m.trial_events)
    both.update()
    assert_same_state(d, m)
    both.step(5)
    assert_same_state(d, m)


def test_bad_input_is_refused_naming_the_argument(client, cluster):
    with pytest.raises(hbond.HbondError, match="`client`: a object is not a dask.distributed.Client"):
        hbond.DistributedMaterialPoints(object(), 3)
    closed = distributed.Client(cluster, set_as_default=False)
    closed.close()
    with pytest.raises(hbond.HbondError, match="`client`.*not connected.*status is `closed`"):
        hbond.DistributedMaterialPoints(closed, 3)
    for bad, why in [(0, "`partitions`: 0: must lie between 1 and the number of points \\(3\\)"),
                     (4, "`partitions`: 4: must lie between 1 and the number of points \\(3\\)"),
                     (2.5, "`partitions`: 2.5: a whole number")]:
        with pytest.raises(hbond.HbondError, match=why):
            hbond.DistributedMaterialPoints(client, 3, partitions=bad)
    with pytest.raises(hbond.HbondError, match="`n`: 0: at least one material point"):
        hbond.DistributedMaterialPoints(client, 0)
    # The sections and the pressure: the local class's errors.
    for kw in ({"fabric": {"directions": 0}}, {"pressure": -1.0}, {"material": {"radius": "big"}}):
        with pytest.raises(hbond.HbondError) as local:
            hbond.MaterialPoints(3, **kw)
        with pytest.raises(hbond.HbondError) as dist:
            hbond.DistributedMaterialPoints(client, 3, **kw)
        assert str(dist.value) == str(local.value)
    d = hbond.DistributedMaterialPoints(client, 3, fabric={"directions": 6}, partitions=2)
    m = hbond.MaterialPoints(3, fabric={"directions": 6})
    for de in ("abc", [[1, 2], [3, 4]], np.zeros(3), np.zeros((3, 3, 1)), np.zeros((4, 3)), [["a"] * 3] * 3):
        with pytest.raises(hbond.HbondError, match="`de`") as dist:
            d.integrate(de)
        with pytest.raises(hbond.HbondError) as local:
            m.integrate(de)
        assert str(dist.value) == str(local.value)
    with pytest.raises(TypeError, match="bool"):
        d.integrate(np.zeros((3, 3)), tangent=1)
    for bad in ([1.0], [1.0, 0.0, 1.0], [1.0, 1.0, np.inf], [[1.0, 1.0, 1.0]], 2.0, "x"):
        with pytest.raises(ValueError) as dist:
            d.strength_factor = bad
        with pytest.raises(ValueError) as local:
            m.strength_factor = bad
        assert type(dist.value) is type(local.value) and str(dist.value) == str(local.value)
    assert same(d.strength_factor, m.strength_factor)
    d.close()
    with pytest.raises(hbond.HbondError, match="closed"):
        d.integrate(np.zeros((3, 3)))


def test_pickle_copy_and_bytes_round_trips(client):
    both = pair(client, partitions=3)
    d, m = both.d, both.m
    for k in range(5):
        both.step(k)
    both.integrate(increment(5))  # a pending trial is not saved, but is copied
    data = d.to_bytes()
    assert data[:8] == b"HBONDDMP"
    again = hbond.DistributedMaterialPoints.from_bytes(data, client)
    assert again.layout[0][:2] == (0, 2) and len(again) == N
    for name in ARRAYS[:-1]:
        assert same(getattr(again, name), getattr(m, name)), name
    assert again.material == d.material and again.fabric == d.fabric and again.numerics == d.numerics
    with pytest.raises(hbond.HbondError, match="nothing to update"):
        again.update()
    with client.as_current():
        for protocol in range(2, pickle.HIGHEST_PROTOCOL + 1):
            p = pickle.loads(pickle.dumps(d, protocol=protocol))
            assert isinstance(p, hbond.DistributedMaterialPoints)
            assert same(p.stress, m.stress)
    c = copy.deepcopy(d)
    c.update()  # the trial came with the copy
    m_copy = m.copy()
    m_copy.update()
    assert_same_state(c, m_copy)
    m.revert()
    mm = hbond.MaterialPoints.from_bytes(m.to_bytes())
    for p, q in ((again, mm), (d, m)):
        a, b = p.integrate(increment(6)), q.integrate(increment(6))
        assert same(a[0], b[0]) and same(a[1], b[1])
    for bad, what in [(data[:-3], "truncated"), (data[:8] + b"\x09\x00" + data[10:], "version"),
                      (data[:100] + bytes([data[100] ^ 1]) + data[101:], "checksum"),
                      (b"garbage" * 5, "not an hbond distributed snapshot"),
                      (m.to_bytes(), "material points")]:
        with pytest.raises(hbond.HbondError, match=what):
            hbond.DistributedMaterialPoints.from_bytes(bad, client)


def test_a_lost_scheduler_is_named_and_the_state_kept(client, tmp_path):
    dask = pathlib.Path(sys.executable).with_name("dask")
    sched_file = tmp_path / "scheduler.json"
    env = dict(os.environ, DASK_DISTRIBUTED__LOGGING__DISTRIBUTED="error")
    procs = [subprocess.Popen([str(dask), "scheduler", "--scheduler-file", str(sched_file), "--port", "0",
                               "--no-dashboard", "--host", "127.0.0.1"], env=env, start_new_session=True,
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)]
    try:
        deadline = time.monotonic() + 30
        while not sched_file.exists() and time.monotonic() < deadline:
            time.sleep(0.05)
        procs.append(subprocess.Popen([str(dask), "worker", "--scheduler-file", str(sched_file), "--nthreads", "1",
                                       "--no-dashboard", "--no-nanny"], env=env, start_new_session=True,
                                      stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        own = distributed.Client(scheduler_file=str(sched_file), set_as_default=False, timeout=30)
        try:
            own.wait_for_workers(1, timeout=30)
            address = own.scheduler.address
            both = pair(own)
            both.step(0)
            both.integrate(increment(1))
            os.killpg(procs[0].pid, signal.SIGKILL)
            deadline = time.monotonic() + 20
            while own.status == "running" and time.monotonic() < deadline:
                time.sleep(0.05)
            with pytest.raises(hbond.HbondError, match=f"the Dask scheduler at {address} is lost"):
                both.d.integrate(increment(1))
            # The committed state, rebuilt from the client's snapshots, goes on elsewhere.
            moved = hbond.DistributedMaterialPoints.from_bytes(both.d.to_bytes(), client)
            both.m.revert()
            for name in ARRAYS[:-1]:
                assert same(getattr(moved, name), getattr(both.m, name)), name
        finally:
            for p in procs:
                if p.poll() is None:
                    os.killpg(p.pid, signal.SIGKILL)
            own.close(timeout=5)
    finally:
        for p in procs:
            p.wait(10)
