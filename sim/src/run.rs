//! The closed loop: perception at 5 Hz beside control at 10 Hz, in simulated time.
//!
//! Every control step `k` (time `k dt`):
//! 1. every [`SimConfig::perception_every`] steps (2: 5 Hz at dt = 0.1 s), the LIDAR scans the
//!    world from the true pose, the scan goes through the [`ObstaclePipeline`] (voxels,
//!    centroids, the `K` nearest, padding) into the solver's obstacle layout, and is published
//!    on the [`exchange`](mpc_runtime::exchange) channel;
//! 2. control reads the latest complete set from the channel (never waiting), builds the
//!    reference for stages `0..=N` from the [`Plan`], solves from the true state (warm-started
//!    from the shifted previous solution), applies `u_0` to the RK4 plant, and shifts.
//!
//! The solver's wall-clock limit is disabled by default ([`SimConfig::time_limit`] = `None`), so
//! a run depends only on its inputs and seed: two runs give identical logs (except the measured
//! solve times).

use mpc_runtime::exchange::{channel, Stamp};
use mpc_runtime::perception::{ObstaclePipeline, Pose, SlotOrder};
use mpc_runtime::solver::{
    MuStrategy, Params, Report, Settings, ShiftPolicy, Solver, Status, WarmStart, WarmStep,
};
use mpc_runtime::Ocp;

use crate::lidar::{Lidar, LidarConfig};
use crate::plan::Plan;
use crate::plant;
use crate::world::World;

/// Simulation settings.
#[derive(Debug, Clone, PartialEq)]
pub struct SimConfig {
    /// The spec's d_safe (m), for the metrics (the problem has it compiled in).
    pub d_safe: f64,
    /// The spec's voxel size (m) of the obstacle pipeline.
    pub voxel_size: f64,
    /// Simulated duration (s).
    pub duration: f64,
    /// The whole-body plan.
    pub plan: Plan,
    /// The LIDAR.
    pub lidar: LidarConfig,
    /// Seed of the LIDAR noise.
    pub seed: u64,
    /// RK4 substeps of the plant per control step.
    pub substeps: usize,
    /// Control steps between two scans (2: perception at 5 Hz beside control at 10 Hz).
    pub perception_every: usize,
    /// Wall-clock limit of one solve (s), or `None` to disable it (deterministic runs).
    pub time_limit: Option<f64>,
    /// Goal: base position error (m) to the final plan pose.
    pub goal_base_tolerance: f64,
    /// Goal: largest joint error (rad, m for the torso) to the final plan pose.
    pub goal_joint_tolerance: f64,
    /// "Away from the boxes": steps whose planned base position is farther than this (m) from
    /// every box, for the mean base tracking error.
    pub away_distance: f64,
    /// Initial state; `None` starts on the plan at t = 0.
    pub x0: Option<Vec<f64>>,
    /// Real-time iterations instead of converged solves after the first step: every cycle
    /// [`Solver::rti_prepare`] at the predicted state (the shifted warm start's `x_0`), then
    /// [`Solver::rti_feedback`] with the measured one.
    pub rti: bool,
    /// The solver's barrier strategy (the runtime's default: `Monotone`).
    pub mu_strategy: MuStrategy,
    /// The barrier strategy of the loop's cold first solve (`None`, the runtime's default:
    /// `mu_strategy`; see [`Settings::cold_mu_strategy`]).
    pub cold_mu_strategy: Option<MuStrategy>,
    /// How the warm start is shifted between cycles (the runtime's default: `HoldTail`).
    pub shift: ShiftPolicy,
    /// The obstacle pipeline's slot order (the pipeline's default, `Stable`: the same obstacle
    /// set as the seed's `NearestFirst` and so the same problem, and a better warm start; see
    /// [`SlotOrder`]).
    pub slot_order: SlotOrder,
    /// How a warm-started solve's line search starts when the fraction to the boundary cuts
    /// the step (the runtime's default: `PerComponent`; see [`WarmStep`]).
    pub warm_step: WarmStep,
    /// Run-time values of the spec set before the first solve ([`set_tuning`]).
    pub tuning: Vec<(String, f64)>,
}

