"""hbond: the H-bond model of cemented granular materials.

A granular assembly is a statistical set of hexagonal cells of six grains,
one cell per orientation (Liu, Nicot, Wautier & Darve, *Multiscale
investigation of bonded granular materials: the H-bond model*). Bonds fail
in compression, traction or shear; the macroscopic stress is the
homogenized sum of the cells' stresses.

- :func:`run` runs a scene (a dict, YAML text or a file, as for the ``hbond``
  command) and returns a :class:`Result` of numpy arrays;
- :class:`Model` is the material point, for driving the model by hand;
- :class:`Scene` is a validated scene;
- :class:`HbondError` (a ``ValueError``) is raised for any error.
"""

from hbond._hbond import HbondError, Model, Result, Scene, __version__, default_scene, run

__all__ = ["HbondError", "Model", "Result", "Scene", "__version__", "default_scene", "run"]
