//! The SQP: a solve's outline, its initial point (cold, warm, shifted), the loop of QP steps
//! with the l1-merit line search and second-order correction, and the KKT residuals.

use std::time::Instant;

use clarabel::solver::{DefaultSolver, IPSolver, SolverStatus, SupportedConeT};

use crate::report::{GenericReport, GenericStatus, Kkt};
use crate::settings::{GenericConfig, S_MAX};
use crate::GenericSolver;

/// A primal (and optionally dual) initial guess. Empty slices mean the cold-start default for
/// that part: `X = x0` repeated, `U = 0`, slacks `0`, `sigma = 0`, multipliers `0`.
#[derive(Debug, Clone, Copy, Default)]
pub struct Guess<'a> {
    /// States `[(N+1) x NX]`.
    pub x: &'a [f64],
    /// Controls `[N x NU]`.
    pub u: &'a [f64],
    /// Dynamics slacks `[N x NS]`.
    pub slacks: &'a [f64],
    /// Soft-row slacks `[M x NG]`.
    pub sigma: &'a [f64],
    /// Multipliers in the solver's row layout, as [`GenericSolver::duals`] returns them.
    pub duals: &'a [f64],
}

/// How a solve starts.
#[derive(Debug, Clone, Copy)]
pub enum WarmStart<'a> {
    /// From a given guess.
    Guess(Guess<'a>),
    /// From the previous solution, primal and dual (cold if there is none).
    Previous,
    /// From the previous solution shifted by one stage, primal and dual (cold if there is none).
    Shifted,
}

/// The SQP loop's work vectors.
#[derive(Debug, Clone, Default)]
pub(crate) struct SqpBuffers {
    pub(crate) b: Vec<f64>,
    pub(crate) ad: Vec<f64>,
    pub(crate) ztrial: Vec<f64>,
    pub(crate) ctrial: Vec<f64>,
    pub(crate) yqp: Vec<f64>,
    pub(crate) d: Vec<f64>,
}

impl GenericSolver {
    fn kkt(&mut self) -> Kkt {
        let mut r = std::mem::take(&mut self.resid);
        r.copy_from_slice(&self.grad);
        self.a.mul_t_add(&self.y, &mut r);
        let stat = r.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        self.resid = r;
        let mut primal = 0.0f64;
        for (i, &c) in self.c.iter().enumerate() {
            primal = primal.max(if i < self.n_eq { c.abs() } else { c.max(0.0) });
        }
        let n_in = self.n_rows - self.n_eq;
        let y1: f64 = self.y.iter().map(|v| v.abs()).sum();
        let yi1: f64 = self.y[self.n_eq..].iter().map(|v| v.abs()).sum();
        let s_d = (y1 / (self.n_rows + self.nvar) as f64).max(S_MAX) / S_MAX;
        let s_c = if n_in > 0 { (yi1 / n_in as f64).max(S_MAX) / S_MAX } else { 1.0 };
        let compl = (self.n_eq..self.n_rows).fold(0.0f64, |m, i| m.max((self.y[i] * self.c[i]).abs()));
        Kkt { primal, stationarity: stat / s_d, complementarity: compl / s_c }
    }

    fn viol(&self, c: &[f64]) -> f64 {
        c.iter().enumerate().map(|(i, &v)| if i < self.n_eq { v.abs() } else { v.max(0.0) }).sum()
    }

    fn check_inputs(
        &self,
        x0: &[f64],
        xref: &[f64],
        obstacles: &[f64],
        warm: &Option<WarmStart<'_>>,
    ) -> bool {
        let sz = self.sz;
        let ok = |v: &[f64], n: usize| v.len() == n && v.iter().all(|x| x.is_finite());
        let opt = |v: &[f64], n: usize| v.is_empty() || ok(v, n);
        if !ok(x0, sz.nx)
            || !ok(xref, (sz.n + 1) * sz.nx)
            || !ok(obstacles, sz.nobs * (sz.n + 1) * sz.obs_dim)
        {
            return false;
        }
        if let Some(WarmStart::Guess(g)) = warm {
            if !opt(g.x, (sz.n + 1) * sz.nx)
                || !opt(g.u, sz.n * sz.nu)
                || !opt(g.slacks, sz.n * sz.ns)
                || !opt(g.sigma, sz.nsoft())
                || !opt(g.duals, self.n_rows)
            {
                return false;
            }
        }
        true
    }

