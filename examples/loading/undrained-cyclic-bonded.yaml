# Undrained cyclic loading of the bonded specimen, the dry analogue of an
# undrained test: the volume is held (d eps22 = -d eps11, so eps_v stays
# at its value after the consolidation) while eps11 goes through 5 cycles
# of amplitude 1e-3; the mean stress p is free and its path is the
# result. No bond fails at this amplitude, and p stays within 0.1 % of
# 100 kPa.
name: loading-undrained-cyclic-bonded
stages:
  - {name: consolidation, type: isotropic, pressure: 1.0e5, steps: 100}
  - name: cycles
    type: cyclic
    control: {e11: {amplitude: 1.0e-3}}
    lateral: isochoric               # d eps22 = -d eps11
    cycles: 5
    steps_per_cycle: 80
