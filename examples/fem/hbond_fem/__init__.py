"""A small finite-element code with an H-bond material point at every Gauss
point (``hbond.MaterialPoints``): the plane-strain biaxial test of docs/fem.md.

- :mod:`hbond_fem.mesh`: the specimen, its mesh, B-matrices and loads;
- :mod:`hbond_fem.assembly`: strains, internal forces and the stiffness;
- :mod:`hbond_fem.solver`: the global Newton iteration with a line search,
  and its linear solvers (``--linear-solver``, docs/fem.md "A faster solve");
- :mod:`hbond_fem.cascade`: brittle jumps located and relaxed
  (docs/theory.md §9.5);
- :mod:`hbond_fem.loading`: :class:`Biaxial`, the material points and the
  load-step loop;
- :mod:`hbond_fem.gradient`: the second-gradient regularization with an
  internal length (``--internal-length``, docs/fem.md "Regularization");
- :mod:`hbond_fem.post`: ``response.csv``, the band fits, the figures;
- :mod:`hbond_fem.cli`, :mod:`hbond_fem.budgets`, :mod:`hbond_fem.figures`,
  :mod:`hbond_fem.regularization`: the commands behind
  ``examples/fem/biaxial.py``, ``cascade.py``, ``figures.py`` and
  ``regularization.py``.

Install it with ``pip install -e examples/fem`` (the hbond wheel with its
``fem`` extra installed first); the scripts of ``examples/fem`` also find it
next to them.
"""

from .assembly import WORK, Assembly
from .gradient import SecondGradient, check_internal_length
from .loading import MATERIAL, OPENING_ANGLE_DEG, Biaxial
from .mesh import Specimen
from .post import RESPONSE_COLUMNS, ResponseWriter, StepResult, balance_summary, plot_field, plot_response, read_response, write_csv
from .solver import KrylovSolver, NewtonOptions, NotConverged, newton

__all__ = [
    "WORK",
    "Assembly",
    "SecondGradient",
    "check_internal_length",
    "MATERIAL",
    "OPENING_ANGLE_DEG",
    "Biaxial",
    "Specimen",
    "RESPONSE_COLUMNS",
    "ResponseWriter",
    "StepResult",
    "balance_summary",
    "plot_field",
    "plot_response",
    "read_response",
    "write_csv",
    "KrylovSolver",
    "NewtonOptions",
    "NotConverged",
    "newton",
]
