"""The mesh-objectivity study of the regularization (docs/fem.md,
"Regularization"), from the outputs of examples/fem/biaxial.py run with
``--internal-length``.

    python examples/fem/regularization.py OUT DIR:LABEL:NX:NY[:SKEW:JITTER] ... [--step 60]

prints a Markdown table (band inclination, width, peak, the difference of
the load–displacement curves after the peak) and draws the fields side by
side. The code is :mod:`hbond_fem.regularization`.
"""

import sys

from hbond_fem.regularization import main

if __name__ == "__main__":
    sys.exit(main())
