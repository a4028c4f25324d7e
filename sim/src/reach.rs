//! The reach scenario (issue 11): a whole-body robot (TIAGo's `tiago_wb.yaml`) starts
//! across the room and brings its grasp frame to a target above a table's far side, past a shelf
//! board at arm height and a box on the floor, perceiving them with the depth camera
//! ([`crate::camera`]) through the 3-D voxel pipeline (`mpc_runtime::cloud`). Two modes run on
//! the same robot, world and solver:
//! - [`Mode::WholeBody`]: the reference gives the base path and the end-effector target; the MPC
//!   decides how base, torso and arm share the motion;
//! - [`Mode::Sequential`], drive-then-reach: first the base follows a path to the pre-grasp pose
//!   while the end-effector target rides with the arm's home posture (the arm held), then, once
//!   the base has stopped, the base reference is held where it stopped and the target is a via
//!   point at the goal's height above where the gripper is, then the goal (a straight line from
//!   the tucked arm would cut through the table's edge). The base is held by its tracking
//!   weight at the spec's value (the loop sets no run-time value, `Solver::set_tuning`).
//!
//! The plant is [`crate::plant::step`] (RK4 on the base, exact joints, controls clamped); the
//! camera runs every `perception_every` control steps (2: 5 Hz beside 10 Hz control), and its
//! obstacle set reaches control through the lock-free exchange ([`mpc_runtime::exchange`]), as
//! in the 2-D loop ([`crate::run`]): control reads the latest complete set without waiting. `mpc simulate --scenario reach` runs
//! [`compare`] and writes [`ReachSummary`] and the plots of [`crate::reach_plot`].

use std::time::Instant;

use mpc_runtime::cloud::{Body, CloudPipeline, SlotOrder};
use mpc_runtime::exchange::channel;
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

/// Height (m) of the base's body: the boxes whose underside is lower are in its way (a shelf
/// board above it is not).
pub const BASE_HEIGHT: f64 = 0.4;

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
    /// The cloud pipeline's slot order (`Stable`, the pipeline's default; see
    /// [`SlotOrder`]).
    pub slot_order: SlotOrder,
    /// Run-time values of the spec set before the first solve ([`crate::run::set_tuning`]).
    pub tuning: Vec<(String, f64)>,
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
    /// boxes that start below [`BASE_HEIGHT`], minus its radius) and each sphere (3-D distance to all
    /// geometry, minus its radius).
    pub clearance: Vec<f64>,
    /// The sphere centres after the step (map frame).
    pub spheres: Vec<[f64; 3]>,
    /// Solver status.
    pub status: Status,
    /// Newton steps.
    pub iterations: usize,
    /// Solve time (s).
    pub solve_time: f64,
    /// The solve's plan: states `(N + 1) x NX`, stage 0 first.
    pub plan: Vec<f64>,
    /// The camera's points of this step's frame (map frame; empty between frames).
    pub sensed: Vec<[f64; 3]>,
    /// The obstacle points the solve used (the real ones, not padding).
    pub used: Vec<[f64; 3]>,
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
    if !(1..=crate::run::MAX_STEPS).contains(&config.steps) {
        return Err(format!("steps must be 1 to {}, not {}", crate::run::MAX_STEPS, config.steps));
    }
    let nsphere = kin.radii.len();
    let mut solver = Solver::<P>::new(settings).map_err(|e| e.to_string())?;
    crate::run::set_tuning(&mut solver, &config.tuning)?;
    let mut camera = DepthCamera::new(config.camera, config.seed);
    let mut pipeline =
        CloudPipeline::new(config.voxel_size, P::NOBS, camera.rays()).map_err(|e| e.to_string())?;
    pipeline.set_slot_order(config.slot_order);
    let mut x = vec![0.0; nx];
    x[3..].copy_from_slice(&config.home);
    let mut xref = vec![0.0; (n + 1) * nx];
    let mut targets = vec![0.0; (n + 1) * 7];
    let len = P::NOBS * (n + 1) * 3;
    let (mut publisher, mut subscriber) = channel(len);
    let mut published = vec![0.0; len];
    let mut obstacles = vec![0.0; len];
    let mut centers = vec![0.0; 3 * nsphere];
    let mut bodies = vec![Body::default(); 1 + nsphere];
    let (mut hold, mut last_base, mut reaching) = ([0.0; 3], (f64::NAN, f64::NAN), mode == Mode::WholeBody);
    let mut via: Option<[f64; 3]> = None;
    let mut steps = Vec::with_capacity(config.steps);
    let (pre, dt) = (config.pregrasp, P::DT);
    let dist = pre[0].hypot(pre[1]);
    let heading = pre[1].atan2(pre[0]);
    let mut used_count = 0;
    for step in 0..config.steps {
        let mut sensed = Vec::new();
        if step % config.perception_every.max(1) == 0 {
            (kin.sphere_centers)(&x, &mut centers);
            bodies[0] = Body { center: [x[0], x[1], 0.0], radius: kin.d_safe, planar: true };
            for (b, (c, r)) in bodies[1..].iter_mut().zip(centers.chunks_exact(3).zip(kin.radii)) {
                *b = Body { center: [c[0], c[1], c[2]], radius: r + kin.margin, planar: false };
            }
            let points = camera.capture(world, x[0], x[1], x[2]);
            sensed = points.to_vec();
            let found = pipeline.process(points, &bodies).map_err(|e| e.to_string())?;
            pipeline.write_stages(n, &mut published).map_err(|e| e.to_string())?;
            publisher.publish(found as u64, &published).map_err(|e| e.to_string())?;
        }
        // Control reads the latest complete set, never waiting (the first frame is published
        // at step 0, so there always is one).
        if let Some(stamp) = subscriber.read(&mut obstacles).map_err(|e| e.to_string())? {
            used_count = (stamp.tag as usize).min(P::NOBS);
        }
        // Sequential: the reach starts once the base has stopped (moved less than 1 mm in a step).
        if !reaching && step > 10 && (x[0] - last_base.0).hypot(x[1] - last_base.1) < 1e-3 {
            reaching = true;
            hold = [x[0], x[1], x[2]];
            let e = (kin.end_effector)(&x);
            via = Some([e[0], e[1], config.target[2]]);
        }
        // Drive-then-reach's approach: the gripper first rises to the target's height where it
        // is, then moves across to the target (a straight line from the tucked arm would cut
        // through the table's edge); the via point is dropped once the gripper is within 3 cm
        // of its height.
        if let Some(v) = via {
            if ((kin.end_effector)(&x)[2] - v[2]).abs() < 0.03 {
                via = None;
            }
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
                via.unwrap_or(config.target)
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
        let plan = solver.solution().x.clone();
        crate::plant::step::<P>(&mut x, &solver.u0()[..nu], dt, config.substeps);
        solver.shift();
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
            .filter(|b| b.z0 < BASE_HEIGHT)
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
            spheres: centers.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect(),
            status: report.status,
            iterations: report.iterations,
            solve_time,
            plan,
            sensed,
            used: crate::scenario_run::used_points(&obstacles, used_count, n, 3),
        });
    }
    Ok(ReachRun { mode, dt, steps })
}

