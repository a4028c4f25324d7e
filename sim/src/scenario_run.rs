//! The closed loop of any spec on a [`Scenario`]: a differential, omnidirectional or fixed
//! base; 2-D or 3-D obstacle points; with or without an end-effector task.
//!
//! Every control step:
//! 1. at the sensor's rate, the sensor (a 2-D LIDAR or a depth camera on any link of the URDF,
//!    [`Geometry::sensor_link`]) sees the world from the true state; its points go through the
//!    runtime's obstacle pipeline (2-D: `perception`, voxels of the LIDAR scan; 3-D: `cloud`, the
//!    3-D voxels nearest to any body) and are published on the lock-free exchange;
//! 2. control reads the latest complete set, builds the reference (the base from the start to
//!    `base_goal` at the scenario's speed or profile, the joints to `reference.joints`, the
//!    current target on every stage), solves warm-started from the shifted previous solution,
//!    applies `u_0` to the plant (the spec's own kinematic model, RK4 on the base), and shifts;
//! 3. it records the true clearance of every body, the end effector's error to the current
//!    target, and the smallest clearance the plan predicts over the whole horizon.
//!
//! A target counts as reached once the end effector has stayed within its `tolerance` for its
//! `hold`; the next one then becomes current. [`Mode::Sequential`] (drive-then-reach) first
//! drives the base with the joints held at their start, then reaches with the base held.

use std::sync::Arc;
use std::time::Instant;

use mpc_runtime::cloud::{Body, CloudPipeline, SlotOrder};
use mpc_runtime::exchange::channel;
use mpc_runtime::perception::{ObstaclePipeline, Pose};
use mpc_runtime::solver::{Params, Settings, Solver, Status, WarmStart};
use mpc_runtime::Ocp;

use crate::camera::{CameraConfig, DepthCamera};
use crate::lidar::{Lidar, LidarConfig};
use crate::scenario::{Scenario, SensorKind};
use crate::world::World;

/// A link pose in the map frame: position and rotation (row-major, columns are the link's axes).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinkPose {
    /// Position (m).
    pub p: [f64; 3],
    /// Rotation, row-major.
    pub r: [f64; 9],
}

/// A function of the state.
pub type StateFn<T> = Arc<dyn Fn(&[f64]) -> T + Send + Sync>;

/// A point of the base that keeps clear (the spec's `obstacles.points`), in the base frame.
#[derive(Debug, Clone, PartialEq)]
pub struct BasePoint {
    /// Its name.
    pub name: String,
    /// Forward and leftward offset (m).
    pub offset: [f64; 2],
    /// The clearance it keeps (m): its own radius, or the spec's `d_safe`.
    pub radius: f64,
}

/// What the loop needs of the robot besides its problem: forward kinematics at run time (from
/// the spec, e.g. `mpc_cli`'s expression-graph evaluation, or a generated module's `fk`).
#[derive(Clone)]
pub struct Geometry {
    /// The end-effector pose `[x, y, z, qw, qx, qy, qz]` of a state (specs with a task).
    pub end_effector: Option<StateFn<[f64; 7]>>,
    /// The map-frame centres of the collision spheres of a state, `3 x radii.len()`.
    pub spheres: Option<StateFn<Vec<f64>>>,
    /// Sphere radii (m).
    pub sphere_radii: Vec<f64>,
    /// The spheres' margin in the spec's barrier (m).
    pub sphere_margin: f64,
    /// The base's clearance points.
    pub base_points: Vec<BasePoint>,
    /// The pose of the sensor's link (the scenario's `sensor.link`), `None`: the base frame.
    pub sensor_link: Option<StateFn<LinkPose>>,
    /// The spec's voxel edge (m).
    pub voxel_size: f64,
}

/// How base and arm share the motion.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    /// Base goal and end-effector targets together.
    WholeBody,
    /// Drive to where the whole-body run's base ended with the joints held, then reach with
    /// the base held.
    Sequential,
}

/// One control step.
#[derive(Debug, Clone, PartialEq)]
pub struct ScenarioStep {
    /// Time at the step's start (s).
    pub t: f64,
    /// True state after the step.
    pub x: Vec<f64>,
    /// The current target's index (`None` without targets).
    pub target: Option<usize>,
    /// The end effector's position after the step (NaN without a task).
    pub ee: [f64; 3],
    /// Its distance to the current target (m; NaN without targets).
    pub ee_error: f64,
    /// True clearance of each body after the step (m): the base points, then the spheres.
    pub clearance: Vec<f64>,
    /// The sphere centres after the step (map frame).
    pub spheres: Vec<[f64; 3]>,
    /// The smallest clearance over the plan's stages 0..=N and every body (m), against the
    /// true world: what the plan predicts.
    pub plan_clearance: f64,
    /// The sensed points of this step's frame (map frame; empty between frames).
    pub sensed: Vec<[f64; 3]>,
    /// The obstacle points the solve used (the real ones, not padding).
    pub used: Vec<[f64; 3]>,
    /// The solve's plan: states `(N + 1) x NX`, stage 0 first.
    pub plan: Vec<f64>,
    /// Solver status.
    pub status: Status,
    /// Newton steps.
    pub iterations: usize,
    /// Solve time (s).
    pub solve_time: f64,
}

