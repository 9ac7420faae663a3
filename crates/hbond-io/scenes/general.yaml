# A general stage: eps11 and eps12 strain-controlled, sigma22 ramped.
name: general
fabric: {directions: 180}
stages:
  - {name: consolidation, type: isotropic, pressure: 1.0e5, steps: 50}
  - {name: mixed, type: general, steps: 200, e11: {strain: 0.01}, s22: {stress: 1.5e5}, e12: {strain: 0.002}}
