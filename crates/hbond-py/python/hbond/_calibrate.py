"""Calibration: fit scene parameters to one measured test, or to several at once.

:func:`calibrate` fits the parameters of hbond's scenes to target curves
with scipy: one test (``calibrate(scene, target, params)``) or several
jointly (``calibrate([(scene, target), ...], params=...)``), with weights on
``q``, ``eps_v`` and the bond failure fraction. The runs go on local
threads or as the tasks of a ``dask.distributed.Client``, through the
runner of :mod:`hbond._distributed` (docs/distributed.md).
:func:`dem_target` turns a curve of a DEM test (in the DEM's own units,
examples/dem) into a target in hbond's; docs/dem.md gives the conversion
and a study of what a fit on one test predicts of the others.
"""

from __future__ import annotations

import dataclasses
import math
import os
import time
from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple

import numpy as np

from hbond import _hbond
from hbond._distributed import _METHODS, _need, _Runner
from hbond._hbond import InvalidInput, Result, Scene  # type: ignore[import-not-found]

#: The curves a target may give, and the names a weight may take.
_COLUMNS = ("q", "eps_v", "failure")

#: The least scale of the eps_v residuals: a target whose eps_v stays below it
#: (an isochoric path) is fitted in absolute terms, not over its rounding.
_EPS_V_FLOOR = 1e-4


