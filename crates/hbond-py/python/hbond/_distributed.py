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


@dataclasses.dataclass
class Calibration:
    """The outcome of :func:`calibrate`.

    ``params`` are the best parameters by path; ``objective`` the mean of
    the squared relative residuals there (``q`` over the target's largest
    ``|q|``, and ``eps_v`` over its largest ``|eps_v|`` when the target has
    it); ``curve`` a DataFrame of the target (``eps11``, ``q``, ``eps_v``)
    with the fitted curve on the same strains (``q_fit``, ``eps_v_fit``);
    ``runs`` the number of runs made, ``wall_time_s`` the wall time;
    ``result`` the :class:`hbond.Result` of the best parameters;
    ``success`` and ``message`` scipy's; ``method`` the method used.
    """

    params: Dict[str, float]
    objective: float
    curve: Any
    runs: int
    wall_time_s: float
    result: Optional[Result]
    success: bool
    message: str
    method: str


def _target(target: Any) -> Dict[str, np.ndarray]:
    def has(c: str) -> bool:
        try:
            return c in target
        except TypeError:
            return False

    if not has("eps11") or not has("q"):
        missing = [c for c in ("eps11", "q") if not has(c)]
        raise HbondError(
            f"target: no column `{missing[0]}`; give a DataFrame or dict with `eps11` (the axial strain "
            "from the start of the shear stage) and `q` [Pa], and optionally `eps_v`")
    out = {}
    for c in ("eps11", "q", "eps_v"):
        if not has(c):
            continue
        try:
            a = np.asarray(target[c], dtype=np.float64)
        except (TypeError, ValueError) as e:
            raise HbondError(f"target: column `{c}` is not numbers: {e}") from None
        if a.ndim != 1 or a.size < 2:
            raise HbondError(f"target: column `{c}` must be a 1-D column of at least 2 numbers, has shape {a.shape}")
        if not np.all(np.isfinite(a)):
            raise HbondError(f"target: column `{c}` has a value that is not finite at row {int(np.flatnonzero(~np.isfinite(a))[0])}")
        out[c] = a
    n = out["eps11"].size
    for c, a in out.items():
        if a.size != n:
            raise HbondError(f"target: column `{c}` has {a.size} rows, `eps11` has {n}")
    return out


def _bounds(scene: Any, params: Any) -> Tuple[List[str], np.ndarray, np.ndarray]:
    if not isinstance(params, Mapping) or not params:
        raise HbondError(
            "params: give a dict of dotted scene paths to (low, high) bounds, "
            "e.g. {'fabric.opening_angle_deg': (40, 55)}")
    keys, lo, hi = [], [], []
    for k, b in params.items():
        if not isinstance(k, str):
            raise HbondError(f"params: the key {k!r} is not a dotted scene path")
        try:
            low, high = (float(x) for x in b)
        except (TypeError, ValueError):
            raise HbondError(f"`{k}`: the bounds {b!r} are not two numbers (low, high)") from None
        if not (math.isfinite(low) and math.isfinite(high)):
            raise HbondError(f"`{k}`: the bounds ({low}, {high}) must be finite")
        if not low < high:
            raise HbondError(f"`{k}`: the bounds ({low}, {high}) are invalid: low must be below high")
        # Both bounds must make a valid scene: this names an unknown path.
        _hbond._sweep_plan(scene, [([k], [[low], [high]])])
        keys.append(k)
        lo.append(low)
        hi.append(high)
    return keys, np.array(lo), np.array(hi)


class _Objective:
    """Runs parameter vectors (in parallel) and measures their residuals, with a cache."""

    def __init__(self, scene: Scene, keys: List[str], target: Dict[str, np.ndarray],
                 runner: _Runner, lo: np.ndarray, hi: np.ndarray) -> None:
        self.scene, self.keys, self.target, self.runner = scene, keys, target, runner
        self.lo, self.span = lo, hi - lo
        self.q_scale = max(float(np.max(np.abs(target["q"]))), 1e-300)
        self.ev_scale = max(float(np.max(np.abs(target["eps_v"]))), 1e-300) if "eps_v" in target else 1.0
        self.cache: Dict[bytes, Tuple[np.ndarray, Optional[Result]]] = {}

    def params(self, u: np.ndarray) -> np.ndarray:
        return self.lo + np.clip(u, 0.0, 1.0) * self.span

    def residuals(self, result: Optional[Result]) -> np.ndarray:
        t = self.target
        m = t["eps11"].size * (2 if "eps_v" in t else 1)
        if result is None:
            return np.full(m, 10.0)
        c = stage_curve(result)
        if c["eps11"].size < 2:
            return np.full(m, 10.0)
        r = [(np.interp(t["eps11"], c["eps11"], c["q"]) - t["q"]) / self.q_scale]
        if "eps_v" in t:
            r.append((np.interp(t["eps11"], c["eps11"], c["eps_v"]) - t["eps_v"]) / self.ev_scale)
        return np.concatenate(r)

    def many(self, us: Sequence[np.ndarray]) -> List[np.ndarray]:
        """The residuals of every unit-scaled vector of ``us``, the new ones run in parallel."""
        ps = [self.params(np.asarray(u, dtype=np.float64)) for u in us]
        todo: Dict[bytes, np.ndarray] = {}
        for p in ps:
            if p.tobytes() not in self.cache:
                todo.setdefault(p.tobytes(), p)
        if todo:
            planned = []
            for p in todo.values():
                _, plan = _hbond._sweep_plan(self.scene, [(self.keys, [[float(x) for x in p]])])
                planned.extend(plan)
            outcomes = self.runner.run(planned, keep=True)
            for k, (_, result) in zip(todo, outcomes):
                self.cache[k] = (self.residuals(result), result)
        return [self.cache[p.tobytes()][0] for p in ps]

    def one(self, u: np.ndarray) -> np.ndarray:
        return self.many([u])[0]


