//! The figures of a run and the `summary.json` writer.

use std::collections::BTreeMap;
use std::path::Path;

use mpc_runtime::math::wrap_angle;
use mpc_runtime::perception::SlotOrder;
use mpc_runtime::solver::{MuStrategy, Settings, ShiftPolicy, WarmStep};

use crate::run::{Run, SimConfig};

/// The figures of a run (see each field for its definition).
#[derive(Debug, Clone, PartialEq)]
pub struct Summary {
    /// Problem name.
    pub problem: String,
    /// Control steps.
    pub steps: usize,
    /// Median solve time (s).
    pub solve_time_median_s: f64,
    /// 99th percentile (nearest rank) of the solve time (s).
    pub solve_time_p99_s: f64,
    /// Largest solve time (s).
    pub solve_time_max_s: f64,
    /// Mean solver iterations.
    pub iterations_mean: f64,
    /// The most solver iterations of a step.
    pub iterations_max: usize,
    /// The most solver iterations of a step after the first (the warm-started solves; in
    /// real-time-iteration mode, the converged fallbacks), 0 for a one-step run.
    pub iterations_max_warm: usize,
    /// The solver's run-time choices, as the command line names them (see [`SolverChoices`]).
    pub solver: SolverChoices,
    /// How many solves ended with each status (by its `Debug` name).
    pub statuses: BTreeMap<String, usize>,
    /// RMS over the steps of the base position error `||(x, y) - (x, y)_ref||` (m).
    pub rms_base_position_m: f64,
    /// RMS of the wrapped heading error (rad).
    pub rms_heading_rad: f64,
    /// RMS of the torso error (state 3) (m).
    pub rms_torso_m: f64,
    /// RMS over the steps and the arm joints (states 4..) of the joint error (rad).
    pub rms_arm_rad: f64,
    /// Smallest true clearance from the robot centre to the world geometry (m).
    pub clearance_min_m: f64,
    /// Smallest true clearance to the boxes (m).
    pub box_clearance_min_m: f64,
    /// The spec's d_safe (m).
    pub d_safe_m: f64,
    /// Steps whose true clearance is below d_safe.
    pub steps_inside_d_safe: usize,
    /// The first time from which the robot stays at the goal to the end of the run: base
    /// position within `goal_base_tolerance` and every joint within `goal_joint_tolerance` of
    /// the plan's final pose. `None` when it is not at the goal at the end.
    pub goal_time_s: Option<f64>,
    /// End of the plan's motion (s).
    pub plan_end_s: f64,
    /// Mean base position error (m) over the steps whose planned position is farther than
    /// `away_distance` from every box.
    pub mean_base_error_away_m: f64,
    /// Mean base position error (m) over all steps.
    pub mean_base_error_m: f64,
    /// Largest base position error (m).
    pub max_base_error_m: f64,
}

/// The solver's run-time choices of a run, by the names of `mpc simulate`'s flags' values
/// (`--mu-strategy` is `solve`'s; here the loop's).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SolverChoices {
    /// Barrier strategy of the warm-started solves: `monotone` or `adaptive`.
    pub mu_strategy: &'static str,
    /// Barrier strategy of the cold first solve (`--cold-mu-strategy`).
    pub cold_mu_strategy: &'static str,
    /// Warm-start shift (`--shift`): `classic` or `hold-tail`.
    pub shift: &'static str,
    /// Obstacle slot order (`--slot-order`): `nearest-first` or `stable`.
    pub slot_order: &'static str,
    /// Warm line-search start (`--warm-step`): `uniform` or `per-component`.
    pub warm_step: &'static str,
    /// Real-time iterations after the first step.
    pub rti: bool,
}

impl SolverChoices {
    /// The choices of a simulation with `config`.
    pub fn of(config: &SimConfig) -> SolverChoices {
        let c = config;
        SolverChoices::new(c.mu_strategy, c.cold_mu_strategy, c.shift, c.slot_order, c.warm_step, c.rti)
    }

    /// The choices of a loop whose solver has `settings` and whose obstacle pipeline
    /// `slot_order`.
    pub fn of_settings(settings: &Settings, slot_order: SlotOrder, rti: bool) -> SolverChoices {
        let s = settings;
        SolverChoices::new(s.mu_strategy, s.cold_mu_strategy, s.shift, slot_order, s.warm_step, rti)
    }

