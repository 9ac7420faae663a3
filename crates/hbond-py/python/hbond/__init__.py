"""hbond: the H-bond model of cemented granular materials.

A granular assembly is a statistical set of hexagonal cells of six grains,
one cell per orientation (Liu, Nicot, Wautier & Darve, *Multiscale
investigation of bonded granular materials: the H-bond model*). Bonds fail
in compression, traction or shear; the macroscopic stress is the
homogenized sum of the cells' stresses.

- :func:`run` runs a scene (a dict, YAML text or a file, as for the ``hbond``
  command) and returns a :class:`Result` of numpy arrays;
- :class:`Model` is the material point, for driving the model by hand;
- :class:`MaterialPoints` are batched material points for a finite-element
  code (integrate, update, revert, the consistent tangent);
  :class:`DistributedMaterialPoints` the same points spread over the workers
  of a Dask cluster, with the same results bit for bit;
- :class:`Scene` is a validated scene;
- :func:`sweep`, :func:`calibrate` and :func:`ensemble` run many scenes, on
  local threads or as Dask tasks (``pip install hbond[distributed]``);
- :class:`HbondError` (a ``ValueError``) is raised for any error; its
  subclasses :class:`InvalidInput` (an invalid scene, parameter or argument,
  with its ``field``) and :class:`PointFailure` (a material point that could
  not be integrated, with its ``point`` and ``step_factor``) say which kind.
"""

from hbond._hbond import (HbondError, InvalidInput, MaterialPoints, Model, PointFailure, Result, Scene, __version__,
                          default_scene, run)
from hbond._distributed import Calibration, Ensemble, calibrate, dem_target, ensemble, sweep
from hbond._points_dist import DistributedMaterialPoints

__all__ = ["HbondError", "InvalidInput", "PointFailure", "MaterialPoints", "Model", "Result", "Scene", "__version__",
           "default_scene", "run",
           "Calibration", "Ensemble", "calibrate", "dem_target", "ensemble", "sweep", "DistributedMaterialPoints"]
