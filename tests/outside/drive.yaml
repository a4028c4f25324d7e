# The test robot's scenario (cli/tests/scenarios.rs, tests/browser): past two boxes to a base
# goal, with a LIDAR on its torso link.
world:
  walls: [[-1, -2, 5, -2], [5, -2, 5, 2], [5, 2, -1, 2], [-1, 2, -1, -2]]
  boxes:
    - { x: [1.2, 1.6], y: [0.5, 0.9] }
    - { x: [2.4, 2.8], y: [-0.9, -0.5] }
start: { lift: 0.1 }
base_goal: { x: 3.5, y: 0.0 }
reference: { base_speed: 0.3, joints: { shoulder: 0.5 } }
sensor: { type: lidar_2d, link: torso, offset: [0.1, 0.0, -0.3] }
duration: 16
seed: 4