/// A finished run.
#[derive(Debug, Clone)]
pub struct ScenarioRun {
    /// The mode.
    pub mode: Mode,
    /// Control period (s).
    pub dt: f64,
    /// The start state.
    pub x0: Vec<f64>,
    /// Every step.
    pub steps: Vec<ScenarioStep>,
    /// When each target was reached (s; the start of its held stretch), `None` if it was not.
    pub reached: Vec<Option<f64>>,
    /// Without targets: when the base reached `base_goal` (within [`BASE_GOAL_TOLERANCE`] for
    /// [`BASE_GOAL_HOLD`]), `None` if it did not.
    pub base_reached: Option<f64>,
    /// Each body's name (base points, then `sphere <i>`) and margin (m).
    pub bodies: Vec<(String, f64)>,
}

/// The files [`ScenarioRun::write_plots`] writes (top, side, clearance, end-effector error,
/// solve time; the side view only with spheres, the error only with targets).
pub const PLOT_FILES: [&str; 5] = ["top.svg", "side.svg", "clearance.svg", "ee_error.svg", "solve_time.svg"];

impl ScenarioRun {
    /// The run as the reach plots take it.
    pub fn as_reach_run(&self) -> crate::reach::ReachRun {
        crate::reach::ReachRun {
            mode: match self.mode {
                Mode::WholeBody => crate::reach::Mode::WholeBody,
                Mode::Sequential => crate::reach::Mode::Sequential,
            },
            dt: self.dt,
            steps: self
                .steps
                .iter()
                .map(|s| crate::reach::ReachStep {
                    x: s.x.clone(),
                    ee_error: s.ee_error,
                    ee: s.ee,
                    clearance: s.clearance.clone(),
                    spheres: s.spheres.clone(),
                    status: s.status,
                    iterations: s.iterations,
                    solve_time: s.solve_time,
                    plan: s.plan.clone(),
                    sensed: s.sensed.clone(),
                    used: s.used.clone(),
                })
                .collect(),
        }
    }
}

/// Writes the plots of a scenario's runs (the whole-body one, and drive-then-reach when
/// compared) into `dir`; returns their paths.
///
/// # Errors
/// When a plot cannot be drawn or written.
pub fn write_plots(
    dir: &std::path::Path,
    scenario: &Scenario,
    geo: &Geometry,
    runs: &[&ScenarioRun],
) -> Result<Vec<std::path::PathBuf>, crate::plot::PlotError> {
    let reach: Vec<crate::reach::ReachRun> = runs.iter().map(|r| r.as_reach_run()).collect();
    let refs: Vec<&crate::reach::ReachRun> = reach.iter().collect();
    let targets: Vec<[f64; 3]> = scenario.targets.iter().map(|t| t.position).collect();
    let mut written = crate::reach_plot::write_plots_of(
        dir,
        &PLOT_FILES,
        &scenario.world,
        &targets,
        &refs,
        &geo.sphere_radii,
        geo.sphere_margin,
    )?;
    // What the plans predicted beside what happened: the smallest clearance over each plan's
    // stages and bodies, and the smallest true one, at every step.
    let planned: Vec<crate::reach::ReachRun> = runs
        .iter()
        .zip(&reach)
        .map(|(run, r)| {
            let mut r = r.clone();
            for (step, s) in r.steps.iter_mut().zip(&run.steps) {
                let now = step.clearance.iter().copied().fold(f64::INFINITY, f64::min);
                step.clearance = vec![s.plan_clearance, now];
            }
            r
        })
        .collect();
    let planned: Vec<&crate::reach::ReachRun> = planned.iter().collect();
    let path = dir.join(PLAN_PLOT);
    crate::reach_plot::write_series(
        &path,
        "Smallest clearance the plan predicts over its horizon (thick), and the true one (thin)",
        "clearance (m)",
        &planned,
        |s| s.clearance.clone(),
        &[(0.0, "contact")],
    )?;
    written.push(path);
    Ok(written)
}

/// The plot of the plans' predicted clearance ([`write_plots`]).
pub const PLAN_PLOT: &str = "plan_clearance.svg";

/// How close (m) the base must come to `base_goal` in a scenario without targets.
pub const BASE_GOAL_TOLERANCE: f64 = 0.05;

/// How long (s) the base must stay there.
pub const BASE_GOAL_HOLD: f64 = 0.5;

/// Height (m) of the base's body for its true clearance: boxes whose underside is higher (a
/// table top, a shelf board) are above it.
pub const BASE_HEIGHT: f64 = 0.4;

/// The base layout of a problem's states and controls.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BaseLayout {
    /// `[x, y, theta, joints]` / `[v, omega, joint rates]`.
    Differential,
    /// `[x, y, theta, joints]` / `[vx, vy, omega, joint rates]` (body frame).
    Omnidirectional,
    /// `[joints]` / `[joint rates]`.
    Fixed,
}

