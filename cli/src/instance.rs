//! Instance and solution files (JSON), as `docs/formats.md` defines them, and one solve
//! of an instance with a compiled problem.
//!
//! Layouts: arrays follow the spec's order of states and controls; `obstacles` is
//! `[n_obs][N+1][D]` (D = 2 or 3, the spec's `obstacles.dimension`; fewer obstacles than n_obs
//! are padded as inactive, and `[1][D]` stands for every stage); `targets` is `[N+1][7]` (or
//! `[1][7]` for the whole horizon);
//! `cbf_slack` is `[NG][M]` (NG = n_obs x bodies, obstacle-major, `[n_obs][M]` for one body) in
//! files and `[M][NG]` (stage-major) inside the solver, so it is transposed on the way in and out.

use serde::{Deserialize, Serialize};

use mpc_runtime::solver::{Guess, MuStrategy, Params, Preset, Report, Settings, Solver, Status, WarmStart};
use mpc_runtime::Ocp;

/// An instance file. Unknown fields are ignored.
#[derive(Debug, Clone, Deserialize)]
pub struct InstanceFile {
    /// Measured state.
    pub x0: Vec<f64>,
    /// Reference states for stages 0..=N.
    pub xref: Vec<Vec<f64>>,
    /// Obstacle points per obstacle and stage (`[x, y]`, or `[x, y, z]` for a 3-D spec).
    pub obstacles: Vec<Vec<Vec<f64>>>,
    /// End-effector target poses `[x, y, z, qw, qx, qy, qz]` for stages 0..=N (specs with an
    /// `end_effector` task only).
    #[serde(default)]
    pub targets: Option<Vec<Vec<f64>>>,
    /// Optional initial guess.
    #[serde(default)]
    pub warm_start: Option<WarmStartFile>,
    /// Horizon, checked against the compiled problem when present.
    #[serde(rename = "N", default)]
    pub n: Option<usize>,
    /// States, checked when present.
    #[serde(default)]
    pub nx: Option<usize>,
    /// Controls, checked when present.
    #[serde(default)]
    pub nu: Option<usize>,
    /// Obstacles, checked when present.
    #[serde(default)]
    pub n_obs: Option<usize>,
    /// CBF stages, checked when present.
    #[serde(rename = "M_CBF", default)]
    pub m_cbf: Option<usize>,
}

/// The optional initial guess of an instance (any subset).
#[derive(Debug, Clone, Default, Deserialize)]
pub struct WarmStartFile {
    /// States.
    #[serde(rename = "X", default)]
    pub x: Option<Vec<Vec<f64>>>,
    /// Controls.
    #[serde(rename = "U", default)]
    pub u: Option<Vec<Vec<f64>>>,
    /// Dynamics slacks.
    #[serde(default)]
    pub slack_dyn: Option<Vec<Vec<f64>>>,
    /// CBF slacks, obstacle-major.
    #[serde(default)]
    pub cbf_slack: Option<Vec<Vec<f64>>>,
}

