# The reference for the loading paths of this directory: the paper's
# bonded biaxial test (isotropic consolidation to 100 kPa, then 10 % axial
# strain at a lateral stress of 100 kPa) with the paper's material and
# fabric, every key left out taking its default (`hbond validate` prints
# them). Its first peak of q is where `hbond probe` finds the first
# directions of non-positive second-order work:
#   hbond probe examples/loading/biaxial.yaml --after shear --step 66
name: loading-biaxial
stages:
  - {name: consolidation, type: isotropic, pressure: 1.0e5, steps: 100}
  - {name: shear, type: biaxial, lateral_stress: 1.0e5, axial_strain: 0.10, steps: 1000}
