//! The kernels evaluated at an iterate: the objective and the constraint values, the first
//! derivatives packed per component, the Hessians of the Lagrangian, and the objective's scale.

use super::ipm::fmax;
use super::Solver;
use crate::problem::Ocp;

impl<P: Ocp> Solver<P> {
    /// Objective `J` of an iterate (no barrier terms) and, into `self.phi`/`self.g`, its values.
    pub(super) fn eval_values(&mut self, which_trial: bool) -> f64 {
        let (n, nw, nx, np) = (P::N, P::NW, P::NX, P::NP);
        let it = if which_trial { &self.trial } else { &self.it };
        let mut j = 0.0;
        for k in 0..n {
            let w = &it.v[k * nw..(k + 1) * nw];
            let pk = &self.p[k * np..(k + 1) * np];
            let phi = &mut self.phi[k * nx..(k + 1) * nx];
            let g = &mut self.g[Self::soft_at(k)..Self::soft_at(k) + Self::rows_at(k)];
            let c = Self::values_at(k, w, pk, phi, g);
            let c = c * self.scale;
            self.cost[k] = c;
            j += c;
        }
        let cn = self.scale * P::terminal_value(&it.v[n * nw..n * nw + nx], &self.p[n * np..(n + 1) * np]);
        self.cost[n] = cn;
        j += cn;
        let a2 = self.a2();
        for s in &it.sigma {
            j += a2 * s * s;
        }
        j
    }

    /// The soft rows' penalty weight `alpha2` of the scaled objective.
    #[inline(always)]
    pub(super) fn a2(&self) -> f64 {
        self.soft_weight * self.scale
    }

    /// IPOPT's gradient-based objective scaling, at the start point of a solve (its values and
    /// first derivatives evaluated with the scale 1, `objective` its objective): the scale
    /// `s_f = min(1, scaling_max_gradient / ||grad f||_inf)` over every free variable (the soft
    /// rows' penalty included). The objective, the gradient and the multipliers brought by the
    /// warm start (those of the previous solution, in the units of its own scale, or a guess's
    /// dynamics multipliers, unscaled) are put in the scaled problem's units. Returns the
    /// scaled objective.
    pub(super) fn set_scale(&mut self, objective: f64) -> f64 {
        let nx = P::NX;
        let a2 = self.a2();
        let mut gmax = self.grad[nx..].iter().fold(0.0f64, |m, g| fmax(m, g.abs()));
        for sg in &self.it.sigma {
            gmax = fmax(gmax, (2.0 * a2 * sg).abs());
        }
        let sf = if gmax > self.settings.scaling_max_gradient {
            self.settings.scaling_max_gradient / gmax
        } else {
            1.0
        };
        self.scale = sf;
        // The multipliers' conversion factor: from the units they came in to the new scale's.
        let f = sf / self.start_scale;
        if f != 1.0 && f.is_finite() {
            let it = &mut self.it;
            for v in it.lam.iter_mut() {
                *v *= f;
            }
            if self.start_duals {
                for v in
                    it.y.iter_mut()
                        .chain(it.zt.iter_mut())
                        .chain(it.zl.iter_mut())
                        .chain(it.zu.iter_mut())
                        .chain(it.zn.iter_mut())
                        .chain(it.yn.iter_mut())
                {
                    *v *= f;
                }
            }
        }
        if sf == 1.0 {
            return objective;
        }
        for c in &mut self.cost {
            *c *= sf;
        }
        for g in &mut self.grad {
            *g *= sf;
        }
        objective * sf
    }

    /// First derivatives at `self.it`: the gradient, and the Jacobians packed per component.
    pub(super) fn eval_jacobians(&mut self) {
        let (n, nw, nx, np) = (P::N, P::NW, P::NX, P::NP);
        let jl = self.structure.j_len;
        for k in 0..n {
            let w = &self.it.v[k * nw..(k + 1) * nw];
            let pk = &self.p[k * np..(k + 1) * np];
            let (f, g0) = (Self::family(k), self.gc_at(k));
            let grad = &mut self.grad[k * nw..(k + 1) * nw];
            let jg = &mut self.jg_dense[..Self::rows_at(k) * nw];
            if k < P::M {
                P::stage_jacobians(w, pk, grad, &mut self.jphi_dense, jg);
            } else {
                P::stage_jacobians_tail(w, pk, grad, &mut self.jphi_dense, jg);
            }
            let jc = &mut self.jc[k * jl..(k + 1) * jl];
            for &(dst, src) in &self.structure.jac_gather {
                jc[dst] = self.jphi_dense[src];
            }
            let gc = &mut self.gc[g0..g0 + self.structure.g_len[f]];
            for &(dst, src) in &self.structure.g_gather[f] {
                gc[dst] = self.jg_dense[src];
            }
        }
        P::terminal_gradient(
            &self.it.v[n * nw..n * nw + nx],
            &self.p[n * np..(n + 1) * np],
            &mut self.grad[n * nw..n * nw + nx],
        );
        if self.scale != 1.0 {
            let sf = self.scale;
            for g in &mut self.grad {
                *g *= sf;
            }
        }
    }

    /// Hessians of the Lagrangian at `self.it` (`lam_phi = lam_k`, `lam_g = -y`), packed per
    /// component.
    pub(super) fn eval_hessians(&mut self) {
        let (n, nw, nx, np) = (P::N, P::NW, P::NX, P::NP);
        let hl = self.structure.h_len;
        for k in 0..n {
            let w = &self.it.v[k * nw..(k + 1) * nw];
            let pk = &self.p[k * np..(k + 1) * np];
            // The scaled Lagrangian `s_f f + lam' phi - y' g` is `s_f` times the unscaled
            // kernels' Lagrangian at the multipliers divided by `s_f`.
            let sf = self.scale;
            let lam = if sf == 1.0 {
                &self.it.lam[k * nx..(k + 1) * nx]
            } else {
                for (d, l) in self.lam_unscaled.iter_mut().zip(&self.it.lam[k * nx..(k + 1) * nx]) {
                    *d = l / sf;
                }
                &self.lam_unscaled[..]
            };
            // The stages past the CBF stages use their own kernel and dense buffer: each writes
            // its own pattern, and a stage's packed entries outside it are never written (zero).
            let (r0, nr) = (Self::soft_at(k), Self::rows_at(k));
            let lg = &mut self.trial_g[..nr];
            for (l, y) in lg.iter_mut().zip(&self.it.y[r0..r0 + nr]) {
                *l = -y / sf;
            }
            let (dense, gather) = if k < P::M {
                P::stage_hessian(w, pk, lam, lg, &mut self.hess_dense);
                (&self.hess_dense, &self.structure.hess_gather)
            } else {
                P::stage_hessian_tail(w, pk, lam, lg, &mut self.hess_dense_tail);
                (&self.hess_dense_tail, &self.structure.hess_gather_tail)
            };
            let hc = &mut self.hc[k * hl..(k + 1) * hl];
            if sf == 1.0 {
                for &(dst, src) in gather {
                    hc[dst] = dense[src];
                }
            } else {
                for &(dst, src) in gather {
                    hc[dst] = sf * dense[src];
                }
            }
        }
        P::terminal_hessian(
            &self.it.v[n * nw..n * nw + nx],
            &self.p[n * np..(n + 1) * np],
            &mut self.hterm_dense,
        );
        let sf = self.scale;
        for &(dst, src) in &self.structure.term_gather {
            self.hterm[dst] = sf * self.hterm_dense[src];
        }
    }
}
