//! The CBF deadlock and its remedies, measured: a closed loop of a mobile base against one known
//! obstacle (a box), with a reference that runs straight through it or around it by a via point.
//!
//! The discrete-time CBF `h(x_{k+1}) >= (1 - gamma) h(x_k)` lets the clearance shrink by at most
//! a fraction per step but never says which way to go round; the tracking cost's gradient points
//! straight through the obstacle. A differential base, which cannot move sideways without first
//! turning away from its reference heading, stops where the two balance and stays there, every
//! solve converging (`sim/tests/deadlock.rs`). A reference with a via point beside the obstacle,
//! and an omnidirectional base, get past (`sim/tests/deadlock.rs`, `tests/tests/deadlock.rs`).
//!
//! Unlike [`run`](crate::run), perception is exact here (the `NOBS` points of the box's outline
//! nearest to the base, every step, the same on every stage) and the loop takes either base:
//! `[x, y, theta, joints]` with controls `[v, omega, ...]` (differential) or `[vx, vy, omega, ...]`
//! (omnidirectional). The plant integrates the base with RK4 substeps. Runs are deterministic.

use mpc_runtime::solver::{Params, Settings, ShiftPolicy, Solver, Status, WarmStart, WarmStep};
use mpc_runtime::Ocp;

use crate::run::SimError;
use crate::world::Aabb;

/// The reference the base is given.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Route {
    /// The straight line from the start to the goal, heading along it.
    Straight,
    /// Start → this via point → goal; with [`DetourConfig::heading_aware`] the reference heading
    /// follows the path's direction.
    Via([f64; 2]),
}

/// One detour scenario.
#[derive(Debug, Clone, PartialEq)]
pub struct DetourConfig {
    /// Start position (m); the start heading is 0.
    pub start: [f64; 2],
    /// Goal position (m).
    pub goal: [f64; 2],
    /// The reference path.
    pub route: Route,
    /// Whether the reference heading turns along the path (`true`) or stays 0 (`false`, what an
    /// omnidirectional base can be given).
    pub heading_aware: bool,
    /// The obstacle, on the floor.
    pub obstacle: Aabb,
    /// Spacing (m) of the points sampled on the obstacle's outline, of which the `NOBS` nearest
    /// to the base are the solver's obstacle points.
    pub spacing: f64,
    /// The reference moves along the path with a minimum-jerk profile over this time (s), then
    /// holds the goal.
    pub motion_time: f64,
    /// Simulated time (s).
    pub duration: f64,
    /// RK4 substeps of the plant per control step.
    pub substeps: usize,
    /// How the warm start is shifted between cycles (the runtime's default, `HoldTail`; see
    /// [`ShiftPolicy`]).
    pub shift: ShiftPolicy,
    /// The warm-started solves' line-search start (the runtime's default, `PerComponent`; see
    /// [`WarmStep`]).
    pub warm_step: WarmStep,
}

impl Default for DetourConfig {
    /// A post 0.2 m square, its centre 0.1 m to the left of the straight 6 m path from (0, 0) to
    /// (6, 0), the reference taking 10 s, 20 s simulated.
    fn default() -> Self {
        DetourConfig {
            start: [0.0, 0.0],
            goal: [6.0, 0.0],
            route: Route::Straight,
            heading_aware: true,
            obstacle: Aabb::floor(2.9, 3.1, 0.0, 0.2),
            spacing: 0.05,
            motion_time: 10.0,
            duration: 20.0,
            substeps: 10,
            shift: ShiftPolicy::default(),
            warm_step: WarmStep::default(),
        }
    }
}

/// One control step of a detour run.
#[derive(Debug, Clone, PartialEq)]
pub struct DetourStep {
    /// Simulated time (s).
    pub t: f64,
    /// True state before the step's control is applied.
    pub x: Vec<f64>,
    /// The reference's base position at this step (stage 0).
    pub xref: [f64; 2],
    /// Solver status.
    pub status: Status,
    /// Newton steps.
    pub iterations: usize,
    /// True distance from the base centre to the obstacle (m).
    pub clearance: f64,
    /// The command applied over the step: the solver's `U[0]` within its box bounds.
    pub u: Vec<f64>,
}

/// A finished detour run.
#[derive(Debug, Clone)]
pub struct DetourRun {
    /// The problem's name.
    pub problem: &'static str,
    /// The scenario.
    pub config: DetourConfig,
    /// Per-step records.
    pub steps: Vec<DetourStep>,
}

