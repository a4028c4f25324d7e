//! The barrier: its terms in the Newton system (weights, gradient, complementarity targets),
//! and the strategies that update its parameter `mu`, one type each behind [`MuUpdate`].

#[cfg(not(feature = "std"))]
use crate::math::Float as _;

use super::ipm::speed_slack;
use super::residuals::Errors;
use super::{MuStrategy, Solver};
use crate::problem::Ocp;

/// A strategy for the barrier parameter: IPOPT's `MuUpdate`. The main loop asks it for the
/// step's `mu` once the residuals of the iterate are known, whether the step is Mehrotra's
/// predictor-corrector, and tells it of a new start.
pub(super) trait MuUpdate {
    /// Updates `mu` (floored at `mu_min`) for the step from the current iterate, whose
    /// residuals are `err` (its barrier error updated with `mu`) and KKT error `e0`.
    fn update<P: Ocp>(&mut self, solver: &Solver<P>, mu: &mut f64, mu_min: f64, err: &mut Errors, e0: f64);
    /// Whether the step is Mehrotra's predictor-corrector, which chooses `mu` itself
    /// ([`Solver::predictor_corrector`]); otherwise a plain barrier step at `mu`.
    fn predicts(&self) -> bool;
    /// A restoration's point: a new start.
    fn restart(&mut self);
}

/// The Fiacco-McCormick monotone update ([`MuStrategy::Monotone`], IPOPT's):
/// `mu+ = max(mu_min, min(kappa_mu mu, mu^theta_mu))` while the barrier problem's scaled error is
/// `<= kappa_eps mu`.
#[derive(Debug, Clone, Copy)]
pub(super) struct Monotone;

impl Monotone {
    /// The decrease of `mu` while its barrier problem is solved.
    #[inline(always)]
    fn decrease<P: Ocp>(solver: &Solver<P>, mu: &mut f64, mu_min: f64, err: &mut Errors) {
        let s = &solver.settings;
        while *mu > mu_min && err.barrier <= s.barrier_tol_factor * *mu {
            *mu = mu_min.max((s.mu_linear_decrease * *mu).min(mu.powf(s.mu_superlinear_power)));
            err.barrier = err.kkt.primal.max(err.kkt.dual).max(solver.complementarity(*mu).1 / err.kkt.s_c);
        }
    }
}

impl MuUpdate for Monotone {
    #[inline(always)]
    fn update<P: Ocp>(&mut self, solver: &Solver<P>, mu: &mut f64, mu_min: f64, err: &mut Errors, _e0: f64) {
        Self::decrease(solver, mu, mu_min, err);
    }

    #[inline(always)]
    fn predicts(&self) -> bool {
        false
    }

    #[inline(always)]
    fn restart(&mut self) {}
}

/// IPOPT's adaptive mu with its KKT-error globalization ([`MuStrategy::Adaptive`]): Mehrotra's
/// predictor-corrector ("free" mode) while the KKT error falls, the monotone Fiacco-McCormick
/// update when it stops, back to the free mode once that barrier problem is solved.
#[derive(Debug, Clone, Copy)]
pub(super) struct Adaptive {
    /// In the free mode.
    free: bool,
    /// The last four KKT errors of the free mode, and its iterations.
    recent: [f64; 4],
    free_iters: usize,
}

impl Adaptive {
    /// The free mode, no history.
    const START: Adaptive = Adaptive { free: true, recent: [f64::INFINITY; 4], free_iters: 0 };
}

impl MuUpdate for Adaptive {
    #[inline(always)]
    fn update<P: Ocp>(&mut self, solver: &Solver<P>, mu: &mut f64, mu_min: f64, err: &mut Errors, e0: f64) {
        let s = &solver.settings;
        if self.free {
            let e = e0;
            let worst = self.recent.iter().copied().fold(0.0f64, f64::max);
            // (A NaN error is no progress either.)
            let progress = e <= 0.9999 * worst;
            if self.free_iters >= self.recent.len() && !progress {
                self.free = false;
                *mu = mu_min.max(0.8 * solver.avg_complementarity()).min(s.mu_init);
            }
            self.recent.rotate_left(1);
            self.recent[self.recent.len() - 1] = e;
            self.free_iters += 1;
        } else if err.barrier <= s.barrier_tol_factor * *mu {
            // The monotone phase solved its barrier problem: back to the free mode.
            *self = Self::START;
        }
        if !self.free {
            Monotone::decrease(solver, mu, mu_min, err);
        }
    }

    #[inline(always)]
    fn predicts(&self) -> bool {
        self.free
    }

    #[inline(always)]
    fn restart(&mut self) {
        *self = Self::START;
    }
}

/// The strategy of a solve, dispatched without allocation or a trait object.
#[derive(Debug, Clone, Copy)]
pub(super) enum Barrier {
    Monotone(Monotone),
    Adaptive(Adaptive),
}

