# Drained cyclic loading below the first bond failures: after the
# consolidation to 100 kPa, eps11 goes through 5 triangle cycles of
# amplitude 2e-3 (up to +A, down to -A, back) with sigma22 held at
# 100 kPa. The bonds all hold (q stays below about 1.4e5 Pa) and no
# contact slides, so the cycles retrace each other up to the time
# integration: the forward Euler length update (docs/theory.md eq. (7))
# leaves about 2e-4 of the stress per cycle at 20 steps a quarter
# (numerics.kinematics: exponential, eq. (8), and more steps reduce it).
# drained-cyclic-failing.yaml is the same test above the threshold (first
# failures between A = 2.5e-3 and 3e-3).
name: loading-drained-cyclic-elastic
stages:
  - {name: consolidation, type: isotropic, pressure: 1.0e5, steps: 100}
  - name: cycles
    type: cyclic
    control: {e11: {amplitude: 2.0e-3}}
    lateral: stress                  # sigma22 held at its start value (drained)
    cycles: 5
    steps_per_cycle: 80              # a multiple of 4: 20 steps a quarter
