# The unbonded reference specimen of the paper's Fig. 9.
name: paper-biaxial-unbonded
material:
  radius: 1.0
  particle_stiffness: {normal: 2.0e8, tangential: 2.4e8}
  friction_angle_deg: 30.0
  bond: null
fabric:
  opening_angle_deg: 45.0
  directions: 360
stages:
  - {name: consolidation, type: isotropic, pressure: 1.0e5, steps: 100}
  - {name: shear, type: biaxial, lateral_stress: 1.0e5, axial_strain: 0.10, steps: 1000}
output:
  track_orientations_deg: [45, 47, 49, 53, 53.5, 55, 71]
