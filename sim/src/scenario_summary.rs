//! The figures of a scenario run and its `summary.json`: the keys of the reach scenario's
//! (`reach_time_s`, `ee_error_final_m`, `clearance_min_m`, `clearance_per_body`,
//! `steps_inside_margin`, `statuses`, the solve-time median, p99 and max, `newton_median`,
//! `newton_max`), what the plan predicted (`plan_clearance_min_m`), each target's outcome, and
//! the drive-then-reach run under `sequential` with `reach_time_sequential_s` when the scenario
//! compares the two.

use std::collections::BTreeMap;

use serde_json::{json, Value};

use crate::metrics::{percentile, SolverChoices};
use crate::scenario::Scenario;
use crate::scenario_run::ScenarioRun;

/// One target's outcome.
#[derive(Debug, Clone, PartialEq)]
pub struct TargetOutcome {
    /// Its position (m).
    pub position: [f64; 3],
    /// When it was reached (s, the start of its held stretch), `None` if it was not.
    pub time_s: Option<f64>,
}

/// The figures of one run.
#[derive(Debug, Clone, PartialEq)]
pub struct RunFigures {
    /// Steps.
    pub steps: usize,
    /// When every target was reached and held (s): the last one's time; `None` when one was
    /// not. Without targets: when the base reached its `base_goal` (within 5 cm for 0.5 s).
    pub reach_time_s: Option<f64>,
    /// The end effector's final distance to the target it tracked (m; `None` without targets).
    pub ee_error_final_m: Option<f64>,
    /// The base's final distance to `base_goal` (m; `None` without one).
    pub base_error_final_m: Option<f64>,
    /// The smallest true clearance of any body (m).
    pub clearance_min_m: f64,
    /// Per body: name, smallest true clearance (m), margin (m).
    pub per_body: Vec<(String, f64, f64)>,
    /// Steps at which some body's true clearance is below its margin.
    pub steps_inside_margin: usize,
    /// The smallest clearance any plan predicted, over every step, stage and body (m).
    pub plan_clearance_min_m: f64,
    /// Solve time median, p99 (nearest rank), max (s).
    pub solve_time_s: [f64; 3],
    /// Newton steps median and max.
    pub newton: [usize; 2],
    /// Solves by status (its `Debug` name).
    pub statuses: BTreeMap<String, usize>,
    /// Each target's outcome.
    pub targets: Vec<TargetOutcome>,
}

impl RunFigures {
    /// The figures of `run` of `scenario`.
    pub fn of(run: &ScenarioRun, scenario: &Scenario) -> Self {
        let nb = run.bodies.len();
        let mut per = vec![f64::INFINITY; nb];
        let mut inside = 0;
        for s in &run.steps {
            for (m, c) in per.iter_mut().zip(&s.clearance) {
                *m = m.min(*c);
            }
            inside += usize::from(s.clearance.iter().zip(&run.bodies).any(|(c, (_, m))| c < m));
        }
        let mut times: Vec<f64> = run.steps.iter().map(|s| s.solve_time).collect();
        times.sort_by(f64::total_cmp);
        let mut its: Vec<usize> = run.steps.iter().map(|s| s.iterations).collect();
        its.sort_unstable();
        let mut statuses = BTreeMap::new();
        for s in &run.steps {
            *statuses.entry(format!("{:?}", s.status)).or_insert(0) += 1;
        }
        let last = run.steps.last();
        let all = !run.reached.is_empty() && run.reached.iter().all(Option::is_some);
        RunFigures {
            steps: run.steps.len(),
            reach_time_s: if run.reached.is_empty() {
                run.base_reached
            } else if all {
                run.reached.iter().flatten().copied().reduce(f64::max)
            } else {
                None
            },
            ee_error_final_m: last.map(|s| s.ee_error).filter(|e| e.is_finite()),
            base_error_final_m: scenario
                .base_goal
                .zip(last.filter(|s| s.x.len() >= 3 && run.x0.len() >= 3))
                .map(|(g, s)| (s.x[0] - g.x).hypot(s.x[1] - g.y)),
            clearance_min_m: per.iter().copied().fold(f64::INFINITY, f64::min),
            per_body: run.bodies.iter().zip(&per).map(|((n, m), c)| (n.clone(), *c, *m)).collect(),
            steps_inside_margin: inside,
            plan_clearance_min_m: run.steps.iter().map(|s| s.plan_clearance).fold(f64::INFINITY, f64::min),
            solve_time_s: [
                percentile(&times, 50.0),
                percentile(&times, 99.0),
                times.last().copied().unwrap_or(f64::NAN),
            ],
            newton: [its.get(its.len() / 2).copied().unwrap_or(0), its.last().copied().unwrap_or(0)],
            statuses,
            targets: scenario
                .targets
                .iter()
                .zip(&run.reached)
                .map(|(t, r)| TargetOutcome { position: t.position, time_s: *r })
                .collect(),
        }
    }

    /// Whether every step converged (or was acceptable).
    pub fn all_converged(&self) -> bool {
        self.statuses.keys().all(|k| k == "Converged" || k == "Acceptable")
    }

