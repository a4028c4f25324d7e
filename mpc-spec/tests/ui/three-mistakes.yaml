# UI test: three independent mistakes, all reported at once.
robot: fetch
base:
  type: differential
  max_linear_velocity: 1.0
  max_angular_velocity: 1.5
joints:
  list:
    - { name: torso_lift_joint, type: prismatic, lower: 0.0, upper: 0.38615, max_velocity: 0.1 }
    - { name: wrist_roll_joint, type: continuous, max_velocity: 2.268 }
horizon:
  steps: 20
  dt: -0.1
cost:
  Q: { x: 10.0, y: 10.0, theta: 5.0, wrist_rol_joint: 2.0, "*": 1.0 }
  R: { "*": 0.1 }
colour: blue