    /// Sets `self.z`, `self.y` from the warm start (or cold), then clamps `z` to the boxes.
    fn initial_point(&mut self, x0: &[f64], warm: Option<WarmStart<'_>>) {
        let sz = self.sz;
        let cold = |s: &mut Self| {
            s.z.iter_mut().for_each(|v| *v = 0.0);
            s.y.iter_mut().for_each(|v| *v = 0.0);
            for k in 0..=sz.n {
                let o = s.stage_var(k);
                s.z[o..o + sz.nx].copy_from_slice(x0);
            }
        };
        match warm {
            None => cold(self),
            Some(WarmStart::Previous) if self.has_solution => {}
            Some(WarmStart::Shifted) if self.has_solution => self.shift(),
            Some(WarmStart::Previous | WarmStart::Shifted) => cold(self),
            Some(WarmStart::Guess(g)) => {
                cold(self);
                let so = self.sig_off();
                for k in 0..=sz.n {
                    let o = self.stage_var(k);
                    if !g.x.is_empty() {
                        self.z[o..o + sz.nx].copy_from_slice(&g.x[k * sz.nx..(k + 1) * sz.nx]);
                    }
                    if k == sz.n {
                        break;
                    }
                    if !g.u.is_empty() {
                        self.z[o + sz.nx..o + sz.nx + sz.nu]
                            .copy_from_slice(&g.u[k * sz.nu..(k + 1) * sz.nu]);
                    }
                    if !g.slacks.is_empty() {
                        self.z[o + sz.nx + sz.nu..o + sz.nw]
                            .copy_from_slice(&g.slacks[k * sz.ns..(k + 1) * sz.ns]);
                    }
                }
                if !g.sigma.is_empty() {
                    self.z[so..].copy_from_slice(g.sigma);
                }
                if !g.duals.is_empty() {
                    self.y.copy_from_slice(g.duals);
                }
            }
        }
        for b in &self.boxes {
            let v = &mut self.z[b.var];
            *v = if b.upper { v.min(b.bound) } else { v.max(b.bound) };
        }
    }

    /// Shifts the stored iterate by one stage: `w_k <- w_{k+1}`, `w_{N-1} <- [x_N, u_{N-1}, s_{N-1}]`,
    /// `x_N` kept, `sigma_k <- sigma_{k+1}`; multipliers likewise.
    fn shift(&mut self) {
        let sz = self.sz;
        if sz.n == 0 {
            return;
        }
        let nw = sz.nw;
        self.z.copy_within(nw..sz.n * nw, 0);
        let last = (sz.n - 1) * nw;
        let x_n = sz.n * nw;
        self.z.copy_within(x_n..x_n + sz.nx, last);
        // The CBF rows within their stages, the clearance rows within theirs.
        let so = self.sig_off();
        let (mh, head) = (sz.m.min(sz.n), sz.soft_at(sz.m.min(sz.n)));
        if mh > 1 {
            self.z.copy_within(so + sz.ng..so + head, so);
        }
        if sz.n - mh > 1 {
            self.z.copy_within(so + head + sz.ng_tail..so + sz.nsoft(), so + head);
        }
        // Multipliers: dynamics rows, box rows of the stages, soft rows.
        self.y.copy_within(2 * sz.nx..self.n_eq, sz.nx);
        let b0 = self.n_eq;
        let bps = self.box_per_stage;
        if sz.n > 1 {
            self.y.copy_within(b0 + bps..b0 + sz.n * bps, b0);
        }
        let s0 = self.n_eq + self.boxes.len();
        if mh > 1 {
            self.y.copy_within(s0 + sz.ng..s0 + head, s0);
        }
        if sz.n - mh > 1 {
            self.y.copy_within(s0 + head + sz.ng_tail..s0 + sz.nsoft(), s0 + head);
        }
        if self.norm.is_some() && sz.n > 1 {
            let r0 = self.norm_off();
            self.y.copy_within(r0 + 1..r0 + sz.n, r0);
        }
    }

    fn store_solution(&mut self) {
        let sz = self.sz;
        for k in 0..=sz.n {
            let o = k * sz.nw;
            self.sol_x[k * sz.nx..(k + 1) * sz.nx].copy_from_slice(&self.z[o..o + sz.nx]);
            if k < sz.n {
                self.sol_u[k * sz.nu..(k + 1) * sz.nu].copy_from_slice(&self.z[o + sz.nx..o + sz.nx + sz.nu]);
                self.sol_s[k * sz.ns..(k + 1) * sz.ns].copy_from_slice(&self.z[o + sz.nx + sz.nu..o + sz.nw]);
            }
        }
        let so = self.sig_off();
        self.sol_sigma.copy_from_slice(&self.z[so..]);
        self.has_solution = true;
    }

