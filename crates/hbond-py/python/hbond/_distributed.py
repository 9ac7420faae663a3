"""Sweeps, calibrations and ensembles: many runs, on threads or as Dask tasks.

One run of hbond takes a fraction of a second, so parameter sweeps,
calibrations against a laboratory curve and Monte Carlo ensembles are
throughput jobs. :func:`sweep`, :func:`calibrate` and :func:`ensemble` run
their runs on a local thread pool (``hbond.run`` releases the GIL) or, given
a ``dask.distributed.Client``, as one Dask task per run: the same code on a
laptop, a ``LocalCluster`` or a cluster through dask-jobqueue
(docs/distributed.md). Results are identical bit for bit either way, and a
worker lost mid-way only makes Dask run its tasks again.

The combinations, their validation, labels and rows are the sweep core of
the ``hbond sweep`` command (``hbond_io::sweep``), so ``hbond.sweep`` gives
the rows of its ``sweep.csv``. ``pip install hbond[distributed]`` brings
dask, distributed, pandas and scipy.
"""

from __future__ import annotations

import concurrent.futures
import contextlib
import dataclasses
import importlib
import itertools
import math
import os
import sys
import time
import uuid
from typing import Any, Callable, Dict, Iterable, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

# The native module's types are declared in hbond/__init__.pyi.
from hbond import _hbond
from hbond._hbond import HbondError, Result, Scene  # type: ignore[import-not-found]

#: ``progress=``: ``True`` for a line on standard error, or a callable
#: ``progress(done, total)`` called as each run finishes.
Progress = Union[bool, Callable[[int, int], None]]

_METHODS = ("least_squares", "differential_evolution")


def _need(module: str, what: str) -> Any:
    try:
        return importlib.import_module(module)
    except ImportError as e:
        raise ImportError(
            f"hbond.{what} needs {module}, which is not installed: `pip install hbond[distributed]`"
        ) from e


#: A run's outcome: its row (``row[column]``; a row of ``sweep.csv``) and
#: its :class:`hbond.Result` when kept.
_Outcome = Tuple[Any, Optional[Result]]


def _task(scene: Scene, combination: Tuple[int, str, str, List[str]], keep: bool) -> _Outcome:
    """One run of a sweep: a job of the thread pool."""
    return _hbond._sweep_run(scene, combination, keep)


def _batch(items: List[Tuple[Tuple[int, str, str, List[str]], Scene]], keep: bool) -> List[_Outcome]:
    """A few runs of a sweep, one after the other: a Dask task."""
    return [_hbond._sweep_run(scene, combination, keep) for combination, scene in items]


class _Progress:
    """Reports ``done/total`` runs: a callable, or a line on standard error."""

    def __init__(self, progress: Progress, total: int, what: str, done: int = 0) -> None:
        self.call = progress if callable(progress) else None
        self.show = progress is True
        self.total, self.what = total, what
        # `done` runs finished before (a resumed sweep): counted, not timed.
        self.done, self.bad, self.before = done, 0, done
        self.t0 = self.last = time.perf_counter()
        self.tty = self.show and sys.stderr.isatty()

    def tick(self, row: Any) -> None:
        self.done += 1
        self.bad += row["status"] != "completed"
        if self.call is not None:
            self.call(self.done, self.total)
        if not self.show:
            return
        now = time.perf_counter()
        if not self.tty and now - self.last < 5.0 and self.done < self.total:
            return
        self.last = now
        el = now - self.t0
        left = el * (self.total - self.done) / max(1, self.done - self.before)
        line = (f"{self.what}: {self.done}/{self.total} runs ({self.bad} did not complete), "
                f"{el:.1f} s, about {left:.0f} s left")
        end = "\n" if not self.tty or self.done == self.total else ""
        print(("\r" if self.tty else "") + line, end=end, file=sys.stderr, flush=True)


