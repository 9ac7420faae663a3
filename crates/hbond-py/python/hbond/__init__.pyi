"""Type stubs of hbond: the H-bond model of cemented granular materials."""

import os
from dataclasses import dataclass
from typing import Any, Callable, Dict, List, Literal, Mapping, Optional, Sequence, Tuple, Union, final

import numpy as np
import numpy.typing as npt

__version__: str
__all__ = ["HbondError", "InvalidInput", "PointFailure", "MaterialPoints", "Model", "Result", "Scene", "__version__",
           "default_scene", "run",
           "Calibration", "Ensemble", "calibrate", "ensemble", "sweep", "DistributedMaterialPoints"]

#: What ``run`` and ``Scene`` accept: a dict of the scene format, YAML text,
#: a path to a YAML file, a Scene, or None for the default scene.
_SceneLike = Union["Scene", Mapping[str, Any], str, "os.PathLike[str]", None]

#: A table: CSV column name -> 1-D numpy array.
_Table = Dict[str, npt.NDArray[Any]]

class HbondError(ValueError):
    """Any error of hbond, with the CLI's message naming the field.

    ``result`` holds the partial :class:`Result` when a run stopped after it
    started (a stage that cannot be held), and is ``None`` otherwise.
    """

    result: Optional["Result"]
    #: The index of the material point that failed in
    #: :meth:`MaterialPoints.integrate` (``None`` otherwise).
    point: Optional[int]
    #: The proposed factor (< 1) on the step of a failed
    #: :meth:`MaterialPoints.integrate` (``None`` otherwise, and for a NaN
    #: or infinite increment: an argument error that no cut of the step helps).
    step_factor: Optional[float]

class InvalidInput(HbondError):
    """An invalid input: a scene key, a parameter or an argument that is refused.

    ``field`` names it, by its scene path (``material.bond.strength.shear``,
    ``stages[1].steps``) or as the argument (``n``, ``de[2, 1]``); the
    message says the value and why it is refused. A NaN or infinite
    increment of :meth:`MaterialPoints.integrate` is one (``field``
    ``de[i, k]``), with the ``point`` it belongs to: no cut of the step helps.
    """

    field: Optional[str]

class PointFailure(HbondError):
    """A material point that could not be integrated (the MGIS error report).

    ``point`` is the index of the first point that failed, ``step_factor``
    the proposed factor (< 1) on the step: integrate again with the step cut
    by it. The committed state of every point is unchanged.
    """

    point: int
    step_factor: float

@final
class Scene:
    """A validated scene: material, fabric, numerics, stages and output.

    ``Scene(source)`` reads a dict of the scene format, YAML text, a path to
    a YAML file, or ``None`` (the built-in default scene). Immutable,
    comparable and picklable.
    """

    def __new__(cls, source: _SceneLike = None) -> "Scene": ...
    @staticmethod
    def builtin(name: str) -> "Scene":
        """A built-in scene by name (``hbond example`` lists them)."""
        ...
    @staticmethod
    def builtins() -> List[str]:
        """The names of the built-in scenes, the default first."""
        ...
    @property
    def name(self) -> str:
        """The scene's name."""
        ...
    def to_dict(self) -> Dict[str, Any]:
        """The scene as plain Python values, every default filled in."""
        ...
    def to_yaml(self) -> str:
        """The resolved scene as YAML text, as ``hbond validate`` prints it."""
        ...
    def choose_directions(self) -> Optional[Dict[str, Any]]:
        """``fabric.directions: auto``: run the pilot and return how the
        count is chosen (the ``directions_choice`` of ``summary.json``), or
        ``None`` for a scene with a count (docs/theory.md §11.1)."""
        ...
    def __eq__(self, value: object, /) -> bool: ...
    def __reduce__(self) -> Any: ...

