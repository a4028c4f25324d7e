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

/// Loads every scenario file of `args` and checks each against the spec's `problem`.
///
/// # Errors
/// The first scenario's located error.
pub(crate) fn load_all(args: &Args, problem: &mpc_spec::Problem) -> Result<Vec<Scenario>, String> {
    let facts = crate::geometry::facts(problem);
    args.scenario_files
        .iter()
        .map(|path| {
            let scenario = Scenario::load(path).map_err(|e| e.to_string())?;
            scenario.check(&facts).map_err(|e| e.to_string())?;
            Ok(scenario)
        })
        .collect()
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
    let mut options = RunOptions { tuning: args.set.clone(), ..RunOptions::default() };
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

/// One run of a sweep: its summary, its directory's name and its wall time.
struct Done {
    summary: ScenarioSummary,
    dir: String,
    wall_s: f64,
}

/// `mpc simulate --spec SPEC --scenario FILE.yaml [--scenario ...] [--seeds A..B]`: one run, or
/// every scenario and seed in parallel on all cores.
///
/// # Errors
/// The spec's or a scenario's errors, or a failed run or write.
pub(crate) fn simulate(args: &Args) -> Result<(), String> {
    let generated = crate::load(args, args.spec.as_deref())?;
    crate::check_tuning("simulate", &args.set, &generated.problem)?;
    let scenarios = load_all(args, &generated.problem)?;
    let mut jobs: Vec<Scenario> = Vec::new();
    for s in &scenarios {
        match args.seeds {
            Some((a, b)) => jobs.extend((a..=b).map(|seed| Scenario { seed, ..s.clone() })),
            None => jobs.push(s.clone()),
        }
    }
    let first = &scenarios[0].path;
    let out = args.out.clone().unwrap_or_else(|| default_out(first));
    let mut inputs = generated.problem.inputs.clone();
    inputs.extend(crate::given_inputs(args));
    let outputs = [out.join("summary.json"), out.join("sweep.json"), out.join(mpc_sim::replay::FILE)];
    crate::not_an_input(&outputs, &inputs)?;
    let page = Page {
        robot: crate::replay_model::robot(&generated.problem).map_err(|e| format!("error: {e}"))?,
        moving_base: generated.problem.base != mpc_spec::BaseKind::Fixed,
    };
    // Refused now (a directory of the user's own files) rather than after the runs.
    drop(StagedDir::new(&out, &crate::simulate_output)?);
    let compiled = crate::find(&generated)?;
    let sweep = jobs.len() > 1;
    let quiet = Args { quiet: sweep || args.quiet, ..args.clone() };
    let run_one = |scenario: &Scenario| -> Result<(ScenarioSummary, Runs, Geometry, f64), String> {
        let started = std::time::Instant::now();
        let geometry = crate::geometry::of(&generated.problem, scenario)?;
        let runs = (compiled.scenario)(&quiet, scenario, &geometry)
            .map_err(|e| format!("error: simulate {}: {e}", scenario.path.display()))?;
        Ok((summary(compiled.name, scenario, &runs), runs, geometry, started.elapsed().as_secs_f64()))
    };
    let stage = StagedDir::new(&out, &crate::simulate_output)?;
    if !sweep {
        let (summary, runs, geometry, _) = run_one(&jobs[0])?;
        let plots = write_run(stage.path(), &jobs[0], &summary, &runs, &geometry, &page)?;
        stage.commit()?;
        crate::out::delivered();
        outln!("{summary}");
        outln!("wrote {} and {plots} plots in {}", out.join("summary.json").display(), out.display());
        outln!("replay: open {} in a browser", out.join(mpc_sim::replay::FILE).display());
        return Ok(());
    }
    let started = std::time::Instant::now();
    let progress = Progress::note(format!("simulate: {} runs in parallel", jobs.len()));
    let results: Vec<Result<Done, String>> = {
        use rayon::prelude::*;
        jobs.par_iter()
            .map(|scenario| {
                let (summary, runs, geometry, wall_s) = run_one(scenario)?;
                let dir = run_dir(scenario);
                write_run(&stage.path().join(&dir), scenario, &summary, &runs, &geometry, &page)?;
                Ok(Done { summary, dir, wall_s })
            })
            .collect()
    };
    drop(progress);
    let done: Vec<Done> = results.into_iter().collect::<Result<_, _>>()?;
    let wall = started.elapsed().as_secs_f64();
    let table = sweep_json(compiled.name, &done, wall);
    let text =
        serde_json::to_string_pretty(&table).map_err(|e| format!("error: cannot encode sweep.json: {e}"))?;
    std::fs::write(stage.path().join("sweep.json"), text + "\n")
        .map_err(|e| format!("error: cannot write sweep.json: {e}"))?;
    stage.commit()?;
    crate::out::delivered();
    print_sweep(&done, wall);
    outln!("wrote {} and {} runs in {}", out.join("sweep.json").display(), done.len(), out.display());
    Ok(())
}

/// A sweep run's directory: `<scenario file stem>-seed<seed>`.
fn run_dir(scenario: &Scenario) -> String {
    let stem = scenario.path.file_stem().map_or("scenario".into(), |s| s.to_string_lossy().into_owned());
    format!("{stem}-seed{}", scenario.seed)
}

/// What every run's `replay.html` shares: the robot.
struct Page {
    /// The robot as the page draws it (`replay_model`).
    robot: serde_json::Value,
    /// Whether the first three states are the base's pose.
    moving_base: bool,
}

/// Writes a run's `summary.json`, plots and `replay.html` into `dir`; returns the number of
/// plots.
fn write_run(
    dir: &Path,
    scenario: &Scenario,
    summary: &ScenarioSummary,
    runs: &Runs,
    geo: &Geometry,
    page: &Page,
) -> Result<usize, String> {
    summary.write_json(dir).map_err(|e| format!("error: cannot write summary.json: {e}"))?;
    let done: Vec<&ScenarioRun> = std::iter::once(&runs.0).chain(runs.1.as_ref()).collect();
    let plots = mpc_sim::scenario_run::write_plots(dir, scenario, geo, &done)
        .map_err(|e| format!("error: {}", e.0))?;
    let name = scenario.path.file_name().map_or("scenario".into(), |f| f.to_string_lossy().into_owned());
    let replay = mpc_sim::replay::Replay {
        title: format!("{}: {name} (seed {})", summary.problem, scenario.seed),
        robot: page.robot.clone(),
        world: scenario.world.clone(),
        targets: scenario.targets.iter().map(|t| t.position).collect(),
        tracks: done.iter().map(|r| mpc_sim::replay::from_runs::scenario(r, geo, page.moving_base)).collect(),
    };
    replay.write(dir).map_err(|e| format!("error: cannot write {}: {e}", mpc_sim::replay::FILE))?;
    Ok(plots.len())
}

/// `sweep.json`: one row per run, the batch's wall time and the threads it ran on.
fn sweep_json(problem: &str, done: &[Done], wall: f64) -> serde_json::Value {
    let rows: Vec<serde_json::Value> = done
        .iter()
        .map(|d| {
            let (s, w) = (&d.summary, &d.summary.whole_body);
            serde_json::json!({
                "scenario": s.scenario,
                "seed": s.seed,
                "dir": d.dir,
                "reached": w.reach_time_s.is_some(),
                "reach_time_s": w.reach_time_s,
                "reach_time_sequential_s": s.sequential.as_ref().and_then(|q| q.reach_time_s),
                "ee_error_final_m": w.ee_error_final_m,
                "clearance_min_m": w.clearance_min_m,
                "plan_clearance_min_m": w.plan_clearance_min_m,
                "steps_inside_margin": w.steps_inside_margin,
                "converged": w.all_converged() && s.sequential.as_ref().is_none_or(RunFigures::all_converged),
                "solve_time_max_s": w.solve_time_s[2],
                "newton_max": w.newton[1],
                "wall_time_s": d.wall_s,
            })
        })
        .collect();
    serde_json::json!({
        "problem": problem,
        "runs": rows,
        "wall_time_s": wall,
        "threads": rayon::current_num_threads(),
    })
}

fn print_sweep(done: &[Done], wall: f64) {
    outln!(
        "{:<28} {:>6} {:>9} {:>11} {:>9} {:>10} {:>9} {:>9}",
        "run",
        "seed",
        "reached",
        "reach (s)",
        "seq (s)",
        "clear (m)",
        "plan (m)",
        "worst ms"
    );
    let t = |v: Option<f64>| v.map_or("-".to_string(), |t| format!("{t:.1}"));
    for d in done {
        let (s, w) = (&d.summary, &d.summary.whole_body);
        outln!(
            "{:<28} {:>6} {:>9} {:>11} {:>9} {:>10.3} {:>9.3} {:>9.2}",
            d.dir,
            s.seed,
            w.reach_time_s.is_some(),
            t(w.reach_time_s),
            t(s.sequential.as_ref().and_then(|q| q.reach_time_s)),
            w.clearance_min_m,
            w.plan_clearance_min_m,
            w.solve_time_s[2] * 1e3
        );
    }
    let one: f64 = done.iter().map(|d| d.wall_s).sum::<f64>() / done.len().max(1) as f64;
    outln!(
        "{} runs in {wall:.2} s on {} threads ({one:.2} s per run on average)",
        done.len(),
        rayon::current_num_threads()
    );
}
