# Figs. 11-12: proportional strain path d(eps22) = -1.2 d(eps11).
# Parameters: see docs/paper.md (Table 1 of the paper is lost; these are
# hbond's choices, recorded there with the reasons).
name: paper-proportional-lambda-1.2
material:
  radius: 1.0
  particle_stiffness: {normal: 2.0e8, tangential: 2.4e8}   # knp, ktp [N/m]; ktp = 1.2 knp
  friction_angle_deg: 30.0
  rotation_constraint: true
  bond:
    stiffness: {normal: 2.0e8, tangential: 2.4e8}          # knb = knp, ktb = ktp
    strength: {compression: 5.0e5, traction: 5.0e5, shear: 6.0e5}
fabric:
  opening_angle_deg: 45.0            # dense specimen, the best set of the search (docs/paper.md)
  directions: 360
  cell_volume: hexagon
stages:
  - {name: consolidation, type: isotropic, pressure: 1.0e5, steps: 100}
  - {name: path, type: proportional, lambda: -1.2, axial_strain: 0.05, steps: 500}
output:
  every: 1
  track_orientations_deg: []
