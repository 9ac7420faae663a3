"""Runs per second of hbond.sweep on this machine, side by side in one run:
one thread, the local thread pool (no client), and a LocalCluster of two
worker processes of one thread each. The figures of docs/distributed.md.

    .venv/bin/python docs/figures/distributed_throughput.py
"""

import concurrent.futures
import os
import statistics
import time

import numpy as np
from dask.distributed import Client, LocalCluster

import hbond


def main(runs=40, rounds=7):
    # The paper's bonded biaxial test: 360 directions, 1100 steps.
    scene = hbond.default_scene().to_dict()
    scene["output"] = {"every": 1, "track_orientations_deg": []}
    grid = {"fabric.opening_angle_deg": list(np.linspace(44.0, 50.0, runs))}
    rates = {"1 thread": [], "threads": [], "LocalCluster": []}
    frames = {}
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0") as cluster, \
            Client(cluster) as client, concurrent.futures.ThreadPoolExecutor(1) as one:
        hbond.sweep(scene, {"fabric.opening_angle_deg": [46, 47, 48, 49]}, client=client)  # start the workers
        for _ in range(rounds):
            for name, c in [("1 thread", one), ("threads", None), ("LocalCluster", client)]:
                t0 = time.perf_counter()
                frames[name] = hbond.sweep(scene, grid, client=c)
                rates[name].append(runs / (time.perf_counter() - t0))
    cols = [c for c in frames["threads"].columns if c != "wall_time_s"]
    same = all(frames[n][cols].equals(frames["1 thread"][cols]) for n in frames)
    base = statistics.median(rates["1 thread"])
    print(f"{os.cpu_count()} cores; {runs} runs of the default scene, median of {rounds} rounds; "
          f"identical rows: {same}")
    print(f"  one run alone: {statistics.median(frames['1 thread']['wall_time_s']):.3f} s")
    for name, r in rates.items():
        m = statistics.median(r)
        print(f"  {name:13} {m:6.1f} runs/s   {m / base:4.2f} × one thread")


if __name__ == "__main__":
    main()
