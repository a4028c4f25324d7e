//! The interior-point iteration as the outline of its parts: evaluation (`eval.rs`), residuals
//! (`residuals.rs`), the barrier strategy (`barrier.rs`), the Newton step (`riccati.rs`), the
//! line search (`line_search.rs`), restoration (`restoration.rs`); the real-time iteration's two
//! phases; and the scalar helpers they share.

#[cfg(not(feature = "std"))]
use crate::math::Float as _;

use super::barrier::MuUpdate;
use super::residuals::Errors;
use super::restoration::Restoration;
use super::state::IterState;
use super::{all_finite, Report, Solver, Status};
use crate::problem::{Ocp, SpeedNorm};

/// The speed-norm row of a stage vector `w`: `(c, vx, vy)` with
/// `c = (V^2 - vx^2 - vy^2) / (2 V)`, which is `>= 0` on the disk `|v| <= V`: close to `V - |v|`
/// near its edge (in m/s, like the box bounds' slacks) and smooth everywhere, unlike `V - |v|`
/// at 0. Its gradient in `(vx, vy)` is `-(vx, vy) / V`, its Hessian `-I / V`.
///
/// The solver keeps the row as IPOPT keeps a nonlinear inequality: `c(w) - tn = 0` with a slack
/// `tn >= 0` under the barrier, so that the fraction to the boundary acts on `tn`, linearly, and
/// the curved row is met to first order by each step (the filter sees `|c - tn|`). Requiring
/// `c > 0` of every trial point instead traps the iterates on the disk's edge: a step along the
/// edge leaves the disk at second order, and the fraction to the boundary cuts it to nothing.
#[inline(always)]
pub(super) fn speed_slack(sn: SpeedNorm, w: &[f64]) -> (f64, f64, f64) {
    let (a, b) = (w[sn.vx], w[sn.vy]);
    ((sn.max * sn.max - a * a - b * b) / (2.0 * sn.max), a, b)
}

/// Scales `(vx, vy)` of `w` towards 0 onto the radius `V (1 - push)` where it lies beyond it, so
/// that the point is strictly inside the disk (and stays inside its box bounds, which contain 0).
pub(super) fn push_into_disk(sn: SpeedNorm, w: &mut [f64], push: f64) {
    // (`push` is a validated setting in (0, 0.5); the comparisons also absorb a NaN.)
    let push = if push > 1e-8 { push } else { 1e-8 };
    let push = if push < 0.5 { push } else { 0.5 };
    let rmax = sn.max * (1.0 - push);
    let (a, b) = (w[sn.vx], w[sn.vy]);
    let r = (a * a + b * b).sqrt();
    if r > rmax {
        let f = rmax / r;
        w[sn.vx] = a * f;
        w[sn.vy] = b * f;
    }
}

/// `x` limited to `[lo, hi]` without `f64::clamp`'s panic when `lo > hi` or a bound is NaN
/// (possible after rounding with hostile inputs): two comparisons (one `maxsd`, one `minsd`),
/// which never panic; a NaN bound then surfaces in the next iteration's finiteness check as a
/// `NumericalError` status.
#[inline(always)]
pub(super) fn clamp_no_panic(x: f64, lo: f64, hi: f64) -> f64 {
    let y = if x > lo { x } else { lo };
    if y < hi {
        y
    } else {
        hi
    }
}

/// `max(m, x)` as one comparison, for the residual maxima (a NaN `x` is not taken: the callers
/// detect NaN separately).
#[inline(always)]
pub(super) fn fmax(m: f64, x: f64) -> f64 {
    if x > m {
        x
    } else {
        m
    }
}

/// Largest step in (0, 1] keeping `s + a ds >= (1 - tau) s` over `(s, ds)` pairs.
#[inline]
pub(super) fn ftb(alpha: f64, s: f64, ds: f64, tau: f64) -> f64 {
    if ds < 0.0 {
        let a = -tau * s / ds;
        if a < alpha {
            return a;
        }
    }
    alpha
}

