//! The QP interface: Clarabel's settings, and one QP of the SQP solved on a solver updated in
//! place or set up afresh.

use clarabel::solver::{
    DefaultSettings, DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};

use crate::report::{GenericReport, GenericStatus};
use crate::settings::GenericConfig;
use crate::GenericSolver;

impl GenericSolver {
    pub(crate) fn qp_settings(&self) -> DefaultSettings<f64> {
        let t = self.settings.effective_qp_tolerance();
        // Data updates need the problem's structure untouched: no presolve, no dropped zeros.
        DefaultSettingsBuilder::default()
            .verbose(false)
            .presolve_enable(false)
            .input_sparse_dropzeros(false)
            .equilibrate_enable(self.settings.config == GenericConfig::Baseline)
            .tol_gap_abs(t)
            .tol_gap_rel(t)
            .tol_feas(t)
            .tol_ktratio(t.min(1e-6))
            .max_iter(self.settings.qp_max_iterations)
            .build()
            .unwrap_or_default()
    }

    /// Solves the SQP step's QP (`P`, `grad`, `A`, `b`, `cones`) into `qp`: its solver updated in
    /// place (the pattern is fixed), or set up; a reused solver whose QP fails is replaced by a
    /// fresh one once (its equilibration may be stale). `Err` when a solver cannot be set up.
    #[allow(clippy::ptr_arg)] // Clarabel's `update_b` takes a sized vector, not a slice.
    pub(crate) fn solve_qp(
        &self,
        b: &Vec<f64>,
        cones: &[SupportedConeT<f64>],
        report: &mut GenericReport,
        qp: &mut Option<DefaultSolver<f64>>,
    ) -> Result<(), GenericStatus> {
        let mut fresh = false;
        loop {
            let updated = match qp.as_mut() {
                Some(s) => {
                    s.update_P(&self.p.nzval).is_ok()
                        && s.update_A(&self.a.nzval).is_ok()
                        && s.update_q(&self.grad).is_ok()
                        && s.update_b(b).is_ok()
                }
                None => false,
            };
            if !updated {
                let p = self.p.matrix();
                let a = self.a.matrix();
                match DefaultSolver::new(&p, &self.grad, &a, b, cones, self.qp_settings()) {
                    Ok(s) => *qp = Some(s),
                    Err(_) => return Err(GenericStatus::NumericalError),
                }
                report.qp_setups += 1;
                fresh = true;
            }
            let Some(s) = qp.as_mut() else { return Err(GenericStatus::NumericalError) };
            s.solve();
            report.qp_solves += 1;
            report.qp_iterations += s.solution.iterations as usize;
            let solved = matches!(s.solution.status, SolverStatus::Solved | SolverStatus::AlmostSolved);
            if solved || fresh {
                return Ok(());
            }
            *qp = None;
        }
    }
}