impl Default for SimConfig {
    /// The seed's demo: d_safe 0.45 m, voxels 0.2 m, 16 s (the 12 s plan and 4 s of holding).
    fn default() -> Self {
        SimConfig {
            d_safe: 0.45,
            voxel_size: 0.2,
            duration: 16.0,
            plan: Plan::default(),
            lidar: LidarConfig::default(),
            seed: 0,
            substeps: 10,
            perception_every: 2,
            time_limit: None,
            goal_base_tolerance: 0.05,
            goal_joint_tolerance: 0.05,
            away_distance: 1.0,
            x0: None,
            rti: false,
            mu_strategy: MuStrategy::Monotone,
            cold_mu_strategy: None,
            shift: ShiftPolicy::default(),
            slot_order: SlotOrder::default(),
            warm_step: WarmStep::default(),
            tuning: Vec::new(),
        }
    }
}

/// Sets each `(name, value)` of `tuning` on `solver` (`Solver::set_tuning`).
///
/// # Errors
/// The first name the problem lacks or value out of its range, named.
pub fn set_tuning<P: Ocp>(solver: &mut Solver<P>, tuning: &[(String, f64)]) -> Result<(), String> {
    for (name, value) in tuning {
        solver.set_tuning(name, *value).map_err(|e| format!("`--set {name}={value}`: {e}"))?;
    }
    Ok(())
}

/// One control step's record.
#[derive(Debug, Clone, PartialEq)]
pub struct StepLog {
    /// Simulated time (s).
    pub t: f64,
    /// True state at the step (before applying `u`).
    pub x: Vec<f64>,
    /// Reference (stage 0) at the step.
    pub xref: Vec<f64>,
    /// Applied control (the solver's `u_0`, before the actuators' clamping).
    pub u: Vec<f64>,
    /// Measured solve time (s, wall clock); in RTI mode, preparation plus feedback.
    pub solve_time: f64,
    /// Time from the measured state to the command (s): the solve time, or in RTI mode the
    /// feedback phase alone.
    pub feedback_time: f64,
    /// Solver iterations.
    pub iterations: usize,
    /// Solver status.
    pub status: Status,
    /// True clearance from the robot centre to the real geometry (walls and boxes) (m).
    pub clearance: f64,
    /// True clearance to the boxes only (m).
    pub box_clearance: f64,
    /// The real (not padding) obstacle centroids used by this solve.
    pub centroids: Vec<[f64; 2]>,
    /// Sequence number of the obstacle set used (0 for none yet).
    pub obstacle_seq: u64,
    /// The solve's plan: states `(N + 1) x NX`, stage 0 first.
    pub plan: Vec<f64>,
    /// The LIDAR's points of this step's scan (map frame, at the scan's height; empty between
    /// scans).
    pub sensed: Vec<[f64; 3]>,
}

/// A finished run.
#[derive(Debug, Clone)]
pub struct Run {
    /// The problem's name.
    pub problem: &'static str,
    /// Control period (s).
    pub dt: f64,
    /// State names.
    pub state_names: Vec<&'static str>,
    /// The settings used.
    pub config: SimConfig,
    /// The world.
    pub world: World,
    /// Per-step records.
    pub steps: Vec<StepLog>,
}

/// Why a simulation could not run.
#[derive(Debug, Clone, PartialEq)]
pub struct SimError(pub String);

impl std::fmt::Display for SimError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "simulate: {}", self.0)
    }
}

impl std::error::Error for SimError {}

/// At most this many control steps in a run (the log of one step is about 1 KB).
pub const MAX_STEPS: usize = 100_000;

/// The control steps of `duration` seconds at period `dt`: from 1 to [`MAX_STEPS`].
///
/// # Errors
/// A duration that is not finite, or rounds to no step or to more than [`MAX_STEPS`].
pub fn steps_of(duration: f64, dt: f64) -> Result<usize, SimError> {
    let steps = (duration / dt).round();
    if steps.is_finite() && (1.0..=MAX_STEPS as f64).contains(&steps) {
        Ok(steps as usize)
    } else {
        Err(SimError(format!(
            "the duration {duration} s is {steps} steps of {dt} s: it must be 1 to {MAX_STEPS} steps"
        )))
    }
}

/// What decides whether the demo's closed loop can run a problem (see [`demo_layout`]); the
/// command-line tool fills it from the validated spec, before it builds a solver for it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Layout {
    /// States `[x, y, theta, joints...]` and controls `[v, omega, joint velocities...]`.
    pub differential: bool,
    /// Obstacle points per stage.
    pub obstacles: usize,
    /// Coordinates per obstacle point.
    pub obstacle_dim: usize,
    /// Whether the problem has an end-effector task.
    pub end_effector: bool,
}

