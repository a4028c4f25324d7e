//! The test robot of the any-spec tests: a URDF and a spec that are not in the project, and an
//! instance for it.
#![allow(dead_code)]

pub const URDF: &str = r#"<?xml version="1.0"?>
<!-- A small mobile manipulator written for this test: a lift, a two-link arm, a wrist roll. -->
<robot name="testbot">
  <link name="base_link"/>
  <link name="torso"/>
  <link name="upper"/>
  <link name="fore"/>
  <link name="hand"/>
  <joint name="lift" type="prismatic">
    <parent link="base_link"/><child link="torso"/>
    <origin xyz="0 0 0.4"/><axis xyz="0 0 1"/>
    <limit lower="0" upper="0.3" effort="100" velocity="0.1"/>
  </joint>
  <joint name="shoulder" type="revolute">
    <parent link="torso"/><child link="upper"/>
    <origin xyz="0.1 0 0.3"/><axis xyz="0 1 0"/>
    <limit lower="-1.5" upper="1.5" effort="10" velocity="1.0"/>
  </joint>
  <joint name="elbow" type="revolute">
    <parent link="upper"/><child link="fore"/>
    <origin xyz="0.3 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-2.0" upper="2.0" effort="10" velocity="1.2"/>
  </joint>
  <joint name="wrist" type="continuous">
    <parent link="fore"/><child link="hand"/>
    <origin xyz="0.25 0 0"/><axis xyz="1 0 0"/>
    <limit effort="5" velocity="2.0"/>
  </joint>
</robot>
"#;

pub const SPEC: &str = "\
robot: testbot
urdf: testbot.urdf
base: { type: differential, max_linear_velocity: 0.8, max_angular_velocity: 1.2 }
joints:
  chain: { root: base_link, tip: hand }
  position_bounds: false
horizon: { steps: 15, dt: 0.1 }
cost:
  Q: { x: 10.0, y: 10.0, theta: 5.0, \"*\": 1.0 }
  R: { v: 0.1, omega: 0.1, \"*\": 0.05 }
dynamics_slack: { lower: 0.0, upper: 1.0, weight: 1.0e4 }
obstacles: { count: 4, d_safe: 0.4, gamma: 0.3, cbf_stages: 5, slack_weight: 1.0e3, voxel_size: 0.2 }
solver: { tolerance: 1.0e-6 }
";

pub const N: usize = 15;
pub const NX: usize = 7;

/// An instance: the robot at the origin, the reference 1 m ahead with the arm raised, one
/// obstacle beside the path and three far away.
pub fn instance() -> serde_json::Value {
    let x0 = vec![0.0; NX];
    let xref: Vec<Vec<f64>> = (0..=N)
        .map(|k| {
            let s = k as f64 / N as f64;
            vec![s, 0.0, 0.0, 0.1 * s, 0.5 * s, -0.5 * s, 0.2 * s]
        })
        .collect();
    let point = |x: f64, y: f64| vec![vec![x, y]; N + 1];
    let obstacles = vec![point(0.6, 0.5), point(50.0, 50.0), point(-50.0, 50.0), point(50.0, -50.0)];
    serde_json::json!({ "x0": x0, "xref": xref, "obstacles": obstacles })
}
