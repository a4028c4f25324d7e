# mpc simulate --spec generated/specs/hsrb.yaml --scenario scenarios/hsrb.yaml --out runs/hsrb
world:
  walls: [[-1.0, -2.0, 4.0, -2.0], [4.0, -2.0, 4.0, 2.0], [4.0, 2.0, -1.0, 2.0], [-1.0, 2.0, -1.0, -2.0]]
  wall_height: 2.0
  boxes:
    - { x: [1.6, 2.4], y: [-0.5, 0.5], z: [0.40, 0.44] }   # a low table top
start: { arm_lift_joint: 0.1, arm_flex_joint: -0.3 }
targets:
  - { position: [1.4, 0.3, 0.7] }
  - position: [1.5, -0.2, 0.6]
    tolerance: 0.03
    hold: 1.0
reference: { base_speed: 0.25 }
sensor:
  type: depth_camera
  link: head_tilt_link
  offset: [-0.08, 0.022, 0.215]
  rpy: [0.0, 0.6, 0.0]
  fov_deg: [58, 45]
  resolution: [80, 60]
  range: 5
duration: 20
seed: 7