    /// Solves the NLP for one instance. Never panics on bad input: non-finite or wrongly sized
    /// data gives [`GenericStatus::InvalidInput`] and leaves the previous solution in place.
    pub fn solve(
        &mut self,
        x0: &[f64],
        xref: &[f64],
        obstacles: &[f64],
        warm: Option<WarmStart<'_>>,
    ) -> GenericReport {
        let start = Instant::now();
        let mut report = GenericReport {
            status: GenericStatus::InvalidInput,
            iterations: 0,
            qp_iterations: 0,
            qp_solves: 0,
            second_order_corrections: 0,
            kkt: Kkt::default(),
            objective: f64::NAN,
            solve_time: 0.0,
            eval_time: 0.0,
            qp_setups: 0,
        };
        if !self.check_inputs(x0, xref, obstacles, &warm) {
            report.solve_time = start.elapsed().as_secs_f64();
            return report;
        }
        self.fill_params(xref, obstacles);
        self.initial_point(x0, warm);
        self.eval_time = 0.0;
        let mut bufs = std::mem::take(&mut self.bufs);
        // Tuned: the solver of the previous solves, if it was set up with today's QP settings.
        let key = (self.settings.effective_qp_tolerance(), self.settings.qp_max_iterations);
        let mut qp = match self.qp.take() {
            Some((s, t, m)) if self.settings.config == GenericConfig::Tuned && (t, m) == key => Some(s),
            _ => None,
        };
        report.status = self.sqp(x0, &mut report, &mut bufs, &mut qp);
        if self.settings.config == GenericConfig::Tuned {
            self.qp = qp.map(|s| (s, key.0, key.1));
        }
        self.bufs = bufs;
        self.store_solution();
        report.eval_time = self.eval_time;
        report.solve_time = start.elapsed().as_secs_f64();
        report
    }

    /// [`GenericSolver::values`], its time added to the solve's evaluation time.
    fn timed_values(&mut self, z: &[f64], x0: &[f64], c: &mut [f64]) -> f64 {
        let start = Instant::now();
        let f = self.values(z, x0, c);
        self.eval_time += start.elapsed().as_secs_f64();
        f
    }

