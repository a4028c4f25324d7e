# Test-only spec: a differential base whose 0.8 x 0.5 m footprint is declared as two circles along
# the base (radius 0.33 m at x = -0.2 and +0.2: together they cover the rectangle, whose corners
# are 0.32 m from the nearer centre), each with the base's CBF. tests/tests/footprint.rs drives
# it at an obstacle point on its centreline, which passes between the footprint's front corners.
robot: footprint_circles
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
  d_safe: 0.1            # unused: every point below has its own radius
  gamma: 0.3
  cbf_stages: 5
  slack_weight: 1.0e5    # stiff, as the safe demo (fetch_safe.yaml)
  points:
    - { name: rear, x: -0.2, y: 0.0, radius: 0.33 }
    - { name: front, x: 0.2, y: 0.0, radius: 0.33 }
