"""``hbond.DistributedMaterialPoints``: the batched material points of
:class:`hbond.MaterialPoints`, spread over the workers of a Dask cluster.

The ``n`` points are cut into contiguous partitions. Each partition is a
stateful Dask actor (:class:`_Partition`) on a worker, holding a local
``hbond.MaterialPoints`` of its slice. A call sends each partition only its
strain increments and gets back only its stresses, tangents and events; the
partitions run at once. Every point is independent of the others, so the
results are those of one ``hbond.MaterialPoints`` of all the points, bit for
bit, whatever the partitions and the workers.

**What the client keeps.** For each partition, the snapshot
(``MaterialPoints.to_bytes``) taken at construction and refreshed every
``snapshot_every`` commits, and the list of what the partition was asked
since (the increments it integrated, committed or not, and the strength
factors it was given): enough to rebuild the partition exactly, its trial
state and its ``trial_events`` included. A partition whose worker is lost is
rebuilt on a living worker from these and the call goes on; each replayed
integration is checked against a digest of the original's outcome, so a
rebuilt partition that would differ in a single bit (a worker with another
hbond build) is refused instead of giving other results.
"""

from __future__ import annotations

import asyncio
import concurrent.futures
import hashlib
import json
import logging
import math
import operator
import struct
import threading
import time
import traceback
import uuid
from typing import Any, Dict, List, Mapping, NamedTuple, Optional, Sequence, Tuple

import numpy as np

import hbond
from hbond._hbond import HbondError, InvalidInput, MaterialPoints, PointFailure  # type: ignore[import-not-found]

log = logging.getLogger("hbond")

_MAGIC = b"HBONDDMP"
_VERSION = 1
#: magic, format version, reserved, total length, checksum (blake2b, 16 bytes).
_HEAD = struct.Struct("<8sHHQ16s")
#: A partition is rebuilt at most this many times within one call.
_MAX_ROUNDS = 10


def _need_distributed() -> Any:
    try:
        import distributed
    except ImportError as e:
        raise ImportError(
            "hbond.DistributedMaterialPoints needs distributed, which is not installed: "
            "`pip install hbond[distributed]`") from e
    return distributed


# -- the partition: a Dask actor ------------------------------------------------


def _digest(*parts: Any) -> bytes:
    h = hashlib.blake2b(digest_size=16)
    for p in parts:
        h.update(p.tobytes() if isinstance(p, np.ndarray) else repr(p).encode())
    return h.digest()


def _invalid(field: str, message: str) -> InvalidInput:
    """The :class:`InvalidInput` naming ``field``, as the local class raises it."""
    err = InvalidInput(message)
    err.field = field
    return err


def _integrate(mp: Any, de: np.ndarray, tangent: bool) -> Tuple[Any, ...]:
    """One integration of a partition: its outcome and the digest of it.

    ``("ok", stress, D, events, digest)`` or ``("failed", point, step_factor,
    message, events, digest)`` (``point`` local to the partition)."""
    try:
        s, d = mp.integrate(de, tangent)
    except PointFailure as e:
        ev = np.array(mp.trial_events)
        step_factor = None if e.step_factor is None else float(e.step_factor)
        return ("failed", int(e.point), step_factor, str(e), ev,
                _digest("failed", e.point, e.step_factor, str(e), ev))
    ev = np.array(mp.trial_events)
    return ("ok", s, d, ev, _digest("ok", s, d if d is not None else "", ev))


def _replay(mp: Any, ops: Sequence[Tuple[Any, ...]], where: str) -> None:
    """Bring ``mp`` to the state the recorded ``ops`` led to, checking every
    integration against the digest of its original outcome."""
    for i, op in enumerate(ops):
        if op[0] == "integrate":
            _, de, tangent, digest = op
            if _integrate(mp, de, tangent)[-1] != digest:
                raise HbondError(
                    f"{where}: the replayed integration {i + 1} of {len(ops)} differs from the original: "
                    "the workers run different hbond builds (every worker and the client need the same wheel)")
        elif op[0] == "update":
            mp.update()
        elif op[0] == "factor":
            mp.strength_factor = op[1]
        else:  # pragma: no cover - the client writes only these
            raise HbondError(f"{where}: unknown recorded operation {op[0]!r}")


def _local_partition(snapshot: bytes, ops: Sequence[Tuple[Any, ...]], where: str) -> Any:
    mp = MaterialPoints.from_bytes(snapshot)
    _replay(mp, ops, where)
    return mp


def _method(stateful: bool) -> Any:
    """An actor method ``method(commit, *args)``.

    ``commit`` carries a commit the client deferred (:meth:`DistributedMaterialPoints.update`
    makes no round trip): ``None`` for none, ``False`` to commit, ``True``
    to commit and return the snapshot of the state just before. The method
    returns ``(status, committed, snapshot, payload)``: its errors come back
    as ``("error", ..., (exception, traceback))`` instead of being raised, so
    that the client tells them from a lost worker. A state-changing
    (``stateful``) method takes the client's sequence number of the call
    next and keeps its outcome, so that a call the client could not see
    through (an interruption) is completed, not repeated."""

    def deco(f: Any) -> Any:
        def method(self: "_Partition", commit: Optional[bool], *args: Any) -> Any:
            committed, before = False, None
            try:
                if commit is not None:
                    before = self.mp.to_bytes() if commit else None
                    self.mp.update()
                    committed = True
                out = ("ok", committed, before, f(self, *(args[1:] if stateful else args)))
            except Exception as e:  # noqa: BLE001 - sent back whole
                out = ("error", committed, before, (e, traceback.format_exc()))
            if stateful:
                self.last = (args[0], out)
            return out

        method.__name__ = f.__name__
        method.__doc__ = f.__doc__
        return method

    return deco


