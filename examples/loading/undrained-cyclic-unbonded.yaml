# Undrained cyclic loading of the unbonded specimen: as
# undrained-cyclic-bonded.yaml without bonds (material.bond: null); the
# contacts slide, and p drifts from cycle to cycle.
name: loading-undrained-cyclic-unbonded
material:
  bond: null                         # unbonded: frictional contacts only
stages:
  - {name: consolidation, type: isotropic, pressure: 1.0e5, steps: 100}
  - name: cycles
    type: cyclic
    control: {e11: {amplitude: 1.0e-3}}
    lateral: isochoric
    cycles: 5
    steps_per_cycle: 80