impl DetourRun {
    /// Distance (m) from the final base position to the goal.
    pub fn final_goal_distance(&self) -> f64 {
        let x = &self.steps.last().expect("a run has steps").x;
        (x[0] - self.config.goal[0]).hypot(x[1] - self.config.goal[1])
    }

    /// The smallest true clearance of the base centre over the run (m).
    pub fn min_clearance(&self) -> f64 {
        self.steps.iter().map(|s| s.clearance).fold(f64::INFINITY, f64::min)
    }

    /// How far (m) the base moved over the last `seconds` of the run.
    pub fn motion_over_last(&self, seconds: f64, dt: f64) -> f64 {
        let k = ((seconds / dt).round() as usize).min(self.steps.len() - 1);
        let (a, b) = (&self.steps[self.steps.len() - 1 - k].x, &self.steps.last().expect("steps").x);
        (a[0] - b[0]).hypot(a[1] - b[1])
    }

    /// Whether the base got past the obstacle: its x beyond the obstacle's far side.
    pub fn passed(&self) -> bool {
        self.steps.iter().any(|s| s.x[0] > self.config.obstacle.x1)
    }

    /// How many solves ended with each status (`Converged`, ...), as `Debug` names.
    pub fn statuses(&self) -> std::collections::BTreeMap<String, usize> {
        let mut m = std::collections::BTreeMap::new();
        for s in &self.steps {
            *m.entry(format!("{:?}", s.status)).or_insert(0) += 1;
        }
        m
    }
}

fn min_jerk(s: f64) -> f64 {
    let s = s.clamp(0.0, 1.0);
    s * s * s * (10.0 - 15.0 * s + 6.0 * s * s)
}

/// The path's vertices.
fn vertices(config: &DetourConfig) -> Vec<[f64; 2]> {
    match config.route {
        Route::Straight => vec![config.start, config.goal],
        Route::Via(v) => vec![config.start, v, config.goal],
    }
}

/// The point at arc length `s` along the polyline, and the direction of its segment.
fn along(vertices: &[[f64; 2]], s: f64) -> ([f64; 2], f64) {
    let mut left = s.max(0.0);
    let segments = vertices.len() - 1;
    for i in 0..segments {
        let (a, b) = (vertices[i], vertices[i + 1]);
        let len = (b[0] - a[0]).hypot(b[1] - a[1]);
        let heading = (b[1] - a[1]).atan2(b[0] - a[0]);
        if left <= len || i + 1 == segments {
            let f = if len > 0.0 { (left / len).min(1.0) } else { 0.0 };
            return ([a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1])], heading);
        }
        left -= len;
    }
    (vertices[0], 0.0)
}

fn length(vertices: &[[f64; 2]]) -> f64 {
    vertices.windows(2).map(|w| (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1])).sum()
}

/// Points on the obstacle's outline, `spacing` apart along each edge.
fn outline(b: &Aabb, spacing: f64) -> Vec<[f64; 2]> {
    let mut out = Vec::new();
    for e in b.edges() {
        let len = (e.x1 - e.x0).hypot(e.y1 - e.y0);
        let n = ((len / spacing).ceil() as usize).max(1);
        for i in 0..n {
            let f = i as f64 / n as f64;
            out.push([e.x0 + f * (e.x1 - e.x0), e.y0 + f * (e.y1 - e.y0)]);
        }
    }
    out
}

