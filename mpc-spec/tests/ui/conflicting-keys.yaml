# UI test `conflicting-keys`: both `chain` and `list`.
robot: demo
urdf: arm.urdf
base: { type: differential, max_linear_velocity: 1.0, max_angular_velocity: 1.0 }
joints:
  chain: { root: base_link, tip: tool }
  list:
    - { name: lift, type: prismatic, lower: 0.0, upper: 0.4, max_velocity: 0.1 }
horizon: { steps: 10, dt: 0.1 }
cost:
  Q: { "*": 1.0 }
  R: { "*": 0.1 }