/// A solution file.
#[derive(Debug, Clone, Serialize)]
pub struct SolutionFile {
    /// State trajectory.
    #[serde(rename = "X")]
    pub x: Vec<Vec<f64>>,
    /// Control trajectory; `U[0]` is the command.
    #[serde(rename = "U")]
    pub u: Vec<Vec<f64>>,
    /// Dynamics slacks (empty rows when the spec has none).
    pub slack_dyn: Vec<Vec<f64>>,
    /// CBF slacks, obstacle-major `[n_obs][M]` (rows of `NG` when there are several clearance points).
    pub cbf_slack: Vec<Vec<f64>>,
    /// The clearance rows' slacks past the CBF stages, `[bodies][N - M]` (absent without them).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub clearance_slack: Vec<Vec<f64>>,
    /// J as the seed writes it.
    pub objective: f64,
    /// converged, acceptable, iteration limit, time limit, locally infeasible, invalid input,
    /// numerical error.
    pub status: String,
    /// Iterations of the (first) solve.
    pub iterations: usize,
    /// Wall time of the solve call (the first one; see `solve_time_median_s` with `--repeat`).
    pub solve_time_s: f64,
    /// Median over the `--repeat` solves, when asked for.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub solve_time_median_s: Option<f64>,
    /// Final residuals.
    pub kkt: KktFile,
    /// Which compiled problem solved it.
    pub solver: String,
    /// States of `x0` outside their position bounds, whose bounds the generated solver relaxed
    /// to what their rate limits recover (absent for the generic backend, which does not).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub x0_outside: Option<usize>,
    /// Restoration phases of the generated solver's solve (absent for the generic backend).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub restorations: Option<usize>,
    /// The objective scale `s_f` of the generated solver's solve (IPOPT's gradient-based
    /// scaling; 1 unless the objective's gradient at the start exceeded 1e4; absent for the
    /// generic backend). The dual and complementarity residuals are the scaled problem's.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub objective_scale: Option<f64>,
    /// The smallest clearance the plan predicts over every stage `0..=N`, body and obstacle point
    /// (m; absent without obstacles): the CBF rows reach only the first `cbf_stages`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub plan_clearance_min_m: Option<f64>,
    /// The stage of `plan_clearance_min_m`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub plan_clearance_min_stage: Option<usize>,
    /// Its body: a base point's name, or `sphere <i> (<link>)`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub plan_clearance_min_body: Option<String>,
    /// The smallest predicted clearance over the stages the CBF rows reach, `0..=M` (m).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cbf_clearance_min_m: Option<f64>,
}

/// Final KKT residuals and their scaling.
#[derive(Debug, Clone, Serialize)]
pub struct KktFile {
    /// Constraint violation (unscaled, infinity norm).
    pub primal: f64,
    /// Stationarity, scaled by `s_d`.
    pub dual: f64,
    /// Complementarity, scaled by `s_c`.
    pub complementarity: f64,
    /// How the residuals are scaled.
    pub scaling: String,
}

/// The name a status has in solution files.
pub fn status_name(s: Status) -> &'static str {
    match s {
        Status::Converged => "converged",
        Status::Acceptable => "acceptable",
        Status::IterationLimit => "iteration limit",
        Status::TimeLimit => "time limit",
        Status::LocallyInfeasible => "locally infeasible",
        Status::InvalidInput => "invalid input",
        Status::NumericalError => "numerical error",
        Status::RealTimeIteration => "real-time iteration",
        Status::RealTimeIterationPoor => "poor real-time iteration",
    }
}

fn check_size(errors: &mut Vec<String>, what: &str, found: Option<usize>, compiled: usize) {
    if let Some(f) = found {
        if f != compiled {
            errors
                .push(format!("the instance has {what} = {f} but the compiled spec has {what} = {compiled}"));
        }
    }
}

fn rows(errors: &mut Vec<String>, what: &str, v: &[Vec<f64>], n_rows: usize, n_cols: usize) -> Vec<f64> {
    if v.len() != n_rows {
        errors.push(format!("`{what}` has {} rows, expected {n_rows}", v.len()));
    }
    for (i, r) in v.iter().enumerate() {
        if r.len() != n_cols {
            errors.push(format!("`{what}[{i}]` has {} entries, expected {n_cols}", r.len()));
            break;
        }
    }
    v.iter().flatten().copied().collect()
}

/// [`rows`], where one row stands for all `n_rows` (`[1][n_cols]`: the same on every stage).
fn rows_or_one(
    errors: &mut Vec<String>,
    what: &str,
    v: &[Vec<f64>],
    n_rows: usize,
    n_cols: usize,
) -> Vec<f64> {
    match v {
        [_] if n_rows > 1 => {
            let flat = rows(errors, what, v, 1, n_cols);
            (0..n_rows).flat_map(|_| flat.iter().copied()).collect()
        }
        _ if v.len() != n_rows && n_rows > 1 => {
            errors.push(format!(
                "`{what}` has {} rows, expected {n_rows} (one per stage) or 1 (the same on every stage)",
                v.len()
            ));
            // The rows' own lengths are checked as well: every error of the file at once.
            rows(errors, what, v, v.len(), n_cols)
        }
        _ => rows(errors, what, v, n_rows, n_cols),
    }
}

