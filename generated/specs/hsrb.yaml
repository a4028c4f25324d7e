# Toyota HSR-B: an omnidirectional base that is not a joint of the URDF (its limits come from
# here), a prismatic arm lift, a 4-DOF arm and wrist. `torso_lift_joint` mimics arm_lift_joint
# x 0.5 in the URDF and carries the head, off the arm's chain; `wrist_ft_sensor_frame_joint` is a
# zero-range revolute dummy on the chain, held fixed with `joints.skip`.
robot: hsrb
urdf: ../robots/hsrb/hsrb.urdf   # relative to this file

base:
  type: omnidirectional
  max_vx: 0.22          # m/s, per axis
  max_vy: 0.22
  max_angular_velocity: 1.0

joints:
  chain: { root: base_footprint, tip: hand_palm_link }
  skip: [wrist_ft_sensor_frame_joint]   # lower = upper = 0 in the URDF
  position_bounds: true

horizon:
  steps: 20
  dt: 0.1

cost:
  Q: { x: 4.0, y: 4.0, theta: 2.0, "*": 0.1 }
  R: { vx: 0.5, vy: 0.5, omega: 0.5, "*": 0.2 }
  terminal: { x: 8.0, y: 8.0, theta: 4.0, "*": 0.2 }

end_effector:
  link: hand_palm_link
  position_weight: 50.0
  orientation_weight: 1.0
  terminal_position_weight: 200.0
  terminal_orientation_weight: 4.0

collision_spheres:                   # centres in the link frames (m)
  - { link: arm_flex_link, center: [0.0, 0.0, 0.1], radius: 0.08 }   # upper arm
  - { link: wrist_flex_link, radius: 0.07 }                          # wrist
  - { link: hand_palm_link, center: [0.0, 0.0, 0.05], radius: 0.07 } # hand

obstacles:
  dimension: 3
  count: 6
  d_safe: 0.3           # base centre: HSR's base radius about 0.22 m plus 0.08 m
  sphere_margin: 0.02
  gamma: 0.3
  cbf_stages: 5
  slack_weight: 1.0e4
  voxel_size: 0.1

solver:
  tolerance: 1.0e-6
  acceptable_tolerance: 1.0e-4
  max_iterations: 100
  time_limit: 0.05