impl Layout {
    /// The layout of `P`.
    pub fn of<P: Ocp>() -> Self {
        Layout {
            differential: P::NX >= 3
                && P::NU + 1 == P::NX
                && P::STATE_NAMES.get(..3) == Some(&["x", "y", "theta"][..]),
            obstacles: P::NOBS,
            obstacle_dim: P::OBS_DIM,
            end_effector: P::NT != 0,
        }
    }

    /// `Ok` when the demo's loop can run a problem of this layout named `name`.
    ///
    /// # Errors
    /// A [`SimError`] naming the problem, what it has, what the loop needs, and what runs it
    /// instead.
    pub fn check(&self, name: &str) -> Result<(), SimError> {
        if !self.differential {
            return Err(SimError(format!(
                "`{name}` does not have the differential-base layout [x, y, theta, joints] / [v, omega, joint velocities]"
            )));
        }
        if self.obstacles == 0 {
            return Err(SimError(format!("`{name}` has no obstacles")));
        }
        if self.obstacle_dim != 2 || self.end_effector {
            let mut has = Vec::new();
            if self.obstacle_dim != 2 {
                has.push(format!("{}-D obstacle points", self.obstacle_dim));
            }
            if self.end_effector {
                has.push("an end-effector task".to_string());
            }
            return Err(SimError(format!(
                "`{name}` has {}: the demo's loop feeds it 2-D LIDAR centroids and no end-effector target \
                 (a spec with `obstacles.dimension: 2` and no `end_effector`); hint: give it a scenario of \
                 your own, `mpc simulate --spec SPEC --scenario FILE.yaml` (any base, 3-D points, \
                 targets: docs/scenarios.md), or `mpc bench --spec` for its model loop; `mpc \
                 simulate --scenario reach` is TIAGo's whole-body loop",
                has.join(" and ")
            )));
        }
        Ok(())
    }
}

/// Whether the demo's closed loop can run `P`, and if not, why: the differential-base layout
/// (states `[x, y, theta, joints...]`, controls `[v, omega, joint velocities...]`,
/// `NU = NX - 1`), obstacle points in 2-D (the LIDAR's centroids) and no end-effector task
/// (the plan gives no target). A spec with 3-D obstacle points or an end-effector task would
/// get parameters of the wrong length, and every solve would return `InvalidInput`.
///
/// # Errors
/// As [`Layout::check`].
pub fn demo_layout<P: Ocp>() -> Result<(), SimError> {
    Layout::of::<P>().check(P::NAME)
}

/// Runs the closed loop of problem `P` in `world`.
///
/// `P` must fit the demo's loop (see [`demo_layout`]).
pub fn simulate<P: Ocp>(world: &World, config: &SimConfig) -> Result<Run, SimError> {
    simulate_observed::<P, _>(world, config, |_, _, _| {})
}