@final
class Result:
    """Everything a run produced, as dicts of 1-D numpy arrays keyed by the
    CSV column names, and the summary dict. Picklable."""

    @property
    def history(self) -> _Table:
        """The rows of ``history.csv``."""
        ...
    @property
    def failures(self) -> _Table:
        """The rows of ``failures.csv``."""
        ...
    @property
    def cells(self) -> _Table:
        """The rows of ``cells.csv`` (the tracked orientations)."""
        ...
    @property
    def summary(self) -> Dict[str, Any]:
        """The content of ``summary.json``."""
        ...
    @property
    def scene(self) -> Scene:
        """The resolved scene that was run."""
        ...
    def to_pandas(self) -> Dict[str, Any]:
        """``{"history", "failures", "cells"}`` as pandas DataFrames.

        Raises ImportError when pandas is not installed."""
        ...
    def save(self, dir: Union[str, "os.PathLike[str]"], force: bool = False) -> None:
        """Write the files of ``hbond run`` into ``dir``. A directory that
        holds another run's results is refused, as by ``hbond run``, unless
        ``force=True``, which removes those files first."""
        ...
    def __reduce__(self) -> Any: ...

@final
class Model:
    """The H-bond material point, driven by hand.

    Components are ``[11, 22, 12]``, compression positive, stresses in Pa.
    """

    def __new__(
        cls,
        material: Optional[Mapping[str, Any]] = None,
        fabric: Optional[Mapping[str, Any]] = None,
        numerics: Optional[Mapping[str, Any]] = None,
        pilot: Optional[Sequence[Mapping[str, Any]]] = None,
    ) -> "Model": ...
    def strain_increment(self, increment: Union[Sequence[float], npt.NDArray[np.float64]]) -> npt.NDArray[np.float64]:
        """Advance by ``[d11, d22, d12]`` under strain control; return the stress."""
        ...
    @property
    def stress(self) -> npt.NDArray[np.float64]:
        """The current stress ``[s11, s22, s12]`` [Pa]."""
        ...
    @property
    def strain(self) -> npt.NDArray[np.float64]:
        """The current strain ``[e11, e22, e12]``."""
        ...
    @property
    def volume(self) -> float:
        """The current volume."""
        ...
    def tangent(self) -> npt.NDArray[np.float64]:
        """The 3×3 macro tangent ``dσ/dε`` of the current state."""
        ...
    def stress_error(self) -> tuple[float, float]:
        """The estimated discretization error ``(q_error, p_error)`` [Pa] of the current stress."""
        ...
    def replica_error(self) -> tuple[float, float]:
        """The standard error ``(q_replica_se, p_replica_se)`` [Pa] over the replica sets; ``(0, 0)`` without replicas."""
        ...
    def probe(
        self, directions: int = 36, size: Optional[float] = None, control: str = "strain"
    ) -> _Table:
        """Probe the response in ``directions`` directions of the (11, 22) plane.

        Strain probes ``dε = size (cos ψ, sin ψ, 0)`` or stress probes
        ``dσ = size (cos ψ, sin ψ)`` [Pa], each from a copy of the state (the
        model is unchanged); ``size=None``: 1e-5, or 1e-4 of the mean stress
        ``|p|`` for stress probes. Columns ``angle_deg``, ``de11``, ``de22``,
        ``de12``, ``ds11``, ``ds22``, ``ds12``, ``w2`` (the normalised
        second-order work), ``ok`` (false for a stress probe that cannot
        be held; its values are then 0), ``status`` (``held``,
        ``unreachable``, ``jump`` or ``unsolved``), ``failures`` (bonds the
        probe broke) and ``incremental`` (false when it broke bonds or
        collapsed cells).
        """
        ...
    def run_stage(self, stage: Mapping[str, Any]) -> _Table:
        """Run one stage dict of the scene format; return its history rows."""
        ...
    def copy(self) -> "Model":
        """An independent deep copy."""
        ...
    def __copy__(self) -> "Model": ...
    def __deepcopy__(self, memo: Any) -> "Model": ...
    def cells(self) -> _Table:
        """The state of every cell: each orientation and each of its
        ``cells_per_direction`` replicas (column ``replica``), with the drawn
        bonds ``bonded1``, ``bonded2``, ``rnc1``, ``rnt1``, ``rs1``, ``rnc2``,
        ``rnt2``, ``rs2`` (0 for a missing bond)."""
        ...
    @property
    def material(self) -> Dict[str, Any]:
        """The material, as a dict of the scene format."""
        ...
    @property
    def fabric(self) -> Dict[str, Any]:
        """The fabric, as a dict of the scene format."""
        ...
    @property
    def numerics(self) -> Dict[str, Any]:
        """The numerics, as a dict of the scene format."""
        ...
    def to_bytes(self) -> bytes:
        """The committed state as bytes (magic, format version, checksum)."""
        ...
    @staticmethod
    def from_bytes(data: bytes) -> "Model":
        """A model from :meth:`to_bytes`; ``HbondError`` for bad bytes."""
        ...