/// The keys of the reach scenario's `summary.json` that issue 11 names (besides `problem`,
/// `steps`, `newton_median`, `newton_max` and the drive-then-reach run's figures under
/// `sequential`).
pub const SUMMARY_KEYS: [&str; 10] = [
    "reach_time_s",
    "reach_time_sequential_s",
    "ee_error_final_m",
    "clearance_min_m",
    "clearance_per_body",
    "steps_inside_margin",
    "solve_time_median_s",
    "solve_time_p99_s",
    "solve_time_max_s",
    "statuses",
];

/// The figures of one mode's run.
#[derive(Debug, Clone, PartialEq)]
pub struct ModeFigures {
    /// [`ReachRun::reach_time`] at 2 cm (s).
    pub reach_time_s: Option<f64>,
    /// The grasp frame's final distance to the target (m).
    pub ee_error_final_m: f64,
    /// The smallest true clearance of any body (m).
    pub clearance_min_m: f64,
    /// Per body (the base, then the spheres): smallest true clearance (m) and its margin (m).
    pub per_body: Vec<(String, f64, f64)>,
    /// Steps at which some body's true clearance is below its margin.
    pub steps_inside_margin: usize,
    /// Solve time median, p99 (nearest rank), max (s).
    pub solve_time_s: [f64; 3],
    /// Newton steps median and max.
    pub newton: [usize; 2],
    /// How many solves ended with each status (by its `Debug` name).
    pub statuses: std::collections::BTreeMap<String, usize>,
}

