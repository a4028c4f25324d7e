//! `mpc bench`: the generated solver and the generic one (Clarabel SQP, sizes known only at run
//! time) on the same instances, interleaved step by step, and the decomposition of their ratio
//! into what code generation buys and what the algorithm buys (issue 15).
//!
//! # Instances
//! - A spec with the demo's layout (differential base `[x, y, theta, joints]`, 2-D obstacle
//!   points, no end-effector task): the demo's closed loop (`mpc_sim::simulate_observed`, driven
//!   by the generated solver; LIDAR, voxel pipeline).
//! - Any other spec (3-D obstacles, an end-effector task, another base): the **model loop**
//!   ([`model_loop`]): the plant is the spec's own discrete dynamics `phi` driven by the generated
//!   solver's first control; the base reference runs along +x, the joints are held at a home
//!   posture inside their bounds; the end-effector target circles around the grasp point of the
//!   reference posture (15 cm, a period of about 10 s); the obstacle points stand beside the path.
//!
//! # Per step (same instance for every solver, in the same run)
//! - the generated solver, warm-started from its previous solution;
//! - the generic solver in today's configuration (`GenericConfig::Baseline`) and in the tuned one
//!   (`GenericConfig::Tuned`), each warm-started from its own previous solution shifted by one
//!   stage, in alternating order;
//! - the kernels: at the generated solution's stage points (its multipliers in the Lagrangian
//!   Hessian), the generated `stage_values`, `stage_jacobians` and `stage_hessian` and the
//!   generic path's tapes of the same functions (`mpc_generic::StageKernels`; equal outputs,
//!   `tests/tests/kernels.rs`), in 6 interleaved passes each over all stages: ns per stage
//!   evaluation of the fastest pass of each (a pass the machine preempted measures the machine).
//!
//! Every ratio is taken per step (same instance) and reported as its median and p10–p90.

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
    /// Generic solvers: fraction of each solve's time spent in the tapes.
    pub eval_share: Vec<f64>,
    /// Relative objective difference to the generated solver, per step (generic solvers).
    pub objective_rel: Vec<f64>,
    /// Largest |U_generated - U| per step (generic solvers).
    pub u_diff: Vec<f64>,
}