/// Runs the detour scenario with problem `P`: a moving base (`x, y, theta` first), 2-D obstacle
/// points, no end-effector task.
///
/// # Errors
/// A problem of another layout, or a bad configuration.
pub fn run<P: Ocp>(config: &DetourConfig) -> Result<DetourRun, SimError> {
    let (n, nx, nu, k) = (P::N, P::NX, P::NU, P::NOBS);
    if P::STATE_NAMES.get(..3) != Some(&["x", "y", "theta"][..]) || P::OBS_DIM != 2 || P::NT != 0 || k == 0 {
        return Err(SimError(format!(
            "`{}`: the detour needs a moving base, 2-D obstacle points and no end-effector task",
            P::NAME
        )));
    }
    let omni = match P::CONTROL_NAMES.get(..2) {
        Some(["v", "omega"]) => false,
        Some(["vx", "vy"]) => true,
        _ => return Err(SimError(format!("`{}`: unknown base controls {:?}", P::NAME, P::CONTROL_NAMES))),
    };
    let nbase = if omni { 3 } else { 2 };
    if nu != nx - 3 + nbase || !(config.duration > 0.0 && config.motion_time > 0.0 && config.spacing > 0.0) {
        return Err(SimError("bad layout or configuration".into()));
    }
    let mut settings = Settings::for_problem::<P>();
    settings.time_limit = f64::INFINITY;
    settings.shift = config.shift;
    settings.warm_step = config.warm_step;
    let mut solver = Solver::<P>::new(settings).map_err(|e| SimError(e.to_string()))?;

    // Joints: held at the middle of their bounds (0 when unbounded).
    let joint_ref: Vec<f64> = (3..nx)
        .map(|i| {
            let (l, h) = (P::W_LOWER[i], P::W_UPPER[i]);
            if l.is_finite() && h.is_finite() {
                0.5 * (l + h)
            } else {
                0.0
            }
        })
        .collect();
    let path = vertices(config);
    let total = length(&path);
    let reference = |t: f64, row: &mut [f64]| {
        let (p, heading) = along(&path, total * min_jerk(t / config.motion_time));
        row[0] = p[0];
        row[1] = p[1];
        row[2] = if config.heading_aware { heading } else { 0.0 };
        row[3..].copy_from_slice(&joint_ref);
    };

    let points = outline(&config.obstacle, config.spacing);
    let mut x = vec![0.0; nx];
    reference(0.0, &mut x);
    x[0] = config.start[0];
    x[1] = config.start[1];
    let mut xref = vec![0.0; (n + 1) * nx];
    let mut obstacles = vec![0.0; k * (n + 1) * 2];
    let mut nearest: Vec<[f64; 2]> = Vec::with_capacity(points.len());
    let steps = (config.duration / P::DT).round() as usize;
    let mut out = Vec::with_capacity(steps);
    for step in 0..steps {
        let t = step as f64 * P::DT;
        for (i, row) in xref.chunks_mut(nx).enumerate() {
            reference(t + i as f64 * P::DT, row);
        }
        // Exact perception: the K outline points nearest to the base, on every stage.
        nearest.clear();
        nearest.extend_from_slice(&points);
        let d2 = |p: &[f64; 2]| (p[0] - x[0]).powi(2) + (p[1] - x[1]).powi(2);
        nearest.sort_by(|a, b| d2(a).total_cmp(&d2(b)));
        for j in 0..k {
            let p = nearest[j.min(nearest.len() - 1)];
            for s in 0..=n {
                let at = (j * (n + 1) + s) * 2;
                obstacles[at] = p[0];
                obstacles[at + 1] = p[1];
            }
        }
        let params = Params { x0: &x, xref: &xref, obstacles: &obstacles, targets: &[] };
        let warm = if step == 0 { WarmStart::Cold } else { WarmStart::Previous };
        let report = solver.solve(&params, warm);
        let u: Vec<f64> =
            (0..nu).map(|j| solver.u0()[j].clamp(P::W_LOWER[nx + j], P::W_UPPER[nx + j])).collect();
        out.push(DetourStep {
            t,
            x: x.clone(),
            xref: [xref[0], xref[1]],
            status: report.status,
            iterations: report.iterations,
            clearance: config.obstacle.distance(x[0], x[1]),
            u: u.clone(),
        });
        crate::plant::base_rk4(&mut x, P::DT, config.substeps, |th: f64| {
            if omni {
                let (s, c) = th.sin_cos();
                [c * u[0] - s * u[1], s * u[0] + c * u[1], u[2]]
            } else {
                [u[0] * th.cos(), u[0] * th.sin(), u[1]]
            }
        });
        for j in 3..nx {
            x[j] += P::DT * u[j - 3 + nbase];
        }
        solver.shift();
    }
    Ok(DetourRun { problem: P::NAME, config: config.clone(), steps: out })
}

/// One line per second of a run: time, base pose, reference position, clearance, status.
pub fn trace(run: &DetourRun, dt: f64) -> String {
    let every = (1.0 / dt).round().max(1.0) as usize;
    run.steps
        .iter()
        .enumerate()
        .filter(|(i, _)| i % every == 0)
        .map(|(_, s)| {
            format!(
                "t {:5.1}  x {:6.3}  y {:6.3}  theta {:6.3}  ref ({:5.2}, {:5.2})  clearance {:.3}  {:?} {}\n",
                s.t, s.x[0], s.x[1], s.x[2], s.xref[0], s.xref[1], s.clearance, s.status, s.iterations
            )
        })
        .collect()
}
