# Shear at constant mean stress: after the consolidation to 100 kPa, 5 %
# axial strain with p = (sigma11 + sigma22)/2 held at 100 kPa and
# eps12 = 0. Newton holds p to numerics.stress_tolerance times the largest
# stress component (docs/theory.md eq. (56)); 1e-9 here, which holds p to
# better than 1e-8 of its value on every step.
name: loading-constant-p
numerics:
  stress_tolerance: 1.0e-9
stages:
  - {name: consolidation, type: isotropic, pressure: 1.0e5, steps: 100}
  - {name: shear, type: constant_p, axial_strain: 0.05, steps: 500}
