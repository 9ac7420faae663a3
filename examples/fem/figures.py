"""The figures of docs/fem.md, from the outputs of examples/fem/biaxial.py.

    python examples/fem/figures.py OUT RUN[:LABEL:NX:NY:STEP] ... [--directions 30]

For each run directory: the fields of ``fields_stepSTEP.npz`` on the
deformed mesh (accumulated shear strain, shear strain since the peak, bond
failure ratio), and one figure of every run's axial-stress curve beside one
material point (``hbond.Model``, a ``biaxial`` stage on the same strain
steps).

The code is :mod:`hbond_fem.figures`.
"""

import sys

from hbond_fem.figures import main

if __name__ == "__main__":
    sys.exit(main())
