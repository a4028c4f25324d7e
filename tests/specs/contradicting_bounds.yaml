# Test-only spec: hard bounds that contradict. Every dynamics slack is at least 0.5, so each step
# moves every state up by at least 0.5 minus what one step of its velocity limit takes back, and
# the torso (0.1 m/s, bounds [0, 0.38615]) leaves its bounds at the first step from anywhere
# inside them: the problem is infeasible, and the solver must say so (issue 10, acceptance 3).
robot: contradicting_bounds
base: { type: differential, max_linear_velocity: 1.0, max_angular_velocity: 1.5 }
joints:
  list:
    - { name: torso_lift_joint,    type: prismatic,  lower: 0.0,     upper: 0.38615, max_velocity: 0.1 }
    - { name: shoulder_pan_joint,  type: revolute,   lower: -1.6056, upper: 1.6056,  max_velocity: 1.256 }
    - { name: upperarm_roll_joint, type: continuous,                                 max_velocity: 1.571 }
  position_bounds: true
horizon: { steps: 20, dt: 0.1 }
cost:
  Q: { x: 10.0, y: 10.0, theta: 5.0, "*": 1.0 }
  R: { "*": 0.1 }
dynamics_slack: { lower: 0.5, upper: 1.0, weight: 1.0e4 }
obstacles: { count: 5, d_safe: 0.45, gamma: 0.3, cbf_stages: 5, slack_weight: 1.0e3 }
