//! Settings, parameters, warm starts and results of the interior-point solver.

use alloc::vec::Vec;

use crate::problem::Ocp;

/// Settings of [`Solver`](super::Solver). [`Settings::for_problem`] gives the defaults: the
/// tolerances and limits from the spec's [`Ocp::DEFAULTS`], the barrier and line-search
/// parameters IPOPT's unless noted, and the warm-start choices that measured best on every
/// reference closed loop ([`ShiftPolicy::HoldTail`], [`WarmStep::PerComponent`]).
/// [`Settings::seed_compatible`] is the seed's behaviour, as before they became the defaults
/// (docs/solver.md, "Defaults and presets").
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Settings {
    /// Convergence tolerance: "converged" means every scaled KKT residual is `<=` this.
    pub tolerance: f64,
    /// Tolerance of the `Acceptable` status, used when a limit is hit.
    pub acceptable_tolerance: f64,
    /// Iteration limit (Newton steps).
    pub max_iterations: usize,
    /// Wall-time limit of one solve in seconds, checked once per iteration.
    pub time_limit: f64,
    /// Initial barrier parameter of a cold start.
    pub mu_init: f64,
    /// Initial barrier parameter when warm starting from a previous solution (primal and dual).
    /// [`Settings::for_problem`] sets it to the smallest barrier parameter, `tolerance / 10`, at
    /// which the previous solve ended: its shifted iterate is already close to the central path
    /// there, a larger `mu` would first pull it away from the boundary only to bring it back (in
    /// the demo's closed loop with the seed's spec, 1e-3 took a median of 5 Newton steps per
    /// cycle, `tolerance / 10` takes 3), and a warm solve ends at the same `mu` as a cold one.
    pub warm_mu_init: f64,
    /// How the barrier parameter moves (see [`MuStrategy`]).
    pub mu_strategy: MuStrategy,
    /// The barrier strategy of a solve that starts cold (no previous solution and no
    /// multipliers: a closed loop's first cycle, a one-shot solve from nothing or from a primal
    /// guess); `None` (the default): [`Settings::mu_strategy`]. Warm-started solves, and the
    /// restorations within them, keep `mu_strategy`. `Some(MuStrategy::Adaptive)` with the
    /// `Monotone` `mu_strategy` takes each kind of solve the strategy that suits it: on the demo
    /// loops the cold first cycle took 6 Newton steps instead of 10, and one-shot solves from a
    /// primal guess 9 instead of 14 (see docs/benchmarks.md, "Cold starts"). Not the default:
    /// on the hostile instances of `tests/tests/solver_hostile.rs` it leaves one at the
    /// iteration limit where the monotone update converges on all, and on a whole-body fixture
    /// of `tests/tests/solver_crosscheck_wholebody.rs` (`13_loop_c3`) it finds another local
    /// optimum than IPOPT (docs/solver.md, "Defaults and presets").
    pub cold_mu_strategy: Option<MuStrategy>,
    /// How [`Solver::shift`](super::Solver::shift) moves the previous solution for the next
    /// cycle (see [`ShiftPolicy`]).
    pub shift: ShiftPolicy,
    /// How the line search of a primal-dual warm-started solve starts when the fraction to the
    /// boundary cuts the Newton step (see [`WarmStep`]).
    pub warm_step: WarmStep,
    /// With [`WarmStep::PerComponent`], the least fraction of its distance to its bound (or of
    /// its value, for a multiplier) that each component keeps in one step. 1e-3: on the demo's
    /// closed loops 1e-7 (the fraction to the boundary's own `1 - tau`), 1e-3, 1e-2, 0.1 and 0.5
    /// gave 556, 441, 455, 518 and 752 Newton steps in all on the seed's loop, and 665, 570,
    /// 552, 609, 864 on the safe demo's (the classic shift; `Uniform`: 668 and 774).
    pub component_floor: f64,
    /// Barrier decrease factor `kappa_mu` of the Fiacco-McCormick update.
    pub mu_linear_decrease: f64,
    /// Superlinear exponent `theta_mu` of the barrier update: `mu+ = min(kappa_mu mu, mu^theta)`.
    pub mu_superlinear_power: f64,
    /// The barrier problem is solved to `barrier_tol_factor * mu` before `mu` decreases.
    pub barrier_tol_factor: f64,
    /// Lower bound of the fraction-to-the-boundary parameter `tau = max(tau_min, 1 - mu)`.
    pub tau_min: f64,
    /// Relative push of the initial point into the interior of its bounds (cold start).
    pub bound_push: f64,
    /// Barrier parameter of the real-time-iteration mode, fixed (one Newton step per cycle keeps
    /// no time to drive it down). 1e-3: in the demo's closed loop it kept the largest clearance
    /// of 1e-7, 1e-5 and 1e-3 and tracked best with the safe spec (whose steps it cuts least).
    pub rti_mu: f64,
    /// The shortest primal step, as a fraction of the Newton step, that a real-time iteration
    /// reports as `RealTimeIteration`; shorter is `RealTimeIterationPoor`. 0.5: in the demo's
    /// closed loop 28 of 149 feedback steps were cut below it, 13 below 0.1, and 116 not at
    /// all.
    pub rti_min_step: f64,
    /// Relative push of the initial point into the interior of its bounds (warm start); small, as
    /// IPOPT recommends for warm starts (its `warm_start_bound_push`), so that a previous
    /// solution's variables at their bounds stay where they were.
    pub warm_bound_push: f64,
    /// Armijo constant of the merit line search.
    pub armijo: f64,
    /// Backtracking factor of the line search.
    pub backtrack: f64,
    /// Maximum number of backtracking steps; the last trial step is taken after that.
    pub max_backtracks: usize,
    /// IPOPT's `s_max` of the scaled dual and complementarity residuals.
    pub s_max: f64,
    /// First Hessian regularization tried when the reduced Hessian is not positive definite.
    pub reg_first: f64,
    /// Smallest Hessian regularization.
    pub reg_min: f64,
    /// Largest Hessian regularization; beyond it the solve stops with `NumericalError`.
    pub reg_max: f64,
    /// Growth factor of the regularization after a failed factorization.
    pub reg_growth: f64,
    /// IPOPT's `nlp_scaling_max_gradient`: when the objective's gradient at the start point of
    /// a solve (or of a restoration) is larger than this (infinity norm), the objective is
    /// scaled down to it ([`Report::objective_scale`]). 1e4, not IPOPT's 100: the reference
    /// specs' cold starts have gradients of 200 (the dynamics slacks' `alpha1 = 1e4` at the
    /// cold start's push), which 100 would scale for no gain, changing the iterates of every
    /// cold solve; on the hostile instances 100 and 1e4 give the same statuses (no scaling
    /// at all left 10 of 1,500 at the iteration limit).
    pub scaling_max_gradient: f64,
    /// Barrier parameter at which a restoration's point starts. 10: on the 1,500 hostile
    /// fetch_seed instances of `tests/tests/solver_hostile.rs`, 0.1 left 175 at the iteration
    /// limit (100), 1 left 4, 10 none (at most 83 Newton steps, median 25), 100 none (at most
    /// 98).
    pub restoration_mu: f64,
    /// Consecutive short steps (accepted, below a tenth of the Newton step, the constraint
    /// violation down by less than 10%) after which the restoration phase starts, as it does
    /// when the line search fails, from a cold start or a primal guess. 5: 3 to 8 gave the
    /// same statuses on the hostile instances.
    pub restoration_short_steps: usize,
    /// The same from a primal-dual warm start (the previous solution, a guess with
    /// multipliers), whose short steps are most often bounds becoming active one stage at a
    /// time. 20: in the demo's closed loops (fetch_seed and fetch_safe, 150 steps) 5 raised the
    /// most Newton steps of one cycle from 18 to 29 and from 26 to 42, 10 to 18 and 50, 15 to
    /// 18 and 35, 20 changed nothing; on the hostile instances warm-started from the nominal
    /// instance's solution (a controller running normally when the hostile input arrives),
    /// none left 153 of 1,500 at the iteration limit, 20 none.
    pub restoration_short_steps_warm: usize,
}

