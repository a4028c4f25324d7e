# Hello Robot Stretch 3: a differential base, a lift on the mast, a telescoping arm of four
# prismatic segments and a 3-DOF wrist. The four segments move as one: `joints.couplings` makes
# joint_arm_l2, l1 and l0 follow joint_arm_l3, so the arm is one decision variable (the arm's
# extension is 4 x joint_arm_l3), with no edit of the URDF (which has no <mimic> tags).
robot: stretch
urdf: ../robots/stretch/stretch.urdf   # relative to this file

base:
  type: differential
  max_linear_velocity: 0.3
  max_angular_velocity: 1.0

joints:
  chain: { root: base_link, tip: link_grasp_center }
  position_bounds: true
  couplings:
    joint_arm_l2: { follows: joint_arm_l3 }
    joint_arm_l1: { follows: joint_arm_l3 }
    joint_arm_l0: { follows: joint_arm_l3, multiplier: 1.0, offset: 0.0 }
  overrides:
    # The URDF gives every joint velocity="1.0", a placeholder; these are slower, chosen here.
    joint_lift: { max_velocity: 0.15 }
    joint_arm_l3: { max_velocity: 0.05 }   # the whole arm: 4 x 0.05 = 0.2 m/s
    joint_wrist_yaw: { max_velocity: 1.0 }
    joint_wrist_pitch: { max_velocity: 1.0 }
    joint_wrist_roll: { type: continuous, max_velocity: 1.0 }   # the roll wraps (URDF: ±3.14)

horizon:
  steps: 20
  dt: 0.1

cost:
  Q: { x: 2.0, y: 2.0, theta: 1.0, "*": 0.1 }
  R: { v: 0.5, omega: 0.5, joint_arm_l3: 2.0, "*": 0.2 }
  terminal: { x: 4.0, y: 4.0, theta: 2.0, "*": 0.2 }

end_effector:
  link: link_grasp_center
  position_weight: 50.0
  terminal_position_weight: 200.0

collision_spheres:                   # centres at the link origins (m)
  - { link: link_lift, radius: 0.08 }         # the lift carriage on the mast
  - { link: link_arm_l0, radius: 0.06 }       # the arm's tip segment
  - { link: link_wrist_pitch, radius: 0.06 }  # the wrist

obstacles:
  dimension: 3
  count: 6
  d_safe: 0.3           # base centre: Stretch's base (about 0.34 x 0.33 m) plus a margin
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