    fn sqp(
        &mut self,
        x0: &[f64],
        report: &mut GenericReport,
        bufs: &mut SqpBuffers,
        qp: &mut Option<DefaultSolver<f64>>,
    ) -> GenericStatus {
        let n_rows = self.n_rows;
        let cones =
            [SupportedConeT::ZeroConeT(self.n_eq), SupportedConeT::NonnegativeConeT(n_rows - self.n_eq)];
        let mut nu = 1.0f64;
        let z = std::mem::take(&mut self.z);
        let mut c = std::mem::take(&mut self.c);
        let mut f = self.timed_values(&z, x0, &mut c);
        self.z = z;
        self.c = c;
        let tol = self.settings.tolerance;
        loop {
            if !f.is_finite() {
                report.objective = f;
                return GenericStatus::NumericalError;
            }
            self.derivatives();
            report.kkt = self.kkt();
            report.objective = f;
            if report.kkt.max() <= tol {
                return GenericStatus::Converged;
            }
            if !report.kkt.max().is_finite() {
                return GenericStatus::NumericalError;
            }
            if report.iterations >= self.settings.max_iterations {
                return GenericStatus::IterationLimit;
            }
            report.iterations += 1;
            self.hessian();
            for i in 0..n_rows {
                bufs.b[i] = -self.c[i];
            }
            if let Err(status) = self.solve_qp(&bufs.b, &cones, report, qp) {
                return status;
            }
            let Some(s) = qp.as_mut() else { return GenericStatus::NumericalError };
            match s.solution.status {
                SolverStatus::Solved | SolverStatus::AlmostSolved => {}
                SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
                    return GenericStatus::Infeasible
                }
                _ => return GenericStatus::NumericalError,
            }
            bufs.d.copy_from_slice(&s.solution.x);
            bufs.yqp.copy_from_slice(&s.solution.z);
            if bufs.d.iter().chain(bufs.yqp.iter()).any(|v| !v.is_finite()) {
                return GenericStatus::NumericalError;
            }
            let ymax = bufs.yqp.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            if nu < 1.1 * ymax {
                nu = 1.5 * ymax;
            }
            let Some((alpha, ft)) = self.line_search(x0, f, nu, s, report, bufs) else {
                return GenericStatus::NumericalError;
            };
            f = ft;
            self.z.copy_from_slice(&bufs.ztrial);
            self.c.copy_from_slice(&bufs.ctrial);
            for i in 0..n_rows {
                self.y[i] += alpha * (bufs.yqp[i] - self.y[i]);
            }
        }
    }

    /// Armijo backtracking on the l1 merit `f + nu viol` along the QP step `bufs.d` from
    /// `self.z` (objective `f`): a rejected full step first tries a second-order correction (one
    /// more QP on `s`, `b = A d - c(z + d)`). The accepted step length and objective, with the
    /// point in `bufs.ztrial`, its constraints in `bufs.ctrial` (and the correction's multipliers
    /// in `bufs.yqp`); `None` when no step of 40 halvings is accepted.
    fn line_search(
        &mut self,
        x0: &[f64],
        f: f64,
        nu: f64,
        s: &mut DefaultSolver<f64>,
        report: &mut GenericReport,
        bufs: &mut SqpBuffers,
    ) -> Option<(f64, f64)> {
        let (nvar, n_rows) = (self.nvar, self.n_rows);
        let SqpBuffers { ad, ztrial, ctrial, yqp, d, .. } = bufs;
        let viol0 = self.viol(&self.c);
        let phi0 = f + nu * viol0;
        let gd: f64 = self.grad.iter().zip(d.iter()).map(|(g, d)| g * d).sum();
        let deriv = (gd - nu * viol0).min(0.0);
        let armijo = 1e-4;
        let mut alpha = 1.0;
        for trial in 0..40 {
            for i in 0..nvar {
                ztrial[i] = self.z[i] + alpha * d[i];
            }
            let ft = self.timed_values(ztrial, x0, ctrial);
            let phit = ft + nu * self.viol(ctrial);
            let tiny = 1e-12 * (1.0 + phi0.abs());
            if ft.is_finite() && phit <= phi0 + armijo * alpha * deriv + tiny {
                return Some((alpha, ft));
            }
            if trial == 0 && self.settings.second_order_correction && ft.is_finite() {
                // b_soc = A d - c(z + d).
                self.a.mul(d, ad);
                for i in 0..n_rows {
                    ad[i] -= ctrial[i];
                }
                if s.update_b(&*ad).is_ok() {
                    s.solve();
                    report.qp_solves += 1;
                    report.qp_iterations += s.solution.iterations as usize;
                    if matches!(s.solution.status, SolverStatus::Solved | SolverStatus::AlmostSolved)
                        && s.solution.x.iter().all(|v| v.is_finite())
                    {
                        for i in 0..nvar {
                            ztrial[i] = self.z[i] + s.solution.x[i];
                        }
                        let ft = self.timed_values(ztrial, x0, ctrial);
                        let phit = ft + nu * self.viol(ctrial);
                        if ft.is_finite() && phit <= phi0 + armijo * deriv + tiny {
                            yqp.copy_from_slice(&s.solution.z);
                            report.second_order_corrections += 1;
                            return Some((alpha, ft));
                        }
                    }
                }
            }
            alpha *= 0.5;
        }
        None
    }

    /// The objective `J` of a primal point given in the solution layouts, for checks.
    pub fn objective_of(
        &mut self,
        x: &[f64],
        u: &[f64],
        slacks: &[f64],
        sigma: &[f64],
        xref: &[f64],
        obstacles: &[f64],
    ) -> Option<f64> {
        let g = Guess { x, u, slacks, sigma, duals: &[] };
        let x0 = x.get(..self.sz.nx)?.to_vec();
        if !self.check_inputs(&x0, xref, obstacles, &Some(WarmStart::Guess(g))) {
            return None;
        }
        self.fill_params(xref, obstacles);
        let (z0, y0) = (self.z.clone(), self.y.clone());
        self.initial_point(&x0, Some(WarmStart::Guess(g)));
        let z = self.z.clone();
        let mut c = vec![0.0; self.n_rows];
        let f = self.values(&z, &x0, &mut c);
        self.z = z0;
        self.y = y0;
        Some(f)
    }
}