impl Settings {
    /// The default settings for problem `P`: the spec's tolerances and limits, IPOPT's barrier
    /// parameters, and the warm-start choices that measured best on every reference loop (the
    /// held tail and per-component warm steps).
    pub fn for_problem<P: Ocp>() -> Self {
        let d = P::DEFAULTS;
        Self {
            tolerance: d.tolerance,
            acceptable_tolerance: d.acceptable_tolerance,
            max_iterations: d.max_iterations,
            time_limit: d.time_limit,
            mu_init: 0.1,
            warm_mu_init: d.tolerance / 10.0,
            mu_strategy: MuStrategy::Monotone,
            cold_mu_strategy: Preset::Default.cold_mu_strategy(),
            shift: Preset::Default.shift(),
            warm_step: Preset::Default.warm_step(),
            component_floor: 1e-3,
            mu_linear_decrease: 0.2,
            mu_superlinear_power: 1.5,
            barrier_tol_factor: 10.0,
            tau_min: 0.99,
            bound_push: 1e-2,
            warm_bound_push: 1e-9,
            rti_mu: 1e-3,
            rti_min_step: 0.5,
            armijo: 1e-4,
            backtrack: 0.5,
            max_backtracks: 30,
            s_max: 100.0,
            reg_first: 1e-4,
            reg_min: 1e-20,
            reg_max: 1e40,
            reg_growth: 8.0,
            scaling_max_gradient: 1e4,
            restoration_mu: 10.0,
            restoration_short_steps: 5,
            restoration_short_steps_warm: 20,
        }
    }