/// One horizon's comparison.
#[derive(Debug, Clone, Default)]
pub struct Row {
    /// Problem name.
    pub name: &'static str,
    /// Horizon.
    pub n: usize,
    /// Where the instances come from.
    pub instances: &'static str,
    /// The generated solver.
    pub generated: Series,
    /// The generic solver, today's configuration.
    pub generic: Series,
    /// The generic solver, tuned configuration.
    pub tuned: Series,
    /// Generated kernels: ns per stage evaluation (values, Jacobians, Lagrangian Hessian), per step.
    pub kernel_generated: Vec<f64>,
    /// The tapes of the same functions, ns per stage evaluation, per step.
    pub kernel_tape: Vec<f64>,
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

/// Stage `k`'s parameters (see `mpc_runtime::problem`): `[xref_k, o_k, o_{k+1}, target_k,
/// tuning]`.
fn stage_params<P: Ocp>(params: &Params<'_>, tuning: &[f64], k: usize, p: &mut [f64]) {
    let (n, nx, d) = (P::N, P::NX, P::OBS_DIM);
    p.iter_mut().for_each(|v| *v = 0.0);
    p[P::P_XREF..P::P_XREF + nx].copy_from_slice(&params.xref[k * nx..(k + 1) * nx]);
    let kn = (k + 1).min(n);
    for j in 0..P::NOBS {
        let o = j * (n + 1) * d;
        for c in 0..d {
            p[P::P_OBS + d * j + c] = params.obstacles[o + d * k + c];
            p[P::P_OBS_NEXT + d * j + c] = params.obstacles[o + d * kn + c];
        }
    }
    if P::NT > 0 {
        p[P::P_TARGET..P::P_TARGET + P::NT].copy_from_slice(&params.targets[k * P::NT..(k + 1) * P::NT]);
    }
    p[P::P_TUNE..P::P_TUNE + P::NTUNE].copy_from_slice(tuning);
}

/// The generic side of the comparison: both configurations and the tapes.
#[cfg(feature = "generic")]
struct GenericSide {
    /// Today's configuration, then the tuned one.
    solvers: [mpc_generic::GenericSolver; 2],
    kernels: mpc_generic::StageKernels,
    /// Stage points of the kernel comparison: `N x NW`, `N x NP`, `N x NX`, `N x NG`.
    w: Vec<f64>,
    p: Vec<f64>,
    lam_phi: Vec<f64>,
    lam_g: Vec<f64>,
    /// Kernel outputs (dense for the generated kernels, compressed for the tapes).
    phi: Vec<f64>,
    g: Vec<f64>,
    grad: Vec<f64>,
    jphi: Vec<f64>,
    jg: Vec<f64>,
    hess: Vec<f64>,
    out: Vec<f64>,
}

/// Passes over all stages per step and evaluator in the kernel comparison.
#[cfg(feature = "generic")]
const KERNEL_PASSES: usize = 6;

#[cfg(feature = "generic")]
impl GenericSide {
    fn new<P: Ocp>(
        problem: &mpc_spec::Problem,
        options: &crate::instance::SolveOptions,
    ) -> Result<GenericSide, String> {
        let make = |config| {
            let mut g = mpc_generic::GenericSolver::new(problem);
            options.apply_generic(&mut g)?;
            g.settings.config = config;
            Ok::<_, String>(g)
        };
        let kernels = mpc_generic::StageKernels::new(problem);
        let len = kernels.values_len().max(kernels.jacobians_len()).max(kernels.hessian_len());
        let (n, nx, nw, ng) = (P::N, P::NX, P::NW, P::NG);
        Ok(GenericSide {
            solvers: [make(mpc_generic::GenericConfig::Baseline)?, make(mpc_generic::GenericConfig::Tuned)?],
            kernels,
            w: vec![0.0; n * nw],
            p: vec![0.0; n * P::NP],
            lam_phi: vec![0.0; n * nx],
            lam_g: vec![0.0; n * ng],
            phi: vec![0.0; nx],
            g: vec![0.0; ng],
            grad: vec![0.0; nw],
            jphi: vec![0.0; nx * nw],
            jg: vec![0.0; ng * nw],
            hess: vec![0.0; nw * nw],
            out: vec![0.0; len],
        })
    }

    /// Both generic configurations on the step's instance, then the kernel comparison.
    fn step<P: Ocp>(&mut self, step: usize, params: &Params<'_>, generated: &Solver<P>, row: &mut Row) {
        let objective = generated.solution().report.objective;
        // Alternate which configuration runs first (caches, the machine's load).
        let order = if step % 2 == 0 { [0, 1] } else { [1, 0] };
        for which in order {
            let g = &mut self.solvers[which];
            if P::NT > 0 && !g.set_targets(params.targets) {
                continue;
            }
            let before = allocations();
            let warm = (step > 0).then_some(mpc_generic::WarmStart::Shifted);
            let r = g.solve(params.x0, params.xref, params.obstacles, warm);
            let allocs = (allocations() - before) as f64;
            let s = if which == 0 { &mut row.generic } else { &mut row.tuned };
            s.allocations.push(allocs);
            s.times.push(r.solve_time);
            s.iterations.push(r.iterations as f64);
            s.eval_share.push(r.eval_time / r.solve_time.max(1e-12));
            s.not_converged += usize::from(r.status != mpc_generic::GenericStatus::Converged);
            s.objective_rel.push((objective - r.objective).abs() / objective.abs().max(1e-12));
            let du = generated.solution().u.iter().zip(g.u()).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
            s.u_diff.push(du);
        }
        self.kernels::<P>(params, generated, row);
    }

