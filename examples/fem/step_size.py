"""The step-size study of ``--fast`` against a balanced run (docs/fem.md,
"The step-size study of --fast"), from the outputs of examples/fem/biaxial.py.

    python examples/fem/step_size.py OUT DIR:LABEL:STEP ... [--nx 10]

prints a Markdown table (the peak, the drop, the residual stress and the
band's inclination, with their differences from the first run) and draws
``axial_stress_steps.png``. The code is :mod:`hbond_fem.step_size`.
"""

import sys

from hbond_fem.step_size import main

if __name__ == "__main__":
    sys.exit(main())
