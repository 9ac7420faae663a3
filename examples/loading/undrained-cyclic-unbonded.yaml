# Undrained cyclic loading of the unbonded specimen: as
# undrained-cyclic-bonded.yaml without bonds (material.bond: null). The
# contacts slide (up to a third of the cells), and p falls from 100 kPa to
# about 28 kPa in the first cycle, then stays there: the dry analogue of
# the loss of mean stress of an undrained test.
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