def calibrate(scene: Any, target: Any, params: Mapping[str, Tuple[float, float]], client: Any = None,
              method: str = "least_squares", x0: Optional[Mapping[str, float]] = None, seed: int = 0,
              options: Optional[Mapping[str, Any]] = None) -> Calibration:
    """Fit parameters of ``scene`` to a measured curve with scipy.

    ``target`` is a DataFrame or dict with columns ``eps11`` (the axial
    strain from the start of the shear stage: the history's
    ``eps11_stage``) and ``q`` [Pa], and optionally ``eps_v`` (the
    volumetric strain from the start of that stage); the model's curve is
    that of the scene's last stage, interpolated at the target's strains.
    ``params`` maps dotted scene paths to ``(low, high)`` bounds, e.g.
    ``{"fabric.opening_angle_deg": (40, 55), "material.bond.strength.shear":
    (3e5, 1e6)}``.

    ``method="least_squares"`` (``scipy.optimize.least_squares``, trust
    region within the bounds, from ``x0`` or the middle of the bounds) runs
    the columns of each finite-difference Jacobian as parallel tasks;
    ``method="differential_evolution"`` (seeded by ``seed``) runs each
    generation's population in parallel, then polishes its best with
    least squares. Runs go on local threads, or as tasks of ``client`` (a
    ``dask.distributed.Client``). ``options`` go to the scipy function.

    Returns a :class:`Calibration`: the best parameters, the objective, the
    fitted curve, the number of runs and the wall time. Bad input (an
    unknown path, bounds with ``low >= high``, a target without ``eps11``)
    raises :class:`hbond.HbondError` naming it.
    """
    pd = _need("pandas", "calibrate")
    opt = _need("scipy.optimize", "calibrate")
    t0 = time.perf_counter()
    if method not in _METHODS:
        raise HbondError(f"method: `{method}` is not one of {', '.join(_METHODS)}")
    base = scene if isinstance(scene, Scene) else Scene(scene)
    tgt = _target(target)
    keys, lo, hi = _bounds(base, params)
    n = len(keys)
    u0 = np.full(n, 0.5)
    if x0 is not None:
        for k in x0:
            if k not in keys:
                raise HbondError(f"x0: `{k}` is not one of the params ({', '.join(keys)})")
        u0 = np.array([(float(x0.get(k, (lo[i] + hi[i]) / 2)) - lo[i]) / (hi[i] - lo[i])
                       for i, k in enumerate(keys)])
        if np.any((u0 < 0) | (u0 > 1)):
            raise HbondError("x0: a starting value lies outside its bounds")
    options = dict(options or {})
    with _Runner(client) as runner:
        obj = _Objective(base, keys, tgt, runner, lo, hi)
        step = float(options.pop("diff_step", 1e-6))

        def jac(u: np.ndarray) -> np.ndarray:
            # Forward differences, away from the upper bound; the columns are parallel runs.
            hs = np.where(u + step <= 1.0, step, -step)
            cols = [u + hs[i] * np.eye(n)[i] for i in range(n)]
            r0, *rs = obj.many([u, *cols])
            return np.stack([(r - r0) / hs[i] for i, r in enumerate(rs)], axis=1)

        def polish(start: np.ndarray) -> Any:
            kw = {"xtol": 1e-10, "ftol": 1e-12, "gtol": 1e-12, "max_nfev": 200, "x_scale": 1.0}
            kw.update(options if method == "least_squares" else {})
            return opt.least_squares(obj.one, start, jac=jac, bounds=(0.0, 1.0), method="trf", **kw)

        if method == "least_squares":
            res = polish(u0)
            best, success, message = res.x, bool(res.success), str(res.message)
        else:
            def population(us: np.ndarray) -> np.ndarray:
                rs = obj.many(list(np.asarray(us).T))
                return np.array([float(np.mean(r ** 2)) for r in rs])

            kw = {"popsize": 10, "maxiter": 60, "tol": 1e-8, "seed": seed}
            kw.update(options)
            de = opt.differential_evolution(population, [(0.0, 1.0)] * n, vectorized=True,
                                            updating="deferred", polish=False, **kw)
            res = polish(de.x)
            best = res.x if np.mean(obj.one(res.x) ** 2) <= de.fun else de.x
            success, message = bool(de.success), f"{de.message}; polished: {res.message}"
        r_best = obj.one(best)
        result = obj.cache[obj.params(best).tobytes()][1]
        runs = runner.runs
    p = obj.params(best)
    curve: Dict[str, np.ndarray] = {c: tgt[c] for c in ("eps11", "q", "eps_v") if c in tgt}
    fit = stage_curve(result) if result is not None else None
    if fit is not None and fit["eps11"].size >= 2:
        curve["q_fit"] = np.interp(tgt["eps11"], fit["eps11"], fit["q"])
        if "eps_v" in tgt:
            curve["eps_v_fit"] = np.interp(tgt["eps11"], fit["eps11"], fit["eps_v"])
    return Calibration(
        params={k: float(v) for k, v in zip(keys, p)},
        objective=float(np.mean(r_best ** 2)),
        curve=pd.DataFrame(curve),
        runs=runs,
        wall_time_s=time.perf_counter() - t0,
        result=result,
        success=success,
        message=message,
        method=method,
    )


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


# Public as hbond.Calibration and hbond.Ensemble (and pickled by those names).
Calibration.__module__ = Ensemble.__module__ = "hbond"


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
