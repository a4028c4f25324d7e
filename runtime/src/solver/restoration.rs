//! The restoration phase: the forward simulation of the inputs from `x0`, states pushed into
//! their bounds, a new start with its multipliers estimated.

#[cfg(not(feature = "std"))]
use crate::math::Float as _;

use super::barrier::MuUpdate;
use super::ipm::{push_into_disk, speed_slack};
use super::line_search::{Step, GAMMA_THETA};
use super::shape::{with_shape, Dyn, Fixed};
use super::state::IterState;
use super::{Solver, Status};
use crate::problem::Ocp;

/// What the main loop does after [`Solver::restoration`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Restoration {
    /// Take the line search's step.
    Step,
    /// A restoration's point is the new iterate: the next iteration starts there.
    Restart,
    /// The solve ends with this status.
    Stop(Status),
}

impl<P: Ocp> Solver<P> {
    /// The point `v` pushed into the interior of its bounds `[l, h]` by the relative push
    /// `push`, as the cold start pushes (IPOPT's `bound_push` and `bound_frac`).
    #[inline]
    pub(super) fn pushed(v: f64, l: f64, h: f64, push: f64) -> f64 {
        let mx = |a: f64, b: f64| if a > b { a } else { b };
        let mn = |a: f64, b: f64| if a < b { a } else { b };
        match (l.is_finite(), h.is_finite()) {
            (true, true) => {
                let pl = mn(push * mx(l.abs(), 1.0), push * (h - l));
                let pu = mn(push * mx(h.abs(), 1.0), push * (h - l));
                mn(mx(v, l + pl), h - pu)
            }
            (true, false) => mx(v, l + push * mx(l.abs(), 1.0)),
            (false, true) => mn(v, h - push * mx(h.abs(), 1.0)),
            (false, false) => v,
        }
    }

    /// Feasibility restoration into `self.trial`, from `self.it`; returns the trial's
    /// constraint violation `theta` (`||c||_1`, as the filter measures it) and the sum of the
    /// magnitudes of its terms (the scale of its rounding errors).
    ///
    /// The optimal control problem's own restoration phase: where IPOPT minimizes the
    /// constraint violation near the current point, a multiple-shooting problem has a point
    /// that satisfies every dynamics row exactly next to any iterate, the forward simulation of
    /// its inputs from `x0` (the way Crocoddyl's feasibility-driven DDP closes its gaps). The
    /// inputs and dynamics slacks are kept, pushed into the interior of their bounds by the
    /// cold start's `bound_push`; each state is `phi(w_{k-1})`, kept where it is inside its
    /// bounds and pushed into them otherwise (the only place a gap can stay open: a simulated
    /// state outside its bounds); the soft rows start feasible, `t = max(g + sigma, push)` and
    /// `sigma = t - g`. The bound multipliers are centred at `mu_r` and the dynamics
    /// multipliers dropped: the point is a new start, at a barrier parameter that keeps the
    /// next steps off the boundary. The main loop then rescales the objective there and
    /// estimates the multipliers (`estimate_multipliers`).
    pub(super) fn restore(&mut self, mu_r: f64) -> (f64, f64) {
        let (n, nx, nw, np) = (P::N, P::NX, P::NW, P::NP);
        let push = self.settings.bound_push;
        self.trial.v.copy_from_slice(&self.it.v);
        self.trial.sigma.copy_from_slice(&self.it.sigma);
        self.trial.lam.fill(0.0);
        let (mut theta, mut magnitude) = (0.0, 0.0);
        for k in 0..n {
            let a = k * nw;
            let first = if k == 0 { nx } else { 0 };
            for i in a + first..a + nw {
                self.trial.v[i] = Self::pushed(self.trial.v[i], self.lo[i], self.hi[i], push);
            }
            if let Some(sn) = Self::SPEED {
                // Inside the disk, the slack on the row: feasible.
                push_into_disk(sn, &mut self.trial.v[a..a + nw], push);
                let c = speed_slack(sn, &self.trial.v[a..a + nw]).0;
                let t = if c > 0.0 { c } else { push };
                self.trial.tn[k] = t;
                self.trial.zn[k] = mu_r / t;
                self.trial.yn[k] = mu_r / t;
                theta += (c - t).abs();
                magnitude += c.abs() + t;
            }
            let w = &self.trial.v[a..a + nw];
            let pk = &self.p[k * np..(k + 1) * np];
            let (r0, nr) = (Self::soft_at(k), Self::rows_at(k));
            Self::values_at(k, w, pk, &mut self.trial_phi, &mut self.trial_g[..nr]);
            for j in 0..nr {
                let r = r0 + j;
                let g = self.trial_g[j];
                let t = (g + self.trial.sigma[r]).max(push);
                self.trial.t[r] = t;
                self.trial.sigma[r] = t - g;
                let z = mu_r / t;
                self.trial.zt[r] = z;
                self.trial.y[r] = z;
                theta += (g + self.trial.sigma[r] - t).abs();
                magnitude += g.abs() + self.trial.sigma[r].abs() + t;
            }
            // A simulated state inside its bounds stays where it is (strictly inside, the
            // barrier is defined there); one outside, or on a bound, is pushed inside and
            // leaves its gap.
            let b = (k + 1) * nw;
            for i in 0..nx {
                let (phi, l, h) = (self.trial_phi[i], self.lo[b + i], self.hi[b + i]);
                let x = if phi > l && phi < h { phi } else { Self::pushed(phi, l, h, push) };
                theta += (phi - x).abs();
                magnitude += phi.abs() + x.abs();
                self.trial.v[b + i] = x;
            }
        }
        for &(a, b) in &self.spans {
            for i in a..b {
                let v = self.trial.v[i];
                self.trial.zl[i] = if self.has_lo[i] { mu_r / (v - self.lo[i]) } else { 0.0 };
                self.trial.zu[i] = if self.has_hi[i] { mu_r / (self.hi[i] - v) } else { 0.0 };
            }
        }
        self.inv_current = false;
        (theta, magnitude)
    }