@dataclasses.dataclass
class Calibration:
    """The outcome of :func:`calibrate`.

    ``params`` are the best parameters by path, ``uncertainty`` their
    standard errors from the Jacobian at the optimum (see :func:`calibrate`;
    ``inf`` for a parameter the curves do not determine) and
    ``correlation`` their correlation matrix, in the order of ``params``;
    ``objective`` the weighted mean of the squared relative residuals
    there (for one test without weights: the mean over ``q`` and ``eps_v``
    of the squared residuals, ``q`` over the target's largest ``|q|`` and
    ``eps_v`` over its largest ``|eps_v|``). ``curves`` holds one DataFrame
    per test: the target's columns (``eps11``, ``q``, and ``eps_v`` and
    ``failure`` when given) with the fitted ones on the same strains
    (``q_fit``, ``eps_v_fit``, ``failure_fit``); ``curve`` is the first.
    ``errors`` gives per test the root mean square of each relative
    residual (``q_rms``, ``eps_v_rms``, ``failure_rms``: the last in
    absolute fraction) and the peak's relative error and strain error
    (``peak_q_error``, ``peak_eps11_error``). ``results`` are the
    :class:`hbond.Result` of the best parameters, one per test, ``result``
    the first; ``runs`` the number of runs made, ``wall_time_s`` the wall
    time; ``success`` and ``message`` scipy's; ``method`` the method used.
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
    uncertainty: Dict[str, float] = dataclasses.field(default_factory=dict)
    correlation: Any = dataclasses.field(default_factory=lambda: np.zeros((0, 0)))
    curves: List[Any] = dataclasses.field(default_factory=list)
    results: List[Optional[Result]] = dataclasses.field(default_factory=list)
    errors: List[Dict[str, float]] = dataclasses.field(default_factory=list)


# Public as hbond.Calibration (and pickled by that name).
Calibration.__module__ = "hbond"


def _invalid(field: str, message: str) -> InvalidInput:
    """The :class:`hbond.InvalidInput` naming ``field`` (an argument, or a test's target)."""
    err = InvalidInput(message)
    err.field = field
    return err


def _field(what: str) -> str:
    """The field of a target's errors: ``target``, ``tests[1].target`` or ``data`` (dem_target)."""
    if what == "dem_target":
        return "data"
    return what.replace(" target", ".target")


def curve(result: Result) -> Dict[str, np.ndarray]:
    """The curve of a run's last stage: ``eps11`` (from the start of the
    stage), ``q`` [Pa], ``eps_v`` (from the start of the stage), ``p`` [Pa]
    and ``failure`` (the bond failure ratio, docs/theory.md eq. (43)); the
    first point is the state at the start of the stage."""
    h = result.history
    stages = result.scene.to_dict()["stages"]
    last = stages[-1].get("name") or f"stage{len(stages)}"
    mine = np.flatnonzero(h["stage"] == last)
    names = {"eps11": "eps11_stage", "q": "q", "eps_v": "eps_v", "p": "p", "failure": "bond_failure_ratio"}
    if mine.size == 0:
        return {k: np.zeros(0) for k in names}
    i0 = mine[0]
    out = {}
    for k, c in names.items():
        a = h[c][mine]
        if i0 > 0:
            a = np.concatenate([[0.0 if k == "eps11" else h[c][i0 - 1]], a])
        out[k] = a
    out["eps_v"] = out["eps_v"] - out["eps_v"][0]
    return out


def _has(target: Any, c: str) -> bool:
    try:
        return c in target
    except TypeError:
        return False


def _target(target: Any, what: str = "target") -> Dict[str, np.ndarray]:
    """The columns of a target as float arrays, checked: ``eps11``, ``q`` and the optional ones."""
    if not _has(target, "eps11") or not _has(target, "q"):
        missing = [c for c in ("eps11", "q") if not _has(target, c)]
        raise _invalid(_field(what),
            f"{what}: no column `{missing[0]}`; give a DataFrame or dict with `eps11` (the axial strain "
            "from the start of the shear stage) and `q` [Pa], and optionally `eps_v`, `failure` "
            "(the broken-bond fraction) and `p` [Pa]")
    out = {}
    for c in ("eps11", "q", "eps_v", "failure", "p"):
        if not _has(target, c):
            continue
        try:
            a = np.asarray(target[c], dtype=np.float64)
        except (TypeError, ValueError) as e:
            raise _invalid(_field(what), f"{what}: column `{c}` is not numbers: {e}") from None
        if a.ndim != 1 or a.size < 2:
            raise _invalid(_field(what), f"{what}: column `{c}` must be a 1-D column of at least 2 numbers, has shape {a.shape}")
        if not np.all(np.isfinite(a)):
            raise _invalid(_field(what), f"{what}: column `{c}` has a value that is not finite at row "
                             f"{int(np.flatnonzero(~np.isfinite(a))[0])}")
        out[c] = a
    n = out["eps11"].size
    for c, a in out.items():
        if a.size != n:
            raise _invalid(_field(what), f"{what}: column `{c}` has {a.size} rows, `eps11` has {n}")
    top = float(np.max(np.abs(out["eps11"])))
    if top > 0.5:
        raise _invalid(_field(what),
            f"{what}: column `eps11` reaches {top:g}: inconsistent units; strains are fractions "
            "(0.04 for 4 %), not percent")
    if "failure" in out and (np.min(out["failure"]) < 0 or np.max(out["failure"]) > 1):
        raise _invalid(_field(what), f"{what}: column `failure` leaves [0, 1] (from {np.min(out['failure']):g} to "
                         f"{np.max(out['failure']):g}); give the broken-bond fraction, not a count or percent")
    return out


def _start_pressure(scene: Scene) -> Optional[float]:
    """The mean stress the scene's last stage starts from, when its stages state it (an isotropic stage)."""
    stages = scene.to_dict()["stages"]
    for st in reversed(stages[:-1]):
        if st.get("type") == "isotropic" and st.get("pressure") is not None:
            return float(st["pressure"])
    return None


def _check_units(scene: Scene, tgt: Dict[str, np.ndarray], what: str) -> None:
    """A target whose stresses are not in Pa (DEM units, kPa) is refused naming both figures."""
    p0 = _start_pressure(scene)
    if p0 is None or p0 <= 0:
        return
    if "p" in tgt:
        given, how = float(tgt["p"][0]), "its mean stress `p` at the first row"
    else:
        # Without `p`, the deviator: hbond's q at peak is within a few times p.
        given, how = float(np.max(np.abs(tgt["q"]))) / 10.0, "a tenth of its largest |q|"
        if given <= 0:
            return
        if 1e-3 <= given / p0 <= 1e3:
            return
    if not 0.5 <= given / p0 <= 2.0:
        raise _invalid(_field(what),
            f"{what}: {how} is {given:g} while the scene starts its last stage at a pressure of {p0:g} Pa: "
            "inconsistent units; give stresses in Pa (hbond.dem_target converts a DEM curve, docs/dem.md)")


def _bounds(scenes: Sequence[Scene], params: Any) -> Tuple[List[str], np.ndarray, np.ndarray]:
    if not isinstance(params, Mapping) or not params:
        raise _invalid("params",
            "params: give a dict of dotted scene paths to (low, high) bounds, "
            "e.g. {'fabric.opening_angle_deg': (40, 55)}")
    keys, lo, hi = [], [], []
    for k, b in params.items():
        if not isinstance(k, str):
            raise _invalid("params", f"params: the key {k!r} is not a dotted scene path")
        try:
            low, high = (float(x) for x in b)
        except (TypeError, ValueError):
            raise _invalid(k, f"`{k}`: the bounds {b!r} are not two numbers (low, high)") from None
        if not (math.isfinite(low) and math.isfinite(high)):
            raise _invalid(k, f"`{k}`: the bounds ({low}, {high}) must be finite")
        if not low < high:
            raise _invalid(k, f"`{k}`: the bounds ({low}, {high}) are invalid: low must be below high")
        # Both bounds must make a valid scene of every test: this names an unknown path.
        for scene in scenes:
            _hbond._sweep_plan(scene, [([k], [[low], [high]])])
        keys.append(k)
        lo.append(low)
        hi.append(high)
    return keys, np.array(lo), np.array(hi)


def _weights(weights: Any, n: int) -> List[Dict[str, float]]:
    """One dict of weights per test, from None, one dict for all, or a list of dicts."""
    if weights is None:
        return [{c: 1.0 for c in _COLUMNS} for _ in range(n)]
    if isinstance(weights, Mapping):
        weights = [weights] * n
    if isinstance(weights, (str, bytes)) or not isinstance(weights, Sequence):
        raise _invalid("weights", f"weights: {weights!r} is neither a dict of `q`, `eps_v`, `failure` nor a list of them")
    if len(weights) != n:
        raise _invalid("weights", f"weights: {len(weights)} dicts of weights for {n} tests; give one per test, or one dict")
    out = []
    for i, w in enumerate(weights):
        if not isinstance(w, Mapping):
            raise _invalid(f"weights[{i}]", f"weights[{i}]: {w!r} is not a dict of `q`, `eps_v`, `failure`")
        for k, v in w.items():
            if k not in _COLUMNS:
                raise _invalid(f"weights[{i}]", f"weights[{i}]: `{k}` is not one of {', '.join(_COLUMNS)}")
            if not isinstance(v, (int, float)) or not math.isfinite(v) or v < 0:
                raise _invalid(f"weights[{i}]", f"weights[{i}]: `{k}` = {v!r} must be a finite number >= 0")
        out.append({c: float(w.get(c, 1.0)) for c in _COLUMNS})
    return out


class _Objective:
    """Runs parameter vectors on every test (in parallel) and measures their residuals, with a cache."""

    def __init__(self, scenes: List[Scene], keys: List[str], targets: List[Dict[str, np.ndarray]],
                 weights: List[Dict[str, float]], runner: _Runner, lo: np.ndarray, hi: np.ndarray) -> None:
        self.scenes, self.keys, self.targets, self.runner = scenes, keys, targets, runner
        self.lo, self.span = lo, hi - lo
        self.scales: List[Dict[str, float]] = []
        total = 0.0
        for t, w in zip(targets, weights):
            s = {"q": max(float(np.max(np.abs(t["q"]))), 1e-300)}
            if "eps_v" in t:
                # At least 1e-4: an isochoric test (eps_v = 0 to rounding) is not a curve of noise.
                s["eps_v"] = max(float(np.max(np.abs(t["eps_v"]))), _EPS_V_FLOOR)
            if "failure" in t:
                s["failure"] = 1.0
            self.scales.append(s)
            total += sum(w[c] for c in s)
        if total <= 0:
            raise _invalid("weights", "weights: every weight of every curve given is 0; nothing to fit")
        # Residual c of test k scaled by sqrt(w_c / (rows_k W)): the sum of squares is the weighted mean.
        self.factors = [{c: math.sqrt(w[c] / (t["eps11"].size * total)) for c in s}
                        for t, w, s in zip(targets, weights, self.scales)]
        self.cache: Dict[bytes, Tuple[np.ndarray, List[Optional[Result]]]] = {}

    def params(self, u: np.ndarray) -> np.ndarray:
        return self.lo + np.clip(u, 0.0, 1.0) * self.span

    def test_residuals(self, k: int, result: Optional[Result]) -> Dict[str, np.ndarray]:
        """The relative residuals of test ``k`` by curve, unweighted (10 for a run that failed)."""
        t, s = self.targets[k], self.scales[k]
        m = t["eps11"].size
        c = curve(result) if result is not None else None
        if c is None or c["eps11"].size < 2:
            return {name: np.full(m, 10.0) for name in s}
        return {name: (np.interp(t["eps11"], c["eps11"], c[name]) - t[name]) / s[name] for name in s}

    def residuals(self, results: List[Optional[Result]]) -> np.ndarray:
        parts = []
        for k, result in enumerate(results):
            r = self.test_residuals(k, result)
            parts.extend(r[name] * self.factors[k][name] for name in r)
        return np.concatenate(parts)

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
                for scene in self.scenes:
                    _, plan = _hbond._sweep_plan(scene, [(self.keys, [[float(x) for x in p]])])
                    planned.extend(plan)
            outcomes = self.runner.run(planned, keep=True)
            n = len(self.scenes)
            for i, key in enumerate(todo):
                results = [result for _, result in outcomes[i * n:(i + 1) * n]]
                self.cache[key] = (self.residuals(results), results)
        return [self.cache[p.tobytes()][0] for p in ps]

    def one(self, u: np.ndarray) -> np.ndarray:
        return self.many([u])[0]


def _tests(first: Any, target: Any, params: Any) -> Tuple[List[Tuple[Any, Any]], Any, bool]:
    """The list of (scene, target) pairs, the params, and whether the joint form was used."""
    joint = isinstance(first, (list, tuple)) and not isinstance(first, (str, bytes)) and (
        not first or all(isinstance(t, (list, tuple)) for t in first))
    if not joint and isinstance(first, (list, tuple)) and isinstance(target, (list, tuple)):
        # Two lists, of scenes and of targets.
        raise _invalid("tests",
            f"tests: a list of {len(first)} scenes and a list of {len(target)} targets; give one list of "
            "(scene, target) pairs, e.g. list(zip(scenes, targets))"
            + ("" if len(first) == len(target) else ": the lists differ in length"))
    if not joint:
        return [(first, target)], params, False
    if target is not None:
        if params is None and isinstance(target, Mapping) and not _has(target, "eps11"):
            params = target  # calibrate(tests, {path: bounds})
        else:
            raise _invalid("target", "target: give the targets inside `tests`, as (scene, target) pairs, "
                             "not as a second argument")
    if not first:
        raise _invalid("tests", "tests: empty; give a list of (scene, target) pairs")
    for i, t in enumerate(first):
        if len(t) != 2:
            raise _invalid(f"tests[{i}]", f"tests[{i}]: has {len(t)} items; each test is a (scene, target) pair")
    return [tuple(t) for t in first], params, True  # type: ignore[misc]


def calibrate(tests: Any, target: Any = None, params: Optional[Mapping[str, Tuple[float, float]]] = None,
              client: Any = None, method: str = "least_squares", x0: Optional[Mapping[str, float]] = None,
              seed: int = 0, options: Optional[Mapping[str, Any]] = None, weights: Any = None) -> Calibration:
    """Fit parameters of hbond scenes to measured curves with scipy: one test or several at once.

    The single form ``calibrate(scene, target, params, ...)`` fits one
    test; the joint form ``calibrate([(scene, target), ...], params=...)``
    fits several at once with one set of parameters (the scenes may differ:
    another confining pressure, another path). A ``target`` is a DataFrame
    or dict with columns ``eps11`` (the axial strain from the start of the
    scene's last stage: the history's ``eps11_stage``) and ``q`` [Pa], and
    optionally ``eps_v`` (the volumetric strain from the start of that
    stage), ``failure`` (the broken-bond fraction, fitted to the bond
    failure ratio of docs/theory.md eq. (43)) and ``p`` [Pa] (only checked:
    its first row against the scene's consolidation pressure, so that a
    curve in other units is refused). The model's curves are interpolated at
    the target's strains. ``params`` maps dotted scene paths to ``(low,
    high)`` bounds, e.g. ``{"fabric.opening_angle_deg": (40, 55),
    "material.bond.strength.shear": (3e5, 1e6)}``; each is set on every
    scene.

    The objective is a weighted mean of squared relative residuals: ``q``
    over the target's largest ``|q|``, ``eps_v`` over its largest
    ``|eps_v|`` (or 1e-4 if that is smaller: an isochoric path),
    ``failure`` as it is; each test and curve counts by its
    weight whatever its number of rows. ``weights`` is None (every curve
    given weighs 1), a dict ``{"q": 1, "eps_v": 0.5, "failure": 0}`` for
    every test, or a list of such dicts, one per test.

    ``method="least_squares"`` (``scipy.optimize.least_squares``, trust
    region within the bounds, from ``x0`` or the middle of the bounds) runs
    the columns of each finite-difference Jacobian as parallel tasks;
    ``method="differential_evolution"`` (seeded by ``seed``) runs each
    generation's population in parallel, then polishes its best with
    least squares. Every parameter vector runs every test at once. Runs go
    on local threads, or as tasks of ``client`` (a
    ``dask.distributed.Client``). ``options`` go to the scipy function.

    The uncertainty of each parameter is the standard error of a
    least-squares estimate, ``s^2 (J^T J)^-1`` with ``J`` the Jacobian of
    the weighted residuals at the optimum and ``s^2`` their sum of squares
    over the number of residuals less the parameters. ``J`` is taken by
    central differences over 1 % of each bound's span (2 runs of every
    test per parameter, counted in ``runs``), wide enough to see the slope
    of curves that jump at each bond failure. It measures how well the curves
    pin each parameter down near the optimum, treating the misfit as noise;
    it says nothing of the model's own error.

    Returns a :class:`Calibration`. Bad input raises
    :class:`hbond.InvalidInput` (an :class:`hbond.HbondError`) naming it,
    with its ``field`` (``params``, ``weights[0]``, ``tests[1].target``, ...): an unknown path, bounds with
    ``low >= high``, a target without ``eps11`` or in other units, lists of
    scenes and targets that do not pair up, weights of unknown curves.
    """
    pd = _need("pandas", "calibrate")
    opt = _need("scipy.optimize", "calibrate")
    t0 = time.perf_counter()
    pairs, params, joint = _tests(tests, target, params)
    if method not in _METHODS:
        raise _invalid("method", f"method: `{method}` is not one of {', '.join(_METHODS)}")
    scenes, targets = [], []
    for i, (scene, tgt) in enumerate(pairs):
        what = f"tests[{i}] target" if joint else "target"
        base = scene if isinstance(scene, Scene) else Scene(scene)
        t = _target(tgt, what)
        _check_units(base, t, what)
        scenes.append(base)
        targets.append(t)
    keys, lo, hi = _bounds(scenes, params)
    w = _weights(weights, len(pairs))
    n = len(keys)
    u0 = np.full(n, 0.5)
    if x0 is not None:
        for k in x0:
            if k not in keys:
                raise _invalid("x0", f"x0: `{k}` is not one of the params ({', '.join(keys)})")
        u0 = np.array([(float(x0.get(k, (lo[i] + hi[i]) / 2)) - lo[i]) / (hi[i] - lo[i])
                       for i, k in enumerate(keys)])
        if np.any((u0 < 0) | (u0 > 1)):
            raise _invalid("x0", "x0: a starting value lies outside its bounds")
    options = dict(options or {})
    with _Runner(client) as runner:
        obj = _Objective(scenes, keys, targets, w, runner, lo, hi)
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
                return np.array([float(np.sum(r ** 2)) for r in rs])

            kw = {"popsize": 10, "maxiter": 60, "tol": 1e-8, "seed": seed}
            kw.update(options)
            de = opt.differential_evolution(population, [(0.0, 1.0)] * n, vectorized=True,
                                            updating="deferred", polish=False, **kw)
            res = polish(de.x)
            best = res.x if np.sum(obj.one(res.x) ** 2) <= de.fun else de.x
            success, message = bool(de.success), f"{de.message}; polished: {res.message}"
        r_best = obj.one(best)
        J = _secant_jacobian(obj, best, 0.01)
        results = obj.cache[obj.params(best).tobytes()][1]
        runs = runner.runs
    p = obj.params(best)
    sigma, corr = _uncertainty(J, r_best, obj.span)
    curves, errors = [], []
    for k, (t, result) in enumerate(zip(targets, results)):
        frame, err = _fitted(t, result, obj.test_residuals(k, result))
        curves.append(pd.DataFrame(frame))
        errors.append(err)
    return Calibration(
        params={k: float(v) for k, v in zip(keys, p)},
        objective=float(np.sum(r_best ** 2)),
        curve=curves[0],
        runs=runs,
        wall_time_s=time.perf_counter() - t0,
        result=results[0],
        success=success,
        message=message,
        method=method,
        uncertainty={k: float(s) for k, s in zip(keys, sigma)},
        correlation=corr,
        curves=curves,
        results=results,
        errors=errors,
    )


def _secant_jacobian(obj: _Objective, u: np.ndarray, h: float) -> np.ndarray:
    """Central differences of the residuals over ``h`` of each bound's span (one-sided at a bound).

    Wider than the fit's own steps: a step of 1e-6 that crosses a bond
    failure sees the jump of ``q``, not the slope of the curve.
    """
    n = u.size
    lo = np.maximum(u - h, 0.0)
    hi = np.minimum(u + h, 1.0)
    cols = []
    for i in range(n):
        a, b = u.copy(), u.copy()
        a[i], b[i] = lo[i], hi[i]
        cols.extend([a, b])
    rs = obj.many(cols)
    return np.stack([(rs[2 * i + 1] - rs[2 * i]) / (hi[i] - lo[i]) for i in range(n)], axis=1)


def _uncertainty(J: np.ndarray, r: np.ndarray, span: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
    """Standard errors (in the parameters' units) and correlations from the Jacobian in unit scale."""
    m, n = J.shape
    s2 = float(np.sum(r ** 2)) / max(m - n, 1)
    JtJ = J.T @ J
    sigma = np.full(n, math.inf)
    corr = np.full((n, n), math.nan)
    if np.all(np.isfinite(JtJ)):
        # Columns without effect (a parameter the curves do not see) stay inf.
        seen = np.diag(JtJ) > 1e-300
        if np.any(seen):
            sub = JtJ[np.ix_(seen, seen)]
            try:
                cov = np.linalg.inv(sub) * s2
            except np.linalg.LinAlgError:
                cov = np.linalg.pinv(sub) * s2
            d = np.sqrt(np.maximum(np.diag(cov), 0.0))
            sigma[seen] = d * span[seen]
            with np.errstate(invalid="ignore", divide="ignore"):
                c = cov / np.outer(d, d)
            corr[np.ix_(seen, seen)] = c
    return sigma, corr


def _fitted(t: Dict[str, np.ndarray], result: Optional[Result],
            r: Dict[str, np.ndarray]) -> Tuple[Dict[str, np.ndarray], Dict[str, float]]:
    """A test's target and fitted curves, and its errors."""
    frame: Dict[str, np.ndarray] = {c: t[c] for c in ("eps11", "q", "eps_v", "failure") if c in t}
    err: Dict[str, float] = {}
    for name, a in r.items():
        err[f"{name}_rms"] = float(np.sqrt(np.mean(a ** 2)))
    c = curve(result) if result is not None else None
    if c is not None and c["eps11"].size >= 2:
        for name in ("q", "eps_v", "failure"):
            if name in t:
                frame[f"{name}_fit"] = np.interp(t["eps11"], c["eps11"], c[name])
        i, j = int(np.argmax(t["q"])), int(np.argmax(frame["q_fit"]))
        err["peak_q_error"] = float(frame["q_fit"][j] / t["q"][i] - 1.0)
        err["peak_eps11_error"] = float(t["eps11"][j] - t["eps11"][i])
    else:
        err["peak_q_error"] = err["peak_eps11_error"] = math.nan
    return frame, err


def dem_target(data: Any, stress_scale: float, failure: bool = True) -> Dict[str, np.ndarray]:
    """A target for :func:`calibrate` from a DEM test in the DEM's own units.

    ``data`` is a CSV path (such as the references of examples/dem) or a
    DataFrame or dict with the columns ``eps11``, ``q``, ``eps_v`` and
    ``p`` (stresses in the DEM's unit, force per length in 2D), and
    ``broken_fraction`` when ``failure`` is true. ``stress_scale`` is the
    Pa of one DEM stress unit: hbond's stresses are the DEM's times it
    (docs/dem.md, "Units"). Returns ``eps11``, ``q`` [Pa], ``eps_v``,
    ``p`` [Pa] and ``failure``. A missing column, a column that is not
    numbers and a scale that is not a positive number raise
    :class:`hbond.InvalidInput` naming them (``field`` ``data`` or
    ``stress_scale``).
    """
    if isinstance(data, (str, os.PathLike)):
        pd = _need("pandas", "dem_target")
        path = os.fspath(data)
        try:
            data = pd.read_csv(path)
        except (OSError, ValueError) as e:
            raise _invalid("data", f"dem_target: cannot read `{path}`: {e}") from None
    if isinstance(stress_scale, bool) or not isinstance(stress_scale, (int, float)) \
            or not math.isfinite(stress_scale) or stress_scale <= 0:
        raise _invalid("stress_scale", f"stress_scale: {stress_scale!r} is not a positive number (the Pa of one DEM stress unit)")
    need = ["eps11", "q", "eps_v", "p"] + (["broken_fraction"] if failure else [])
    for c in need:
        if not _has(data, c):
            raise _invalid("data",
                f"dem_target: no column `{c}`; a DEM test needs {', '.join(f'`{n}`' for n in need)} "
                "(examples/dem/bonded_dem.py writes them)")
    out: Dict[str, np.ndarray] = {}
    for c in need:
        try:
            a = np.asarray(data[c], dtype=np.float64)
        except (TypeError, ValueError) as e:
            raise _invalid("data", f"dem_target: column `{c}` is not numbers: {e}") from None
        out["failure" if c == "broken_fraction" else c] = a
    out["q"] = out["q"] * float(stress_scale)
    out["p"] = out["p"] * float(stress_scale)
    return _target(out, "dem_target")