/// One error per target row whose quaternion `[qw, qx, qy, qz]` (entries 3..7) is not of unit
/// norm within the solver's tolerance (`| |q|^2 - 1 | <= 1e-6`), naming the row.
fn unit_quaternions(errors: &mut Vec<String>, targets: &[Vec<f64>]) {
    use mpc_runtime::math::QUATERNION_NORM_TOLERANCE as TOL;
    for (k, t) in targets.iter().enumerate().filter(|(_, t)| t.len() == 7) {
        let n2: f64 = t[3..].iter().map(|q| q * q).sum();
        let unit = (n2 - 1.0).abs() <= TOL;
        if !unit {
            errors.push(format!(
                "`targets[{k}]`: the quaternion [qw, qx, qy, qz] = {:?} has norm {}, not 1 (|q|^2 must be within {TOL:e} of 1; divide it by its norm)",
                &t[3..],
                n2.sqrt()
            ));
            if errors.len() > 20 {
                return;
            }
        }
    }
}

/// Sizes an instance is checked against.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Dims {
    /// Horizon.
    pub n: usize,
    /// States.
    pub nx: usize,
    /// Controls.
    pub nu: usize,
    /// Dynamics slacks per stage.
    pub ns: usize,
    /// Obstacles.
    pub nobs: usize,
    /// Soft rows per stage.
    pub ng: usize,
    /// CBF stages.
    pub m: usize,
    /// Clearance rows per stage past the CBF stages.
    pub ng_tail: usize,
    /// Coordinates per obstacle point.
    pub obs_dim: usize,
    /// End-effector target parameters per stage (7 or 0).
    pub nt: usize,
}

impl Dims {
    /// The CBF rows of the whole horizon (`M x NG`): the first entries of the solvers' sigma.
    pub fn cbf_rows(&self) -> usize {
        self.m.min(self.n) * self.ng
    }

    /// The soft rows of the whole horizon: the CBF rows, then `(N - M) x NG_TAIL` clearance rows.
    pub fn soft_rows(&self) -> usize {
        self.cbf_rows() + (self.n - self.m.min(self.n)) * self.ng_tail
    }

    /// The sizes of a compiled problem.
    pub fn of<P: Ocp>() -> Dims {
        Dims {
            n: P::N,
            nx: P::NX,
            nu: P::NU,
            ns: P::NS,
            nobs: P::NOBS,
            ng: P::NG,
            m: P::M,
            ng_tail: P::NG_TAIL,
            obs_dim: P::OBS_DIM,
            nt: P::NT,
        }
    }

    /// The sizes of a problem known at run time.
    pub fn of_sizes(s: &mpc_codegen::ocp::Sizes) -> Dims {
        Dims {
            n: s.n,
            nx: s.nx,
            nu: s.nu,
            ns: s.ns,
            nobs: s.nobs,
            ng: s.ng,
            m: s.m,
            ng_tail: s.ng_tail,
            obs_dim: s.obs_dim,
            nt: s.nt,
        }
    }
}

/// A warm start in the solver's flat layouts: X, U, dynamics slacks, sigma (`[M][NG]`).
pub type FlatWarm = (Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>);

/// The instance's data in the solver's flat layouts.
#[derive(Debug, Clone, Default)]
pub struct FlatInstance {
    /// x0.
    pub x0: Vec<f64>,
    /// xref, stage-major.
    pub xref: Vec<f64>,
    /// Obstacles `[NOBS][N+1][OBS_DIM]`.
    pub obstacles: Vec<f64>,
    /// End-effector targets `[N+1][7]` (empty without a task).
    pub targets: Vec<f64>,
    /// Warm start, if the file has one.
    pub warm: Option<FlatWarm>,
}

