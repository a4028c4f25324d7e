//! `mpc simulate --spec SPEC --scenario FILE.yaml --out DIR`: any spec in closed loop on a
//! scenario file (docs/scenarios.md), through the driver of the spec when it is not compiled
//! in; `summary.json` into `--out`, published whole.

use std::path::{Path, PathBuf};

use mpc_runtime::solver::Settings;
use mpc_runtime::Ocp;
use mpc_sim::scenario::Scenario;
use mpc_sim::scenario_run::{Geometry, RunOptions, ScenarioRun};
use mpc_sim::scenario_summary::{RunFigures, ScenarioSummary};

use crate::out::{outln, Progress};
use crate::publish::StagedDir;
use crate::Args;

/// The runs of a scenario: the whole-body one, drive-then-reach when compared, and the solver
/// choices they ran with.
pub(crate) type Runs = (ScenarioRun, Option<ScenarioRun>, mpc_sim::metrics::SolverChoices);

/// Loads the scenario file of `args` and checks it against the spec's `problem`.
///
/// # Errors
/// The scenario's located error.
pub(crate) fn load(args: &Args, problem: &mpc_spec::Problem) -> Result<Scenario, String> {
    let path = args.scenario_file.as_ref().ok_or("error: no --scenario")?;
    let scenario = Scenario::load(path).map_err(|e| e.to_string())?;
    scenario.check(&crate::geometry::facts(problem)).map_err(|e| e.to_string())?;
    Ok(scenario)
}

/// The solver settings of a scenario run of `P`: the spec's, with the command line's loop
/// choices, and no wall-clock limit (a run depends only on its inputs and seed).
fn settings<P: Ocp>(args: &Args) -> Settings {
    let mut s = Settings::for_problem::<P>();
    s.time_limit = f64::INFINITY;
    if let Some(p) = args.shift {
        s.shift = p;
    }
    if let Some(w) = args.warm_step {
        s.warm_step = w;
    }
    s.cold_mu_strategy = args.cold_mu_strategy;
    s
}

/// Runs `scenario` on `P` (the entry of a compiled problem).
pub(crate) fn run<P: Ocp>(args: &Args, scenario: &Scenario, geometry: &Geometry) -> Result<Runs, String> {
    let mut options = RunOptions::default();
    if let Some(o) = args.slot_order {
        options.slot_order = o;
    }
    let steps = (scenario.duration / P::DT).round() as usize;
    let modes = if scenario.compare.is_some() { "whole-body, then drive-then-reach" } else { "whole-body" };
    let _progress = Progress::note(format!(
        "simulate {} on {}: {steps} steps, {modes}",
        P::NAME,
        scenario.path.display()
    ));
    let settings = settings::<P>(args);
    let (wb, seq) = mpc_sim::scenario_run::run_compared::<P>(scenario, geometry, settings, &options)?;
    Ok((wb, seq, mpc_sim::metrics::SolverChoices::of_settings(&settings, options.slot_order, false)))
}

/// The summary of `runs`.
fn summary(problem: &str, scenario: &Scenario, runs: &Runs) -> ScenarioSummary {
    ScenarioSummary {
        problem: problem.to_string(),
        scenario: scenario.path.display().to_string(),
        seed: scenario.seed,
        whole_body: RunFigures::of(&runs.0, scenario),
        sequential: runs.1.as_ref().map(|r| RunFigures::of(r, scenario)),
        solver: runs.2.clone(),
    }
}

/// Where a scenario's outputs go without `--out`: `runs/<scenario file stem>`.
fn default_out(scenario: &Path) -> PathBuf {
    let stem = scenario.file_stem().map_or("scenario".into(), |s| s.to_string_lossy().into_owned());
    Path::new("runs").join(stem)
}

/// `mpc simulate --spec SPEC --scenario FILE.yaml`.
///
/// # Errors
/// The spec's or the scenario's errors, or a failed run or write.
pub(crate) fn simulate(args: &Args) -> Result<(), String> {
    let generated = crate::load(args, args.spec.as_deref())?;
    let scenario = load(args, &generated.problem)?;
    let out = args.out.clone().unwrap_or_else(|| default_out(&scenario.path));
    let mut inputs = generated.problem.inputs.clone();
    inputs.extend(crate::given_inputs(args));
    inputs.push(scenario.path.clone());
    crate::not_an_input(&[out.join("summary.json")], &inputs)?;
    // Refused now (a directory of the user's own files) rather than after the run.
    drop(StagedDir::new(&out, &crate::simulate_output)?);
    let geometry = crate::geometry::of(&generated.problem, &scenario)?;
    let compiled = crate::find(&generated)?;
    let runs =
        (compiled.scenario)(args, &scenario, &geometry).map_err(|e| format!("error: simulate: {e}"))?;
    let summary = summary(compiled.name, &scenario, &runs);
    let stage = StagedDir::new(&out, &crate::simulate_output)?;
    summary.write_json(stage.path()).map_err(|e| format!("error: cannot write summary.json: {e}"))?;
    let runs_done: Vec<&ScenarioRun> = std::iter::once(&runs.0).chain(runs.1.as_ref()).collect();
    let plots = mpc_sim::scenario_run::write_plots(stage.path(), &scenario, &geometry, &runs_done)
        .map_err(|e| format!("error: {}", e.0))?;
    stage.commit()?;
    crate::out::delivered();
    outln!("{summary}");
    outln!("wrote {} and {} plots in {}", out.join("summary.json").display(), plots.len(), out.display());
    Ok(())
}