impl BaseLayout {
    /// The layout of `P`, or why the loop cannot drive it.
    ///
    /// # Errors
    /// A problem whose controls are not its states' rates in order.
    pub fn of<P: Ocp>() -> Result<Self, String> {
        let moving = P::STATE_NAMES.get(..3) == Some(&["x", "y", "theta"][..]);
        let layout = match (moving, P::CONTROL_NAMES.get(..2)) {
            (true, Some(["v", "omega"])) => BaseLayout::Differential,
            (true, Some(["vx", "vy"])) => BaseLayout::Omnidirectional,
            (false, _) => BaseLayout::Fixed,
            _ => return Err(format!("`{}`: unknown base controls {:?}", P::NAME, P::CONTROL_NAMES)),
        };
        if P::NX < layout.base_states() || P::NU != P::NX - layout.base_states() + layout.base_controls() {
            return Err(format!("`{}`: {} controls for {} states", P::NAME, P::NU, P::NX));
        }
        Ok(layout)
    }

    /// Base states (3 or 0).
    pub fn base_states(self) -> usize {
        if self == BaseLayout::Fixed {
            0
        } else {
            3
        }
    }

    /// Base controls (2, 3 or 0).
    pub fn base_controls(self) -> usize {
        match self {
            BaseLayout::Differential => 2,
            BaseLayout::Omnidirectional => 3,
            BaseLayout::Fixed => 0,
        }
    }

    /// Integrates the plant over `dt`: the base with `substeps` RK4 steps, each joint exactly at
    /// its rate. Controls are clamped to the problem's bounds as actuators would.
    pub fn step<P: Ocp>(self, x: &mut [f64], u: &[f64], dt: f64, substeps: usize) {
        let clamp = |k: usize| u[k].clamp(P::W_LOWER[P::NX + k], P::W_UPPER[P::NX + k]);
        match self {
            BaseLayout::Differential => {
                let (v, w) = (clamp(0), clamp(1));
                crate::plant::base_rk4(x, dt, substeps, |th| [v * th.cos(), v * th.sin(), w]);
            }
            BaseLayout::Omnidirectional => {
                let (vx, vy, w) = (clamp(0), clamp(1), clamp(2));
                crate::plant::base_rk4(x, dt, substeps, |th| {
                    let (s, c) = th.sin_cos();
                    [c * vx - s * vy, s * vx + c * vy, w]
                });
            }
            BaseLayout::Fixed => {}
        }
        let (bs, bc) = (self.base_states(), self.base_controls());
        for j in bs..P::NX {
            x[j] += dt * clamp(j - bs + bc);
        }
    }
}

/// The start state of `scenario` for `P`: named states as given, the others 0, each clamped
/// into its bounds.
pub fn start_state<P: Ocp>(scenario: &Scenario) -> Vec<f64> {
    let mut x = vec![0.0; P::NX];
    for s in &scenario.start {
        if let Some(i) = P::STATE_NAMES.iter().position(|n| *n == s.value.0) {
            x[i] = s.value.1;
        }
    }
    for (i, v) in x.iter_mut().enumerate() {
        *v = v.clamp(P::W_LOWER[i], P::W_UPPER[i].max(P::W_LOWER[i]));
    }
    x
}

/// An angle in (-pi, pi].
fn wrap(a: f64) -> f64 {
    let t = a.rem_euclid(std::f64::consts::TAU);
    if t > std::f64::consts::PI {
        t - std::f64::consts::TAU
    } else {
        t
    }
}

fn min_jerk(s: f64) -> f64 {
    let s = s.clamp(0.0, 1.0);
    s * s * s * (10.0 - 15.0 * s + 6.0 * s * s)
}

/// The base and joint reference of one run: from the start to the goals along a profile.
struct Reference {
    start: Vec<f64>,
    goal: Vec<f64>,
    /// Base speed (m/s) or, when `None`, a minimum-jerk profile over `motion_time`.
    speed: Option<f64>,
    motion_time: f64,
    bs: usize,
    /// No base goal: the base's reference is where it is (the targets move it).
    free_base: bool,
    /// A differential base faces along its path while it moves.
    differential: bool,
}

impl Reference {
    fn new<P: Ocp>(
        scenario: &Scenario,
        start: &[f64],
        layout: BaseLayout,
        goal_base: Option<[f64; 3]>,
    ) -> Self {
        let bs = layout.base_states();
        let mut goal = start.to_vec();
        if let Some(g) = goal_base.filter(|_| bs == 3) {
            goal[..3].copy_from_slice(&g);
        }
        for j in &scenario.reference.joints {
            if let Some(i) = P::STATE_NAMES.iter().position(|n| *n == j.value.0) {
                goal[i] = j.value.1.clamp(P::W_LOWER[i], P::W_UPPER[i].max(P::W_LOWER[i]));
            }
        }
        let speed = match (scenario.reference.base_speed, scenario.reference.motion_time) {
            (Some(v), _) => Some(v),
            (None, Some(_)) => None,
            (None, None) => Some(0.3),
        };
        let motion_time = scenario.reference.motion_time.unwrap_or(f64::NAN);
        let free_base = bs == 3 && goal_base.is_none();
        let differential = layout == BaseLayout::Differential;
        Reference { start: start.to_vec(), goal, speed, motion_time, bs, free_base, differential }
    }