impl InstanceFile {
    /// The obstacles, `n_obs x (N+1) x D`: each given one as `[N+1][D]` or `[1][D]` (the same
    /// point on every stage); the rest, when fewer are given than the spec's `n_obs`, inactive
    /// padding as the perception pipeline writes it: a point `PAD_DISTANCE` (1 km) ahead of
    /// `x0`'s base position (of the origin for a fixed base), whose CBF rows never bind.
    fn obstacles_padded(&self, e: &mut Vec<String>, d: Dims) -> Vec<f64> {
        let mut obstacles = Vec::with_capacity(d.nobs * (d.n + 1) * d.obs_dim);
        for (j, o) in self.obstacles.iter().enumerate().take(d.nobs) {
            obstacles.extend(rows_or_one(e, &format!("obstacles[{j}]"), o, d.n + 1, d.obs_dim));
        }
        let moving = d.nx >= 3 && self.x0.len() >= 2;
        let mut pad = vec![0.0; d.obs_dim];
        if let Some(p) = pad.get_mut(..2) {
            p.copy_from_slice(&if moving { [self.x0[0], self.x0[1]] } else { [0.0, 0.0] });
        }
        if let Some(x) = pad.first_mut() {
            *x += mpc_runtime::perception::PAD_DISTANCE;
        }
        for _ in self.obstacles.len()..d.nobs {
            for _ in 0..=d.n {
                obstacles.extend(&pad);
            }
        }
        obstacles
    }

    /// Checks every size against `P` and flattens; all problems are reported at once.
    ///
    /// # Errors
    /// One line per mismatch.
    pub fn flatten(&self, d: Dims) -> Result<FlatInstance, Vec<String>> {
        let mut e = Vec::new();
        check_size(&mut e, "N", self.n, d.n);
        check_size(&mut e, "nx", self.nx, d.nx);
        check_size(&mut e, "nu", self.nu, d.nu);
        if let Some(k) = self.n_obs.filter(|&k| k != d.nobs && k != self.obstacles.len()) {
            e.push(format!(
                "the instance has n_obs = {k} but {} obstacles, and the compiled spec has n_obs = {}",
                self.obstacles.len(),
                d.nobs
            ));
        }
        check_size(&mut e, "M_CBF", self.m_cbf, d.m);
        if self.x0.len() != d.nx {
            e.push(format!("`x0` has {} entries, expected nx = {}", self.x0.len(), d.nx));
        }
        let xref = rows_or_one(&mut e, "xref", &self.xref, d.n + 1, d.nx);
        if self.obstacles.len() > d.nobs {
            e.push(format!(
                "`obstacles` has {} obstacles, more than the spec's n_obs = {}",
                self.obstacles.len(),
                d.nobs
            ));
        }
        let obstacles = self.obstacles_padded(&mut e, d);
        let targets = match (&self.targets, d.nt) {
            (Some(t), nt) if nt > 0 => {
                let flat = rows_or_one(&mut e, "targets", t, d.n + 1, nt);
                unit_quaternions(&mut e, t);
                flat
            }
            (None, nt) if nt > 0 => {
                e.push(format!(
                    "the spec has an end-effector task: the instance needs `targets` [{}][{nt}]",
                    d.n + 1
                ));
                Vec::new()
            }
            (Some(_), _) => {
                e.push(
                    "`targets` is given, but the spec has no `end_effector` task to track them: remove `targets`, or add an `end_effector` to the spec".into(),
                );
                Vec::new()
            }
            (None, _) => Vec::new(),
        };
        let warm = self.warm_start.as_ref().map(|w| {
            let x = match &w.x {
                Some(x) => rows(&mut e, "warm_start.X", x, d.n + 1, d.nx),
                None => self.x0.iter().copied().cycle().take((d.n + 1) * d.nx).collect(),
            };
            let u = match &w.u {
                Some(u) => rows(&mut e, "warm_start.U", u, d.n, d.nu),
                None => vec![0.0; d.n * d.nu],
            };
            let s = match &w.slack_dyn {
                Some(s) if d.ns > 0 => rows(&mut e, "warm_start.slack_dyn", s, d.n, d.ns),
                _ => Vec::new(),
            };
            let sigma = match &w.cbf_slack {
                Some(c) if d.ng > 0 => {
                    let obstacle_major = rows(&mut e, "warm_start.cbf_slack", c, d.ng, d.m);
                    if obstacle_major.len() == d.ng * d.m {
                        // The clearance rows past the CBF stages start feasible (0).
                        let mut sigma = transpose(&obstacle_major, d.ng, d.m);
                        sigma.resize(d.soft_rows(), 0.0);
                        sigma
                    } else {
                        Vec::new()
                    }
                }
                _ => Vec::new(),
            };
            (x, u, s, sigma)
        });
        if e.is_empty() {
            Ok(FlatInstance { x0: self.x0.clone(), xref, obstacles, targets, warm })
        } else {
            Err(e)
        }
    }
}

