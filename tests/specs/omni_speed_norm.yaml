# Test-only spec: tests/specs/omni_detour.yaml with a limit on the speed norm,
# sqrt(vx^2 + vy^2) <= 0.6 m/s, inside the per-axis box |vx|, |vy| <= 1.0 m/s (whose diagonal
# reaches 1.41 m/s). tests/tests/speed_norm.rs drives both diagonally in a closed loop.
robot: omni_speed_norm
base:
  type: omnidirectional
  max_linear_velocity: 1.0
  max_speed: 0.6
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