@final
class MaterialPoints:
    """``n`` independent material points for a finite-element code.

    The MGIS contract: :meth:`integrate` computes the trial state of every
    point from its committed state, :meth:`update` commits it,
    :meth:`revert` discards it. A point's failure raises
    :class:`PointFailure` with ``point`` and ``step_factor``; a NaN or
    infinite increment raises :class:`InvalidInput` with ``field``
    ``de[i, k]``, ``point`` and ``step_factor = None``. More points than the
    machine's memory holds raise :class:`InvalidInput` naming ``n``.
    """

    def __new__(
        cls,
        n: int,
        material: Optional[Mapping[str, Any]] = None,
        fabric: Optional[Mapping[str, Any]] = None,
        numerics: Optional[Mapping[str, Any]] = None,
        pressure: float = 0.0,
        steps: int = 100,
    ) -> "MaterialPoints": ...
    def integrate(
        self, de: npt.ArrayLike, tangent: bool = True
    ) -> Tuple[npt.NDArray[np.float64], Optional[npt.NDArray[np.float64]]]:
        """Trial stresses ``(n, 3)`` and consistent tangents ``(n, 3, 3)`` (or None)."""
        ...
    def update(self) -> None:
        """Commit the trial state of the last successful :meth:`integrate`."""
        ...
    def revert(self) -> None:
        """Discard the trial state."""
        ...
    def locate_jump(
        self,
        to: npt.ArrayLike,
        start: Optional[npt.ArrayLike] = None,
        bisections: int = 30,
        edge: Literal["first", "last"] = "first",
    ) -> npt.NDArray[np.float64]:
        """Per point ``(n,)``: the fraction ``s`` in ``(0, 1]`` of the path
        ``start + s (to - start)`` (``s to`` without ``start``) just past its
        first new bond failure or collapse (``edge="first"``) or its whole
        jump (``"last"``), to ``2**-bisections``; NaN where there is none
        (docs/theory.md §9.5). Discards the trial state."""
        ...
    def __len__(self) -> int: ...
    @property
    def stress(self) -> npt.NDArray[np.float64]:
        """The committed stresses ``(n, 3)`` [Pa]."""
        ...
    @property
    def strain(self) -> npt.NDArray[np.float64]:
        """The committed strains ``(n, 3)``."""
        ...
    @property
    def volume(self) -> npt.NDArray[np.float64]:
        """The committed volumes ``(n,)``."""
        ...
    @property
    def failure_ratio(self) -> npt.NDArray[np.float64]:
        """The bond failure ratio of each point ``(n,)``."""
        ...
    @property
    def active_fraction(self) -> npt.NDArray[np.float64]:
        """The weight fraction of cells that carry stress ``(n,)``."""
        ...
    @property
    def trial_events(self) -> npt.NDArray[np.int64]:
        """Cells of each point that failed or collapsed in the last :meth:`integrate` ``(n,)``."""
        ...
    @property
    def strength_factor(self) -> npt.NDArray[np.float64]:
        """The factor on the bond strengths of each point ``(n,)``."""
        ...
    @strength_factor.setter
    def strength_factor(self, value: npt.ArrayLike) -> None: ...
    def to_bytes(self) -> bytes:
        """The committed state as bytes (magic, format version, checksum)."""
        ...
    @staticmethod
    def from_bytes(data: bytes) -> "MaterialPoints":
        """Points from :meth:`to_bytes`; ``HbondError`` for bad bytes."""
        ...
    def copy(self) -> "MaterialPoints":
        """An independent deep copy."""
        ...
    def __copy__(self) -> "MaterialPoints": ...
    def __deepcopy__(self, memo: Any) -> "MaterialPoints": ...
    @property
    def material(self) -> Dict[str, Any]:
        """The material, as a dict of the scene format."""
        ...
    @property
    def fabric(self) -> Dict[str, Any]:
        """The fabric, as a dict of the scene format."""
        ...
    @property
    def numerics(self) -> Dict[str, Any]:
        """The numerics, as a dict of the scene format."""
        ...

