//! The reach scenario (issue 11, in progress): a whole-body robot (TIAGo's `tiago_wb.yaml`) starts
//! across the room and brings its grasp frame to a target above a table's far side, past a shelf
//! board at arm height and a box on the floor, perceiving them with the depth camera
//! ([`crate::camera`]) through the 3-D voxel pipeline (`mpc_runtime::cloud`). Two modes run on
//! the same robot, world and solver:
//! - [`Mode::WholeBody`]: the reference gives the base path and the end-effector target; the MPC
//!   decides how base, torso and arm share the motion;
//! - [`Mode::Sequential`], drive-then-reach: first the base follows a path to the pre-grasp pose
//!   while the end-effector target rides with the arm's home posture (the arm held), then, once
//!   the base has stopped, the base reference is held where it stopped and the target is the
//!   goal. The spec's weights are compile-time constants, so the base is held by its tracking
//!   weight only (run-time weights are issue 12).
//!
//! The plant is [`crate::plant::step`] (RK4 on the base, exact joints, controls clamped); the
//! camera runs every `perception_every` control steps. Not yet here: the `simulate --scenario
//! reach` command, its `summary.json` and plots.

use std::time::Instant;

use mpc_runtime::cloud::{Body, CloudPipeline};
use mpc_runtime::solver::{Params, Settings, Solver, Status, WarmStart};
use mpc_runtime::Ocp;

use crate::camera::{CameraConfig, DepthCamera};
use crate::world::World;

/// The reach scenario's default world: a table whose top (0.72–0.75 m) spans `x` 1.8–2.8 m
/// beside the path, a shelf board at arm height on the same side before it, a box on the floor
/// on the other side, and the room's walls.
pub const REACH_WORLD_YAML: &str = "\
# The reach scenario's world (mpc_sim::reach).
walls:
  - [-1.5, -2.0, 4.5, -2.0]
  - [4.5, -2.0, 4.5, 2.5]
  - [4.5, 2.5, -1.5, 2.5]
  - [-1.5, 2.5, -1.5, -2.0]
wall_height: 2.0
boxes:
  - { x: [1.8, 2.8], y: [0.6, 1.4], z: [0.72, 0.75] }   # table top
  - { x: [0.7, 1.1], y: [0.55, 0.9], z: [0.95, 1.0] }   # shelf board at arm height
  - { x: [1.1, 1.5], y: [-0.9, -0.5], z: [0.0, 0.4] }   # box on the floor
";

/// The robot's geometry for the scenario, from the generated module (`fk::end_effector`,
/// `fk::sphere_centers`, the radii): function pointers so that any horizon's module of the spec
/// runs it.
#[derive(Clone, Copy)]
pub struct Kinematics {
    /// The grasp frame `[x, y, z, qw, qx, qy, qz]` of a state.
    pub end_effector: fn(&[f64]) -> [f64; 7],
    /// The sphere centres (map frame, `3 x NSPHERE`) of a state, into the slice.
    pub sphere_centers: fn(&[f64], &mut [f64]),
    /// Sphere radii (m).
    pub radii: &'static [f64],
    /// The spheres' margin in the spec's barrier (m).
    pub margin: f64,
    /// The base point's planar clearance radius (the spec's `d_safe`, m).
    pub d_safe: f64,
    /// The base's true radius (m), for its true clearance.
    pub base_radius: f64,
}

/// How base and arm share the motion.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    /// Base path and end-effector target together.
    WholeBody,
    /// Drive to the pre-grasp pose with the arm held, then reach with the base held.
    Sequential,
}