    /// How far along the reference is at time `t`, 0 to 1.
    fn progress(&self, t: f64) -> f64 {
        match self.speed {
            Some(v) => {
                let d = if self.bs == 3 {
                    (self.goal[0] - self.start[0]).hypot(self.goal[1] - self.start[1])
                } else {
                    0.0
                };
                // Joints alone: at the speed of a metre, in a second per 0.3 m/s.
                let d = if d > 1e-9 { d } else { 1.0 };
                (v * t / d).min(1.0)
            }
            None => min_jerk(t / self.motion_time),
        }
    }

    /// The reference state at time `t` into `row`; `hold_base` replaces the base.
    fn state(&self, t: f64, row: &mut [f64], hold_base: Option<[f64; 3]>, joints_held: bool) {
        let s = self.progress(t);
        for (i, r) in row.iter_mut().enumerate() {
            *r = self.start[i] + s * (self.goal[i] - self.start[i]);
        }
        if self.bs == 3 {
            // The heading: a differential base faces along its path until it arrives, then
            // turns to the goal's; an omnidirectional one turns along the way.
            let (dx, dy) = (self.goal[0] - self.start[0], self.goal[1] - self.start[1]);
            row[2] = if !self.differential {
                self.start[2] + s * wrap(self.goal[2] - self.start[2])
            } else if s < 1.0 && dx.hypot(dy) > 1e-6 {
                dy.atan2(dx)
            } else {
                self.goal[2]
            };
            if let Some(h) = hold_base {
                row[..3].copy_from_slice(&h);
            }
            if joints_held {
                row[3..].copy_from_slice(&self.start[3..]);
            }
        } else if joints_held {
            row.copy_from_slice(&self.start);
        }
    }
}

/// The sensor of a run and its pipeline.
enum Sensing {
    Lidar { lidar: Lidar, pipeline: ObstaclePipeline },
    Lidar3 { lidar: Lidar, pipeline: CloudPipeline, points: Vec<[f64; 3]> },
    Camera { camera: DepthCamera, pipeline: CloudPipeline },
    None,
}

fn rz(t: f64) -> [f64; 9] {
    let (s, c) = t.sin_cos();
    [c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0]
}

fn mul(a: &[f64; 9], b: &[f64; 9]) -> [f64; 9] {
    let mut m = [0.0; 9];
    for i in 0..3 {
        for j in 0..3 {
            m[3 * i + j] = (0..3).map(|k| a[3 * i + k] * b[3 * k + j]).sum();
        }
    }
    m
}

fn apply(r: &[f64; 9], v: [f64; 3]) -> [f64; 3] {
    [
        r[0] * v[0] + r[1] * v[1] + r[2] * v[2],
        r[3] * v[0] + r[4] * v[1] + r[5] * v[2],
        r[6] * v[0] + r[7] * v[1] + r[8] * v[2],
    ]
}

/// `Rz(yaw) Ry(pitch) Rx(roll)` (row-major), as URDF composes `rpy`.
pub fn rpy_matrix(r: [f64; 3]) -> [f64; 9] {
    let (sr, cr) = r[0].sin_cos();
    let (sp, cp) = r[1].sin_cos();
    let (sy, cy) = r[2].sin_cos();
    [
        cy * cp,
        cy * sp * sr - sy * cr,
        cy * sp * cr + sy * sr,
        sy * cp,
        sy * sp * sr + cy * cr,
        sy * sp * cr - cy * sr,
        -sp,
        cp * sr,
        cp * cr,
    ]
}

/// The sensor's pose in the map frame at state `x`.
fn sensor_pose(scenario: &Scenario, geo: &Geometry, x: &[f64], bs: usize) -> LinkPose {
    let link = match &geo.sensor_link {
        Some(f) => f(x),
        None if bs == 3 => LinkPose { p: [x[0], x[1], 0.0], r: rz(x[2]) },
        None => LinkPose { p: [0.0; 3], r: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0] },
    };
    let o = apply(&link.r, scenario.sensor.offset);
    LinkPose {
        p: [link.p[0] + o[0], link.p[1] + o[1], link.p[2] + o[2]],
        r: mul(&link.r, &rpy_matrix(scenario.sensor.rpy)),
    }
}

fn lidar_config(scenario: &Scenario, height: f64) -> LidarConfig {
    let s = &scenario.sensor;
    LidarConfig {
        fov: s.fov_deg[0].to_radians(),
        range_max: s.range,
        noise_std: s.noise,
        height,
        ..LidarConfig::default()
    }
}

