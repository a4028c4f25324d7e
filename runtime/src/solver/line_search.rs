//! IPOPT's filter line search on `(theta, phi_mu)`: the merit values of an iterate (the barrier
//! objective with one logarithm in all, the constraint violation), the trial points with the
//! speed-norm rows' closed-form second-order correction, the backtracking and the filter, and
//! the step taken.

#[cfg(not(feature = "std"))]
use crate::math::Float as _;

use super::ipm::{clamp_no_panic, fmax, speed_slack};
use super::state::IterState;
use super::{Solver, WarmStep};
use crate::problem::Ocp;

/// The filter's margins: a trial must reduce the violation by `GAMMA_THETA theta` or the
/// barrier objective by `GAMMA_PHI theta` (IPOPT's `gamma_theta`, `gamma_phi`).
pub(super) const GAMMA_THETA: f64 = 1e-5;
pub(super) const GAMMA_PHI: f64 = 1e-8;

/// The outcome of a line search: the step to take and what the restoration test reads.
#[derive(Debug, Clone, Copy)]
pub(super) struct Step {
    /// The primal step of the last trial point (the one taken when no trial is accepted: the
    /// primal trial and the multipliers must move by the same fraction), the bound
    /// multipliers' step, and the floor of [`WarmStep::PerComponent`] (0 for none).
    pub(super) alpha: f64,
    pub(super) ad: f64,
    pub(super) floor: f64,
    /// Whether a trial point was acceptable to the filter.
    pub(super) accepted: bool,
    /// The violation at the current iterate, and the merit parts of the last trial point.
    pub(super) theta0: f64,
    pub(super) merit: Merit,
}

/// `sum ln(x_i)` over the barrier slacks with one logarithm in all instead of one per slack: the
/// slacks are multiplied four at a time (each in `[1e-75, 1e75]`, so a product of four is a
/// normal number), each product split into its binary exponent, summed exactly, and its mantissa
/// in `[0.5, 1)`, multiplied up and renormalized every 64 products so it cannot underflow. Each
/// multiplication adds at most one rounding to the product, i.e. `eps` to the logarithm, so
/// `count + |sum|` (in units of `eps`) bounds the rounding error: the magnitude the line search's
/// comparisons allow for. A slack outside the range (or zero, negative, non-finite) makes
/// [`LnSum::finish`] return `None`, and the caller sums the logarithms one by one.
#[derive(Debug, Clone, Copy)]
pub(super) struct LnSum {
    mant: f64,
    expo: i64,
    count: u32,
    ok: bool,
}

impl Default for LnSum {
    fn default() -> Self {
        LnSum { mant: 1.0, expo: 0, count: 0, ok: true }
    }
}

impl LnSum {
    /// `v = f 2^e` with `f` in `[0.5, 1)`, for a positive normal `v`.
    #[inline(always)]
    fn split(v: f64) -> (f64, i64) {
        let bits = v.to_bits();
        let e = ((bits >> 52) & 0x7ff) as i64 - 1022;
        (f64::from_bits((bits & 0x800f_ffff_ffff_ffff) | (1022u64 << 52)), e)
    }

    #[inline(always)]
    fn in_range(x: f64) -> bool {
        (1e-75..=1e75).contains(&x)
    }

    /// Adds `ln a + ln b + ln c + ln d`.
    #[inline(always)]
    fn push4(&mut self, a: f64, b: f64, c: f64, d: f64) {
        let ok = Self::in_range(a) & Self::in_range(b) & Self::in_range(c) & Self::in_range(d);
        self.ok &= ok;
        let p = if ok { (a * b) * (c * d) } else { 1.0 };
        let (f, e) = Self::split(p);
        self.mant *= f;
        self.expo += e;
        self.count += 1;
        if self.count % 64 == 0 {
            let (f, e) = Self::split(self.mant);
            self.mant = f;
            self.expo += e;
        }
    }

    /// `(sum ln x, magnitude)`, or `None` when a slack was out of range.
    fn finish(&self) -> Option<(f64, f64)> {
        if !self.ok {
            return None;
        }
        let sum = self.mant.ln() + self.expo as f64 * core::f64::consts::LN_2;
        Some((sum, 4.0 * self.count as f64 + sum.abs()))
    }
}