class _Partition:
    """One partition of a :class:`DistributedMaterialPoints`: a local
    ``hbond.MaterialPoints`` of its slice, living on a worker as an actor.
    Its methods are those of :func:`_method`."""

    def __init__(self) -> None:
        self.mp: Any = None
        self.last: Tuple[Optional[int], Any] = (None, None)

    @staticmethod
    def _where() -> Dict[str, Any]:
        import os

        import distributed

        try:
            w = distributed.get_worker()
            address, nthreads = w.address, w.state.nthreads
        except ValueError:
            address, nthreads = None, 1
        return {"address": address, "nthreads": nthreads, "pid": os.getpid(), "version": hbond.__version__}

    @_method(stateful=False)
    def build(self, n: int, material: Any, fabric: Any, numerics: Any, pressure: float, steps: int,
              worker_threads: bool) -> Tuple[Dict[str, Any], bytes]:
        """New points; their snapshot. ``worker_threads``: the worker's threads for ``numerics.threads``."""
        info = self._where()
        if worker_threads:
            numerics = dict(numerics or {}, threads=info["nthreads"])
        self.mp = MaterialPoints(n, material, fabric, numerics, pressure, steps)
        return info, self.mp.to_bytes()

    @_method(stateful=False)
    def restore(self, snapshot: bytes, ops: List[Tuple[Any, ...]], where: str) -> Dict[str, Any]:
        """The points of ``snapshot`` brought to their state by ``ops``."""
        info = self._where()
        self.mp = _local_partition(snapshot, ops, f"{where} on {info['address']}")
        self.last = (None, None)
        return info

    @_method(stateful=True)
    def integrate(self, de: np.ndarray, tangent: bool) -> Tuple[Any, ...]:
        """The outcome of one integration (:func:`_integrate`)."""
        return _integrate(self.mp, de, tangent)

    @_method(stateful=False)
    def locate_jump(self, to: np.ndarray, start: Optional[np.ndarray], bisections: int, edge: str) -> Tuple[Any, ...]:
        """``("ok", fractions)`` of :meth:`hbond.MaterialPoints.locate_jump`, or
        ``("failed", point, step_factor, message)`` (``point`` local to the partition)."""
        try:
            return ("ok", self.mp.locate_jump(to, start, bisections, edge))
        except PointFailure as e:
            step_factor = getattr(e, "step_factor", None)
            return ("failed", int(e.point), None if step_factor is None else float(step_factor), str(e))

    @_method(stateful=True)
    def set_strength_factor(self, factors: np.ndarray) -> None:
        """Set the points' strength factors."""
        self.mp.strength_factor = factors

    @_method(stateful=False)
    def last_call(self) -> Tuple[Optional[int], Any]:
        """The sequence number and outcome of the last state-changing call."""
        return self.last

    @_method(stateful=False)
    def state(self) -> Dict[str, np.ndarray]:
        """The committed arrays of the points."""
        mp = self.mp
        return {"stress": mp.stress, "strain": mp.strain, "volume": mp.volume, "failure_ratio": mp.failure_ratio,
                "active_fraction": mp.active_fraction, "strength_factor": mp.strength_factor}

    @_method(stateful=False)
    def to_bytes(self) -> bytes:
        """The snapshot of the committed state."""
        return self.mp.to_bytes()


# -- the client side ----------------------------------------------------------------


class Recovery(NamedTuple):
    """A partition rebuilt on another worker: in which call, which
    partition, the worker lost and the worker that took it."""

    call: str
    partition: int
    lost: Optional[str]
    worker: Optional[str]


class _Part:
    """The client's record of one partition."""

    __slots__ = ("k", "start", "stop", "fut", "actor", "address", "pid", "snap", "ops")

    def __init__(self, k: int, start: int, stop: int) -> None:
        self.k, self.start, self.stop = k, start, stop
        self.fut: Any = None
        self.actor: Any = None
        self.address: Optional[str] = None
        self.pid: Optional[int] = None
        self.snap: Optional[bytes] = None
        self.ops: List[Tuple[Any, ...]] = []


def _read_only(a: np.ndarray) -> np.ndarray:
    a.setflags(write=False)
    return a


def _is_client(client: Any) -> bool:
    distributed = _need_distributed()
    return isinstance(client, distributed.Client)