impl<P: Ocp> Solver<P> {
    /// The main loop from `self.it`: evaluate, keep the best iterate, stop when converged or
    /// at a limit, update the barrier parameter, take a Newton step with a line search (or a
    /// restoration), and pick the returned iterate.
    pub(super) fn iterate(&mut self, start: f64, warm_started: bool) -> Report {
        let mut st = IterState::new(&self.settings, warm_started);
        self.filter.clear();
        let status = loop {
            let (objective, mut err) = self.evaluate(&mut st);
            if !self.evaluation_finite(objective, &err) {
                break Status::NumericalError;
            }
            let e0 = err.kkt.max();
            if self.keep_best(&mut st, objective, &err, e0) {
                break Status::Converged;
            }
            st.barrier.update(self, &mut st.mu, st.mu_min, &mut err, e0);
            if st.iterations >= self.settings.max_iterations {
                break Status::IterationLimit;
            }
            if self.elapsed(start) >= self.settings.time_limit {
                break Status::TimeLimit;
            }
            let Some((ap, ad)) = self.newton_step(&mut st) else {
                break Status::NumericalError;
            };
            st.iterations += 1;
            let step = self.line_search(&mut st, objective, ap, ad);
            match self.restoration(&mut st, &step) {
                Restoration::Step => self.accept(&mut st, &step),
                Restoration::Restart => {}
                Restoration::Stop(status) => break status,
            }
        };
        self.finish(&st, status)
    }

    /// The values and first derivatives at `self.it` (after an accepted trial, the values are
    /// already there), the objective's scale at a new start, the multipliers' estimate at a
    /// restoration's point, and the residuals: `(scaled objective, errors)`.
    #[inline(always)]
    fn evaluate(&mut self, st: &mut IterState) -> (f64, Errors) {
        let objective = if st.values_current {
            self.cost.iter().sum::<f64>() + self.it.sigma.iter().map(|s| self.a2() * s * s).sum::<f64>()
        } else {
            self.eval_values(false)
        };
        self.eval_jacobians();
        let objective = if st.rescale {
            st.rescale = false;
            self.set_scale(objective)
        } else {
            objective
        };
        if st.estimate {
            st.estimate = false;
            self.estimate_multipliers(st.mu);
        }
        (objective, self.errors(st.mu))
    }

    /// Records `self.it` as the best iterate if its KKT error `e0` is the least so far; returns
    /// whether it has converged (every scaled residual `<= tolerance`, then it is the best).
    #[inline(always)]
    fn keep_best(&mut self, st: &mut IterState, objective: f64, err: &Errors, e0: f64) -> bool {
        let report = Report {
            status: Status::IterationLimit,
            iterations: st.iterations,
            kkt: err.kkt,
            objective: objective / self.scale,
            solve_time: 0.0,
            mu: st.mu,
            x0_outside: self.x0_outside,
            objective_scale: self.scale,
            restorations: st.restorations,
        };
        if e0 <= st.best_err {
            st.best_err = e0;
            st.best_is_it = true;
            st.best_report = report;
            self.best_scale = self.scale;
        }
        let tol = self.settings.tolerance;
        if err.kkt.primal <= tol && err.kkt.dual <= tol && err.kkt.complementarity <= tol {
            st.best_is_it = true;
            st.best_report = report;
            self.best_scale = self.scale;
            return true;
        }
        false
    }

    /// The Newton step at `st.mu` with inertia correction (or the strategy's predictor-corrector
    /// step), and its fractions to the boundary `(primal, dual)`; `None` if the factorization
    /// fails or the step is not finite.
    #[inline(always)]
    fn newton_step(&mut self, st: &mut IterState) -> Option<(f64, f64)> {
        self.eval_hessians();
        self.barrier_terms();
        let predict = st.barrier.predicts();
        self.fill_targets(if predict { 0.0 } else { st.mu });
        self.barrier_gradient();
        if !self.factorize() {
            return None;
        }
        if predict {
            self.predictor_corrector(&mut st.mu, st.mu_min);
        }
        // Fraction to the boundary, on the bounds within the forward pass.
        let tau = self.settings.tau_min.max(1.0 - st.mu);
        let (ap, ad) = self.riccati_forward(tau, false);
        if !(all_finite(&self.dv) && all_finite(&self.lam_new)) {
            return None;
        }
        Some((ap, ad))
    }

