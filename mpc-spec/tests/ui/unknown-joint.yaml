# UI test `unknown-joint`: an override of a joint that is not on the chain.
robot: tiago
urdf: ../../../generated/robots/tiago/tiago.urdf
base: { type: differential, max_linear_velocity: 1.0, max_angular_velocity: 1.0 }
joints:
  chain: { root: base_footprint, tip: arm_tool_link }
  overrides:
    torso_lift_joint: { max_velocity: 0.05 }
    arm_8_joint: { max_velocity: 1.0 }
horizon: { steps: 10, dt: 0.1 }
cost:
  Q: { "*": 1.0 }
  R: { "*": 0.1 }
