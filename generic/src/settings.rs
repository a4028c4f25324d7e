//! The solver's settings: tolerances, limits and how Clarabel is set up and reused.

use mpc_spec::Problem;

/// The IPOPT scaling constant of the dual and complementarity residuals.
pub const S_MAX: f64 = 100.0;

/// How the generic solver drives Clarabel (see [`GenericSettings::config`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum GenericConfig {
    /// The original configuration: a new Clarabel solver (with its symbolic KKT factorization
    /// and its equilibration) at the start of every solve, updated in place across that solve's
    /// SQP iterations; QPs solved to [`GenericSettings::qp_tolerance`] (1e-10 by default).
    #[default]
    Baseline,
    /// The generic solver at its best: one Clarabel solver kept across SQP iterations *and*
    /// solves, its data replaced through `update_P`, `update_A`, `update_q`, `update_b` (the
    /// pattern is fixed: structural zeros stay explicit, presolve is off, zeros are not dropped,
    /// as Clarabel's documentation requires for updates), so the symbolic factorization and the
    /// allocations happen once; QPs solved to [`TUNED_QP_RATIO`] times the outer tolerance
    /// (`qp_tolerance` is not used). Equilibration is off: Clarabel reapplies the scaling of
    /// the first QP to every update, and that stale scaling stalled the SQP (stationarity stuck
    /// at 5e-8 on the `27_random_1` fixture at tolerance 1e-8, after 26 solves on one solver).
    /// A reused solver whose QP fails is replaced by a fresh one, once per QP.
    Tuned,
}

/// The QP tolerance of [`GenericConfig::Tuned`] as a fraction of the outer tolerance (a tenth
/// took 162 SQP iterations instead of 55 on the `29_random_3` fixture at tolerance 1e-8).
pub const TUNED_QP_RATIO: f64 = 0.01;

/// Settings of the generic solver.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GenericSettings {
    /// Tolerance on every scaled KKT residual.
    pub tolerance: f64,
    /// SQP iteration limit (QP solves, not counting second-order corrections).
    pub max_iterations: usize,
    /// How Clarabel is set up and reused.
    pub config: GenericConfig,
    /// Absolute and relative gap and feasibility tolerance of the Clarabel QPs
    /// ([`GenericConfig::Baseline`] only).
    pub qp_tolerance: f64,
    /// Clarabel's iteration limit per QP.
    pub qp_max_iterations: u32,
    /// Whether a rejected full step tries a second-order correction.
    pub second_order_correction: bool,
}

impl GenericSettings {
    /// The defaults for a problem: the spec's tolerance and iteration limit,
    /// [`GenericConfig::Baseline`].
    pub fn of(problem: &Problem) -> GenericSettings {
        GenericSettings {
            tolerance: problem.solver.tolerance,
            max_iterations: problem.solver.max_iterations.max(1),
            config: GenericConfig::Baseline,
            qp_tolerance: 1e-10,
            qp_max_iterations: 200,
            second_order_correction: true,
        }
    }

    /// The QP tolerance a solve uses: [`GenericSettings::qp_tolerance`] for
    /// [`GenericConfig::Baseline`], [`TUNED_QP_RATIO`] times the tolerance for
    /// [`GenericConfig::Tuned`].
    pub fn effective_qp_tolerance(&self) -> f64 {
        match self.config {
            GenericConfig::Baseline => self.qp_tolerance,
            GenericConfig::Tuned => TUNED_QP_RATIO * self.tolerance,
        }
    }
}