class DistributedMaterialPoints:
    """``n`` H-bond material points, like :class:`hbond.MaterialPoints`,
    spread over the workers of a Dask cluster.

    ``DistributedMaterialPoints(client, n, material=None, fabric=None,
    numerics=None, pressure=0.0, steps=100, *, partitions=None,
    snapshot_every=20, timeout=60.0)``: ``client`` is a connected
    ``dask.distributed.Client``; the other arguments are those of
    :class:`hbond.MaterialPoints`. The points are cut into ``partitions``
    contiguous partitions (by default one per worker, at most ``n``), each a
    Dask actor holding an ``hbond.MaterialPoints`` of its slice on a worker.
    Unless ``numerics`` sets ``threads``, each partition uses its worker's
    threads (``nthreads``), not every core of the worker's machine.

    The interface is that of :class:`hbond.MaterialPoints`
    (:meth:`integrate`, :meth:`update`, :meth:`revert`, the committed
    arrays, ``trial_events``, ``strength_factor``, :meth:`to_bytes`,
    pickling), and so are the results, bit for bit: a point's failure raises
    :class:`HbondError` with the global ``point`` and its ``step_factor``.

    A lost worker (a killed process, a lost node), between calls or during
    one, only makes its partitions be rebuilt on the other workers from the
    snapshots and the increments kept on the client, and the call completes
    with the same results (``recoveries`` lists them). A lost scheduler
    raises :class:`HbondError` naming it; :meth:`to_bytes` still gives the
    committed state then. ``timeout`` [s] bounds the wait for a living worker.

    >>> from dask.distributed import Client, LocalCluster
    >>> client = Client(LocalCluster(n_workers=2, threads_per_worker=1))
    >>> dmp = hbond.DistributedMaterialPoints(client, 1000, fabric={"directions": 90}, pressure=1e5)
    >>> stress, D = dmp.integrate(np.tile([1e-4, -2e-5, 0.0], (1000, 1)))
    >>> dmp.update()
    """

    def __init__(self, client: Any, n: int, material: Optional[Mapping[str, Any]] = None,
                 fabric: Optional[Mapping[str, Any]] = None, numerics: Optional[Mapping[str, Any]] = None,
                 pressure: float = 0.0, steps: int = 100, *, partitions: Optional[int] = None,
                 snapshot_every: int = 20, timeout: float = 60.0) -> None:
        self._setup(client, snapshot_every, timeout)
        if isinstance(n, bool):
            raise _invalid("n", f"invalid value for `n`: {n!r}: a whole number of material points")
        n = operator.index(n)
        if n < 1:
            raise _invalid("n", f"invalid value for `n`: {n}: at least one material point")
        # One local point checks the sections, the pressure and the steps
        # exactly as hbond.MaterialPoints does, before the cluster is touched.
        probe = MaterialPoints(1, material, fabric, numerics, pressure, steps)
        self._material, self._fabric, self._numerics = probe.material, probe.fabric, probe.numerics
        self._probe = probe
        workers = self._wait_for_workers("DistributedMaterialPoints()")
        if partitions is None:
            count = min(len(workers), n)
        else:
            if isinstance(partitions, bool) or not isinstance(partitions, (int, np.integer)):
                raise _invalid("partitions", f"invalid value for `partitions`: {partitions!r}: a whole number of "
                                             f"partitions, from 1 to the number of points ({n})")
            count = int(partitions)
            if not 1 <= count <= n:
                raise _invalid("partitions", f"invalid value for `partitions`: {count}: must lie between 1 and the "
                                             f"number of points ({n}), each partition holding at least one point")
        self._n = n
        self._parts = [_Part(k, k * n // count, (k + 1) * n // count) for k in range(count)]
        self._events = [np.zeros(p.stop - p.start, dtype=np.int64) for p in self._parts]
        args = (dict(material) if material is not None else None, dict(fabric) if fabric is not None else None,
                dict(numerics) if numerics is not None else None, float(pressure), int(steps))
        worker_threads = numerics is None or "threads" not in numerics
        self._build = (args, worker_threads)
        order = sorted(workers)
        self._place([p.k for p in self._parts], "DistributedMaterialPoints()",
                    prefer={p.k: order[p.k % len(order)] for p in self._parts})
        self._build = None

    # -- setup ---------------------------------------------------------------------

    def _setup(self, client: Any, snapshot_every: int, timeout: float) -> None:
        self._lock = threading.RLock()
        if not _is_client(client):
            raise _invalid("client", f"invalid value for `client`: a {type(client).__name__} is not a "
                                     "dask.distributed.Client; give a connected one, e.g. Client(LocalCluster())")
        status = getattr(client, "status", None)
        if status != "running":
            raise _invalid("client", f"invalid value for `client`: {client!r} is not connected to a Dask scheduler "
                                     f"(its status is `{status}`); give a connected client")
        if isinstance(snapshot_every, bool) or not isinstance(snapshot_every, (int, np.integer)) \
                or snapshot_every < 1:
            raise _invalid("snapshot_every", f"invalid value for `snapshot_every`: {snapshot_every!r}: "
                                             "a whole number of commits, at least 1")
        if not (isinstance(timeout, (int, float)) and math.isfinite(timeout) and timeout > 0):
            raise _invalid("timeout", f"invalid value for `timeout`: {timeout!r}: a finite number of seconds > 0")
        self._client = client
        self._scheduler = getattr(client.scheduler, "address", None) or repr(client)
        self._snapshot_every, self._timeout = int(snapshot_every), float(timeout)
        self._token = uuid.uuid4().hex[:8]
        self._generation = 0
        self._seq = 0
        self._inflight: Optional[Tuple[int, str, Dict[int, Tuple[Any, ...]]]] = None
        self._pending = False
        # The commits update() deferred to each partition's next call (None:
        # none; False: commit; True: commit and send the snapshot before it).
        self._deferred: Dict[int, Optional[bool]] = {}
        self._rebalance_due = False
        self._commits = 0
        self._state: Optional[Dict[str, np.ndarray]] = None
        self._recoveries: List[Recovery] = []
        self._closed = False
        self._build: Any = None
        self._probe: Any = None

    def _check_scheduler(self, call: str) -> None:
        if self._closed:
            raise HbondError(f"`{call}`: these distributed points are closed")
        status = self._client.status
        if status != "running":
            raise HbondError(
                f"`{call}`: the Dask scheduler at {self._scheduler} is lost (the client's status is `{status}`), "
                "so the points' partitions cannot be reached or rebuilt. Nothing committed is lost: to_bytes() "
                "rebuilds the committed state on this machine from the client's snapshots, for "
                "DistributedMaterialPoints.from_bytes(data, client) on a new cluster")

    def _living(self) -> Dict[str, int]:
        return dict(self._client.nthreads())

    def _wait_for_workers(self, call: str, exclude: frozenset = frozenset()) -> Dict[str, int]:
        """The living workers (address -> threads), those of ``exclude`` only if no other comes soon."""
        deadline = time.monotonic() + self._timeout
        grace = time.monotonic() + min(5.0, self._timeout)
        while True:
            self._check_scheduler(call)
            living = self._living()
            fresh = {a: t for a, t in living.items() if a not in exclude}
            if fresh:
                return fresh
            now = time.monotonic()
            if living and now > grace:
                return living
            if now > deadline:
                raise HbondError(f"`{call}`: no Dask worker is connected to the scheduler at {self._scheduler} "
                                 f"after {self._timeout:g} s (the `timeout`); start workers or scale the cluster")
            time.sleep(0.05)

    # -- the calls ------------------------------------------------------------------

    @staticmethod
    def _lost(fut: Any, e: BaseException) -> bool:
        """Whether ``e``, raised by a call of the actor of ``fut``, means
        that its worker is lost. The actors' methods return their own errors
        as values, so what is raised comes from Dask: ``OSError("Unable to
        contact Actor's worker")`` during a call, ``RuntimeError("Worker
        holding Actor was lost")`` after, or a comm error."""
        if isinstance(e, (OSError, asyncio.TimeoutError, asyncio.CancelledError, concurrent.futures.CancelledError)):
            return True
        if isinstance(e, RuntimeError) and "Actor was lost" in str(e):
            return True
        return fut is None or fut.status != "finished"

    def _result(self, k: int, r: Any) -> Any:
        """The payload of partition ``k``'s answer ``r`` (see :func:`_method`),
        its deferred commit recorded; its error raised."""
        status, committed, before, payload = r
        if committed:
            self._flushed(k, before)
        if status == "error":
            raise payload[0]
        return payload

    def _flushed(self, k: int, before: Optional[bytes]) -> None:
        """Partition ``k`` made its deferred commit; with ``before``, the
        snapshot of the state just before it: the client's snapshot becomes
        that, and the list of operations the commit itself (replayed, it
        brings the trial events back too)."""
        self._deferred.pop(k, None)
        p = self._parts[k]
        if before is not None and len(p.ops) >= 2 and p.ops[-1] == ("update",) and p.ops[-2][0] == "integrate":
            p.snap, p.ops = before, p.ops[-2:]
            self._rebalance_due = True

    def _run(self, call: str, calls: Dict[int, Tuple[str, Tuple[Any, ...]]], commit: bool = True) -> Dict[int, Any]:
        """Run ``method(*args)`` on the actor of every partition of ``calls``
        at once, each carrying its deferred commit (with ``commit``); the
        results. A partition whose worker is lost is rebuilt elsewhere to the
        state it had before the call, and called again."""
        out: Dict[int, Any] = {}
        todo = dict(calls)
        rounds = 0
        while todo:
            self._check_scheduler(call)
            futures: Dict[int, Any] = {}
            lost: List[int] = []
            for k, (method, args) in todo.items():
                p = self._parts[k]
                try:
                    futures[k] = getattr(p.actor, method)(self._deferred.get(k) if commit else None, *args)
                except Exception as e:  # noqa: BLE001 - a lost actor refuses the call
                    if not self._lost(p.fut, e):
                        raise
                    lost.append(k)
            for k, f in futures.items():
                try:
                    r = f.result()
                except (Exception, asyncio.CancelledError) as e:
                    if not self._lost(self._parts[k].fut, e):
                        raise
                    lost.append(k)
                else:
                    out[k] = self._result(k, r)
            todo = {k: calls[k] for k in lost}
            if lost:
                rounds += 1
                if rounds > _MAX_ROUNDS:
                    raise HbondError(f"`{call}`: partition(s) {sorted(lost)} lost their worker {_MAX_ROUNDS} "
                                     "times within one call; giving up")
                self._place(sorted(lost), call)
        return out

    def _place(self, ks: List[int], call: str, prefer: Optional[Dict[int, str]] = None) -> None:
        """(Re)create the actors of partitions ``ks`` on living workers and
        bring each to its recorded state (or build it, at construction)."""
        todo = list(ks)
        rounds = 0
        while todo:
            rounds += 1
            if rounds > _MAX_ROUNDS:
                raise HbondError(f"`{call}`: partition(s) {todo} could not be placed on a worker "
                                 f"in {_MAX_ROUNDS} attempts")
            lost = {k: self._parts[k].address for k in todo}
            for k in todo:  # drop the lost actors: releases them on the scheduler
                p = self._parts[k]
                p.fut = p.actor = None
            living = self._wait_for_workers(call, exclude=frozenset(a for a in lost.values() if a))
            load = {a: 0 for a in living}
            for p in self._parts:
                if p.k not in lost and p.address in load:
                    load[p.address] += 1
            targets: Dict[int, str] = {}
            for k in todo:
                want = (prefer or {}).get(k)
                a = want if want in load else min(sorted(load), key=lambda w: load[w])
                load[a] += 1
                targets[k] = a
            self._generation += 1
            futs = {k: self._client.submit(_Partition, key=f"hbond-points-{self._token}-p{k}-g{self._generation}",
                                           workers=[targets[k]], allow_other_workers=True, actor=True, pure=False)
                    for k in todo}
            self._wait(list(futs.values()), call)
            failed: List[int] = []
            calls = {}
            made = {}
            for k, f in futs.items():
                try:
                    actor = f.result()
                except Exception:  # noqa: BLE001 - the worker was lost while it made the actor
                    failed.append(k)
                    continue
                if getattr(actor, "_client", self._client) is not self._client:
                    # Dask binds an actor's handle to the default client; ours may be another.
                    actor._client, actor._future = self._client, f
                p = self._parts[k]
                made[k] = (f, actor)
                where = f"partition {k} (points {p.start}..{p.stop - 1})"
                if p.snap is None:
                    args, worker_threads = self._build
                    calls[k] = actor.build(None, p.stop - p.start, *args, worker_threads)
                else:
                    calls[k] = actor.restore(None, p.snap, p.ops, where)
            for k, fut in calls.items():
                p = self._parts[k]
                try:
                    r = fut.result()
                except (Exception, asyncio.CancelledError) as e:
                    if not self._lost(made[k][0], e):
                        raise
                    failed.append(k)
                    continue
                try:
                    out = self._result(k, r)
                except HbondError as e:
                    if p.snap is not None:
                        raise
                    # The local class's refusal (too many points for the worker's memory, say).
                    raise HbondError(f"partition {k} (points {p.start}..{p.stop - 1}, {p.stop - p.start} of them) "
                                     f"on the worker {targets[k]}: {e}") from None
                info = out[0] if p.snap is None else out
                if p.snap is None:
                    p.snap = out[1]
                if info["version"] != hbond.__version__:
                    raise HbondError(
                        f"`{call}`: the worker {info['address']} runs hbond {info['version']} and this client "
                        f"hbond {hbond.__version__}: every worker needs the same hbond wheel, for results equal "
                        "bit for bit")
                p.fut, p.actor = made[k]
                p.address, p.pid = info["address"], info["pid"]
                self._deferred.pop(k, None)  # the recorded operations hold every commit
                if prefer is None:
                    self._recoveries.append(Recovery(call, k, lost[k], p.address))
                    log.warning("hbond: partition %d (points %d..%d) lost its worker %s during `%s`; rebuilt on %s",
                                k, p.start, p.stop - 1, lost[k], call, p.address)
            todo = sorted(failed)

    def _wait(self, futures: List[Any], call: str) -> None:
        """Wait for ``futures`` (actors being made), watching the scheduler."""
        distributed = _need_distributed()
        deadline = time.monotonic() + self._timeout
        while True:
            self._check_scheduler(call)
            try:
                distributed.wait(futures, timeout=0.5)
                return
            except (TimeoutError, asyncio.TimeoutError):
                if time.monotonic() > deadline:
                    raise HbondError(f"`{call}`: no worker took the partitions within {self._timeout:g} s "
                                     "(the `timeout`)") from None

    def _apply(self, call: str, calls: Dict[int, Tuple[Any, ...]]) -> Tuple[Dict[int, Any], Any]:
        """A state-changing call ``call(seq, *args)`` of every partition of
        ``calls`` (partition: args), remembered until it completes and is
        recorded; the results and what the recording returns."""
        self._settle()
        self._check_scheduler(call)
        self._seq += 1
        seq = self._seq
        self._inflight = (seq, call, calls)
        out = self._run(call, {k: (call, (seq, *args)) for k, args in calls.items()})
        self._inflight = None
        return out, self._record(call, calls, out)

    def _record(self, call: str, calls: Dict[int, Tuple[Any, ...]], results: Dict[int, Any]) -> Any:
        return {"integrate": self._after_integrate, "set_strength_factor": self._after_factor}[call](calls, results)

    def _settle(self) -> None:
        """Complete a state-changing call that was interrupted (Ctrl-C, a lost
        scheduler) on the partitions that did not run it, and record it."""
        if self._inflight is None:
            return
        seq, call, calls = self._inflight
        # Without the deferred commits: a partition that ran the call made its commit with it.
        last = self._run("last_call", {k: ("last_call", ()) for k in calls}, commit=False)
        results = {k: self._result(k, out) for k, (s, out) in last.items() if s == seq}
        rest = {k: (call, (seq, *calls[k])) for k in calls if k not in results}
        if rest:
            results.update(self._run(call, rest))
        self._inflight = None
        self._record(call, calls, results)

    # -- bookkeeping after a call ------------------------------------------------------

    def _after_integrate(self, calls: Dict[int, Tuple[Any, ...]], results: Dict[int, Any]) -> List[Tuple[int, Any]]:
        failures = []
        for k in sorted(calls):
            p, r = self._parts[k], results[k]
            de, tangent = calls[k]
            op = ("integrate", de, tangent, r[-1])
            if r[0] == "ok":
                # A successful integration overwrites every trial and trial
                # event: the integrations recorded since the last commit are dead.
                while p.ops and p.ops[-1][0] == "integrate":
                    p.ops.pop()
            else:
                failures.append((k, r))
            p.ops.append(op)
            self._events[k] = r[-2]
        self._pending = not failures
        return failures

    def _after_factor(self, calls: Dict[int, Tuple[Any, ...]], results: Dict[int, Any]) -> None:
        for k in sorted(calls):
            self._parts[k].ops.append(("factor", calls[k][0]))
        self._pending = False
        self._state = None

    def _point_error(self, k: int, r: Tuple[Any, ...]) -> PointFailure:
        _, point, step_factor, message = r[:4]
        g = self._parts[k].start + point
        prefix = f"material point {point}:"
        if message.startswith(prefix):
            message = f"material point {g}:" + message[len(prefix):]
        else:  # pragma: no cover - the format of hbond_core::PointFailure
            message = f"material point {g} (point {point} of partition {k}): {message}"
        err = PointFailure(message)
        err.point = g
        if step_factor is not None:
            err.step_factor = step_factor
        return err

    def _rebalance(self) -> None:
        """Spread the partitions again after a lost worker, at the commit
        after a snapshot (little to replay): while one living worker holds
        two partitions more than another, move one."""
        living = self._living()
        load: Dict[str, List[int]] = {a: [] for a in living}
        for p in self._parts:
            if p.address in load:
                load[p.address].append(p.k)
        moves: Dict[int, str] = {}
        while load:
            hi = max(sorted(load), key=lambda a: len(load[a]))
            lo = min(sorted(load), key=lambda a: len(load[a]))
            if len(load[hi]) - len(load[lo]) < 2:
                break
            k = load[hi].pop()
            load[lo].append(k)
            moves[k] = lo
        if moves:
            self._place(sorted(moves), "update", prefer=moves)

    # -- the interface of MaterialPoints ---------------------------------------------

    def _increments(self, de: Any, name: str = "de") -> np.ndarray:
        n = self._n
        try:
            arr = np.asarray(de, dtype="float64")
        except Exception as e:  # noqa: BLE001 - as the local class reports it
            raise _invalid(name, f"`{name}`: expected an (n, 3) float array: {type(e).__name__}: {e}") from None
        if arr.ndim != 2 or arr.shape != (n, 3):
            raise _invalid(name, f"`{name}`: expected an ({n}, 3) float array, got shape {arr.shape}")
        bad = ~np.isfinite(arr)
        if bad.any():
            # An argument error, refused before any point moves (and the
            # trial kept), as the local class refuses it.
            i, k = (int(x) for x in np.argwhere(bad)[0])
            v = arr[i, k]
            text = "NaN" if np.isnan(v) else ("inf" if v > 0 else "-inf")
            err = _invalid(f"{name}[{i}, {k}]",
                           f"invalid value for `{name}[{i}, {k}]`: {text}: the strain increment of material point {i} "
                           "must be finite (an argument error: cutting the step does not help)")
            err.point = i
            raise err
        return arr

    def integrate(self, de: Any, tangent: bool = True) -> Tuple[np.ndarray, Optional[np.ndarray]]:
        """Integrate every point from its committed state by its own strain
        increment: ``de`` is an ``(n, 3)`` float array of ``[d11, d22, d12]``.

        Returns ``(stress, D)`` as :meth:`hbond.MaterialPoints.integrate`:
        the trial stresses ``(n, 3)`` [Pa] and, with ``tangent``, the
        consistent tangents ``(n, 3, 3)``, else ``None``. Every partition
        integrates its slice at once on its worker. Raises
        :class:`HbondError` with ``point`` (the global index of the first
        failed point) and ``step_factor`` when a point fails, and with
        ``point`` and ``step_factor = None`` for a NaN or infinite increment
        (no step factor helps); the committed state is then unchanged.
        """
        if not isinstance(tangent, (bool, np.bool_)):
            raise TypeError(f"'{type(tangent).__name__}' object is not an instance of 'bool'")
        with self._lock:
            arr = self._increments(de)
            tangent = bool(tangent)
            calls = {p.k: (np.array(arr[p.start:p.stop], dtype=np.float64, order="C"), tangent)
                     for p in self._parts}
            results, failures = self._apply("integrate", calls)
            if failures:
                raise self._point_error(*failures[0])
            stress = np.concatenate([results[k][1] for k in range(len(self._parts))])
            if not tangent:
                return stress, None
            return stress, np.concatenate([results[k][2] for k in range(len(self._parts))])

    def locate_jump(self, to: Any, start: Any = None, bisections: int = 30, edge: str = "first") -> np.ndarray:
        """The brittle jump of each point along the increments ``start + s (to
        - start)`` (``start=None``: ``s to``) from the committed state, as
        :meth:`hbond.MaterialPoints.locate_jump`, bit for bit: an ``(n,)``
        array of the fractions ``s`` just past each point's first new event
        (``edge="first"``) or its whole jump (``edge="last"``), NaN where
        there is none. Every partition searches its points at once
        on its worker; only the fractions come back. The trial state is
        discarded and :attr:`trial_events` kept. A point that cannot be
        integrated raises :class:`HbondError` with its global ``point``."""
        if isinstance(bisections, bool) or not isinstance(bisections, (int, np.integer)):
            raise TypeError(f"'{type(bisections).__name__}' object cannot be interpreted as an integer")
        if not 0 <= bisections <= 64:
            raise _invalid("bisections", f"invalid value for `bisections`: {bisections}: must lie between 0 and 64 "
                                         "(64 halvings already narrow the bracket below the resolution of a float)")
        if edge not in ("first", "last"):
            raise _invalid("edge", f'invalid value for `edge`: {edge!r}: expected "first" or "last"')
        with self._lock:
            arr = self._increments(to, "to")
            first = None if start is None else self._increments(start, "start")
            self._settle()
            calls = {p.k: ("locate_jump", (np.array(arr[p.start:p.stop], order="C"),
                                           None if first is None else np.array(first[p.start:p.stop], order="C"),
                                           int(bisections), edge))
                     for p in self._parts}
            results = self._run("locate_jump", calls)
            self._pending = False
            for k in range(len(self._parts)):
                if results[k][0] == "failed":
                    raise self._point_error(k, results[k])
            return np.concatenate([results[k][1] for k in range(len(self._parts))])

    def update(self) -> None:
        """Make the trial state of the last successful :meth:`integrate` the
        committed state of every point (``s0 ← s1``). Raises
        :class:`HbondError` when there is none (not integrated yet, failed,
        reverted or already updated). It makes no round trip: each partition
        commits at the start of its next call, and every ``snapshot_every``
        commits sends the snapshot the client keeps of it."""
        with self._lock:
            self._settle()
            if not self._pending:
                raise HbondError("nothing to update: no successful integrate() since the last update() or revert()")
            self._check_scheduler("update")
            snapshot = self._commits + 1 >= self._snapshot_every
            for p in self._parts:
                p.ops.append(("update",))
                self._deferred[p.k] = snapshot
            self._commits = 0 if snapshot else self._commits + 1
            self._pending = False
            self._state = None
            if self._rebalance_due:
                self._rebalance_due = False
                self._rebalance()

    def revert(self) -> None:
        """Discard the trial state (``s1``); the committed state is unchanged."""
        with self._lock:
            self._settle()
            self._pending = False

    def __len__(self) -> int:
        return self._n

    def _committed(self) -> Dict[str, np.ndarray]:
        with self._lock:
            self._settle()
            if self._state is None:
                parts = self._run("state", {p.k: ("state", ()) for p in self._parts})
                self._state = {name: _read_only(np.concatenate([parts[k][name] for k in range(len(self._parts))]))
                               for name in parts[0]}
            return self._state

    @property
    def stress(self) -> np.ndarray:
        """The committed stresses ``(n, 3)`` [Pa], read-only."""
        return self._committed()["stress"]

    @property
    def strain(self) -> np.ndarray:
        """The committed strains ``(n, 3)``, read-only."""
        return self._committed()["strain"]

    @property
    def volume(self) -> np.ndarray:
        """The committed volumes ``V0 det(I - strain)`` ``(n,)``, read-only."""
        return self._committed()["volume"]

    @property
    def failure_ratio(self) -> np.ndarray:
        """The bond failure ratio of each point ``(n,)``, read-only."""
        return self._committed()["failure_ratio"]

    @property
    def active_fraction(self) -> np.ndarray:
        """The weight fraction of cells that carry stress, per point ``(n,)``, read-only."""
        return self._committed()["active_fraction"]

    @property
    def trial_events(self) -> np.ndarray:
        """The number of cells of each point ``(n,)`` whose bonds failed or
        that collapsed in the last :meth:`integrate` (0 before any), as
        :attr:`hbond.MaterialPoints.trial_events`; kept on the client."""
        with self._lock:
            self._settle()
            return _read_only(np.concatenate(self._events))

    @property
    def strength_factor(self) -> np.ndarray:
        """The factor on the three bond strengths of each point ``(n,)`` (1
        by default). Set it with an ``(n,)`` array of finite positive
        numbers; it takes effect at the next :meth:`integrate` and discards
        the trial."""
        return self._committed()["strength_factor"]

    @strength_factor.setter
    def strength_factor(self, value: Any) -> None:
        with self._lock:
            arr = np.asarray(value, "float64")
            if arr.ndim != 1:
                raise _invalid("strength_factor", "`strength_factor`: expected an (n,) float array")
            if arr.size != self._n:
                raise _invalid("strength_factor", f"invalid value for `strength_factor`: {arr.size} values: "
                                                  f"needs one factor per point ({self._n})")
            bad = np.flatnonzero(~(np.isfinite(arr) & (arr > 0)))
            if bad.size:
                # The local class's message for the value, at its global index.
                i = int(bad[0])
                field = f"strength_factor[{i}]"
                try:
                    self._probe_points().strength_factor = arr[i:i + 1]
                except HbondError as e:
                    raise _invalid(field, str(e).replace("`strength_factor[0]`", f"`{field}`")) from None
                raise _invalid(field, f"invalid value for `{field}`: {arr[i]}: must be finite and positive")
            self._apply("set_strength_factor", {p.k: (np.array(arr[p.start:p.stop]),) for p in self._parts})

    def _probe_points(self) -> Any:
        if self._probe is None:
            self._probe = MaterialPoints(1, self._material, self._fabric, self._numerics)
        return self._probe

    @property
    def material(self) -> Dict[str, Any]:
        """The material, as a dict of the scene format (strengths before the points' factors)."""
        return dict(self._material)

    @property
    def fabric(self) -> Dict[str, Any]:
        """The fabric, as a dict of the scene format."""
        return dict(self._fabric)

    @property
    def numerics(self) -> Dict[str, Any]:
        """The numerics, as a dict of the scene format (``threads`` 0: each
        partition uses its worker's threads)."""
        return dict(self._numerics)

    # -- the layout and the faults -------------------------------------------------

    @property
    def client(self) -> Any:
        """The ``dask.distributed.Client``."""
        return self._client

    @property
    def layout(self) -> List[Tuple[int, int, Optional[str]]]:
        """Each partition's points and worker: ``(start, stop, worker address)``."""
        return [(p.start, p.stop, p.address) for p in self._parts]

    @property
    def recoveries(self) -> List[Recovery]:
        """The partitions rebuilt after a lost worker, in order:
        ``Recovery(call, partition, lost, worker)``."""
        return list(self._recoveries)

    def close(self) -> None:
        """Release the partitions' actors (the workers drop their points).
        The object is unusable afterwards; :meth:`to_bytes` first keeps the state."""
        with self._lock:
            for p in self._parts:
                p.fut = p.actor = None
            self._closed = True

    def __enter__(self) -> "DistributedMaterialPoints":
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()

    # -- snapshots ------------------------------------------------------------------

    def to_bytes(self) -> bytes:
        """The committed state of every point as bytes (a magic, a format
        version and a checksum around each partition's
        :meth:`hbond.MaterialPoints.to_bytes`); :meth:`from_bytes` restores
        it on a client. When the scheduler is lost, the state is rebuilt on
        this machine from the client's snapshots."""
        with self._lock:
            try:
                self._settle()
                parts = self._run("to_bytes", {p.k: ("to_bytes", ()) for p in self._parts})
                blobs = [parts[k] for k in range(len(self._parts))]
            except HbondError:
                if self._closed or self._client.status == "running":
                    raise
                if self._inflight is not None and self._inflight[1] != "integrate":
                    raise HbondError(
                        f"to_bytes(): the Dask scheduler at {self._scheduler} was lost during `{self._inflight[1]}`, "
                        "so which partitions committed it is unknown; the state before it cannot be told "
                        "from the state after") from None
                log.warning("hbond: the Dask scheduler at %s is lost; rebuilding the committed state "
                            "on this machine from the client's snapshots", self._scheduler)
                blobs = [_local_partition(p.snap, p.ops, f"partition {p.k}").to_bytes() for p in self._parts]
            header = {"n": self._n, "bounds": [[p.start, p.stop] for p in self._parts],
                      "material": self._material, "fabric": self._fabric, "numerics": self._numerics,
                      "hbond": hbond.__version__}
            head = json.dumps(header).encode()
            body = b"".join([struct.pack("<I", len(head)), head]
                            + [struct.pack("<Q", len(b)) + b for b in blobs])
            total = _HEAD.size + len(body)
            return _HEAD.pack(_MAGIC, _VERSION, 0, total, hashlib.blake2b(body, digest_size=16).digest()) + body

    @staticmethod
    def from_bytes(data: bytes, client: Any = None, *, snapshot_every: int = 20,
                   timeout: float = 60.0) -> "DistributedMaterialPoints":
        """Distributed points from :meth:`to_bytes`, on ``client`` (by default
        the current Dask client), with the partitions they were saved with.
        Raises :class:`HbondError` for truncated, garbled or wrong-version
        bytes."""
        distributed = _need_distributed()
        data = bytes(data)
        if not data.startswith(_MAGIC):
            if data.startswith(b"HBONDSNP"):
                raise HbondError("an hbond snapshot of material points (MaterialPoints.to_bytes), expected one of "
                                 "distributed material points (DistributedMaterialPoints.to_bytes)")
            raise HbondError('not an hbond distributed snapshot (the bytes do not start with "HBONDDMP")')
        if len(data) < _HEAD.size:
            raise HbondError(f"truncated hbond distributed snapshot: {len(data)} bytes, at least {_HEAD.size} expected")
        _, version, _, total, checksum = _HEAD.unpack_from(data)
        if version != _VERSION:
            raise HbondError(f"hbond distributed snapshot format version {version}, "
                             f"this build reads version {_VERSION}")
        if len(data) < total:
            raise HbondError(f"truncated hbond distributed snapshot: {len(data)} bytes, {total} expected")
        if len(data) > total:
            raise HbondError(f"hbond distributed snapshot followed by {len(data) - total} unexpected bytes")
        body = data[_HEAD.size:]
        if hashlib.blake2b(body, digest_size=16).digest() != checksum:
            raise HbondError("corrupted hbond distributed snapshot: checksum mismatch")
        try:
            (hl,) = struct.unpack_from("<I", body)
            header = json.loads(body[4:4 + hl])
            at = 4 + hl
            blobs = []
            for _ in header["bounds"]:
                (bl,) = struct.unpack_from("<Q", body, at)
                blobs.append(body[at + 8:at + 8 + bl])
                at += 8 + bl
            bounds = [(int(a), int(b)) for a, b in header["bounds"]]
            n = int(header["n"])
        except (ValueError, KeyError, TypeError, struct.error) as e:
            raise HbondError(f"corrupted hbond distributed snapshot: {e}") from None
        if client is None:
            try:
                client = distributed.get_client()
            except ValueError:
                raise HbondError("DistributedMaterialPoints.from_bytes: no Dask client; give one "
                                 "(from_bytes(data, client)) or create one first") from None
        self = DistributedMaterialPoints.__new__(DistributedMaterialPoints)
        self._setup(client, snapshot_every, timeout)
        self._material, self._fabric, self._numerics = header["material"], header["fabric"], header["numerics"]
        self._n = n
        self._parts = [_Part(k, a, b) for k, (a, b) in enumerate(bounds)]
        self._events = [np.zeros(b - a, dtype=np.int64) for a, b in bounds]
        for p, blob in zip(self._parts, blobs):
            p.snap = blob
        self._wait_for_workers("DistributedMaterialPoints.from_bytes()")
        order = sorted(self._living())
        self._place([p.k for p in self._parts], "DistributedMaterialPoints.from_bytes()",
                    prefer={p.k: order[p.k % len(order)] for p in self._parts})
        return self

    def __reduce__(self) -> Tuple[Any, Tuple[bytes]]:
        return (_from_bytes, (self.to_bytes(),))

    def copy(self) -> "DistributedMaterialPoints":
        """An independent deep copy on the same client and layout, trial
        state included (made from the client's records, without a round
        trip to the partitions)."""
        with self._lock:
            self._settle()
            other = DistributedMaterialPoints.__new__(DistributedMaterialPoints)
            other._setup(self._client, self._snapshot_every, self._timeout)
            other._material, other._fabric, other._numerics = self._material, self._fabric, self._numerics
            other._probe, other._n = self._probe, self._n
            other._parts = []
            for p in self._parts:
                q = _Part(p.k, p.start, p.stop)
                q.snap, q.ops = p.snap, list(p.ops)
                other._parts.append(q)
            other._events = [e.copy() for e in self._events]
            other._pending, other._commits, other._state = self._pending, self._commits, self._state
            other._place([p.k for p in self._parts], "copy()", prefer={p.k: p.address for p in self._parts})
            return other

    def __copy__(self) -> "DistributedMaterialPoints":
        return self.copy()

    def __deepcopy__(self, memo: Any) -> "DistributedMaterialPoints":
        return self.copy()

    def __repr__(self) -> str:
        return (f"hbond.DistributedMaterialPoints(n={self._n}, directions={self._fabric.get('directions')}, "
                f"partitions={len(self._parts)}, scheduler={self._scheduler})")


def _from_bytes(data: bytes) -> DistributedMaterialPoints:
    """Unpickle: the points on the current Dask client."""
    return DistributedMaterialPoints.from_bytes(data)


# Public as hbond.DistributedMaterialPoints (and pickled by that name).
DistributedMaterialPoints.__module__ = "hbond"