    /// The end of a solve: the best iterate's report with the loop's `status` (a limit with
    /// every scaled residual `<= acceptable_tolerance` is `Acceptable`), the best iterate
    /// exported as the solution and kept as the next warm start (none after a numerical error).
    fn finish(&mut self, st: &IterState, status: Status) -> Report {
        let mut report = st.best_report;
        match status {
            Status::Converged => report.status = Status::Converged,
            Status::NumericalError => {
                report.status = Status::NumericalError;
            }
            other => {
                let k = &report.kkt;
                let acc = self.settings.acceptable_tolerance;
                report.status = if k.primal <= acc && k.dual <= acc && k.complementarity <= acc {
                    Status::Acceptable
                } else {
                    other
                };
            }
        }
        report.iterations = st.iterations;
        report.restorations = st.restorations;
        let have_best = st.best_err.is_finite();
        if st.best_is_it {
            core::mem::swap(&mut self.best, &mut self.it);
        }
        if have_best {
            self.export_best();
        }
        if status == Status::NumericalError || !have_best {
            self.has_warm = false;
            self.reg_last = 0.0;
        } else {
            core::mem::swap(&mut self.warm, &mut self.best);
            self.has_warm = true;
            self.warm_scale = self.best_scale;
        }
        report
    }

    /// A real-time iteration's preparation at `self.it` (initialized, its `x_0` the predicted
    /// state): the values and derivatives, the KKT residuals of this linearization point, and
    /// the factorization at the barrier parameter `rti_mu`. Status `RealTimeIteration`, or
    /// `NumericalError`.
    pub(super) fn rti_prepare_here(&mut self) -> Report {
        let mu = self.settings.rti_mu;
        let objective = self.eval_values(false);
        self.eval_jacobians();
        let objective = self.set_scale(objective);
        let err = self.errors(mu);
        let mut report = Report {
            status: Status::RealTimeIteration,
            iterations: 0,
            kkt: err.kkt,
            objective: objective / self.scale,
            solve_time: 0.0,
            mu,
            x0_outside: self.x0_outside,
            objective_scale: self.scale,
            restorations: 0,
        };
        if !self.evaluation_finite(objective, &err) {
            report.status = Status::NumericalError;
            return report;
        }
        self.eval_hessians();
        self.barrier_terms();
        self.fill_targets(mu);
        self.barrier_gradient();
        if !self.factorize() {
            report.status = Status::NumericalError;
        }
        report
    }

    /// A real-time iteration's feedback: the Newton step for the measured `x0` (the forward
    /// pass from `dx_0 = x0 - x_0`), cut by the fraction to the boundary, no line search; `x_0`
    /// is then `x0` exactly. `None` when the step is not finite, else the primal step's
    /// fraction of the Newton step.
    pub(super) fn rti_feedback_here(&mut self, x0: &[f64]) -> Option<f64> {
        let nx = P::NX;
        let mu = self.settings.rti_mu;
        for i in 0..nx {
            self.dx0[i] = x0[i] - self.it.v[i];
        }
        let tau = self.settings.tau_min.max(1.0 - mu);
        let (ap, ad) = self.riccati_forward(tau, true);
        if !(all_finite(&self.dv) && all_finite(&self.lam_new)) {
            return None;
        }
        // (Cut by the fraction to the boundary, never floored.)
        self.set_trial(ap, 0.0);
        self.take_step(ap, ad, mu, 0.0);
        self.it.v[..nx].copy_from_slice(x0);
        self.it.is_finite().then_some(ap)
    }
}
