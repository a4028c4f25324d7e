# UI test `no-kinematics`: an end-effector task on joints given as a list (no URDF geometry).
robot: demo
base: { type: differential, max_linear_velocity: 1.0, max_angular_velocity: 1.0 }
joints:
  list:
    - { name: lift, type: prismatic, lower: 0.0, upper: 0.4, max_velocity: 0.1 }
horizon: { steps: 10, dt: 0.1 }
cost:
  Q: { "*": 1.0 }
  R: { "*": 0.1 }
end_effector: { link: hand, position_weight: 10.0 }