impl Barrier {
    /// The strategy `strategy` at the start of a solve.
    pub(super) fn new(strategy: MuStrategy) -> Self {
        match strategy {
            MuStrategy::Monotone => Barrier::Monotone(Monotone),
            MuStrategy::Adaptive => Barrier::Adaptive(Adaptive::START),
        }
    }
}

impl MuUpdate for Barrier {
    #[inline(always)]
    fn update<P: Ocp>(&mut self, solver: &Solver<P>, mu: &mut f64, mu_min: f64, err: &mut Errors, e0: f64) {
        match self {
            Barrier::Monotone(b) => b.update(solver, mu, mu_min, err, e0),
            Barrier::Adaptive(b) => b.update(solver, mu, mu_min, err, e0),
        }
    }

    #[inline(always)]
    fn predicts(&self) -> bool {
        match self {
            Barrier::Monotone(b) => b.predicts(),
            Barrier::Adaptive(b) => b.predicts(),
        }
    }

    #[inline(always)]
    fn restart(&mut self) {
        match self {
            Barrier::Monotone(b) => b.restart(),
            Barrier::Adaptive(b) => b.restart(),
        }
    }
}

impl<P: Ocp> Solver<P> {
    /// Barrier weight of every variable at `self.it` into `bsig`, and the inverse slacks to the
    /// bounds into `inv_sl`/`inv_su`. One pass without a branch over the bounded variables: where
    /// one side's bound is infinite its slack is infinite, its inverse zero and its multiplier
    /// zero, so it adds nothing. The weight does not depend on the barrier parameter: one
    /// factorization serves every right-hand side of the iteration.
    pub(super) fn barrier_terms(&mut self) {
        for &(a, b) in &self.spans {
            let (v, lo, hi) = (&self.it.v[a..b], &self.lo[a..b], &self.hi[a..b]);
            let (zl, zu) = (&self.it.zl[a..b], &self.it.zu[a..b]);
            let (il, iu) = (&mut self.inv_sl[a..b], &mut self.inv_su[a..b]);
            let bs = &mut self.bsig[a..b];
            let len = b - a;
            if !self.inv_current {
                // (The step's update leaves them current for the next iteration.)
                for i in 0..len {
                    il[i] = 1.0 / (v[i] - lo[i]);
                    iu[i] = 1.0 / (hi[i] - v[i]);
                }
            }
            for i in 0..len {
                bs[i] = zl[i] * il[i] + zu[i] * iu[i];
            }
        }
        self.inv_current = true;
        // The speed-norm rows, condensed: `yn (-Hess c) + (zn / tn) grad c grad c'`, i.e.
        // `(yn / V) I + zn / (tn V^2) v v'` in `(vx, vy)`.
        if let Some(sn) = Self::SPEED {
            let (nw, vinv) = (P::NW, 1.0 / sn.max);
            for k in 0..P::N {
                let (_, a, b) = speed_slack(sn, &self.it.v[k * nw..(k + 1) * nw]);
                let (y, d) = (self.it.yn[k] * vinv, self.it.zn[k] / self.it.tn[k] * vinv * vinv);
                let h = &mut self.nhess[3 * k..3 * k + 3];
                h[0] = y + d * a * a;
                h[1] = d * a * b;
                h[2] = y + d * b * b;
            }
        }
    }

    /// The barrier gradient `tgt_hi / s_u - tgt_lo / s_l` of every bounded variable into
    /// `bgrad` (with every target `mu`: the gradient of `-mu sum ln s`), after `barrier_terms`.
    pub(super) fn barrier_gradient(&mut self) {
        for &(a, b) in &self.spans {
            let (il, iu) = (&self.inv_sl[a..b], &self.inv_su[a..b]);
            let (tl, tu) = (&self.tgt_lo[a..b], &self.tgt_hi[a..b]);
            let bg = &mut self.bgrad[a..b];
            for i in 0..b - a {
                bg[i] = tu[i] * iu[i] - tl[i] * il[i];
            }
        }
        // The speed-norm rows: `-grad c (tgt / tn - (zn / tn) (c - tn))`, with `-grad c = v / V`,
        // on top of the box bounds' part (zero for an unbounded side: its inverse slack is zero).
        if let Some(sn) = Self::SPEED {
            let nw = P::NW;
            for k in 0..P::N {
                let (c, a, b) = speed_slack(sn, &self.it.v[k * nw..(k + 1) * nw]);
                let (t, z) = (self.it.tn[k], self.it.zn[k]);
                let g = (self.tgt_n[k] / t - z / t * (c - t)) / sn.max;
                for (i, v) in [(k * nw + sn.vx, a), (k * nw + sn.vy, b)] {
                    self.bgrad[i] = self.tgt_hi[i] * self.inv_su[i] - self.tgt_lo[i] * self.inv_sl[i] + g * v;
                }
            }
        }
    }

