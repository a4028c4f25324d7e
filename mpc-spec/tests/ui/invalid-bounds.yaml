# UI test `invalid-bounds`: lower above upper.
robot: demo
base: { type: differential, max_linear_velocity: 1.0, max_angular_velocity: 1.0 }
joints:
  list:
    - { name: lift, type: prismatic, lower: 0.4, upper: 0.0, max_velocity: 0.1 }
    - { name: wrist, type: continuous, max_velocity: 2.0 }
horizon: { steps: 10, dt: 0.1 }
cost:
  Q: { "*": 1.0 }
  R: { "*": 0.1 }
