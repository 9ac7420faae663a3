# Drained cyclic loading above the first bond failures: as
# drained-cyclic-elastic.yaml, at an amplitude of 5e-3. Bonds break in the
# first cycle (176 failure events), a few in the next ones (12, 2, 2),
# then none: the specimen shakes down (the `cycle` column of history.csv
# numbers the cycles, failures.csv dates each failure by its step).
name: loading-drained-cyclic-failing
stages:
  - {name: consolidation, type: isotropic, pressure: 1.0e5, steps: 100}
  - name: cycles
    type: cyclic
    control: {e11: {amplitude: 5.0e-3}}
    lateral: stress
    cycles: 5
    steps_per_cycle: 80