/// `rows x cols` row-major to `cols x rows` row-major.
pub fn transpose(v: &[f64], rows: usize, cols: usize) -> Vec<f64> {
    let mut out = vec![0.0; v.len()];
    for r in 0..rows {
        for c in 0..cols {
            out[c * rows + r] = v[r * cols + c];
        }
    }
    out
}

/// The trajectories and figures of one solve, in the solver's flat layouts.
pub struct Outcome<'a> {
    /// States, stage-major.
    pub x: &'a [f64],
    /// Controls, stage-major.
    pub u: &'a [f64],
    /// Dynamics slacks, stage-major.
    pub slack: &'a [f64],
    /// CBF slacks, `[M][NG]` stage-major.
    pub sigma: &'a [f64],
    /// J.
    pub objective: f64,
    /// Status name.
    pub status: &'static str,
    /// Iterations.
    pub iterations: usize,
    /// Solve time of the first solve (s).
    pub solve_time: f64,
    /// Median over repeats (s).
    pub median: Option<f64>,
    /// Residuals.
    pub kkt: KktFile,
    /// Which solver.
    pub solver: String,
    /// `Report::x0_outside` (generated backend only).
    pub x0_outside: Option<usize>,
    /// `Report::restorations` (generated backend only).
    pub restorations: Option<usize>,
    /// `Report::objective_scale` (generated backend only).
    pub objective_scale: Option<f64>,
}

/// Builds the solution file of an outcome.
pub fn solution_file(d: Dims, o: Outcome<'_>) -> SolutionFile {
    let chunk = |v: &[f64], n: usize| -> Vec<Vec<f64>> {
        if n == 0 {
            Vec::new()
        } else {
            v.chunks(n).map(<[f64]>::to_vec).collect()
        }
    };
    let sigma = if d.ng > 0 && o.sigma.len() == d.soft_rows() {
        chunk(&transpose(&o.sigma[..d.cbf_rows()], d.m, d.ng), d.m)
    } else {
        Vec::new()
    };
    let tail_stages = d.n - d.m.min(d.n);
    let clearance = if d.ng_tail > 0 && o.sigma.len() == d.soft_rows() {
        chunk(&transpose(&o.sigma[d.cbf_rows()..], tail_stages, d.ng_tail), tail_stages)
    } else {
        Vec::new()
    };
    SolutionFile {
        x: chunk(o.x, d.nx),
        u: chunk(o.u, d.nu),
        slack_dyn: if d.ns > 0 { chunk(o.slack, d.ns) } else { vec![Vec::new(); d.n] },
        cbf_slack: sigma,
        clearance_slack: clearance,
        objective: o.objective,
        status: o.status.to_string(),
        iterations: o.iterations,
        solve_time_s: o.solve_time,
        solve_time_median_s: o.median,
        kkt: o.kkt,
        solver: o.solver,
        x0_outside: o.x0_outside,
        restorations: o.restorations,
        objective_scale: o.objective_scale,
        plan_clearance_min_m: None,
        plan_clearance_min_stage: None,
        plan_clearance_min_body: None,
        cbf_clearance_min_m: None,
    }
}

