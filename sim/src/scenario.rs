//! Scenario files: a closed-loop run of any spec, as data (docs/scenarios.md has every key).
//!
//! ```yaml
//! world:                       # the world file's keys, inline (mpc_sim::world)
//!   walls: [[-1.5, -2.0, 4.5, -2.0]]
//!   boxes: [{ x: [1.8, 2.8], y: [0.6, 1.4], z: [0.72, 0.75] }]
//! start: { x: 0.0, y: 0.0, torso_lift_joint: 0.15 }   # by the spec's state names
//! targets:                     # end-effector targets (map frame), reached in order
//!   - { position: [2.3, 0.75, 0.9], orientation: [0, 1, 0, 0], tolerance: 0.02, hold: 0.5 }
//! base_goal: { x: 2.0, y: 0.0, theta: 0.0 }
//! reference: { base_speed: 0.3 }
//! sensor: { type: depth_camera, link: base_footprint, offset: [0.1, 0, 1.1], rpy: [0, 0.61, 0] }
//! duration: 15
//! seed: 1
//! compare: drive_then_reach
//! ```
//!
//! [`Scenario::from_yaml`] decodes the text alone (types, ranges, unknown keys); what needs the
//! spec (state names, the URDF's links, whether there is an end effector) is checked by
//! [`Scenario::check`] against a [`SpecFacts`]. Every error is a [`ScenarioError`] with the
//! file, line and column, what was expected, and a hint.

use std::path::{Path, PathBuf};

use crate::world::World;

/// Where a value is in the scenario file (1-based).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Loc {
    /// Line.
    pub line: usize,
    /// Column.
    pub col: usize,
}

/// A value of the file with where it was written.
#[derive(Debug, Clone, PartialEq)]
pub struct At<T> {
    /// The value.
    pub value: T,
    /// Where it is.
    pub at: Loc,
}

/// An end-effector target in the map frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Target {
    /// `position: [x, y, z]` (m).
    pub position: [f64; 3],
    /// `orientation: [w, x, y, z]`, a unit quaternion (normalized when decoded; a norm more
    /// than 1e-6 off 1 before normalizing is an error). `None` keeps the spec's orientation
    /// weight on the start pose's orientation.
    pub orientation: Option<[f64; 4]>,
    /// `tolerance` (m, default 0.02): reached when the end effector is this close.
    pub tolerance: f64,
    /// `hold` (s, default 0.5): how long it must stay within `tolerance` to count as reached.
    pub hold: f64,
    /// Where the target is written.
    pub at: Loc,
}

/// A base goal pose in the map frame (specs with a moving base).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BaseGoal {
    /// x (m).
    pub x: f64,
    /// y (m).
    pub y: f64,
    /// Heading (rad).
    pub theta: f64,
    /// Where it is written.
    pub at: Loc,
}

/// How the reference moves from the start to the goals.
#[derive(Debug, Clone, PartialEq)]
pub struct Reference {
    /// `base_speed` (m/s): the base reference moves to the goal at this speed along the straight
    /// line (TIAGo's reach: 0.3). With `motion_time` instead, a minimum-jerk profile over that
    /// time (the Fetch demo: 12 s). Neither: `base_speed` 0.3.
    pub base_speed: Option<f64>,
    /// `motion_time` (s): see `base_speed`; also the time over which `joints` are reached.
    pub motion_time: Option<f64>,
    /// `joints`: goal values of joint states by name (the reference moves them from the start
    /// with the base's profile); unnamed joints are held at their start.
    pub joints: Vec<At<(String, f64)>>,
    /// Where the section is written.
    pub at: Loc,
}

/// The sensor's kind.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SensorKind {
    /// `lidar_2d`: a ray-cast LIDAR scanning the horizontal plane at its height.
    Lidar2d,
    /// `depth_camera`: a ray-cast pinhole depth camera.
    DepthCamera,
}

/// The robot's sensor: where it is and what it sees. Each unset key takes today's default of
/// that sensor (`mpc_sim::lidar::LidarConfig`, `mpc_sim::camera::CameraConfig`).
#[derive(Debug, Clone, PartialEq)]
pub struct Sensor {
    /// `type`.
    pub kind: SensorKind,
    /// `link`: any link of the URDF (joints off the spec's chain held at 0); `None`: the base
    /// frame (the chain's root at the base pose).
    pub link: Option<At<String>>,
    /// `offset: [x, y, z]` in the link's frame (m). Default: the LIDAR 0.25 m up; the camera
    /// at `CameraConfig::mount`.
    pub offset: [f64; 3],
    /// `rpy: [roll, pitch, yaw]` in the link's frame (rad), applied `Rz Ry Rx` as in URDF.
    /// Default: 0; the camera pitched down by `CameraConfig::pitch` (positive pitch looks down).
    pub rpy: [f64; 3],
    /// `rate_hz`: scans per second (default 5; the loop runs it every `round(1 / (rate dt))`
    /// control steps).
    pub rate_hz: f64,
    /// `range` (m): the largest range (defaults 25 and 6).
    pub range: f64,
    /// `noise` (m): standard deviation of the range noise (defaults 0.01 and 0.005).
    pub noise: f64,
    /// `fov_deg: [h, v]`, the camera's field of view (default [58, 45]); for the LIDAR `[h]` or
    /// `[h, 0]` (default 270).
    pub fov_deg: [f64; 2],
    /// `resolution: [w, h]`, the camera's rays per row and rows (default [64, 48]).
    pub resolution: [usize; 2],
    /// Where the section is written (or the file's start when absent).
    pub at: Loc,
}

