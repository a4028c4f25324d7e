//! `mpc bench`: the generated solver and the generic one (Clarabel SQP, sizes known only at run
//! time) on the same closed loop, interleaved step by step: at every step of the demo's closed
//! loop (driven by the generated solver), both solve exactly the same instance, each warm-started
//! from its own previous solution shifted by one stage. One table: solve-time median / p90 / max,
//! iterations, objective and U agreement, allocations per solve, and the speedup ratio measured
//! in the same run.

use std::path::Path;

use mpc_runtime::alloc_count::allocations;
use mpc_runtime::solver::{Params, Settings, Solver, Status, WarmStart};
use mpc_runtime::Ocp;
use mpc_sim::{SimConfig, World};

use crate::out::{outln, Progress};
use crate::Args;

/// One solver's figures over a run.
#[derive(Debug, Clone, Default)]
pub struct Series {
    /// Solve times (s).
    pub times: Vec<f64>,
    /// Iterations.
    pub iterations: Vec<f64>,
    /// Allocations per solve.
    pub allocations: Vec<f64>,
    /// Solves that did not converge.
    pub not_converged: usize,
}

/// One horizon's comparison.
#[derive(Debug, Clone, Default)]
pub struct Row {
    /// Problem name.
    pub name: &'static str,
    /// Horizon.
    pub n: usize,
    /// The generated solver.
    pub generated: Series,
    /// The generic solver.
    pub generic: Series,
    /// Relative objective differences per step.
    pub objective_rel: Vec<f64>,
    /// Largest |U_generated - U_generic| per step.
    pub u_diff: Vec<f64>,
}

/// [`row`] of one problem: the world, the loop's settings, the spec's problem (for the generic
/// solver), the run-time solver settings and the label of the progress line.
pub(crate) type RowFn = fn(
    &World,
    &SimConfig,
    Option<&mpc_spec::Problem>,
    &crate::instance::SolveOptions,
    &str,
) -> Result<Row, String>;

/// Runs the closed loop of `P` and, when `problem` is given (the same spec), the generic solver
/// beside it; `label` names it on the progress line (a terminal only).
///
/// # Errors
/// When the simulation cannot run.
pub fn row<P: Ocp>(
    world: &World,
    config: &SimConfig,
    problem: Option<&mpc_spec::Problem>,
    options: &crate::instance::SolveOptions,
    label: &str,
) -> Result<Row, String> {
    let steps = (config.duration / P::DT).round() as usize;
    let mut progress = Progress::new(label, steps);
    let mut row = Row { name: P::NAME, n: P::N, ..Row::default() };
    let mut settings = Settings::for_problem::<P>();
    // No wall-clock limit unless asked for: both solvers run to convergence on every step.
    settings.time_limit = f64::INFINITY;
    let settings = options.apply(settings);
    let mut generated = Solver::<P>::new(settings).map_err(|e| e.to_string())?;
    #[cfg(feature = "generic")]
    let mut generic = problem.map(|p| {
        let mut g = mpc_generic::GenericSolver::new(p);
        options.apply_generic(&mut g.settings);
        g
    });
    #[cfg(not(feature = "generic"))]
    let _ = problem;
    let mut observe = |step: usize, params: &Params<'_>, _: &mpc_runtime::solver::Report| {
        let before = allocations();
        let warm = if step == 0 { WarmStart::Cold } else { WarmStart::Previous };
        let report = generated.solve(params, warm);
        row.generated.allocations.push((allocations() - before) as f64);
        row.generated.times.push(report.solve_time);
        row.generated.iterations.push(report.iterations as f64);
        row.generated.not_converged += usize::from(report.status != Status::Converged);
        #[cfg(feature = "generic")]
        if let Some(g) = generic.as_mut() {
            let before = allocations();
            let warm = (step > 0).then_some(mpc_generic::WarmStart::Shifted);
            let r = g.solve(params.x0, params.xref, params.obstacles, warm);
            row.generic.allocations.push((allocations() - before) as f64);
            row.generic.times.push(r.solve_time);
            row.generic.iterations.push(r.iterations as f64);
            row.generic.not_converged += usize::from(r.status != mpc_generic::GenericStatus::Converged);
            row.objective_rel
                .push((report.objective - r.objective).abs() / report.objective.abs().max(1e-12));
            let du = generated.solution().u.iter().zip(g.u()).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
            row.u_diff.push(du);
        }
        generated.shift();
        progress.set(step + 1);
    };
    mpc_sim::simulate_observed::<P, _>(world, config, &mut observe).map_err(|e| format!("error: {e}"))?;
    Ok(row)
}

fn sorted(v: &[f64]) -> Vec<f64> {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    s
}

fn pct(v: &[f64], q: f64) -> f64 {
    mpc_sim::metrics::percentile(&sorted(v), q)
}

fn max(v: &[f64]) -> f64 {
    v.iter().copied().fold(f64::NAN, f64::max)
}