class _Runner:
    """Runs tasks on a Dask client, on an executor, or on a local thread pool."""

    def __init__(self, client: Any) -> None:
        self.client = client
        self.own: Optional[concurrent.futures.ThreadPoolExecutor] = None
        self.dask = client is not None and not isinstance(client, concurrent.futures.Executor)
        if self.dask and not (hasattr(client, "map") and hasattr(client, "gather")):
            raise HbondError(
                f"client: a {type(client).__name__} is not a dask.distributed.Client "
                "(nor a concurrent.futures.Executor); give one, or None for local threads"
            )
        self.runs = 0

    def __enter__(self) -> "_Runner":
        return self

    def __exit__(self, *exc: Any) -> None:
        if self.own is not None:
            self.own.shutdown(wait=True, cancel_futures=True)

    def _pool(self) -> concurrent.futures.Executor:
        if isinstance(self.client, concurrent.futures.Executor):
            return self.client
        if self.own is None:
            self.own = concurrent.futures.ThreadPoolExecutor(max_workers=os.cpu_count() or 1)
        return self.own

    def run(self, planned: Sequence[Tuple[Any, ...]], keep: bool, progress: Optional[_Progress] = None,
            finished: Optional[Callable[[_Outcome], None]] = None) -> List[_Outcome]:
        """Run every planned combination; the outcomes in their order.

        ``finished(outcome)`` is called as each run finishes, in the order
        they finish, before ``progress`` counts it.
        """
        out: List[Any] = [None] * len(planned)
        args = [((run, d, label, list(values)), scene) for run, d, label, values, scene in planned]
        self.runs += len(args)
        if self.dask:
            dd = _need("distributed", "sweep with a client")
            # A few tasks per worker thread: enough to balance the load and to
            # lose little with a worker, few enough that Dask's overhead per
            # task (milliseconds) stays small beside runs of milliseconds.
            threads = max(1, sum(self.client.nthreads().values()))
            size = max(1, math.ceil(len(args) / (4 * threads)))
            chunks = [args[i:i + size] for i in range(0, len(args), size)]
            token = uuid.uuid4().hex[:8]
            futures = self.client.map(_batch, chunks, keep=keep, pure=False,
                                      key=[f"hbond-runs-{token}-{i}" for i in range(len(chunks))])
            index = {f.key: i * size for i, f in enumerate(futures)}
            try:
                # with_results: the results come in the background, not one round trip each.
                for fut, values in dd.as_completed(futures, with_results=True):
                    for j, value in enumerate(values):
                        out[index[fut.key] + j] = value
                        if finished is not None:
                            finished(value)
                        if progress is not None:
                            progress.tick(value[0])
            finally:
                for f in futures:
                    f.release()
            return out
        pool = self._pool()
        jobs = {pool.submit(_task, s, c, keep): i for i, (c, s) in enumerate(args)}
        try:
            for fut in concurrent.futures.as_completed(jobs):
                i = jobs[fut]
                out[i] = fut.result()
                if finished is not None:
                    finished(out[i])
                if progress is not None:
                    progress.tick(out[i][0])
        except BaseException:
            for f in jobs:
                f.cancel()
            raise
        return out