/// The parts of the line search's merit values of one iterate that do not depend on `mu`, so
/// that an accepted trial's parts serve the next iteration at any `mu`.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct Merit {
    /// The objective `J`.
    objective: f64,
    /// `sum ln(slack)` over every barrier term, and the magnitude that bounds its rounding error
    /// in units of `eps` (see [`LnSum`]).
    ln_sum: f64,
    ln_abs: f64,
    /// `sum |cost terms|`, the scale of the objective's rounding errors.
    magnitude: f64,
    /// `theta = ||c||_1` and `sum` of the magnitudes of its terms.
    pub(super) theta: f64,
    theta_magnitude: f64,
}

impl Merit {
    /// `(phi_mu, theta, magnitude of phi_mu, magnitude of theta)`.
    fn at(&self, mu: f64) -> (f64, f64, f64, f64) {
        (
            self.objective - mu * self.ln_sum,
            self.theta,
            self.magnitude + mu * self.ln_abs,
            self.theta_magnitude,
        )
    }
}

impl<P: Ocp> Solver<P> {
    /// The merit parts of `self.trial` (its values evaluated into cost/phi/g).
    pub(super) fn merit_trial(&mut self) -> Merit {
        let j = self.eval_values(true);
        self.merit(j, true)
    }

    /// The merit parts of `self.trial` (`trial`) or `self.it`, whose values are in
    /// `cost`/`phi`/`g` and whose objective is `objective`.
    pub(super) fn merit(&self, objective: f64, trial: bool) -> Merit {
        let mut magnitude = self.cost.iter().map(|c| c.abs()).sum::<f64>();
        let tr = if trial { &self.trial } else { &self.it };
        let (n, nw, nx) = (P::N, P::NW, P::NX);
        let nv = Self::NV;
        let (v, lo, hi) = (&tr.v[..nv], &self.lo[..nv], &self.hi[..nv]);
        let (hl, hh) = (&self.has_lo[..nv], &self.has_hi[..nv]);
        // The slacks of variable i (1 for an absent bound: ln 1 = 0, exactly, in the product).
        let sl = |i: usize| if hl[i] { v[i] - lo[i] } else { 1.0 };
        let su = |i: usize| if hh[i] { hi[i] - v[i] } else { 1.0 };
        let mut logs = LnSum::default();
        for &(a, b) in &self.spans {
            let mut i = a;
            while i + 1 < b {
                logs.push4(sl(i), su(i), sl(i + 1), su(i + 1));
                i += 2;
            }
            if i < b {
                logs.push4(sl(i), su(i), 1.0, 1.0);
            }
        }
        let ts = &tr.t[..Self::NSOFT];
        for c in ts.chunks(4) {
            let t = |k: usize| c.get(k).copied().unwrap_or(1.0);
            logs.push4(t(0), t(1), t(2), t(3));
        }
        // The speed-norm slacks (1 past the last one).
        let tn = &tr.tn[..Self::NNORM];
        for c in tn.chunks(4) {
            let t = |k: usize| c.get(k).copied().unwrap_or(1.0);
            logs.push4(t(0), t(1), t(2), t(3));
        }
        let a2 = self.a2();
        for sg in &tr.sigma {
            magnitude += a2 * sg * sg;
        }
        let (ln_sum, ln_abs) = logs.finish().unwrap_or_else(|| {
            // Out of range somewhere: one logarithm per slack (-inf for a zero slack, NaN for a
            // negative one, as the barrier should say).
            let (mut sum, mut abs) = (0.0, 0.0);
            let bounded = self.spans.iter().flat_map(|&(a, b)| a..b);
            for x in bounded.flat_map(|i| [sl(i), su(i)]).chain(ts.iter().copied()).chain(tn.iter().copied())
            {
                let l = x.ln();
                sum += l;
                abs += l.abs();
            }
            (sum, abs)
        });
        let mut theta = 0.0;
        let mut theta_magnitude = 0.0;
        for r in 0..Self::NSOFT {
            theta += (self.g[r] + tr.sigma[r] - tr.t[r]).abs();
            theta_magnitude += self.g[r].abs() + tr.sigma[r].abs() + tr.t[r].abs();
        }
        if let Some(sn) = Self::SPEED {
            for k in 0..n {
                let c = speed_slack(sn, &v[k * nw..(k + 1) * nw]).0;
                theta += (c - tn[k]).abs();
                theta_magnitude += c.abs() + tn[k].abs();
            }
        }
        for k in 0..n {
            let phi = &self.phi[k * nx..(k + 1) * nx];
            let next = &tr.v[(k + 1) * nw..(k + 1) * nw + nx];
            for (p, x) in phi.iter().zip(next) {
                theta += (p - x).abs();
                theta_magnitude += p.abs() + x.abs();
            }
        }
        Merit { objective, ln_sum, ln_abs, magnitude, theta, theta_magnitude }
    }