    /// The seed's settings for problem `P` (preset `seed`, `mpc simulate --preset seed`): the
    /// defaults with the choices they had before the best measured became the defaults, the
    /// classic shift ([`ShiftPolicy::Classic`]), uniform warm steps ([`WarmStep::Uniform`]) and
    /// a cold start under `mu_strategy` (`cold_mu_strategy = None`, as the default). Its closed loops take more
    /// Newton steps (docs/solver.md, "Defaults and presets", gives the figures) and reproduce
    /// the earlier releases' iterates.
    pub fn seed_compatible<P: Ocp>() -> Self {
        Self::for_problem::<P>().with_preset(Preset::Seed)
    }

    /// These settings with the warm-start choices of `preset` (the other fields unchanged).
    pub fn with_preset(mut self, preset: Preset) -> Self {
        self.shift = preset.shift();
        self.warm_step = preset.warm_step();
        self.cold_mu_strategy = preset.cold_mu_strategy();
        self
    }

    /// These settings with the convergence tolerance `tol`: the warm barrier parameter follows
    /// it (`tol / 10`, where a converged solve ends), and the acceptable tolerance is raised to
    /// `tol` if it was below. Check the result with [`Settings::validate`].
    pub fn with_tolerance(mut self, tol: f64) -> Self {
        self.tolerance = tol;
        self.warm_mu_init = tol / 10.0;
        if self.acceptable_tolerance < tol {
            self.acceptable_tolerance = tol;
        }
        self
    }

    /// Checks every field; the error names the first offending one.
    pub fn validate(&self) -> Result<(), SettingsError> {
        let pos = |v: f64| v > 0.0 && v.is_finite();
        let unit = |v: f64| v > 0.0 && v < 1.0;
        let checks: [(bool, &'static str); 26] = [
            (pos(self.tolerance), "tolerance must be positive and finite"),
            (
                pos(self.acceptable_tolerance) && self.acceptable_tolerance >= self.tolerance,
                "acceptable_tolerance must be finite and >= tolerance",
            ),
            (self.max_iterations > 0, "max_iterations must be positive"),
            (self.time_limit > 0.0 && !self.time_limit.is_nan(), "time_limit must be positive"),
            (pos(self.mu_init), "mu_init must be positive and finite"),
            (pos(self.warm_mu_init), "warm_mu_init must be positive and finite"),
            (unit(self.mu_linear_decrease), "mu_linear_decrease must be in (0, 1)"),
            (
                self.mu_superlinear_power > 1.0 && self.mu_superlinear_power < 2.0,
                "mu_superlinear_power must be in (1, 2)",
            ),
            (pos(self.barrier_tol_factor), "barrier_tol_factor must be positive"),
            (unit(self.tau_min), "tau_min must be in (0, 1)"),
            (unit(self.component_floor), "component_floor must be in (0, 1)"),
            (unit(self.bound_push), "bound_push must be in (0, 1)"),
            (unit(self.warm_bound_push), "warm_bound_push must be in (0, 1)"),
            (pos(self.rti_mu), "rti_mu must be positive and finite"),
            (self.rti_min_step >= 0.0 && self.rti_min_step <= 1.0, "rti_min_step must be in [0, 1]"),
            (self.armijo > 0.0 && self.armijo < 0.5, "armijo must be in (0, 0.5)"),
            (unit(self.backtrack), "backtrack must be in (0, 1)"),
            (self.max_backtracks > 0, "max_backtracks must be positive"),
            (self.s_max >= 1.0 && self.s_max.is_finite(), "s_max must be >= 1 and finite"),
            (pos(self.reg_first) && pos(self.reg_min), "reg_first and reg_min must be positive"),
            (pos(self.reg_max) && self.reg_max > self.reg_first, "reg_max must exceed reg_first"),
            (self.reg_growth > 1.0 && self.reg_growth.is_finite(), "reg_growth must be > 1"),
            (self.scaling_max_gradient > 0.0, "scaling_max_gradient must be positive"),
            (pos(self.restoration_mu), "restoration_mu must be positive and finite"),
            (self.restoration_short_steps > 0, "restoration_short_steps must be positive"),
            (self.restoration_short_steps_warm > 0, "restoration_short_steps_warm must be positive"),
        ];
        for (ok, msg) in checks {
            if !ok {
                return Err(SettingsError(msg));
            }
        }
        Ok(())
    }
}

/// An invalid [`Settings`] field.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SettingsError(pub &'static str);

impl core::fmt::Display for SettingsError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(f, "invalid solver settings: {}", self.0)
    }
}