impl ModeFigures {
    /// The figures of `run`; `margins` per body (the base's `d_safe - base_radius`, each
    /// sphere's margin).
    pub fn of(run: &ReachRun, margins: &[f64]) -> Self {
        let nb = margins.len();
        let mut per = vec![f64::INFINITY; nb];
        let mut inside = 0;
        for s in &run.steps {
            for (m, c) in per.iter_mut().zip(&s.clearance) {
                *m = m.min(*c);
            }
            inside += usize::from(s.clearance.iter().zip(margins).any(|(c, m)| c < m));
        }
        let mut times: Vec<f64> = run.steps.iter().map(|s| s.solve_time).collect();
        times.sort_by(f64::total_cmp);
        let mut its: Vec<usize> = run.steps.iter().map(|s| s.iterations).collect();
        its.sort_unstable();
        let mut statuses = std::collections::BTreeMap::new();
        for s in &run.steps {
            *statuses.entry(format!("{:?}", s.status)).or_insert(0) += 1;
        }
        let name = |b: usize| if b == 0 { "base".to_string() } else { format!("sphere {}", b - 1) };
        ModeFigures {
            reach_time_s: run.reach_time(0.02),
            ee_error_final_m: run.steps.last().map_or(f64::NAN, |s| s.ee_error),
            clearance_min_m: run.clearance_min(),
            per_body: (0..nb).map(|b| (name(b), per[b], margins[b])).collect(),
            steps_inside_margin: inside,
            solve_time_s: [
                crate::metrics::percentile(&times, 50.0),
                crate::metrics::percentile(&times, 99.0),
                times.last().copied().unwrap_or(f64::NAN),
            ],
            newton: [its.get(its.len() / 2).copied().unwrap_or(0), its.last().copied().unwrap_or(0)],
            statuses,
        }
    }

    fn to_json(&self) -> serde_json::Value {
        serde_json::json!({
            "reach_time_s": self.reach_time_s,
            "ee_error_final_m": self.ee_error_final_m,
            "clearance_min_m": self.clearance_min_m,
            "clearance_per_body": self.per_body.iter().map(|(n, c, m)| serde_json::json!({
                "body": n, "clearance_min_m": c, "margin_m": m,
            })).collect::<Vec<_>>(),
            "steps_inside_margin": self.steps_inside_margin,
            "solve_time_median_s": self.solve_time_s[0],
            "solve_time_p99_s": self.solve_time_s[1],
            "solve_time_max_s": self.solve_time_s[2],
            "newton_median": self.newton[0],
            "newton_max": self.newton[1],
            "statuses": self.statuses,
        })
    }
}

/// The reach scenario's `summary.json`: the whole-body run's figures at the top level (the keys
/// issue 11 names: `reach_time_s`, `ee_error_final_m`, `clearance_min_m`, `clearance_per_body`,
/// `steps_inside_margin`, the solve-time figures and the statuses), `reach_time_sequential_s`
/// beside them, and every figure of the drive-then-reach run under `sequential`.
#[derive(Debug, Clone, PartialEq)]
pub struct ReachSummary {
    /// Problem name.
    pub problem: String,
    /// Control steps per run.
    pub steps: usize,
    /// The whole-body run.
    pub whole_body: ModeFigures,
    /// The drive-then-reach run.
    pub sequential: ModeFigures,
    /// The solver's run-time choices (both runs').
    pub solver: crate::metrics::SolverChoices,
}

impl ReachSummary {
    /// The JSON document.
    pub fn to_json(&self) -> serde_json::Value {
        let mut v = self.whole_body.to_json();
        let m = v.as_object_mut().expect("an object");
        m.insert("problem".into(), self.problem.clone().into());
        m.insert("steps".into(), self.steps.into());
        m.insert("reach_time_sequential_s".into(), self.sequential.reach_time_s.into());
        m.insert("sequential".into(), self.sequential.to_json());
        m.insert("solver".into(), self.solver.to_json());
        v
    }

    /// Writes `summary.json` into `dir` (created if needed); returns its path.
    pub fn write_json(&self, dir: impl AsRef<std::path::Path>) -> std::io::Result<std::path::PathBuf> {
        crate::metrics::write_summary(dir.as_ref(), &self.to_json())
    }
}

impl std::fmt::Display for ReachSummary {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let t = |v: Option<f64>| v.map_or("not reached".to_string(), |t| format!("{t:.1} s"));
        let (a, b) = (&self.whole_body, &self.sequential);
        writeln!(f, "reach scenario, {} ({} steps per mode)", self.problem, self.steps)?;
        writeln!(f, "{:<30} {:>16} {:>16}", "", "whole-body", "drive-then-reach")?;
        writeln!(f, "{:<30} {:>16} {:>16}", "reached (2 cm, held)", t(a.reach_time_s), t(b.reach_time_s))?;
        writeln!(
            f,
            "{:<30} {:>16.4} {:>16.4}",
            "final EE error (m)", a.ee_error_final_m, b.ee_error_final_m
        )?;
        writeln!(
            f,
            "{:<30} {:>16.3} {:>16.3}",
            "min true clearance (m)", a.clearance_min_m, b.clearance_min_m
        )?;
        for ((n, ca, m), (_, cb, _)) in a.per_body.iter().zip(&b.per_body) {
            writeln!(f, "{:<30} {ca:>16.3} {cb:>16.3}", format!("  {n} (margin {m:.2})"))?;
        }
        writeln!(
            f,
            "{:<30} {:>16} {:>16}",
            "steps inside a margin", a.steps_inside_margin, b.steps_inside_margin
        )?;
        writeln!(
            f,
            "{:<30} {:>16} {:>16}",
            "solve median / max (ms)",
            format!("{:.2} / {:.2}", a.solve_time_s[0] * 1e3, a.solve_time_s[2] * 1e3),
            format!("{:.2} / {:.2}", b.solve_time_s[0] * 1e3, b.solve_time_s[2] * 1e3)
        )?;
        writeln!(
            f,
            "{:<30} {:>16} {:>16}",
            "Newton median / max",
            format!("{} / {}", a.newton[0], a.newton[1]),
            format!("{} / {}", b.newton[0], b.newton[1])
        )?;
        let st = |m: &std::collections::BTreeMap<String, usize>| {
            m.iter().map(|(k, v)| format!("{k} {v}")).collect::<Vec<_>>().join(", ")
        };
        write!(f, "{:<30} {:>16} {:>16}", "statuses", st(&a.statuses), st(&b.statuses))
    }
}

