# Test-only spec: a fixed-base arm (Panda's joint limits), no obstacles: no soft rows at all.
robot: fixed_arm
base: { type: fixed }
joints:
  list:
    - { name: j1, type: revolute, lower: -2.8973, upper: 2.8973, max_velocity: 2.175 }
    - { name: j2, type: revolute, lower: -1.7628, upper: 1.7628, max_velocity: 2.175 }
    - { name: j3, type: revolute, lower: -2.8973, upper: 2.8973, max_velocity: 2.175 }
    - { name: j4, type: revolute, lower: -3.0718, upper: -0.0698, max_velocity: 2.175 }
  position_bounds: true
horizon: { steps: 10, dt: 0.05 }
cost:
  Q: { "*": 4.0 }
  R: { "*": 0.02 }
