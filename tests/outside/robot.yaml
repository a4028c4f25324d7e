robot: testbot
urdf: testbot.urdf
base: { type: differential, max_linear_velocity: 0.8, max_angular_velocity: 1.2 }
joints:
  chain: { root: base_link, tip: hand }
  position_bounds: false
horizon: { steps: 15, dt: 0.1 }
cost:
  Q: { x: 10.0, y: 10.0, theta: 5.0, "*": 1.0 }
  R: { v: 0.1, omega: 0.1, "*": 0.05 }
dynamics_slack: { lower: 0.0, upper: 1.0, weight: 1.0e4 }
obstacles: { count: 4, d_safe: 0.4, gamma: 0.3, cbf_stages: 5, slack_weight: 1.0e3, voxel_size: 0.2 }
solver: { tolerance: 1.0e-6 }
