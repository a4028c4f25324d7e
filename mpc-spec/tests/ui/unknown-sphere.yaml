# UI test `unknown-sphere`: a self-collision pair names a sphere that no sphere is named.
robot: tiago
urdf: ../../../generated/robots/tiago/tiago.urdf
base: { type: differential, max_linear_velocity: 1.0, max_angular_velocity: 1.0 }
joints:
  chain: { root: base_footprint, tip: arm_tool_link }
horizon: { steps: 10, dt: 0.1 }
cost:
  Q: { "*": 1.0 }
  R: { "*": 0.1 }
collision_spheres:
  - { name: gripper, link: gripper_link, center: [0.0, 0.0, -0.06], radius: 0.07 }
  - { name: mast, link: torso_fixed_column_link, center: [0.0, 0.0, 0.3], radius: 0.15 }
self_collision:
  pairs: [[gripper, mats]]