/// A second run of the same scenario to compare with.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Compare {
    /// `drive_then_reach`: the base drives to where the whole-body run's base ended with the
    /// arm held, stops, then the arm reaches with the base held.
    DriveThenReach,
}

/// A decoded scenario file.
#[derive(Debug, Clone, PartialEq)]
pub struct Scenario {
    /// The file it came from (for errors and the summary).
    pub path: PathBuf,
    /// `world` (absent: an empty world).
    pub world: World,
    /// `start`: state values by the spec's state names, in file order.
    pub start: Vec<At<(String, f64)>>,
    /// `targets`, in order.
    pub targets: Vec<Target>,
    /// `base_goal`.
    pub base_goal: Option<BaseGoal>,
    /// `reference`.
    pub reference: Reference,
    /// `sensor` (absent: a `lidar_2d` on the base frame).
    pub sensor: Sensor,
    /// `duration` (s, required).
    pub duration: f64,
    /// `seed` (default 0).
    pub seed: u64,
    /// `compare`.
    pub compare: Option<Compare>,
}

/// What [`Scenario::check`] needs to know of the spec it runs.
#[derive(Debug, Clone, PartialEq)]
pub struct SpecFacts {
    /// The spec's file (for hints).
    pub spec: PathBuf,
    /// The robot's name.
    pub robot: String,
    /// State names, in order.
    pub state_names: Vec<String>,
    /// Whether the base moves (states `x`, `y`, `theta` first).
    pub moving_base: bool,
    /// Whether the spec has an end-effector task.
    pub end_effector: bool,
    /// Coordinates per obstacle point (2 or 3), 0 without obstacles.
    pub obstacle_dim: usize,
    /// Every link of the URDF (empty without one).
    pub links: Vec<String>,
}

/// A scenario error: the file, the line and column, what is wrong, what was expected, and a
/// hint.
#[derive(Debug, Clone, PartialEq)]
pub struct ScenarioError {
    /// The scenario file.
    pub path: PathBuf,
    /// Where.
    pub at: Loc,
    /// What is wrong.
    pub message: String,
    /// What was expected.
    pub expected: Option<String>,
    /// How to fix it.
    pub hint: Option<String>,
}

impl std::fmt::Display for ScenarioError {
    /// `error: message`, ` --> file:line:col`, `= expected: ...`, `= hint: ...`, as the spec's
    /// errors read.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(f, "error: {}", self.message)?;
        write!(f, " --> {}:{}:{}", self.path.display(), self.at.line, self.at.col)?;
        if let Some(e) = &self.expected {
            write!(f, "\n  = expected: {e}")?;
        }
        if let Some(h) = &self.hint {
            write!(f, "\n  = hint: {h}")?;
        }
        Ok(())
    }
}

impl std::error::Error for ScenarioError {}

/// At most this many bytes are read from a scenario file.
pub const MAX_SCENARIO_BYTES: u64 = 1 << 20;

/// At most this many targets.
pub const MAX_TARGETS: usize = 1_000;

/// The longest `duration` (s).
pub const MAX_DURATION: f64 = 3600.0;

impl Scenario {
    /// Reads a scenario file (a regular file of at most [`MAX_SCENARIO_BYTES`], UTF-8).
    ///
    /// # Errors
    /// A located [`ScenarioError`].
    pub fn load(path: impl AsRef<Path>) -> Result<Self, ScenarioError> {
        crate::scenario_decode::load(path.as_ref())
    }

    /// Decodes scenario YAML; `path` names it in errors.
    ///
    /// # Errors
    /// A located [`ScenarioError`].
    pub fn from_yaml(text: &str, path: impl AsRef<Path>) -> Result<Self, ScenarioError> {
        crate::scenario_decode::decode(text, path.as_ref())
    }

    /// Checks the scenario against the spec it runs: `start` names are state names, `targets`
    /// need an end-effector task, `base_goal` a moving base, the sensor's `link` is a link of
    /// the URDF, a `depth_camera` needs 3-D obstacle points, `compare` needs targets and a
    /// moving base; without targets, a moving base needs a `base_goal`.
    ///
    /// # Errors
    /// The first mismatch, located in the scenario file, with a hint.
    pub fn check(&self, spec: &SpecFacts) -> Result<(), ScenarioError> {
        crate::scenario_decode::check(self, spec)
    }
}