    /// The trial point `self.it + alpha d` into `self.trial`, each bounded variable and slack
    /// kept at no less than `floor` of its distance to its bound ([`WarmStep::PerComponent`]; 0
    /// for none).
    pub(super) fn set_trial(&mut self, alpha: f64, floor: f64) {
        for i in 0..Self::NV {
            self.trial.v[i] = self.it.v[i] + alpha * self.dv[i];
        }
        for r in 0..Self::NSOFT {
            self.trial.sigma[r] = self.it.sigma[r] + alpha * self.dsigma[r];
            self.trial.t[r] = self.it.t[r] + alpha * self.dt[r];
        }
        // An infinite bound never binds: its floored bound is NaN (`inf - f inf`), and both
        // comparisons with NaN are false.
        let f = floor;
        if f > 0.0 {
            for &(a, b) in &self.spans {
                let (v0, lo, hi) = (&self.it.v[a..b], &self.lo[a..b], &self.hi[a..b]);
                let v = &mut self.trial.v[a..b];
                for i in 0..b - a {
                    let (l, h) = (lo[i] + f * (v0[i] - lo[i]), hi[i] - f * (hi[i] - v0[i]));
                    v[i] = if v[i] < l {
                        l
                    } else if v[i] > h {
                        h
                    } else {
                        v[i]
                    };
                }
            }
            for (t, t0) in self.trial.t.iter_mut().zip(&self.it.t) {
                *t = fmax(f * t0, *t);
            }
        }
        // The speed-norm slacks with the row's exact curvature: `c` is quadratic in v, so
        // `c(v + a d) = c + a grad c' d - a^2 |d|^2 / (2 V)`, and the slack `tn + a dtn` of the
        // linearized row less the last term keeps `c - tn` at `(1 - a)` times its value (a
        // second-order correction in closed form: a step along the disk's edge, a chord, then
        // neither violates the row nor gets cut). The correction stops where it would take the
        // slack below a hundredth of its linear update: the rest stays a violation of the row,
        // which the filter weighs.
        if let Some(sn) = Self::SPEED {
            let nw = P::NW;
            for k in 0..P::N {
                let (da, db) = (self.dv[k * nw + sn.vx], self.dv[k * nw + sn.vy]);
                let lin = self.it.tn[k] + alpha * self.dtn[k];
                let curved = lin - alpha * alpha * (da * da + db * db) / (2.0 * sn.max);
                let least = 0.01 * lin;
                let tn = if curved > least { curved } else { least };
                self.trial.tn[k] = if f > 0.0 { fmax(f * self.it.tn[k], tn) } else { tn };
            }
        }
    }

