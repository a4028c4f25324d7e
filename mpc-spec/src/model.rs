//! The validated problem description: what a spec resolves to once the YAML and the URDF have been
//! read and checked. Everything downstream (the generator, the generic solver) starts from
//! [`Problem`]; nothing downstream reads YAML or URDF again.
//!
//! Conventions:
//! - states are ordered base first (`x`, `y`, `theta` for a moving base), then the joints in chain
//!   order (root to tip); controls follow the same order (`v`, `omega` or `vx`, `vy`, `omega`, then
//!   one velocity per joint);
//! - every bound is a closed interval with `f64::INFINITY` / `f64::NEG_INFINITY` where there is none;
//! - weights are the diagonal entries of Q and R exactly as the seed writes its cost
//!   (`(x - xref)' Q (x - xref) + u' R u`, no factor 1/2).

use std::path::PathBuf;

/// How the mobile base moves.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BaseKind {
    /// Non-holonomic: states `x, y, theta`; controls `v` (forward), `omega` (yaw rate).
    Differential,
    /// Holonomic: states `x, y, theta`; controls body-frame `vx`, `vy` and `omega`.
    Omnidirectional,
    /// No base states or controls (a fixed manipulator).
    Fixed,
}

/// What a state variable is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StateKind {
    /// Base position along the map's x axis (m).
    BaseX,
    /// Base position along the map's y axis (m).
    BaseY,
    /// Base heading (rad). Its tracking error wraps to (-pi, pi].
    BaseHeading,
    /// A joint position; the joint's type says whether it wraps.
    Joint(JointType),
}

/// Joint types that become decision variables.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointType {
    /// Linear joint (m).
    Prismatic,
    /// Rotary joint with position limits (rad).
    Revolute,
    /// Rotary joint without position limits (rad); its tracking error wraps to (-pi, pi].
    Continuous,
}

/// What a control variable is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ControlKind {
    /// Forward speed of a differential base (m/s).
    BaseForward,
    /// Body-frame x speed of an omnidirectional base (m/s).
    BaseVx,
    /// Body-frame y speed of an omnidirectional base (m/s).
    BaseVy,
    /// Yaw rate (rad/s).
    BaseYawRate,
    /// Velocity of the joint whose state has this index (m/s or rad/s).
    JointVelocity {
        /// Index of the driven state in [`Problem::states`].
        state: usize,
    },
}

/// One state of the MPC.
#[derive(Debug, Clone, PartialEq)]
pub struct State {
    /// Name as the user writes it in weight maps (`x`, `y`, `theta`, or the joint name).
    pub name: String,
    /// What the state is.
    pub kind: StateKind,
    /// Tracking weight (diagonal entry of Q).
    pub weight: f64,
    /// Terminal weight (diagonal entry of the terminal Q_N); 0 when the spec has no terminal cost.
    pub terminal_weight: f64,
    /// Lower position limit of the joint (from the URDF or the YAML), `-inf` when it has none.
    pub position_lower: f64,
    /// Upper position limit, `+inf` when it has none.
    pub position_upper: f64,
    /// Whether `position_lower..=position_upper` is imposed as a state bound in the MPC.
    pub bounded: bool,
    /// Whether the tracking error of this state wraps to (-pi, pi] (heading, continuous joints).
    pub wraps: bool,
}

/// One control of the MPC.
#[derive(Debug, Clone, PartialEq)]
pub struct Control {
    /// Name as the user writes it in weight maps (`v`, `omega`, `vx`, `vy`, or the joint name).
    pub name: String,
    /// What the control is.
    pub kind: ControlKind,
    /// Effort weight (diagonal entry of R).
    pub weight: f64,
    /// Lower bound (for joints: minus the velocity limit).
    pub lower: f64,
    /// Upper bound.
    pub upper: f64,
}

/// A joint that follows another one (URDF `<mimic>`): not a decision variable.
#[derive(Debug, Clone, PartialEq)]
pub struct Mimic {
    /// The mimic joint's name.
    pub name: String,
    /// The joint it follows (a state of the problem).
    pub leader: String,
    /// q = multiplier * q_leader + offset.
    pub multiplier: f64,
    /// Offset of the mimic relation.
    pub offset: f64,
}

