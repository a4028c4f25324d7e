# Test-only spec: the same base as footprint_circles.yaml, its footprint declared the way that
# fails: its four corner points, each kept at d_safe = 0.1 m. An obstacle point midway between
# two corners is 0.25 m from both, so no CBF row ever sees it (tests/tests/footprint.rs).
robot: footprint_corners
base: { type: differential, max_linear_velocity: 0.5, max_angular_velocity: 1.0 }
joints:
  list:
    - { name: lift, type: prismatic, lower: 0.0, upper: 0.4, max_velocity: 0.1 }
horizon: { steps: 20, dt: 0.1 }
cost:
  Q: { x: 5.0, y: 5.0, theta: 1.0, lift: 0.1 }
  R: { v: 0.5, omega: 0.5, lift: 0.5 }
obstacles:
  count: 2
  d_safe: 0.1
  gamma: 0.3
  cbf_stages: 5
  slack_weight: 1.0e5    # stiff, as the safe demo (fetch_safe.yaml)
  points:
    - { name: front_left, x: 0.4, y: 0.25 }
    - { name: front_right, x: 0.4, y: -0.25 }
    - { name: rear_left, x: -0.4, y: 0.25 }
    - { name: rear_right, x: -0.4, y: -0.25 }