    /// Multipliers for a restoration's point, whose values and Jacobians are evaluated (at the
    /// scale chosen there) and whose bound multipliers are centred on `mu`: the dynamics
    /// multipliers from stationarity in the states, backward from `x_N` (the costate
    /// recursion, exact in the states), and the bound multipliers of every other variable from
    /// its stationarity row `r = dL/dw_i` without them, `z_l = mu / s_l + max(r, 0)` and
    /// `z_u = mu / s_u + max(-r, 0)`. A centred point's multipliers know nothing of the
    /// objective: where its gradient pushes a variable into a bound (a target kilometres away,
    /// the dynamics slack that would close the distance), the barrier's curvature `z / s` of
    /// the centred multiplier is far too small, and each Newton step overshoots that bound by
    /// orders of magnitude, so that the fraction to the boundary cuts it to nothing.
    pub(super) fn estimate_multipliers(&mut self, mu: f64) {
        let (n, nw, nx) = (P::N, P::NW, P::NX);
        let base = n * nw;
        for i in 0..nx {
            let j = base + i;
            self.it.lam[(n - 1) * nx + i] = self.grad[j] - self.it.zl[j] + self.it.zu[j];
        }
        for k in (0..n).rev() {
            let base = k * nw;
            for i in 0..nw {
                let j = base + i;
                self.res[i] =
                    if i < nx { self.grad[j] - self.it.zl[j] + self.it.zu[j] } else { self.grad[j] };
            }
            for ri in 0..self.structure.runs.len() {
                let run = self.structure.runs[ri];
                with_shape!(run.m, run.nl, |shape| self.run_stationarity(k, run, shape));
            }
            if k > 0 {
                self.it.lam[(k - 1) * nx..k * nx].copy_from_slice(&self.res[..nx]);
            }
            if let Some(sn) = Self::SPEED {
                // The speed-norm multipliers as the bounds' below: centred on the slack, plus what
                // the stationarity rows of vx and vy push outwards along v (`-r . v / |v|`, taken
                // by the row's gradient `v / V`); its term then leaves the rows for the box bounds.
                let (_, a, b) = speed_slack(sn, &self.it.v[base..base + nw]);
                let r = (a * a + b * b).sqrt();
                let out = if r > 0.0 { -(self.res[sn.vx] * a + self.res[sn.vy] * b) / r } else { 0.0 };
                let z = mu / self.it.tn[k] + if out > 0.0 && r > 0.0 { out * sn.max / r } else { 0.0 };
                self.it.zn[k] = z;
                self.it.yn[k] = z;
                self.res[sn.vx] += z / sn.max * a;
                self.res[sn.vy] += z / sn.max * b;
            }
            for i in nx..nw {
                let j = base + i;
                let r = self.res[i];
                let v = self.it.v[j];
                if self.has_lo[j] {
                    self.it.zl[j] = mu / (v - self.lo[j]) + r.max(0.0);
                }
                if self.has_hi[j] {
                    self.it.zu[j] = mu / (self.hi[j] - v) + (-r).max(0.0);
                }
            }
        }
        self.inv_current = false;
    }