    fn to_json(&self) -> Value {
        let finite = |v: f64| if v.is_finite() { json!(v) } else { Value::Null };
        json!({
            "steps": self.steps,
            "reach_time_s": self.reach_time_s,
            "ee_error_final_m": self.ee_error_final_m,
            "base_error_final_m": self.base_error_final_m,
            "clearance_min_m": finite(self.clearance_min_m),
            "clearance_per_body": self.per_body.iter().map(|(n, c, m)| json!({
                "body": n, "clearance_min_m": finite(*c), "margin_m": m,
            })).collect::<Vec<_>>(),
            "steps_inside_margin": self.steps_inside_margin,
            "plan_clearance_min_m": finite(self.plan_clearance_min_m),
            "solve_time_median_s": self.solve_time_s[0],
            "solve_time_p99_s": self.solve_time_s[1],
            "solve_time_max_s": self.solve_time_s[2],
            "newton_median": self.newton[0],
            "newton_max": self.newton[1],
            "statuses": self.statuses,
            "targets": self.targets.iter().enumerate().map(|(i, t)| json!({
                "index": i, "position": t.position, "reached": t.time_s.is_some(), "time_s": t.time_s,
            })).collect::<Vec<_>>(),
        })
    }
}

/// A scenario run's summary: the whole-body run's figures at the top level, the
/// drive-then-reach run's under `sequential`.
#[derive(Debug, Clone, PartialEq)]
pub struct ScenarioSummary {
    /// The problem's name.
    pub problem: String,
    /// The scenario file.
    pub scenario: String,
    /// The scenario's seed.
    pub seed: u64,
    /// The (whole-body) run.
    pub whole_body: RunFigures,
    /// The drive-then-reach run, when compared.
    pub sequential: Option<RunFigures>,
    /// The solver's run-time choices.
    pub solver: SolverChoices,
}

impl ScenarioSummary {
    /// The JSON document.
    pub fn to_json(&self) -> Value {
        let mut v = self.whole_body.to_json();
        let m = v.as_object_mut().expect("an object");
        m.insert("problem".into(), self.problem.clone().into());
        m.insert("scenario".into(), self.scenario.clone().into());
        m.insert("seed".into(), self.seed.into());
        if let Some(s) = &self.sequential {
            m.insert("reach_time_sequential_s".into(), s.reach_time_s.into());
            m.insert("sequential".into(), s.to_json());
        }
        m.insert("solver".into(), self.solver.to_json());
        v
    }

    /// Writes `summary.json` into `dir` (created if needed); returns its path.
    ///
    /// # Errors
    /// When it cannot be written.
    pub fn write_json(&self, dir: impl AsRef<std::path::Path>) -> std::io::Result<std::path::PathBuf> {
        crate::metrics::write_summary(dir.as_ref(), &self.to_json())
    }
}

impl std::fmt::Display for ScenarioSummary {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let t = |v: Option<f64>| v.map_or("not reached".to_string(), |t| format!("{t:.1} s"));
        let m = |v: Option<f64>| v.map_or("-".to_string(), |e| format!("{e:.4}"));
        let runs: Vec<(&str, &RunFigures)> = std::iter::once(("whole-body", &self.whole_body))
            .chain(self.sequential.iter().map(|s| ("drive-then-reach", s)))
            .collect();
        writeln!(
            f,
            "scenario {} on {} (seed {}, {} steps)",
            self.scenario, self.problem, self.seed, self.whole_body.steps
        )?;
        let row = |f: &mut std::fmt::Formatter<'_>, label: &str, cell: &dyn Fn(&RunFigures) -> String| {
            write!(f, "{label:<30}")?;
            for (_, r) in &runs {
                write!(f, " {:>16}", cell(r))?;
            }
            writeln!(f)
        };
        write!(f, "{:<30}", "")?;
        for (name, _) in &runs {
            write!(f, " {name:>16}")?;
        }
        writeln!(f)?;
        let what = if self.whole_body.targets.is_empty() {
            "base goal reached (held)"
        } else {
            "all targets reached (held)"
        };
        row(f, what, &|r| t(r.reach_time_s))?;
        row(f, "final EE error (m)", &|r| m(r.ee_error_final_m))?;
        row(f, "final base error (m)", &|r| m(r.base_error_final_m))?;
        row(f, "min true clearance (m)", &|r| format!("{:.3}", r.clearance_min_m))?;
        row(f, "min planned clearance (m)", &|r| format!("{:.3}", r.plan_clearance_min_m))?;
        row(f, "steps inside a margin", &|r| r.steps_inside_margin.to_string())?;
        row(f, "solve median / max (ms)", &|r| {
            format!("{:.2} / {:.2}", r.solve_time_s[0] * 1e3, r.solve_time_s[2] * 1e3)
        })?;
        row(f, "Newton median / max", &|r| format!("{} / {}", r.newton[0], r.newton[1]))?;
        let st = |r: &RunFigures| {
            r.statuses.iter().map(|(k, v)| format!("{k} {v}")).collect::<Vec<_>>().join(", ")
        };
        write!(f, "{:<30}", "statuses")?;
        for (_, r) in &runs {
            write!(f, " {:>16}", st(r))?;
        }
        Ok(())
    }
}