    /// Moves to the trial point (`self.trial`'s `v`, `sigma` and `t`, from `set_trial(alpha)`):
    /// the multipliers of the equality rows take step `alpha`, the bound multipliers step `ad`
    /// with IPOPT's safeguard, each kept at no less than `floor` times its value
    /// ([`WarmStep::PerComponent`]; 0 for none). The trial's buffer becomes the new iterate, the
    /// old iterate's buffer the trial's (buffers are swapped, not copied).
    pub(super) fn take_step(&mut self, alpha: f64, ad: f64, mu: f64, floor: f64) {
        let nsoft = Self::NSOFT;
        core::mem::swap(&mut self.it, &mut self.trial);
        let old = &self.trial;
        for r in 0..nsoft {
            self.it.y[r] = old.y[r] + alpha * self.dy[r];
        }
        for ((l, lo), ln) in self.it.lam.iter_mut().zip(&old.lam).zip(&self.lam_new) {
            *l = lo + alpha * (ln - lo);
        }
        let kappa = 1e10;
        // (With no floor, a multiplier cut by the fraction to the boundary stays positive.)
        let f = floor;
        {
            // IPOPT's safeguard z in [mu / (kappa s), kappa mu / s]; an unbounded side has
            // s = inf and stays at zero. The inverse slacks of the new iterate are kept
            // for its barrier terms.
            for &(a, b) in &self.spans {
                let (v, lo, hi) = (&self.it.v[a..b], &self.lo[a..b], &self.hi[a..b]);
                let (zl, zu) = (&mut self.it.zl[a..b], &mut self.it.zu[a..b]);
                let (zl0, zu0) = (&old.zl[a..b], &old.zu[a..b]);
                let (dzl, dzu) = (&self.dzl[a..b], &self.dzu[a..b]);
                let (il, iu) = (&mut self.inv_sl[a..b], &mut self.inv_su[a..b]);
                for i in 0..b - a {
                    let (ia, ib) = (1.0 / (v[i] - lo[i]), 1.0 / (hi[i] - v[i]));
                    il[i] = ia;
                    iu[i] = ib;
                    let (x, y) = (mu * ia, mu * ib);
                    let (l, u) =
                        (fmax(f * zl0[i], zl0[i] + ad * dzl[i]), fmax(f * zu0[i], zu0[i] + ad * dzu[i]));
                    zl[i] = clamp_no_panic(l, x / kappa, kappa * x);
                    zu[i] = clamp_no_panic(u, y / kappa, kappa * y);
                }
            }
            self.inv_current = true;
        }
        for r in 0..nsoft {
            let t = self.it.t[r];
            let z = fmax(f * old.zt[r], old.zt[r] + ad * self.dzt[r]);
            self.it.zt[r] = clamp_no_panic(z, mu / (kappa * t), kappa * mu / t);
        }
        for k in 0..Self::NNORM {
            self.it.yn[k] = old.yn[k] + alpha * self.dyn_[k];
            let t = self.it.tn[k];
            let z = fmax(f * old.zn[k], old.zn[k] + ad * self.dzn[k]);
            self.it.zn[k] = clamp_no_panic(z, mu / (kappa * t), kappa * mu / t);
        }
    }

    /// IPOPT's filter line search (without its restoration phase, see
    /// [`Solver::restoration`]) along the Newton step, whose fractions to the boundary are
    /// `(ap, ad)`, from `self.it` with objective `objective`: backtracking from the longest step
    /// until a trial point is acceptable to the filter (the switching condition and Armijo on
    /// f-type steps), or `max_backtracks` trials. The filter is augmented by an accepted
    /// h-type step; `self.trial` holds the last trial point.
    pub(super) fn line_search(&mut self, st: &mut IterState, objective: f64, ap: f64, ad: f64) -> Step {
        let s = self.settings;
        let mu = st.mu;
        if mu != st.filter_mu {
            self.filter.clear();
            st.filter_mu = mu;
        }
        // phi/g/cost still hold the values at `it` (evaluated at the top of the iteration).
        let merit0 = match st.current_merit {
            Some(m) if st.values_current => m,
            _ => self.merit(objective, false),
        };
        let (phi0, theta0, mag0, cmag0) = merit0.at(mu);
        if st.theta_max.is_nan() {
            st.theta_max = 1e4 * theta0.max(1.0);
            st.theta_min = 1e-4 * theta0.max(1.0);
        }
        let dphi = self.barrier_slope(mu);
        let tol_phi = 10.0 * f64::EPSILON * mag0.max(1.0);
        let tol_theta = 10.0 * f64::EPSILON * cmag0.max(1.0);
        // WarmStep::PerComponent: from a warm start, a step that the fraction to the
        // boundary would cut starts from the whole step, each component floored instead.
        let per_component = s.warm_step == WarmStep::PerComponent && st.warm_mode && (ap < 1.0 || ad < 1.0);
        let floor = if per_component { s.component_floor } else { 0.0 };
        let (mut alpha, ad) = if per_component { (1.0, 1.0) } else { (ap, ad) };
        let mut alpha_trial = alpha;
        let mut accepted = false;
        let mut ftype = false;
        let mut last_merit = merit0;
        for _ in 0..s.max_backtracks {
            self.set_trial(alpha, floor);
            alpha_trial = alpha;
            let merit_t = self.merit_trial();
            last_merit = merit_t;
            let (phi_t, th_t, _, _) = merit_t.at(mu);
            if !(phi_t.is_finite() && th_t.is_finite()) || th_t > st.theta_max {
                alpha *= s.backtrack;
                continue;
            }
            let dominated =
                self.filter.iter().any(|&(tf, pf)| th_t >= tf + tol_theta && phi_t >= pf + tol_phi);
            if dominated {
                alpha *= s.backtrack;
                continue;
            }
            let switching =
                dphi < 0.0 && theta0 <= st.theta_min && alpha * (-dphi).powf(2.3) > theta0.powf(1.1);
            if switching {
                if phi_t <= phi0 + s.armijo * alpha * dphi + tol_phi {
                    accepted = true;
                    ftype = true;
                    break;
                }
            } else if th_t <= (1.0 - GAMMA_THETA) * theta0 + tol_theta
                || phi_t <= phi0 - GAMMA_PHI * theta0 + tol_phi
            {
                accepted = true;
                break;
            }
            alpha *= s.backtrack;
        }
        if accepted && !ftype {
            if self.filter.len() == self.filter.capacity() {
                self.filter.remove(0);
            }
            self.filter.push(((1.0 - GAMMA_THETA) * theta0, phi0 - GAMMA_PHI * theta0));
        }
        Step { alpha: alpha_trial, ad, floor, accepted, theta0, merit: last_merit }
    }

