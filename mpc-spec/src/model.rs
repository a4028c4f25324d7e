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
    /// Base heading (rad). Its tracking error wraps to (-pi, pi] unless the spec says
    /// `base.wrap_heading: false` ([`State::wraps`]).
    BaseHeading,
    /// A joint position; whether its error wraps is [`State::wraps`] (by default: continuous).
    Joint(JointType),
}

/// Joint types that become decision variables.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointType {
    /// Linear joint (m).
    Prismatic,
    /// Rotary joint with position limits (rad).
    Revolute,
    /// Rotary joint without position limits (rad); by default its tracking error wraps to
    /// (-pi, pi] (`wrap: false` keeps it unwrapped).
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
    /// Whether the tracking error of this state wraps to (-pi, pi]: `base.wrap_heading` for the
    /// heading (default true), a joint's `wrap` (default: true for continuous joints, false for
    /// revolute ones; never for prismatic ones). The state itself is never wrapped, only its error
    /// `x - xref` in the stage and terminal costs.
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
    /// The point's own clearance radius (m): the point keeps clear at this distance, a circle of
    /// the footprint; `None` keeps it clear at [`Obstacles::d_safe`].
    pub radius: Option<f64>,
}

impl ClearancePoint {
    /// The distance this point keeps from every obstacle point: its radius, else `d_safe`.
    pub fn clearance(&self, d_safe: f64) -> f64 {
        self.radius.unwrap_or(d_safe)
    }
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
///
/// Every clearance body (the base points of [`Obstacles::points`], then the collision spheres of
/// [`Problem::kinematics`]) gets one soft row per obstacle point and CBF stage, obstacle-major:
/// row `j * bodies + b` is body `b` against point `j`.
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
    /// Base-frame points of the robot that keep clear, at d_safe (the seed: the base centre;
    /// none for a fixed base). The collision spheres of [`Problem::kinematics`] come after them.
    pub points: Vec<ClearancePoint>,
    /// Coordinates per obstacle point: 2 (`(x, y)`, vertical columns seen by a 2-D LIDAR; every
    /// distance is taken in the plane) or 3 (`(x, y, z)` from a 3-D sensor; sphere distances are
    /// Euclidean, base points still use the plane).
    pub dimension: usize,
    /// Added to every collision sphere's radius in its barrier `|c - o|^2 - (radius + margin)^2`.
    pub sphere_margin: f64,
    /// Whether the stages past the CBF stages (`M..N`) carry clearance rows: one soft row per
    /// clearance body, a smooth minimum of its clearance over the obstacle points at the stage's
    /// next state (`obstacles.clearance_rows`, default false for now: opt-in until the
    /// reference specs' fixtures and IPOPT references model them). Without them only the first
    /// `M` states of the plan are kept clear.
    pub clearance_rows: bool,
    /// The smoothing length `1 / kappa` (m) of the clearance rows' soft minimum over the
    /// obstacle points (`obstacles.clearance_smoothing`, default 0.005 m).
    pub clearance_smoothing: f64,
}

/// How a joint on a kinematic path moves, as a function of the problem's variables.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum JointMotion {
    /// Never moves (a URDF `fixed` joint, or a joint in `joints.skip`, held at 0).
    Fixed,
    /// Rotation about the joint axis by `multiplier * q[var] + offset` (rad).
    Revolute {
        /// Index of the driving variable (a state of the problem, or a tree variable).
        var: usize,
        /// 1 for the joint itself, the URDF `<mimic>` multiplier for a mimic joint.
        multiplier: f64,
        /// 0 for the joint itself, the `<mimic>` offset for a mimic joint.
        offset: f64,
    },
    /// Translation along the joint axis by `multiplier * q[var] + offset` (m).
    Prismatic {
        /// Index of the driving variable.
        var: usize,
        /// Mimic multiplier (1 for the joint itself).
        multiplier: f64,
        /// Mimic offset (0 for the joint itself).
        offset: f64,
    },
}

/// One URDF joint on the path from the kinematic root to a link.
#[derive(Debug, Clone, PartialEq)]
pub struct KinJoint {
    /// The joint's name in the URDF.
    pub name: String,
    /// `<origin xyz>`: the child frame's position in the parent frame at zero motion (m).
    pub xyz: [f64; 3],
    /// `<origin rpy>`: roll, pitch, yaw (rad), applied as `Rz(yaw) Ry(pitch) Rx(roll)`.
    pub rpy: [f64; 3],
    /// `<axis xyz>` as written (normalized by the generator); `(1, 0, 0)` when absent.
    pub axis: [f64; 3],
    /// How it moves.
    pub motion: JointMotion,
}

