# Toyota HSR-B from its URDF (docs/porting.md, cases 1 and 4): an omnidirectional base that is
# not a URDF joint, the arm chain from base_footprint to the palm, the mimic torso off the chain
# and the zero-range dummy joint on it.
robot: hsrb
urdf: ../robots/hsrb/hsrb.urdf   # relative to this file

base:
  type: omnidirectional         # x, y, theta; controls vx, vy (body frame), omega
  max_linear_velocity: 0.3      # m/s: not in the URDF (its base joints are the drive unit's)
  max_vx: 0.3                   # m/s forward and back (the default: max_linear_velocity)
  max_vy: 0.2                   # m/s sideways: slower, a choice; take your base controller's limits
  max_speed: 0.3                # m/s: the norm sqrt(vx^2 + vy^2); without it a diagonal reaches 0.36
  max_angular_velocity: 1.0     # rad/s

joints:
  chain: { root: base_footprint, tip: hand_palm_link }
  skip: [wrist_ft_sensor_frame_joint]   # revolute 0 ... 0: a frame for the F/T sensor, not a DOF
  position_bounds: true
  overrides:
    arm_lift_joint: { max_velocity: 0.15 }   # slower than the URDF's 0.2 m/s

horizon: { steps: 20, dt: 0.1 }

cost:
  Q: { x: 2.0, y: 2.0, theta: 1.0, "*": 0.05 }
  R: { vx: 0.5, vy: 0.5, omega: 0.5, "*": 0.2 }
  terminal: { x: 4.0, y: 4.0, theta: 2.0, "*": 0.1 }

end_effector:
  link: hand_palm_link
  position_weight: 50.0
  terminal_position_weight: 200.0

collision_spheres:               # centres in the link frames (m)
  - { link: arm_flex_link, center: [0.0, 0.0, 0.12], radius: 0.07 }   # upper arm, lower half
  - { link: arm_flex_link, center: [0.0, 0.0, 0.26], radius: 0.07 }   # upper arm, upper half
  - { link: wrist_flex_link, center: [0.0, 0.0, 0.0], radius: 0.06 }  # wrist
  - { link: hand_palm_link, center: [0.0, 0.0, 0.05], radius: 0.07 }  # hand

obstacles:
  dimension: 3
  count: 10
  d_safe: 0.33          # unused: the base circle below carries its own radius
  sphere_margin: 0.02
  gamma: 0.3
  cbf_stages: 5
  slack_weight: 1.0e4
  voxel_size: 0.2
  points:               # the round base: one circle, HSR's radius (about 0.215 m) plus 0.115 m
    - { name: base, x: 0.0, y: 0.0, radius: 0.33 }

solver: { tolerance: 1.0e-6, max_iterations: 100, time_limit: 0.05 }
