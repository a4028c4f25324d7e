# Test-only spec: the safe demo's formulation (generated/specs/fetch_safe.yaml: the same weights,
# dynamics slacks and CBF: d_safe 0.45 m, gamma 0.3, 10 stages, alpha2 1e5) on an
# omnidirectional base, with the torso as its only joint. tests/tests/deadlock.rs drives it
# straight at an obstacle, as sim/tests/deadlock.rs drives fetch_safe's differential base.
robot: omni_detour
base:
  type: omnidirectional
  max_linear_velocity: 1.0
  max_angular_velocity: 1.5
joints:
  list:
    - { name: torso_lift_joint, type: prismatic, lower: 0.0, upper: 0.38615, max_velocity: 0.1 }
horizon: { steps: 20, dt: 0.1 }
cost:
  Q: { x: 10.0, y: 10.0, theta: 5.0, torso_lift_joint: 2.0 }
  R: { vx: 0.1, vy: 0.1, omega: 0.1, torso_lift_joint: 0.1 }
dynamics_slack: { lower: 0.0, upper: 1.0, weight: 1.0e4 }
obstacles: { count: 10, d_safe: 0.45, gamma: 0.3, cbf_stages: 10, slack_weight: 1.0e5, voxel_size: 0.2 }
solver: { tolerance: 1.0e-6, acceptable_tolerance: 1.0e-4, max_iterations: 100, time_limit: 0.05 }
