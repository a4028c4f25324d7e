# mpc simulate --spec generated/specs/tiago.yaml --scenario scenarios/tiago.yaml --out runs/tiago
# TIAGo (2-D obstacle points, no end-effector task) crosses an office past two desks and a
# pillar to a goal 5 m ahead, turning to face the door, while raising its torso and unfolding
# its arm; its base LIDAR scans 0.1 m above the floor at 10 Hz.
world:
  walls:
    - [-1.5, -2.0, 7.0, -2.0]
    - [7.0, -2.0, 7.0, 2.0]
    - [7.0, 2.0, -1.5, 2.0]
    - [-1.5, 2.0, -1.5, -2.0]
  boxes:
    - { x: [1.5, 2.3], y: [0.6, 1.4], z: [0.0, 0.75] }    # a desk
    - { x: [3.0, 3.3], y: [-0.7, -0.4] }                  # a pillar
    - { x: [4.2, 5.0], y: [-1.6, -0.9], z: [0.0, 0.75] }  # another desk
start: { arm_1_joint: 0.2, arm_2_joint: -1.34, arm_3_joint: -0.2, arm_4_joint: 1.94, arm_5_joint: -1.57, arm_6_joint: 1.37 }
base_goal: { x: 5.5, y: 0.4, theta: 0.5 }
reference:
  motion_time: 14
  joints: { torso_lift_joint: 0.25, arm_1_joint: 1.0, arm_4_joint: 1.2 }
sensor: { type: lidar_2d, offset: [0.2, 0.0, 0.1], rate_hz: 10 }
duration: 18
seed: 2