/// The bodies of the 3-D pipeline at state `x`: the base points (planar), then the spheres.
fn bodies_at(geo: &Geometry, x: &[f64], bs: usize, out: &mut Vec<Body>) {
    out.clear();
    if bs == 3 {
        let (s, c) = x[2].sin_cos();
        for b in &geo.base_points {
            let p = [x[0] + c * b.offset[0] - s * b.offset[1], x[1] + s * b.offset[0] + c * b.offset[1], 0.0];
            out.push(Body { center: p, radius: b.radius, planar: true });
        }
    }
    if let Some(f) = &geo.spheres {
        for (cen, r) in f(x).chunks_exact(3).zip(&geo.sphere_radii) {
            out.push(Body { center: [cen[0], cen[1], cen[2]], radius: r + geo.sphere_margin, planar: false });
        }
    }
}

/// The true clearance of every body at state `x` (base points planar against the walls and
/// the boxes lower than [`BASE_HEIGHT`]; spheres in 3-D against everything).
fn clearances(world: &World, geo: &Geometry, x: &[f64], bs: usize, out: &mut Vec<f64>) {
    out.clear();
    if bs == 3 {
        let (s, c) = x[2].sin_cos();
        for b in &geo.base_points {
            let (px, py) =
                (x[0] + c * b.offset[0] - s * b.offset[1], x[1] + s * b.offset[0] + c * b.offset[1]);
            let d = world
                .boxes
                .iter()
                .filter(|bx| bx.z0 < BASE_HEIGHT)
                .map(|bx| bx.distance(px, py))
                .chain(world.walls.iter().map(|w| w.distance(px, py)))
                .fold(f64::INFINITY, f64::min);
            out.push(d - b.radius);
        }
    }
    if let Some(f) = &geo.spheres {
        for (cen, r) in f(x).chunks_exact(3).zip(&geo.sphere_radii) {
            out.push(world.clearance3([cen[0], cen[1], cen[2]]) - r);
        }
    }
}

/// What a step's perception produced: the published set's real points.
fn sense<P: Ocp>(
    sensing: &mut Sensing,
    scenario: &Scenario,
    geo: &Geometry,
    x: &[f64],
    bs: usize,
    bodies: &mut Vec<Body>,
    published: &mut [f64],
) -> Result<(usize, Vec<[f64; 3]>), String> {
    let (n, world) = (P::N, &scenario.world);
    let pose = sensor_pose(scenario, geo, x, bs);
    let yaw = pose.r[3].atan2(pose.r[0]);
    match sensing {
        Sensing::Lidar { lidar, pipeline } => {
            let scan = lidar.scan(world, pose.p[0], pose.p[1], yaw);
            let sensed = crate::lidar::scan_points(&scan, [pose.p[0], pose.p[1], yaw], pose.p[2]);
            let found = pipeline
                .process(&scan, Pose { x: pose.p[0], y: pose.p[1], theta: yaw })
                .map_err(|e| e.to_string())?;
            pipeline.write_stages(n, published).map_err(|e| e.to_string())?;
            Ok((found, sensed))
        }
        Sensing::Lidar3 { lidar, pipeline, points } => {
            let scan = lidar.scan(world, pose.p[0], pose.p[1], yaw);
            *points = crate::lidar::scan_points(&scan, [pose.p[0], pose.p[1], yaw], pose.p[2]);
            bodies_at(geo, x, bs, bodies);
            let found = pipeline.process(points, bodies).map_err(|e| e.to_string())?;
            pipeline.write_stages(n, published).map_err(|e| e.to_string())?;
            Ok((found, points.clone()))
        }
        Sensing::Camera { camera, pipeline } => {
            let pts = camera.capture_from(world, pose.p, &pose.r).to_vec();
            bodies_at(geo, x, bs, bodies);
            let found = pipeline.process(&pts, bodies).map_err(|e| e.to_string())?;
            pipeline.write_stages(n, published).map_err(|e| e.to_string())?;
            Ok((found, pts))
        }
        Sensing::None => Ok((0, Vec::new())),
    }
}

fn sensing<P: Ocp>(scenario: &Scenario, geo: &Geometry, slot_order: SlotOrder) -> Result<Sensing, String> {
    if P::NOBS == 0 {
        return Ok(Sensing::None);
    }
    let s = &scenario.sensor;
    let e = |e: mpc_runtime::perception::PerceptionError| e.to_string();
    match (s.kind, P::OBS_DIM) {
        (SensorKind::Lidar2d, 2) => {
            let lidar = Lidar::new(lidar_config(scenario, s.offset[2]), scenario.seed);
            let mut pipeline = ObstaclePipeline::new(geo.voxel_size, P::NOBS).map_err(e)?;
            pipeline.set_slot_order(slot_order);
            if lidar.beams() > pipeline.capacity() {
                return Err(format!(
                    "the LIDAR has {} beams, more than {}",
                    lidar.beams(),
                    pipeline.capacity()
                ));
            }
            Ok(Sensing::Lidar { lidar, pipeline })
        }
        (SensorKind::Lidar2d, _) => {
            let lidar = Lidar::new(lidar_config(scenario, s.offset[2]), scenario.seed);
            let mut pipeline = CloudPipeline::new(geo.voxel_size, P::NOBS, lidar.beams()).map_err(e)?;
            pipeline.set_slot_order(slot_order);
            Ok(Sensing::Lidar3 { lidar, pipeline, points: Vec::new() })
        }
        (SensorKind::DepthCamera, 3) => {
            let config = CameraConfig {
                hfov: s.fov_deg[0].to_radians(),
                vfov: s.fov_deg[1].to_radians(),
                cols: s.resolution[0],
                rows: s.resolution[1],
                range_max: s.range,
                noise_std: s.noise,
                ..CameraConfig::default()
            };
            let camera = DepthCamera::new(config, scenario.seed);
            let mut pipeline = CloudPipeline::new(geo.voxel_size, P::NOBS, camera.rays()).map_err(e)?;
            pipeline.set_slot_order(slot_order);
            Ok(Sensing::Camera { camera, pipeline })
        }
        (SensorKind::DepthCamera, d) => {
            Err(format!("a depth camera needs 3-D obstacle points; `{}` has {d}-D ones", P::NAME))
        }
    }
}