impl core::error::Error for SettingsError {}

/// How the interior point moves its barrier parameter `mu` (default: `Monotone`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum MuStrategy {
    /// Fiacco-McCormick: `mu` stays until the barrier problem is solved to
    /// `barrier_tol_factor * mu`, then falls to `min(kappa_mu mu, mu^theta_mu)`.
    #[default]
    Monotone,
    /// Mehrotra's predictor-corrector, one factorization per iteration: the affine step (every
    /// complementarity target 0) probes how far the iterate can go; `mu = sigma mu_avg` with
    /// `sigma = (mu_aff / mu_avg)^3`, and the step solves for the targets `mu - ds_aff dz_aff`
    /// with the same factorization. When the KKT error stops falling (above 0.9999 times the
    /// largest of the last four), the solve continues in `Monotone` mode from `0.8 mu_avg`.
    Adaptive,
}

/// How the line search of a primal-dual warm-started solve (the previous solution, or a guess
/// with multipliers; until a restoration, which restarts cold) chooses its first trial point.
///
/// A warm start sits close to the boundary: its inactive bounds have slacks of order one and
/// multipliers of order `mu`, so the Newton step does not see them. When the new cycle's
/// problem makes one of them active (a velocity reaching its limit, a CBF row switching on),
/// the fraction to the boundary cuts the whole step to the distance to that one bound, and the
/// next iteration stops at the next bound: the active set changes by about one bound per
/// Newton step, one stage after another.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum WarmStep {
    /// One primal and one dual step length for every component, cut by the fraction to the
    /// boundary (IPOPT's). The seed's ([`Settings::seed_compatible`]).
    Uniform,
    /// When the fraction to the boundary would cut the step, the first trial takes the whole
    /// Newton step with each component held at the least [`Settings::component_floor`] of its
    /// distance to its bound (each bounded variable, each soft-row and speed-norm slack) or of
    /// its value (each bound multiplier): every bound that the step crosses becomes nearly
    /// active at once, and the filter line search judges the point, backtracking from it as
    /// usual. The trial is off the Newton direction where a component is held; the iterate
    /// stays strictly inside its bounds. On the demo's closed loops, the same trajectories in
    /// a third fewer Newton steps (see docs/benchmarks.md, "Per-component warm steps"). Meant for
    /// [`MuStrategy::Monotone`]: under `Adaptive` the same loops took more, not fewer (697 and
    /// 1,001 Newton steps against 606 and 721). The default. Alone, with the classic shift, it
    /// takes the differential base of `docs/porting.md`'s deadlock past the post inside d_safe;
    /// with the held tail (the default) the base stops in front of it as with the seed's
    /// settings (`sim/tests/deadlock.rs`).
    #[default]
    PerComponent,
}