    /// The restoration test after a line search: entered when no trial point was acceptable
    /// (with a violation above the tolerance) or the steps crawl. Crawling: accepted steps
    /// below a tenth of the Newton step that leave the violation where it was, the Newton step
    /// pointing far out of the bounds (a target kilometres away, an unrelated start). A
    /// primal-dual warm start is trusted longer: its short steps are most often a few bounds
    /// becoming active, which a restoration (the barrier parameter back at `restoration_mu`)
    /// would only slow down.
    pub(super) fn restoration(&mut self, st: &mut IterState, step: &Step) -> Restoration {
        let s = self.settings;
        let theta0 = step.theta0;
        if step.accepted && theta0 > s.tolerance && step.alpha < 0.1 && step.merit.theta > 0.9 * theta0 {
            st.crawl += 1;
        } else {
            st.crawl = 0;
        }
        let crawl_limit =
            if st.warm_mode { s.restoration_short_steps_warm } else { s.restoration_short_steps };
        let crawled = step.accepted && st.crawl >= crawl_limit;
        if !(crawled || (!step.accepted && theta0 > s.tolerance)) {
            return Restoration::Step;
        }
        st.crawl = 0;
        self.filter.clear();
        st.restorations += 1;
        let mu_r = st.mu.max(s.restoration_mu);
        let (theta_r, theta_r_magnitude) = self.restore(mu_r);
        // Progress: less violation than here, and (unless feasible) than every earlier
        // restoration's point, so that restorations cannot cycle.
        if !theta_r.is_finite() {
            // The simulation overflows (inputs of 1e300): no verdict on feasibility.
            return Restoration::Stop(Status::NumericalError);
        }
        // (A violation at the rounding level of its terms is none: soft rows of
        // obstacles 1e30 m away have `g` of 1e60.)
        let feasible = theta_r <= s.tolerance.max(10.0 * f64::EPSILON * theta_r_magnitude);
        let progress = feasible
            || (theta_r <= (1.0 - GAMMA_THETA) * theta0
                && theta_r <= (1.0 - GAMMA_THETA) * st.theta_restored);
        if progress {
            st.theta_restored = st.theta_restored.min(theta_r);
            core::mem::swap(&mut self.it, &mut self.trial);
            if st.best_is_it {
                core::mem::swap(&mut self.best, &mut self.trial);
                st.best_is_it = false;
            }
            // A new start: its own objective scale, its multipliers estimated.
            st.rescale = true;
            st.estimate = true;
            self.scale = 1.0;
            self.start_scale = f64::NAN;
            st.mu = mu_r;
            st.warm_mode = false;
            st.values_current = false;
            st.current_merit = None;
            st.barrier.restart();
            return Restoration::Restart;
        }
        // The restoration cannot reduce the violation (a simulated state outside its
        // bounds keeps its gap): three times, and the constraints look infeasible here,
        // unless the violation is within the acceptable tolerance (at magnitudes where
        // rounding decides the comparisons).
        st.failed_restorations += 1;
        if st.failed_restorations >= 3 && theta0 > s.acceptable_tolerance {
            return Restoration::Stop(Status::LocallyInfeasible);
        }
        Restoration::Step
    }
}
