# PAL TIAGo, whole body: the forward kinematics of its URDF compiled into the kernels, so that
# base, torso and arm share one motion. The gripper's grasp frame tracks a target pose given in
# the map frame at every stage; five spheres on the arm and gripper and the base centre keep
# clear of 3-D obstacle points (a table edge, a shelf board, boxes) through discrete-time CBFs.
# The joint-space reference only regularizes the posture (small Q on the joints); the base
# reference is the planner's path, weighted lightly so the base may give way to the reach.
# The dynamics are exact Euler steps (no dynamics slacks): every stage stays feasible without
# them (the controls are free within their limits and the CBFs are soft).
robot: tiago_wb
urdf: ../robots/tiago/tiago.urdf   # relative to this file

base:
  type: differential
  max_linear_velocity: 0.8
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
  Q: { x: 2.0, y: 2.0, theta: 1.0, torso_lift_joint: 0.1, "*": 0.05 }
  R: { v: 0.5, omega: 0.5, torso_lift_joint: 0.5, "*": 0.2 }
  terminal: { x: 4.0, y: 4.0, theta: 2.0, "*": 0.1 }

end_effector:
  link: gripper_grasping_frame     # the grasp point between the fingers
  position_weight: 50.0            # on |p - p_target|^2 (m^-2)
  orientation_weight: 2.0          # on |R - R_target|_F^2
  terminal_position_weight: 200.0
  terminal_orientation_weight: 8.0

collision_spheres:                  # centres in the link frames (m), from the URDF's arm geometry
  - { link: arm_3_link, center: [-0.01, -0.0135, -0.111], radius: 0.075 }   # upper arm
  - { link: arm_4_link, center: [0.0, 0.0, 0.0], radius: 0.07 }             # elbow
  - { link: arm_4_link, center: [-0.081, 0.01, 0.0135], radius: 0.06 }      # forearm
  - { link: arm_6_link, center: [0.0, 0.0, 0.0], radius: 0.065 }            # wrist
  - { link: gripper_link, center: [0.0, 0.0, -0.06], radius: 0.07 }         # gripper

obstacles:
  dimension: 3          # (x, y, z) points from a 3-D sensor; the base centre uses the plane
  count: 10
  d_safe: 0.35          # base centre: TIAGo's base radius 0.27 m plus 0.08 m
  sphere_margin: 0.02   # added to every sphere radius
  gamma: 0.3
  cbf_stages: 5
  slack_weight: 1.0e4
  voxel_size: 0.2

solver:
  tolerance: 1.0e-6
  acceptable_tolerance: 1.0e-4
  max_iterations: 100
  time_limit: 0.05