    /// ns per stage evaluation of the generated kernels and of the tapes, at the generated
    /// solution's stage points.
    fn kernels<P: Ocp>(&mut self, params: &Params<'_>, generated: &Solver<P>, row: &mut Row) {
        use std::hint::black_box;
        use std::time::Instant;
        let (n, nx, nu, ns, nw, np, ng) = (P::N, P::NX, P::NU, P::NS, P::NW, P::NP, P::NG);
        if n == 0 {
            return;
        }
        let sol = generated.solution();
        for k in 0..n {
            let w = &mut self.w[k * nw..(k + 1) * nw];
            w[..nx].copy_from_slice(&sol.x[k * nx..(k + 1) * nx]);
            w[nx..nx + nu].copy_from_slice(&sol.u[k * nu..(k + 1) * nu]);
            w[nx + nu..].copy_from_slice(&sol.slack[k * ns..(k + 1) * ns]);
            stage_params::<P>(params, generated.tuning(), k, &mut self.p[k * np..(k + 1) * np]);
            self.lam_phi[k * nx..(k + 1) * nx].copy_from_slice(&sol.lam[k * nx..(k + 1) * nx]);
            for j in 0..ng {
                self.lam_g[k * ng + j] = if k < P::M { -sol.y[k * ng + j] } else { 0.0 };
            }
        }
        // The fastest pass of each: a pass the machine preempted says nothing about the kernels.
        let (mut t_gen, mut t_tape) = (f64::INFINITY, f64::INFINITY);
        for pass in 0..2 * KERNEL_PASSES {
            let start = Instant::now();
            // Generated first on even passes of each pair, the tapes first on odd ones.
            let tape = (pass % 2 == 0) == (pass / 2 % 2 == 0);
            for k in 0..n {
                let (w, p) = (&self.w[k * nw..(k + 1) * nw], &self.p[k * np..(k + 1) * np]);
                let (lp, lg) = (&self.lam_phi[k * nx..(k + 1) * nx], &self.lam_g[k * ng..(k + 1) * ng]);
                if tape {
                    let kr = &mut self.kernels;
                    kr.values(w, p, &mut self.out);
                    black_box(&mut self.out);
                    kr.jacobians(w, p, &mut self.out);
                    black_box(&mut self.out);
                    kr.hessian(w, p, lp, lg, &mut self.out);
                    black_box(&mut self.out);
                } else {
                    black_box(P::stage_values(w, p, &mut self.phi, &mut self.g));
                    P::stage_jacobians(w, p, &mut self.grad, &mut self.jphi, &mut self.jg);
                    black_box((&mut self.grad, &mut self.jphi, &mut self.jg));
                    P::stage_hessian(w, p, lp, lg, &mut self.hess);
                    black_box(&mut self.hess);
                }
            }
            let t = start.elapsed().as_secs_f64();
            if tape {
                t_tape = t_tape.min(t);
            } else {
                t_gen = t_gen.min(t);
            }
        }
        let per = 1e9 / n as f64;
        row.kernel_generated.push(t_gen * per);
        row.kernel_tape.push(t_tape * per);
    }
}

/// Without the generic backend: the generated solver alone.
#[cfg(not(feature = "generic"))]
struct GenericSide;

#[cfg(not(feature = "generic"))]
impl GenericSide {
    fn new<P: Ocp>(_: &mpc_spec::Problem, _: &crate::instance::SolveOptions) -> Result<GenericSide, String> {
        Ok(GenericSide)
    }