/// How a run is set up besides its scenario.
#[derive(Debug, Clone, PartialEq)]
pub struct RunOptions {
    /// The obstacle pipelines' slot order.
    pub slot_order: SlotOrder,
    /// RK4 substeps of the plant per control step.
    pub substeps: usize,
    /// Drive-then-reach's base pose to drive to (the whole-body run's final base pose).
    pub pregrasp: Option<[f64; 3]>,
    /// Run-time values of the spec set before the first solve ([`crate::run::set_tuning`]).
    pub tuning: Vec<(String, f64)>,
}

impl Default for RunOptions {
    fn default() -> Self {
        RunOptions { slot_order: SlotOrder::default(), substeps: 4, pregrasp: None, tuning: Vec::new() }
    }
}

/// The sequential mode's phase.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Phase {
    /// Whole-body: base and targets together.
    Together,
    /// Drive-then-reach, driving: the joints held.
    Driving,
    /// Drive-then-reach, reaching: the base held here; the gripper first rises to the target's
    /// height where it is (the via point), then goes to the target.
    Reaching { hold: [f64; 3], via: Option<[f64; 3]> },
}

/// The targets' progress: which is current, and since when the end effector is within it.
struct Targets {
    list: Vec<([f64; 3], [f64; 4], f64, f64)>,
    current: usize,
    inside_since: Option<f64>,
    reached: Vec<Option<f64>>,
}

impl Targets {
    fn new(scenario: &Scenario, start_orientation: [f64; 4]) -> Self {
        let list: Vec<_> = scenario
            .targets
            .iter()
            .map(|t| (t.position, t.orientation.unwrap_or(start_orientation), t.tolerance, t.hold))
            .collect();
        let reached = vec![None; list.len()];
        Targets { list, current: 0, inside_since: None, reached }
    }

    /// The target tracked now (the last one once all are reached).
    fn now(&self) -> Option<usize> {
        if self.list.is_empty() {
            None
        } else {
            Some(self.current.min(self.list.len() - 1))
        }
    }

    /// Updates the progress with the end effector at `ee` at time `t` (end of a step).
    fn update(&mut self, ee: [f64; 3], t: f64, dt: f64) -> f64 {
        let Some(i) = self.now() else { return f64::NAN };
        let (p, _, tol, hold) = self.list[i];
        let err = ((ee[0] - p[0]).powi(2) + (ee[1] - p[1]).powi(2) + (ee[2] - p[2]).powi(2)).sqrt();
        if self.current < self.list.len() {
            if err < tol {
                let since = *self.inside_since.get_or_insert(t);
                if t - since + dt >= hold - 1e-9 {
                    self.reached[i] = Some(since);
                    self.current += 1;
                    self.inside_since = None;
                }
            } else {
                self.inside_since = None;
            }
        }
        err
    }
}

/// The real obstacle points of a published set (stage 0 of the first `count`).
pub(crate) fn used_points(obstacles: &[f64], count: usize, n: usize, dim: usize) -> Vec<[f64; 3]> {
    (0..count)
        .map(|j| {
            let o = &obstacles[j * (n + 1) * dim..];
            [o[0], o[1], if dim == 3 { o[2] } else { 0.0 }]
        })
        .collect()
}

