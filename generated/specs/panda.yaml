# Franka Panda from its URDF (docs/porting.md, case 5): a fixed-base arm, the spec of
# generated/specs/panda.yaml with the URDF path seen from docs/porting/. No base: no x, y, theta,
# no base velocity limits, no base clearance points; the spheres alone keep the arm clear.
robot: panda
urdf: ../robots/panda/panda.urdf   # relative to this file

base:
  type: fixed

joints:
  chain: { root: root, tip: panda_hand_tcp }
  position_bounds: true

horizon:
  steps: 20
  dt: 0.05

cost:
  Q: { "*": 0.05 }
  R: { "*": 0.1 }

end_effector:
  link: panda_hand_tcp
  position_weight: 100.0
  orientation_weight: 5.0
  terminal_position_weight: 300.0
  terminal_orientation_weight: 15.0

collision_spheres:
  - { link: panda_link3, center: [0.0, 0.0, -0.07], radius: 0.08 }
  - { link: panda_link4, center: [0.0, 0.0, 0.0], radius: 0.08 }
  - { link: panda_link5, center: [0.0, 0.08, -0.12], radius: 0.07 }
  - { link: panda_link7, center: [0.0, 0.0, 0.05], radius: 0.07 }
  - { link: panda_hand, center: [0.0, 0.0, 0.05], radius: 0.07 }

obstacles:
  dimension: 3
  count: 6
  d_safe: 0.1           # unused without base points; kept for the CBF section's shape
  sphere_margin: 0.02
  gamma: 0.4
  cbf_stages: 5
  slack_weight: 1.0e4
  voxel_size: 0.05

solver:
  tolerance: 1.0e-6
  acceptable_tolerance: 1.0e-4
  max_iterations: 100
  time_limit: 0.05