    /// The directional derivative of the barrier objective at `mu` along the step (the barrier
    /// gradient at `mu`, whatever targets the step was computed for).
    #[inline(always)]
    fn barrier_slope(&self, mu: f64) -> f64 {
        let mut dphi = 0.0;
        let a2 = self.a2();
        for r in 0..Self::NSOFT {
            dphi += 2.0 * a2 * self.it.sigma[r] * self.dsigma[r] - mu / self.it.t[r] * self.dt[r];
        }
        let bounds = self.inv_sl.iter().zip(&self.inv_su);
        for ((g, (il, iu)), dv) in self.grad.iter().zip(bounds).zip(&self.dv).skip(P::NX) {
            dphi += (g + mu * (iu - il)) * dv;
        }
        // `-mu dtn / tn` of the speed-norm slacks.
        for k in 0..Self::NNORM {
            dphi -= mu / self.it.tn[k] * self.dtn[k];
        }
        dphi
    }

    /// Takes the line search's step: the accepted trial point, or with none the shortest trial
    /// step (and the filter restarts). The values in cost/phi/g are the last trial's: current
    /// for the new `it` only when that trial was the accepted one.
    pub(super) fn accept(&mut self, st: &mut IterState, step: &Step) {
        if !step.accepted {
            self.filter.clear();
        }
        st.values_current = step.accepted;
        st.current_merit = Some(step.merit);
        self.take_step(step.alpha, step.ad, st.mu, step.floor);
        if st.best_is_it {
            core::mem::swap(&mut self.best, &mut self.trial);
            st.best_is_it = false;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::LnSum;

    #[test]
    fn ln_sum_equals_the_sum_of_logarithms() {
        let xs: Vec<f64> =
            (0..998).map(|i| (1.0 + i as f64).powf(if i % 2 == 0 { 7.3 } else { -9.1 })).collect();
        let mut s = LnSum::default();
        for c in xs.chunks(4) {
            let x = |k: usize| c.get(k).copied().unwrap_or(1.0);
            s.push4(x(0), x(1), x(2), x(3));
        }
        let (sum, magnitude) = s.finish().expect("all in range");
        let want: f64 = xs.iter().map(|x| x.ln()).sum();
        let want_abs: f64 = xs.iter().map(|x| x.ln().abs()).sum();
        assert!((sum - want).abs() <= 1e-13 * want_abs, "{sum} vs {want}");
        // The magnitude bounds the rounding error (in units of eps).
        assert!((sum - want).abs() <= 4.0 * f64::EPSILON * magnitude + 1e-15 * want_abs);
        // Slacks out of [1e-75, 1e75], zero, negative or NaN: no result, the caller goes direct.
        for bad in [1e-80, 1e80, 0.0, -1.0, f64::NAN, f64::INFINITY] {
            let mut s = LnSum::default();
            s.push4(0.5, 2.0, bad, 1.0);
            s.push4(3.0, 1.0, 1.0, 1.0);
            assert!(s.finish().is_none(), "{bad}");
        }
        // Many products: the mantissa is renormalized and never underflows.
        let mut s = LnSum::default();
        for _ in 0..10_000 {
            s.push4(0.51, 0.5, 0.52, 0.53);
        }
        let (sum, _) = s.finish().unwrap();
        let want = 10_000.0 * (0.51f64.ln() + 0.5f64.ln() + 0.52f64.ln() + 0.53f64.ln());
        assert!((sum - want).abs() <= 1e-11 * want.abs(), "{sum} vs {want}");
    }
}