    fn step<P: Ocp>(&mut self, _: usize, _: &Params<'_>, _: &Solver<P>, _: &mut Row) {}
}

/// One step of the comparison: the generated solve, then the generic side's.
fn step<P: Ocp>(
    step: usize,
    params: &Params<'_>,
    generated: &mut Solver<P>,
    generic: &mut Option<GenericSide>,
    row: &mut Row,
) {
    let before = allocations();
    let warm = if step == 0 { WarmStart::Cold } else { WarmStart::Previous };
    let report = generated.solve(params, warm);
    row.generated.allocations.push((allocations() - before) as f64);
    row.generated.times.push(report.solve_time);
    row.generated.iterations.push(report.iterations as f64);
    row.generated.not_converged += usize::from(report.status != Status::Converged);
    if let Some(g) = generic.as_mut() {
        g.step::<P>(step, params, generated, row);
    }
}

/// Runs the instances of `P` (see the module docs) and, when `problem` is given (the same spec),
/// the generic solver beside it; `label` names it on the progress line (a terminal only).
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
    let mut settings = options.apply(settings);
    // The loop's shift policy, warm step and cold-start strategy (`--shift`, `--warm-step`,
    // `--cold-mu-strategy`), as the simulator's own solver uses them.
    settings.shift = config.shift;
    settings.warm_step = config.warm_step;
    settings.cold_mu_strategy = config.cold_mu_strategy;
    let mut generated = Solver::<P>::new(settings).map_err(|e| e.to_string())?;
    for (name, value) in &options.tuning {
        generated.set_tuning(name, *value).map_err(|e| format!("error: `--set {name}={value}`: {e}"))?;
    }
    let mut generic = problem.map(|p| GenericSide::new::<P>(p, options)).transpose()?;
    if mpc_sim::run::demo_layout::<P>().is_ok() {
        row.instances = "the demo's closed loop";
        let mut observe = |k: usize, params: &Params<'_>, _: &mpc_runtime::solver::Report| {
            step(k, params, &mut generated, &mut generic, &mut row);
            generated.shift();
            progress.set(k + 1);
        };
        mpc_sim::simulate_observed::<P, _>(world, config, &mut observe).map_err(|e| format!("error: {e}"))?;
    } else {
        row.instances = "the model loop";
        let problem = problem.ok_or("error: the model loop needs the spec")?;
        model_loop::<P>(problem, steps, |k, params, u0| {
            step(k, params, &mut generated, &mut generic, &mut row);
            u0.copy_from_slice(&generated.u0()[..P::NU]);
            generated.shift();
            progress.set(k + 1);
        })?;
    }
    Ok(row)
}

