# Test-only spec: an omnidirectional base (HSR-like) with a 5-joint arm, dynamics slacks and
# obstacles. Exercises the (3 states, 3 controls + 3 slacks) base component of the solver.
robot: omni_arm
base:
  type: omnidirectional
  max_linear_velocity: 0.6
  max_angular_velocity: 1.2
joints:
  list:
    - { name: arm_lift_joint,   type: prismatic,  lower: 0.0,  upper: 0.69, max_velocity: 0.15 }
    - { name: arm_flex_joint,   type: revolute,   lower: -2.62, upper: 0.0, max_velocity: 1.2 }
    - { name: arm_roll_joint,   type: revolute,   lower: -2.09, upper: 3.84, max_velocity: 2.0 }
    - { name: wrist_flex_joint, type: revolute,   lower: -1.92, upper: 1.22, max_velocity: 1.5 }
    - { name: wrist_roll_joint, type: continuous,                           max_velocity: 1.5 }
  position_bounds: true
horizon: { steps: 15, dt: 0.1 }
cost:
  Q: { x: 10.0, y: 10.0, theta: 5.0, "*": 1.0 }
  R: { "*": 0.1 }
  terminal: { "*": 5.0 }
dynamics_slack: { lower: 0.0, upper: 1.0, weight: 1.0e4 }
obstacles: { count: 4, d_safe: 0.4, gamma: 0.3, cbf_stages: 6, slack_weight: 1.0e3 }
