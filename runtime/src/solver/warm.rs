//! Warm starts: the start point of a solve (cold, a guess, the previous solution), the shift of
//! the stored solution to the next control cycle, and the export of the returned iterate.

use super::{ipm, ShiftPolicy, Solver, WarmStart};
use crate::problem::Ocp;

/// Copies stage blocks of length `len` one stage forward (`a[k] = a[k + 1]`), the last of the
/// `count` blocks duplicated.
fn shift_blocks(a: &mut [f64], len: usize, count: usize) {
    if count < 2 || a.len() < len * count {
        return;
    }
    a.copy_within(len..len * count, 0);
}

impl<P: Ocp> Solver<P> {
    /// Whether a previous solution is stored for [`WarmStart::Previous`].
    pub fn has_warm_start(&self) -> bool {
        self.has_warm
    }

    /// Stage `k` of the stored previous solution (`w_k` for `k < N`, `x_N` for `k == N`), or
    /// `None` when there is none or `k > N`.
    pub fn warm_start_stage(&self, k: usize) -> Option<&[f64]> {
        if !self.has_warm || k > P::N {
            return None;
        }
        let len = if k < P::N { P::NW } else { P::NX };
        self.warm.v.get(k * P::NW..k * P::NW + len)
    }

    /// Forgets the stored previous solution: the next `WarmStart::Previous` starts cold.
    pub fn reset_warm_start(&mut self) {
        self.has_warm = false;
    }

    /// Shifts the stored previous solution one stage for the next control cycle, primal and
    /// dual: stage `k` takes stage `k + 1`'s values, the last stage is duplicated (`w_{N-1}` keeps
    /// its controls and takes `x_N` as its state). With [`ShiftPolicy::HoldTail`] the controls
    /// and slacks of the stages `M - 1..N` (and their bound multipliers) stay where they are.
    /// No allocation.
    pub fn shift(&mut self) {
        if !self.has_warm {
            return;
        }
        let (n, nx, nw) = (P::N, P::NX, P::NW);
        // The first stage whose controls and slacks stay: `n` (none) for the classic shift.
        let hold = match self.settings.shift {
            ShiftPolicy::HoldTail if P::M >= 1 && P::M < n => P::M - 1,
            _ => n,
        };
        let w = &mut self.warm;
        for a in [&mut w.v, &mut w.zl, &mut w.zu] {
            if n >= 2 {
                // Whole stages before `hold` in one move; from `hold` on, the states only.
                let whole = hold.min(n - 1);
                a.copy_within(nw..(whole + 1) * nw, 0);
                for k in whole..n - 1 {
                    a.copy_within((k + 1) * nw..(k + 1) * nw + nx, k * nw);
                }
            }
            // w_{N-1}: state from x_N, controls duplicated (or held).
            a.copy_within(n * nw..n * nw + nx, (n - 1) * nw);
        }
        shift_blocks(&mut w.lam, nx, n);
        for a in [&mut w.tn, &mut w.zn, &mut w.yn] {
            shift_blocks(a, 1, Self::NNORM);
        }
        // The CBF rows within their stages, the clearance rows within theirs (the last CBF
        // stage keeps its own rows).
        let head = Self::MH * P::NG;
        for a in [&mut w.sigma, &mut w.t, &mut w.y, &mut w.zt] {
            let at = head.min(a.len());
            let (cbf, clearance) = a.split_at_mut(at);
            shift_blocks(cbf, P::NG, Self::MH);
            shift_blocks(clearance, P::NG_TAIL, n - Self::MH);
        }
    }