def _axes(grid: Any) -> Tuple[List[Tuple[List[str], List[List[Any]]]], List[List[List[Any]]]]:
    """The axes of a grid, ``(keys, points)`` each; and the points' Python values."""
    if not isinstance(grid, Mapping):
        raise HbondError(
            f"grid: a {type(grid).__name__} is not a grid; give a dict of dotted scene paths to lists "
            "of values, e.g. {'fabric.opening_angle_deg': [45, 47, 50]}")
    if not grid:
        raise HbondError(
            "grid: empty; give at least one dotted scene path with its values, "
            "e.g. {'fabric.opening_angle_deg': [45, 47, 50]}")
    axes = []
    for key, values in grid.items():
        if isinstance(key, str):
            keys = [key]
        elif isinstance(key, tuple) and key and all(isinstance(k, str) for k in key):
            keys = list(key)
        else:
            raise HbondError(
                f"grid: the key {key!r} is neither a dotted scene path nor a tuple of them (linked paths)")
        name = ",".join(keys)
        if hasattr(values, "tolist") and not isinstance(values, (str, bytes)):
            values = values.tolist()
        if isinstance(values, (str, bytes, Mapping)) or not isinstance(values, Iterable):
            raise HbondError(f"`{name}`: {values!r} is not a list of values; give e.g. [{values!r}]")
        values = list(values)
        if not values:
            raise HbondError(f"`{name}`: no values; give at least one")
        points = []
        for v in values:
            if len(keys) > 1 and isinstance(v, tuple):
                points.append(list(v))
            else:
                points.append([v] * len(keys))
        axes.append((keys, points))
    return axes, [points for _, points in axes]


def _frame(pd: Any, keys: List[str], python_points: List[List[List[Any]]],
           outcomes: List[_Outcome], keep: bool) -> Any:
    """The DataFrame of a sweep: ``run``, ``label``, the parameters, the row, ``result``."""
    records = []
    for combo, (row, result) in zip(itertools.product(*python_points), outcomes):
        rec: Dict[str, Any] = {"run": row["run"], "label": row["label"]}
        rec.update(zip(keys, itertools.chain.from_iterable(combo)))
        rec.update((c, row[c]) for c in _hbond._sweep_columns())
        if keep:
            rec["result"] = result
        records.append(rec)
    columns = ["run", "label", *keys, *_hbond._sweep_columns()] + (["result"] if keep else [])
    return pd.DataFrame.from_records(records, columns=columns)


