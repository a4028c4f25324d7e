# UI test `zero-range-joint`: a revolute joint with lower = upper.
robot: demo
urdf: arm.urdf
base: { type: differential, max_linear_velocity: 1.0, max_angular_velocity: 1.0 }
joints:
  chain: { root: base_link, tip: dummy_link }
horizon: { steps: 10, dt: 0.1 }
cost:
  Q: { "*": 1.0 }
  R: { "*": 0.1 }