/// Both modes on the same robot, world and solver settings: the whole-body run first, then
/// drive-then-reach with the pre-grasp pose where the whole-body run's base ended (so that both
/// end in the same region of configurations), and their summary.
///
/// # Errors
/// As [`run_reach`].
pub fn compare<P: Ocp>(
    world: &World,
    kin: &Kinematics,
    config: &ReachConfig,
    settings: Settings,
) -> Result<(ReachRun, ReachRun, ReachSummary), String> {
    let wb = run_reach::<P>(world, kin, config, Mode::WholeBody, settings)?;
    let mut c = config.clone();
    if let Some(last) = wb.steps.last() {
        c.pregrasp = [last.x[0], last.x[1], last.x[2]];
    }
    let seq = run_reach::<P>(world, kin, &c, Mode::Sequential, settings)?;
    let margins: Vec<f64> =
        std::iter::once(kin.d_safe - kin.base_radius).chain(kin.radii.iter().map(|_| kin.margin)).collect();
    let summary = ReachSummary {
        problem: P::NAME.to_string(),
        steps: config.steps,
        whole_body: ModeFigures::of(&wb, &margins),
        sequential: ModeFigures::of(&seq, &margins),
        solver: crate::metrics::SolverChoices::of_settings(&settings, config.slot_order, false),
    };
    Ok((wb, seq, summary))
}

impl ReachConfig {
    /// The default scenario for TIAGo's whole-body spec (`tiago_wb.yaml`): 150 steps (15 s),
    /// the target 2.3 m ahead and 0.75 m to the left, 0.9 m up, gripper down; the base path
    /// along +x to 2.0 m at 0.3 m/s; the depth camera at 5 Hz; the plant with 4 RK4 substeps.
    pub fn tiago() -> Self {
        ReachConfig {
            steps: 150,
            target: [2.3, 0.75, 0.9],
            quaternion: [0.0, 1.0, 0.0, 0.0],
            home: vec![0.15, 0.2, -1.0, -0.2, 1.9, -1.57, 1.2, 0.0],
            base_stop: 2.0,
            base_speed: 0.3,
            pregrasp: [2.0, 0.0, 0.0],
            camera: CameraConfig::default(),
            perception_every: 2,
            voxel_size: 0.2,
            seed: 1,
            substeps: 4,
            slot_order: SlotOrder::default(),
            tuning: Vec::new(),
        }
    }
}

/// The [`Kinematics`] of a generated whole-body module (its `fk` and `NX`), with the base's
/// `d_safe` and true radius:
/// `mpc_sim::kinematics!(mpc_generated::tiago_wb, d_safe: 0.35, base_radius: 0.27)`.
#[macro_export]
macro_rules! kinematics {
    ($($m:ident)::+, d_safe: $d:expr, base_radius: $r:expr) => {{
        use $($m)::+ as m;
        fn end_effector(x: &[f64]) -> [f64; 7] {
            let mut s = [0.0; m::NX];
            s.copy_from_slice(&x[..m::NX]);
            m::fk::end_effector(&s)
        }
        fn sphere_centers(x: &[f64], c: &mut [f64]) {
            let mut s = [0.0; m::NX];
            s.copy_from_slice(&x[..m::NX]);
            let mut out = [0.0; 3 * m::fk::NSPHERE];
            m::fk::sphere_centers(&s, &mut out);
            c[..out.len()].copy_from_slice(&out);
        }
        $crate::reach::Kinematics {
            end_effector,
            sphere_centers,
            radii: &m::fk::SPHERE_RADII,
            margin: m::fk::SPHERE_MARGIN,
            d_safe: $d,
            base_radius: $r,
        }
    }};
}