/// The scenario's parameters.
#[derive(Debug, Clone)]
pub struct ReachConfig {
    /// Control steps.
    pub steps: usize,
    /// The end-effector target (map frame, m) and orientation `[qw, qx, qy, qz]`.
    pub target: [f64; 3],
    /// Target orientation.
    pub quaternion: [f64; 4],
    /// The start state's joints (torso, arm), the home posture the reference regularizes to.
    pub home: Vec<f64>,
    /// The base path's end (m) and its speed (m/s): along +x from the origin in whole-body
    /// mode; to [`ReachConfig::pregrasp`] in sequential mode.
    pub base_stop: f64,
    /// Base reference speed (m/s).
    pub base_speed: f64,
    /// The sequential mode's pre-grasp base pose `(x, y, theta)`.
    pub pregrasp: [f64; 3],
    /// The camera.
    pub camera: CameraConfig,
    /// The camera runs every this many control steps (2: 5 Hz beside 10 Hz control).
    pub perception_every: usize,
    /// Voxel edge (m).
    pub voxel_size: f64,
    /// Noise seed.
    pub seed: u64,
    /// RK4 substeps of the plant per control step.
    pub substeps: usize,
}

/// One control step of a reach run.
#[derive(Debug, Clone, PartialEq)]
pub struct ReachStep {
    /// State after the step.
    pub x: Vec<f64>,
    /// Distance of the grasp frame to the target after the step (m).
    pub ee_error: f64,
    /// The grasp frame's position after the step.
    pub ee: [f64; 3],
    /// True clearance of each body after the step (m): the base (its planar distance to the
    /// boxes that start below 0.4 m, minus its radius) and each sphere (3-D distance to all
    /// geometry, minus its radius).
    pub clearance: Vec<f64>,
    /// Solver status, Newton steps and solve time (s).
    pub status: Status,
    /// Newton steps.
    pub iterations: usize,
    /// Solve time (s).
    pub solve_time: f64,
}

/// A reach run.
#[derive(Debug, Clone)]
pub struct ReachRun {
    /// The mode.
    pub mode: Mode,
    /// Control period (s).
    pub dt: f64,
    /// Every step.
    pub steps: Vec<ReachStep>,
}

impl ReachRun {
    /// The first time (s, end of that step) from which the grasp frame stays within `tol` of the
    /// target to the end of the run; `None` if it is not there at the end.
    pub fn reach_time(&self, tol: f64) -> Option<f64> {
        let last_out = self.steps.iter().rposition(|s| s.ee_error >= tol);
        match last_out {
            None => Some(self.dt),
            Some(i) if i + 1 < self.steps.len() => Some((i + 2) as f64 * self.dt),
            Some(_) => None,
        }
    }

    /// The smallest true clearance of any body over the run (m).
    pub fn clearance_min(&self) -> f64 {
        self.steps.iter().flat_map(|s| s.clearance.iter().copied()).fold(f64::INFINITY, f64::min)
    }
}