/// The horizons `bench` runs: `--horizons`, else 20, 40 and 80 for the default spec (the
/// seed's, compiled with all three), else the spec's own.
pub(crate) fn horizons(args: &Args, problem: &mpc_spec::Problem) -> Vec<usize> {
    match (&args.horizons, &args.spec) {
        (Some(h), _) => h.clone(),
        (None, None) => vec![20, 40, 80],
        (None, Some(_)) => vec![problem.horizon],
    }
}

/// The problem `bench` runs at horizon `n`: the spec itself at its own horizon, else its
/// variant `<robot>_n<N>` (as generated/build.rs compiles them).
pub(crate) fn variant(args: &Args, spec: &Path, n: usize) -> Result<mpc_codegen::Generated, String> {
    let own = Args { urdf: args.urdf.clone(), ..Args::default() };
    let generated = crate::load(&own, Some(spec))?;
    if generated.problem.horizon == n {
        return Ok(generated);
    }
    crate::load(&Args { horizon: Some(n), ..own }, Some(spec))
}

/// `mpc bench`.
///
/// # Errors
/// A spec that does not load or is not compiled in, or a simulation that cannot run.
pub fn run(args: &Args) -> Result<(), String> {
    let world = crate::world(args)?;
    let spec = args.spec.clone().unwrap_or_else(|| Path::new(crate::SPECS).join("fetch_seed.yaml"));
    let base = crate::load(&Args { urdf: args.urdf.clone(), ..Args::default() }, Some(&spec))?;
    let mut rows = Vec::new();
    let all = horizons(args, &base.problem);
    for (i, &n) in all.iter().enumerate() {
        let generated = variant(args, &spec, n)?;
        let compiled = crate::find(&generated)?;
        let mut config = crate::sim_config(args, &generated.problem)?;
        if let Some(k) = args.steps {
            config.duration = k as f64 * generated.problem.dt;
        } else if args.duration.is_none() {
            config.duration = 15.0;
        }
        crate::out::errln!(
            "bench: {} (N = {n}), {:.0} steps ...",
            compiled.name,
            config.duration / generated.problem.dt
        );
        let label = format!("bench {}/{}: {} (N = {n})", i + 1, all.len(), compiled.name);
        rows.push((compiled.bench)(
            &world,
            &config,
            Some(&generated.problem),
            &args.solve_options(),
            &label,
        )?);
    }
    outln!(
        "generated vs generic solver, same closed loop ({}), interleaved step by step; 2-core machine, shared and noisy",
        crate::shown(&spec)
    );
    outln!(
        "{:<15} {:>3} {:<9} {:>10} {:>10} {:>10} {:>9} {:>9} {:>9} {:>15} {:>15}",
        "problem",
        "N",
        "solver",
        "median ms",
        "p90 ms",
        "max ms",
        "iter med",
        "iter max",
        "allocs",
        "dJ/J med/max",
        "|dU| med/max"
    );
    for r in &rows {
        for (label, s) in [("generated", &r.generated), ("generic", &r.generic)] {
            if s.times.is_empty() {
                continue;
            }
            let agreement = if label == "generic" {
                format!(
                    "{:>7.1e}/{:<7.1e} {:>7.1e}/{:<7.1e}",
                    pct(&r.objective_rel, 50.0),
                    max(&r.objective_rel),
                    pct(&r.u_diff, 50.0),
                    max(&r.u_diff)
                )
            } else {
                String::new()
            };
            outln!(
                "{:<15} {:>3} {:<9} {:>10.3} {:>10.3} {:>10.3} {:>9} {:>9} {:>9.1} {}{}",
                r.name,
                r.n,
                label,
                pct(&s.times, 50.0) * 1e3,
                pct(&s.times, 90.0) * 1e3,
                max(&s.times) * 1e3,
                pct(&s.iterations, 50.0),
                max(&s.iterations),
                pct(&s.allocations, 50.0),
                agreement,
                if s.not_converged > 0 {
                    format!("  ({} not converged)", s.not_converged)
                } else {
                    String::new()
                }
            );
        }
        if !r.generic.times.is_empty() {
            // Speedup per step (same instance, same run), then its median and spread.
            let ratios: Vec<f64> =
                r.generic.times.iter().zip(&r.generated.times).map(|(g, c)| g / c).collect();
            outln!(
                "{:<15} {:>3} speedup generic/generated per step: median {:.0}x (p10 {:.0}x, p90 {:.0}x)",
                r.name,
                r.n,
                pct(&ratios, 50.0),
                pct(&ratios, 10.0),
                pct(&ratios, 90.0)
            );
        }
    }
    outln!(
        "allocs: allocations per solve, median (the generated solver's must be 0); dJ/J and |dU|: the two"
    );
    outln!(
        "solvers' objectives (relative) and controls on the same instance, at the spec's tolerance (1e-6)"
    );
    Ok(())
}
