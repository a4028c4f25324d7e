//! What a solve reports: its status, the scaled KKT residuals, the counts and times.

/// Outcome of a solve.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GenericStatus {
    /// Every scaled KKT residual is within the tolerance.
    Converged,
    /// The iteration limit was reached; the last iterate is returned.
    IterationLimit,
    /// A QP was reported infeasible (e.g. `x0` outside the state bounds); the last iterate is
    /// returned.
    Infeasible,
    /// A QP failed, an evaluation was not finite or the line search broke down.
    NumericalError,
    /// An input was non-finite or wrongly sized; nothing was solved and the previous solution is
    /// kept.
    InvalidInput,
}

/// Scaled KKT residuals of an iterate (see the crate docs).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Kkt {
    /// Largest constraint violation (unscaled).
    pub primal: f64,
    /// `||grad f + A' y||_inf / s_d`.
    pub stationarity: f64,
    /// `max |y_i c_i| / s_c` over the inequalities.
    pub complementarity: f64,
}

impl Kkt {
    /// The largest of the three residuals.
    pub fn max(&self) -> f64 {
        self.primal.max(self.stationarity).max(self.complementarity)
    }
}

/// What a solve reports.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GenericReport {
    /// Outcome.
    pub status: GenericStatus,
    /// SQP iterations (QPs solved, not counting second-order corrections).
    pub iterations: usize,
    /// Clarabel iterations over all QPs of the solve.
    pub qp_iterations: usize,
    /// QPs solved (SQP steps, second-order corrections tried, retries on a fresh solver).
    pub qp_solves: usize,
    /// Second-order corrections accepted.
    pub second_order_corrections: usize,
    /// Final KKT residuals.
    pub kkt: Kkt,
    /// Objective `J` at the returned point.
    pub objective: f64,
    /// Wall time of the solve (s).
    pub solve_time: f64,
    /// Part of `solve_time` spent evaluating the stage functions through the tapes (values,
    /// Jacobians, Hessians, with their scatter into the QP data), s.
    pub eval_time: f64,
    /// Clarabel solvers created in this solve (with their symbolic factorization): 1 for
    /// [`GenericConfig::Baseline`]; 0 for [`GenericConfig::Tuned`] after its first solve.
    pub qp_setups: usize,
}
