# A proportional strain path after consolidation: d(eps22) = lambda d(eps11).
# lambda = -0.8 is contractant, -1 isochoric, -1.2 dilatant (paper Fig. 11).
name: proportional
stages:
  - {name: consolidation, type: isotropic, pressure: 1.0e5, steps: 100}
  - {name: path, type: proportional, lambda: -1.0, axial_strain: 0.05, steps: 500}