    /// The average complementarity `s z` over every bound pair and soft-row pair of `self.it`.
    pub(super) fn avg_complementarity(&self) -> f64 {
        let (mut sum, mut count) = (0.0, 0usize);
        for &(a, b) in &self.spans {
            for i in a..b {
                if self.has_lo[i] {
                    sum += self.it.zl[i] * (self.it.v[i] - self.lo[i]);
                    count += 1;
                }
                if self.has_hi[i] {
                    sum += self.it.zu[i] * (self.hi[i] - self.it.v[i]);
                    count += 1;
                }
            }
        }
        for (t, z) in self.it.t.iter().zip(&self.it.zt) {
            sum += t * z;
            count += 1;
        }
        for (t, z) in self.it.tn.iter().zip(&self.it.zn) {
            sum += t * z;
            count += 1;
        }
        sum / count.max(1) as f64
    }

    /// `(average complementarity of self.it, the same after the step in dv/dz.. with primal
    /// and dual step sizes ap, ad)`: Mehrotra's probe of how far the affine step gets.
    pub(super) fn affine_complementarity(&self, ap: f64, ad: f64) -> (f64, f64) {
        let (mut now, mut then, mut count) = (0.0, 0.0, 0usize);
        let it = &self.it;
        for &(a, b) in &self.spans {
            for i in a..b {
                if self.has_lo[i] {
                    let (sl, zl) = (it.v[i] - self.lo[i], it.zl[i]);
                    now += sl * zl;
                    then += (sl + ap * self.dv[i]) * (zl + ad * self.dzl[i]);
                    count += 1;
                }
                if self.has_hi[i] {
                    let (su, zu) = (self.hi[i] - it.v[i], it.zu[i]);
                    now += su * zu;
                    then += (su - ap * self.dv[i]) * (zu + ad * self.dzu[i]);
                    count += 1;
                }
            }
        }
        for r in 0..Self::NSOFT {
            let (t, z) = (it.t[r], it.zt[r]);
            now += t * z;
            then += (t + ap * self.dt[r]) * (z + ad * self.dzt[r]);
            count += 1;
        }
        for k in 0..Self::NNORM {
            let (t, z) = (it.tn[k], it.zn[k]);
            now += t * z;
            then += (t + ap * self.dtn[k]) * (z + ad * self.dzn[k]);
            count += 1;
        }
        let c = count.max(1) as f64;
        (now / c, then / c)
    }

    /// Mehrotra's corrector targets `mu - ds_aff dz_aff` from the affine step in `dv`/`dz..`
    /// (`ds = dv` for a lower bound, `-dv` for an upper one, `dt` for a soft row).
    pub(super) fn corrector_targets(&mut self, mu: f64) {
        for &(a, b) in &self.spans {
            for i in a..b {
                self.tgt_lo[i] = mu - self.dv[i] * self.dzl[i];
                self.tgt_hi[i] = mu + self.dv[i] * self.dzu[i];
            }
        }
        for r in 0..Self::NSOFT {
            self.tgt_t[r] = mu - self.dt[r] * self.dzt[r];
        }
        for k in 0..Self::NNORM {
            self.tgt_n[k] = mu - self.dtn[k] * self.dzn[k];
        }
    }

    /// Every complementarity target `mu` (a plain barrier step; 0 for Mehrotra's predictor).
    /// Not inlined: with the predictor's constant 0 inlined, the fills become `memset` calls,
    /// slower on these short vectors than the loops (callgrind, docs/benchmarks.md).
    #[inline(never)]
    pub(super) fn fill_targets(&mut self, mu: f64) {
        self.tgt_lo.fill(mu);
        self.tgt_hi.fill(mu);
        self.tgt_t.fill(mu);
        self.tgt_n.fill(mu);
    }

    /// Mehrotra's predictor-corrector step, after the factorization of a step for targets 0:
    /// the predictor is the affine step, its longest steps to the boundary and the
    /// complementarity it would reach set `mu = sigma mu_avg` with `sigma = (mu_aff / mu_avg)^3`;
    /// the corrector's targets `mu - ds_aff dz_aff` are solved with the same factorization (the
    /// vector-only backward pass). The forward pass then gives the step.
    pub(super) fn predictor_corrector(&mut self, mu: &mut f64, mu_min: f64) {
        let s = self.settings;
        let tau_aff = s.tau_min.max(1.0 - mu_min);
        let (apa, ada) = self.riccati_forward(tau_aff, false);
        let (avg, aff) = self.affine_complementarity(apa, ada);
        let sigma = (aff / avg).powi(3);
        *mu = if sigma.is_finite() && avg.is_finite() {
            (sigma.min(1.0) * avg).clamp(mu_min, s.mu_init)
        } else {
            mu_min
        };
        self.corrector_targets(*mu);
        self.barrier_gradient();
        self.riccati_backward_vectors();
    }
}
