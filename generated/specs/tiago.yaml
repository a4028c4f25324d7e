# PAL TIAGo: the seed's structure (differential base, torso lift, 7-DOF arm) built from the
# robot's URDF, with the joints' position limits imposed as state bounds.
robot: tiago
urdf: ../robots/tiago/tiago.urdf   # relative to this file

base:
  type: differential
  max_linear_velocity: 1.0
  max_angular_velocity: 1.0

joints:
  chain: { root: base_footprint, tip: arm_tool_link }
  position_bounds: true
  overrides:
    torso_lift_joint: { max_velocity: 0.05 }   # slower than the URDF's 0.07 m/s

horizon:
  steps: 20
  dt: 0.1

cost:
  Q: { x: 10.0, y: 10.0, theta: 5.0, torso_lift_joint: 2.0, "*": 1.0 }
  R: { v: 0.1, omega: 0.1, torso_lift_joint: 0.1, "*": 0.05 }
  terminal: { x: 20.0, y: 20.0, theta: 10.0, "*": 2.0 }

dynamics_slack:
  lower: 0.0
  upper: 1.0
  weight: 1.0e4

obstacles:
  count: 10
  d_safe: 0.45
  gamma: 0.3
  cbf_stages: 5
  slack_weight: 1.0e3
  voxel_size: 0.2

solver:
  tolerance: 1.0e-6
  acceptable_tolerance: 1.0e-4
  max_iterations: 100
  time_limit: 0.05
