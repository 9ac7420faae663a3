"""Type stubs of hbond: the H-bond model of cemented granular materials."""

import os
from typing import Any, Dict, List, Mapping, Optional, Sequence, Union, final

import numpy as np
import numpy.typing as npt

__version__: str
__all__ = ["HbondError", "Model", "Result", "Scene", "__version__", "default_scene", "run"]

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
    def save(self, dir: Union[str, "os.PathLike[str]"]) -> None:
        """Write the files of ``hbond run`` into ``dir``."""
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
    def run_stage(self, stage: Mapping[str, Any]) -> _Table:
        """Run one stage dict of the scene format; return its history rows."""
        ...
    def copy(self) -> "Model":
        """An independent deep copy."""
        ...
    def __copy__(self) -> "Model": ...
    def __deepcopy__(self, memo: Any) -> "Model": ...
    def cells(self) -> _Table:
        """The state of every orientation."""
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

def run(scene: _SceneLike = None) -> Result:
    """Run a scene and return its :class:`Result` (GIL released)."""
    ...

def default_scene() -> Scene:
    """The default scene, the paper's bonded biaxial test."""
    ...
