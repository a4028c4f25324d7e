# Hello Robot Stretch 3 from its URDF (docs/porting.md, case 3): a differential base, the lift,
# the telescoping arm's four prismatic segments driven as one DOF (joints.couplings, no URDF
# edit) and the wrist; the base's footprint as two circles.
robot: stretch
urdf: ../robots/stretch/stretch.urdf   # relative to this file

base:
  type: differential
  max_linear_velocity: 0.3      # m/s: not in the URDF (its wheel joints have no <limit>)
  max_angular_velocity: 1.0     # rad/s

joints:
  chain: { root: base_link, tip: link_grasp_center }
  couplings:                    # the arm: one DOF, joint_arm_l3; the other segments follow it
    joint_arm_l2: { follows: joint_arm_l3 }
    joint_arm_l1: { follows: joint_arm_l3 }
    joint_arm_l0: { follows: joint_arm_l3, multiplier: 1.0, offset: 0.0 }
  position_bounds: true
  overrides:                    # the URDF's velocity="1.0" are placeholders
    joint_lift: { max_velocity: 0.15 }
    joint_arm_l3: { max_velocity: 0.05 }     # the whole arm: 4 x 0.05 = 0.2 m/s
    joint_wrist_yaw: { max_velocity: 1.0 }
    joint_wrist_pitch: { max_velocity: 1.0 }
    joint_wrist_roll: { max_velocity: 1.0 }

horizon: { steps: 20, dt: 0.1 }

cost:
  Q: { x: 2.0, y: 2.0, theta: 1.0, "*": 0.05 }
  R: { v: 0.5, omega: 0.5, "*": 0.2 }
  terminal: { x: 4.0, y: 4.0, theta: 2.0, "*": 0.1 }

end_effector:
  link: link_grasp_center
  position_weight: 50.0
  terminal_position_weight: 200.0

collision_spheres:
  - { link: link_arm_l0, center: [0.0, 0.0, 0.0], radius: 0.06 }      # the arm's tip
  - { link: link_wrist_pitch, center: [0.0, 0.0, 0.0], radius: 0.06 } # the wrist
  - { link: link_grasp_center, center: [0.0, 0.0, 0.0], radius: 0.05 } # between the fingers

obstacles:
  dimension: 3
  count: 10
  d_safe: 0.25          # every base point below carries its own radius; this one is unused then
  sphere_margin: 0.02
  gamma: 0.3
  cbf_stages: 5
  slack_weight: 1.0e4
  voxel_size: 0.1
  points:               # the footprint: two overlapping circles along the base (m, base frame)
    - { name: base_front, x: 0.0, y: 0.0, radius: 0.22 }
    - { name: base_rear, x: -0.17, y: 0.0, radius: 0.22 }

solver: { tolerance: 1.0e-6, max_iterations: 100, time_limit: 0.05 }
