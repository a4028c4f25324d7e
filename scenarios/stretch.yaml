# mpc simulate --spec generated/specs/stretch.yaml --scenario scenarios/stretch.yaml --out runs/stretch
# Hello Robot's Stretch drives 4 m between two cabinets with its lift raised, seen by its LIDAR
# (an RPLidar that scans all around; in the URDF its frame faces backwards). Its wrist hangs
# 0.41 m to the right of the base at 0.6 m, above the LIDAR's plane: the right cabinet stands
# 0.8 m off the path so that the wrist passes it, which the LIDAR's points alone would not show.
world:
  walls:
    - [-1.0, -1.6, 5.0, -1.6]
    - [5.0, -1.6, 5.0, 1.5]
    - [5.0, 1.5, -1.0, 1.5]
    - [-1.0, 1.5, -1.0, -1.6]
  boxes:
    - { x: [1.5, 1.9], y: [0.45, 0.9] }     # a cabinet on the floor, 2 m tall
    - { x: [2.8, 3.2], y: [-1.3, -0.8] }
start: { joint_lift: 0.5 }
base_goal: { x: 4.0, y: 0.0, theta: 0.0 }
reference: { base_speed: 0.2 }
sensor: { type: lidar_2d, link: laser, fov_deg: [360], rate_hz: 10, range: 12 }
duration: 25
seed: 3