def sweep(scene: Any, grid: Mapping[Any, Any], client: Any = None, keep: str = "summary",
          progress: Progress = False, out: Union[str, "os.PathLike[str]", None] = None,
          force: bool = False, resume: bool = False) -> Any:
    """Run ``scene`` for every combination of ``grid``; one DataFrame row per run.

    ``grid`` maps dotted scene paths (as ``hbond sweep --set``) to lists of
    values, swept over their Cartesian product, the last path varying
    fastest: ``{"material.bond.strength.shear": [6e5, 8e5],
    "fabric.opening_angle_deg": [45, 47, 50]}`` is 6 runs. A key that is a
    tuple of paths links them (as ``hbond sweep --link``): they move
    together as one axis, each value going to every path, or a tuple value
    giving one value per path: ``{("stages[0].pressure",
    "stages[1].lateral_stress"): [1e5, 2e5, 4e5]}``. A ``str`` value is
    read as YAML, as on the command line. ``scene`` is anything
    :class:`hbond.Scene` accepts.

    Every combination is validated before any run; an invalid one (an
    unknown path, a value out of range) raises :class:`hbond.HbondError`
    listing every invalid combination, naming the path, the value and the
    reason. A run that fails (a stage that cannot be held) is a row with
    its ``status`` and ``message``, and the others go on.

    Without a ``client`` the runs go on local threads (``hbond.run``
    releases the GIL); with a ``dask.distributed.Client`` every run is a
    task (a ``concurrent.futures.Executor`` works too). The results are
    identical bit for bit either way; a lost worker's runs are run again.

    Returns a pandas DataFrame in run order: ``run``, ``label``, one column
    per path, then the columns of the CLI's ``sweep.csv``: ``status``,
    ``peak_q`` [Pa], ``peak_eps11``, ``peak_eps11_stage``, ``final_q``,
    ``final_eps11``, ``final_eps_v``, ``final_bond_failure_ratio``,
    ``failed_compression``, ``failed_traction``, ``failed_shear``,
    ``failures_total``, ``steps``, ``directions`` (the count run, the one
    ``fabric.directions: auto`` chose), ``wall_time_s`` and ``message`` (a
    figure a run does not have is NaN). ``keep="result"`` adds a column
    ``result`` of :class:`hbond.Result`. ``progress=True`` prints the runs
    done on standard error; a callable gets ``(done, total)``.

    ``out=DIR`` writes the sweep as ``hbond sweep -o DIR`` does, while it
    runs: ``DIR/sweep.csv`` gets each run's row, flushed, as the run
    finishes (in the order they finish; rewritten in run order at the
    end), and ``DIR/sweep.yaml`` records the grid and the scene. With
    ``keep="result"`` each run's files also go into its own directory
    (``DIR/000_shear=...``, the files of ``hbond run``). An interrupted or
    killed sweep keeps the rows of its finished runs: ``resume=True`` goes
    on with it, running only the runs without a row (or whose row says
    ``interrupted``), after checking that the grid and the scene are those
    of ``DIR`` (an :class:`hbond.HbondError` names what differs); the
    returned DataFrame is that of a sweep never stopped (the rows read back
    are bit for bit those written; ``wall_time_s`` is each run's own). A
    ``DIR`` that holds a sweep or a run is refused unless ``resume=True``
    or ``force=True`` (which removes the files of that sweep and its runs,
    and no other); ``resume=True`` on a new directory starts the sweep.
    A sweep of ``hbond sweep`` resumes the same way when the grid gives
    its values as the same text (``["6e5", "8e5"]``, as on the command
    line), since they name its runs.
    """
    pd = _need("pandas", "sweep")
    if keep not in ("summary", "result"):
        raise HbondError(f"keep: `{keep}` is not one of `summary`, `result`")
    axes, python_points = _axes(grid)
    keys, planned = _hbond._sweep_plan(scene, axes)
    kept = keep == "result"
    sink = None if out is None else _hbond._sweep_out(os.fspath(out), scene, axes, kept, force, resume)
    done: Dict[int, _Outcome] = {}
    if sink is not None:
        done = {row["run"]: (row, result) for row, result in sink.done([p[4] for p in planned])}
    todo = [p for p in planned if p[0] not in done]
    finished = None if sink is None else (lambda o: sink.append(o[0], o[1]))
    try:
        with _Runner(client) as runner:
            ran = runner.run(todo, kept, _Progress(progress, len(planned), "hbond.sweep", len(done)), finished)
    except BaseException:
        if sink is not None:
            # In run order, as `hbond sweep` leaves it when interrupted.
            with contextlib.suppress(HbondError):
                sink.finish()
        raise
    if sink is not None:
        sink.finish()
    done.update((p[0], o) for p, o in zip(todo, ran))
    outcomes = [done[p[0]] for p in planned]
    return _frame(pd, keys, python_points, outcomes, kept)


# -- curves ---------------------------------------------------------------


def stage_curve(result: Result) -> Dict[str, np.ndarray]:
    """The curve of the last stage of a run, from the start of that stage.

    ``{"eps11": ..., "q": ..., "eps_v": ...}``: ``eps11`` is the history's
    ``eps11_stage`` (the axial strain from the start of the stage, the
    strain a laboratory measures from the end of the consolidation), ``q``
    [Pa] the deviatoric stress, ``eps_v`` the volumetric strain from the
    start of the stage. The first point is the state at the start of the
    stage (``eps11 = 0``).
    """
    h = result.history
    stages = result.scene.to_dict()["stages"]
    last = stages[-1].get("name") or f"stage{len(stages)}"
    mine = np.flatnonzero(h["stage"] == last)
    if mine.size == 0:
        return {"eps11": np.zeros(0), "q": np.zeros(0), "eps_v": np.zeros(0)}
    i0 = mine[0]
    x, q, ev = h["eps11_stage"][mine], h["q"][mine], h["eps_v"][mine]
    if i0 > 0:
        x = np.concatenate([[0.0], x])
        q = np.concatenate([[h["q"][i0 - 1]], q])
        ev = np.concatenate([[h["eps_v"][i0 - 1]], ev])
    return {"eps11": x, "q": q, "eps_v": ev - ev[0]}