/// The joints from the kinematic root down to one link, root first.
#[derive(Debug, Clone, PartialEq)]
pub struct LinkPath {
    /// The link's name in the URDF.
    pub link: String,
    /// The joints from the root to the link, in root-to-tip order (empty for the root itself).
    pub joints: Vec<KinJoint>,
}

/// A sphere rigidly attached to a link that keeps clear of the obstacle points.
#[derive(Debug, Clone, PartialEq)]
pub struct CollisionSphere {
    /// The sphere's name (`collision_spheres[].name`: ASCII letters, digits and `_`, not
    /// starting with a digit, unique among the spheres), `None` when the spec gives none. Only
    /// named spheres can be paired in `self_collision.pairs` and `skip`.
    pub name: Option<String>,
    /// Index into [`Kinematics::links`] of the link carrying it.
    pub link: usize,
    /// Centre in the link frame (m).
    pub center: [f64; 3],
    /// Radius (m, > 0).
    pub radius: f64,
}

/// A point of a link that tracks a target pose given per stage in the map frame.
#[derive(Debug, Clone, PartialEq)]
pub struct EndEffector {
    /// Index into [`Kinematics::links`].
    pub link: usize,
    /// The tracked point in the link frame (m); its orientation is the link's.
    pub offset: [f64; 3],
    /// Weight of `|p - p_target|^2` in every stage cost.
    pub position_weight: f64,
    /// Weight of `|R - R_target|_F^2` (the squared Frobenius distance of the rotation matrices,
    /// `2 (3 - trace(R_target' R))`) in every stage cost; 0 leaves the orientation free.
    pub orientation_weight: f64,
    /// Weight of the position error in the terminal cost.
    pub terminal_position_weight: f64,
    /// Weight of the orientation error in the terminal cost.
    pub terminal_orientation_weight: f64,
}

/// Whole-body geometry from the URDF: the links the problem uses, each with its path from the
/// kinematic root, the end-effector task and the collision spheres.
///
/// The root link (the chain's `root`) sits at the base pose: `(x, y, 0)` with yaw `theta` in the
/// map frame for a moving base, the map frame itself for a fixed base.
#[derive(Debug, Clone, PartialEq)]
pub struct Kinematics {
    /// The root link (`joints.chain.root`).
    pub root: String,
    /// The links used by the end effector and the spheres, in first-use order.
    pub links: Vec<LinkPath>,
    /// The end-effector task, if any.
    pub end_effector: Option<EndEffector>,
    /// Collision spheres, in spec order.
    pub spheres: Vec<CollisionSphere>,
    /// The sphere pairs that keep clear of each other (`self_collision`): indices into
    /// [`Kinematics::spheres`], each pair `(a, b)` with `a < b`, the list sorted and without
    /// repeats. Empty when the spec has no `self_collision`.
    pub self_pairs: Vec<(usize, usize)>,
    /// Added to the sum of a pair's radii in its barrier
    /// `|c_a - c_b|^2 - (r_a + r_b + self_margin)^2` (m; `self_collision.margin`, default
    /// [`DEFAULT_SELF_MARGIN`]).
    pub self_margin: f64,
}

/// The default of `self_collision.margin` (m): the clearance a pair of spheres keeps beyond
/// touching.
pub const DEFAULT_SELF_MARGIN: f64 = 0.02;

impl Kinematics {
    /// The movable joints between links `a` and `b` (indices into [`Kinematics::links`]) along
    /// the kinematic tree: the joints of either path from the root below the paths' last common
    /// joint that are not [`JointMotion::Fixed`], those of `a` first. None for one link, or for
    /// two links joined by fixed (or skipped) joints only: the distance of their spheres never
    /// changes.
    pub fn joints_between(&self, a: usize, b: usize) -> Vec<&KinJoint> {
        let (pa, pb) = (&self.links[a].joints, &self.links[b].joints);
        let common = pa.iter().zip(pb).take_while(|(x, y)| x == y).count();
        pa[common..].iter().chain(&pb[common..]).filter(|j| j.motion != JointMotion::Fixed).collect()
    }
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
    /// The limit on the speed norm `sqrt(vx^2 + vy^2)` of an omnidirectional base (m/s), on top
    /// of the per-axis box `|vx| <= max_vx`, `|vy| <= max_vy`; `None` when the spec has none.
    pub max_speed: Option<f64>,
    /// Where the kinematic chain's root link sits in the base frame (`base.root_offset`, m):
    /// the map pose of the root is the base pose `(x, y, theta)` times this translation. `[0, 0,
    /// 0]` (the default) puts the root on the floor at the base's position.
    pub root_offset: [f64; 3],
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
    /// Whole-body geometry (end-effector task, collision spheres), if the spec has any.
    pub kinematics: Option<Kinematics>,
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
