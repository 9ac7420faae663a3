"""Plane-strain biaxial compression of a bonded specimen: finite elements
(scikit-fem) with an H-bond material point at every Gauss point
(``hbond.MaterialPoints``).

The specimen is ``width × height`` (1:2), meshed with bilinear quads and
2×2 Gauss points. The platens are rigid and smooth: the bottom is fixed
vertically (one node also horizontally), the top is displaced downward. The
confining pressure is a traction on the lateral faces. Every Gauss point is
first consolidated to that pressure (``MaterialPoints(pressure=...)``), so
the initial state is in equilibrium. Small strain.

Each load step is solved by a global Newton iteration on the force residual
with the consistent tangent of ``MaterialPoints.integrate``; the step is
cut when Newton does not converge or a material point fails (its
``step_factor``). A brittle cascade that no displacement balances at once
is relaxed: the jump is located, committed and the step solved again. With
``--fast`` (or ``relaxations=1``) a step gets one relaxation, and a step still
unbalanced after it is committed with its residual in ``response.csv``
(docs/fem.md, "Cost"). The material's convention is kept: compression positive,
components ``[11, 22, 12]`` with axis 1 vertical (the axial direction, as in
the ``biaxial`` stage) and axis 2 horizontal.

    python examples/fem/biaxial.py --nx 20 --ny 40 --fast --out fem-out

writes ``response.csv``, PNG figures and one progress line per step. Needs
the wheel's ``fem`` extra: ``pip install scikit-fem matplotlib``. The code is
the package ``hbond_fem`` next to this script (``pip install -e examples/fem``
to import it from anywhere); this script is its command line
(:func:`hbond_fem.cli.main`).
"""

import sys

from hbond_fem.cli import main

if __name__ == "__main__":
    sys.exit(main())
