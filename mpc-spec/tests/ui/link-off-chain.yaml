# UI test `link-off-chain`: a collision sphere on the head, which moves with a joint off the arm chain.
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
  - { link: head_2_link, center: [0.0, 0.0, 0.0], radius: 0.1 }
obstacles: { count: 2, d_safe: 0.4, gamma: 0.3, cbf_stages: 3, slack_weight: 100.0 }