/// How [`Solver::shift`](super::Solver::shift) turns the previous solution into the next cycle's
/// warm start. The states always move one stage forward (`x_k` takes `x_{k+1}`: the robot has
/// moved one step along the plan), and so do the multipliers of the dynamics, the soft rows and
/// the speed norm, the last stage duplicated; the policies differ in the controls and slacks
/// (`w_k` past its state) and their bound multipliers.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ShiftPolicy {
    /// Every stage's controls and slacks move one stage forward too, the last stage's
    /// duplicated (acados' shift initialization). The seed's ([`Settings::seed_compatible`]).
    Classic,
    /// The controls and slacks move one stage forward within the CBF horizon only; from its
    /// last stage `M - 1` to `N - 1` each stage keeps its own (held at their index in the
    /// horizon). The classic shift gives stage `M - 1` the controls of old stage `M`, planned
    /// without CBFs, and moves the end-of-horizon part of the plan one stage early; held, each
    /// stage past the CBF horizon starts from controls planned under its own constraints and at
    /// its own distance from the horizon's end. The same as `Classic` when there are no CBF
    /// stages or they span the horizon (`M = 0` or `M = N`). On the demo's closed loops it
    /// takes a third fewer Newton steps than `Classic` for the same trajectory (see docs/benchmarks.md,
    /// "Shift policy and obstacle slots"; `tests/tests/shift.rs`). The default. Where the
    /// problem has two local solutions (round an obstacle on the left or on the right) the warm
    /// start chooses: docs/solver.md, "Defaults and presets", lists where it chooses otherwise
    /// than the classic shift.
    #[default]
    HoldTail,
}

/// A named set of the warm-start choices of [`Settings`] ([`Settings::with_preset`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Preset {
    /// The best measured on every reference closed loop, the defaults:
    /// [`ShiftPolicy::HoldTail`], [`WarmStep::PerComponent`], `cold_mu_strategy = None` (and,
    /// in a perception pipeline, `SlotOrder::Stable`).
    #[default]
    Default,
    /// The seed's: [`ShiftPolicy::Classic`], [`WarmStep::Uniform`], `cold_mu_strategy = None`
    /// (and `SlotOrder::NearestFirst`), which reproduce the earlier releases' iterates.
    Seed,
}

impl Preset {
    /// [`Settings::shift`] of this preset.
    pub fn shift(self) -> ShiftPolicy {
        match self {
            Preset::Default => ShiftPolicy::HoldTail,
            Preset::Seed => ShiftPolicy::Classic,
        }
    }

    /// [`Settings::warm_step`] of this preset.
    pub fn warm_step(self) -> WarmStep {
        match self {
            Preset::Default => WarmStep::PerComponent,
            Preset::Seed => WarmStep::Uniform,
        }
    }

    /// [`Settings::cold_mu_strategy`] of this preset: `None` in both (`Some(Adaptive)` saves
    /// Newton steps on the loops' cold first cycles but lost a hostile instance and a
    /// whole-body cross-check, see [`Settings::cold_mu_strategy`]).
    pub fn cold_mu_strategy(self) -> Option<MuStrategy> {
        match self {
            Preset::Default => None,
            Preset::Seed => None,
        }
    }

    /// The perception pipelines' obstacle order under this preset (`set_slot_order`).
    pub fn slot_order(self) -> crate::voxel::SlotOrder {
        match self {
            Preset::Default => crate::voxel::SlotOrder::Stable,
            Preset::Seed => crate::voxel::SlotOrder::NearestFirst,
        }
    }
}

/// The parameters of one solve, flat row-major slices.
#[derive(Debug, Clone, Copy)]
pub struct Params<'a> {
    /// Measured state `x0` (`NX`).
    pub x0: &'a [f64],
    /// Reference states for stages `0..=N` (`(N + 1) x NX`, stage-major).
    pub xref: &'a [f64],
    /// Obstacle points, obstacle-major: `[NOBS][N + 1][OBS_DIM]` (`(x, y)` or `(x, y, z)`), as
    /// in the instance files.
    pub obstacles: &'a [f64],
    /// End-effector target poses for stages `0..=N`, `(N + 1) x 7` (`[x, y, z, qw, qx, qy, qz]`,
    /// map frame, unit quaternion), stage-major; empty when the problem has no end-effector task
    /// (`NT = 0`).
    pub targets: &'a [f64],
}

