# Test-only spec: the seed's robot with exact dynamics (no dynamics slacks) and a terminal cost.
# Exercises the (3 states, 2 controls) base and (1 state, 1 control) joint components.
robot: fetch_no_slack
base: { type: differential, max_linear_velocity: 1.0, max_angular_velocity: 1.5 }
joints:
  list:
    - { name: torso_lift_joint,    type: prismatic,  lower: 0.0,     upper: 0.38615, max_velocity: 0.1 }
    - { name: shoulder_pan_joint,  type: revolute,   lower: -1.6056, upper: 1.6056,  max_velocity: 1.256 }
    - { name: upperarm_roll_joint, type: continuous,                                 max_velocity: 1.571 }
horizon: { steps: 20, dt: 0.1 }
cost:
  Q: { x: 10.0, y: 10.0, theta: 5.0, "*": 1.0 }
  R: { "*": 0.1 }
  terminal: { x: 20.0, y: 20.0, "*": 2.0 }
obstacles: { count: 5, d_safe: 0.45, gamma: 0.3, cbf_stages: 5, slack_weight: 1.0e3 }