/// Runs the scenario in `mode` on problem `P` (a whole-body spec with 3-D obstacle points and an
/// end-effector task; states `[x, y, theta, joints...]`).
///
/// # Errors
/// A message when `P` does not fit the scenario.
pub fn run_reach<P: Ocp>(
    world: &World,
    kin: &Kinematics,
    config: &ReachConfig,
    mode: Mode,
    settings: Settings,
) -> Result<ReachRun, String> {
    let (n, nx, nu) = (P::N, P::NX, P::NU);
    if P::OBS_DIM != 3 || P::NT != 7 || config.home.len() + 3 != nx {
        return Err(format!(
            "{}: the reach scenario needs 3-D obstacles, an end-effector task and {} joints",
            P::NAME,
            config.home.len()
        ));
    }
    let nsphere = kin.radii.len();
    let mut solver = Solver::<P>::new(settings).map_err(|e| e.to_string())?;
    let mut camera = DepthCamera::new(config.camera, config.seed);
    let mut pipeline =
        CloudPipeline::new(config.voxel_size, P::NOBS, camera.rays()).map_err(|e| e.to_string())?;
    let mut x = vec![0.0; nx];
    x[3..].copy_from_slice(&config.home);
    let mut xref = vec![0.0; (n + 1) * nx];
    let mut targets = vec![0.0; (n + 1) * 7];
    let mut obstacles = vec![0.0; P::NOBS * (n + 1) * 3];
    let mut centers = vec![0.0; 3 * nsphere];
    let mut bodies = vec![Body::default(); 1 + nsphere];
    let (mut hold, mut last_base, mut reaching) = ([0.0; 3], (f64::NAN, f64::NAN), mode == Mode::WholeBody);
    let mut steps = Vec::with_capacity(config.steps);
    let (pre, dt) = (config.pregrasp, P::DT);
    let dist = pre[0].hypot(pre[1]);
    let heading = pre[1].atan2(pre[0]);
    for step in 0..config.steps {
        if step % config.perception_every.max(1) == 0 {
            (kin.sphere_centers)(&x, &mut centers);
            bodies[0] = Body { center: [x[0], x[1], 0.0], radius: kin.d_safe, planar: true };
            for (b, (c, r)) in bodies[1..].iter_mut().zip(centers.chunks_exact(3).zip(kin.radii)) {
                *b = Body { center: [c[0], c[1], c[2]], radius: r + kin.margin, planar: false };
            }
            let points = camera.capture(world, x[0], x[1], x[2]);
            pipeline.process(points, &bodies).map_err(|e| e.to_string())?;
            pipeline.write_stages(n, &mut obstacles).map_err(|e| e.to_string())?;
        }
        // Sequential: the reach starts once the base has stopped (moved less than 1 mm in a step).
        if !reaching && step > 10 && (x[0] - last_base.0).hypot(x[1] - last_base.1) < 1e-3 {
            reaching = true;
            hold = [x[0], x[1], x[2]];
        }
        last_base = (x[0], x[1]);
        for k in 0..=n {
            let r = &mut xref[k * nx..(k + 1) * nx];
            let s = config.base_speed * dt * (step + k) as f64;
            match mode {
                Mode::WholeBody => r[..3].copy_from_slice(&[s.min(config.base_stop), 0.0, 0.0]),
                Mode::Sequential if reaching => r[..3].copy_from_slice(&hold),
                Mode::Sequential => {
                    let s = s.min(dist);
                    r[..3].copy_from_slice(&[
                        s * heading.cos(),
                        s * heading.sin(),
                        if s >= dist { pre[2] } else { heading },
                    ]);
                }
            }
            r[3..].copy_from_slice(&config.home);
            let goal = if reaching {
                config.target
            } else {
                let e = (kin.end_effector)(r);
                [e[0], e[1], e[2]]
            };
            targets[k * 7..k * 7 + 3].copy_from_slice(&goal);
            targets[k * 7 + 3..(k + 1) * 7].copy_from_slice(&config.quaternion);
        }
        let params = Params { x0: &x, xref: &xref, obstacles: &obstacles, targets: &targets };
        let start = Instant::now();
        let report = solver.solve(&params, if step == 0 { WarmStart::Cold } else { WarmStart::Previous });
        let solve_time = start.elapsed().as_secs_f64();
        let u: Vec<f64> = solver.u0()[..nu].to_vec();
        solver.shift();
        crate::plant::step::<P>(&mut x, &u, dt, config.substeps);
        let e = (kin.end_effector)(&x);
        let ee = [e[0], e[1], e[2]];
        let ee_error = ((ee[0] - config.target[0]).powi(2)
            + (ee[1] - config.target[1]).powi(2)
            + (ee[2] - config.target[2]).powi(2))
        .sqrt();
        (kin.sphere_centers)(&x, &mut centers);
        let base = world
            .boxes
            .iter()
            .filter(|b| b.z0 < 0.4)
            .map(|b| b.distance(x[0], x[1]))
            .chain(world.walls.iter().map(|w| w.distance(x[0], x[1])))
            .fold(f64::INFINITY, f64::min)
            - kin.base_radius;
        let mut clearance = vec![base];
        for (c, r) in centers.chunks_exact(3).zip(kin.radii) {
            clearance.push(world.clearance3([c[0], c[1], c[2]]) - r);
        }
        steps.push(ReachStep {
            x: x.clone(),
            ee_error,
            ee,
            clearance,
            status: report.status,
            iterations: report.iterations,
            solve_time,
        });
    }
    Ok(ReachRun { mode, dt, steps })
}