/// A user-supplied initial guess.
#[derive(Debug, Clone, Copy)]
pub struct Guess<'a> {
    /// States `(N + 1) x NX`; the first row is replaced by `x0`.
    pub x: &'a [f64],
    /// Controls `N x NU`.
    pub u: &'a [f64],
    /// Dynamics slacks `N x NS`, or empty for zeros.
    pub slack: &'a [f64],
    /// Soft-row slacks (stage-major: `M x NG` CBF rows, then `(N - M) x NG_TAIL` clearance
    /// rows), or empty to start feasible with `sigma = max(0, -g)`.
    pub sigma: &'a [f64],
    /// Dynamics multipliers `N x NX` (the multiplier of `phi(w_k) - x_{k+1} = 0` in
    /// `L = J + lam' (phi - x) + ...`), or empty for zeros.
    pub lam: &'a [f64],
}

/// Where a solve starts.
#[derive(Debug, Clone, Copy)]
pub enum WarmStart<'a> {
    /// `X = x0` repeated, `U = 0`, slacks at their lower bounds pushed inside, multipliers centred.
    Cold,
    /// The solver's stored previous solution (primal and dual), as left by the last solve or by
    /// [`Solver::shift`](super::Solver::shift). Falls back to `Cold` when there is none (first
    /// call, or after a `NumericalError`).
    Previous,
    /// A user guess; bound multipliers are centred on the warm barrier parameter.
    Guess(Guess<'a>),
}

/// Outcome of a solve.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    /// Every scaled KKT residual `<= tolerance`.
    Converged,
    /// A limit was hit with every scaled residual `<= acceptable_tolerance` (best iterate).
    Acceptable,
    /// The iteration limit was hit; the solution is the best iterate seen.
    IterationLimit,
    /// The time limit was hit; the solution is the best iterate seen.
    TimeLimit,
    /// The restoration phase (the forward simulation of the inputs from `x0`, states pushed
    /// into their bounds; entered when no step is acceptable or the steps crawl) failed three
    /// times to reduce the constraint violation, which stayed above the acceptable tolerance:
    /// the constraints look infeasible near the returned iterate. A problem without state bounds never ends here:
    /// its simulation satisfies every constraint (a simulation that overflows ends
    /// `NumericalError`).
    LocallyInfeasible,
    /// A parameter or warm start was non-finite or wrongly sized; nothing was changed.
    InvalidInput,
    /// A non-finite value appeared or regularization failed; the warm start is reset.
    NumericalError,
    /// Real-time-iteration mode ([`Solver::rti_prepare`](super::Solver::rti_prepare) and
    /// [`Solver::rti_feedback`](super::Solver::rti_feedback)): one Newton step was taken, not
    /// solved to convergence; the KKT residuals are those of the point it linearized at.
    RealTimeIteration,
    /// A real-time iteration whose step failed the quality test: the fraction to the boundary
    /// cut the primal step below [`Settings::rti_min_step`] of the Newton step (the bounds or
    /// the soft rows' slacks are in the way, the linearization is far from the new solution).
    /// The shortened step was taken (the command and the warm start are its); the documented
    /// fallback is a converged [`Solver::solve`](super::Solver::solve) with
    /// `WarmStart::Previous` in the same cycle, as the simulator does.
    RealTimeIterationPoor,
}

/// Final KKT residuals (infinity norms).
///
/// IPOPT's scaling: with `n` variables, `m` equality constraints and `s_max = 100`,
/// `s_d = max(s_max, (||lam||_1 + ||y||_1 + ||z||_1) / (m + n)) / s_max` and
/// `s_c = max(s_max, ||z||_1 / n) / s_max`, where `lam` are the dynamics multipliers, `y` the
/// soft-row multipliers and `z` all bound multipliers. `dual = ||grad L||_inf / s_d`,
/// `complementarity = max_i |z_i s_i| / s_c` (with `mu = 0`), `primal` unscaled.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Kkt {
    /// Constraint violation: dynamics and soft-row residuals (unscaled).
    pub primal: f64,
    /// Scaled stationarity residual `||grad L||_inf / s_d`.
    pub dual: f64,
    /// Scaled complementarity `max |z s| / s_c`.
    pub complementarity: f64,
    /// Unscaled stationarity residual.
    pub dual_unscaled: f64,
    /// Unscaled complementarity.
    pub complementarity_unscaled: f64,
    /// The dual scaling factor `s_d`.
    pub s_d: f64,
    /// The complementarity scaling factor `s_c`.
    pub s_c: f64,
}

impl Kkt {
    /// The largest scaled residual.
    pub fn max(&self) -> f64 {
        self.primal.max(self.dual).max(self.complementarity)
    }
}

