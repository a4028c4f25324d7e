# mpc simulate --spec generated/specs/tiago_wb.yaml --scenario scenarios/tiago_reach.yaml --out runs/tiago_reach
world:
  walls:
    - [-1.5, -2.0, 4.5, -2.0]
    - [4.5, -2.0, 4.5, 2.5]
    - [4.5, 2.5, -1.5, 2.5]
    - [-1.5, 2.5, -1.5, -2.0]
  wall_height: 2.0
  boxes:
    - { x: [1.8, 2.8], y: [0.6, 1.4], z: [0.72, 0.75] }   # table top
    - { x: [0.7, 1.1], y: [0.55, 0.9], z: [0.95, 1.0] }   # shelf board at arm height
    - { x: [1.1, 1.5], y: [-0.9, -0.5], z: [0.0, 0.4] }   # box on the floor
start:
  torso_lift_joint: 0.15
  arm_1_joint: 0.2
  arm_2_joint: -1.0
  arm_3_joint: -0.2
  arm_4_joint: 1.9
  arm_5_joint: -1.57
  arm_6_joint: 1.2
  arm_7_joint: 0.0
targets:
  - { position: [2.3, 0.75, 0.9], orientation: [0, 1, 0, 0] }
base_goal: { x: 2.0, y: 0.0, theta: 0.0 }
reference: { base_speed: 0.3 }
sensor: { type: depth_camera }   # 0.1 m ahead of the base centre, 1.1 m up, 35° down
duration: 15
seed: 1
compare: drive_then_reach