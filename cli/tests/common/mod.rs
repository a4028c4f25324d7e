//! The test robot of the any-spec tests: a URDF and a spec that are none of the project's specs, and an
//! instance for it.
#![allow(dead_code)]

/// The test robot's URDF (`tests/outside/`, where the browser test of `replay.html` finds it too).
pub const URDF: &str = include_str!("../../../tests/outside/testbot.urdf");

/// Its spec (it names `testbot.urdf` beside it).
pub const SPEC: &str = include_str!("../../../tests/outside/robot.yaml");
/// A scenario for it: past two boxes to a base goal, a LIDAR on its torso.
pub const DRIVE: &str = include_str!("../../../tests/outside/drive.yaml");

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
