"""Speed against equilibrium: one specimen solved with every step balanced
(as many relaxations as each cascade needs) and with relaxation budgets per
load step, whose steps may end unbalanced (docs/fem.md, "Cost").

    python examples/fem/cascade.py --nx 10 --ny 20 --directions 30 --strain 0.01 --steps 50 --out cascade

prints a Markdown table (wall time, unbalanced steps and their residuals,
the peak, the strain of the post-peak drop, the residual stress and the
band) and draws ``axial_stress_budgets.png``.

The code is :mod:`hbond_fem.budgets`.
"""

import sys

from hbond_fem.budgets import main

if __name__ == "__main__":
    sys.exit(main())