fn median(mut times: Vec<f64>) -> Option<f64> {
    times.sort_by(f64::total_cmp);
    (!times.is_empty()).then(|| times[times.len() / 2])
}

/// The run-time solver settings of `solve` and `bench` from the command line (`--mu-strategy`,
/// `--tol`, `--max-iter`, `--time-limit`); `None` keeps the spec's value.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SolveOptions {
    /// The generated solver's barrier strategy for every solve (`None`: the preset's).
    pub mu_strategy: Option<MuStrategy>,
    /// The generated solver's preset ([`Settings::with_preset`]).
    pub preset: Preset,
    /// The generic backend in its tuned configuration (`GenericConfig::Tuned`) instead of
    /// today's (`GenericConfig::Baseline`).
    pub generic_tuned: bool,
    /// Convergence tolerance.
    pub tolerance: Option<f64>,
    /// Iteration limit.
    pub max_iterations: Option<usize>,
    /// Wall-clock limit of one solve (s).
    pub time_limit: Option<f64>,
    /// Run-time values set before the solve (`--set NAME=VALUE`), checked by
    /// `mpc_cli`'s `check_tuning` against the spec first.
    pub tuning: Vec<(String, f64)>,
}

impl SolveOptions {
    /// The generated solver's settings with these options applied.
    pub fn apply(&self, s: Settings) -> Settings {
        let mut s = s.with_preset(self.preset);
        if let Some(m) = self.mu_strategy {
            // One strategy for every solve, the cold ones included.
            (s.mu_strategy, s.cold_mu_strategy) = (m, None);
        }
        if let Some(t) = self.tolerance {
            s = s.with_tolerance(t);
        }
        if let Some(m) = self.max_iterations {
            s.max_iterations = m;
        }
        if let Some(t) = self.time_limit {
            s.time_limit = t;
        }
        s
    }

    /// The generic solver with these options applied: its settings (it has no time limit: its
    /// QPs run to their own iteration limit) and the run-time values (`--set`), as the generated
    /// solver gets them, so that both solve the same problem.
    ///
    /// # Errors
    /// A run-time value the problem does not have, or out of its range.
    #[cfg(feature = "generic")]
    pub fn apply_generic(&self, g: &mut mpc_generic::GenericSolver) -> Result<(), String> {
        let s = &mut g.settings;
        if let Some(t) = self.tolerance {
            s.tolerance = t;
        }
        if let Some(m) = self.max_iterations {
            s.max_iterations = m;
        }
        if self.generic_tuned {
            s.config = mpc_generic::GenericConfig::Tuned;
        }
        for (name, value) in &self.tuning {
            g.set_tuning(name, *value).map_err(|e| format!("`--set {name}={value}`: {e}"))?;
        }
        Ok(())
    }
}