/// The model loop (see the module docs): `steps` instances of `P`, each handed to
/// `observe(step, params, u0)`, which writes the control the plant applies.
///
/// # Errors
/// A spec with an end-effector task whose kinematics do not evaluate, or a plant state that is not
/// finite.
pub(crate) fn model_loop<P: Ocp>(
    problem: &mpc_spec::Problem,
    steps: usize,
    mut observe: impl FnMut(usize, &Params<'_>, &mut [f64]),
) -> Result<(), String> {
    let (n, nx, nu, nw, d) = (P::N, P::NX, P::NU, P::NW, P::OBS_DIM);
    let dt = P::DT;
    // Home posture: 0 for each state, inside its bounds by a tenth of their range.
    let home: Vec<f64> = (0..nx)
        .map(|i| {
            let (lo, hi) = (P::W_LOWER[i], P::W_UPPER[i]);
            match (lo.is_finite(), hi.is_finite()) {
                (true, true) => 0.0f64.clamp(lo + 0.1 * (hi - lo), hi - 0.1 * (hi - lo)),
                (true, false) => lo.max(0.0) + 0.1,
                (false, true) => hi.min(0.0) - 0.1,
                (false, false) => 0.0,
            }
        })
        .collect();
    let mobile = P::STATE_NAMES.get(..2) == Some(&["x", "y"][..]);
    // Base reference speed: 0.3 m/s, or half the first control's limit if it is lower.
    let limit = P::W_UPPER.get(nx).copied().filter(|v| v.is_finite() && *v > 0.0).unwrap_or(f64::INFINITY);
    let speed = 0.3f64.min(0.5 * limit);
    let ee = match P::NT {
        0 => None,
        _ => Some(
            crate::fk::EndEffector::new(problem).ok_or("error: the spec's end-effector does not evaluate")?,
        ),
    };
    // Obstacle points: beside the base's path, alternately left and right, at 0.6 m (a mobile
    // base), or on a ring of 0.6 m around the origin (a fixed one); 0.5 m up for 3-D points.
    let mut obstacles = vec![0.0; P::NOBS * (n + 1) * d];
    for j in 0..P::NOBS {
        let (x, y) = if mobile {
            (0.6 + 0.4 * j as f64, if j % 2 == 0 { 0.6 } else { -0.6 })
        } else {
            let a = std::f64::consts::TAU * j as f64 / P::NOBS as f64;
            (0.6 * a.cos(), 0.6 * a.sin())
        };
        for k in 0..=n {
            let o = &mut obstacles[(j * (n + 1) + k) * d..(j * (n + 1) + k + 1) * d];
            o[0] = x;
            o[1] = y;
            if d == 3 {
                o[2] = 0.5;
            }
        }
    }
    let mut x = home.clone();
    let mut xref = vec![0.0; (n + 1) * nx];
    let mut targets = vec![0.0; (n + 1) * P::NT];
    let (mut u0, mut w, mut p) = (vec![0.0; nu], vec![0.0; nw], vec![0.0; P::NP]);
    let (mut phi, mut g) = (vec![0.0; nx], vec![0.0; P::NG]);
    for step in 0..steps {
        let t = step as f64 * dt;
        for k in 0..=n {
            let tk = t + k as f64 * dt;
            let r = &mut xref[k * nx..(k + 1) * nx];
            r.copy_from_slice(&home);
            if mobile {
                r[0] = speed * tk;
            }
            if let Some(ee) = &ee {
                let e = ee.pose(r);
                let off = [1.0 - (0.6 * tk).cos(), (0.6 * tk).sin(), 0.5 * (0.4 * tk).sin()];
                let tg = &mut targets[k * 7..(k + 1) * 7];
                for c in 0..3 {
                    tg[c] = e[c] + 0.15 * off[c];
                }
                tg[3..].copy_from_slice(&e[3..]);
            }
        }
        let params = Params { x0: &x, xref: &xref, obstacles: &obstacles, targets: &targets };
        observe(step, &params, &mut u0);
        // The plant: the model's own dynamics, without slack.
        w[..nx].copy_from_slice(&x);
        w[nx..nx + nu].copy_from_slice(&u0);
        w[nx + nu..].iter_mut().for_each(|v| *v = 0.0);
        stage_params::<P>(&params, P::TUNING_DEFAULTS, 0, &mut p);
        P::stage_values(&w, &p, &mut phi, &mut g);
        if !phi.iter().all(|v| v.is_finite()) {
            return Err(format!("error: the model loop's state is not finite at step {step}"));
        }
        x.copy_from_slice(&phi);
    }
    Ok(())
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

/// `a[i] / b[i]` per step.
fn ratios(a: &[f64], b: &[f64]) -> Vec<f64> {
    a.iter().zip(b).map(|(a, b)| a / b).collect()
}

/// A ratio's median and p10–p90.
fn spread(r: &[f64]) -> String {
    format!("{:.1}x (p10 {:.1}x, p90 {:.1}x)", pct(r, 50.0), pct(r, 10.0), pct(r, 90.0))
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

/// Each row's generic/generated ratio decomposed per step: kernels, Clarabel's set-up, the
/// share of the tapes, and the estimate with generated kernels.
fn decomposition(rows: &[Row]) {
    for r in rows {
        if r.generic.times.is_empty() {
            continue;
        }
        let gen = &r.generated.times;
        let (base, tuned) = (&r.generic.times, &r.tuned.times);
        let kernel = ratios(&r.kernel_tape, &r.kernel_generated);
        // The tuned generic solve with its tape time divided by the kernel ratio of the step:
        // what generated kernels alone would leave of it (an estimate from measured parts).
        let with_generated_kernels: Vec<f64> = (0..tuned.len())
            .map(|i| tuned[i] * (1.0 - r.tuned.eval_share[i] * (1.0 - 1.0 / kernel[i])) / gen[i])
            .collect();
        outln!();
        outln!("{} (N = {}): the ratio decomposed, per step (same instance), median (p10, p90)", r.name, r.n);
        outln!(
            "  kernels, ns per stage evaluation (values + Jacobians + Lagrangian Hessian): generated {:.0} ({:.0}, {:.0}), tape {:.0} ({:.0}, {:.0})",
            pct(&r.kernel_generated, 50.0),
            pct(&r.kernel_generated, 10.0),
            pct(&r.kernel_generated, 90.0),
            pct(&r.kernel_tape, 50.0),
            pct(&r.kernel_tape, 10.0),
            pct(&r.kernel_tape, 90.0)
        );
        outln!("  kernel ratio tape/generated (code generation, same functions):  {}", spread(&kernel));
        outln!(
            "  generic solver, today's / tuned configuration (Clarabel set-up): {}",
            spread(&ratios(base, tuned))
        );
        outln!(
            "  generic tuned: share of its solve time in the tapes:             {:.1}% (p10 {:.1}%, p90 {:.1}%)",
            100.0 * pct(&r.tuned.eval_share, 50.0),
            100.0 * pct(&r.tuned.eval_share, 10.0),
            100.0 * pct(&r.tuned.eval_share, 90.0)
        );
        outln!(
            "  whole solve, generic tuned / generated:                          {}",
            spread(&ratios(tuned, gen))
        );
        outln!(
            "  whole solve, generic today's / generated:                        {}",
            spread(&ratios(base, gen))
        );
        outln!(
            "  estimate, generic tuned with generated kernels / generated (the algorithm's share): {}",
            spread(&with_generated_kernels)
        );
        outln!(
            "{:<15} {:>3} speedup generic/generated per step: median {:.0}x (p10 {:.0}x, p90 {:.0}x), today's configuration",
            r.name,
            r.n,
            pct(&ratios(base, gen), 50.0),
            pct(&ratios(base, gen), 10.0),
            pct(&ratios(base, gen), 90.0)
        );
    }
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
    let mut choices = None;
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
        choices.get_or_insert(mpc_sim::metrics::SolverChoices::of(&config));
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
    let instances = rows.first().map_or("", |r| r.instances);
    outln!(
        "generated vs generic solver ({}), on {instances}, every solver on the same instance, interleaved step by step; 2-core machine, shared and noisy",
        crate::shown(&spec)
    );
    if let Some(c) = choices {
        outln!("the generated solver's loop: {c}");
    }
    if !args.set.is_empty() {
        let set: Vec<String> = args.set.iter().map(|(n, v)| format!("{n} = {v}")).collect();
        outln!("run-time values set for every solver (--set): {}", set.join(", "));
    }
    outln!(
        "{:<15} {:>3} {:<13} {:>10} {:>10} {:>10} {:>10} {:>9} {:>9} {:>9} {:>15} {:>15}",
        "problem",
        "N",
        "solver",
        "median ms",
        "p90 ms",
        "p99 ms",
        "max ms",
        "iter med",
        "iter max",
        "allocs",
        "dJ/J med/max",
        "|dU| med/max"
    );
    for r in &rows {
        for (label, s) in [("generated", &r.generated), ("generic", &r.generic), ("generic tuned", &r.tuned)]
        {
            if s.times.is_empty() {
                continue;
            }
            let agreement = if s.objective_rel.is_empty() {
                String::new()
            } else {
                format!(
                    "{:>7.1e}/{:<7.1e} {:>7.1e}/{:<7.1e}",
                    pct(&s.objective_rel, 50.0),
                    max(&s.objective_rel),
                    pct(&s.u_diff, 50.0),
                    max(&s.u_diff)
                )
            };
            outln!(
                "{:<15} {:>3} {:<13} {:>10.3} {:>10.3} {:>10.3} {:>10.3} {:>9} {:>9} {:>9.1} {}{}",
                r.name,
                r.n,
                label,
                pct(&s.times, 50.0) * 1e3,
                pct(&s.times, 90.0) * 1e3,
                pct(&s.times, 99.0) * 1e3,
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
    }
    decomposition(&rows);
    outln!();
    outln!(
        "allocs: allocations per solve, median (the generated solver's must be 0); dJ/J and |dU|: each generic"
    );
    outln!(
        "configuration against the generated solver on the same instance, at the spec's tolerance (objective relative, U absolute)"
    );
    Ok(())
}
