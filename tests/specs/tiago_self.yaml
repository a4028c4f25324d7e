# PAL TIAGo, whole body, kept clear of itself (issue 34): generated/specs/tiago_wb.yaml with named
# spheres on the torso, the mast and the base, and a `self_collision` block that pairs the arm's
# spheres with them (and with each other) from the kinematic tree. The rest is tiago_wb's:
# the forward kinematics of its URDF compiled into the kernels, so that
# base, torso and arm share one motion. The gripper's grasp frame tracks a target pose given in
# the map frame at every stage; five spheres on the arm and gripper and the base centre keep
# clear of 3-D obstacle points (a table edge, a shelf board, boxes) through discrete-time CBFs.
# The joint-space reference only regularizes the posture (small Q on the joints); the base
# reference is the planner's path, weighted lightly so the base may give way to the reach.
# The dynamics are exact Euler steps (no dynamics slacks): every stage stays feasible without
# them (the controls are free within their limits and the CBFs are soft).
robot: tiago_self
urdf: ../../generated/robots/tiago/tiago.urdf   # relative to this file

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

collision_spheres:                  # centres in the link frames (m)
  # The arm and gripper, from the URDF's arm geometry (tiago_wb's five spheres, named).
  - { name: upper_arm, link: arm_3_link, center: [-0.01, -0.0135, -0.111], radius: 0.075 }
  - { name: elbow, link: arm_4_link, center: [0.0, 0.0, 0.0], radius: 0.07 }
  - { name: forearm, link: arm_4_link, center: [-0.081, 0.01, 0.0135], radius: 0.06 }
  - { name: wrist, link: arm_6_link, center: [0.0, 0.0, 0.0], radius: 0.065 }
  - { name: gripper, link: gripper_link, center: [0.0, 0.0, -0.06], radius: 0.07 }
  # The mast: four spheres of 0.14 m along the axis of its 0.23 x 0.23 x 0.55 m collision box.
  # They reach 2.5 cm past its faces and leave its vertical edges out by up to 4 cm: a tighter
  # fit than a full cover (`mpc spheres --link torso_fixed_column_link --max 3` overshoots by
  # 9.5 cm), so that the tucked arm, 4 cm in front of the mast, starts clear of it.
  - { name: mast_1, link: torso_fixed_column_link, center: [0, 0, 0.069], radius: 0.14 }
  - { name: mast_2, link: torso_fixed_column_link, center: [0, 0, 0.206], radius: 0.14 }
  - { name: mast_3, link: torso_fixed_column_link, center: [0, 0, 0.344], radius: 0.14 }
  - { name: mast_4, link: torso_fixed_column_link, center: [0, 0, 0.481], radius: 0.14 }
  # The torso's lifting body and the base: their collision geometry is meshes, so these are
  # rough (a sphere between the lift's origin and the arm's mount, and one over the base's
  # 0.27 m radius body); check them with `mpc fk --link` and the replay view.
  - { name: torso, link: torso_lift_link, center: [0.05, 0.0, -0.1], radius: 0.15 }
  - { name: base, link: base_link, center: [0.0, 0.0, 0.0], radius: 0.27 }

self_collision:
  margin: 0.02          # kept beyond touching (m)
  auto: true            # every pair of spheres on links two or more movable joints apart,
  # but these two: arm_5 turns the forearm about its own axis, on which arm_6_link's origin
  # sits, so their distances never change
  skip: [[elbow, wrist], [forearm, wrist]]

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
