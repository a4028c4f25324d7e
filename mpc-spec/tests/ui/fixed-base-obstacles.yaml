# UI test `fixed-base-obstacles`: obstacles with a fixed base.
robot: demo
base: { type: fixed }
joints:
  list:
    - { name: lift, type: prismatic, lower: 0.0, upper: 0.4, max_velocity: 0.1 }
    - { name: wrist, type: continuous, max_velocity: 2.0 }
horizon: { steps: 10, dt: 0.1 }
cost:
  Q: { "*": 1.0 }
  R: { "*": 0.1 }
obstacles:
  count: 10
  d_safe: 0.45
  gamma: 0.3
  cbf_stages: 5
  slack_weight: 1.0e3
