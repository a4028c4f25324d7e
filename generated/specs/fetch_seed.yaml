# The seed's whole-body MPC, exactly as the reference formulation writes it
# (shared seed 000_4e9777b1dde0ba94): Fetch, differential base, torso lift, 7-DOF arm,
# Euler dynamics relaxed by slacks in [0, 1], quadratic tracking cost, velocity limits,
# discrete-time CBFs on the first 5 stages against the 10 nearest obstacle points.
# Fetch's URDF is CC BY-NC-SA and not redistributed: its joints are listed here, with the
# limits of fetch_description/robots/fetch.urdf (tag 0.8.3).
robot: fetch_seed

base:
  type: differential
  max_linear_velocity: 1.0    # |v| <= 1.0 m/s
  max_angular_velocity: 1.5   # |omega| <= 1.5 rad/s

joints:
  list:
    - { name: torso_lift_joint,    type: prismatic,  lower: 0.0,     upper: 0.38615, max_velocity: 0.1 }
    - { name: shoulder_pan_joint,  type: revolute,   lower: -1.6056, upper: 1.6056,  max_velocity: 1.256 }
    - { name: shoulder_lift_joint, type: revolute,   lower: -1.221,  upper: 1.518,   max_velocity: 1.454 }
    - { name: upperarm_roll_joint, type: continuous,                                 max_velocity: 1.571 }
    - { name: elbow_flex_joint,    type: revolute,   lower: -2.251,  upper: 2.251,   max_velocity: 1.521 }
    - { name: forearm_roll_joint,  type: continuous,                                 max_velocity: 1.571 }
    - { name: wrist_flex_joint,    type: revolute,   lower: -2.16,   upper: 2.16,    max_velocity: 2.268 }
    - { name: wrist_roll_joint,    type: continuous,                                 max_velocity: 2.268 }
  position_bounds: false      # the seed imposes no state bounds

horizon:
  steps: 20
  dt: 0.1

cost:
  # Q = diag(10, 10, 5, 2, 1 x7) over [x, y, theta, torso, arm x7]
  Q: { x: 10.0, y: 10.0, theta: 5.0, torso_lift_joint: 2.0, "*": 1.0 }
  # R = diag(0.1, 0.1, 0.1, 0.05 x7) over [v, omega, torso, arm x7]
  R: { v: 0.1, omega: 0.1, torso_lift_joint: 0.1, "*": 0.05 }

dynamics_slack:
  lower: 0.0
  upper: 1.0
  weight: 1.0e4               # alpha1

obstacles:
  count: 10
  d_safe: 0.45
  gamma: 0.3
  cbf_stages: 5               # M
  slack_weight: 1.0e3         # alpha2
  voxel_size: 0.2
  clearance_rows: false       # the seed's formulation: obstacle rows on the first M stages only

solver:
  tolerance: 1.0e-6
  acceptable_tolerance: 1.0e-4
  max_iterations: 100
  time_limit: 0.05
