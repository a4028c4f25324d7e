# mpc simulate --spec generated/specs/fetch_safe.yaml --scenario scenarios/fetch_demo.yaml --out runs/fetch_demo
world:
  walls:
    - [-2.0, -2.5, 9.0, -2.5]
    - [9.0, -2.5, 9.0, 2.5]
    - [9.0, 2.5, -2.0, 2.5]
    - [-2.0, 2.5, -2.0, -2.5]
  boxes:
    - { x: [2.0, 2.6], y: [0.35, 0.95] }
    - { x: [4.0, 4.6], y: [-0.95, -0.38] }
start:
  shoulder_pan_joint: 1.32
  shoulder_lift_joint: 1.40
  upperarm_roll_joint: -0.20
  elbow_flex_joint: 1.72
  forearm_roll_joint: 0.0
  wrist_flex_joint: 1.66
  wrist_roll_joint: 0.0
base_goal: { x: 6.0, y: 0.0 }
reference:
  motion_time: 12
  joints:
    torso_lift_joint: 0.3
    shoulder_pan_joint: 0.3
    shoulder_lift_joint: -0.4
    upperarm_roll_joint: -0.5
    elbow_flex_joint: 1.2
    forearm_roll_joint: 0.3
    wrist_flex_joint: 0.5
    wrist_roll_joint: 0.6
sensor: { type: lidar_2d }
duration: 16