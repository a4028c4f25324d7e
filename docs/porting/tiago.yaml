# PAL TIAGo from its URDF (docs/porting.md, case 2): a differential base that is not a URDF
# joint, the prismatic torso and the 7-DOF arm on one chain, the grasp frame on a map-frame
# target, five spheres on the arm and gripper, the round base as one circle.
robot: tiago
urdf: ../../generated/robots/tiago/tiago.urdf   # relative to this file

base:
  type: differential
  max_linear_velocity: 0.8      # m/s: not in the URDF (the wheels are continuous joints)
  max_angular_velocity: 1.0     # rad/s

joints:
  chain: { root: base_footprint, tip: arm_tool_link }   # torso_lift_joint, arm_1_joint ... arm_7_joint
  position_bounds: true         # the roll joints arm_3, arm_5, arm_7 have stops: keep them bounded
  overrides:
    torso_lift_joint: { max_velocity: 0.05 }   # slower than the URDF's 0.07 m/s

horizon: { steps: 20, dt: 0.1 }

cost:
  Q: { x: 2.0, y: 2.0, theta: 1.0, torso_lift_joint: 0.1, "*": 0.05 }
  R: { v: 0.5, omega: 0.5, torso_lift_joint: 0.5, "*": 0.2 }
  terminal: { x: 4.0, y: 4.0, theta: 2.0, "*": 0.1 }

end_effector:
  link: gripper_grasping_frame  # below the chain's tip: its path has only fixed joints after arm_7
  position_weight: 50.0
  orientation_weight: 2.0
  terminal_position_weight: 200.0
  terminal_orientation_weight: 8.0

collision_spheres:              # centres in the link frames (m)
  - { link: arm_3_link, center: [-0.01, -0.0135, -0.111], radius: 0.075 }   # upper arm
  - { link: arm_4_link, center: [0.0, 0.0, 0.0], radius: 0.07 }             # elbow
  - { link: arm_4_link, center: [-0.081, 0.01, 0.0135], radius: 0.06 }      # forearm
  - { link: arm_6_link, center: [0.0, 0.0, 0.0], radius: 0.065 }            # wrist
  - { link: gripper_link, center: [0.0, 0.0, -0.06], radius: 0.07 }         # gripper

obstacles:
  dimension: 3
  count: 10
  d_safe: 0.35          # the base centre: TIAGo's base radius 0.27 m plus 0.08 m
  sphere_margin: 0.02
  gamma: 0.3
  cbf_stages: 5
  slack_weight: 1.0e4
  voxel_size: 0.2

solver: { tolerance: 1.0e-6, max_iterations: 100, time_limit: 0.05 }