    fn new(
        mu_strategy: MuStrategy,
        cold_mu_strategy: Option<MuStrategy>,
        shift: ShiftPolicy,
        slot_order: SlotOrder,
        warm_step: WarmStep,
        rti: bool,
    ) -> SolverChoices {
        let mu = |m: MuStrategy| match m {
            MuStrategy::Monotone => "monotone",
            MuStrategy::Adaptive => "adaptive",
        };
        SolverChoices {
            mu_strategy: mu(mu_strategy),
            cold_mu_strategy: mu(cold_mu_strategy.unwrap_or(mu_strategy)),
            shift: match shift {
                ShiftPolicy::Classic => "classic",
                ShiftPolicy::HoldTail => "hold-tail",
            },
            slot_order: match slot_order {
                SlotOrder::NearestFirst => "nearest-first",
                SlotOrder::Stable => "stable",
            },
            warm_step: match warm_step {
                WarmStep::Uniform => "uniform",
                WarmStep::PerComponent => "per-component",
            },
            rti,
        }
    }

    /// The choices as a JSON object (its keys are the field names).
    pub fn to_json(&self) -> serde_json::Value {
        serde_json::json!({
            "mu_strategy": self.mu_strategy,
            "cold_mu_strategy": self.cold_mu_strategy,
            "shift": self.shift,
            "slot_order": self.slot_order,
            "warm_step": self.warm_step,
            "rti": self.rti,
        })
    }
}

/// Percentile (nearest rank) of sorted data.
pub fn percentile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let rank = ((q / 100.0) * sorted.len() as f64).ceil() as usize;
    sorted[rank.clamp(1, sorted.len()) - 1]
}

fn rms(sum_sq: f64, count: usize) -> f64 {
    if count == 0 {
        0.0
    } else {
        (sum_sq / count as f64).sqrt()
    }
}

impl Summary {
    /// Computes the figures of `run`.
    pub fn of(run: &Run) -> Summary {
        let c = &run.config;
        let steps = &run.steps;
        let mut times: Vec<f64> = steps.iter().map(|s| s.solve_time).collect();
        times.sort_by(f64::total_cmp);
        let mut statuses = BTreeMap::new();
        for s in steps {
            *statuses.entry(format!("{:?}", s.status)).or_insert(0) += 1;
        }
        let nx = run.state_names.len();
        let mut goal = vec![0.0; nx];
        c.plan.state(c.plan.motion_time, &mut goal);
        let (mut base2, mut head2, mut torso2, mut arm2, mut arm_n) = (0.0, 0.0, 0.0, 0.0, 0);
        let (mut away_sum, mut away_n, mut err_sum, mut err_max) = (0.0, 0, 0.0, 0.0f64);
        let mut goal_time = None;
        for s in steps {
            let e = (s.x[0] - s.xref[0]).hypot(s.x[1] - s.xref[1]);
            base2 += e * e;
            err_sum += e;
            err_max = err_max.max(e);
            if run.world.box_clearance(s.xref[0], s.xref[1]) > c.away_distance {
                away_sum += e;
                away_n += 1;
            }
            head2 += wrap_angle(s.x[2] - s.xref[2]).powi(2);
            if nx > 3 {
                torso2 += (s.x[3] - s.xref[3]).powi(2);
            }
            for j in 4..nx {
                arm2 += (s.x[j] - s.xref[j]).powi(2);
                arm_n += 1;
            }
            let at_goal = (s.x[0] - goal[0]).hypot(s.x[1] - goal[1]) <= c.goal_base_tolerance
                && (3..nx).all(|j| (s.x[j] - goal[j]).abs() <= c.goal_joint_tolerance);
            match (at_goal, goal_time) {
                (true, None) => goal_time = Some(s.t),
                (false, _) => goal_time = None,
                _ => {}
            }
        }
        let n = steps.len();
        Summary {
            problem: run.problem.to_string(),
            steps: n,
            solve_time_median_s: percentile(&times, 50.0),
            solve_time_p99_s: percentile(&times, 99.0),
            solve_time_max_s: times.last().copied().unwrap_or(f64::NAN),
            iterations_mean: steps.iter().map(|s| s.iterations as f64).sum::<f64>() / n.max(1) as f64,
            iterations_max: steps.iter().map(|s| s.iterations).max().unwrap_or(0),
            iterations_max_warm: steps.iter().skip(1).map(|s| s.iterations).max().unwrap_or(0),
            solver: SolverChoices::of(c),
            statuses,
            rms_base_position_m: rms(base2, n),
            rms_heading_rad: rms(head2, n),
            rms_torso_m: rms(torso2, n),
            rms_arm_rad: rms(arm2, arm_n),
            clearance_min_m: steps.iter().map(|s| s.clearance).fold(f64::INFINITY, f64::min),
            box_clearance_min_m: steps.iter().map(|s| s.box_clearance).fold(f64::INFINITY, f64::min),
            d_safe_m: c.d_safe,
            steps_inside_d_safe: steps.iter().filter(|s| s.clearance < c.d_safe).count(),
            goal_time_s: goal_time,
            plan_end_s: c.plan.motion_time,
            mean_base_error_away_m: if away_n == 0 { 0.0 } else { away_sum / away_n as f64 },
            mean_base_error_m: err_sum / n.max(1) as f64,
            max_base_error_m: err_max,
        }
    }