@final
class DistributedMaterialPoints:
    """``n`` material points as :class:`MaterialPoints`, spread over the
    workers of a Dask cluster: contiguous partitions, each an actor holding
    a ``MaterialPoints`` of its slice. The same interface and the same
    results, bit for bit; a lost worker's partitions are rebuilt elsewhere
    from the snapshots and increments kept on the client."""

    def __init__(
        self,
        client: Any,
        n: int,
        material: Optional[Mapping[str, Any]] = None,
        fabric: Optional[Mapping[str, Any]] = None,
        numerics: Optional[Mapping[str, Any]] = None,
        pressure: float = 0.0,
        steps: int = 100,
        *,
        partitions: Optional[int] = None,
        snapshot_every: int = 20,
        timeout: float = 60.0,
    ) -> None: ...
    def integrate(
        self, de: npt.ArrayLike, tangent: bool = True
    ) -> Tuple[npt.NDArray[np.float64], Optional[npt.NDArray[np.float64]]]:
        """Trial stresses ``(n, 3)`` and consistent tangents ``(n, 3, 3)`` (or None); every partition at once."""
        ...
    def update(self) -> None:
        """Commit the trial state of the last successful :meth:`integrate` (deferred to each partition's next call)."""
        ...
    def revert(self) -> None:
        """Discard the trial state."""
        ...
    def locate_jump(
        self,
        to: npt.ArrayLike,
        start: Optional[npt.ArrayLike] = None,
        bisections: int = 30,
        edge: Literal["first", "last"] = "first",
    ) -> npt.NDArray[np.float64]:
        """Per point ``(n,)``: the fraction ``s`` in ``(0, 1]`` of the path
        ``start + s (to - start)`` (``s to`` without ``start``) just past its
        first new bond failure or collapse (``edge="first"``) or its whole
        jump (``"last"``), to ``2**-bisections``; NaN where there is none
        (docs/theory.md §9.5). Discards the trial state."""
        ...
    def __len__(self) -> int: ...
    @property
    def stress(self) -> npt.NDArray[np.float64]:
        """The committed stresses ``(n, 3)`` [Pa]."""
        ...
    @property
    def strain(self) -> npt.NDArray[np.float64]:
        """The committed strains ``(n, 3)``."""
        ...
    @property
    def volume(self) -> npt.NDArray[np.float64]:
        """The committed volumes ``(n,)``."""
        ...
    @property
    def failure_ratio(self) -> npt.NDArray[np.float64]:
        """The bond failure ratio of each point ``(n,)``."""
        ...
    @property
    def active_fraction(self) -> npt.NDArray[np.float64]:
        """The weight fraction of cells that carry stress ``(n,)``."""
        ...
    @property
    def trial_events(self) -> npt.NDArray[np.int64]:
        """Cells of each point that failed or collapsed in the last :meth:`integrate` ``(n,)``."""
        ...
    @property
    def strength_factor(self) -> npt.NDArray[np.float64]:
        """The factor on the bond strengths of each point ``(n,)``."""
        ...
    @strength_factor.setter
    def strength_factor(self, value: npt.ArrayLike) -> None: ...
    @property
    def material(self) -> Dict[str, Any]:
        """The material, as a dict of the scene format."""
        ...
    @property
    def fabric(self) -> Dict[str, Any]:
        """The fabric, as a dict of the scene format."""
        ...
    @property
    def numerics(self) -> Dict[str, Any]:
        """The numerics, as a dict of the scene format."""
        ...
    @property
    def client(self) -> Any:
        """The ``dask.distributed.Client``."""
        ...
    @property
    def layout(self) -> List[Tuple[int, int, Optional[str]]]:
        """Each partition's ``(start, stop, worker address)``."""
        ...
    @property
    def recoveries(self) -> List[Tuple[str, int, Optional[str], Optional[str]]]:
        """The partitions rebuilt after a lost worker: ``(call, partition, lost, worker)`` named tuples."""
        ...
    def close(self) -> None:
        """Release the partitions' actors."""
        ...
    def __enter__(self) -> "DistributedMaterialPoints": ...
    def __exit__(self, *exc: Any) -> None: ...
    def to_bytes(self) -> bytes:
        """The committed state as bytes (magic, format version, checksum)."""
        ...
    @staticmethod
    def from_bytes(
        data: bytes, client: Any = None, *, snapshot_every: int = 20, timeout: float = 60.0
    ) -> "DistributedMaterialPoints":
        """Distributed points from :meth:`to_bytes` on ``client`` (default: the current one)."""
        ...
    def copy(self) -> "DistributedMaterialPoints":
        """An independent deep copy on the same client, trial included."""
        ...
    def __copy__(self) -> "DistributedMaterialPoints": ...
    def __deepcopy__(self, memo: Any) -> "DistributedMaterialPoints": ...
    def __reduce__(self) -> Any: ...