    /// Sets `self.it` from the warm start; returns whether the start was warm (primal-dual).
    pub(super) fn initialize(&mut self, warm: &WarmStart<'_>) -> bool {
        let (n, nx, nu, ns, nw) = (P::N, P::NX, P::NU, P::NS, P::NW);
        let s = self.settings;
        let mut from_previous = false;
        self.inv_current = false;
        self.it.sigma.fill(0.0);
        self.it.lam.fill(0.0);
        match warm {
            WarmStart::Previous if self.has_warm => {
                // The previous solution moves in (a swap, not a copy); `warm` is refilled at the end.
                core::mem::swap(&mut self.it, &mut self.warm);
                from_previous = true;
            }
            WarmStart::Guess(g) => {
                for k in 0..n {
                    let w = &mut self.it.v[k * nw..(k + 1) * nw];
                    w[..nx].copy_from_slice(&g.x[k * nx..(k + 1) * nx]);
                    w[nx..nx + nu].copy_from_slice(&g.u[k * nu..(k + 1) * nu]);
                    if g.slack.is_empty() {
                        w[nx + nu..].fill(0.0);
                    } else {
                        w[nx + nu..].copy_from_slice(&g.slack[k * ns..(k + 1) * ns]);
                    }
                }
                self.it.v[n * nw..].copy_from_slice(&g.x[n * nx..(n + 1) * nx]);
                if !g.sigma.is_empty() {
                    self.it.sigma.copy_from_slice(g.sigma);
                }
                if !g.lam.is_empty() {
                    self.it.lam.copy_from_slice(g.lam);
                }
            }
            _ => {
                for k in 0..n {
                    let w = &mut self.it.v[k * nw..(k + 1) * nw];
                    w[..nx].copy_from_slice(&self.x0);
                    w[nx..].fill(0.0);
                }
                self.it.v[n * nw..].copy_from_slice(&self.x0);
            }
        }
        self.it.v[..nx].copy_from_slice(&self.x0);
        // A primal-dual warm start (the previous solution, or a guess with multipliers) starts at
        // the small warm barrier parameter; a primal-only guess starts at the cold one.
        let warm_started = from_previous || matches!(warm, WarmStart::Guess(g) if !g.lam.is_empty());
        // Evaluated with the scale 1 until `set_scale` chooses the solve's.
        self.scale = 1.0;
        self.start_scale = if from_previous { self.warm_scale } else { 1.0 };
        self.start_duals = from_previous;
        let mu0 = if warm_started { s.warm_mu_init } else { s.mu_init };
        let push = if warm_started { s.warm_bound_push } else { s.bound_push };
        // Speed norm: each stage's (vx, vy) pulled strictly inside the disk by the relative push
        // (towards 0, so that it stays inside its box bounds too).
        if let Some(sn) = Self::SPEED {
            for k in 0..n {
                ipm::push_into_disk(sn, &mut self.it.v[k * nw..(k + 1) * nw], push);
            }
        }
        // Push into the bounds; centre or keep the bound multipliers. Only the bounded variables:
        // the others have zero multipliers in every buffer, always.
        let mx = |a: f64, b: f64| if a > b { a } else { b };
        let mn = |a: f64, b: f64| if a < b { a } else { b };
        for &(a, b) in &self.spans {
            for i in a..b {
                let (l, h) = (self.lo[i], self.hi[i]);
                let (lf, hf) = (self.has_lo[i], self.has_hi[i]);
                let v = &mut self.it.v[i];
                if lf && hf {
                    let pl = mn(push * mx(l.abs(), 1.0), push * (h - l));
                    let pu = mn(push * mx(h.abs(), 1.0), push * (h - l));
                    *v = mn(mx(*v, l + pl), h - pu);
                } else if lf {
                    *v = mx(*v, l + push * mx(l.abs(), 1.0));
                } else {
                    *v = mn(*v, h - push * mx(h.abs(), 1.0));
                }
                let (zl, zu) = (&mut self.it.zl[i], &mut self.it.zu[i]);
                let cl = if lf { mu0 / (*v - l) } else { 0.0 };
                let cu = if hf { mu0 / (h - *v) } else { 0.0 };
                if from_previous {
                    *zl = if lf { mx(*zl, 1e-2 * cl) } else { 0.0 };
                    *zu = if hf { mx(*zu, 1e-2 * cu) } else { 0.0 };
                } else {
                    *zl = cl;
                    *zu = cu;
                }
            }
        }
        // Soft rows: t = max(g + sigma, push), sigma = t - g (feasible).
        for k in 0..n {
            let w = &self.it.v[k * nw..(k + 1) * nw];
            let pk = &self.p[k * P::NP..(k + 1) * P::NP];
            let (r0, nr) = (Self::soft_at(k), Self::rows_at(k));
            if nr == 0 {
                continue;
            }
            Self::values_at(k, w, pk, &mut self.trial_phi, &mut self.trial_g[..nr]);
            for j in 0..nr {
                let r = r0 + j;
                let g = self.trial_g[j];
                let tpush = push.max(1e-8);
                let t = if g.is_finite() { (g + self.it.sigma[r]).max(tpush) } else { 1.0 };
                self.it.t[r] = t;
                self.it.sigma[r] = if g.is_finite() { t - g } else { 0.0 };
                let centred = mu0 / t;
                if from_previous {
                    self.it.zt[r] = self.it.zt[r].max(1e-2 * centred);
                } else {
                    self.it.zt[r] = centred.max(2.0 * self.soft_weight * self.it.sigma[r]);
                }
                self.it.y[r] = self.it.zt[r];
            }
        }
        // Speed norm: the slack on the row (`tn = c`: the point is inside the disk), its
        // multipliers centred or kept.
        if let Some(sn) = Self::SPEED {
            let tpush = push.max(1e-8);
            for k in 0..n {
                let c = ipm::speed_slack(sn, &self.it.v[k * nw..(k + 1) * nw]).0;
                let t = if c > 0.0 { c } else { tpush };
                self.it.tn[k] = t;
                let centred = mu0 / t;
                self.it.zn[k] = if from_previous { mx(self.it.zn[k], 1e-2 * centred) } else { centred };
                self.it.yn[k] = self.it.zn[k];
            }
        }
        warm_started
    }

    pub(super) fn export_best(&mut self) {
        let (n, nx, nu, ns, nw) = (P::N, P::NX, P::NU, P::NS, P::NW);
        let b = &self.best;
        let sol = &mut self.solution;
        for k in 0..n {
            let w = &b.v[k * nw..(k + 1) * nw];
            sol.x[k * nx..(k + 1) * nx].copy_from_slice(&w[..nx]);
            sol.u[k * nu..(k + 1) * nu].copy_from_slice(&w[nx..nx + nu]);
            sol.slack[k * ns..(k + 1) * ns].copy_from_slice(&w[nx + nu..]);
        }
        sol.x[n * nx..].copy_from_slice(&b.v[n * nw..]);
        sol.sigma.copy_from_slice(&b.sigma);
        // The multipliers of the unscaled problem.
        let sf = self.best_scale;
        for (d, y) in sol.y.iter_mut().zip(&b.y) {
            *d = y / sf;
        }
        for (d, l) in sol.lam.iter_mut().zip(&b.lam) {
            *d = l / sf;
        }
    }
}