/// Solves an instance with the compiled problem `P`, `1 + repeat` times from the same start,
/// with the barrier strategy `mu_strategy`.
///
/// # Errors
/// The instance's size mismatches, or invalid solver settings.
pub fn solve<P: Ocp>(
    inst: &InstanceFile,
    repeat: usize,
    options: &SolveOptions,
) -> Result<SolutionFile, Vec<String>> {
    let d = Dims::of::<P>();
    let flat = inst.flatten(d)?;
    let settings = options.apply(Settings::for_problem::<P>());
    let mut solver = Solver::<P>::new(settings).map_err(|e| vec![e.to_string()])?;
    for (name, value) in &options.tuning {
        solver.set_tuning(name, *value).map_err(|e| vec![format!("`--set {name}={value}`: {e}")])?;
    }
    let params =
        Params { x0: &flat.x0, xref: &flat.xref, obstacles: &flat.obstacles, targets: &flat.targets };
    let warm = || match &flat.warm {
        Some((x, u, s, sigma)) => WarmStart::Guess(Guess { x, u, slack: s, sigma, lam: &[] }),
        None => WarmStart::Cold,
    };
    let report: Report = solver.solve(&params, warm());
    let solution = solver.solution().clone();
    let times = (0..repeat).map(|_| solver.solve(&params, warm()).solve_time).collect();
    Ok(solution_file(
        d,
        Outcome {
            x: &solution.x,
            u: &solution.u,
            slack: &solution.slack,
            sigma: &solution.sigma,
            objective: report.objective,
            status: status_name(report.status),
            iterations: report.iterations,
            solve_time: report.solve_time,
            median: median(times),
            kkt: KktFile {
                primal: report.kkt.primal,
                dual: report.kkt.dual,
                complementarity: report.kkt.complementarity,
                scaling: format!(
                    "primal unscaled (inf-norm of dynamics and CBF residuals); dual = ||grad L||_inf / s_d (s_d = {:.3}); complementarity = max |z s| / s_c (s_c = {:.3}); IPOPT's s_d, s_c with s_max = 100; of the objective scaled by s_f = {:.3e}",
                    report.kkt.s_d, report.kkt.s_c, report.objective_scale
                ),
            },
            solver: format!("generated `{}`", P::NAME),
            x0_outside: Some(report.x0_outside),
            restorations: Some(report.restorations),
            objective_scale: Some(report.objective_scale),
        },
    ))
}

/// Solves an instance with the generic (Clarabel SQP) backend, `1 + repeat` times, in the
/// configuration `options` chooses (tuned: the repeats reuse the first solve's Clarabel solver).
///
/// # Errors
/// The instance's size mismatches.
#[cfg(feature = "generic")]
pub fn solve_generic(
    problem: &mpc_spec::Problem,
    inst: &InstanceFile,
    repeat: usize,
    options: &SolveOptions,
) -> Result<SolutionFile, Vec<String>> {
    use mpc_generic::{GenericSolver, GenericStatus, Guess as GGuess, WarmStart as GWarm};
    let mut solver = GenericSolver::new(problem);
    options.apply_generic(&mut solver).map_err(|e| vec![e])?;
    let d = Dims::of_sizes(&solver.sizes());
    let flat = inst.flatten(d)?;
    if !solver.set_targets(&flat.targets) {
        return Err(vec!["`targets`: every quaternion must be finite and of unit norm".into()]);
    }
    let warm = || {
        flat.warm.as_ref().map(|(x, u, s, sigma)| GWarm::Guess(GGuess { x, u, slacks: s, sigma, duals: &[] }))
    };
    let report = solver.solve(&flat.x0, &flat.xref, &flat.obstacles, warm());
    let (x, u, slack, sigma) =
        (solver.x().to_vec(), solver.u().to_vec(), solver.slacks().to_vec(), solver.sigma().to_vec());
    let times =
        (0..repeat).map(|_| solver.solve(&flat.x0, &flat.xref, &flat.obstacles, warm()).solve_time).collect();
    let status = match report.status {
        GenericStatus::Converged => "converged",
        GenericStatus::IterationLimit => "iteration limit",
        GenericStatus::Infeasible => "locally infeasible",
        GenericStatus::NumericalError => "numerical error",
        GenericStatus::InvalidInput => "invalid input",
    };
    Ok(solution_file(
        d,
        Outcome {
            x: &x,
            u: &u,
            slack: &slack,
            sigma: &sigma,
            objective: report.objective,
            status,
            iterations: report.iterations,
            solve_time: report.solve_time,
            median: median(times),
            kkt: KktFile {
                primal: report.kkt.primal,
                dual: report.kkt.stationarity,
                complementarity: report.kkt.complementarity,
                scaling: "generic SQP: primal unscaled; dual and complementarity scaled by IPOPT's s_d, s_c (s_max = 100)".into(),
            },
            solver: if options.generic_tuned { "generic (Clarabel SQP, tuned)" } else { "generic (Clarabel SQP)" }
                .into(),
            x0_outside: None,
            restorations: None,
            objective_scale: None,
        },
    ))
}