# -- calibration ------------------------------------------------------------
# In hbond/_calibrate.py (one test or several jointly, DEM targets), which
# uses this module's runner; imported at the end of this module.


# -- ensembles ------------------------------------------------------------------


@dataclasses.dataclass
class Ensemble:
    """The outcome of :func:`ensemble`.

    ``curves`` is a DataFrame on a common strain grid ``eps11`` (from the
    start of the last stage, up to the smallest final strain of the runs):
    ``q_mean``, ``q_p05``, ``q_p50``, ``q_p95`` [Pa] and ``eps_v_mean``,
    ``eps_v_p05``, ``eps_v_p50``, ``eps_v_p95`` over the completed runs;
    ``runs`` the DataFrame of :func:`sweep`, one row per seed;
    ``completed`` the number of runs in the statistics; ``wall_time_s``.
    """

    curves: Any
    runs: Any
    completed: int
    wall_time_s: float


# Public as hbond.Ensemble (and pickled by that name).
Ensemble.__module__ = "hbond"


def ensemble(scene: Any, seeds: Sequence[Any], client: Any = None, key: str = "material.bond.seed",
             progress: Progress = False) -> Ensemble:
    """One run per seed; the mean and the 5, 50 and 95 % quantiles of the curves.

    Every value of ``seeds`` is set at ``key`` (by default
    ``material.bond.seed``, the seed of the scatter of the bond strengths)
    and run, on local threads or as tasks of ``client``. ``key`` can be any
    dotted scene path, e.g. ``fabric.opening_angle_deg`` with a list of
    opening angles. The curves of the last stage (``eps11`` from its start,
    ``q`` and ``eps_v``, see :func:`stage_curve`) of the completed runs are
    interpolated onto the strains of the first completed run, up to the
    smallest final strain of all, and their mean and quantiles (numpy's
    linear quantiles) taken point by point. With a single seed they are the
    run's own curve. Returns an :class:`Ensemble`; raises
    :class:`hbond.HbondError` when no run completed.
    """
    t0 = time.perf_counter()
    if not isinstance(key, str):
        raise HbondError(f"key: {key!r} is not a dotted scene path")
    if hasattr(seeds, "tolist"):
        seeds = seeds.tolist()
    if isinstance(seeds, (str, bytes)) or not isinstance(seeds, Iterable) or not list(seeds):
        raise HbondError(f"seeds: give a non-empty list of values for `{key}`, got {seeds!r}")
    frame = sweep(scene, {key: list(seeds)}, client=client, keep="result", progress=progress)
    pd = _need("pandas", "ensemble")
    done = frame[frame["status"] == "completed"]
    if done.empty:
        raise HbondError(f"ensemble: none of the {len(frame)} runs completed: {frame['message'].iloc[0]}")
    curves = [stage_curve(r) for r in done["result"]]
    top = min(float(c["eps11"][-1]) for c in curves)
    grid = curves[0]["eps11"][curves[0]["eps11"] <= top]
    out: Dict[str, np.ndarray] = {"eps11": grid}
    for name in ("q", "eps_v"):
        a = np.stack([np.interp(grid, c["eps11"], c[name]) for c in curves])
        out[f"{name}_mean"] = np.mean(a, axis=0)
        p05, p50, p95 = np.quantile(a, [0.05, 0.5, 0.95], axis=0)
        out[f"{name}_p05"], out[f"{name}_p50"], out[f"{name}_p95"] = p05, p50, p95
    return Ensemble(
        curves=pd.DataFrame(out),
        runs=frame.drop(columns=["result"]),
        completed=len(done),
        wall_time_s=time.perf_counter() - t0,
    )


# After the runner is defined: hbond._calibrate imports it from here.
from hbond._calibrate import Calibration, calibrate, dem_target  # noqa: E402