/// Summary of one solve call.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Report {
    /// Outcome.
    pub status: Status,
    /// Newton iterations taken.
    pub iterations: usize,
    /// Final residuals of the returned iterate.
    pub kkt: Kkt,
    /// Objective `J` of the returned iterate as the seed writes it: all stage costs (x_0's term
    /// included) + `alpha2 ||sigma||^2` + terminal cost.
    pub objective: f64,
    /// Wall time of the call (s).
    pub solve_time: f64,
    /// Final barrier parameter.
    pub mu: f64,
    /// States of `x0` outside their position bounds. Their bounds on stages `1..=N` were
    /// relaxed to what the state's rate limit recovers from `x0` (at 90% of the limit, so that
    /// the relaxed problem keeps an interior): the plan drives them back inside as fast as that,
    /// and the status is about the relaxed problem. A state without a rate limit keeps its
    /// bounds.
    pub x0_outside: usize,
    /// The objective scale `s_f` of the solve, IPOPT's gradient-based scaling: 1, or
    /// `scaling_max_gradient / ||grad f||_inf` at the start point when that gradient is larger.
    /// The iteration runs on `s_f J`; the KKT residuals are the scaled problem's (a scaled
    /// dual residual of `tolerance` is `tolerance / s_f` in units of `J`); the objective and
    /// the solution's multipliers are the unscaled problem's.
    pub objective_scale: f64,
    /// Restoration phases the solve went through (see [`Settings::restoration_mu`]): each
    /// replaced an iterate from which no acceptable step was found, or that crawled, by the
    /// forward simulation of its inputs.
    pub restorations: usize,
}

impl Report {
    pub(crate) fn invalid() -> Self {
        Self {
            status: Status::InvalidInput,
            iterations: 0,
            kkt: Kkt::default(),
            objective: f64::NAN,
            solve_time: 0.0,
            mu: 0.0,
            x0_outside: 0,
            objective_scale: 1.0,
            restorations: 0,
        }
    }
}

/// The trajectories of the last solve that returned an iterate (any status but `InvalidInput`).
/// Flat, stage-major; [`Solution::state`], [`Solution::control`] and their iterators cut them
/// into stages.
#[derive(Debug, Clone, PartialEq)]
pub struct Solution {
    /// Row widths of `x` and `u` (the problem's `NX` and `NU`), for the per-stage accessors.
    pub(super) nx: usize,
    pub(super) nu: usize,
    /// States `(N + 1) x NX`.
    pub x: Vec<f64>,
    /// Controls `N x NU`; the first `NU` entries are the command.
    pub u: Vec<f64>,
    /// Dynamics slacks `N x NS`.
    pub slack: Vec<f64>,
    /// Soft-row slacks `sigma`, stage-major: `M x NG` CBF rows, then `(N - M) x NG_TAIL`
    /// clearance rows.
    pub sigma: Vec<f64>,
    /// Dynamics multipliers `N x NX`.
    pub lam: Vec<f64>,
    /// Soft-row multipliers `y = 2 alpha2 sigma >= 0` at a solution, laid out as `sigma`.
    pub y: Vec<f64>,
    /// The report of the solve that produced it.
    pub report: Report,
}

/// Why [`Solver::set_tuning`](super::Solver::set_tuning) or
/// [`Solver::set_tuning_values`](super::Solver::set_tuning_values) changed nothing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TuningError {
    /// The problem has no run-time value of that name (see `Ocp::TUNING_NAMES`; a weight the spec
    /// sets to 0 has no term, hence no value).
    UnknownName,
    /// A value is out of its kind's range.
    OutOfRange {
        /// Index into `Ocp::TUNING_NAMES`.
        index: usize,
        /// The value's name, `Ocp::TUNING_NAMES[index]`.
        name: &'static str,
        /// Its valid range in words ([`TuningKind::range`](crate::TuningKind::range)).
        range: &'static str,
        /// The value refused.
        value: f64,
    },
    /// The slice does not have `Ocp::NTUNE` values.
    WrongLength,
}

impl core::fmt::Display for TuningError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::UnknownName => f.write_str("the problem has no run-time value of that name"),
            Self::OutOfRange { name, range, value, .. } => {
                write!(f, "run-time value `{name}` must be {range}, not {value}")
            }
            Self::WrongLength => f.write_str("the tuning values must have NTUNE entries"),
        }
    }
}

impl core::error::Error for TuningError {}