/// Relaxation of the dynamics `x_{i+1} = x_i + dt f(x_i, u_i) + s_i` by slacks `s_i` (one per state).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DynamicsSlack {
    /// Lower bound of every slack (the seed: 0).
    pub lower: f64,
    /// Upper bound of every slack (the seed: 1).
    pub upper: f64,
    /// Weight alpha1 of `alpha1 * ||s_i||^2` in the cost.
    pub weight: f64,
}

/// A point of the robot that keeps clear of obstacles.
#[derive(Debug, Clone, PartialEq)]
pub struct ClearancePoint {
    /// Name used in diagnostics and generated docs.
    pub name: String,
    /// Where the point is.
    pub location: PointLocation,
}

/// Where a clearance point sits on the robot.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PointLocation {
    /// A fixed offset (m) in the base frame; `(0, 0)` is the base centre used by the seed.
    BaseFrame {
        /// Forward offset.
        x: f64,
        /// Leftward offset.
        y: f64,
    },
}

/// Discrete-time CBF constraints against obstacle points.
#[derive(Debug, Clone, PartialEq)]
pub struct Obstacles {
    /// Number of obstacle points per stage (the seed: the 10 nearest voxel centroids).
    pub count: usize,
    /// Safety distance d_safe (m) in `h(p, o) = ||p - o||^2 - d_safe^2`.
    pub d_safe: f64,
    /// Decay gamma in `h(p_{i+1}, o_{i+1}) >= (1 - gamma) h(p_i, o_i) - s_cbf`.
    pub gamma: f64,
    /// Number M of stages (0..M) that carry the CBF rows.
    pub stages: usize,
    /// Weight alpha2 of `alpha2 * ||s_cbf||^2` in the cost.
    pub slack_weight: f64,
    /// Voxel edge (m) of the LIDAR pipeline that produces the points.
    pub voxel_size: f64,
    /// Points of the robot that keep clear (at least one; the seed: the base centre).
    pub points: Vec<ClearancePoint>,
}

/// Solver settings carried by the spec; the runtime takes them as its defaults.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SolverSettings {
    /// Convergence tolerance on every scaled KKT residual.
    pub tolerance: f64,
    /// Tolerance for the "acceptable" status.
    pub acceptable_tolerance: f64,
    /// Iteration limit.
    pub max_iterations: usize,
    /// Wall-time limit of one solve (s).
    pub time_limit: f64,
}

impl Default for SolverSettings {
    fn default() -> Self {
        SolverSettings { tolerance: 1e-6, acceptable_tolerance: 1e-4, max_iterations: 100, time_limit: 0.05 }
    }
}

/// A validated whole-body MPC problem.
#[derive(Debug, Clone, PartialEq)]
pub struct Problem {
    /// The robot's name (a valid identifier stem; used for the generated type name).
    pub name: String,
    /// The spec file as the user named it (used in generated headers; never made absolute).
    pub spec_path: PathBuf,
    /// The base model.
    pub base: BaseKind,
    /// States in order (base first, then joints root to tip).
    pub states: Vec<State>,
    /// Controls in order.
    pub controls: Vec<Control>,
    /// Joints that mimic a state joint (not decision variables).
    pub mimics: Vec<Mimic>,
    /// Horizon length N (number of control intervals).
    pub horizon: usize,
    /// Sampling time dt (s).
    pub dt: f64,
    /// Whether the spec has a terminal cost (then `State::terminal_weight` holds Q_N).
    pub has_terminal_cost: bool,
    /// Dynamics slacks, if the spec relaxes the dynamics.
    pub dynamics_slack: Option<DynamicsSlack>,
    /// Obstacle CBF constraints, if any.
    pub obstacles: Option<Obstacles>,
    /// Solver settings.
    pub solver: SolverSettings,
    /// Every file read to build this problem (spec, URDF), for `cargo:rerun-if-changed`.
    pub inputs: Vec<PathBuf>,
}

impl Problem {
    /// Number of states.
    pub fn nx(&self) -> usize {
        self.states.len()
    }
    /// Number of controls.
    pub fn nu(&self) -> usize {
        self.controls.len()
    }
    /// Index of the state with this kind, if present.
    pub fn state_index(&self, kind: StateKind) -> Option<usize> {
        self.states.iter().position(|s| s.kind == kind)
    }
    /// Index of the control with this kind, if present.
    pub fn control_index(&self, kind: ControlKind) -> Option<usize> {
        self.controls.iter().position(|c| c.kind == kind)
    }
}