def run(scene: _SceneLike = None) -> Result:
    """Run a scene and return its :class:`Result` (GIL released)."""
    ...

def default_scene() -> Scene:
    """The default scene, the paper's bonded biaxial test."""
    ...

#: ``progress=`` of the batch functions: ``True`` for a line on standard
#: error, or a callable ``progress(done, total)``.
_Progress = Union[bool, Callable[[int, int], None]]

def sweep(
    scene: _SceneLike,
    grid: Mapping[Union[str, Tuple[str, ...]], Sequence[Any]],
    client: Any = None,
    keep: Literal["summary", "result"] = "summary",
    progress: _Progress = False,
    out: Union[str, "os.PathLike[str]", None] = None,
    force: bool = False,
    resume: bool = False,
) -> Any:
    """Run ``scene`` for every combination of ``grid`` (dotted paths to lists
    of values; a tuple of paths is linked) on local threads or as tasks of a
    ``dask.distributed.Client``; a pandas DataFrame, one row per run.

    ``out=DIR`` writes ``DIR/sweep.csv`` as ``hbond sweep -o DIR`` does, each
    row flushed as its run finishes (with each run's directory when
    ``keep="result"``); an existing sweep there is refused unless
    ``resume=True`` (the same grid and scene: only the missing runs run) or
    ``force=True`` (replaced)."""
    ...

@dataclass
class Calibration:
    """The outcome of :func:`calibrate`: best parameters with their standard
    errors and correlations, the objective, one fitted curve (a pandas
    DataFrame), one Result and the errors per test, runs and wall time."""

    params: Dict[str, float]
    objective: float
    curve: Any
    runs: int
    wall_time_s: float
    result: Optional[Result]
    success: bool
    message: str
    method: str
    uncertainty: Dict[str, float]
    correlation: npt.NDArray[np.float64]
    curves: List[Any]
    results: List[Optional[Result]]
    errors: List[Dict[str, float]]

#: The weights of :func:`calibrate`: on ``q``, ``eps_v`` and ``failure``.
_Weights = Mapping[Literal["q", "eps_v", "failure"], float]

def calibrate(
    tests: Union[_SceneLike, Sequence[Tuple[_SceneLike, Any]]],
    target: Any = None,
    params: Optional[Mapping[str, Tuple[float, float]]] = None,
    client: Any = None,
    method: Literal["least_squares", "differential_evolution"] = "least_squares",
    x0: Optional[Mapping[str, float]] = None,
    seed: int = 0,
    options: Optional[Mapping[str, Any]] = None,
    weights: Union[_Weights, Sequence[_Weights], None] = None,
) -> Calibration:
    """Fit the ``params`` (dotted paths to ``(low, high)``) of one scene to a
    target curve (``calibrate(scene, target, params)``), or of several
    scenes jointly (``calibrate([(scene, target), ...], params=...)``); a
    target has ``eps11`` from the start of the last stage and ``q`` [Pa],
    optionally ``eps_v``, ``failure`` and ``p``. scipy, the runs in
    parallel, on threads or a Dask client."""
    ...

def dem_target(
    data: Union[str, "os.PathLike[str]", Any], stress_scale: float, failure: bool = True
) -> Dict[str, npt.NDArray[np.float64]]:
    """A :func:`calibrate` target from a DEM test in the DEM's units (a CSV
    of examples/dem or a frame with ``eps11``, ``q``, ``eps_v``, ``p`` and
    ``broken_fraction``): stresses times ``stress_scale`` [Pa per DEM unit]."""
    ...

@dataclass
class Ensemble:
    """The outcome of :func:`ensemble`: mean and 5/50/95 % quantiles of ``q``
    and ``eps_v`` on a common strain grid, and the runs' rows."""

    curves: Any
    runs: Any
    completed: int
    wall_time_s: float

def ensemble(
    scene: _SceneLike,
    seeds: Sequence[Any],
    client: Any = None,
    key: str = "material.bond.seed",
    progress: _Progress = False,
) -> Ensemble:
    """One run per value of ``seeds`` at ``key``; the statistics of the curves."""
    ...