    /// The figures as JSON (`goal_time_s` is `null` when the goal is not reached).
    pub fn to_json(&self) -> serde_json::Value {
        serde_json::json!({
            "problem": self.problem,
            "steps": self.steps,
            "clearance_min_m": self.clearance_min_m,
            "box_clearance_min_m": self.box_clearance_min_m,
            "d_safe_m": self.d_safe_m,
            "steps_inside_d_safe": self.steps_inside_d_safe,
            "goal_time_s": self.goal_time_s,
            "plan_end_s": self.plan_end_s,
            "tracking_rms": {
                "base_position_m": self.rms_base_position_m,
                "heading_rad": self.rms_heading_rad,
                "torso_m": self.rms_torso_m,
                "arm_rad": self.rms_arm_rad,
            },
            "mean_base_error_away_from_boxes_m": self.mean_base_error_away_m,
            "mean_base_error_m": self.mean_base_error_m,
            "max_base_error_m": self.max_base_error_m,
            "solve_time_s": {
                "median": self.solve_time_median_s,
                "p99": self.solve_time_p99_s,
                "max": self.solve_time_max_s,
            },
            "iterations_mean": self.iterations_mean,
            "iterations_max": self.iterations_max,
            "iterations_max_warm": self.iterations_max_warm,
            "solver": self.solver.to_json(),
            "statuses": self.statuses,
        })
    }

    /// Writes `summary.json` into `dir` (created if needed); returns its path.
    pub fn write_json(&self, dir: impl AsRef<Path>) -> std::io::Result<std::path::PathBuf> {
        write_summary(dir.as_ref(), &self.to_json())
    }
}

/// Writes `value` as `summary.json` (pretty, newline-terminated) into `dir`, created if needed,
/// atomically ([`crate::files::write_atomic`]); returns its path.
pub fn write_summary(dir: &Path, value: &serde_json::Value) -> std::io::Result<std::path::PathBuf> {
    crate::files::create_dir_all(dir)?;
    let path = dir.join("summary.json");
    let text = serde_json::to_string_pretty(value).map_err(std::io::Error::other)?;
    crate::files::write_atomic(&path, (text + "\n").as_bytes())?;
    Ok(path)
}

impl std::fmt::Display for SolverChoices {
    /// One line: `barrier monotone (cold first solve adaptive), shift hold-tail, obstacle slots
    /// stable, warm step per-component[, real-time iterations]`.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "barrier {} (cold first solve {}), shift {}, obstacle slots {}, warm step {}{}",
            self.mu_strategy,
            self.cold_mu_strategy,
            self.shift,
            self.slot_order,
            self.warm_step,
            if self.rti { ", real-time iterations" } else { "" }
        )
    }
}

impl std::fmt::Display for Summary {
    /// The human-readable report.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(f, "problem            {} ({} steps)", self.problem, self.steps)?;
        writeln!(
            f,
            "solve time         median {:.2} ms, p99 {:.2} ms, max {:.2} ms ({:.1} iterations on average, {} at most, {} after the first step)",
            1e3 * self.solve_time_median_s,
            1e3 * self.solve_time_p99_s,
            1e3 * self.solve_time_max_s,
            self.iterations_mean,
            self.iterations_max,
            self.iterations_max_warm
        )?;
        writeln!(f, "solver             {}", self.solver)?;
        let st: Vec<String> = self.statuses.iter().map(|(k, v)| format!("{k} {v}")).collect();
        writeln!(f, "statuses           {}", st.join(", "))?;
        writeln!(
            f,
            "tracking RMS       base {:.3} m, heading {:.3} rad, torso {:.4} m, arm {:.3} rad",
            self.rms_base_position_m, self.rms_heading_rad, self.rms_torso_m, self.rms_arm_rad
        )?;
        writeln!(
            f,
            "base error         mean {:.3} m away from the boxes, mean {:.3} m, max {:.3} m",
            self.mean_base_error_away_m, self.mean_base_error_m, self.max_base_error_m
        )?;
        writeln!(
            f,
            "clearance          min {:.3} m (boxes {:.3} m) vs d_safe {:.2} m; {} steps inside d_safe",
            self.clearance_min_m, self.box_clearance_min_m, self.d_safe_m, self.steps_inside_d_safe
        )?;
        match self.goal_time_s {
            Some(t) => {
                write!(f, "goal               reached at {t:.1} s (plan ends at {:.1} s)", self.plan_end_s)
            }
            None => write!(f, "goal               not reached (plan ends at {:.1} s)", self.plan_end_s),
        }
    }
}
