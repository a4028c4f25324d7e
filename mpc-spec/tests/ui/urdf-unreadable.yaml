# UI test `urdf-unreadable`: a URDF that does not exist.
robot: demo
urdf: no-such-robot.urdf
base: { type: differential, max_linear_velocity: 1.0, max_angular_velocity: 1.0 }
joints:
  chain: { root: base_link, tip: tool }
horizon: { steps: 10, dt: 0.1 }
cost:
  Q: { "*": 1.0 }
  R: { "*": 0.1 }
