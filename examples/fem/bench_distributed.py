"""What `hbond.DistributedMaterialPoints` costs and gains against the local
`hbond.MaterialPoints` (docs/distributed.md, "Speed").

    python examples/fem/bench_distributed.py [--points 3200] [--directions 90] [--rounds 5] [--steps 6] [--direct]

Measurements on a `LocalCluster` of 2 one-thread worker processes, every
distributed call timed side by side with the local one (alternately first)
along the same loading path, so that both do the same work:

1. `integrate` with the tangent on `--points` points: 2 workers against one
   local thread (`numerics={"threads": 1}`), and, for reference, the local
   points on every core (`threads` 0: what the machine's free cores give);
   the cost of a snapshot (a load step with `snapshot_every=1` against the
   default 20);
2. the fixed cost of one call: `integrate` on 2 points;
3. the point count from which the 2 workers beat one thread: the same
   measurement for 50 to `--points` points.

Each load step is integrated twice (a predictor and the increment, as a
Newton iteration does) and committed. The figures are medians over the
calls: the machine's other jobs make single calls noisy. The results are
checked equal bit for bit on the way. `--direct` makes the client call the
workers directly (`Client(direct_to_workers=True)`) instead of through the
scheduler.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from typing import Any, Dict, List, Sequence

import numpy as np

import hbond


def increment(n: int, k: int) -> np.ndarray:
    """A biaxial load step with a little shear, different at every point, that breaks bonds."""
    i = np.arange(n)
    de = np.stack([5e-4 * (1 + 0.05 * (i % 7)), np.full(n, -1.6e-4), 6e-5 * (i % 3)], axis=1)
    return de * (1 + 0.01 * k)


def side_by_side(client: Any, n: int, directions: int, steps: int, rounds: int, all_cores: bool = False,
                 snapshot_every: int = 20) -> Dict[str, List[float]]:
    """Seconds per `integrate` call (with the tangent) of each way along the
    same path (`integrate ...`), per load step of two integrations and a
    commit (`step ...`), and per construction (`build ...`)."""
    kw = {"fabric": {"directions": directions}, "pressure": 1e5, "steps": 20}
    t: Dict[str, List[float]] = {}
    for r in range(rounds):
        ways: Dict[str, Any] = {}
        t0 = time.perf_counter()
        ways["local 1 thread"] = hbond.MaterialPoints(n, numerics={"threads": 1}, **kw)
        t1 = time.perf_counter()
        ways["2 workers"] = hbond.DistributedMaterialPoints(client, n, numerics={"threads": 1}, partitions=2,
                                                            snapshot_every=snapshot_every, **kw)
        t.setdefault("build local 1 thread", []).append(t1 - t0)
        t.setdefault("build 2 workers", []).append(time.perf_counter() - t1)
        if all_cores:
            ways["local all cores"] = hbond.MaterialPoints(n, numerics={"threads": 0}, **kw)
        names = list(ways)
        for k in range(steps):
            order = names if (k + r) % 2 == 0 else names[::-1]
            out: Dict[str, Any] = {}
            for name in order:
                p, t0 = ways[name], time.perf_counter()
                for de in (0.5 * increment(n, k), increment(n, k)):
                    t1 = time.perf_counter()
                    out[name] = p.integrate(de)
                    t.setdefault(f"integrate {name}", []).append(time.perf_counter() - t1)
                p.update()
                t.setdefault(f"step {name}", []).append(time.perf_counter() - t0)
            ref = out["local 1 thread"]
            for name, (s, d) in out.items():
                assert s.tobytes() == ref[0].tobytes() and d.tobytes() == ref[1].tobytes(), name
        ways["2 workers"].close()
    return t


def cpu_per_call(client: Any, n: int, directions: int, steps: int) -> Dict[str, Any]:
    """CPU seconds per `integrate` call (the steps of `side_by_side`, each
    way alone): of the local process for one thread, and of each worker
    process and of the client's process (with the scheduler of a
    `LocalCluster`) for the 2 workers. Unlike wall times, these do not
    depend on what else the machine runs."""
    kw = {"fabric": {"directions": directions}, "pressure": 1e5, "steps": 20}
    local = hbond.MaterialPoints(n, numerics={"threads": 1}, **kw)
    dist = hbond.DistributedMaterialPoints(client, n, numerics={"threads": 1}, partitions=2, **kw)
    calls = 2 * steps

    def drive(p: Any) -> None:
        for k in range(steps):
            for de in (0.5 * increment(n, k), increment(n, k)):
                p.integrate(de)
            p.update()

    c0 = time.process_time()
    drive(local)
    out: Dict[str, Any] = {"local": (time.process_time() - c0) / calls}
    dist.stress  # noqa: B018 - the construction's last round trips, out of the count
    w0, c0 = client.run(time.process_time), time.process_time()
    drive(dist)
    dist.stress  # noqa: B018 - the last commit
    client_cpu, w1 = time.process_time() - c0, client.run(time.process_time)
    out["workers"] = sorted((w1[a] - w0[a]) / calls for a in w0)
    out["client"] = client_cpu / calls
    dist.close()
    return out


def med(x: Sequence[float]) -> float:
    return statistics.median(x)


def ms(x: float) -> str:
    return f"{1e3 * x:.1f} ms"


def main(argv: Sequence[str] = ()) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", type=int, default=3200)
    ap.add_argument("--directions", type=int, default=90)
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--steps", type=int, default=6)
    ap.add_argument("--direct", action="store_true",
                    help="Client(direct_to_workers=True): the calls go to the workers, not through the scheduler")
    a = ap.parse_args(argv)

    from dask.distributed import Client, LocalCluster

    print(f"hbond {hbond.__version__}, {os.cpu_count()} cores, load average {os.getloadavg()[0]:.1f} "
          f"before; client direct_to_workers={a.direct}", flush=True)
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0",
                      silence_logs=40) as cluster, Client(cluster, direct_to_workers=a.direct or None) as client:
        client.wait_for_workers(2)

        t = side_by_side(client, a.points, a.directions, a.steps, a.rounds, all_cores=True)
        one = med(t["integrate local 1 thread"])
        print(f"\n1. integrate with the tangent, {a.points} points x {a.directions} directions "
              f"({len(t['integrate 2 workers'])} calls each, medians):")
        for name in ("local 1 thread", "local all cores", "2 workers"):
            x = med(t[f"integrate {name}"])
            print(f"   {name:16s} {ms(x):>10s}   speed-up over one thread {one / x:.2f}")
        step1, step2 = med(t["step local 1 thread"]), med(t["step 2 workers"])
        print(f"   a load step (2 integrations and a commit): local 1 thread {ms(step1)}, 2 workers {ms(step2)} "
              f"(speed-up {step1 / step2:.2f})")
        print(f"   construction: local {ms(med(t['build local 1 thread']))}, "
              f"2 workers {ms(med(t['build 2 workers']))}")
        c = cpu_per_call(client, a.points, a.directions, a.steps)
        print(f"   CPU per integrate call: local 1 thread {ms(c['local'])}; 2 workers "
              f"{' and '.join(ms(w) for w in c['workers'])} (half the local work: {ms(c['local'] / 2)}), "
              f"client and scheduler {ms(c['client'])}")
        s = side_by_side(client, a.points, a.directions, a.steps, 2, snapshot_every=1)
        size = len(hbond.MaterialPoints(1, fabric={"directions": a.directions}).to_bytes()) * a.points
        extra = med(s["step 2 workers"]) - med(s["step local 1 thread"]) - (step2 - step1)
        print(f"   a snapshot of every partition ({size / 1e6:.0f} MB to the client, every snapshot_every "
              f"commits): {ms(extra)} more on the step that carries it")

        f = side_by_side(client, 2, 12, 10, 2)
        fixed = med(f["integrate 2 workers"])
        print(f"\n2. the fixed cost of one call (2 points x 12 directions, {len(f['integrate 2 workers'])} calls): "
              f"integrate {ms(fixed)} (local {ms(med(f['integrate local 1 thread']))})")

        print("\n3. 2 workers against one thread by the number of points (integrate, medians):")
        print("   points   local 1 thread   2 workers   speed-up")
        rows = []
        n = 50
        while n <= a.points:
            b = side_by_side(client, n, a.directions, 4, 2)
            x, y = med(b["integrate local 1 thread"]), med(b["integrate 2 workers"])
            rows.append((n, x, y))
            print(f"   {n:6d}   {ms(x):>14s}   {ms(y):>9s}   {x / y:8.2f}", flush=True)
            n *= 2
        even = next((n for n, x, y in rows if y < x), None)
        print(f"   measured: the 2 workers are faster from about {even} points" if even else
              "   measured: the 2 workers are not faster up to this point count")
        # With two free cores a call would cost fixed + a n / 2 against a n locally.
        per_point = one / a.points
        print(f"   with two free cores (fixed cost + half the local time) they would be from "
              f"2 x {ms(fixed)} / {1e6 * per_point:.1f} us per point = {2 * fixed / per_point:.0f} points")
    print(f"\nload average {os.getloadavg()[0]:.1f} after")


if __name__ == "__main__":
    main(sys.argv[1:])