/// Runs `scenario` on problem `P` in `mode`, with the robot's `geometry` and the solver's
/// `settings`.
///
/// # Errors
/// When `P` does not fit (its base layout, the sensor), or the perception fails.
pub fn run_scenario<P: Ocp>(
    scenario: &Scenario,
    geo: &Geometry,
    settings: Settings,
    mode: Mode,
    options: &RunOptions,
) -> Result<ScenarioRun, String> {
    let (n, nx, nu, dim) = (P::N, P::NX, P::NU, P::OBS_DIM.max(1));
    let layout = BaseLayout::of::<P>()?;
    let bs = layout.base_states();
    let steps = crate::run::steps_of(scenario.duration, P::DT).map_err(|e| e.0)?;
    let every = (1.0 / (scenario.sensor.rate_hz * P::DT)).round().max(1.0) as usize;
    let mut solver = Solver::<P>::new(settings).map_err(|e| e.to_string())?;
    crate::run::set_tuning(&mut solver, &options.tuning)?;
    let mut sensing = sensing::<P>(scenario, geo, options.slot_order)?;
    let world = &scenario.world;
    let x0 = start_state::<P>(scenario);
    let mut x = x0.clone();
    let ee_of = |x: &[f64]| geo.end_effector.as_ref().map(|f| f(x));
    let start_q = ee_of(&x).map_or([1.0, 0.0, 0.0, 0.0], |e| [e[3], e[4], e[5], e[6]]);
    let mut targets = Targets::new(scenario, start_q);
    let goal_base = match mode {
        Mode::WholeBody => scenario.base_goal.map(|g| [g.x, g.y, g.theta]),
        Mode::Sequential => options.pregrasp.or(scenario.base_goal.map(|g| [g.x, g.y, g.theta])),
    };
    let reference = Reference::new::<P>(scenario, &x0, layout, goal_base);
    let mut phase =
        if mode == Mode::WholeBody || targets.list.is_empty() { Phase::Together } else { Phase::Driving };
    let len = P::NOBS * (n + 1) * dim;
    let (mut publisher, mut subscriber) = channel(len);
    let (mut published, mut obstacles) = (vec![0.0; len], vec![0.0; len]);
    let mut xref = vec![0.0; (n + 1) * nx];
    let mut target_rows = vec![0.0; (n + 1) * P::NT];
    let (mut bodies, mut clear) = (Vec::new(), Vec::new());
    let mut last_base = (f64::NAN, f64::NAN);
    let mut used_count = 0usize;
    let mut out = Vec::with_capacity(steps);
    // A scenario without targets is reached when its base goal is.
    let mut base_goal = Targets {
        list: scenario
            .base_goal
            .filter(|_| bs == 3 && scenario.targets.is_empty())
            .map(|g| ([g.x, g.y, 0.0], [1.0, 0.0, 0.0, 0.0], BASE_GOAL_TOLERANCE, BASE_GOAL_HOLD))
            .into_iter()
            .collect(),
        current: 0,
        inside_since: None,
        reached: Vec::new(),
    };
    base_goal.reached = vec![None; base_goal.list.len()];
    for step in 0..steps {
        let t = step as f64 * P::DT;
        let mut sensed = Vec::new();
        if step % every == 0 && !matches!(sensing, Sensing::None) {
            let (found, pts) = sense::<P>(&mut sensing, scenario, geo, &x, bs, &mut bodies, &mut published)?;
            publisher.publish(found as u64, &published).map_err(|e| e.to_string())?;
            sensed = pts;
        }
        if let Some(stamp) = subscriber.read(&mut obstacles).map_err(|e| e.to_string())? {
            used_count = stamp.tag as usize;
        }
        phase = next_phase(phase, step, &x, last_base, bs, ee_of(&x), &targets);
        last_base = if bs == 3 { (x[0], x[1]) } else { (0.0, 0.0) };
        fill_references::<P>(&x, &reference, &phase, &targets, geo, t, &mut xref, &mut target_rows);
        let params = Params { x0: &x, xref: &xref, obstacles: &obstacles, targets: &target_rows };
        let started = Instant::now();
        let report = solver.solve(&params, if step == 0 { WarmStart::Cold } else { WarmStart::Previous });
        let solve_time = started.elapsed().as_secs_f64();
        let plan = solver.solution().x.clone();
        let plan_clearance = plan_clearance(world, geo, &plan, nx, bs, &mut clear);
        layout.step::<P>(&mut x, &solver.u0()[..nu], P::DT, options.substeps);
        solver.shift();
        let ee = ee_of(&x).map_or([f64::NAN; 3], |e| [e[0], e[1], e[2]]);
        let ee_error = if matches!(phase, Phase::Driving) {
            targets.now().map_or(f64::NAN, |i| dist(ee, targets.list[i].0))
        } else {
            targets.update(ee, t + P::DT, P::DT)
        };
        if bs == 3 {
            base_goal.update([x[0], x[1], 0.0], t + P::DT, P::DT);
        }
        clearances(world, geo, &x, bs, &mut clear);
        out.push(ScenarioStep {
            t,
            x: x.clone(),
            target: targets.now(),
            ee,
            ee_error,
            clearance: clear.clone(),
            spheres: geo
                .spheres
                .as_ref()
                .map_or(Vec::new(), |f| f(&x).chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect()),
            plan_clearance,
            sensed,
            used: used_points(&obstacles, used_count.min(P::NOBS), n, dim),
            plan,
            status: report.status,
            iterations: report.iterations,
            solve_time,
        });
    }
    let mut bodies_named: Vec<(String, f64)> =
        if bs == 3 { geo.base_points.iter().map(|b| (b.name.clone(), 0.0)).collect() } else { Vec::new() };
    bodies_named.extend((0..geo.sphere_radii.len()).map(|i| (format!("sphere {i}"), geo.sphere_margin)));
    let base_reached = base_goal.reached.first().copied().flatten();
    Ok(ScenarioRun {
        mode,
        dt: P::DT,
        x0,
        steps: out,
        reached: targets.reached,
        base_reached,
        bodies: bodies_named,
    })
}

fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

/// Drive-then-reach's switches: the reach starts once the base has stopped (moved less than
/// 1 mm in a step, after the first second); the via point is dropped once the gripper is within
/// 3 cm of its height.
fn next_phase(
    phase: Phase,
    step: usize,
    x: &[f64],
    last_base: (f64, f64),
    bs: usize,
    ee: Option<[f64; 7]>,
    targets: &Targets,
) -> Phase {
    match phase {
        Phase::Driving if bs == 3 && step > 10 && (x[0] - last_base.0).hypot(x[1] - last_base.1) < 1e-3 => {
            let goal_z = targets.now().map_or(0.0, |i| targets.list[i].0[2]);
            let via = ee.map(|e| [e[0], e[1], goal_z]);
            Phase::Reaching { hold: [x[0], x[1], x[2]], via }
        }
        Phase::Driving if bs == 0 => Phase::Reaching { hold: [0.0; 3], via: None },
        Phase::Reaching { hold, via: Some(v) } if ee.is_some_and(|e| (e[2] - v[2]).abs() < 0.03) => {
            Phase::Reaching { hold, via: None }
        }
        p => p,
    }
}

/// The state reference of stages 0..=N and, with an end-effector task, its targets.
#[allow(clippy::too_many_arguments)]
fn fill_references<P: Ocp>(
    x: &[f64],
    reference: &Reference,
    phase: &Phase,
    targets: &Targets,
    geo: &Geometry,
    t: f64,
    xref: &mut [f64],
    target_rows: &mut [f64],
) {
    let nx = P::NX;
    for k in 0..=P::N {
        let tk = t + k as f64 * P::DT;
        let row = &mut xref[k * nx..(k + 1) * nx];
        match phase {
            Phase::Together if reference.free_base => {
                reference.state(tk, row, Some([x[0], x[1], x[2]]), false)
            }
            Phase::Together => reference.state(tk, row, None, false),
            Phase::Driving => {
                reference.state(tk, row, None, true);
                if reference.bs == 3 {
                    // Along the path, facing where it goes, then the goal's heading.
                    let (dx, dy) =
                        (reference.goal[0] - reference.start[0], reference.goal[1] - reference.start[1]);
                    if reference.progress(tk) < 1.0 && dx.hypot(dy) > 1e-6 {
                        row[2] = dy.atan2(dx);
                    }
                }
            }
            Phase::Reaching { hold, .. } => reference.state(f64::INFINITY, row, Some(*hold), false),
        }
        if P::NT == 0 {
            continue;
        }
        let tr = &mut target_rows[k * 7..(k + 1) * 7];
        let goal = match (phase, targets.now()) {
            (Phase::Reaching { via: Some(v), .. }, Some(i)) => Some((*v, targets.list[i].1)),
            (Phase::Together | Phase::Reaching { .. }, Some(i)) => {
                Some((targets.list[i].0, targets.list[i].1))
            }
            _ => None,
        };
        match goal {
            Some((p, q)) => {
                tr[..3].copy_from_slice(&p);
                tr[3..].copy_from_slice(&q);
            }
            // No target to reach (or drive-then-reach driving): the end effector where the
            // reference posture puts it, turned as the coming target wants it.
            None => match &geo.end_effector {
                Some(f) => {
                    tr.copy_from_slice(&f(row));
                    if let Some(i) = targets.now() {
                        tr[3..].copy_from_slice(&targets.list[i].1);
                    }
                }
                None => tr.copy_from_slice(&[0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0]),
            },
        }
    }
}

/// The smallest true clearance of any body over the plan's states (`(N + 1) x nx`).
fn plan_clearance(
    world: &World,
    geo: &Geometry,
    plan: &[f64],
    nx: usize,
    bs: usize,
    buf: &mut Vec<f64>,
) -> f64 {
    let mut least = f64::INFINITY;
    for xk in plan.chunks_exact(nx) {
        clearances(world, geo, xk, bs, buf);
        least = buf.iter().copied().fold(least, f64::min);
    }
    least
}

/// Both modes when the scenario compares them: the whole-body run, then drive-then-reach
/// driving to where the whole-body run's base ended.
///
/// # Errors
/// As [`run_scenario`].
pub fn run_compared<P: Ocp>(
    scenario: &Scenario,
    geo: &Geometry,
    settings: Settings,
    options: &RunOptions,
) -> Result<(ScenarioRun, Option<ScenarioRun>), String> {
    let wb = run_scenario::<P>(scenario, geo, settings, Mode::WholeBody, options)?;
    if scenario.compare.is_none() {
        return Ok((wb, None));
    }
    let mut o = options.clone();
    o.pregrasp = wb
        .steps
        .last()
        .filter(|_| BaseLayout::of::<P>().is_ok_and(|l| l.base_states() == 3))
        .map(|s| [s.x[0], s.x[1], s.x[2]]);
    let seq = run_scenario::<P>(scenario, geo, settings, Mode::Sequential, &o)?;
    Ok((wb, Some(seq)))
}
