# The paper's bonded biaxial test (Liu, Nicot, Wautier & Darve, Fig. 9):
# isotropic consolidation to 100 kPa, then 10 % axial strain at constant
# lateral stress. Bonds and particles are of the same material; the
# parameters are those chosen to reproduce the paper (docs/paper.md).
name: paper-biaxial-bonded
material:
  radius: 1.0
  particle_stiffness: {normal: 2.0e8, tangential: 2.4e8}   # knp, ktp [N/m]; ktp = 1.2 knp (docs/paper.md)
  friction_angle_deg: 30.0
  rotation_constraint: true          # g = 1 (paper); false: 2011 H-model
  bond:                              # null for an unbonded specimen; left out, this bond (the default)
    stiffness: {normal: 2.0e8, tangential: 2.4e8}          # knb = knp, ktb = ktp [N/m]
    strength: {compression: 5.0e5, traction: 5.0e5, shear: 6.0e5}   # Rnc, Rnt, Rs [N]
fabric:
  opening_angle_deg: 45.0            # alpha0: the best set of the search of docs/paper.md
  directions: 360
  anisotropy: {amplitude: 0.0, direction_deg: 0.0}
  cell_volume: hexagon               # hexagon | box_in | box_out | polygon
numerics:
  scheme: event                      # event | plain
  stress_tolerance: 1.0e-8           # relative
  max_events_per_step: 16
  recontact: true
  threads: 0                         # 0: all cores
stages:
  - {name: consolidation, type: isotropic, pressure: 1.0e5, steps: 100}
  - {name: shear, type: biaxial, lateral_stress: 1.0e5, axial_strain: 0.10, steps: 1000}
output:
  dir: hbond-out/paper-biaxial-bonded  # default: hbond-out/<name>
  every: 1                           # write every n-th step
  track_orientations_deg: [45, 47, 49, 53, 53.5, 55, 71]