/// [`simulate`], calling `observe(step, params, report)` after every solve with the exact
/// parameters the solver was given, so another solver can solve the same instance (the
/// comparison benchmark does).
///
/// # Errors
/// As [`simulate`].
pub fn simulate_observed<P: Ocp, F: FnMut(usize, &Params<'_>, &Report)>(
    world: &World,
    config: &SimConfig,
    mut observe: F,
) -> Result<Run, SimError> {
    let (n, nx, k) = (P::N, P::NX, P::NOBS);
    demo_layout::<P>()?;
    if !(config.duration.is_finite() && config.duration > 0.0) || config.perception_every == 0 {
        return Err(SimError("duration must be positive and perception_every at least 1".into()));
    }
    let mut settings = Settings::for_problem::<P>();
    settings.time_limit = config.time_limit.unwrap_or(f64::INFINITY);
    settings.mu_strategy = config.mu_strategy;
    settings.cold_mu_strategy = config.cold_mu_strategy;
    settings.shift = config.shift;
    settings.warm_step = config.warm_step;
    let mut solver = Solver::<P>::new(settings).map_err(|e| SimError(e.to_string()))?;
    set_tuning(&mut solver, &config.tuning).map_err(SimError)?;
    let mut pipeline = ObstaclePipeline::new(config.voxel_size, k).map_err(|e| SimError(e.to_string()))?;
    pipeline.set_slot_order(config.slot_order);
    let mut lidar = Lidar::new(config.lidar, config.seed);
    if lidar.beams() > pipeline.capacity() {
        return Err(SimError(format!(
            "the LIDAR has {} beams, more than {}",
            lidar.beams(),
            pipeline.capacity()
        )));
    }
    let len = k * (n + 1) * 2;
    let (mut publisher, mut subscriber) = channel(len);
    let mut published = vec![0.0; len];
    let mut obstacles = vec![0.0; len];
    let mut xref = vec![0.0; (n + 1) * nx];

    let mut x = vec![0.0; nx];
    let mut predicted = vec![0.0; nx];
    match &config.x0 {
        Some(x0) if x0.len() == nx => x.copy_from_slice(x0),
        Some(x0) => return Err(SimError(format!("x0 has {} values, expected {nx}", x0.len()))),
        None => config.plan.state(0.0, &mut x),
    }
    let steps = steps_of(config.duration, P::DT)?;
    let mut logs = Vec::with_capacity(steps);
    let mut stamp = Stamp { seq: 0, tag: 0 };
    for step in 0..steps {
        let t = step as f64 * P::DT;
        let mut sensed = Vec::new();
        if step % config.perception_every == 0 {
            let pose = Pose { x: x[0], y: x[1], theta: x[2] };
            let scan = lidar.scan(world, x[0], x[1], x[2]);
            sensed = crate::lidar::scan_points(&scan, [x[0], x[1], x[2]], config.lidar.height);
            let found = pipeline.process(&scan, pose).map_err(|e| SimError(e.to_string()))?;
            pipeline.write_stages(n, &mut published).map_err(|e| SimError(e.to_string()))?;
            publisher.publish(found as u64, &published).map_err(|e| SimError(e.to_string()))?;
        }
        if let Some(s) = subscriber.read(&mut obstacles).map_err(|e| SimError(e.to_string()))? {
            stamp = s;
        }
        config.plan.reference(t, P::DT, nx, &mut xref);
        let warm = if step == 0 { WarmStart::Cold } else { WarmStart::Previous };
        let params = Params { x0: &x, xref: &xref, obstacles: &obstacles, targets: &[] };
        let (report, feedback_time) = match solver.warm_start_stage(0) {
            Some(w) if config.rti && step > 0 => {
                predicted.copy_from_slice(&w[..nx]);
                let predicted_params = Params { x0: &predicted, ..params };
                let prep = solver.rti_prepare(&predicted_params, WarmStart::Previous);
                let fb = solver.rti_feedback(&x);
                if fb.status == Status::RealTimeIteration {
                    (Report { solve_time: prep.solve_time + fb.solve_time, ..fb }, fb.solve_time)
                } else {
                    // A poor or failed real-time iteration falls back to a converged solve in
                    // the same cycle, from the step it took (cold after a numerical error).
                    let r = solver.solve(&params, WarmStart::Previous);
                    let total = prep.solve_time + fb.solve_time + r.solve_time;
                    (Report { solve_time: total, ..r }, fb.solve_time + r.solve_time)
                }
            }
            _ => {
                let r = solver.solve(&params, warm);
                (r, r.solve_time)
            }
        };
        observe(step, &params, &report);
        let u = solver.u0().to_vec();
        let centroids = (0..stamp.tag as usize)
            .map(|j| [obstacles[j * (n + 1) * 2], obstacles[j * (n + 1) * 2 + 1]])
            .collect();
        logs.push(StepLog {
            t,
            x: x.clone(),
            xref: xref[..nx].to_vec(),
            u: u.clone(),
            solve_time: report.solve_time,
            feedback_time,
            iterations: report.iterations,
            status: report.status,
            clearance: world.clearance(x[0], x[1]),
            box_clearance: world.box_clearance(x[0], x[1]),
            centroids,
            obstacle_seq: stamp.seq,
            plan: solver.solution().x.clone(),
            sensed,
        });
        plant::step::<P>(&mut x, &u, P::DT, config.substeps);
        solver.shift();
    }
    Ok(Run {
        problem: P::NAME,
        dt: P::DT,
        state_names: P::STATE_NAMES.to_vec(),
        config: config.clone(),
        world: world.clone(),
        steps: logs,
    })
}
